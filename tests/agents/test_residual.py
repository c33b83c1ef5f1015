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
