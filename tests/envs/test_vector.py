"""The threaded vector envs against Gymnasium's SyncVectorEnv and SB3's DummyVecEnv: bit-identical
batches (observations, rewards, ends, autoresets), whatever the threads' timing."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from stable_baselines3.common.vec_env import DummyVecEnv

import monorail_env  # noqa: F401
from monorail_env.envs.vector import ThreadedVectorEnv
from monorail_env.envs.vector_sb3 import ThreadedVecEnv

ID = "monorail_env:MonorailTrain-v1"
SHORT = {"episode_duration": 0.25}  # 25 steps: the runs below cross episode ends


def _fns(n: int, bare: bool | str = False):
    """``n`` env makers: as ``gym.make`` wraps them (False), ``bare`` (True: the unwrapped env) or
    inside a wrapper that changes the action ("clipped": ``ClipAction``). A threaded vector env steps
    the first two in phases, their physics through the step pool, and runs each whole ``step`` of
    the third on a thread."""
    if bare == "clipped":
        return [lambda: gym.wrappers.ClipAction(gym.make(ID, **SHORT)) for _ in range(n)]
    if bare:
        return [lambda: gym.make(ID, **SHORT).unwrapped for _ in range(n)]
    return [lambda: gym.make(ID, **SHORT) for _ in range(n)]


def _rollout(venv, steps: int, seed: int) -> list:
    out = [venv.reset(seed=seed)[0]]
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        action = rng.uniform(-1, 1, venv.action_space.shape).astype(np.float32)
        obs, reward, terminated, truncated, info = venv.step(action)
        out.append((obs, reward, terminated, truncated, info.get("_final_obs")))
    return out


def _assert_same(a: list, b: list) -> None:
    np.testing.assert_array_equal(a[0], b[0])
    for x, y in zip(a[1:], b[1:], strict=True):
        for u, v in zip(x[:4], y[:4], strict=True):
            np.testing.assert_array_equal(u, v)
        assert (x[4] is None) == (y[4] is None)
        if x[4] is not None:
            np.testing.assert_array_equal(x[4], y[4])


@pytest.mark.parametrize("bare", [False, True, "clipped"])
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_threaded_vector_env_equals_sync_vector_env(mode, bare):
    threaded = ThreadedVectorEnv(_fns(3, bare), num_threads=3, autoreset_mode=mode)
    assert threaded._phased == (bare != "clipped")
    sync = SyncVectorEnv(_fns(3, bare), autoreset_mode=mode)
    a, b = _rollout(threaded, 60, seed=5), _rollout(sync, 60, seed=5)
    assert any(x[2].any() or x[3].any() for x in a[1:])  # episodes did end and reset
    _assert_same(a, b)
    threaded.close()
    sync.close()


def test_make_vec_uses_the_threaded_env_by_default_and_sync_on_request():
    venv = gym.make_vec(ID, num_envs=2, **SHORT)
    assert isinstance(venv.unwrapped, ThreadedVectorEnv)
    assert venv.observation_space.shape[0] == 2 and venv.unwrapped.num_threads >= 1
    sync = gym.make_vec(ID, num_envs=2, vectorization_mode="sync", **SHORT)
    _assert_same(_rollout(venv, 30, seed=1), _rollout(sync, 30, seed=1))
    venv.close()
    sync.close()


def test_reset_mask_resets_only_the_masked_envs():
    venv = ThreadedVectorEnv(_fns(2), num_threads=2)
    obs0, _ = venv.reset(seed=3)
    obs1, *_ = venv.step(np.zeros(venv.action_space.shape, np.float32))
    obs2, _ = venv.reset(seed=[3, None], options={"reset_mask": np.array([True, False])})
    np.testing.assert_array_equal(obs2[0], obs0[0])
    np.testing.assert_array_equal(obs2[1], obs1[1])
    with pytest.raises(ValueError, match="reset_mask"):
        venv.reset(options={"reset_mask": np.array([False, False])})
    venv.close()


def _monitored(n: int):
    """SB3's way: each env inside a Monitor (``make_vec_env``)."""
    from stable_baselines3.common.monitor import Monitor

    return [lambda: Monitor(gym.make(ID, **SHORT)) for _ in range(n)]


def _clipped(n: int):
    return _fns(n, "clipped")


