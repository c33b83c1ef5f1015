"""Residual RL on top of a classical law: the agent learns a correction to, say, skyhook.

``action = clip(law(obs) + residual_scale * a, -1, 1)``: with a zero residual the wrapped env behaves
exactly as the classical law, so training starts from it and can only improve on it by learning
(residual policy learning; Silver et al. 2018, Johannink et al. 2019). ``residual_dampers`` limits
the learned part to the lateral or the vertical dampers (a smaller action space that learns
faster); the law still drives every controlled damper. The wrapper needs the env kwargs of
``classical.REQUIRED_ENV_KWARGS``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from ..names import parse_damper_name
from .classical import OFFSET_MODES, ClassicalPolicy

#: Which dampers the learned residual acts on.
RESIDUAL_DAMPERS = ("all", "lateral", "vertical")


def _is_lateral(action_name: str) -> bool:
    """Whether a controlled damper (an action name, ``names.damper_name``) is a bogie's lateral damper."""
    damper = parse_damper_name(action_name)
    return damper is not None and damper.kind == "lateral"


class LawResidual:
    """One train's combined action: ``clip(law(obs) + residual_scale * clip(residual, -1, 1), -1, 1)`` on
    the dampers of ``residual_index`` (the law alone on the others). The one formula of residual
    control here: ``ResidualWrapper`` (a whole-train agent) and the per-car view's ``residual`` option
    (``PerCarVecEnv(action_base=...)``, one agent per car) both call it."""

    def __init__(self, env: gym.Env, law: str = "skyhook", residual_scale: float = 0.5,
                 velocities: str = "estimated", gains: dict[str, dict[str, float]] | None = None,
                 residual_dampers: str = "all", law_dampers: str = "all", full_width: bool = False) -> None:
        """``law_dampers``: where the law acts (elsewhere its action is 0: the passive damper in the
        offset modes, so only they allow a subset); ``full_width``: the residual given comes as one
        value per controlled damper (the per-car view's joined actions), of which those of
        ``residual_dampers`` are used."""
        if not 0.0 < float(residual_scale) <= 2.0:
            raise ValueError(f"residual_scale = {residual_scale!r}: must be in (0, 2]")
        for name, value in (("residual_dampers", residual_dampers), ("law_dampers", law_dampers)):
            if value not in RESIDUAL_DAMPERS:
                raise ValueError(f"{name} = {value!r}: allowed values are {list(RESIDUAL_DAMPERS)}")
        names = env.unwrapped.action_names  # type: ignore[attr-defined]  # a MonorailTrainEnv under the wrappers

        def subset(which: str) -> np.ndarray:
            return np.array([i for i, n in enumerate(names) if which == "all"
                             or (which == "lateral") == _is_lateral(n)], dtype=int)

        self.residual_index = subset(residual_dampers)
        if self.residual_index.size == 0:
            raise ValueError(f"residual_dampers = {residual_dampers!r}: none of the controlled dampers {names}")
        mode = env.unwrapped.config["action_mode"]  # type: ignore[attr-defined]
        if law_dampers != "all" and mode not in OFFSET_MODES:
            raise ValueError(f"law_dampers = {law_dampers!r}: needs an action mode whose 0 is the passive damper "
                             f"({list(OFFSET_MODES)}); the env's is {mode!r}")
        self.law_mask = np.zeros(len(names), dtype=bool)
        self.law_mask[subset(law_dampers)] = True
        self.full_width = bool(full_width)
        self.law, self.residual_scale = law, float(residual_scale)
        self._env, self._gains, self._velocities = env, gains, velocities
        self.base = ClassicalPolicy(env, law, gains=gains, velocities=velocities)

    def reset(self) -> None:
        """A fresh law at every episode start: its filters forgotten, its dampers and scales read
        again from the env (a reset's options may change the scenario)."""
        self.base = ClassicalPolicy(self._env, self.law, gains=self._gains, velocities=self._velocities)

    def combined_action(self, obs: np.ndarray, residual: np.ndarray) -> np.ndarray:
        """The env action for the train observation ``obs`` (call once per step: the law's filters advance)."""
        combined = np.where(self.law_mask, np.asarray(self.base.predict(obs)[0], dtype=np.float64), 0.0)
        residual = np.asarray(residual, dtype=np.float64)
        if self.full_width:
            residual = residual[self.residual_index]
        combined[self.residual_index] += self.residual_scale * np.clip(residual, -1.0, 1.0)
        return np.clip(combined, -1.0, 1.0).astype(np.float32)


#: Keys of the per-car view's ``residual`` option (``residual_dampers`` and ``law_dampers`` as
#: ``LawResidual``'s: e.g. the law alone on the lateral dampers and the agents alone on the vertical).
PER_CAR_RESIDUAL_KEYS = ("law", "residual_scale", "velocities", "gains", "residual_dampers", "law_dampers")


def per_car_law_residual(options: dict[str, Any]):
    """The per-car view's ``residual`` option (the keys of ``PER_CAR_RESIDUAL_KEYS``) as
    ``PerCarVecEnv``'s ``action_base``: a ``LawResidual`` on each train that takes the cars' joined
    actions (``full_width``), so each car's agent acts on its own dampers of ``residual_dampers``."""
    if not isinstance(options, dict):
        raise ValueError(f"per_car.residual = {options!r}: expected a mapping with keys {list(PER_CAR_RESIDUAL_KEYS)}")
    unknown = sorted(set(options) - set(PER_CAR_RESIDUAL_KEYS))
    if unknown:
        raise ValueError(f"per_car.residual[{unknown[0]!r}]: unknown key; allowed: {list(PER_CAR_RESIDUAL_KEYS)}")
    if "law" not in options:
        raise ValueError(f"per_car.residual = {options!r}: needs 'law' (one of the classical laws)")
    return lambda train: LawResidual(train, full_width=True, **options)



class ResidualWrapper(gym.Wrapper):
    """Adds a classical law's action to the agent's (scaled) residual action (``LawResidual``)."""

    def __init__(self, env: gym.Env, law: str = "skyhook", residual_scale: float = 0.5,
                 velocities: str = "estimated", gains: dict[str, dict[str, float]] | None = None,
                 residual_dampers: str = "all") -> None:
        """``gains`` pins the law's gains (as in agents/controllers.yaml); None reads that file, so a
        policy trained without pinned gains follows later edits of the file."""
        super().__init__(env)
        self.combiner = LawResidual(env, law, residual_scale, velocities, gains, residual_dampers)
        self.residual_index = self.combiner.residual_index
        self.residual_dampers = residual_dampers
        self.action_space = gym.spaces.Box(-1.0, 1.0, (self.residual_index.size,), np.float32)
        self.law, self.residual_scale, self.velocities = law, float(residual_scale), velocities
        self._obs: np.ndarray | None = None

    @property
    def base(self) -> ClassicalPolicy:
        return self.combiner.base

    def reset(self, **kwargs: Any):
        obs, info = self.env.reset(**kwargs)
        self.combiner.reset()
        self._obs = obs
        return obs, info

    def combined_action(self, obs: np.ndarray, residual: np.ndarray) -> np.ndarray:
        return self.combiner.combined_action(obs, residual)

    def step(self, action: Any):
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        combined = self.combined_action(self._obs, np.asarray(action, dtype=np.float64))
        obs, reward, terminated, truncated, info = self.env.step(combined)
        self._obs = obs
        info["residual_action"] = np.asarray(action, dtype=np.float32)
        return obs, reward, terminated, truncated, info
