"""Gymnasium's and Stable-Baselines3's env checkers pass for every id."""

from __future__ import annotations

import warnings

import gymnasium as gym
import pytest
from env_helpers import ALL_IDS, gl_status
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

#: The fully active ids (issue 29 §2).
ACTIVE_IDS = ("MonorailTrainActive-v1", "MonorailCurveActive-v1")

#: Warnings both checkers give every MuJoCo-style env with unbounded observations (HalfCheetah too).
UNBOUNDED_OBS = "observation space m"


@pytest.mark.parametrize("env_id", [*ALL_IDS, *ACTIVE_IDS])
def test_gymnasium_and_sb3_checkers_pass(env_id):
    env = gym.make(env_id, episode_duration=0.5).unwrapped
    rendering, _ = gl_status()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=not rendering)
        sb3_check_env(env, warn=True)
    other = [str(w.message) for w in caught if UNBOUNDED_OBS not in str(w.message)]
    assert other == []
    env.close()
