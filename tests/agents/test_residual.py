"""The residual wrapper: a zero residual reproduces the classical law exactly; the residual adds
scaled and clipped; an SB3 policy trained through it is bound to a raw env for evaluation."""

from __future__ import annotations

import copy
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import monorail_env
from monorail_env.agents.classical import REQUIRED_ENV_KWARGS, ClassicalPolicy
from monorail_env.agents.residual import ResidualWrapper


def _env():
    return gym.make("monorail_env:MonorailSingleCar-v0", track_class="B", episode_duration=1.0,
                    max_episode_steps=100, **REQUIRED_ENV_KWARGS)


def test_zero_residual_is_the_classical_law():
    wrapped = ResidualWrapper(_env(), law="skyhook", residual_scale=0.5)
    reference = _env()
    obs_w, _ = wrapped.reset(seed=5)
    obs_r, _ = reference.reset(seed=5)
    law = ClassicalPolicy(reference, "skyhook")
    for _ in range(30):
        obs_w, *_ = wrapped.step(np.zeros(wrapped.action_space.shape))
        obs_r, *_ = reference.step(law.predict(obs_r)[0])
    np.testing.assert_array_equal(obs_w, obs_r)


def test_residual_is_scaled_and_clipped():
    wrapped = ResidualWrapper(_env(), law="skyhook", residual_scale=0.25)
    obs, _ = wrapped.reset(seed=1)
    base = copy.deepcopy(wrapped.base).predict(obs)[0]  # the law integrates roll rate: keep its state
    combined = wrapped.combined_action(obs, np.full(base.shape, 3.0))  # residual clipped to 1 first
    np.testing.assert_allclose(combined, np.clip(base + 0.25, -1, 1), rtol=1e-6)
    with pytest.raises(ValueError, match="residual_scale = 5"):
        ResidualWrapper(_env(), residual_scale=5)


def test_residual_on_the_lateral_dampers_only():
    env = _env()
    wrapped = ResidualWrapper(env, law="modal_skyhook", residual_scale=0.5, residual_dampers="lateral")
    names = env.unwrapped.action_names
    lateral = np.array(["lateral" in n for n in names])
    assert wrapped.action_space.shape == (int(lateral.sum()),)
    obs, _ = wrapped.reset(seed=2)
    base = copy.deepcopy(wrapped.base).predict(obs)[0]
    combined = wrapped.combined_action(obs, np.full(wrapped.action_space.shape, 0.2))
    np.testing.assert_allclose(combined[lateral], np.clip(base[lateral] + 0.1, -1, 1), rtol=1e-6)
    np.testing.assert_array_equal(combined[~lateral], base[~lateral])  # the law alone on the others
    with pytest.raises(ValueError, match="residual_dampers = 'roll'"):
        ResidualWrapper(_env(), residual_dampers="roll")


# --- one agent per car correcting the law (PerCarVecEnv's action base, per_car.residual) ---------------

PER_CAR_KWARGS = {**REQUIRED_ENV_KWARGS, "episode_duration": 0.3, "track_class": "B"}


def _train_env():
    return gym.make("monorail_env:MonorailTrain-v1", **PER_CAR_KWARGS)


def _per_car_venv(residual: dict):
    from monorail_env.agents.train import per_car_options
    from monorail_env.envs.per_car import PerCarVecEnv

    return PerCarVecEnv([_train_env], **per_car_options({"residual": residual}))


def test_per_car_zero_residual_is_the_law_across_episodes():
    """Zero residuals on every car ride exactly as the law on a plain env, through an episode's end
    (the law started afresh with the new episode, as a fresh ClassicalPolicy is)."""
    venv = _per_car_venv({"law": "modal_skyhook"})
    venv.seed(11)
    obs = venv.reset()
    reference = _train_env()
    ref_obs, _ = reference.reset(seed=11)
    law = ClassicalPolicy(reference, "modal_skyhook")
    zero = np.zeros((venv.num_envs, *venv.action_space.shape), np.float32)
    ended = 0
    for _ in range(45):  # the 0.3 s episode is 30 steps: one end on the way, then 15 steps of the next
        obs, _, dones, _ = venv.step(zero)
        ref_obs, _, terminated, truncated, _ = reference.step(law.predict(ref_obs)[0])
        assert bool(dones[0]) == (terminated or truncated)
        if terminated or truncated:
            ended += 1
            ref_obs, _ = reference.reset()  # the vec env resets unseeded too: the same next beam
            law = ClassicalPolicy(reference, "modal_skyhook")
        np.testing.assert_array_equal(obs, venv.slices[0].split_obs(ref_obs))
    assert ended == 1


