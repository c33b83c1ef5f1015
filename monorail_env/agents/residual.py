"""Residual RL on top of a classical law: the agent learns a correction to, say, skyhook.

``action = clip(law(obs) + residual_scale * a, -1, 1)``: with a zero residual the wrapped env behaves
exactly as the classical law, so training starts from it and can only improve on it by learning
(residual policy learning; Silver et al. 2018, Johannink et al. 2019). ``residual_dampers`` limits
the learned part to the lateral or the vertical dampers (a smaller action space that learns
faster); the law still drives every controlled damper. The wrapper needs the env kwargs of
``classical.REQUIRED_ENV_KWARGS``. A ``gate`` (``LawResidual``, the per-car view's ``residual.gate``)
hands the residual dampers back to the law where the learned part is not trusted: at low speed and
near curves, where the per-car composite rode worse than passive on development seeds; its load term
blends the two by each car's payload (at crush load, below line speed, half and half rode better
than either alone: docs/control_operating_range.md, "The learned half's weight at crush load").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from ..names import parse_damper_name
from .classical import OFFSET_MODES, ClassicalPolicy, CurveProximity, train_speed_kmh

#: Which dampers the learned residual acts on.
RESIDUAL_DAMPERS = ("all", "lateral", "vertical")
#: Keys of ``LawResidual``'s ``gate`` (each optional; none: a gate that is always 1).
#: ``speed_kmh: [v_off, v_on]``: the speed weight, 0 at or below v_off, 1 at or above v_on, linear
#: between (km/h, the train's mean speed as the law's speed schedule reads it; 0 <= v_off < v_on);
#: absent: 1. ``curves: true``: the curve term, 1 minus ``classical.CurveProximity``'s per-car weight
#: (curvature or cant from ``curve_hold_s`` (s, >= 0, default 0) behind a car to ``curve_lead_m``
#: (m, >= 0, default 0) ahead of it, with its lag); ``curve_radius_below_m`` (m, > 0): only curves
#: tighter than that radius count, cant alone not (absent: any curvature or cant); absent or
#: false: none (and the curve keys are refused without it). ``load_weight: [w_empty, w_crush]``: a
#: load term, each car's weight ``w_empty + (w_crush - w_empty) * p_c`` with ``p_c`` the car's
#: passengers over its crush load (AW3; the layout's count, read at each reset, as a load-weighing valve
#: would give it, ``vehicle.layout``), both in
#: [0, 1]; absent: 1 (``[1, 0.5]`` blends the learned part half and half with the law at crush load).
#: ``load_speed_kmh: [v_full, v_none]`` (with ``load_weight`` only): the load term acts fully at or
#: below v_full, not at all at or above v_none, linearly between (km/h, as the speed term reads it).
GATE_KEYS = ("speed_kmh", "curves", "curve_lead_m", "curve_hold_s", "curve_radius_below_m", "load_weight",
             "load_speed_kmh")


def _is_number(value: Any) -> bool:
    """A finite real number (not a bool)."""
    return not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)


def _speed_pair(options: dict[str, Any], key: str, low: str, high: str) -> tuple[float, float]:
    """The gate's ``key``, a pair [low, high] of speeds (km/h, 0 <= low < high), or a ValueError naming it."""
    speeds = options[key]
    if not isinstance(speeds, (list, tuple)) or len(speeds) != 2:
        raise ValueError(f"gate.{key} = {speeds!r}: expected [{low}, {high}] (km/h, 0 <= {low} < {high})")
    a, b = (_gate_number(key, v) for v in speeds)
    if a >= b:
        raise ValueError(f"gate.{key} = {speeds!r}: {low} must be below {high} (km/h, 0 <= {low} < {high})")
    return a, b


def _gate_number(key: str, value: Any) -> float:
    """A finite real number >= 0 for the gate's ``key``, or a ValueError naming both."""
    if not _is_number(value) or value < 0:
        raise ValueError(f"gate.{key} = {value!r}: must be a finite number >= 0")
    return float(value)