@pytest.mark.parametrize("fns", [_fns, _monitored, _clipped], ids=["make", "monitor", "clipped"])
def test_sb3_threaded_vec_env_equals_dummy_vec_env(fns):
    """Phased (the physics through the step pool, the wrappers' step after it: gym.make's stack,
    SB3's Monitor) or whole steps on the threads (a wrapper that changes the action): the same
    steps, ends, terminal observations and Monitor episodes as DummyVecEnv."""
    threaded, dummy = ThreadedVecEnv(fns(3), num_threads=3), DummyVecEnv(fns(3))
    assert threaded._phased == (fns is not _clipped)
    for venv in (threaded, dummy):
        venv.seed(11)
    oa, ob = threaded.reset(), dummy.reset()
    np.testing.assert_array_equal(oa, ob)
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(60):
        action = rng.uniform(-1, 1, (3, *threaded.action_space.shape)).astype(np.float32)
        a, b = threaded.step(action), dummy.step(action)
        for u, v in zip(a[:3], b[:3], strict=True):
            np.testing.assert_array_equal(u, v)
        for ia, ib in zip(a[3], b[3], strict=True):
            assert ia.keys() == ib.keys()
            if "terminal_observation" in ia:
                ended += 1
                np.testing.assert_array_equal(ia["terminal_observation"], ib["terminal_observation"])
    assert ended >= 3
    episodes = [(env.get_episode_rewards(), env.get_episode_lengths()) for env in threaded.envs
                if hasattr(env, "get_episode_rewards")]
    assert episodes == [(env.get_episode_rewards(), env.get_episode_lengths()) for env in dummy.envs
                        if hasattr(env, "get_episode_rewards")]
    threaded.close()
    dummy.close()


def test_a_wrapper_that_changed_the_action_after_the_physics_ran_is_an_error():
    """The env's step, reached through its wrappers after a vector env ran its physics, checks that
    the action it gets is the object the physics ran for."""
    env = gym.make(ID, **SHORT).unwrapped
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    env._step_begin(action)
    env._step_physics()
    env._physics_ahead = action
    with pytest.raises(RuntimeError, match="changed the action"):
        env.step(action.copy())


def test_bad_thread_counts_are_refused():
    with pytest.raises(ValueError, match="num_threads"):
        ThreadedVectorEnv(_fns(1), num_threads=0)
    with pytest.raises(ValueError, match="num_threads"):
        ThreadedVecEnv(_fns(1), num_threads=0)


def test_per_car_vec_env_on_threads_equals_one_thread():
    from monorail_env.envs.per_car import PerCarVecEnv

    threaded, serial = PerCarVecEnv(_fns(2), num_threads=2), PerCarVecEnv(_fns(2), num_threads=1)
    for venv in (threaded, serial):
        venv.seed(2)
    np.testing.assert_array_equal(threaded.reset(), serial.reset())
    rng = np.random.default_rng(1)
    ended = 0
    for _ in range(60):
        action = rng.uniform(-1, 1, (threaded.num_envs, *threaded.action_space.shape)).astype(np.float32)
        a, b = threaded.step(action), serial.step(action)
        for u, v in zip(a[:3], b[:3], strict=True):
            np.testing.assert_array_equal(u, v)
        ended += int(a[2].sum())
    assert ended > 0
    threaded.close()
    serial.close()


def _assert_same_infos(a: dict, b: dict) -> None:
    """Gymnasium's batched infos equal: keys in the same order, each array's dtype and values."""
    assert list(a) == list(b)
    for key in a:
        if isinstance(a[key], dict):
            _assert_same_infos(a[key], b[key])
            continue
        assert a[key].dtype == b[key].dtype and a[key].shape == b[key].shape, key
        if a[key].dtype == object:
            assert [repr(x) for x in a[key]] == [repr(x) for x in b[key]], key
        else:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)


@pytest.mark.parametrize("bare", [False, True])
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_batched_infos_are_gymnasiums_on_every_step(mode, bare):
    """The threaded env's batched infos against SyncVectorEnv's on the same steps, including those
    where episodes end (their summaries nested, a reason a string on some envs only) and reset;
    bare envs have their batch built env by env as their physics ends (``_step_phased``)."""
    threaded = ThreadedVectorEnv(_fns(3, bare), num_threads=2, autoreset_mode=mode)
    sync = SyncVectorEnv(_fns(3), autoreset_mode=mode)
    threaded.reset(seed=4)
    sync.reset(seed=4)
    rng = np.random.default_rng(4)
    for _ in range(60):
        action = rng.uniform(-1, 1, threaded.action_space.shape).astype(np.float32)
        _assert_same_infos(threaded.step(action)[4], sync.step(action)[4])
    threaded.close()
    sync.close()