def test_per_car_residual_adds_each_cars_scaled_action_on_its_own_dampers():
    venv = _per_car_venv({"law": "modal_skyhook", "residual_scale": 0.25})
    venv.seed(3)
    venv.reset()
    base = venv._bases[0]
    law_action = copy.deepcopy(base.base).predict(venv._train_obs[0])[0]  # the law's filters keep their state
    rng = np.random.default_rng(0)
    cars = rng.uniform(-2.0, 2.0, (1, venv.n_cars, venv.action_space.shape[0])).astype(np.float32)
    got = venv.train_actions(cars)[0]
    expected = np.clip(law_action + 0.25 * venv.slices[0].join_actions(np.clip(cars[0], -1, 1)), -1, 1)
    np.testing.assert_allclose(got, expected, rtol=1e-6, atol=1e-7)
    assert not np.allclose(got, law_action)


@pytest.mark.parametrize(("residual", "match"), [
    ({"law": "modal_skyhook", "scale": 0.5}, r"per_car.residual\['scale'\]: unknown key"),
    ({"residual_scale": 0.5}, "needs 'law'"),
    ({"law": "modal_skyhook", "residual_scale": 3.0}, "residual_scale = 3.0"),
    ({"law": "sky"}, "law = 'sky'"),
    ("modal_skyhook", "expected a mapping"),
])
def test_per_car_residual_refuses_bad_options_by_name(residual, match):
    with pytest.raises(ValueError, match=match):
        _per_car_venv(residual)


def test_a_per_car_residual_policy_evaluates_as_law_plus_its_cars_actions(tmp_path):
    """A run folder of a per-car residual policy (as ``monorail train`` writes it) loads as an
    ``SB3Policy`` whose action on a plain env is the law's plus the scaled per-car model actions."""
    import json

    from stable_baselines3 import PPO

    from monorail_env.agents.train import SB3Policy

    residual = {"law": "modal_skyhook", "residual_scale": 0.5}
    venv = _per_car_venv(residual)
    model = PPO("MlpPolicy", venv, seed=0, n_steps=16, batch_size=16, device="cpu",
                policy_kwargs={"log_std_init": 0.0})
    with torch_no_grad():
        model.policy.action_net.bias.fill_(0.3)  # a residual that is clearly not zero
    model.save(tmp_path / "model.zip")
    (tmp_path / "env_kwargs.json").write_text(json.dumps(
        {"env_id": "MonorailTrain-v1", "env_kwargs": PER_CAR_KWARGS, "per_car": {"residual": residual}}))
    policy = SB3Policy(tmp_path)
    env = _train_env()
    obs, _ = env.reset(seed=4)
    policy.bind(env)
    law = ClassicalPolicy(env, "modal_skyhook")
    for _ in range(3):
        action = policy.predict(obs)[0]
        cars = model.predict(policy._slices.split_obs(obs), deterministic=True)[0]
        expected = np.clip(law.predict(obs)[0] + 0.5 * policy._slices.join_actions(np.clip(cars, -1, 1)), -1, 1)
        np.testing.assert_allclose(action, expected, rtol=1e-6, atol=1e-7)
        obs, *_ = env.step(action)


def torch_no_grad():
    import torch

    return torch.no_grad()


