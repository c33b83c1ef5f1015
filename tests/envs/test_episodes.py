"""Whole episodes: zero-action and passive runs of the defaults at 80 km/h do not terminate, info
keys on every step, the summary on the last, and the three ways an episode ends early."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from env_helpers import ALL_IDS, make

from monorail_env.config import load_vehicle
from monorail_env.physics.simulator import SimulationDiverged

EVERY_STEP = {"reward_comfort_vertical", "reward_comfort_lateral", "reward_d2", "reward_energy",
              "reward_termination", "d1", "d2", "realised_damper_force", "damper_power", "time_s",
              "head_position_m", "speed_mps", "weighted_acceleration_ms"}
SUMMARY = ("sperling_vertical", "sperling_lateral", "d1_max", "d2_max")


def _run_episode(env: gym.Env, action: np.ndarray, seed: int = 0):
    env.reset(seed=seed)
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(action)
        steps += 1
        assert EVERY_STEP <= set(info), sorted(EVERY_STEP - set(info))
        if not (terminated or truncated):
            assert "episode_summary" not in info
    return steps, terminated, truncated, info


@pytest.mark.parametrize("env_id, mode", [(i, None) for i in ALL_IDS] + [("MonorailTrain-v0", "passive")])
def test_default_episode_runs_to_the_time_limit_without_termination(env_id, mode):
    # each id's own action mode (v0 force, v1 damping) unless given; v0 with its registered TimeLimit
    env = gym.make(env_id, **({} if mode is None else {"action_mode": mode}))
    n_act = env.action_space.shape[0]
    steps, terminated, truncated, info = _run_episode(env, np.zeros(n_act, dtype=np.float32))
    assert not terminated, info.get("termination_reason")
    assert truncated and steps == env.unwrapped._max_steps and info["truncation_reason"] == "time_limit"
    assert env.spec.max_episode_steps in (steps, None)
    summary = info["episode_summary"]
    n_cars = env.unwrapped.simulator.scenario.n_cars
    assert set(summary) == set(SUMMARY) and all(len(summary[k]) == n_cars for k in SUMMARY)
    assert all(isinstance(v, float) for k in SUMMARY for v in summary[k])
    assert max(summary["d2_max"]) < 0.8  # classes A and B keep D2 under its limit
    assert all(0.0 < w < 4.0 for w in summary["sperling_vertical"] + summary["sperling_lateral"])
    assert info["time_s"] == pytest.approx(steps * env.unwrapped.dt)


def test_end_of_track_truncates(tmp_path):
    track = tmp_path / "short.yaml"
    track.write_text("layout: straight\nlength_m: 150.0\n")
    env = make("MonorailSingleCar-v0", track=str(track), episode_duration=20.0)
    steps, terminated, truncated, info = _run_episode(env, np.zeros(6))
    head_half = load_vehicle().car_body.head.length_over_couplers_m / 2
    assert truncated and not terminated and info["truncation_reason"] == "end_of_track"
    assert steps < 2000
    # the head car stops 5 m (the simulator's end margin) short of the end, within one step of travel
    assert 150.0 - head_half - 5.0 <= info["head_position_m"] < 150.0 - head_half - 5.0 + 80 / 3.6 * 0.01 + 1e-6
    assert "episode_summary" in info


def test_liftoff_terminates_with_penalty_and_reason():
    weak = {"tyres": {"stabilizing": {"preload_N": 3000.0}}}  # far below the configured pre-load
    env = make("MonorailSingleCar-v0", track_class="C", vehicle_overrides=weak, episode_duration=2.0)
    steps, terminated, truncated, info = _run_episode(env, np.zeros(6))
    assert terminated and not truncated
    assert info["termination_reason"].startswith("stabilizing tyre lift-off: car0_")
    assert info["reward_termination"] == pytest.approx(-10.0 * (200 - steps))
    assert max(info["d2"]) == 1.0 and max(info["episode_summary"]["d2_max"]) == 1.0
    keep = make("MonorailSingleCar-v0", track_class="C", vehicle_overrides=weak, episode_duration=0.1,
                terminate_on_liftoff=False)
    steps, terminated, truncated, info = _run_episode(keep, np.zeros(6))
    assert not terminated and truncated and steps == 10


def test_divergence_terminates_then_requires_reset(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT where it warns
    env = make("MonorailSingleCar-v0", episode_duration=1.0)
    env.reset(seed=0)
    env.step(np.zeros(6))
    env.simulator.data.qvel[:] = np.nan
    obs, reward, terminated, truncated, info = env.step(np.zeros(6))
    assert terminated and not truncated and info["termination_reason"].startswith("simulation diverged")
    assert np.all(obs == 0.0) and env.observation_space.contains(obs)
    assert reward == info["reward_termination"] == pytest.approx(-10.0 * (100 - 2))
    assert set(info["episode_summary"]) == {"sperling_vertical", "sperling_lateral", "d1_max", "d2_max"}
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(np.zeros(6))
    obs, _ = env.reset(seed=0)
    assert np.isfinite(obs).all()
    env.step(np.zeros(6))


def test_too_large_physics_step_fails_clearly(tmp_path, monkeypatch):
    """1.5 ms diverges (measured), so the limit is 1.25 ms; a stiffer vehicle that diverges while
    settling is reported with sim_dt named."""
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match=r"sim_dt = 0.002: must be in \(0, 0.00125\] s"):
        make("MonorailTrain-v0", sim_dt=0.002, ctrl_dt=0.01)
    stiff = {"coupler": {"second_slope_Npm": 4.0e9, "first_slope_Npm": 4.0e9, "draft_gear_damping_Nspm": 0.0,
                         "clearance_m": 0.0}}
    with pytest.raises(SimulationDiverged, match=r"sim_dt = 0.00125 s"):
        make("MonorailTrain-v0", sim_dt=0.00125, ctrl_dt=0.0025, vehicle_overrides=stiff)


def test_longer_episodes_need_a_matching_time_limit():
    env = gym.make("MonorailSingleCar-v0", episode_duration=30.0, max_episode_steps=3000)
    assert env.spec.max_episode_steps == 3000 and env.unwrapped._max_steps == 3000
