"""One agent per car: a PettingZoo ``ParallelEnv`` view of the train, and an SB3 VecEnv of its cars.

A real train is fitted with one controller per car, each reading its own car's sensors and driving
its own dampers. ``MonorailPerCarEnv`` exposes exactly that on top of ``MonorailTrainEnv``:

* agents ``car0`` (head) ... ``car{n-1}`` (tail);
* an agent's observation: the base observation's channels of its own car (names starting with
  ``car{c}_``), then the train's shared channels (names of no car: ``speed_mps``, a line's head-car
  route preview), then two flags, [head car, tail car], so that one shared policy can tell the ends
  from the middle cars;
* an agent's action: its own car's controlled dampers, in the base env's order;
* an agent's reward: the base reward's terms restricted to its car (its floor points' comfort
  terms, the D2 penalty of its bogies, its dampers' energy) plus the shared termination penalty.
  The one formula is ``reward.reward_terms``: the mean of the agents' comfort and energy terms is
  the base env's term (the base env averages over cars; equal to rounding); the D2 term is the
  worst bogie of the car instead of the train.

``MonorailPerCarEnv`` passes PettingZoo's ``parallel_api_test`` and runs through SuperSuit's
``pettingzoo_env_to_vec_env_v1``. Its ``reset(options=...)`` forwards the base env's reset options
(``settings.RESET_OPTIONS``; their values are checked there) and refuses those that would change the
agents. PettingZoo lets tools pass options an env does not know (its API test resets with
``{"options": 1}``), so such a key is ignored with a warning, except a near miss of a reset option
(``"speed_kmhh"``), which is refused as the typo it is: a mistyped option never silently leaves the
scenario as it was. The vector envs of cars below are strict: every unknown key is refused.

``PerCarVecEnv`` turns ``k`` such trains into an SB3 ``VecEnv`` of ``k * n_cars`` sub-envs (each car
one sub-env), which is how single-agent libraries train a shared-weight policy: ``n_cars`` samples
per train step. Its Gymnasium counterparts are the ids ``MonorailTrainPerCar-v1`` and, for the line
task, ``MonorailLinePerCar-v1`` (``gym.make_vec(..., num_envs=k * n_cars)``, ``per_car_vector.py``).
``per_car_policy_action`` runs a shared policy on a base env's full observation.
"""

from __future__ import annotations

import difflib
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any, cast

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv

from .. import names
from .monorail_train import LIFT_OFF_D2, MonorailTrainEnv
from .reward import REWARD_TERMS, RelativeComfort, RewardWeights, car_cost, car_reward_terms
from .settings import RESET_OPTIONS
from .vector import TrainStepper

try:  # PettingZoo is an optional extra ([marl]); the VecEnv below does not need it
    from pettingzoo import ParallelEnv as _ParallelBase
except ImportError:  # pragma: no cover - exercised only without the extra
    _ParallelBase = object

#: Flags appended to every agent's observation: [head car, tail car] (a single car is both).
POSITION_FLAGS = ("is_head_car", "is_tail_car")
#: Reset options that would change the agents or their spaces: refused by every per-car view.
AGENT_CHANGING_OPTIONS = ("n_cars", "controlled_dampers")
#: How alike an unknown key must be to a reset option to be taken for a typo of it (difflib's ratio):
#: "speed_kmhh", "track_clas" and "n_car" are; "options" or "render" are not.
TYPO_SIMILARITY = 0.8


