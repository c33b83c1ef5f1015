"""The D2 safety layer: its blend and hold by the formula, its passive action equal to the passive
damper in each action mode, bad settings refused by name, and ``guarded:`` controllers in evaluate."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import monorail_env  # noqa: F401
from monorail_env.agents.safety import D2Guard, checked_guard_settings, split_guarded

KW = {"episode_duration": 0.5, "track_class": "C", "load_case": "AW3", "observe_stabilizing_imbalance": True,
      "observe_damper_state": True}


def _env(**kw):
    return gym.make("monorail_env:MonorailTrain-v1", **{**KW, **kw})


def test_blend_follows_the_formula_and_holds_its_peak():
    env = _env(action_mode="passive_offset")
    obs, _ = env.reset(seed=1)
    guard = D2Guard(env, d2_on=0.4, d2_full=0.6, hold_s=0.025)  # the env steps 0.01 s: the hold is 2 steps
    s = env.unwrapped.observation_structure["stabilizing_imbalance"]
    bogie_car = guard._bogie_car

    def with_imbalance(values):
        o = obs.copy()
        o[s] = values
        return o

    first = np.where(bogie_car == 1, -0.55, 0.1)  # car 1 at 0.55 (its sign does not matter), the others low
    np.testing.assert_allclose(guard.blend(with_imbalance(first)), [0, 0.75, 0, 0][:guard._n_cars])
    low = np.full(len(bogie_car), 0.1)
    for _ in range(2):  # held for hold_s after the imbalance falls
        np.testing.assert_allclose(guard.blend(with_imbalance(low))[1], 0.75)
    assert guard.blend(with_imbalance(low))[1] == 0.0  # then released
    action = np.ones(len(env.unwrapped.action_names))
    guard.reset()
    out = guard.apply(with_imbalance(np.where(bogie_car == 0, 0.9, 0.0)), action)
    car = guard._action_car
    np.testing.assert_array_equal(out[car == 0], 0.0)  # fully passive: action 0 in passive_offset
    np.testing.assert_array_equal(out[car != 0], 1.0)


def test_force_mode_passive_action_commands_the_vehicle_files_passive_damper():
    """In force mode a fully passive guard commands each damper the hydraulic damper's force at its
    measured velocity, by the vehicle file's damping, blow-off and post-blow-off slope (the MR damper
    then realises what it can of it, with its own lag: force mode can only approximate passive)."""
    import yaml

    from monorail_env.resources import packaged_configs

    vehicle = yaml.safe_load((packaged_configs() / "vehicle" / "chongqing_line3.yaml").read_text())
    suspension = vehicle["secondary_suspension"]
    env = _env(action_mode="force")
    obs, _ = env.reset(seed=3)
    guard = D2Guard(env, 1e-9, 2e-9, 0.0)
    names = env.unwrapped.action_names
    lateral = np.array(["lateral" in n for n in names])
    value = {k: float(v) for k, v in suspension.items() if isinstance(v, str | int | float)
             and k.endswith(("_Nspm", "_N", "_ratio"))}  # PyYAML reads 1.2e4 (no exponent sign) as text
    c = np.where(lateral, value["lateral_damper_damping_Nspm"], value["vertical_damper_damping_Nspm"])
    blow = np.where(lateral, value["lateral_damper_blowoff_force_N"], value["vertical_damper_blowoff_force_N"])
    post = value["damper_post_blowoff_ratio"]
    scale = np.asarray(env.unwrapped.force_scale_N, dtype=float)
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(30):
        v = obs[env.unwrapped.observation_structure["damper_velocity"]].astype(float)
        action = guard.apply(obs, rng.uniform(-1, 1, len(names)))  # fully passive whatever the controller says
        magnitude = c * np.abs(v)
        magnitude = np.where(magnitude > blow, blow + post * (magnitude - blow), magnitude)
        want = -np.sign(v) * magnitude
        inside = np.abs(want) < 0.99 * scale
        obs, _, _, _, info = env.step(action)
        np.testing.assert_allclose(np.asarray(info["commanded_damper_force"])[inside], want[inside],
                                   rtol=1e-5, atol=1e-3)
        checked += int(inside.sum())
    assert checked > 100


@pytest.mark.parametrize(("spec", "match"), [
    ({"d2_on": 0.7, "d2_full": 0.6, "hold_s": 1.0}, "d2_guard.d2_full = 0.6"),
    ({"d2_on": 0.0, "d2_full": 0.6, "hold_s": 1.0}, "d2_guard.d2_on = 0.0"),
    ({"d2_on": 0.4, "d2_full": 0.6, "hold_s": -1.0}, "d2_guard.hold_s = -1.0"),
    ({"d2_on": 0.4, "d2_full": 0.6}, "exactly the keys"),
])
def test_bad_guard_settings_are_refused_by_name(spec, match):
    with pytest.raises(ValueError, match=match):
        checked_guard_settings(spec)


def test_the_guard_needs_its_sensor_and_a_known_action_mode():
    with pytest.raises(ValueError, match="observe_stabilizing_imbalance=True"):
        D2Guard(gym.make("monorail_env:MonorailTrain-v1", episode_duration=0.5), 0.4, 0.6, 1.0)
    with pytest.raises(ValueError, match="action_mode = 'current'"):
        D2Guard(_env(action_mode="current"), 0.4, 0.6, 1.0)
    with pytest.raises(ValueError, match="guard a controller that acts"):
        split_guarded("guarded:passive")
    assert split_guarded("guarded:ppo:default") == ("ppo:default", True)


def test_an_always_passive_guard_makes_a_passive_offset_policy_ride_as_passive(tmp_path, monkeypatch):
    """``guarded:ppo:default`` (a passive-offset policy) with a guard that is fully on at any imbalance
    rides as passive: the same Sperling indices and D2 as the ``passive`` controller on the same beam,
    where the policy alone does not. (A force-mode controller cannot be made passive this way: the MR
    damper tracks the passive force with its lag, test above.)"""
    from monorail_env.agents.evaluate import Scenario, run_episode

    settings = tmp_path / "safety.yaml"
    settings.write_text("d2_guard: {d2_on: 1.0e-9, d2_full: 2.0e-9, hold_s: 0.0}\n")
    monkeypatch.setenv("MONORAIL_SAFETY_FILE", str(settings))
    sc = Scenario("MonorailTrain-v1", 80.0, "B", "AW0")
    guarded = run_episode("guarded:ppo:default", sc, seed=5, duration_s=2.0)["rows"]
    passive = run_episode("passive", sc, seed=5, duration_s=2.0)["rows"]
    alone = run_episode("ppo:default", sc, seed=5, duration_s=2.0)["rows"]
    assert [r["controller"] for r in guarded] == ["guarded:ppo:default"] * len(guarded)
    for key in ("sperling_lateral", "sperling_vertical", "d2_max"):
        got, want = [r[key] for r in guarded], [r[key] for r in passive]
        np.testing.assert_allclose(got, want, rtol=3e-3, err_msg=key)  # passive_offset 0 vs the passive mode
    assert not np.allclose([r["sperling_lateral"] for r in alone], [r["sperling_lateral"] for r in passive],
                           rtol=1e-2)  # the policy alone rides several per cent apart from passive