@dataclass(frozen=True)
class Gate:
    """A parsed ``gate`` (``GATE_KEYS``): where the residual dampers follow the learned part (weight 1)
    and where the law (weight 0)."""

    speed_off_kmh: float | None = None
    speed_on_kmh: float | None = None
    curves: bool = False
    curve_lead_m: float = 0.0
    curve_hold_s: float = 0.0
    curve_radius_below_m: float | None = None
    load_weight: tuple[float, float] | None = None
    load_speed_kmh: tuple[float, float] | None = None

    @classmethod
    def parse(cls, options: Any) -> Gate:
        """The gate of a ``gate`` option (a mapping of ``GATE_KEYS``); a ValueError naming the key,
        its value and what is allowed for anything else."""
        if not isinstance(options, dict):
            raise ValueError(f"gate = {options!r}: expected a mapping with keys among {list(GATE_KEYS)}")
        unknown = sorted(set(options) - set(GATE_KEYS), key=str)
        if unknown:
            raise ValueError(f"gate[{unknown[0]!r}]: unknown key; allowed: {list(GATE_KEYS)}")
        off = on = None
        if "speed_kmh" in options:
            off, on = _speed_pair(options, "speed_kmh", "v_off", "v_on")
        curves = options.get("curves", False)
        if not isinstance(curves, bool):
            raise ValueError(f"gate.curves = {curves!r}: must be true or false")
        for key in ("curve_lead_m", "curve_hold_s", "curve_radius_below_m"):
            if key in options and not curves:
                raise ValueError(f"gate.{key} = {options[key]!r}: allowed only with curves: true (the curve term)")
        radius = None
        if options.get("curve_radius_below_m") is not None:
            radius = _gate_number("curve_radius_below_m", options["curve_radius_below_m"])
            if radius <= 0.0:
                raise ValueError(f"gate.curve_radius_below_m = {options['curve_radius_below_m']!r}: must be a "
                                 "radius > 0 (m)")
        load = None
        if "load_weight" in options:
            weights = options["load_weight"]
            if (not isinstance(weights, (list, tuple)) or len(weights) != 2
                    or not all(_is_number(w) and 0.0 <= w <= 1.0 for w in weights)):
                raise ValueError(f"gate.load_weight = {weights!r}: expected [w_empty, w_crush], each a number "
                                 "in [0, 1] (the learned part's weight at AW0 and at AW3)")
            load = (float(weights[0]), float(weights[1]))
        load_speed = None
        if "load_speed_kmh" in options:
            if load is None:
                raise ValueError(f"gate.load_speed_kmh = {options['load_speed_kmh']!r}: allowed only with "
                                 "load_weight (it fades the load term)")
            load_speed = _speed_pair(options, "load_speed_kmh", "v_full", "v_none")
        return cls(off, on, curves, _gate_number("curve_lead_m", options.get("curve_lead_m", 0.0)),
                   _gate_number("curve_hold_s", options.get("curve_hold_s", 0.0)), radius, load, load_speed)

    def speed_weight(self, speed_kmh: float) -> float:
        """1 at or above v_on, 0 at or below v_off, linear between (1 without a speed term)."""
        if self.speed_off_kmh is None or self.speed_on_kmh is None:
            return 1.0
        return float(np.clip((speed_kmh - self.speed_off_kmh) / (self.speed_on_kmh - self.speed_off_kmh), 0.0, 1.0))

    def load_weights(self, payload_fraction: np.ndarray) -> np.ndarray:
        """Per car, the load term at its payload fraction (passengers over crush load; 1 without one)."""
        p = np.asarray(payload_fraction, dtype=np.float64)
        if self.load_weight is None:
            return np.ones_like(p)
        empty, crush = self.load_weight
        p = np.clip(p, 0.0, 1.0)
        return (1.0 - p) * empty + p * crush  # exactly w_empty empty and w_crush at crush load

    def load_speed_share(self, speed_kmh: float) -> float:
        """How much of the load term acts at ``speed_kmh``: 1 at or below v_full, 0 at or above v_none,
        linear between (1 without ``load_speed_kmh``)."""
        if self.load_speed_kmh is None:
            return 1.0
        full, none = self.load_speed_kmh
        return float(np.clip((none - speed_kmh) / (none - full), 0.0, 1.0))


def payload_fraction(layout: Any) -> np.ndarray:
    """Per car, its passengers over its variant's crush load (AW3): 0 empty, 1 at AW3 (``vehicle.layout``)."""
    body = layout.vehicle.car_body
    out = []
    for car in layout.cars:
        crush = getattr(body, car.variant).passengers_aw3
        if crush <= 0:
            raise ValueError(f"vehicle car_body.{car.variant}.passengers_aw3 = {crush}: the gate's load_weight needs "
                             "a crush load > 0 passengers")
        out.append(car.passengers / crush)
    return np.array(out)


def _is_lateral(action_name: str) -> bool:
    """Whether a controlled damper (an action name, ``names.damper_name``) is a bogie's lateral damper."""
    damper = parse_damper_name(action_name)
    return damper is not None and damper.kind == "lateral"


def _car_of(action_name: str) -> int:
    """The car (0-based, the simulator's car order) of a controlled damper, as ClassicalPolicy reads it."""
    damper = parse_damper_name(action_name)
    if damper is None:
        raise ValueError(f"controlled damper {action_name!r}: not a lateral or vertical secondary damper")
    return damper.car