def test_per_car_composite_law_on_lateral_dampers_agents_on_vertical():
    """``law_dampers: lateral`` with ``residual_dampers: vertical`` (scale 1), in passive_offset mode:
    each car's lateral dampers get the law's action alone, its vertical dampers the agent's alone
    (the law's vertical action and the agent's lateral outputs unused); in force mode, where 0 is not
    the passive damper, a law on some dampers only is refused."""
    from monorail_env.agents.train import per_car_options
    from monorail_env.envs.per_car import PerCarVecEnv

    kwargs = {**PER_CAR_KWARGS, "action_mode": "passive_offset"}
    residual = {"law": "modal_skyhook", "residual_scale": 1.0, "law_dampers": "lateral",
                "residual_dampers": "vertical"}
    venv = PerCarVecEnv([lambda: gym.make("monorail_env:MonorailTrain-v1", **kwargs)],
                        **per_car_options({"residual": residual}))
    venv.seed(8)
    venv.reset()
    base = venv._bases[0]
    law_action = copy.deepcopy(base.base).predict(venv._train_obs[0])[0]
    cars = np.random.default_rng(1).uniform(-0.9, 0.9, (1, venv.n_cars, venv.action_space.shape[0])).astype(np.float32)
    got = venv.train_actions(cars)[0]
    joined = venv.slices[0].join_actions(cars[0])
    lateral = np.array(["lateral" in n for n in venv.trains[0].action_names])
    np.testing.assert_allclose(got[lateral], law_action[lateral], rtol=1e-6)
    np.testing.assert_allclose(got[~lateral], joined[~lateral], rtol=1e-6)
    assert not np.allclose(law_action[~lateral], joined[~lateral])
    with pytest.raises(ValueError, match="law_dampers = 'lateral': needs an action mode"):
        _per_car_venv({"law": "modal_skyhook", "law_dampers": "lateral"})  # force mode


# --- the gate: the residual dampers handed back to the law at low speed and near curves ----------------

GATE_KWARGS = {**PER_CAR_KWARGS, "action_mode": "passive_offset", "speed_kmh": 36.0}
COMPOSITE = {"law": "modal_skyhook", "residual_scale": 1.0, "law_dampers": "lateral", "residual_dampers": "vertical"}


def _gate_env(env_id: str = "MonorailTrain-v1", load_case: str = "AW0"):
    return gym.make(f"monorail_env:{env_id}", **GATE_KWARGS, load_case=load_case)


def _speed_kmh(env) -> float:
    """The train's mean speed (km/h) from the simulator's car outputs, read here independently."""
    from monorail_env.physics.kernel import CO_V

    return 3.6 * float(np.mean(np.abs(env.unwrapped.simulator.outputs["car_out"][:, CO_V])))


def _ride(gate, env_id: str = "MonorailTrain-v1", steps: int = 8, seed: int = 6, load_case: str = "AW0"):
    """(combined actions, the law's own actions, residuals, speeds (km/h)) of the composite with ``gate``
    stepped on one env, the law a separately made ClassicalPolicy on the same observations."""
    from monorail_env.agents.residual import LawResidual

    env = _gate_env(env_id, load_case)
    obs, _ = env.reset(seed=seed)
    combiner = LawResidual(env, full_width=True, gate=gate, **COMPOSITE)
    law = ClassicalPolicy(env, "modal_skyhook")
    rng = np.random.default_rng(seed)
    out: list[list[np.ndarray]] = [[], [], [], []]
    for _ in range(steps):
        residual = rng.uniform(-0.9, 0.9, len(env.unwrapped.action_names))
        speed = _speed_kmh(env)
        action = combiner.combined_action(obs, residual)
        for row, value in zip(out, (action, law.predict(obs)[0], residual, speed), strict=True):
            row.append(value)
        obs, *_ = env.step(action)
    return tuple(np.array(row) for row in out)


def _lateral() -> np.ndarray:
    return np.array(["lateral" in n for n in _gate_env().unwrapped.action_names])


def test_a_gate_closed_by_speed_is_the_law_on_every_damper():
    """v_on above any speed of the episode: the law's own action on every damper, step after step
    (the ungated composite differs there: the residual on the vertical dampers)."""
    action, law, _, speed = _ride({"speed_kmh": [100.0, 200.0]})
    assert speed.max() < 100.0
    np.testing.assert_array_equal(action, law)
    ungated, law_ungated, *_ = _ride(None)
    assert not np.allclose(ungated[:, ~_lateral()], law_ungated[:, ~_lateral()])


