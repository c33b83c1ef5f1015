"""Actions: the MR-damper command maps, the passive quadrant, clipping, validation and selection.

Expected forces are computed here from the vehicle configuration with the damper model written
out independently (Bingham with a smooth sign, first-order command lag, feasible force closest to
the command), not read back from the env's own scales.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from env_helpers import make

from monorail_env.config import load_vehicle
from monorail_env.physics import kernel as K

VEH = load_vehicle()
SEC = VEH.secondary_suspension
#: Relative velocity at which the force scale is the full-current force (m/s), as documented.
V_REF = 0.1


def mr(name: str):
    return VEH.mr_damper.lateral if "lateral" in name else VEH.mr_damper.vertical


def mr_magnitude(p, v: float, current: float) -> float:
    c0 = p.viscous_off_Nspm + (p.viscous_on_Nspm - p.viscous_off_Nspm) * current / p.max_current_A
    shape = (1 - math.exp(-current / p.current_scale_A)) / (1 - math.exp(-p.max_current_A / p.current_scale_A))
    fc = p.yield_force_off_N + (p.yield_force_max_N - p.yield_force_off_N) * shape
    return c0 * abs(v) + fc * math.tanh(abs(v) / p.smoothing_velocity_mps)


def lagged(command: float, p, n_steps: int, dt: float) -> float:
    """Implicit-Euler first-order lag from a zero state after n_steps constant-command steps."""
    r = p.lag_time_constant_s / (p.lag_time_constant_s + dt)
    return command * (1.0 - r**n_steps)


def passive_force(name: str, v: float) -> float:
    if "lateral" in name:
        c, blow = SEC.lateral_damper_damping_Nspm, SEC.lateral_damper_blowoff_force_N
    else:
        c, blow = SEC.vertical_damper_damping_Nspm, SEC.vertical_damper_blowoff_force_N
    f = c * abs(v)
    if f > blow:
        f = blow + SEC.damper_post_blowoff_ratio * (f - blow)
    return -f if v > 0 else f


ACTION = np.array([0.5, -0.7, 0.0, -0.2, 1.0, 0.35], dtype=np.float32)


@pytest.fixture(scope="module")
def force_env():
    return make("MonorailSingleCar-v0", episode_duration=1.0)


def test_force_mode_realises_the_feasible_force_closest_to_the_lagged_command(force_env):
    env = force_env
    env.reset(seed=1)
    _, _, _, _, info = env.step(ACTION)
    vel = env.simulator.outputs["damp_out"][env._ctrl_idx, K.DO_VREL]
    n_sub = round(env.dt / env.simulator.sim_dt_s)
    assert n_sub == 10
    for i, name in enumerate(env.action_names):
        p = mr(name)
        scale = p.viscous_on_Nspm * V_REF + p.yield_force_max_N * math.tanh(V_REF / p.smoothing_velocity_mps)
        assert info["commanded_damper_force"][i] == pytest.approx(float(ACTION[i]) * scale, rel=1e-6)
        assert env.force_scale_N[i] == pytest.approx(scale, rel=1e-12)
        state = lagged(float(ACTION[i]) * scale, p, n_sub, env.simulator.sim_dt_s)
        v = float(vel[i])
        f_min, f_max = mr_magnitude(p, v, 0.0), mr_magnitude(p, v, p.max_current_A)
        want = -state if v > 0 else state
        mag = min(max(want, f_min), f_max)
        expected = -mag if v > 0 else mag
        assert info["realised_damper_force"][i] == pytest.approx(expected, rel=1e-6, abs=1e-6)
        assert info["realised_damper_force"][i] * v <= 0.0  # dissipative only
        assert info["damper_power"][i] == pytest.approx(-info["realised_damper_force"][i] * v, rel=1e-9)
    # action 0 is "MR damper off": the off-state force
    assert abs(info["realised_damper_force"][2]) == pytest.approx(mr_magnitude(mr(env.action_names[2]),
                                                                               float(vel[2]), 0.0), rel=1e-6)


def test_current_mode_maps_minus_one_to_off_and_one_to_full_current():
    env = make("MonorailSingleCar-v0", episode_duration=1.0, action_mode="current")
    env.reset(seed=1)
    _, _, _, _, info = env.step(ACTION)
    vel = env.simulator.outputs["damp_out"][env._ctrl_idx, K.DO_VREL]
    for i, name in enumerate(env.action_names):
        p = mr(name)
        i_cmd = (float(ACTION[i]) + 1.0) / 2.0 * p.max_current_A
        assert info["commanded_damper_current"][i] == pytest.approx(i_cmd, rel=1e-6)
        current = min(max(lagged(i_cmd, p, 10, env.simulator.sim_dt_s), 0.0), p.max_current_A)
        assert info["damper_current"][i] == pytest.approx(current, rel=1e-9)
        v = float(vel[i])
        expected = mr_magnitude(p, v, current) * (-1.0 if v > 0 else 1.0)
        assert info["realised_damper_force"][i] == pytest.approx(expected, rel=1e-6)


def test_passive_mode_ignores_actions_and_uses_the_hydraulic_dampers():
    env = make("MonorailSingleCar-v0", episode_duration=1.0, action_mode="passive")
    a = env.reset(seed=2)[0]
    steps_a = [env.step(np.ones(6)) for _ in range(5)]
    b = env.reset(seed=2)[0]
    steps_b = [env.step(-np.ones(6)) for _ in range(5)]
    np.testing.assert_array_equal(a, b)
    for sa, sb in zip(steps_a, steps_b, strict=True):
        np.testing.assert_array_equal(sa[0], sb[0])
        assert sa[1] == sb[1]
    vel = env.simulator.outputs["damp_out"][:, K.DO_VREL]
    for i, name in enumerate(env.action_names):
        assert steps_b[-1][4]["realised_damper_force"][i] == pytest.approx(passive_force(name, float(vel[i])),
                                                                             rel=1e-9)
    assert "commanded_damper_force" not in steps_b[-1][4]


@pytest.fixture(scope="module")
def mode_env():
    """An env whose action mode each test sets by a reset option (which persists: not force_env)."""
    return make("MonorailSingleCar-v0", episode_duration=1.0)


#: Each action mode's documented ``info`` key of its command (None: passive commands nothing) and the
#: kernel mode its controlled dampers take (the class docstring's Action Space; physics.kernel MODE_*).
DOCUMENTED_MODES = {"force": ("commanded_damper_force", K.MODE_MR_FORCE),
                    "current": ("commanded_damper_current", K.MODE_MR_CURRENT),
                    "damping": ("commanded_damping_ratio", K.MODE_MR_DAMPING),
                    "passive_offset": ("commanded_damper_force_offset", K.MODE_MR_PASSIVE_OFFSET),
                    "passive": (None, K.MODE_PASSIVE),
                    "active": ("commanded_actuator_force", K.MODE_ACTIVE)}


def test_the_action_mode_table_names_every_documented_mode_and_each_is_a_simulator_damper_mode():
    """envs/action_modes.py is where the modes are declared; the simulator's damper modes (which
    the physics layer declares, as it cannot import envs) are the same names, and the env check,
    the settings' help and the fuzz's draw list exactly those."""
    from monorail_env import fuzz
    from monorail_env.envs.action_modes import ACTION_MODES, COMMAND_INFO_KEYS, MODES
    from monorail_env.envs.monorail_train import MonorailTrainEnv
    from monorail_env.envs.settings import EnvSettings
    from monorail_env.physics.simulator import TrainSimulator

    assert set(ACTION_MODES) == set(DOCUMENTED_MODES) == set(TrainSimulator.DAMPER_MODES)
    assert fuzz.MODES == ACTION_MODES == ("force", "current", "damping", "passive_offset", "passive", "active")
    for name, (key, code) in DOCUMENTED_MODES.items():
        assert TrainSimulator.DAMPER_MODES[name] == code
        assert COMMAND_INFO_KEYS.get(name) == key
    assert all(m.description for m in MODES)
    meaning = EnvSettings.__dataclass_fields__["action_mode"].metadata["meaning"]
    assert meaning == '"force", "current", "damping", "passive_offset", "passive" or "active"'
    assert meaning in (MonorailTrainEnv.__doc__ or "")


@pytest.mark.parametrize("mode", list(DOCUMENTED_MODES))
def test_each_action_mode_sets_its_kernel_mode_and_reports_its_command_under_its_key(mode_env, mode):
    """The command a mode's step sends and shows in ``info``, against the documented maps: force and
    passive_offset ``a * F_scale``, current ``(a + 1) / 2 * I_max``, damping ``1 + a`` below 0 and
    ``8**a`` above; active ``a * F_limit`` (the vehicle file's actuator force limit); passive sends none
    (the command stays at rest)."""
    env = mode_env
    env.reset(seed=1, options={"action_mode": mode})
    sim = env.simulator
    _, _, _, _, info = env.step(ACTION)
    key, code = DOCUMENTED_MODES[mode]
    assert (sim.tables.damp_i[env._ctrl_idx, K.DI_MODE] == code).all()
    shown = {k for k in info if k.startswith("commanded_")}
    assert shown == ({key} if key else set())
    a = ACTION.astype(float)
    scale = np.array([mr(n).viscous_on_Nspm * V_REF + mr(n).yield_force_max_N
                      * math.tanh(V_REF / mr(n).smoothing_velocity_mps) for n in env.action_names])
    i_max = np.array([mr(n).max_current_A for n in env.action_names])
    f_limit = np.array([(VEH.actuator.lateral if "lateral" in n else VEH.actuator.vertical).force_limit_N
                        for n in env.action_names])
    expected = {"force": a * scale, "passive_offset": a * scale, "current": (a + 1.0) / 2.0 * i_max,
                "damping": np.array([1.0 + x if x <= 0 else 8.0**x for x in a]),
                "passive": np.zeros_like(a), "active": a * f_limit}[mode]
    np.testing.assert_allclose(sim.damper_command[env._ctrl_idx], expected, rtol=1e-6)
    if key:
        np.testing.assert_allclose(info[key], expected, rtol=1e-6)
    assert ("damper_current" in info) == (mode == "current")


def test_out_of_range_actions_are_clipped(force_env):
    env = force_env
    base = [env.reset(seed=3)[0]] + [env.step(np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0]))[:2] for _ in range(3)]
    big = [env.reset(seed=3)[0]] + [env.step(np.array([5.0, -7.0, 1.5, -1e6, 2.0, -3.0]))[:2] for _ in range(3)]
    for x, y in zip(base[1:], big[1:], strict=True):
        np.testing.assert_array_equal(x[0], y[0])
        assert x[1] == y[1]
    info = env.step(np.full(6, 9.0))[4]
    assert np.all(info["commanded_damper_force"] > 0)
    np.testing.assert_allclose(info["commanded_damper_force"], env.step(np.ones(6))[4]["commanded_damper_force"])


@pytest.mark.parametrize("action, fragment", [
    (np.zeros(5), "shape (5,)"),
    (np.zeros((6, 1)), "shape (6, 1)"),
    (0.0, "shape ()"),
    (np.array([0, 0, 0, np.nan, 0, 0]), "action[3] = nan"),
    (np.array([np.inf, 0, 0, 0, 0, 0]), "action[0] = inf"),
    (np.array([0, 0, 0, 0, 0, -np.inf]), "action[5] = -inf"),
    ("push", "numeric array of shape (6,)"),
])
def test_bad_actions_raise_naming_index_or_shape(force_env, action, fragment):
    force_env.reset(seed=0)
    with pytest.raises(ValueError) as err:
        force_env.step(action)
    assert fragment in str(err.value)


def test_nan_error_names_the_damper(force_env):
    force_env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action\[4\] = nan \(car0_rear_bogie_vertical_damper_l\)"):
        force_env.step(np.array([0, 0, 0, 0, np.nan, 0]))


def test_controlled_damper_selection_and_uncontrolled_stay_passive():
    env = make("MonorailTrain-v0", episode_duration=0.5, controlled_dampers="lateral")
    assert env.action_space.shape == (8,)
    assert env.action_names == [f"car{c}_{b}_bogie_lateral_damper" for c in range(4) for b in ("front", "rear")]
    env.reset(seed=0)
    env.step(np.ones(8))
    out = env.simulator.outputs["damp_out"]
    for i, name in enumerate(env.simulator.damper_names):
        if "vertical" in name:
            assert out[i, K.DO_FORCE] == pytest.approx(passive_force(name, out[i, K.DO_VREL]), rel=1e-9)
    assert make("MonorailTrain-v0", episode_duration=0.5, controlled_dampers="vertical").action_space.shape == (16,)
    names = ["car0_rear_bogie_vertical_damper_r", "car0_front_bogie_lateral_damper"]
    env1 = make("MonorailSingleCar-v0", controlled_dampers=names)
    assert env1.action_names == names and env1.action_space.shape == (2,)


@pytest.mark.parametrize("kwargs, fragment", [
    ({"speed_kmh": 95.0}, "speed_kmh = 95.0: must be in [0, 80] km/h"),
    ({"n_cars": 9}, "n_cars = 9: must be an integer in 1..8"),
    ({"n_cars": 2.0}, "n_cars = 2.0"),
    ({"track_class": "F"}, "track_class = 'F'"),
    ({"load_case": "AW4"}, "load_case = 'AW4'"),
    ({"sim_dt": 0.003}, "sim_dt = 0.003: must be in (0, 0.00125] s"),
    ({"ctrl_dt": 0.0105}, "ctrl_dt = 0.0105: must be a whole number of physics steps"),
    ({"episode_duration": 0.0}, "episode_duration = 0.0"),
    ({"action_mode": "torque"}, "action_mode = 'torque'"),
    ({"controlled_dampers": "bogus"}, "controlled_dampers = 'bogus'"),
    ({"controlled_dampers": ["car0_front_bogie_lateral_damper"] * 2}, "only once"),
    ({"controlled_dampers": ["car7_front_bogie_lateral_damper"]}, "unknown damper 'car7_front_bogie_lateral_damper'"),
    ({"track": "nowhere"}, "track = 'nowhere': no such track file"),
    ({"width": 5000}, "width = 5000"),
    ({"d2_threshold": 0.9}, "d2_threshold = 0.9"),
    ({"sensor_noise_std": -1.0}, "sensor_noise_std = -1.0"),
    ({"sensor_bias_std": (0.1,)}, "sensor_bias_std = (0.1,)"),
    ({"irregularity": {"psd": "bogus"}}, "scenario.irregularity.psd = 'bogus'"),
    ({"irregularity_seed": -3}, "irregularity_seed = -3"),
    ({"track": 3}, "track = 3 (of type int): expected the name of a file in configs/track/"),
    ({"render_mode": "human"}, "render_mode = 'human'"),
    ({"terminate_on_liftoff": "yes"}, "terminate_on_liftoff = 'yes'"),
])
def test_bad_settings_raise_naming_the_parameter(kwargs, fragment):
    from monorail_env.envs.monorail_train import MonorailTrainEnv

    with pytest.raises(ValueError) as err:
        MonorailTrainEnv(**{"n_cars": 1, **kwargs})
    assert fragment in str(err.value)


def test_a_mapping_as_track_names_the_parameter_its_type_and_what_is_allowed():
    """A dict of track keys is not a track name (it once raised ``TypeError: unhashable``)."""
    import gymnasium as gym

    with pytest.raises(ValueError, match=r"^track = \{'layout': 'curve'\} \(of type dict\): expected the name "
                                         r"of a file in configs/track/ .* or the path of a track \.yaml file"):
        gym.make("monorail_env:MonorailTrain-v0", track={"layout": "curve"})


def test_numpy_scalars_are_accepted_and_shown_plainly():
    from monorail_env.envs.monorail_train import MonorailTrainEnv

    assert MonorailTrainEnv(n_cars=np.int64(1), speed_kmh=np.float32(60.0)).config["speed_kmh"] == 60.0
    with pytest.raises(ValueError, match=r"^speed_kmh = 95.0: "):
        MonorailTrainEnv(n_cars=1, speed_kmh=np.float64(95.0))


@pytest.mark.parametrize("bad", [[True] * 6, np.zeros(6, dtype=complex), ["0.1"] * 6, np.array([None] * 6)])
def test_non_real_actions_are_refused(bad):
    env = make("MonorailSingleCar-v0", episode_duration=0.1)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action has dtype .*: expected real numbers"):
        env.step(bad)
    env.step(np.zeros(6, dtype=np.int64))  # integers are numbers


def test_step_after_the_episode_ended_raises_until_reset():
    env = make("MonorailSingleCar-v1", episode_duration=0.03)
    env.reset(seed=0)
    for _ in range(3):
        *_, terminated, truncated, info = env.step(np.zeros(6, np.float32))
    assert truncated and info["truncation_reason"] == "time_limit"
    with pytest.raises(RuntimeError, match=r"the episode has ended \(time_limit\); call reset\(\)"):
        env.step(np.zeros(6, np.float32))
    env.reset(seed=1)
    env.step(np.zeros(6, np.float32))


def test_inter_car_yaw_dampers_are_never_controlled_and_leave_the_spaces_unchanged():
    """With vehicle.inter_car_damper on, "all", "lateral" and "vertical" still mean the bogies'
    secondary dampers; the inter-car dampers stay passive and cannot be named."""
    on = {"inter_car_damper": {"damping_Nspm": 1.0e5}}
    for group, n in (("all", 24), ("lateral", 8), ("vertical", 16)):
        env = make("MonorailTrain-v0", episode_duration=0.5, controlled_dampers=group, vehicle_overrides=on)
        plain = make("MonorailTrain-v0", episode_duration=0.5, controlled_dampers=group)
        assert env.action_space.shape == (n,) == plain.action_space.shape
        assert env.observation_space.shape == plain.observation_space.shape
        assert env.action_names == plain.action_names
    env.reset(seed=0)
    env.step(np.ones(n))
    sim = env.simulator
    rows = sim.tables.inter_car_dampers
    assert [sim.damper_names[i] for i in rows] == [f"coupler{k}_yaw_damper_{s}" for k in range(3) for s in "lr"]
    out = sim.outputs["damp_out"][rows]
    assert (sim.tables.damp_i[rows, K.DI_MODE] == K.MODE_PASSIVE).all()
    np.testing.assert_allclose(out[:, K.DO_FORCE], [K.passive_damper_force(v, 1.0e5, 1e12, 0.1)
                                                    for v in out[:, K.DO_VREL]], rtol=1e-9)
    with pytest.raises(ValueError, match="'coupler0_yaw_damper_l' is a passive inter-car damper"):
        make("MonorailTrain-v0", episode_duration=0.5, vehicle_overrides=on,
             controlled_dampers=["car0_front_bogie_lateral_damper", "coupler0_yaw_damper_l"])
