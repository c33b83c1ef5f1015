"""``twin_thread``: the passive twin stepped on a second thread (a two-thread ``PhysicsPool``) gives
the same numbers as stepping it after the train, reports a divergence as stepping in turn does, is
chosen by the cores and the cars when left to None, is not used by a vector env (whose own pool
steps every train and twin), and its thread ends with the env."""

from __future__ import annotations

import gc

import numpy as np
import pytest
from env_helpers import make, rollout
from gymnasium.utils.env_checker import data_equivalence

from monorail_env.envs.monorail_train import TWIN_THREAD_MIN_CARS
from monorail_env.envs.vector import TrainStepper
from monorail_env.physics.simulator import SimulationDiverged

KW = {"n_cars": 2, "episode_duration": 0.3}


def _actions(n: int, n_act: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1.0, 1.0, size=(n, n_act)).astype(np.float32)


def test_the_twin_on_its_thread_gives_the_same_steps_bit_for_bit():
    in_turn, threaded = make("MonorailTrain-v1", twin_thread=False, **KW), make("MonorailTrain-v1", twin_thread=True,
                                                                                  **KW)
    actions = _actions(30, in_turn.action_space.shape[0])
    a, b = rollout(in_turn, actions, seed=5), rollout(threaded, actions, seed=5)
    assert threaded._twin_worker is not None and in_turn._twin_worker is None  # the runner stepped the pair
    assert any(abs(step[1]) > 0 for step in a[1:])  # the comfort term against the twin is not trivially 0
    for x, y in zip(a, b, strict=True):
        assert data_equivalence(x, y, exact=True)
    assert a[-1][3] and "episode_summary" in a[-1][4]
    for env in (in_turn, threaded):
        env.close()


@pytest.mark.parametrize("twin_thread", [False, True])
@pytest.mark.parametrize("which", ["train", "twin", "both"])
def test_a_divergence_ends_the_episode_alike_in_both_modes(twin_thread, which, monkeypatch):
    env = make("MonorailTrain-v1", twin_thread=twin_thread, **KW)
    env.reset(seed=1)
    sims = {"train": env._sim, "twin": env._twin}
    for name in ("train", "twin") if which == "both" else (which,):
        def diverge(n, _name=name):
            raise SimulationDiverged(f"{_name} diverged")
        monkeypatch.setattr(sims[name], "stepped", diverge)  # the divergence check after mj_step
    _, reward, terminated, truncated, info = env.step(np.zeros(env.action_space.shape, np.float32))
    first = "twin" if which == "twin" else "train"  # the train's error first, as stepping in turn reports it
    assert terminated and not truncated and info["termination_reason"] == f"simulation diverged: {first} diverged"
    assert reward < 0
    with pytest.raises(RuntimeError, match="diverged in the last step"):
        env.step(np.zeros(env.action_space.shape, np.float32))
    env.close()


def test_an_error_of_the_twin_that_is_not_a_divergence_reaches_the_caller(monkeypatch):
    from monorail_env.physics import step_pool

    env = make("MonorailTrain-v1", twin_thread=True, **KW)
    env.reset(seed=1)

    def broken(n):
        raise KeyError("a bug in the twin")

    monkeypatch.setattr(env._twin, "stepped", broken)  # its account after the pooled steps
    with pytest.raises(KeyError, match="a bug in the twin"):
        env.step(np.zeros(env.action_space.shape, np.float32))
    assert (env._twin_worker.job_state[:, step_pool.S_HOLDER] == step_pool.DONE).all()  # both jobs ran out
    assert env._twin.data.time == pytest.approx(env._sim.data.time) and env._sim.data.time > 0
    env.close()


def test_left_to_none_it_follows_the_cores_and_the_cars():
    assert TWIN_THREAD_MIN_CARS == 2
    for cores, n_cars, threaded in ((2, 2, True), (1, 2, False), (2, 1, False), (8, 4, True)):
        env = make("MonorailTrain-v1", n_cars=n_cars, episode_duration=0.1)
        assert env.twin_thread is None
        env._cores = cores  # as usable_cores() would have found
        env.reset(seed=0)
        env.step(np.zeros(env.action_space.shape, np.float32))
        assert (env._twin_worker is not None) == threaded, (cores, n_cars)
        env.close()


def test_a_vector_stepper_runs_the_twins_as_its_own_jobs():
    for threads in (2, 1):
        envs = [make("MonorailTrain-v1", twin_thread=True, **KW) for _ in range(2)]
        for env in envs:
            env.reset(seed=0)
        stepper = TrainStepper(envs, num_threads=threads)
        zeros = [np.zeros(env.action_space.shape, np.float32) for env in envs]
        stepper.step(zeros)
        assert [env._twin_worker for env in envs] == [None, None], threads
        assert [env._twin.time_s for env in envs] == [env._sim.time_s for env in envs] != [0.0, 0.0]
        stepper.close()
        for env in envs:
            env.close()


def test_its_thread_ends_with_the_env_and_a_bad_value_is_refused():
    env = make("MonorailTrain-v1", twin_thread=True, **KW)
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape, np.float32))
    thread = env._twin_worker.workers[0]._thread
    assert thread.is_alive()
    env.close()
    thread.join(timeout=5)
    assert not thread.is_alive() and env._twin_worker is None
    with pytest.raises(ValueError, match=r"twin_thread = 'yes': expected True, False or None"):
        make("MonorailTrain-v1", twin_thread="yes")


def test_a_collected_env_takes_its_thread_with_it():
    env = make("MonorailTrain-v1", twin_thread=True, **KW)
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape, np.float32))
    thread = env._twin_worker.workers[0]._thread
    del env
    gc.collect()
    thread.join(timeout=5)
    assert not thread.is_alive()
