"""Batched envs in one process: N trains stepped concurrently on a thread pool.

Both MuJoCo's ``mj_step`` and the force kernel (a compiled MuJoCo callback) run without Python's
GIL, so the trains' physics, which is most of an env step, runs in parallel on the cores; the
Python around it (observation, reward, ``info``) takes turns. The physics goes through the
package's one concurrency mechanism, ``threads.PhysicsPool`` (``physics.step_pool``): any thread
steps any train, one ``mj_step`` at a time, so the helper threads take up what the calling thread
leaves while it runs an env's Python. Every env owns
its MjData and its kernel arrays, each train's steps run in order, and results are gathered in env
order, so a batched run is bit-identical to N single envs with the same seeds (tested), whatever
the thread timing.

* ``ThreadedVectorEnv``: a ``gymnasium.vector.VectorEnv`` (Gymnasium 1.x semantics, autoreset
  ``NEXT_STEP`` by default, or ``SAME_STEP`` / ``DISABLED``), the vector entry point of every id:
  ``gym.make_vec("monorail_env:MonorailTrain-v1", num_envs=4)`` builds one (or name
  ``vectorization_mode="vector_entry_point"``; ``"sync"`` / ``"async"`` still give Gymnasium's own).
* ``vector_sb3.ThreadedVecEnv``: the same for stable-baselines3 (in its own module: it imports SB3).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from copy import deepcopy
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from gymnasium.vector.utils import concatenate, iterate

from .threads import PhysicsPool, Slot, usable_cores


def default_threads(num_envs: int) -> int:
    """One thread per env (the calling thread counting as one), at most one per usable core."""
    return max(1, min(num_envs, usable_cores()))


def _transparent_wrappers() -> tuple[type, ...]:
    """Wrappers that hand the action to the env they wrap unchanged and call its ``step`` once, then
    only look at the result: Gymnasium's ``make`` stack, its episode statistics, SB3's Monitor."""
    from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker, RecordEpisodeStatistics, TimeLimit

    kinds: list[type] = [OrderEnforcing, PassiveEnvChecker, RecordEpisodeStatistics, TimeLimit]
    try:
        from stable_baselines3.common.monitor import Monitor

        kinds.append(Monitor)
    except ImportError:  # pragma: no cover - SB3 is a dependency
        pass
    return tuple(kinds)


def phased_env(env: Any) -> Any:
    """The ``MonorailTrainEnv`` that ``env`` is, or that only transparent wrappers wrap (then a
    vector env can step it in phases and run the wrappers' ``step`` after its physics); None
    otherwise (a wrapper that may change the action, or not our env)."""
    from .monorail_train import MonorailTrainEnv

    transparent = _transparent_wrappers()
    inner = env
    while not _phased_kind(inner, MonorailTrainEnv):
        if type(inner) not in transparent:
            return None
        inner = inner.env
    return inner


def _phased_kind(env: Any, base: Any) -> bool:
    """``MonorailTrainEnv`` or a subclass that keeps its ``step`` and physics phase (``MonorailLineEnv``
    adds to ``_step_begin`` and ``_step_end`` only), so that stepping it in phases is its own ``step``."""
    kind: Any = type(env)
    return isinstance(env, base) and kind.step is base.step and kind._step_physics is base._step_physics \
        and kind._physics_stepped is base._physics_stepped


class TrainStepper:
    """Runs work for a list of envs on ``num_threads`` threads (the calling thread one of them) and
    steps ``MonorailTrainEnv`` (bare or in transparent wrappers: ``phased_env``) in phases: every
    env's checks and commands in turn, all the trains' and twins' physics at once with no GIL held
    (``threads.PhysicsPool``, one physics step at a time), and each env's observation, reward and
    ``info`` on the calling thread as soon as its physics is done, so the Python of one overlaps the
    physics of the others."""

    def __init__(self, envs: Sequence[Any], num_threads: int | None = None):
        self.envs = list(envs)
        n = len(self.envs)
        threads = default_threads(n) if num_threads is None else int(num_threads)
        if threads < 1:
            raise ValueError(f"num_threads = {num_threads!r}: must be >= 1")
        self.num_threads = threads
        self.pool = PhysicsPool(threads, "monorail-env")
        self._bare: list[Any] | None = None  # the MonorailTrainEnv in each env (step() finds them)

    def map(self, fn: Callable[[int], Any], indices: Sequence[int] | None = None) -> list[Any]:
        """fn(i) for each env index (default: all) on the pool's threads, dealt out in turn, results in
        index order: work that is not only physics (a vector reset, envs that cannot be stepped in phases)."""
        if self.pool.closed:
            raise RuntimeError("the stepper is closed: make a new vector env")
        self.pool.release_helpers()
        indices = list(range(len(self.envs)) if indices is None else indices)
        pending: dict[int, Slot] = {}
        for w, worker in enumerate(self.pool.workers, start=1):
            mine = [i for k, i in enumerate(indices) if k % self.num_threads == w]
            if mine:
                pending.update(worker.start(fn, mine))
        return [pending[i].result() if i in pending else fn(i) for i in indices]

    def step(self, actions: Sequence[Any], reset: Sequence[bool] | None = None,
             finish: Callable[[int, Any], Any] | None = None) -> list[Any]:
        """Each env's ``step(actions[i])`` result (or ``reset()``'s where ``reset[i]``), in env order;
        ``finish(i, result)``, if given, runs on the calling thread as soon as env i's result is
        ready (in no set order) and its return value takes the result's place.

        The envs to reset first, dealt out to the threads (``map``: a reset is about 160 steps' worth
        of physics and Python, and a vector env's episodes tend to end together), then every other
        env's begin, the physics of its train and twin through the pool, and its end as soon as its
        physics is done. Each env's result is the same as its own ``step``'s (or ``reset``'s)."""
        reset = [False] * len(self.envs) if reset is None else list(reset)
        bare = self._phased_envs()
        results: list[Any] = [None] * len(self.envs)

        def put(i: int, out: Any) -> None:
            results[i] = out if finish is None else finish(i, out)

        resetting = [i for i, r in enumerate(reset) if r]
        if resetting:
            for i, out in zip(resetting, self.map(lambda i: self.envs[i].reset(), resetting), strict=True):
                put(i, out)
        stepping = [i for i, r in enumerate(reset) if not r]
        for i in stepping:
            bare[i]._step_begin(actions[i])

        def done(owner: int) -> None:
            i = stepping[owner]
            bare[i]._physics_stepped()
            put(i, self._end(i, actions[i]))

        self.pool.step_simulators([bare[i]._physics_simulators() for i in stepping],
                                  [bare[i].frame_skip for i in stepping], done)
        return results

    def _phased_envs(self) -> list[Any]:
        """The ``MonorailTrainEnv`` in each env (``phased_env``), found on the first step."""
        if self._bare is None:
            bare = [phased_env(env) for env in self.envs]
            if any(b is None for b in bare):
                raise TypeError("TrainStepper.step steps MonorailTrainEnv, bare or inside transparent wrappers "
                                "(envs.vector.phased_env); run other envs' step with map()")
            self._bare = bare
        return self._bare

    def _end(self, i: int, action: Any) -> Any:
        """Env i's end once its physics is done: the bare env's ``_step_end``, or its wrappers' ``step``
        (which reach the bare env's ``step`` and get that end: ``MonorailTrainEnv._physics_ahead``)."""
        env, bare = self.envs[i], self._phased_envs()[i]
        if env is bare:
            return bare._step_end()
        bare._physics_ahead = action
        try:
            return env.step(action)
        finally:
            bare._physics_ahead = None

    def step_simulators(self, simulators: Sequence[Any], n_steps: int) -> None:
        """``n_steps`` physics steps of each ``TrainSimulator`` through the pool on this stepper's
        threads, with no Python between them (the vector env's physics alone: ``envs.bench``'s
        bare-physics figure); as ``sim.step(n_steps)`` for each, bit for bit."""
        self.pool.step_simulators([[sim] for sim in simulators], [int(n_steps)] * len(simulators), lambda _e: None)
        for sim in simulators:
            sim.stepped(int(n_steps))

    def close(self) -> None:
        self.pool.close()


class ThreadedVectorEnv(SyncVectorEnv):
    """``SyncVectorEnv``'s semantics, with the sub-envs' ``step`` and ``reset`` run on ``num_threads``
    threads (the calling one among them; default: one per env, at most one per core).

    Sub-envs that are ``MonorailTrainEnv``, bare (as ``gym.make_vec`` and ``make_threaded_vector_env``
    build them) or inside wrappers that pass the action through unchanged (``gym.make``'s own, episode
    statistics, SB3's Monitor: ``phased_env``), are stepped in phases (``TrainStepper``), their
    wrappers' ``step`` run after the physics; other envs have their whole ``step`` run on the threads.
    """

    def __init__(self, env_fns: Sequence[Callable[[], gym.Env]], num_threads: int | None = None,
                 copy: bool = True, autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP):
        super().__init__(env_fns, copy=copy, autoreset_mode=autoreset_mode)
        self._stepper = TrainStepper(self.envs, num_threads)
        self.num_threads = self._stepper.num_threads
        self._phased = all(phased_env(env) is not None for env in self.envs)

    def _map(self, fn: Callable[[int], Any]) -> list[Any]:
        return self._stepper.map(fn)

    def _add_info(self, vector_infos: dict[str, Any], env_info: dict[str, Any], env_num: int) -> dict[str, Any]:
        """``VectorEnv._add_info``'s batch, the same keys, order, dtypes and values (tested against
        it), without its new mask array per key and env on every call (it builds the default of
        ``dict.get`` eagerly): a third less time, under the GIL, per vector step."""
        n = self.num_envs
        for key, value in env_info.items():
            if key == "final_obs":
                array = vector_infos.get(key)
                if array is None:
                    array = np.full(n, fill_value=None, dtype=object)
                array[env_num] = value
            elif isinstance(value, dict):
                array = self._add_info(vector_infos.get(key, {}), value, env_num)
            else:
                if key in vector_infos:
                    array = vector_infos[key]
                else:
                    kind = type(value)
                    if kind is float or kind is int or kind is bool or issubclass(kind, np.number):
                        array = np.zeros(n, dtype=kind)
                    elif isinstance(value, np.ndarray):
                        array = np.zeros((n, *value.shape), dtype=value.dtype)
                    else:
                        array = np.full(n, fill_value=None, dtype=object)
                array[env_num] = value
            mask_key = f"_{key}"
            mask = vector_infos.get(mask_key)
            if mask is None:
                mask = np.zeros(n, dtype=np.bool_)
            mask[env_num] = True
            vector_infos[key], vector_infos[mask_key] = array, mask
        return vector_infos

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: {len(seeds)} seeds for {self.num_envs} envs; give one per env")
        mask = np.ones(self.num_envs, dtype=bool)
        if options is not None and "reset_mask" in options:
            options = dict(options)
            mask = options.pop("reset_mask")
            if not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.shape == (self.num_envs,)
                    and mask.any()):
                raise ValueError(f"options['reset_mask'] = {mask!r}: must be a numpy bool array of shape "
                                 f"({self.num_envs},) with at least one True")

        def one(i: int):
            return self.envs[i].reset(seed=seeds[i], options=options) if mask[i] else None

        results = self._map(one)
        infos: dict[str, Any] = {}
        for i, res in enumerate(results):
            if res is None:
                continue
            self._env_obs[i], info = res
            infos = self._add_info(infos, info, i)
            self._rewards[i], self._terminations[i], self._truncations[i] = 0.0, False, False
            self._autoreset_envs[i] = False
        self._observations = concatenate(self.single_observation_space, self._env_obs, self._observations)
        return (deepcopy(self._observations) if self.copy else self._observations), infos

    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        acts = list(iterate(self.action_space, actions))
        if self._phased:
            return self._step_phased(acts)
        mode = self.autoreset_mode

        def one(i: int):
            env = self.envs[i]
            if mode == AutoresetMode.NEXT_STEP and self._autoreset_envs[i]:
                obs, info = env.reset()
                return obs, 0.0, False, False, info, None
            if mode == AutoresetMode.DISABLED and self._autoreset_envs[i]:
                raise RuntimeError(f"env {i} ended and autoreset is disabled: reset it (reset_mask) before stepping")
            obs, reward, terminated, truncated, info = env.step(acts[i])
            final = None
            if mode == AutoresetMode.SAME_STEP and (terminated or truncated):
                final = {"final_obs": obs, "final_info": info}
                obs, info = env.reset()
            return obs, reward, terminated, truncated, info, final

        return self._gather(self._map(one))

    def _gather(self, results: list[tuple]) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """The batch from each env's (obs, reward, terminated, truncated, info, final or None), in env order."""
        infos: dict[str, Any] = {}
        for i, result in enumerate(results):
            infos = self._gather_one(infos, i, result)
        return self._batch(infos)

    def _gather_one(self, infos: dict[str, Any], i: int, result: tuple) -> dict[str, Any]:
        """Env i's (obs, reward, terminated, truncated, info, final or None) into the batch; in env order,
        as Gymnasium's batch adds them (the keys of ``infos`` come in that order)."""
        obs, reward, terminated, truncated, info, final = result
        self._env_obs[i] = obs
        self._rewards[i], self._terminations[i], self._truncations[i] = reward, terminated, truncated
        if final is not None:
            infos = self._add_info(infos, final, i)
        return self._add_info(infos, info, i)

    def _batch(self, infos: dict[str, Any]) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """The vector step's return once every env is gathered."""
        self._observations = concatenate(self.single_observation_space, self._env_obs, self._observations)
        self._autoreset_envs = np.logical_or(self._terminations, self._truncations)
        return (deepcopy(self._observations) if self.copy else self._observations, np.copy(self._rewards),
                np.copy(self._terminations), np.copy(self._truncations), infos)

    def _step_phased(self, acts: list[Any]) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """The monorail envs stepped in phases (``TrainStepper.step``), each env gathered into the batch as
        soon as it and every env before it have ended, so that most of the batch is built while the
        other threads still step physics."""
        mode = self.autoreset_mode
        if mode == AutoresetMode.DISABLED and self._autoreset_envs.any():
            i = int(np.argmax(self._autoreset_envs))
            raise RuntimeError(f"env {i} ended and autoreset is disabled: reset it (reset_mask) before stepping")
        resetting = [mode == AutoresetMode.NEXT_STEP and bool(r) for r in self._autoreset_envs]
        ready: dict[int, tuple] = {}
        gathered = [0]  # envs 0 .. gathered[0] - 1 are in the batch
        infos: list[dict[str, Any]] = [{}]

        def finish(i: int, out: Any) -> None:
            final = None
            if resetting[i]:
                (obs, info), reward, terminated, truncated = out, 0.0, False, False
            else:
                obs, reward, terminated, truncated, info = out
                if mode == AutoresetMode.SAME_STEP and (terminated or truncated):
                    final = {"final_obs": obs, "final_info": info}
                    obs, info = self.envs[i].reset()
            ready[i] = (obs, reward, terminated, truncated, info, final)
            while gathered[0] in ready:
                infos[0] = self._gather_one(infos[0], gathered[0], ready.pop(gathered[0]))
                gathered[0] += 1

        self._stepper.step(acts, reset=resetting, finish=finish)
        return self._batch(infos[0])

    def close_extras(self, **kwargs: Any) -> None:
        self._stepper.close()
        super().close_extras(**kwargs)


def make_threaded_vector_env(num_envs: int = 1, num_threads: int | None = None,
                             autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                             max_episode_steps: int | None = None, **env_kwargs: Any) -> ThreadedVectorEnv:
    """The ids' ``vector_entry_point``: ``num_envs`` envs with ``env_kwargs`` (the id's and the user's)."""
    from .monorail_train import MonorailTrainEnv

    return threaded_vector_env(MonorailTrainEnv, num_envs, num_threads, autoreset_mode, max_episode_steps,
                               **env_kwargs)


def threaded_vector_env(env_class: Callable[..., gym.Env], num_envs: int, num_threads: int | None,
                        autoreset_mode: str | AutoresetMode, max_episode_steps: int | None,
                        **env_kwargs: Any) -> ThreadedVectorEnv:
    """``num_envs`` ``env_class(**env_kwargs)`` on a thread pool, each in a ``TimeLimit`` when
    ``max_episode_steps`` is positive (the vector entry points of every monorail env class)."""
    if int(num_envs) < 1:
        raise ValueError(f"num_envs = {num_envs!r}: must be >= 1")

    def make() -> gym.Env:
        env: gym.Env = env_class(**env_kwargs)
        if max_episode_steps is not None and max_episode_steps > 0:
            env = gym.wrappers.TimeLimit(env, max_episode_steps)
        return env

    return ThreadedVectorEnv([make] * int(num_envs), num_threads=num_threads, autoreset_mode=autoreset_mode)
