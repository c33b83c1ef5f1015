"""The residual wrapper: a zero residual reproduces the classical law exactly; the residual adds
scaled and clipped; an SB3 policy trained through it is bound to a raw env for evaluation."""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import pytest

import monorail_env  # noqa: F401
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
