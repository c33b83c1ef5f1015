"""Registration: the ids, their TimeLimits, idempotent import, and make from a fresh interpreter."""

from __future__ import annotations

import importlib
import json
import subprocess
import sys
import warnings

import gymnasium as gym
import pytest
from env_helpers import ALL_IDS

import monorail_env

#: episode_duration / ctrl_dt of each id, from the defaults the issue and the docs state.
EXPECTED_STEPS = {"MonorailTrain-v0": 20.0 / 0.01, "MonorailSingleCar-v0": 20.0 / 0.01,
                  "MonorailCurve-v0": 35.0 / 0.01, "MonorailTrain-fast-v0": 10.0 / 0.02}
EXPECTED_STEPS.update({k.replace("-v0", "-v1"): v for k, v in EXPECTED_STEPS.items()})


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_registered_with_time_limit_matching_the_episode(env_id):
    spec = gym.spec(env_id)
    assert spec.entry_point == "monorail_env.envs.monorail_train:MonorailTrainEnv"
    env = gym.make(env_id).unwrapped
    assert env._max_steps == round(EXPECTED_STEPS[env_id])  # the env truncates at this step by itself
    assert spec.max_episode_steps is None  # no TimeLimit wrapper: a longer episode_duration is not cut short
    assert env.metadata["render_fps"] == round(1.0 / env.dt)


def test_reimport_is_idempotent():
    before = {k: gym.spec(k) for k in ALL_IDS}
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # Gymnasium warns when an id is registered twice
        importlib.reload(monorail_env)
        importlib.reload(monorail_env)
    assert {k: gym.spec(k) for k in ALL_IDS} == before


@pytest.mark.slow
def test_fresh_interpreter_makes_by_module_id_and_import_stays_light():
    code = r"""
import importlib, json, sys, warnings
warnings.simplefilter("error")  # a second registration would warn
import monorail_env
light = not any(m in sys.modules for m in ("mujoco", "numba", "torch", "pandas"))
importlib.reload(monorail_env)
warnings.resetwarnings()
import gymnasium as gym
env = gym.make("monorail_env:MonorailSingleCar-v0", episode_duration=0.05)
obs, info = env.reset(seed=0)
obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
print(json.dumps({"light": light, "obs": list(obs.shape), "act": list(env.action_space.shape),
                  "reward": reward, "cls": type(env.unwrapped).__name__}))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["light"], "import monorail_env must not import the physics (only entry-point strings)"
    assert result["obs"] == [9] and result["act"] == [6]
    assert result["cls"] == "MonorailTrainEnv"
    assert result["reward"] < 0.0