def base_reset_options(options: Mapping[str, Any] | None, *, foreign_keys: str = "raise") -> dict[str, Any] | None:
    """The base env's reset options among ``options``, for a per-car view.

    Options that would change the agents (``AGENT_CHANGING_OPTIONS``) are refused. With
    ``foreign_keys="raise"`` every other key goes to the base env, which refuses unknown ones.
    With ``"warn"`` (the PettingZoo view: PettingZoo's API lets tools pass options of their own,
    and its ``parallel_api_test`` resets with ``{"options": 1}``) a key that is no reset option is
    left out with a warning, unless it is a near miss of one (``TYPO_SIMILARITY``), which is taken
    for a typo and refused: a mistyped option never silently leaves the scenario unchanged."""
    if not options:
        return None
    if not isinstance(options, Mapping):
        raise ValueError(f"options = {options!r}: expected a dict of reset options {list(RESET_OPTIONS)}")
    fixed = sorted(set(AGENT_CHANGING_OPTIONS) & set(options))
    if fixed:
        raise ValueError(f"options[{fixed[0]!r}]: changes the agents or their spaces; make a new per-car env instead")
    if foreign_keys == "raise":
        return dict(options)
    if foreign_keys != "warn":
        raise ValueError(f"foreign_keys = {foreign_keys!r}: allowed values are 'raise' and 'warn'")
    kept = {k: v for k, v in options.items() if k in RESET_OPTIONS}
    for key in options:
        if key in kept:
            continue
        near = difflib.get_close_matches(key, RESET_OPTIONS, n=1, cutoff=TYPO_SIMILARITY) if isinstance(key, str) \
            else []
        if near:
            raise ValueError(f"options[{key!r}]: unknown reset option; did you mean {near[0]!r}? "
                             f"allowed: {list(RESET_OPTIONS)}")
        warnings.warn(f"options[{key!r}]: not a reset option of the monorail env, ignored "
                      f"(its reset options: {list(RESET_OPTIONS)})", UserWarning, stacklevel=3)
    return kept or None



class CarSlices:
    """Which base observation entries, actions and dampers belong to each car."""

    def __init__(self, env: MonorailTrainEnv):
        n_cars = env.simulator.scenario.n_cars
        self.n_cars = n_cars
        # a channel of one car (``car0_...``, names.car_of), or the train's, shared by every agent (None)
        obs_car = [names.car_of(n) for n in env.observation_names]
        act_car = [names.car_of(n) for n in env.action_names]
        shared = [i for i, c in enumerate(obs_car) if c is None]
        self.obs = [np.array([i for i, oc in enumerate(obs_car) if oc == c] + shared, dtype=int) for c in range(n_cars)]
        self.act = [np.array([i for i, ac in enumerate(act_car) if ac == c]) for c in range(n_cars)]
        sizes = {len(a) for a in self.act}
        obs_sizes = {len(o) for o in self.obs}
        if len(sizes) != 1 or len(obs_sizes) != 1 or 0 in sizes:
            raise ValueError("per-car agents need the same number of controlled dampers and observation channels "
                             f"on every car; got actions per car {[len(a) for a in self.act]} (use "
                             "controlled_dampers='all', 'lateral' or 'vertical')")
        self.n_act = sizes.pop()
        self.n_obs = obs_sizes.pop() + len(POSITION_FLAGS)
        self.flags = np.array([[c == 0, c == n_cars - 1] for c in range(n_cars)], dtype=np.float32)

    def split_obs(self, obs: np.ndarray) -> np.ndarray:
        """(n_cars, n_obs) agent observations from one base observation."""
        return np.concatenate([np.stack([obs[i] for i in self.obs]), self.flags], axis=1).astype(np.float32)

    def join_actions(self, actions: np.ndarray) -> np.ndarray:
        """One base action from (n_cars, n_act) agent actions."""
        out = np.empty(self.n_cars * self.n_act, dtype=np.float32)
        for c, idx in enumerate(self.act):
            out[idx] = actions[c]
        return out


def car_rewards(env: RewardWeights, info: Mapping[str, Any], point_power: float = 1.0,
                comfort_scale: np.ndarray | None = None) -> np.ndarray:
    """Per car: the sum of its reward terms (``reward.car_reward_terms``: comfort, its bogies' D2
    penalty, its dampers' energy and the shared termination term) from the base step's ``info``,
    by the formula of the base reward. ``point_power`` > 1 weighs a car's floor points towards its
    worst one (``car_reward_terms``); ``comfort_scale`` multiplies the comfort terms (``RelativeComfort``)."""
    terms = car_reward_terms(env, info, point_power, comfort_scale)
    total = terms[REWARD_TERMS[0]]
    for name in REWARD_TERMS[1:]:
        total = total + terms[name]
    return np.asarray(total, dtype=float)


def checked_point_power(comfort_point_power: float) -> float:
    """``car_rewards``' ``point_power`` as a vector env of cars takes it, or a clear error."""
    if not (np.isfinite(comfort_point_power) and comfort_point_power >= 1.0):
        raise ValueError(f"comfort_point_power = {comfort_point_power!r}: must be a finite number >= 1 "
                         "(1: the mean of a car's floor points; larger: towards its worst point)")
    return float(comfort_point_power)


