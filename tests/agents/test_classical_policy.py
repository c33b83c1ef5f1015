"""Classical laws as policies on the env: the action follows the law's formula on the env's own
signals, and the true-velocity option reads the simulator's exact body velocity."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import monorail_env  # noqa: F401
from monorail_env.agents import laws
from monorail_env.agents.classical import REQUIRED_ENV_KWARGS, ClassicalPolicy, load_gains


@pytest.fixture(scope="module")
def env():
    e = gym.make("monorail_env:MonorailSingleCar-v0", track_class="B", episode_duration=2.0,
                 max_episode_steps=200, controlled_dampers="all", **REQUIRED_ENV_KWARGS)
    e.reset(seed=3)
    yield e
    e.close()


def test_skyhook_action_is_the_law_on_the_observed_signals(env):
    policy = ClassicalPolicy(env, "skyhook")
    obs, *_ = env.step(np.zeros(env.action_space.shape, np.float32))
    for _ in range(20):
        obs, *_ = env.step(policy.predict(obs)[0])
    u = env.unwrapped
    s = u.observation_structure
    v_rel = obs[s["damper_velocity"]]
    action, _ = policy.predict(obs)
    lateral = np.array(["lateral" in n for n in u.action_names])
    vel = obs[s["floor_velocity_estimate"]].reshape(1, 3, 2)
    g = load_gains()["skyhook"]["lateral"]
    v_body = np.array([vel[0, 0 if "front" in n else 2, 1] for n in np.array(u.action_names)[lateral]])
    expected = laws.skyhook_continuous(v_body, v_rel[lateral], g["c_sky"], g["c_min"]) / u.force_scale_N[lateral]
    np.testing.assert_allclose(action[lateral], np.clip(expected, -1, 1), rtol=1e-5, atol=1e-6)
    assert np.all(action * v_rel <= 1e-9)  # every command resists the damper's motion


def test_true_velocities_come_from_the_simulator(env):
    policy = ClassicalPolicy(env, "skyhook", velocities="true")
    v_body, v_rel = policy._true_velocities()
    sim = env.unwrapped.simulator
    np.testing.assert_allclose(v_rel, sim.outputs["damp_out"][policy._ctrl_rows, 0])
    # the bogie-side velocity follows: body velocity minus relative velocity must be the bogie's
    assert np.all(np.isfinite(v_body)) and np.abs(v_body).max() < 1.0


def test_bad_law_and_missing_observations_are_refused():
    e = gym.make("monorail_env:MonorailSingleCar-v0", episode_duration=1.0, max_episode_steps=100)
    e.reset(seed=0)
    with pytest.raises(ValueError, match="the env needs observe_damper_state=True"):
        ClassicalPolicy(e, "skyhook")
    e.close()
    e = gym.make("monorail_env:MonorailSingleCar-v0", episode_duration=1.0, max_episode_steps=100,
                 **REQUIRED_ENV_KWARGS)
    e.reset(seed=0)
    with pytest.raises(ValueError, match="law = 'sky'"):
        ClassicalPolicy(e, "sky")
    e.close()


def _modal_gains(c_lat: float, c_vert: float, lever: float = 0.0) -> dict[str, dict[str, float]]:
    return {"lateral": {"c_sway": c_lat, "c_yaw": c_lat, "sway_point_below_floor_m": lever, "c_min": 2e3},
            "vertical": {"c_bounce": c_vert, "c_pitch": c_vert, "c_roll": c_vert, "c_min": 1.5e3}}


def test_modal_skyhook_with_equal_modal_gains_is_the_per_damper_skyhook(env):
    """Sway/yaw and bounce/pitch/roll are a change of coordinates of the dampers' body velocities, so
    equal modal gains must ask every damper for what the per-damper skyhook asks."""
    sky = {"lateral": {"c_sky": 4e4, "c_min": 2e3}, "vertical": {"c_sky": 7e4, "c_min": 1.5e3}}
    modal = ClassicalPolicy(env, "modal_skyhook", gains=_modal_gains(4e4, 7e4))
    per_damper = ClassicalPolicy(env, "skyhook", gains=sky)
    obs, *_ = env.step(np.zeros(env.action_space.shape, np.float32))
    for _ in range(30):
        a_modal = modal.predict(obs)[0]
        a_sky = per_damper.predict(obs)[0]
        np.testing.assert_allclose(a_modal, a_sky, rtol=1e-5, atol=1e-6)
        obs, *_ = env.step(a_modal)


def test_modal_skyhook_shares_follow_each_mode(env):
    """Constructed floor velocities: pure yaw asks the two lateral dampers for opposite forces, pure
    roll the left and right vertical dampers, and the lever mixes roll into the sway term."""
    u = env.unwrapped
    names = np.array(u.action_names)
    policy = ClassicalPolicy(env, "modal_skyhook", gains=_modal_gains(1e4, 2e4, lever=1.0))
    lat_front = np.array(["front_bogie_lateral" in n for n in names])
    lat_rear = np.array(["rear_bogie_lateral" in n for n in names])
    vert = np.array(["vertical" in n for n in names])
    yaw = np.zeros((1, 3, 2))
    yaw[0, 0, 1], yaw[0, 2, 1] = 0.1, -0.1  # front floor point moves left, rear right
    f = policy._modal_skyhook_shares(yaw, np.zeros(1))
    np.testing.assert_allclose(f[lat_front], -1e4 * 0.1)
    np.testing.assert_allclose(f[lat_rear], +1e4 * 0.1)
    np.testing.assert_allclose(f[vert], 0.0)
    f = policy._modal_skyhook_shares(np.zeros((1, 3, 2)), np.array([0.05]))
    np.testing.assert_allclose(f[vert], -2e4 * policy._side_y[vert] * 0.05)
    np.testing.assert_allclose(f[lat_front | lat_rear], -1e4 * 1.0 * 0.05)  # roll through the lever
    assert set(np.sign(policy._side_y[vert])) == {-1.0, 1.0}  # dampers on both sides: opposite roll shares


def test_true_floor_velocities_match_mujoco_point_jacobians(env):
    import mujoco

    policy = ClassicalPolicy(env, "modal_skyhook", gains=_modal_gains(1e4, 2e4), velocities="true")
    for _ in range(10):
        env.step(np.zeros(env.action_space.shape, np.float32))
    vel, roll = policy._true_floor_velocities()
    sim = env.unwrapped.simulator
    m, d = sim.model, sim.data
    body, dof = sim.tables.car_i[0]
    rot = d.xmat[body].reshape(3, 3)
    for p, offset in enumerate(sim.floor_point_offsets_m()[0]):
        jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jac(m, d, jacp, jacr, d.xpos[body] + rot @ offset, body)
        v_world = jacp @ d.qvel
        assert vel[0, p, 0] == pytest.approx(rot[:, 2] @ v_world, abs=1e-9)
        assert vel[0, p, 1] == pytest.approx(rot[:, 1] @ v_world, abs=1e-9)
    assert roll[0] == pytest.approx(rot[:, 0] @ (jacr @ d.qvel), abs=1e-9)


def test_missing_gains_are_named(env):
    with pytest.raises(ValueError, match=r"gains of modal_skyhook: vertical needs .*missing \['c_roll'\]"):
        gains = _modal_gains(1e4, 2e4)
        del gains["vertical"]["c_roll"]
        ClassicalPolicy(env, "modal_skyhook", gains=gains)


def test_the_gains_file_gives_every_law_its_gains():
    from monorail_env.agents.classical import REQUIRED_GAINS

    data = load_gains()
    assert set(data) == set(laws.LAWS) == set(REQUIRED_GAINS)
    for law, groups in REQUIRED_GAINS.items():
        for group, keys in groups.items():
            assert set(keys) <= set(data[law][group]), (law, group)


def test_a_law_at_offset_commands_its_force_less_the_passive_dampers():
    """``<law>@offset``: the env in passive_offset mode, and each command the law's desired force less
    the hydraulic damper's force at the measured velocity (so the damper realises the law's force
    with its passive part at the instant's velocity); bad options are refused by name."""
    import copy

    from monorail_env.agents import fixed
    from monorail_env.agents.classical import passive_damper_force_N
    from monorail_env.physics.kernel import DF_BLOW, DF_C, DF_POST

    kwargs = fixed.env_kwargs_for("modal_skyhook@offset")
    assert kwargs["action_mode"] == "passive_offset"
    assert fixed.env_kwargs_for("modal_skyhook")["action_mode"] == "force"
    env = gym.make("monorail_env:MonorailTrain-v1", episode_duration=0.5, **kwargs)
    obs, _ = env.reset(seed=2)
    policy = fixed.make_policy("modal_skyhook@offset", env)
    u = env.unwrapped
    rows = [u.simulator.damper_names.index(n) for n in u.action_names]
    c, blow, post = u.simulator.tables.damp_f[rows][:, [DF_C, DF_BLOW, DF_POST]].T
    scale = np.asarray(u.force_scale_N, dtype=float)
    for _ in range(20):
        desired = copy.deepcopy(policy).desired_force(obs)  # the law's state advances once, in predict
        v = obs[u.observation_structure["damper_velocity"]]
        action = policy.predict(obs)[0]
        want = np.clip((desired - passive_damper_force_N(v, c, blow, post)) / scale, -1, 1)
        np.testing.assert_allclose(action, want, rtol=1e-5, atol=1e-6)
        obs, *_ = env.step(action)
    with pytest.raises(ValueError, match="a law's option is one of"):
        fixed.env_kwargs_for("modal_skyhook@fast")
    with pytest.raises(ValueError, match="@offset is for the semi-active laws"):
        fixed.env_kwargs_for("skyhook_active@offset")
