"""The per-step CMDP cost: ``info["cost"]`` is 1 exactly where the worst car's D2 in ``info["d2"]`` is
above ``d2_threshold``, the same in the minimal info, and ``SafetyGymnasiumStep`` returns it as the
third element of a six-tuple step with the env's own reward."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import monorail_env  # noqa: F401
from monorail_env.envs.wrappers import SafetyGymnasiumStep

#: Class C at 80 km/h on the single car: D2 between about 0.02 and 0.34 in the first 0.5 s of seed 1,
#: so a threshold of 0.15 leaves steps on both sides of it (checked below, so the test cannot pass
#: on an all-zero cost).
KW = {"episode_duration": 0.5, "track_class": "C", "d2_threshold": 0.15}


def _actions(env: gym.Env, n: int) -> list[np.ndarray]:
    rng = np.random.default_rng(5)
    return [rng.uniform(-0.5, 0.5, env.action_space.shape).astype(np.float32) for _ in range(n)]


def test_cost_is_one_where_the_worst_d2_is_above_the_threshold_and_the_same_in_the_minimal_info():
    full = gym.make("monorail_env:MonorailSingleCar-v1", **KW)
    minimal = gym.make("monorail_env:MonorailSingleCar-v1", info_level="minimal", **KW)
    full.reset(seed=1)
    minimal.reset(seed=1)
    costs = []
    for action in _actions(full, 50):
        *_, term_f, trunc_f, info = full.step(action)
        *_, term_m, trunc_m, info_min = minimal.step(action)
        expected = 1.0 if float(np.max(info["d2"])) > KW["d2_threshold"] else 0.0  # from the info's D2 alone
        assert info["cost"] == expected and type(info["cost"]) is float
        assert info_min["cost"] == info["cost"]
        # the cost is the train's, not the passive twin's (v1 steps one: its D2 differs)
        assert "baseline_d2" in info
        costs.append(info["cost"])
        if term_f or trunc_f:
            assert term_m or trunc_m
            break
    assert 0.0 in costs and 1.0 in costs, costs  # both sides of the threshold were seen


def test_safety_gymnasium_step_returns_the_cost_beside_the_envs_own_reward():
    plain = gym.make("monorail_env:MonorailSingleCar-v1", **KW)
    safe = SafetyGymnasiumStep(gym.make("monorail_env:MonorailSingleCar-v1", **KW))
    plain.reset(seed=1)
    obs, info = safe.reset(seed=1)
    assert "cost" not in info  # reset is Gymnasium's: no cost before a step
    seen = set()
    for action in _actions(plain, 20):
        o1, r1, te1, tr1, i1 = plain.step(action)
        out = safe.step(action)
        assert len(out) == 6
        o2, r2, cost, te2, tr2, i2 = out
        np.testing.assert_array_equal(o1, o2)
        assert (r1, te1, tr1) == (r2, te2, tr2)
        assert cost == i2["cost"] == i1["cost"]
        seen.add(cost)
    assert seen == {0.0, 1.0}


def test_safety_gymnasium_step_refuses_an_env_without_a_cost():
    env = SafetyGymnasiumStep(gym.make("CartPole-v1"))
    env.reset(seed=0)
    with pytest.raises(KeyError, match="info\\['cost'\\]"):
        env.step(0)


def test_a_diverged_step_costs_one():
    env = gym.make("monorail_env:MonorailSingleCar-v1", **KW).unwrapped
    env.reset(seed=1)
    _, _, terminated, _, info = env._diverged_step("a test's divergence", 10)  # the env's own path for one
    assert terminated and info["cost"] == 1.0 and np.isnan(info["d2"]).all()


def test_each_car_of_the_per_car_views_gets_its_own_cost():
    """``PerCarVecEnv`` (SB3) and the registered per-car VectorEnv put each car's CMDP cost beside its
    D2: 1 exactly where that car's D2 is above ``d2_threshold`` (read from the car's own info); class C
    at 80 km/h with a threshold of 0.15 gives steps on both sides (checked, so the test cannot pass on
    all-zero costs)."""
    from monorail_env.envs.per_car import PerCarVecEnv

    kw = {"episode_duration": 0.3, "track_class": "C", "d2_threshold": 0.15}
    venv = PerCarVecEnv([lambda: gym.make("monorail_env:MonorailTrain-v1", **kw)])
    venv.seed(1)
    venv.reset()
    rng = np.random.default_rng(5)
    seen = set()
    for _ in range(20):
        actions = rng.uniform(-0.5, 0.5, (venv.num_envs, *venv.action_space.shape)).astype(np.float32)
        _, _, dones, infos = venv.step(actions)
        for ci in infos:
            assert ci["cost"] == (1.0 if ci["d2"] > kw["d2_threshold"] else 0.0) and type(ci["cost"]) is float
            seen.add(ci["cost"])
        if dones.any():
            break
    assert seen == {0.0, 1.0}
    venv.close()
    vec = gym.make_vec("monorail_env:MonorailTrainPerCar-v1", num_envs=4, **kw)
    vec.reset(seed=1)
    seen = set()
    for _ in range(20):
        *_, infos = vec.step(rng.uniform(-0.5, 0.5, vec.action_space.shape).astype(np.float32))
        if "cost" in infos:
            assert np.array_equal(infos["cost"], np.where(infos["d2"] > 0.15, 1.0, 0.0))
            seen |= set(infos["cost"].tolist())
    assert seen == {0.0, 1.0}
    vec.close()


def test_a_car_whose_d2_is_not_finite_costs_one():
    from monorail_env.envs.reward import car_cost

    assert car_cost(float("nan"), 0.6) == 1.0 and car_cost(0.61, 0.6) == 1.0 and car_cost(0.59, 0.6) == 0.0
