"""The v1 semantics: damping-ratio actions centred on the passive damper, the passive twin's
comfort baseline, rate-gyro observations; each against an independent calculation."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from env_helpers import make

from monorail_env.envs import action_modes
from monorail_env.envs.action_modes import FORCE_RATIO_MAX, force_ratio
from monorail_env.envs.monorail_train import REFERENCE_WEIGHTED_MS
from monorail_env.physics import kernel as K


def _episode(env, action, seed=3):
    env.reset(seed=seed)
    total, info = 0.0, {}
    while True:
        _, r, terminated, truncated, info = env.step(action)
        total += r
        if terminated or truncated:
            return total, info


def test_force_ratio_mapping():
    a = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
    np.testing.assert_allclose(force_ratio(a), [0.0, 0.5, 1.0, math.sqrt(FORCE_RATIO_MAX), FORCE_RATIO_MAX])


def test_the_damping_ratio_names_still_work_and_the_function_warns():
    """``damping_ratio`` / ``DAMPING_RATIO_MAX`` were the force ratio's names before (a ratio of forces,
    not the modal zeta): kept as deprecated aliases."""
    a = np.array([-0.5, 0.0, 0.7])
    with pytest.warns(DeprecationWarning, match="use force_ratio"):
        old = action_modes.damping_ratio(a)
    np.testing.assert_array_equal(old, force_ratio(a))
    assert action_modes.DAMPING_RATIO_MAX == FORCE_RATIO_MAX == 8.0


def test_damping_action_zero_rides_as_the_passive_dampers():
    kw = {"track_class": "B", "episode_duration": 5.0, "controlled_dampers": "all"}
    passive = make("MonorailTrain-v0", action_mode="passive", **kw)
    damping = make("MonorailTrain-v0", action_mode="damping", **kw)
    _, ip = _episode(passive, np.zeros(24, np.float32))
    _, idamp = _episode(damping, np.zeros(24, np.float32))
    for key in ("sperling_lateral", "sperling_vertical"):
        np.testing.assert_allclose(idamp["episode_summary"][key], ip["episode_summary"][key], rtol=5e-3)
    # and MR off (force mode, action 0) is measurably different: the check can tell them apart
    off = make("MonorailTrain-v0", action_mode="force", **kw)
    _, ioff = _episode(off, np.zeros(24, np.float32))
    w_off, w_passive = (np.mean(i["episode_summary"]["sperling_lateral"]) for i in (ioff, ip))
    assert w_off > 1.02 * w_passive


@pytest.mark.parametrize("action", [-1.0, -0.4, 0.6, 1.0])
def test_realised_force_is_the_feasible_force_closest_to_ratio_times_passive(action):
    env = make("MonorailSingleCar-v0", action_mode="damping", track_class="B", episode_duration=1.0)
    env.reset(seed=1)
    a = np.full(env.action_space.shape, action, np.float32)
    for _ in range(30):  # 0.3 s: the 20 ms lag of the ratio has settled (e^-15)
        obs, _, _, _, info = env.step(a)
    assert np.allclose(info["commanded_damping_ratio"], force_ratio(a))
    sim = env.simulator
    v = sim.outputs["damp_out"][env._ctrl_idx, K.DO_VREL]
    p = sim.tables.damp_f[env._ctrl_idx]
    r = float(force_ratio(np.array(action)))
    for i in range(len(v)):
        passive = abs(K.passive_damper_force.py_func(v[i], p[i, K.DF_C], p[i, K.DF_BLOW], p[i, K.DF_POST]))
        args = (p[i, K.DF_C0_OFF], p[i, K.DF_C0_ON], p[i, K.DF_FC_OFF], p[i, K.DF_FC_MAX], p[i, K.DF_I0],
                p[i, K.DF_IMAX], p[i, K.DF_V0])
        f_min = K.mr_force_magnitude.py_func(v[i], 0.0, *args)
        f_max = K.mr_force_magnitude.py_func(v[i], p[i, K.DF_IMAX], *args)
        expected = -math.copysign(min(max(r * passive, f_min), f_max), v[i])
        assert info["realised_damper_force"][i] == pytest.approx(expected, rel=1e-6, abs=1e-6)
        assert -info["realised_damper_force"][i] * v[i] >= 0.0  # it only dissipates


def test_passive_twin_baseline_cancels_the_beam_and_keeps_the_optimum():
    kw = {"action_mode": "damping", "track_class": "B", "episode_duration": 4.0}
    absolute = make("MonorailTrain-v0", **kw)
    relative = make("MonorailTrain-v0", comfort_baseline="passive_twin", **kw)
    zero = np.zeros(24, np.float32)
    r_abs, _ = _episode(absolute, zero)
    r_rel, _ = _episode(relative, zero)
    assert abs(r_rel) < 1e-3 * abs(r_abs)  # action 0 is the passive damper: nothing left to gain or lose
    # same controlled trajectory with or without the twin, and the terms are ms - ms_twin exactly
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (50, 24)).astype(np.float32)
    absolute.reset(seed=4)
    relative.reset(seed=4)
    for a in actions:
        o1, _, _, _, i1 = absolute.step(a)
        o2, _, _, _, i2 = relative.step(a)
        np.testing.assert_array_equal(o1, o2)
        ms, base = i2["weighted_acceleration_ms"], i2["baseline_weighted_acceleration_ms"]
        excess = (ms[:, :, 1] - base[:, :, 1]).mean()
        assert i2["reward_comfort_lateral"] == pytest.approx(-excess / REFERENCE_WEIGHTED_MS)
        assert i2["reward_comfort_lateral"] - i1["reward_comfort_lateral"] == pytest.approx(
            base[:, :, 1].mean() / REFERENCE_WEIGHTED_MS)
    # the twin is the passive train on the same beam: its ms are those of a passive env's run
    passive = make("MonorailTrain-v0", action_mode="passive", track_class="B", episode_duration=4.0)
    passive.reset(seed=4)
    for _ in actions:
        _, _, _, _, ip = passive.step(zero)
    np.testing.assert_allclose(base, ip["weighted_acceleration_ms"], rtol=1e-12)


def test_angular_velocity_is_what_mujoco_reports_in_the_body_frame():
    env = make("MonorailTrain-v0", observe_angular_velocity=True, track_class="B", episode_duration=1.0)
    env.reset(seed=2)
    for _ in range(20):
        obs, *_ = env.step(np.zeros(24, np.float32))
    got = obs[env.observation_structure["angular_velocity"]].reshape(-1, 3)
    sim = env.simulator
    # cvel of the state after the step (mj_step leaves the one before it): kinematics and com
    # velocities only, which do not run the force kernel's control callback
    mujoco.mj_kinematics(sim.model, sim.data)
    mujoco.mj_comVel(sim.model, sim.data)
    res = np.zeros(6)
    for c, body in enumerate(sim.tables.car_i[:, K.BI_BODY]):
        mujoco.mj_objectVelocity(sim.model, sim.data, mujoco.mjtObj.mjOBJ_BODY, int(body), res, 1)
        np.testing.assert_allclose(got[c], res[:3], rtol=1e-5, atol=1e-7)
    assert np.abs(got).max() > 1e-4  # the beam moves the cars: the check is not of zeros


def test_v1_defaults_and_long_episodes_need_no_time_limit():
    env = make("MonorailTrain-v1")
    assert env.config["action_mode"] == "passive_offset" and env.comfort_baseline == "passive_twin"
    assert env.comfort_weight_lateral == 4.0 and env.comfort_weight_vertical == 1.0
    assert env.config["track_class"] == "B"
    import gymnasium as gym

    wrapped = gym.make("monorail_env:MonorailSingleCar-v1", episode_duration=0.3, ctrl_dt=0.01)
    wrapped.reset(seed=0)
    steps = 0
    while True:
        *_, terminated, truncated, info = wrapped.step(np.zeros(wrapped.action_space.shape, np.float32))
        steps += 1
        if terminated or truncated:
            break
    assert steps == 30 and "episode_summary" in info


@pytest.mark.parametrize("action", [-1.0, -0.3, 0.0, 0.5, 1.0])
def test_passive_offset_realises_the_feasible_force_closest_to_passive_plus_offset(action):
    env = make("MonorailSingleCar-v0", action_mode="passive_offset", track_class="B", episode_duration=1.0)
    env.reset(seed=1)
    a = np.full(env.action_space.shape, action, np.float32)
    for _ in range(30):  # the 20 ms lag of the offset has settled
        _, _, _, _, info = env.step(a)
    sim = env.simulator
    v = sim.outputs["damp_out"][env._ctrl_idx, K.DO_VREL]
    p = sim.tables.damp_f[env._ctrl_idx]
    offset = a * env.force_scale_N
    np.testing.assert_allclose(info["commanded_damper_force_offset"], offset)
    for i in range(len(v)):
        desired = K.passive_damper_force.py_func(v[i], p[i, K.DF_C], p[i, K.DF_BLOW], p[i, K.DF_POST]) + offset[i]
        args = (p[i, K.DF_C0_OFF], p[i, K.DF_C0_ON], p[i, K.DF_FC_OFF], p[i, K.DF_FC_MAX], p[i, K.DF_I0],
                p[i, K.DF_IMAX], p[i, K.DF_V0])
        f_min = K.mr_force_magnitude.py_func(v[i], 0.0, *args)
        f_max = K.mr_force_magnitude.py_func(v[i], p[i, K.DF_IMAX], *args)
        want = -desired if v[i] > 0 else desired  # magnitude in the dissipative sense
        expected = -math.copysign(min(max(want, f_min), f_max), v[i])
        assert info["realised_damper_force"][i] == pytest.approx(expected, rel=1e-6, abs=1e-6)