def _train(env: gym.Env) -> MonorailTrainEnv:
    """The MonorailTrainEnv under ``env``'s wrappers (what every registered id makes); the per-car
    rewards are read from its full ``info``."""
    train = cast(MonorailTrainEnv, env.unwrapped)
    if train.info_level != "full":
        raise ValueError(f"info_level = {train.info_level!r}: the per-car view reads each car's statistics from "
                         "the full info; make the env with info_level='full'")
    return train


class MonorailPerCarEnv(_ParallelBase):
    """PettingZoo ``ParallelEnv``: every car of a ``MonorailTrainEnv`` is an agent (see the module)."""

    metadata: dict[str, Any] = {"name": "monorail_per_car_v1", "render_modes": ["rgb_array"]}

    def __init__(self, env: MonorailTrainEnv | str = "MonorailTrain-v1", **kwargs: Any):
        if isinstance(env, str):
            import monorail_env  # noqa: F401  (registers the ids)

            env = _train(gym.make(f"monorail_env:{env}", **kwargs))
        self.env = env
        # the whole train is rendered (SuperSuit's vector envs read render_mode)
        self.render_mode: str | None = env.render_mode
        self.metadata = {**type(self).metadata, "render_fps": env.metadata.get("render_fps")}
        self.slices = CarSlices(env)
        self.possible_agents = [names.car_name(c) for c in range(self.slices.n_cars)]
        self.agents: list[str] = []
        box_o = spaces.Box(-np.inf, np.inf, shape=(self.slices.n_obs,), dtype=np.float32)
        box_a = spaces.Box(-1.0, 1.0, shape=(self.slices.n_act,), dtype=np.float32)
        self.observation_spaces = dict.fromkeys(self.possible_agents, box_o)
        self.action_spaces = dict.fromkeys(self.possible_agents, box_a)

    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None):
        """``options``: the base env's reset options, except those that would change the agents; a key
        that is no reset option is ignored with a warning, one that looks like a typo of one is
        refused (``base_reset_options``)."""
        obs, info = self.env.reset(seed=seed, options=base_reset_options(options, foreign_keys="warn"))
        self.agents = list(self.possible_agents)
        per = self.slices.split_obs(obs)
        return {a: per[c] for c, a in enumerate(self.agents)}, {a: dict(info) for a in self.agents}

    def step(self, actions: dict[str, np.ndarray]):
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions: no action for agent(s) {missing}; every car acts each step")
        joined = self.slices.join_actions(np.stack([np.asarray(actions[a], dtype=np.float32) for a in self.agents]))
        obs, _, terminated, truncated, info = self.env.step(joined)
        per = self.slices.split_obs(obs)
        rew = car_rewards(self.env, info)
        agents = self.agents
        if terminated or truncated:
            self.agents = []
        return ({a: per[c] for c, a in enumerate(agents)}, {a: float(rew[c]) for c, a in enumerate(agents)},
                dict.fromkeys(agents, bool(terminated)), dict.fromkeys(agents, bool(truncated)),
                {a: dict(info) for a in agents})  # a dict each: wrappers add per-agent keys (SuperSuit)

    def render(self) -> np.ndarray | None:
        """The base env's frame of the whole train (``render_mode="rgb_array"`` at construction)."""
        return self.env.render()

    def close(self) -> None:
        self.env.close()


def per_car_policy_action(predict: Callable[[np.ndarray], np.ndarray], slices: CarSlices,
                          obs: np.ndarray) -> np.ndarray:
    """A base env's action from a shared per-car policy (``predict`` maps (n_cars, n_obs) to actions)."""
    return slices.join_actions(np.asarray(predict(slices.split_obs(obs)), dtype=np.float32))


