"""The cars of N trains as one Gymnasium ``VectorEnv``: a shared per-car policy from any single-agent library.

``gym.make_vec("monorail_env:MonorailTrainPerCar-v1", num_envs=8)`` builds 8 sub-envs, the cars of
8 / n_cars = 2 four-car trains (train 0's cars are sub-envs 0-3, head first). ``num_envs`` counts
sub-envs as Gymnasium does, so it must be a multiple of ``n_cars``; a policy trained on it sees
n_cars samples per train step and its weights are shared by every car (parameter sharing).

Each sub-env is one car as ``per_car.MonorailPerCarEnv`` defines it: its own observation channels
plus [head car, tail car] flags, its own dampers' actions, its own reward terms (``car_rewards``).
The cars of a train start and end their episodes together. The trains step on threads through
``vector.TrainStepper``, as every id's vector env.

Why not SB3's ``per_car.PerCarVecEnv`` behind an adapter: an SB3 VecEnv resets inside the step that
ends an episode (Gymnasium's ``SAME_STEP``), while Gymnasium's vector ``NormalizeObservation`` takes
only ``NEXT_STEP``, the Gymnasium default. This class is built from the same parts (``CarSlices``,
``car_rewards``, ``TrainStepper``) and offers both modes; in ``SAME_STEP`` its observations and rewards
are ``PerCarVecEnv``'s with the same seeds (tested).

``gym.make_vec("monorail_env:MonorailLinePerCar-v1", num_envs=8)`` is the same for the line task: the
cars of two ``MonorailLine-v1`` trains (windows of generated routes, the speed following each route's
profile), each car with its own route preview (``route_preview_at="each_car"``, the id's default; the
line id's own default is the head car's), as the project's line policies were trained.

Version History: ``MonorailTrainPerCar-v1`` (0.6.0) the first per-car id; ``MonorailLinePerCar-v1``
(0.17.0) the line task's.

A plain ``gym.make`` of the id raises: one car is no environment by itself (the train's other cars
would need a policy), so the id is a vector env only. One train as one agent is
``MonorailTrain-v1``; the cars as PettingZoo agents are ``per_car.MonorailPerCarEnv``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from .per_car import CarSlices, _train, base_reset_options, car_rewards, checked_point_power
from .reward import car_cost
from .settings import EnvSettings
from .vector import TrainStepper

#: The registered ids (``envs/__init__.py`` registers them with this module's entry points): the
#: straight train's cars, and the cars of trains on the line task (``MonorailLine-v1``'s windows).
PER_CAR_ID = "MonorailTrainPerCar-v1"
PER_CAR_LINE_ID = "MonorailLinePerCar-v1"


class PerCarVectorEnv(gym.vector.VectorEnv):
    """Gymnasium ``VectorEnv`` of ``len(env_fns) * n_cars`` sub-envs, every car of every train one (see the module).

    ``env_fns`` make the trains (``MonorailTrainEnv`` with ``info_level="full"``, bare or wrapped);
    ``comfort_point_power`` as ``car_rewards``' ``point_power``; ``autoreset_mode`` ``NEXT_STEP``
    (default) or ``SAME_STEP``. Reset options go to every train (those that would change the cars'
    spaces are refused, unknown ones too, as the base env does)."""

    def __init__(self, env_fns: Sequence[Callable[[], gym.Env]], num_threads: int | None = None,
                 comfort_point_power: float = 1.0, autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP):
        mode = AutoresetMode(autoreset_mode)
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError(f"autoreset_mode = {autoreset_mode!r}: allowed values are 'NextStep' and 'SameStep' "
                             "(the cars of a train end together, so a train resets as a whole)")
        self.comfort_point_power = checked_point_power(comfort_point_power)
        if len(env_fns) == 0:
            raise ValueError("env_fns: empty; give one function per train")
        self.trains = [_train(fn()) for fn in env_fns]
        self.slices = [CarSlices(e) for e in self.trains]
        self.n_cars = self.slices[0].n_cars
        if any(s.n_cars != self.n_cars for s in self.slices):
            raise ValueError(f"env_fns: trains of {[s.n_cars for s in self.slices]} cars; every train needs the same")
        self._stepper = TrainStepper(self.trains, num_threads)
        self.num_threads = self._stepper.num_threads
        self.n_trains = len(self.trains)
        self.num_envs = self.n_trains * self.n_cars
        s = self.slices[0]
        self.single_observation_space = spaces.Box(-np.inf, np.inf, shape=(s.n_obs,), dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(s.n_act,), dtype=np.float32)
        self._n_obs, self._n_act = s.n_obs, s.n_act
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.metadata = {"autoreset_mode": mode, "render_modes": []}
        self.render_mode = None
        self.autoreset_mode = mode
        self._ended = np.zeros(self.n_trains, dtype=bool)  # trains whose episode ended on the last step

    def _train_obs(self, i: int, obs: np.ndarray) -> np.ndarray:
        return self.slices[i].split_obs(obs)

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Every train reset; ``seed`` an int (train i gets ``seed + i``, its cars share it) or None."""
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer)):
            raise ValueError(f"seed = {seed!r}: an int (train i is seeded seed + i) or None; the cars of a train "
                             "share one episode, so there is no seed per car")
        seeds = [None if seed is None else int(seed) + i for i in range(self.n_trains)]
        opts = base_reset_options(options)
        results = self._stepper.map(lambda i: self.trains[i].reset(seed=seeds[i], options=opts))
        self._ended[:] = False
        obs = np.concatenate([self._train_obs(i, o) for i, (o, _) in enumerate(results)])
        return obs, {"car": np.tile(np.arange(self.n_cars), self.n_trains), "_car": np.ones(self.num_envs, bool)}

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One control step of every train; in ``NEXT_STEP`` mode a train that ended on the last step
        is reset instead (its cars' actions ignored, reward 0), as Gymnasium's vector envs do."""
        acts = np.asarray(actions, dtype=np.float32)
        n_act = self._n_act
        if acts.shape != (self.num_envs, n_act):
            raise ValueError(f"actions: shape {acts.shape}; expected (num_envs, {n_act}) = {(self.num_envs, n_act)}")
        per_train = acts.reshape(self.n_trains, self.n_cars, n_act)
        resetting = self._ended.copy() if self.autoreset_mode == AutoresetMode.NEXT_STEP else np.zeros_like(self._ended)
        results = self._stepper.step([sl.join_actions(a) for sl, a in zip(self.slices, per_train, strict=True)],
                                     reset=resetting.tolist())
        n = self.n_cars
        obs = np.empty((self.num_envs, self._n_obs), dtype=np.float32)
        rewards = np.zeros(self.num_envs)
        terminated = np.zeros(self.num_envs, dtype=bool)
        truncated = np.zeros(self.num_envs, dtype=bool)
        infos: dict[str, Any] = {}
        finals: list[tuple[int, np.ndarray, list[dict[str, Any]]]] = []
        for i, res in enumerate(results):
            rows = slice(i * n, (i + 1) * n)
            if resetting[i]:
                obs[rows] = self._train_obs(i, res[0])
                for c in range(n):
                    infos = self._add_info(infos, {"car": c}, i * n + c)
                self._ended[i] = False
                continue
            o, _, term, trunc, info = res
            rewards[rows] = car_rewards(self.trains[i], info, self.comfort_point_power)
            terminated[rows], truncated[rows] = bool(term), bool(trunc)
            per = self._train_obs(i, o)
            threshold = self.trains[i].settings.d2_threshold
            car_infos = [self._car_info(c, info, bool(term or trunc), threshold) for c in range(n)]
            self._ended[i] = bool(term or trunc)
            if self._ended[i] and self.autoreset_mode == AutoresetMode.SAME_STEP:
                finals.append((i, per, car_infos))  # reset below, once every train has stepped
            else:
                obs[rows] = per
                for c, ci in enumerate(car_infos):
                    infos = self._add_info(infos, ci, i * n + c)
        if finals:
            fresh = self._stepper.map(lambda i: self.trains[i].reset(), [i for i, _, _ in finals])
            for (i, per, ended_infos), (o, _) in zip(finals, fresh, strict=True):
                obs[i * n:(i + 1) * n] = self._train_obs(i, o)
                for c, ci in enumerate(ended_infos):
                    infos = self._add_info(infos, {"car": c, "final_obs": per[c], "final_info": ci}, i * n + c)
                self._ended[i] = False
        return obs, rewards, terminated, truncated, infos

    def _car_info(self, c: int, info: dict[str, Any], done: bool, d2_threshold: float) -> dict[str, Any]:
        """Car c's share of a train's step ``info``: its index, D2 and CMDP cost (``reward.car_cost``; and
        its passive twin's D2), and at the episode's end its entries of the episode summary (Sperling
        indices, D1 and D2 maxima)."""
        d2 = float(info["d2"][c])
        out: dict[str, Any] = {"car": c, "d2": d2, "cost": car_cost(d2, d2_threshold)}
        if "baseline_d2" in info:
            out["baseline_d2"] = float(info["baseline_d2"][c])
        if done:
            for key in ("termination_reason", "truncation_reason"):
                if key in info:
                    out[key] = info[key]
            summary = info.get("episode_summary")
            if summary is not None:
                out["episode_summary"] = {k: float(v[c]) for k, v in summary.items()}
        return out

    def close_extras(self, **kwargs: Any) -> None:
        self._stepper.close()
        for env in self.trains:
            env.close()


def make_per_car_vector_env(num_envs: int = 1, num_threads: int | None = None, comfort_point_power: float = 1.0,
                            autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                            **env_kwargs: Any) -> PerCarVectorEnv:
    """The per-car id's ``vector_entry_point``: ``num_envs`` cars, i.e. ``num_envs / n_cars`` trains made
    with ``env_kwargs`` (the id's and the user's)."""
    from .monorail_train import MonorailTrainEnv

    return _cars_of_trains(MonorailTrainEnv, num_envs, num_threads, comfort_point_power, autoreset_mode, env_kwargs)


def make_line_per_car_vector_env(num_envs: int = 1, num_threads: int | None = None, comfort_point_power: float = 1.0,
                                 autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                                 **env_kwargs: Any) -> PerCarVectorEnv:
    """The per-car line id's ``vector_entry_point``: as ``make_per_car_vector_env``, the trains
    ``MonorailLineEnv`` (windows of a line, each car with its own route preview by the id's default)."""
    from .line import MonorailLineEnv

    return _cars_of_trains(MonorailLineEnv, num_envs, num_threads, comfort_point_power, autoreset_mode, env_kwargs)


def _cars_of_trains(train_class: type, num_envs: Any, num_threads: int | None, comfort_point_power: float,
                    autoreset_mode: str | AutoresetMode, env_kwargs: dict[str, Any]) -> PerCarVectorEnv:
    """``num_envs / n_cars`` trains of ``train_class`` as a ``PerCarVectorEnv``, every argument checked."""
    if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) or num_envs < 1:
        raise ValueError(f"num_envs = {num_envs!r}: must be a positive int, the number of cars (n_cars per train)")
    if "max_episode_steps" in env_kwargs:
        raise ValueError(f"max_episode_steps = {env_kwargs['max_episode_steps']!r}: the per-car vector env ends "
                         "episodes by itself; give episode_duration (s) instead")
    n_cars = env_kwargs.get("n_cars", EnvSettings.n_cars)
    first = None
    if isinstance(n_cars, bool) or not isinstance(n_cars, int) or n_cars < 1:
        first = train_class(**env_kwargs)  # the env's own error for a bad n_cars, or its value
        n_cars = first.simulator.scenario.n_cars
    if num_envs % n_cars:
        if first is not None:
            first.close()
        raise ValueError(f"num_envs = {num_envs}: counts cars, so it must be a multiple of n_cars = {n_cars} "
                         f"(num_envs = n_cars * trains, e.g. {2 * n_cars} for 2 trains)")
    n_trains = int(num_envs) // n_cars
    make = functools.partial(train_class, **env_kwargs)
    fns: list[Callable[[], gym.Env]] = [make] * n_trains
    if first is not None:
        built = first
        fns[0] = lambda: built
    return PerCarVectorEnv(fns, num_threads=num_threads, comfort_point_power=comfort_point_power,
                           autoreset_mode=autoreset_mode)


def _refusal(per_car_id: str, train_id: str) -> ValueError:
    return ValueError(f"{per_car_id} is a vector env of cars: use gym.make_vec('monorail_env:{per_car_id}', "
                      "num_envs=n_cars * trains) (e.g. num_envs=8 for two four-car trains). One train as one agent: "
                      f"gym.make('monorail_env:{train_id}'); the cars as PettingZoo agents: "
                      "monorail_env.envs.per_car.MonorailPerCarEnv")


def refuse_single_env(**kwargs: Any) -> gym.Env:
    """The per-car id's ``entry_point``: a car is no env by itself, so ``gym.make`` says what to use."""
    raise _refusal(PER_CAR_ID, "MonorailTrain-v1")


def refuse_single_line_env(**kwargs: Any) -> gym.Env:
    """The per-car line id's ``entry_point``, as ``refuse_single_env``."""
    raise _refusal(PER_CAR_LINE_ID, "MonorailLine-v1")


__all__ = ["PER_CAR_ID", "PER_CAR_LINE_ID", "PerCarVectorEnv", "make_line_per_car_vector_env",
           "make_per_car_vector_env", "refuse_single_env", "refuse_single_line_env"]