class LawResidual:
    """One train's combined action: ``clip(law(obs) + residual_scale * clip(residual, -1, 1), -1, 1)`` on
    the dampers of ``residual_index`` (the law alone on the others). The one formula of residual
    control here: ``ResidualWrapper`` (a whole-train agent) and the per-car view's ``residual`` option
    (``PerCarVecEnv(action_base=...)``, one agent per car) both call it.

    With a ``gate`` (``GATE_KEYS``), car c's dampers of ``residual_dampers`` get
    ``g_c * (the action above) + (1 - g_c) * (the law's own action there)``, with
    ``g_c = speed_weight * (1 - curve_weight_c) * (1 - share * (1 - load_weight_c))`` in [0, 1] per step
    (``share`` how much of the load term acts at the speed): g = 1 is the action above
    exactly, g = 0 the law on every damper."""

    def __init__(self, env: gym.Env, law: str = "skyhook", residual_scale: float = 0.5,
                 velocities: str = "estimated", gains: dict[str, dict[str, float]] | None = None,
                 residual_dampers: str = "all", law_dampers: str = "all", full_width: bool = False,
                 gate: dict[str, Any] | None = None) -> None:
        """``law_dampers``: where the law acts (elsewhere its action is 0: the passive damper in the
        offset modes, so only they allow a subset); ``full_width``: the residual given comes as one
        value per controlled damper (the per-car view's joined actions), of which those of
        ``residual_dampers`` are used; ``gate``: see the class help (None: no gate)."""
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
        self.gate = None if gate is None else Gate.parse(gate)
        # the car of each residual damper, which the gate's per-car weight applies to (as ClassicalPolicy's _car)
        self._residual_car = np.array([_car_of(names[i]) for i in self.residual_index], dtype=np.int64)
        #: The gate's last per-car weights g_c (None before the first gated step, or without a gate).
        self.gate_weight: np.ndarray | None = None
        self.reset()

    def reset(self) -> None:
        """A fresh law (and the gate's curve proximity) at every episode start: its filters forgotten,
        its dampers, scales and route map read again from the env (a reset's options may change the
        scenario)."""
        self.base = ClassicalPolicy(self._env, self.law, gains=self._gains, velocities=self._velocities)
        self._curve = (CurveProximity(self._env, self.gate.curve_lead_m, self.gate.curve_hold_s,
                                      self.gate.curve_radius_below_m)
                       if self.gate is not None and self.gate.curves else None)
        self._load_term = (None if self.gate is None or self.gate.load_weight is None else
                           self.gate.load_weights(payload_fraction(self._env.unwrapped.simulator.layout)))  # type: ignore[attr-defined]
        self.gate_weight = None

    def _gate_weights(self) -> np.ndarray:
        """Per car, ``g_c = speed_weight * (1 - curve_weight_c) * (1 - share * (1 - load_weight_c))`` at the
        simulator's present state, ``share`` the load term's at the speed (the curve proximity's lag
        advances: once per step)."""
        assert self.gate is not None
        n_cars = self._env.unwrapped.simulator.outputs["car_out"].shape[0]  # type: ignore[attr-defined]
        speed = train_speed_kmh(self._env)
        g = np.full(n_cars, self.gate.speed_weight(speed))
        if self._curve is not None:
            g = g * (1.0 - self._curve.step())
        if self._load_term is not None:
            g = g * (1.0 - self.gate.load_speed_share(speed) * (1.0 - self._load_term))
        return np.clip(g, 0.0, 1.0)

    def combined_action(self, obs: np.ndarray, residual: np.ndarray) -> np.ndarray:
        """The env action for the train observation ``obs`` (call once per step: the law's filters advance)."""
        law_action = np.asarray(self.base.predict(obs)[0], dtype=np.float64)
        combined = np.where(self.law_mask, law_action, 0.0)
        residual = np.asarray(residual, dtype=np.float64)
        if self.full_width:
            residual = residual[self.residual_index]
        combined[self.residual_index] += self.residual_scale * np.clip(residual, -1.0, 1.0)
        combined = np.clip(combined, -1.0, 1.0)
        if self.gate is not None:
            self.gate_weight = self._gate_weights()
            g, idx = self.gate_weight[self._residual_car], self.residual_index
            # where g is 1 the action is today's untouched (bit for bit), elsewhere the blend with the law
            combined[idx] = np.where(g < 1.0, g * combined[idx] + (1.0 - g) * law_action[idx], combined[idx])
        return combined.astype(np.float32)


#: Keys of the per-car view's ``residual`` option (``residual_dampers``, ``law_dampers`` and ``gate`` as
#: ``LawResidual``'s: e.g. the law alone on the lateral dampers and the agents alone on the vertical).
PER_CAR_RESIDUAL_KEYS = ("law", "residual_scale", "velocities", "gains", "residual_dampers", "law_dampers", "gate")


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
    if options.get("gate") is not None:
        Gate.parse(options["gate"])  # refused here, before any env is made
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