def test_a_gate_that_is_always_open_is_the_ungated_composite():
    """No gate, an empty gate and a gate of weight 1 throughout (speed above v_on, a straight track
    with the curve term on) give the same actions, bit for bit."""
    reference = _ride(None)[0]
    for gate in ({}, {"speed_kmh": [0.0, 10.0], "curves": True, "curve_lead_m": 10.0, "curve_hold_s": 6.0}):
        np.testing.assert_array_equal(_ride(gate)[0], reference)


def test_a_gate_between_its_speeds_blends_the_residual_dampers_with_the_law():
    """At a speed between v_off and v_on, with weight g = (v - v_off) / (v_on - v_off): the vertical
    dampers get g * (the residual, the composite's action there) + (1 - g) * the law's, the lateral
    dampers the law's."""
    action, law, residual, speed = _ride({"speed_kmh": [20.0, 60.0]})
    g = (speed - 20.0) / 40.0
    assert np.all((g > 0.2) & (g < 0.8))
    vertical = ~_lateral()
    expected = g[:, None] * np.clip(residual[:, vertical], -1, 1) + (1 - g[:, None]) * law[:, vertical]
    np.testing.assert_allclose(action[:, vertical], expected, rtol=1e-6, atol=1e-7)
    np.testing.assert_array_equal(action[:, ~vertical], law[:, ~vertical])


def test_the_curve_term_hands_a_car_on_a_curve_to_the_law():
    """With the curve ahead of every car (a lead longer than the route's approach), the curve term
    closes the gate from the first step on the R100 route; on the straight it leaves it open."""
    gate = {"curves": True, "curve_lead_m": 5000.0, "curve_hold_s": 0.0}
    action, law, *_ = _ride(gate, "MonorailCurve-v1", steps=3)
    np.testing.assert_array_equal(action, law)
    np.testing.assert_array_equal(_ride(gate, steps=3)[0], _ride(None, steps=3)[0])


def test_a_curve_radius_threshold_counts_only_the_tighter_curves():
    """``curve_radius_below_m``: the R100 route's curve (radius 100 m) ahead of every car closes the gate
    when the threshold is 150 m and leaves it open (the ungated composite) when it is 50 m."""
    lead = {"curves": True, "curve_lead_m": 5000.0}
    action, law, *_ = _ride({**lead, "curve_radius_below_m": 150.0}, "MonorailCurve-v1", steps=3)
    np.testing.assert_array_equal(action, law)
    open_gate = _ride({**lead, "curve_radius_below_m": 50.0}, "MonorailCurve-v1", steps=3)[0]
    np.testing.assert_array_equal(open_gate, _ride(None, "MonorailCurve-v1", steps=3)[0])
    assert not np.allclose(open_gate, law)


def _car_of_action(env) -> np.ndarray:
    """The car of each controlled damper, read from its name here (``names.parse_damper_name``)."""
    from monorail_env.names import parse_damper_name

    return np.array([parse_damper_name(n).car for n in env.unwrapped.action_names])


