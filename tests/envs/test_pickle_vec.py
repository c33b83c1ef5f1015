"""Pickling round-trips (EzPickle: the settings, not the state); every id runs in a spawned interpreter, and
SB3's SubprocVecEnv with spawn runs."""

from __future__ import annotations

import copy
import functools
import pickle

import gymnasium as gym
import numpy as np
import pytest
from env_helpers import ALL_IDS, make, rollout
from gymnasium.utils.env_checker import data_equivalence
from stable_baselines3.common.vec_env import SubprocVecEnv


def test_pickle_round_trip_reproduces_the_env():
    env = make("MonorailSingleCar-v0", episode_duration=0.3, speed_kmh=60.0, sensor_noise_std=0.01)
    env.reset(seed=0, options={"load_case": "AW2"})  # reset options travel with the pickle too
    clone = pickle.loads(pickle.dumps(env))
    assert clone.config == env.config and clone.config["load_case"] == "AW2"
    assert clone.observation_space == env.observation_space and clone.action_space == env.action_space
    actions = np.random.default_rng(1).uniform(-1, 1, size=(10, 6))
    a, b = rollout(env, actions, seed=5), rollout(clone, actions, seed=5)
    assert all(data_equivalence(x, y, exact=True) for x, y in zip(a, b, strict=True))
    deep = copy.deepcopy(env)
    assert data_equivalence(rollout(deep, actions, seed=5)[-1], a[-1], exact=True)
    wrapped = pickle.loads(pickle.dumps(gym.make("MonorailSingleCar-v0", episode_duration=0.3)))
    assert wrapped.reset(seed=0)[0].shape == (9,)


def _rollout_in_this_process(make_env: functools.partial) -> tuple[tuple[int, ...], bool, set[str], int]:
    """(observation shape, all finite, the final step's info keys, steps) of one short episode of the
    env ``make_env`` builds, run in whatever process calls it (a spawned one: the env arrives pickled)."""
    env = make_env()
    obs, _ = env.reset(seed=3)
    finite, steps, done, info = bool(np.isfinite(obs).all()), 0, False, {}
    while not done:
        obs, reward, terminated, truncated, info = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        finite = finite and bool(np.isfinite(obs).all() and np.isfinite(reward))
        done, steps = terminated or truncated, steps + 1
    env.close()
    return tuple(obs.shape), finite, set(info), steps


@pytest.mark.slow
def test_every_id_pickles_into_a_spawned_interpreter_and_runs_there():
    """Each id's factory crosses into a freshly spawned interpreter (what SubprocVecEnv's spawn does
    with it), builds its env there and runs an episode to its end: one interpreter for all the ids
    (each start costs seconds of import and compiled-code loading)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    fns = [functools.partial(gym.make, f"monorail_env:{env_id}", episode_duration=0.03) for env_id in ALL_IDS]
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        results = list(pool.map(_rollout_in_this_process, fns))
    for env_id, (shape, finite, keys, steps) in zip(ALL_IDS, results, strict=True):
        assert shape == gym.make(env_id).observation_space.shape, env_id
        assert finite and "episode_summary" in keys and 1 <= steps <= 3, (env_id, finite, keys, steps)


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ["MonorailTrain-v1", "MonorailCurve-v0"])
def test_subproc_vec_env_spawn(env_id):
    """SB3's SubprocVecEnv with spawn (two workers): seeds, resets, steps and auto-resets with its
    terminal observation; a v1 straight and a v0 curve (every id's spawn: the test above)."""
    fns = [functools.partial(gym.make, f"monorail_env:{env_id}", episode_duration=0.03)] * 2
    vec = SubprocVecEnv(fns, start_method="spawn")
    try:
        vec.seed(3)
        obs = vec.reset()
        local = gym.make(env_id)
        assert obs.shape == (2, *local.observation_space.shape)
        dones_seen = 0
        for _ in range(4):
            obs, rewards, dones, infos = vec.step(np.zeros((2, *local.action_space.shape), dtype=np.float32))
            assert np.isfinite(obs).all() and np.isfinite(rewards).all()
            for done, info in zip(dones, infos, strict=True):
                if done:
                    dones_seen += 1
                    assert "episode_summary" in info and "terminal_observation" in info
        assert dones_seen >= 2  # the 0.03 s episodes ended (3 steps; 1 step at 20 ms for the fast id)
        assert not np.array_equal(obs[0], obs[1])  # seeds 3 and 4: different beams
    finally:
        vec.close()
