"""The fully active action mode and ids (issue 29 §2): action 0 is the passive damper, the action is
the actuator's force, and the reward holds the actuators' electrical power at its documented weight."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from env_helpers import make

import monorail_env  # noqa: F401
from monorail_env import envs
from monorail_env.config import load_vehicle


def _episode(env, action, seed: int = 3) -> tuple[list[np.ndarray], dict]:
    obs, _ = env.reset(seed=seed)
    seen = [obs]
    while True:
        obs, _, terminated, truncated, info = env.step(action)
        seen.append(obs)
        if terminated or truncated:
            return seen, info


def test_action_zero_rides_as_the_passive_dampers_bit_for_bit():
    """With the actuator in parallel and at zero force the damper is the passive one exactly: the
    same observations and summary as action_mode="passive" on the same beam."""
    active = make("MonorailSingleCar-v1", action_mode="active", episode_duration=0.5, comfort_baseline="none")
    passive = make("MonorailSingleCar-v1", action_mode="passive", episode_duration=0.5, comfort_baseline="none")
    zero = np.zeros(active.action_space.shape, np.float32)
    obs_a, info_a = _episode(active, zero)
    obs_p, info_p = _episode(passive, zero)
    for a, p in zip(obs_a, obs_p, strict=True):
        np.testing.assert_array_equal(a, p)
    assert info_a["episode_summary"] == info_p["episode_summary"]
    assert not np.any(info_a["actuator_electric_power"]) and not np.any(info_a["actuator_force"])


def test_the_action_is_the_actuators_force_and_the_reward_holds_its_power():
    """Action a commands a * F_limit (N, the vehicle file's limits); info's electrical power is the
    step's mean (the kernel's energy integral over the step / ctrl_dt) and reward_energy is
    -actuator_power_weight * its sum / (n * 100 W), the documented term; the reward is the terms' fsum."""
    veh = load_vehicle()
    weight = 0.7
    env = make("MonorailSingleCar-v1", action_mode="active", actuator_power_weight=weight, episode_duration=0.3)
    env.reset(seed=4)
    sim = env.simulator
    ctrl = env._ctrl_idx
    limit = np.array([(veh.actuator.lateral if "lateral" in n else veh.actuator.vertical).force_limit_N
                      for n in env.action_names])
    np.testing.assert_array_equal(env.force_scale_N, limit)
    rng = np.random.default_rng(0)
    moved = 0.0
    for _ in range(20):
        action = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        before = sim.actuator_electric_energy_J[ctrl].copy()
        _, reward, _, _, info = env.step(action)
        np.testing.assert_allclose(info["commanded_actuator_force"], action * limit, rtol=1e-6)
        each_W = (sim.actuator_electric_energy_J[ctrl] - before) / env.dt
        np.testing.assert_allclose(info["actuator_electric_power"], each_W, rtol=1e-12, atol=1e-9)
        mean_W = float(np.sum(each_W))
        assert info["reward_energy"] == pytest.approx(-weight * mean_W / (len(ctrl) * 100.0), rel=1e-12, abs=1e-15)
        assert reward == math.fsum(info[k] for k in ("reward_comfort_vertical", "reward_comfort_lateral",
                                                     "reward_d2", "reward_energy", "reward_termination"))
        np.testing.assert_array_equal(info["actuator_force"], sim.actuator_force_N[ctrl])
        moved += abs(mean_W)
    assert moved > 0.0


def test_the_active_ids_are_the_v1_scenarios_with_the_actuators_and_the_semi_active_ids_are_unchanged():
    pairs = (("MonorailTrainActive-v1", "MonorailTrain-v1"), ("MonorailCurveActive-v1", "MonorailCurve-v1"))
    for active, semi in pairs:
        a, s = gym.spec(active).kwargs, gym.spec(semi).kwargs
        assert a == {**s, "action_mode": "active", "actuator_power_weight": envs.ACTUATOR_POWER_WEIGHT}
        assert s["action_mode"] == "passive_offset" and "actuator_power_weight" not in s
    env = make("MonorailSingleCar-v1", episode_duration=0.1)
    env.reset(seed=1)
    _, _, _, _, info = env.step(np.zeros(env.action_space.shape, np.float32))
    assert not any(k.startswith("actuator") for k in info)


def test_each_cars_actuator_power_term_averages_to_the_trains():
    """The per-car views' energy terms (reward.car_reward_terms) split the actuators' power by car; their
    mean is the train's term."""
    from monorail_env.envs.reward import car_reward_terms

    env = make("MonorailTrainActive-v1", n_cars=2, episode_duration=0.1, energy_weight=0.3)
    env.reset(seed=2)
    rng = np.random.default_rng(1)
    for _ in range(5):
        _, _, _, _, info = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        cars = car_reward_terms(env, info)
        assert np.any(info["actuator_electric_power"])
        np.testing.assert_allclose(cars["reward_energy"].mean(), info["reward_energy"], rtol=1e-12, atol=1e-15)


def test_a_bad_power_weight_is_refused_naming_it():
    with pytest.raises(ValueError, match="actuator_power_weight"):
        make("MonorailSingleCar-v1", action_mode="active", actuator_power_weight=-1.0)