class PerCarVecEnv(VecEnv):
    """SB3 ``VecEnv`` of ``len(env_fns) * n_cars`` sub-envs: every car of every train is one.

    ``comfort_point_power``: ``car_rewards``' ``point_power``. ``comfort_relative``: each car's
    comfort terms relative to its passive twin's ride over the episode so far (``reward.RelativeComfort``),
    so that per-cent changes weigh alike at every speed and beam class (the learner's reward only:
    ``info`` and the env's own reward keep their semantics). ``action_base``: a factory called with
    each train, whose object (``reset()``, ``combined_action(train_obs, joined_actions)``) turns the
    cars' joined actions into the train's, e.g. a classical law plus the agents' residual
    (``agents.residual.per_car_law_residual``); None: the cars' actions are the train's.
    ``termination_relative`` (needs the passive twin): no termination term in a window where the
    twin has lifted a stabilizing tyre too (its D2 at 1 at any step so far), so the learner is not
    charged for a window passive fails as well (on the line: AW3, class C at 70 km/h lifts off
    0.12 s in, whatever the dampers do, and charges every car -24 880 against rewards otherwise
    within -19 ... +21; docs/control_operating_range.md)."""

    def __init__(self, env_fns: Sequence[Callable[[], gym.Env]], num_threads: int | None = None,
                 comfort_point_power: float = 1.0, comfort_relative: bool = False,
                 action_base: Callable[[MonorailTrainEnv], Any] | None = None, termination_relative: bool = False):
        self.comfort_point_power = checked_point_power(comfort_point_power)
        if not isinstance(termination_relative, bool | np.bool_):
            raise ValueError(f"termination_relative = {termination_relative!r}: expected True (no termination term "
                             "where the passive twin has lifted off too) or False")
        if not isinstance(comfort_relative, bool | np.bool_):
            raise ValueError(f"comfort_relative = {comfort_relative!r}: expected True (each car's comfort relative "
                             "to its passive twin's ride so far, reward.RelativeComfort) or False")
        self.trains = [_train(fn()) for fn in env_fns]
        # the trains step in phases on threads (envs/vector.py): their physics runs on every core
        self._stepper = TrainStepper(self.trains, num_threads)
        self.slices = [CarSlices(e) for e in self.trains]
        n_cars = self.slices[0].n_cars
        if any(s.n_cars != n_cars for s in self.slices):
            raise ValueError("PerCarVecEnv: every train needs the same number of cars")
        self.n_cars = n_cars
        self._relative = [RelativeComfort(n_cars, self.comfort_point_power) for _ in self.trains] \
            if comfort_relative else None
        self._bases = [action_base(t) for t in self.trains] if action_base is not None else None
        self.termination_relative = bool(termination_relative)
        self._twin_lifted = np.zeros(len(self.trains), dtype=bool)  # per train, this episode so far
        self._train_obs: list[np.ndarray | None] = [None] * len(self.trains)  # what each base acts on
        s = self.slices[0]
        super().__init__(len(self.trains) * n_cars,
                         spaces.Box(-np.inf, np.inf, shape=(s.n_obs,), dtype=np.float32),
                         spaces.Box(-1.0, 1.0, shape=(s.n_act,), dtype=np.float32))
        self._actions: np.ndarray | None = None
        self._seeds: list[int | None] = [None] * len(self.trains)
        self._returns = np.zeros(self.num_envs)
        self._lengths = np.zeros(self.num_envs, dtype=int)

    def reset(self) -> np.ndarray:
        """Every train reset, with the seeds of ``seed()`` and the reset options of ``set_options()``
        (train i takes those of its first car, ``i * n_cars``), both used once."""
        options = [base_reset_options(self._options[i * self.n_cars]) for i in range(len(self.trains))]
        out = []
        for i, (env, sl) in enumerate(zip(self.trains, self.slices, strict=True)):
            obs, _ = env.reset(seed=self._seeds[i], options=options[i])
            self._seeds[i] = None
            self._restart_base(i, obs)
            out.append(sl.split_obs(obs))
            if self._relative is not None:
                self._relative[i].reset()
        self._reset_options()
        self._twin_lifted[:] = False
        self._returns[:] = 0.0
        self._lengths[:] = 0
        return np.concatenate(out)

    def _restart_base(self, i: int, obs: np.ndarray) -> None:
        """Train ``i``'s first observation of an episode, and its action base started afresh."""
        if self._bases is not None:
            self._bases[i].reset()
            self._train_obs[i] = obs

    def train_actions(self, actions: np.ndarray) -> list[np.ndarray]:
        """Each train's action from the cars' (``(n_trains, n_cars, n_act)``), through the action base."""
        joined = [sl.join_actions(a) for sl, a in zip(self.slices, actions, strict=True)]
        if self._bases is None:
            return joined
        if any(o is None for o in self._train_obs):
            raise RuntimeError("PerCarVecEnv: call reset() before step()")
        return [b.combined_action(o, a) for b, o, a in zip(self._bases, self._train_obs, joined, strict=True)]

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float32).reshape(len(self.trains), self.n_cars, -1)

    def step_wait(self):
        obs_out, rew_out, done_out, infos = [], [], [], []
        results = self._stepper.step(self.train_actions(self._actions))
        ended = [i for i, r in enumerate(results) if r[2] or r[3]]
        fresh = dict(zip(ended, self._stepper.map(lambda i: self.trains[i].reset(seed=self._seeds[i]), ended),
                         strict=True))
        for i, (env, sl) in enumerate(zip(self.trains, self.slices, strict=True)):
            obs, _, terminated, truncated, info = results[i]
            scale = self._relative[i].scale(info) if self._relative is not None else None
            rew = car_rewards(env, info, self.comfort_point_power, scale)
            if self.termination_relative:
                rew = self._without_shared_termination(i, info, rew)
            per = sl.split_obs(obs)
            done = terminated or truncated
            rows = slice(i * self.n_cars, (i + 1) * self.n_cars)
            self._returns[rows] += rew
            self._lengths[rows] += 1
            car_infos = []
            d2, d2_twin = info["d2"], info.get("baseline_d2")
            threshold = env.settings.d2_threshold
            for c in range(self.n_cars):
                # for a constraint on D2 (agents/constrained.py); the car's CMDP cost (reward.car_cost)
                ci: dict[str, Any] = {"car": c, "d2": float(d2[c]), "cost": car_cost(float(d2[c]), threshold)}
                if d2_twin is not None:
                    ci["baseline_d2"] = float(d2_twin[c])
                if done:
                    ci["terminal_observation"] = per[c]
                    ci["TimeLimit.truncated"] = bool(truncated and not terminated)
                    ci["episode"] = {"r": float(self._returns[rows][c]), "l": int(self._lengths[rows][c])}
                    if c == 0:
                        ci["episode_summary"] = info.get("episode_summary")
                car_infos.append(ci)
            if self._bases is not None:
                self._train_obs[i] = obs
            if done:
                obs, _ = fresh[i]
                self._seeds[i] = None
                self._restart_base(i, obs)
                per = sl.split_obs(obs)
                self._returns[rows] = 0.0
                self._lengths[rows] = 0
                if self._relative is not None:
                    self._relative[i].reset()
                self._twin_lifted[i] = False
            obs_out.append(per)
            rew_out.append(rew)
            done_out += [done] * self.n_cars
            infos += car_infos
        return (np.concatenate(obs_out), np.concatenate(rew_out).astype(np.float32), np.array(done_out), infos)

    def _without_shared_termination(self, i: int, info: Mapping[str, Any], rew: np.ndarray) -> np.ndarray:
        """Train ``i``'s car rewards less the termination term once its passive twin has lifted off. A
        diverged step (nothing measured, no twin's D2 either) keeps its term: passive did not diverge."""
        twin = info.get("baseline_d2")
        if twin is None:
            if "weighted_acceleration_ms" not in info:  # a diverged step
                return rew
            raise ValueError("termination_relative = True needs the passive twin: make the env with "
                             "comfort_baseline='passive_twin' (the v1 ids' default)")
        self._twin_lifted[i] |= bool(np.max(twin) >= LIFT_OFF_D2)
        return rew - float(info["reward_termination"]) if self._twin_lifted[i] else rew

    def seed(self, seed: int | None = None) -> list[int | None]:
        self._seeds = [None if seed is None else seed + i for i in range(len(self.trains))]
        return [s for s in self._seeds for _ in range(self.n_cars)]

    def close(self) -> None:
        self._stepper.close()
        for env in self.trains:
            env.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self.trains[i // self.n_cars], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for i in self._get_indices(indices):
            setattr(self.trains[i // self.n_cars], attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        return [getattr(self.trains[i // self.n_cars], method_name)(*method_args, **method_kwargs)
                for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self):  # pragma: no cover - no rendering through the per-car view
        return []


__all__ = ["AGENT_CHANGING_OPTIONS", "POSITION_FLAGS", "TYPO_SIMILARITY", "CarSlices", "MonorailPerCarEnv",
           "PerCarVecEnv", "base_reset_options", "car_rewards", "checked_point_power", "per_car_policy_action"]