@pytest.mark.parametrize("load_case", ["AW3", "AW1"])
def test_the_load_term_blends_each_car_by_its_payload(load_case):
    """``load_weight: [w_empty, w_crush]``: each car's vertical dampers get g_c * residual + (1 - g_c) *
    the law's, with g_c = w_empty + (w_crush - w_empty) * passengers / crush passengers, the counts
    taken from the vehicle file here (head cars 34 seats of 211 at crush, middle cars 40 of 230: AW1's
    weight differs by car); the lateral dampers stay the law's."""
    import yaml

    body = yaml.safe_load(Path(monorail_env.__file__).parent.joinpath(
        "configs/vehicle/chongqing_line3.yaml").read_text())["car_body"]
    env = _gate_env(load_case=load_case)
    variants = [car.variant for car in env.unwrapped.simulator.layout.cars]
    fraction = np.array([1.0 if load_case == "AW3" else body[v]["seats"] / body[v]["passengers_aw3"]
                         for v in variants])
    cars = _car_of_action(env)
    env.close()
    g_car = 0.9 + (0.2 - 0.9) * fraction
    action, law, residual, _ = _ride({"load_weight": [0.9, 0.2]}, load_case=load_case)
    g = g_car[cars]
    vertical = ~_lateral()
    expected = g[vertical] * np.clip(residual[:, vertical], -1, 1) + (1 - g[vertical]) * law[:, vertical]
    np.testing.assert_allclose(action[:, vertical], expected, rtol=1e-6, atol=1e-7)
    np.testing.assert_array_equal(action[:, ~vertical], law[:, ~vertical])
    if load_case == "AW1":
        assert len(set(np.round(g_car, 6))) == 2  # head and middle cars weighted apart


def test_the_load_term_leaves_an_empty_train_to_its_learned_part():
    """``load_weight: [1, w]`` on an empty train (AW0) is the ungated composite, bit for bit; at crush load
    ``[1, 0]`` is the law on every damper."""
    np.testing.assert_array_equal(_ride({"load_weight": [1.0, 0.0]})[0], _ride(None)[0])
    action, law, *_ = _ride({"load_weight": [1.0, 0.0]}, load_case="AW3")
    np.testing.assert_array_equal(action, law)


def test_a_reset_to_another_load_case_reads_the_payload_again():
    """One env reset from AW0 to AW3 (a reset option, as the line's windows draw loads): the gate's
    weight follows, 1 empty and w_crush at crush load, once the combiner is reset after the env."""
    from monorail_env.agents.residual import LawResidual

    env = _gate_env()
    obs, _ = env.reset(seed=6)
    combiner = LawResidual(env, full_width=True, gate={"load_weight": [1.0, 0.25]}, **COMPOSITE)
    residual = np.zeros(len(env.unwrapped.action_names))
    combiner.combined_action(obs, residual)
    np.testing.assert_array_equal(combiner.gate_weight, 1.0)
    obs, _ = env.reset(seed=6, options={"load_case": "AW3"})
    combiner.reset()
    combiner.combined_action(obs, residual)
    np.testing.assert_array_equal(combiner.gate_weight, 0.25)
    env.close()


def test_the_load_term_fades_with_speed_between_its_two_speeds():
    """``load_speed_kmh: [v_full, v_none]`` at crush load (p = 1): g = 1 - s * (1 - w_crush) with
    s = (v_none - v) / (v_none - v_full) at the train's speed v (36 km/h here, read independently);
    a band below the episode's speeds is the ungated composite, one above it the load term alone."""
    gate = {"load_weight": [1.0, 0.2], "load_speed_kmh": [20.0, 60.0]}
    action, law, residual, speed = _ride(gate, load_case="AW3")
    share = (60.0 - speed) / 40.0
    assert np.all((share > 0.2) & (share < 0.8))
    g = 1.0 - share * (1.0 - 0.2)
    vertical = ~_lateral()
    expected = g[:, None] * np.clip(residual[:, vertical], -1, 1) + (1 - g[:, None]) * law[:, vertical]
    np.testing.assert_allclose(action[:, vertical], expected, rtol=1e-6, atol=1e-7)
    np.testing.assert_array_equal(action[:, ~vertical], law[:, ~vertical])
    below = {"load_weight": [1.0, 0.2], "load_speed_kmh": [5.0, 10.0]}
    np.testing.assert_array_equal(_ride(below, load_case="AW3")[0], _ride(None, load_case="AW3")[0])
    above = {"load_weight": [1.0, 0.2], "load_speed_kmh": [100.0, 200.0]}
    unbanded = _ride({"load_weight": [1.0, 0.2]}, load_case="AW3")[0]
    np.testing.assert_array_equal(_ride(above, load_case="AW3")[0], unbanded)