def test_the_info_batch_is_gymnasiums_for_every_kind_of_value():
    """``ThreadedVectorEnv._add_info`` against ``VectorEnv._add_info`` on infos that hold every kind
    Gymnasium batches apart: Python and numpy scalars, arrays, strings and other objects, nested
    dicts, ``final_obs``, and keys that only some envs have, in an order that differs between envs."""
    from gymnasium.vector import VectorEnv

    threaded = ThreadedVectorEnv(_fns(3), num_threads=1)
    obs = np.arange(4.0, dtype=np.float32)
    infos = [
        {"a": 1.5, "n": 3, "flag": True, "f32": np.float32(2.5), "arr": np.ones((2, 3)), "why": "time_limit",
         "nested": {"x": [1.0, 2.0], "y": np.int16(4)}, "obj": None},
        {"n": 4, "a": 2.5, "final_obs": obs, "final_info": {"a": 0.5, "why": "lift-off"}, "late": np.zeros(2)},
        {"arr": 2 * np.ones((2, 3)), "nested": {"y": np.int16(5), "z": "only here"}, "flag": False, "a": -1.0},
    ]
    want: dict = {}
    got: dict = {}
    for i, info in enumerate(infos):
        want = VectorEnv._add_info(threaded, want, info, i)
        got = threaded._add_info(got, info, i)
    _assert_same_infos(got, want)
    assert got["final_obs"][1] is obs
    threaded.close()


def test_stepper_threads_hand_back_errors_and_end_with_the_stepper():
    import functools
    import gc
    import threading

    from monorail_env.envs.vector import TrainStepper

    def threads() -> int:
        return sum(t.name.startswith("monorail-env-") for t in threading.enumerate())

    before = threads()
    stepper = TrainStepper([None] * 5, num_threads=3)
    assert threads() == before + 2
    assert stepper.map(lambda i: i * i) == [0, 1, 4, 9, 16]  # indices 1, 4 and 2 on the two workers

    def fails_on_worker(i: int) -> int:
        if i == 4:
            raise ZeroDivisionError("index 4")
        return i

    with pytest.raises(ZeroDivisionError, match="index 4"):
        stepper.map(fails_on_worker)
    assert stepper.map(lambda i: -i) == [0, -1, -2, -3, -4]  # usable after an error
    # work that holds the stepper, as TrainStepper.step's does: the idle workers must let it go
    assert stepper.map(functools.partial(lambda st, i: st.num_threads + i, stepper)) == [3, 4, 5, 6, 7]
    del stepper
    gc.collect()
    for _ in range(100):  # the collected stepper's workers end (they held none of its references)
        if threads() == before:
            break
        threading.Event().wait(0.01)
    assert threads() == before
    closed = TrainStepper([None] * 2, num_threads=2)
    closed.close()
    assert threads() == before
    with pytest.raises(RuntimeError, match="the stepper is closed"):
        closed.map(lambda i: i)  # not a hang
    closed.close()  # twice: nothing more


def test_a_stepper_dropped_while_its_worker_is_busy_lets_its_envs_go():
    """The caller's own work fails while a worker still runs work that holds the stepper; the
    stepper, dropped then, is collected when the worker lets go (its finalizer runs on that worker)
    and both its threads end."""
    import functools
    import gc
    import threading
    import time
    import weakref

    from monorail_env.envs.vector import TrainStepper

    class Env:
        pass

    def threads() -> int:
        return sum(t.name.startswith("monorail-env-") for t in threading.enumerate())

    before = threads()
    envs = [Env(), Env(), Env()]
    alive = [weakref.ref(e) for e in envs]
    stepper = TrainStepper(envs, num_threads=3)
    del envs

    def work(st, i):
        if i == 0:
            raise KeyError("the caller's own env")
        time.sleep(0.2)
        return len(st.envs)

    with pytest.raises(KeyError):
        stepper.map(functools.partial(work, stepper))
    del stepper
    for _ in range(200):
        gc.collect()
        if threads() == before and all(r() is None for r in alive):
            break
        time.sleep(0.01)
    assert threads() == before and all(r() is None for r in alive)


def test_a_vector_step_on_threads_shares_its_physics_out_through_the_step_pool(monkeypatch):
    """A step goes through ``physics.step_pool`` (so the bit-identity tests above test it), its
    helpers step part of the physics, and every env is handed back once; a step that resets an env
    steps the others through the pool too and resets that one on the calling thread."""
    from monorail_env.physics import step_pool

    handed, helper_steps = [], []
    run_caller, run_worker = step_pool.run_caller, step_pool.run_worker
    monkeypatch.setattr(step_pool, "run_caller", lambda *a: handed.append(run_caller(*a)) or handed[-1])
    monkeypatch.setattr(step_pool, "run_worker", lambda *a: helper_steps.append(run_worker(*a)) or helper_steps[-1])
    threaded = ThreadedVectorEnv(_fns(3, bare=True), num_threads=2)
    threaded.reset(seed=0)
    action = np.zeros(threaded.action_space.shape, dtype=np.float32)
    for _ in range(5):
        threaded.step(action)
    assert sorted(handed) == sorted([0, 1, 2, -1] * 5)
    threaded._stepper.pool.release_helpers()  # the parked helper leaves and reports its steps
    # a helper steps whenever the OS gives it a core: on a loaded machine (a parallel test run) it may
    # get none in five steps, so step on until it has (bounded, so a helper that never steps fails)
    for _ in range(100):
        if sum(helper_steps) > 0:
            break
        for _ in range(5):
            threaded.step(action)
        threaded._stepper.pool.release_helpers()
    assert len(helper_steps) >= 1 and sum(helper_steps) > 0
    threaded.close()


