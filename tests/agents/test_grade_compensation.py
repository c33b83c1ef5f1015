"""The law's compensation of a graded beam's quasi-static vertical reading
(``agents.classical.QuasiStaticVertical``) against the closed forms it stands for, and the law's
optional load schedule (``load_mass_exponent``)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import monorail_env  # noqa: F401  (registers the ids)
from monorail_env.agents.classical import REQUIRED_ENV_KWARGS, ClassicalPolicy, QuasiStaticVertical
from monorail_env.physics.simulator import VELOCITY_ESTIMATE_TAU_S

G = 9.81
LINE = "monorail_env:MonorailLine-v1"


def _line_env(window_start_m: float, gradients: bool = True, **kwargs):
    env = gym.make(LINE, comfort_baseline="none", route="reference", window_start_m=window_start_m,
                   load_cases=["AW0"], track_classes=[None], gradients=gradients, **REQUIRED_ENV_KWARGS, **kwargs)
    env.reset(seed=0)
    return env


def _estimates(env, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """(the env's vertical floor velocity estimates, the compensation's), step by step."""
    u = env.unwrapped
    comp = QuasiStaticVertical.for_env(env)
    assert comp is not None
    raw, predicted = [], []
    for _ in range(steps):
        env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        raw.append(u.simulator.floor_velocity_estimate()[:, :, 0].copy())
        predicted.append(comp.step().copy())
    return np.array(raw), np.array(predicted)


def test_on_a_constant_grade_the_estimate_carries_tau_g_cos_minus_one_and_the_law_takes_it_out() -> None:
    """On the straight +5.5 % climb out of station C (3 244 - 3 572 m), smooth beam: the env's leaky
    estimate settles at tau g (cos gamma - 1) = -0.030 m/s at every floor point (closed form), and
    the compensation predicts it within 3 %, so what the law reads is the body's own motion (nearly
    none here)."""
    env = _line_env(3330.0, episode_duration=8.0)
    raw, predicted = _estimates(env, 700)
    u = env.unwrapped
    head = float(u.simulator.car_position_m[0])
    tail = float(u.simulator.car_position_m[-1])
    assert 3244.0 + 10.0 < tail < head < 3572.5 - 10.0  # the whole train on the straight, constant grade
    assert u.route.grade(head) == pytest.approx(0.055)
    expected = VELOCITY_ESTIMATE_TAU_S * G * (math.cos(math.atan(0.055)) - 1.0)
    late_raw, late_pred = raw[-200:].mean(axis=0), predicted[-200:].mean(axis=0)
    np.testing.assert_allclose(late_raw, expected, rtol=0.05)
    np.testing.assert_allclose(late_pred, late_raw, rtol=0.03)
    env.close()


def test_through_a_crest_the_compensation_removes_most_of_the_false_velocity() -> None:
    """Over the crest at 900 m (+4.5 % to -2 %, R 3 000 m, about 78 km/h): the estimate swings by
    about tau v^2 / R = 0.3 m/s; less the compensation, the rest is under a fifth of it."""
    env = _line_env(700.0, episode_duration=14.0)
    raw, predicted = _estimates(env, 1300)
    v = float(np.mean(env.unwrapped.simulator.car_speed_mps))
    swing = VELOCITY_ESTIMATE_TAU_S * v**2 / 3000.0
    assert np.abs(raw).max() > 0.6 * swing
    assert np.abs(raw - predicted).max() < 0.2 * swing
    env.close()


def test_a_level_beam_gets_no_compensation_and_the_graded_one_changes_the_law_there_alone() -> None:
    """Level routes: no compensation (the law runs the code it ran before). A graded window: the
    law's actions differ from the uncompensated law's on the same observation."""
    env = _line_env(3330.0, gradients=False, episode_duration=0.5)
    assert QuasiStaticVertical.for_env(env) is None
    assert ClassicalPolicy(env, "modal_skyhook")._quasi_static is None
    env.close()
    graded = _line_env(3330.0, episode_duration=0.5)
    law = ClassicalPolicy(graded, "modal_skyhook")
    assert law._quasi_static is not None
    true_law = ClassicalPolicy(graded, "modal_skyhook", velocities="true")
    assert true_law._quasi_static is None  # exact velocities carry no accelerometer bias
    obs, *_ = graded.step(np.zeros(graded.action_space.shape, dtype=np.float32))
    uncompensated = ClassicalPolicy(graded, "modal_skyhook")
    uncompensated._quasi_static = None
    assert not np.array_equal(law.predict(obs)[0], uncompensated.predict(obs)[0])
    graded.close()


def test_the_load_schedule_scales_the_skyhook_gains_by_the_mass_ratio() -> None:
    """``load_mass_exponent`` p: every gain a speed schedule scales is multiplied by (m / m_AW0)^p, the
    ratio of the train's car-body masses at its load and empty (from the layout built at AW0, an
    independent path), and the floor ``c_min`` is left alone; a bad exponent is named."""
    from monorail_env.agents.classical import LOAD_SCHEDULE_EXPONENT, load_gains
    from monorail_env.vehicle.layout import build_layout

    env = gym.make("monorail_env:MonorailTrain-v1", load_case="AW3", **REQUIRED_ENV_KWARGS)
    env.reset(seed=0)
    sim = env.unwrapped.simulator
    empty = build_layout(sim.vehicle, sim.scenario.n_cars, "AW0")
    ratio = sum(c.body_mass_kg for c in sim.layout.cars) / sum(c.body_mass_kg for c in empty.cars)
    assert ratio > 1.5
    gains = load_gains()["modal_skyhook"]
    for p in (0.5, 1.0):
        scheduled = {g: {**v, LOAD_SCHEDULE_EXPONENT: p, "full_gain_speed_kmh": 0.0} for g, v in gains.items()}
        law = ClassicalPolicy(env, "modal_skyhook", gains=scheduled)
        out = law._scheduled_gains()
        for group, g in gains.items():
            assert out[group]["c_min"] == g["c_min"]
            for key in (k for k in g if k.startswith("c_") and k not in ("c_min", "c_passive")):
                assert out[group][key] == pytest.approx(g[key] * ratio**p, rel=1e-12), (group, key)
    bad = {g: {**v, LOAD_SCHEDULE_EXPONENT: -1.0} for g, v in gains.items()}
    with pytest.raises(ValueError, match="load_mass_exponent = -1.0"):
        ClassicalPolicy(env, "modal_skyhook", gains=bad)
    env.close()


def test_a_reused_law_reads_each_episodes_route_simulator_and_load() -> None:
    """One law over many resets of a line env (new routes, two load cases, so two simulators): after
    each ``reset`` its grade compensation, curve proximity and load ratio read the env's present
    simulator and beam, not the first episode's."""
    from monorail_env.agents.classical import load_mass_ratio

    env = gym.make(LINE, comfort_baseline="none", gradients=True, load_cases=["AW0", "AW3"], track_classes=["A"],
                   episode_duration=0.2, **REQUIRED_ENV_KWARGS)
    env.reset(seed=1)
    law = ClassicalPolicy(env, "modal_skyhook")
    ratios, routes = set(), set()
    for seed in range(2, 12):
        env.reset(seed=seed)
        law.reset()
        u = env.unwrapped
        assert law._quasi_static is not None and law._quasi_static._sim is u.simulator
        assert law._quasi_static._s is u.simulator.alignment.s_m
        assert law._curve is not None and law._curve._sim is u.simulator
        assert law._load_ratio == load_mass_ratio(u.simulator.layout)
        ratios.add(round(law._load_ratio, 6))
        routes.add(u.route.name)
        law.predict(env.step(np.zeros(env.action_space.shape, dtype=np.float32))[0])
    assert len(ratios) == 2 and len(routes) > 1
    env.close()
