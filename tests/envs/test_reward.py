"""``envs.reward``, the one declaration of the reward: each term against a hand computation of its
documented formula (from a step's ``info`` and from made-up values), the same formula on arrays of
cars as on one train, the cars' terms averaging to the train's, and a diverged step."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from env_helpers import make
from scipy.optimize import brentq

from monorail_env.envs.per_car import car_rewards
from monorail_env.envs.reward import (
    REWARD_TERMS,
    car_reward_terms,
    d2_penalty,
    diverged_reward,
    reward_terms,
    termination_term,
    train_reward,
)
from monorail_env.metrics import sperling_from_weighted_rms

#: The weighted mean square (m^2/s^4) of Sperling index 2.5 in the filter form W = (2 (100 a_rms)^2)^(1/6.67),
#: solved by hand: a_rms^2 = 2.5^6.67 / (2 * 100^2).
MEAN_SQUARE_AT_W25 = 2.5**6.67 / 2.0e4


def _weights(**kw: float) -> SimpleNamespace:
    base = {"comfort_weight_vertical": 1.0, "comfort_weight_lateral": 1.0, "d2_weight": 1.0, "d2_threshold": 0.6,
            "d2_excess_weight": 0.0, "d2_excess_power": 1.0, "energy_weight": 0.0}
    return SimpleNamespace(**{**base, **kw})


def test_the_reference_mean_square_is_sperling_2_5():
    assert sperling_from_weighted_rms(math.sqrt(MEAN_SQUARE_AT_W25)) == pytest.approx(2.5, rel=1e-12)
    rms = brentq(lambda r: sperling_from_weighted_rms(r) - 2.5, 1e-4, 10.0, xtol=1e-15)
    assert rms**2 == pytest.approx(MEAN_SQUARE_AT_W25, rel=1e-12)


def test_each_term_is_its_closed_form():
    w = _weights(comfort_weight_vertical=2.0, comfort_weight_lateral=4.0, d2_weight=3.0, energy_weight=0.5)
    # a vertical mean square at W = 2.5 costs one unit per unit of weight; a lateral one at W = 2 costs (2/2.5)^6.67
    lateral = 2.0**6.67 / 2.0e4
    eps = 1e-3  # D2 just above the threshold: ((D2 - 0.6) / (0.8 - 0.6))^2
    terms = reward_terms(w, MEAN_SQUARE_AT_W25, lateral, 0.6 + eps, None, 250.0, 5, -7.0)
    assert list(terms) == list(REWARD_TERMS)
    assert terms["reward_comfort_vertical"] == pytest.approx(-2.0, rel=1e-12)
    assert terms["reward_comfort_lateral"] == pytest.approx(-4.0 * (2.0 / 2.5) ** 6.67, rel=1e-12)
    assert terms["reward_d2"] == pytest.approx(-3.0 * (eps / 0.2) ** 2, rel=1e-9)
    assert terms["reward_energy"] == pytest.approx(-0.5 * 250.0 / (5 * 100.0), rel=1e-15)
    assert terms["reward_termination"] == -7.0
    # at or below the threshold no D2 cost; 1 unit at the 0.8 limit, 4 at lift-off
    assert [d2_penalty(x, 0.6) for x in (0.3, 0.6)] == [0.0, 0.0]
    assert d2_penalty(0.8, 0.6) == pytest.approx(1.0, rel=1e-12) and d2_penalty(1.0, 0.6) == pytest.approx(4.0)
    # the D2 excess over the passive twin: power 1 only raising D2 costs; power p the signed difference of p-th powers
    e = _weights(d2_weight=0.0, d2_excess_weight=5.0)
    assert reward_terms(e, 0.0, 0.0, 0.7, 0.65, 0.0, 1, 0.0)["reward_d2"] == pytest.approx(-5.0 * 0.05, rel=1e-12)
    assert reward_terms(e, 0.0, 0.0, 0.6, 0.65, 0.0, 1, 0.0)["reward_d2"] == 0.0
    e.d2_excess_power = 6.0
    want = -5.0 * (0.8 / 6.0) * ((0.6 / 0.8) ** 6 - (0.65 / 0.8) ** 6)
    assert reward_terms(e, 0.0, 0.0, 0.6, 0.65, 0.0, 1, 0.0)["reward_d2"] == pytest.approx(want, rel=1e-12)
    assert want > 0.0
    assert termination_term(10.0, True, 7) == -70.0 and termination_term(10.0, False, 7) == 0.0


def test_the_formula_on_arrays_of_cars_is_the_formula_on_each_car_bit_for_bit():
    rng = np.random.default_rng(3)
    for power in (1.0, 6.0):
        w = _weights(comfort_weight_lateral=4.0, d2_threshold=0.3, d2_excess_weight=2.0, d2_excess_power=power,
                     energy_weight=0.7)
        v, lat = rng.normal(0.0, 0.02, 4), rng.normal(0.0, 0.01, 4)
        d2, twin, p = rng.uniform(0.0, 1.0, 4), rng.uniform(0.0, 1.0, 4), rng.uniform(0.0, 900.0, 4)
        cars = reward_terms(w, v, lat, d2, twin, p, 6, -3.0)
        for c in range(4):
            one = reward_terms(w, float(v[c]), float(lat[c]), float(d2[c]), float(twin[c]), float(p[c]), 6, -3.0)
            each = [float(np.broadcast_to(cars[k], 4)[c]) for k in REWARD_TERMS]
            assert each == [float(one[k]) for k in REWARD_TERMS]


def test_train_reward_is_the_terms_of_the_means_and_their_correctly_rounded_sum():
    w = _weights(d2_excess_weight=1.5, energy_weight=0.2)
    reward, terms = train_reward(w, 0.12, -0.03, 12, 0.7, 0.62, 800.0, 24, 0.0)
    assert terms == reward_terms(w, 0.12 / 12, -0.03 / 12, 0.7, 0.62, 800.0, 24, 0.0)
    assert reward == math.fsum(terms.values()) and all(type(t) is float for t in terms.values())
    reward, terms = diverged_reward(-40.0)
    assert reward == -40.0 and terms == {**dict.fromkeys(REWARD_TERMS, 0.0), "reward_termination": -40.0}


def test_a_steps_terms_follow_from_its_info_and_the_cars_average_to_the_train():
    """On the four-car v1 train (passive twin) every term from the step's ``info`` by hand, and the
    cars' comfort and energy terms averaging to the train's (the train adds its twelve channels in
    turn, the cars three each: equal within 1e-12); the train's D2 term is its worst car's."""
    env = make("MonorailTrain-v1", episode_duration=0.1, d2_threshold=0.05, energy_weight=0.3)
    env.reset(seed=2)
    rng = np.random.default_rng(1)
    seen_d2 = False
    for _ in range(8):
        _, reward, _, _, info = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        excess = info["weighted_acceleration_ms"] - info["baseline_weighted_acceleration_ms"]
        assert info["reward_comfort_vertical"] == pytest.approx(-excess[:, :, 0].mean() / MEAN_SQUARE_AT_W25,
                                                                rel=1e-10, abs=1e-15)
        assert info["reward_comfort_lateral"] == pytest.approx(-4.0 * excess[:, :, 1].mean() / MEAN_SQUARE_AT_W25,
                                                               rel=1e-10, abs=1e-15)
        d2 = float(np.max(info["d2"]))
        assert info["reward_d2"] == pytest.approx(-(max(0.0, d2 - 0.05) / 0.75) ** 2, rel=1e-12, abs=1e-15)
        assert info["reward_energy"] == pytest.approx(-0.3 * np.sum(info["damper_power"]) / (24 * 100.0), rel=1e-12)
        assert reward == math.fsum(info[k] for k in REWARD_TERMS)

        cars = car_reward_terms(env, info)
        for term in ("reward_comfort_vertical", "reward_comfort_lateral", "reward_energy"):
            assert cars[term].shape == (4,)
            np.testing.assert_allclose(cars[term].mean(), info[term], rtol=1e-12, atol=1e-15, err_msg=term)
        assert cars["reward_termination"] == info["reward_termination"]
        assert info["reward_d2"] == cars["reward_d2"].min()  # the same worst D2, through the same formula
        seen_d2 |= bool((cars["reward_d2"] < 0.0).any())
        total = sum(cars[k] for k in REWARD_TERMS)
        np.testing.assert_array_equal(car_rewards(env, info), total)
    assert seen_d2  # the low threshold put some car's D2 above it


def test_each_cars_d2_excess_is_over_its_own_twin():
    env = make("MonorailTrain-v1", n_cars=2, episode_duration=0.05, d2_weight=0.0, d2_excess_weight=4.0)
    env.reset(seed=4)
    _, _, _, _, info = env.step(np.ones(env.action_space.shape, np.float32))
    cars = car_reward_terms(env, info)
    want = [-4.0 * max(0.0, float(a) - float(b)) for a, b in zip(info["d2"], info["baseline_d2"], strict=True)]
    np.testing.assert_allclose(cars["reward_d2"], want, rtol=1e-12, atol=1e-15)
    train = -4.0 * max(0.0, float(np.max(info["d2"])) - float(np.max(info["baseline_d2"])))
    assert info["reward_d2"] == pytest.approx(train, rel=1e-12, abs=1e-15)


def test_a_diverged_step_gives_every_car_the_termination_term_alone():
    env = make("MonorailTrain-v1", n_cars=2, episode_duration=0.05)
    env.reset(seed=1)
    _, reward, terminated, _, info = env._diverged_step("a test's divergence", 4)
    assert terminated and reward == info["reward_termination"] == -40.0
    cars = car_reward_terms(env, info)
    for term in REWARD_TERMS[:-1]:
        np.testing.assert_array_equal(cars[term], [0.0, 0.0])
    np.testing.assert_array_equal(car_rewards(env, info), [-40.0, -40.0])