def test_an_error_in_an_env_end_waits_for_the_pools_helpers():
    """An env's end that raises during a pooled step: the error reaches the caller only once every
    train's physics step is done (the helpers finish what the caller left), and the stepper steps on."""
    threaded = ThreadedVectorEnv(_fns(3, bare=True), num_threads=2)
    threaded.reset(seed=0)
    envs = threaded.envs
    times = [(env._sim.time_s, env._sim.data.time) for env in envs]
    original = envs[0]._step_end

    def fails() -> None:
        envs[0]._step_end = original
        raise ZeroDivisionError("env 0's end")

    envs[0]._step_end = fails
    with pytest.raises(ZeroDivisionError, match="env 0's end"):
        threaded.step(np.zeros(threaded.action_space.shape, dtype=np.float32))
    state = threaded._stepper.pool.job_state
    from monorail_env.physics import step_pool

    assert (state[:, step_pool.S_HOLDER] == step_pool.DONE).all()  # no helper still stepping
    for env, (_, data_time) in zip(envs, times, strict=True):
        assert env._sim.data.time == pytest.approx(data_time + env.frame_skip * env._sim.sim_dt_s)
    threaded.reset(seed=1)
    threaded.step(np.zeros(threaded.action_space.shape, dtype=np.float32))
    threaded.close()


def test_a_failure_after_the_helpers_are_kept_lets_them_go(monkeypatch):
    """A pooled step that fails after it has kept the parked helper for itself (here in publishing
    the job table) wakes the helper, which leaves: the error is raised, nothing hangs, and the next
    step starts the helper again."""
    import threading

    from monorail_env.physics import step_pool

    threaded = ThreadedVectorEnv(_fns(2, bare=True), num_threads=2)
    threaded._stepper.pool.control[step_pool.C_GRACE_NS] = 60_000_000_000  # parked for a minute unless sent away
    threaded.reset(seed=0)
    action = np.zeros(threaded.action_space.shape, dtype=np.float32)
    threaded.step(action)  # the helper is now parked for the next step
    publish = step_pool.publish

    def fails(*args):
        raise MemoryError("publish")

    monkeypatch.setattr(step_pool, "publish", fails)
    errors: list[BaseException] = []

    def step() -> None:
        try:
            threaded.step(action)
        except MemoryError as exc:
            errors.append(exc)

    stepping = threading.Thread(target=step, daemon=True)
    stepping.start()
    stepping.join(timeout=10)  # the failing step returns at once; a hang fails here, not the run
    assert not stepping.is_alive() and len(errors) == 1
    control = threaded._stepper.pool.control
    assert control[step_pool.C_HELPERS + 2] == step_pool.H_IDLE and not threaded._stepper.pool.helper_slots
    monkeypatch.setattr(step_pool, "publish", publish)
    for env in threaded.envs:  # the failed step began every env: end it as the vector env would not
        env._pending = None
    threaded.step(action)
    assert threaded._stepper.pool.helper_slots  # started again
    threaded.close()


def test_the_line_env_steps_in_phases_and_equals_sync_vector_env():
    """``MonorailLineEnv`` keeps ``MonorailTrainEnv``'s step and physics phase (it adds the speed
    reference before the physics and the route preview after), so a threaded vector env steps it in
    phases through the step pool, bit for bit as SyncVectorEnv steps each whole ``step``."""
    line_id = "monorail_env:MonorailLine-v1"
    kwargs = {"episode_duration": 0.25, "route": "reference"}
    fns = [lambda: gym.make(line_id, **kwargs) for _ in range(2)]
    threaded = ThreadedVectorEnv(fns, num_threads=2)
    assert threaded._phased
    sync = SyncVectorEnv(fns)
    a, b = _rollout(threaded, 40, seed=3), _rollout(sync, 40, seed=3)
    assert any(x[2].any() or x[3].any() for x in a[1:])
    _assert_same(a, b)
    threaded.close()
    sync.close()


def test_a_subclass_that_overrides_step_is_not_stepped_in_phases():
    from monorail_env.envs.monorail_train import MonorailTrainEnv
    from monorail_env.envs.vector import phased_env

    class OwnStep(MonorailTrainEnv):
        def step(self, action):  # pragma: no cover - never called
            return super().step(action)

    env = OwnStep(episode_duration=0.25)
    assert phased_env(env) is None
    assert phased_env(gym.make(ID, **SHORT)) is not None
    env.close()
