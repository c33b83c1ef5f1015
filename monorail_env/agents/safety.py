"""A D2 safety layer: any controller's action handed back to the passive damper, car by car, while
that car's measured stabilizing-tyre imbalance nears the overturning limit.

Issue 27 asks for a learned controller that never raises the per-episode D2 maximum above passive's.
The learned policies and the law ride better than passive, but at crush load on the line they push
the stabilizing tyres harder than the passive dampers do (up to +0.09 in the D2 maximum, a tyre
lifting at 1.0). The guard measures what a real vehicle can (``observe_stabilizing_imbalance``: the
signed imbalance of each bogie's stabilizing tyres, as load cells on their arms read it) and, per
car, blends the controller's action towards the passive damper's:

    s = clip((D2_car - d2_on) / (d2_full - d2_on), 0, 1),   action = (1 - s) * a + s * a_passive,

``D2_car`` the larger of the car's two bogies', ``s`` held at its peak for ``hold_s`` after the
imbalance falls. ``a_passive`` is the action that makes the damper passive in the env's action mode:
0 for "passive_offset", "damping" and "active", and for "force" the passive damper's force at the
measured damper velocity (``observe_damper_state``) over the force scale. A safety layer of the
shielding kind (Alshiekh et al. 2018; Dalal et al. 2018's "safety layer" corrects actions the same
way, from a learned cost model where this one reads the constraint's own sensor). Its settings are
``agents/safety.yaml`` [E].
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .. import names
from ..config.validation import invalid, number
from .classical import controlled_passive_law, passive_damper_force_N

#: The settings of a guard (``agents/safety.yaml``'s ``d2_guard``).
GUARD_KEYS = ("d2_on", "d2_full", "hold_s")
#: The action modes whose passive action the guard knows (0, or the passive force for "force").
GUARDED_MODES = ("force", "passive_offset", "damping", "active")
#: ``monorail evaluate``'s prefix for a guarded controller: ``guarded:ppo:default``.
GUARD_PREFIX = "guarded:"


def safety_file() -> Path:
    """``$MONORAIL_SAFETY_FILE`` if set (another guard's settings, e.g. a study's candidates), else
    the packaged ``agents/safety.yaml``."""
    override = os.environ.get("MONORAIL_SAFETY_FILE")
    return Path(override) if override else Path(__file__).with_name("safety.yaml")


def load_guard_settings(path: str | Path | None = None) -> dict[str, float]:
    """The guard's settings from ``agents/safety.yaml`` (or ``path``), checked."""
    data = yaml.safe_load(Path(path or safety_file()).read_text()) or {}
    return checked_guard_settings(data.get("d2_guard"))


def checked_guard_settings(spec: Any) -> dict[str, float]:
    if not isinstance(spec, dict) or set(spec) != set(GUARD_KEYS):
        raise invalid("d2_guard", spec, f"a mapping with exactly the keys {list(GUARD_KEYS)}")
    on = number("d2_guard.d2_on", spec["d2_on"], 0.0, 1.0, lo_open=True)
    full = number("d2_guard.d2_full", spec["d2_full"], 0.0, 1.0, lo_open=True)
    if not full > on:
        raise invalid("d2_guard.d2_full", full, f"a value above d2_on = {on}")
    return {"d2_on": on, "d2_full": full, "hold_s": number("d2_guard.hold_s", spec["hold_s"], 0.0, None)}