@pytest.mark.parametrize(("gate", "match"), [
    ({"load_speed_kmh": [65.0, 75.0]}, r"gate.load_speed_kmh = \[65.0, 75.0\]: allowed only with load_weight"),
    ({"load_weight": [1.0, 0.5], "load_speed_kmh": [75.0, 65.0]},
     r"gate.load_speed_kmh = \[75.0, 65.0\]: v_full must be below v_none"),
    ({"load_weight": [1.0, 0.5], "load_speed_kmh": 70.0}, r"gate.load_speed_kmh = 70.0: expected \[v_full, v_none\]"),
    ({"load_weight": [1.0, 0.5], "load_speed_kmh": [-1.0, 70.0]}, "gate.load_speed_kmh = -1.0: must be a finite"),
    ({"load_weight": [1.0, 1.5]},
     r"gate.load_weight = \[1.0, 1.5\]: expected \[w_empty, w_crush\], each a number in \[0, 1\]"),
    ({"load_weight": [0.5]}, r"gate.load_weight = \[0.5\]: expected \[w_empty, w_crush\]"),
    ({"load_weight": "half"}, "gate.load_weight = 'half': expected"),
    ({"load_weight": [float("nan"), 1.0]}, r"gate.load_weight = \[nan, 1.0\]: expected"),
    ({"load_weight": [True, 0.5]}, r"gate.load_weight = \[True, 0.5\]: expected"),
    ({"curves": True, "curve_radius_below_m": 0.0}, "gate.curve_radius_below_m = 0.0: must be a radius > 0"),
    ({"curve_radius_below_m": 250.0}, "gate.curve_radius_below_m = 250.0: allowed only with curves: true"),
    ({"speed": [20, 40]}, r"gate\['speed'\]: unknown key"),
    ({"speed_kmh": [40.0, 25.0]}, r"gate.speed_kmh = \[40.0, 25.0\]: v_off must be below v_on"),
    ({"speed_kmh": [30.0, 30.0]}, "gate.speed_kmh = .*v_off must be below v_on"),
    ({"speed_kmh": 30.0}, r"gate.speed_kmh = 30.0: expected \[v_off, v_on\]"),
    ({"speed_kmh": [-5.0, 30.0]}, "gate.speed_kmh = -5.0: must be a finite number >= 0"),
    ({"speed_kmh": ["slow", 30.0]}, "gate.speed_kmh = 'slow': must be a finite number"),
    ({"curves": True, "curve_lead_m": -1.0}, "gate.curve_lead_m = -1.0: must be a finite number >= 0"),
    ({"curves": True, "curve_hold_s": float("nan")}, "gate.curve_hold_s = nan: must be a finite number"),
    ({"curves": True, "curve_hold_s": True}, "gate.curve_hold_s = True: must be a finite number"),
    ({"curves": "yes"}, "gate.curves = 'yes': must be true or false"),
    ({"curve_lead_m": 10.0}, "gate.curve_lead_m = 10.0: allowed only with curves: true"),
    ([25, 40], r"gate = \[25, 40\]: expected a mapping"),
])
def test_a_bad_gate_is_refused_by_name(gate, match):
    with pytest.raises(ValueError, match=match):
        _per_car_venv({**COMPOSITE, "gate": gate})


def test_the_payload_fraction_needs_a_crush_load():
    """A car variant without crush passengers cannot carry a load term: refused by name, not a
    ZeroDivisionError; a loaded car's fraction is its passengers over that count."""
    from types import SimpleNamespace

    from monorail_env.agents.residual import payload_fraction

    body = SimpleNamespace(head=SimpleNamespace(passengers_aw3=200), middle=SimpleNamespace(passengers_aw3=0))
    cars = [SimpleNamespace(variant="head", passengers=50)]
    np.testing.assert_array_equal(payload_fraction(SimpleNamespace(vehicle=SimpleNamespace(car_body=body), cars=cars)),
                                  [0.25])
    cars.append(SimpleNamespace(variant="middle", passengers=0))
    with pytest.raises(ValueError, match=r"car_body.middle.passengers_aw3 = 0: the gate's load_weight needs"):
        payload_fraction(SimpleNamespace(vehicle=SimpleNamespace(car_body=body), cars=cars))