class D2Guard:
    """The guard on one env (an unwrapped MonorailTrainEnv or one under wrappers)."""

    def __init__(self, env: Any, d2_on: float, d2_full: float, hold_s: float) -> None:
        settings = checked_guard_settings({"d2_on": d2_on, "d2_full": d2_full, "hold_s": hold_s})
        self.d2_on, self.d2_full, self.hold_s = settings["d2_on"], settings["d2_full"], settings["hold_s"]
        u = env.unwrapped
        s = u.observation_structure
        if "stabilizing_imbalance" not in s:
            raise ValueError("the D2 guard reads the stabilizing-tyre imbalance: make the env with "
                             "observe_stabilizing_imbalance=True")
        self.mode = u.config["action_mode"]
        if self.mode not in GUARDED_MODES:
            raise ValueError(f"action_mode = {self.mode!r}: the D2 guard knows the passive action of "
                             f"{list(GUARDED_MODES)} only")
        if self.mode == "force" and "damper_velocity" not in s:
            raise ValueError("the D2 guard in force mode needs the dampers' velocities: observe_damper_state=True")
        self._imbalance = s["stabilizing_imbalance"]
        self._damper_velocity = s.get("damper_velocity")
        n_cars = u.simulator.scenario.n_cars
        bogie_names = list(np.asarray(u.observation_names)[self._imbalance])
        self._bogie_car = np.array([names.car_of(n) for n in bogie_names])
        self._action_car = np.array([names.car_of(n) for n in u.action_names])
        self._n_cars = n_cars
        self._dt = float(u.dt)
        if self.mode == "force":
            self._passive_law = controlled_passive_law(env)
            self._scale = np.asarray(u.force_scale_N, dtype=float)
        self.reset()

    def reset(self) -> None:
        """At every episode start: no blend, nothing held."""
        self._held = np.zeros(self._n_cars)
        self._since_peak_s = np.zeros(self._n_cars)

    def passive_action(self, obs: np.ndarray) -> np.ndarray:
        """The action that makes every controlled damper passive, for the env's action mode."""
        if self.mode != "force":
            return np.zeros(len(self._action_car))
        v_rel = np.asarray(obs[self._damper_velocity], dtype=float)
        return np.clip(passive_damper_force_N(v_rel, *self._passive_law.T) / self._scale, -1.0, 1.0)

    def blend(self, obs: np.ndarray) -> np.ndarray:
        """Each car's share of the passive action now (0: the controller's, 1: passive). Call once per step."""
        imbalance = np.abs(np.asarray(obs[self._imbalance], dtype=float))
        d2_car = np.zeros(self._n_cars)
        np.maximum.at(d2_car, self._bogie_car, imbalance)
        now = np.clip((d2_car - self.d2_on) / (self.d2_full - self.d2_on), 0.0, 1.0)
        self._since_peak_s += self._dt
        rising = now >= self._held
        released = self._since_peak_s > self.hold_s
        self._held = np.where(rising | released, now, self._held)
        self._since_peak_s = np.where(rising, 0.0, self._since_peak_s)
        return self._held.copy()

    def apply(self, obs: np.ndarray, action: np.ndarray) -> np.ndarray:
        """The guarded action for ``obs`` (the observation the controller acted on)."""
        share = self.blend(obs)[self._action_car]
        guarded = (1.0 - share) * np.asarray(action, dtype=float) + share * self.passive_action(obs)
        return guarded.astype(np.float32)


class GuardedPolicy:
    """A ``predict(obs)`` policy with the D2 guard on its actions (``guarded:<controller>``)."""

    def __init__(self, policy: Any, guard: D2Guard) -> None:
        self.policy, self.guard = policy, guard

    def reset(self) -> None:
        self.guard.reset()
        if hasattr(self.policy, "reset"):
            self.policy.reset()

    def predict(self, obs: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        action, state = self.policy.predict(obs)
        return self.guard.apply(obs, action), state


def split_guarded(controller: str) -> tuple[str, bool]:
    """(the controller under the guard, whether it is guarded) of a controller name."""
    if controller.startswith(GUARD_PREFIX):
        inner = controller[len(GUARD_PREFIX):]
        if inner in ("passive", "mr_off") or inner.startswith(GUARD_PREFIX):
            raise ValueError(f"controller {controller!r}: guard a controller that acts (a law or a policy), once")
        return inner, True
    return controller, False
