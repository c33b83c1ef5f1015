"""A set speed for the kernel's PI speed controller that makes the train follow a planned v(s).

The kernel's controller (``kernel._speed_controller``) pushes every car with the same force
``F = kp e + ki int(e) dt`` on the error ``e = v_set - v_mean``. Commanding ``v_set = v_plan + d``
with ``kp d + ki int(d) dt = m a_plan`` (m the mass per car, a_plan the plan's dv/dt there) adds
exactly ``m a_plan`` to the feedback force, since the controller is linear: a feedforward of the
force the plan's acceleration needs, passed through the set speed, so the kernel is unchanged.
Exact while the traction is not saturated; the feedback still corrects everything else (rolling
resistance, coupler dynamics). Without it, the PI lags a ramp and overshoots where the plan's
acceleration changes: on the reference line's jerk-limited plan, a rigid train with the shipped
gains is 0.56 m/s off it where braking follows traction before the R100 curve, the whole 2 km/h
operating margin (tests/physics/test_speed_reference.py); with it, within 0.05 m/s.

On a graded route the force the plan needs includes gravity along the beam: ``gravity_along_mps2``
gives, for the head car's position, the train's mean g sin(gamma) over its cars (mass-weighted, m/s^2,
> 0 climbing), and ``m`` times it joins the feedforward, so a climb is not met by the integrator's
lag alone.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from typing import Protocol

import numpy as np


class Plan(Protocol):
    """What a follower reads of a plan: its nodes (m), its speeds there (m/s) and v(s)."""

    @property
    def s_m(self) -> np.ndarray: ...

    @property
    def v_mps(self) -> np.ndarray: ...

    def speed_mps(self, s_m: float) -> float: ...


class ProfileFollower:
    """Set speeds along a speed plan (``track.route.SpeedProfile``) for one simulator; call ``reset``
    at each episode's start and the instance once per control step with the head car's position."""

    def __init__(self, plan: Plan, mass_per_car_kg: float, kp_Nspm: float, ki_Npm: float,
                 gravity_along_mps2: Callable[[float], float] | None = None) -> None:
        if not (math.isfinite(mass_per_car_kg) and mass_per_car_kg > 0):
            raise ValueError(f"mass_per_car_kg = {mass_per_car_kg!r}: must be > 0 kg")
        if not (math.isfinite(kp_Nspm) and kp_Nspm > 0):
            raise ValueError(f"kp_Nspm = {kp_Nspm!r}: must be > 0 N s/m (the feedforward passes the proportional gain)")
        if not (math.isfinite(ki_Npm) and ki_Npm >= 0):
            raise ValueError(f"ki_Npm = {ki_Npm!r}: must be >= 0 N/m")
        self.plan = plan
        self.gravity_along_mps2 = gravity_along_mps2
        self.mass_per_car_kg = float(mass_per_car_kg)
        self.kp, self.ki = float(kp_Nspm), float(ki_Npm)
        s = np.asarray(plan.s_m, dtype=float)
        self._s = s
        self._acc = 0.5 * np.diff(np.asarray(plan.v_mps, dtype=float) ** 2) / np.diff(s)
        # the per-step lookup in Python lists (bisect): numpy's call overhead on a scalar is most of it
        self._s_list: list[float] = s.tolist()
        self._acc_list: list[float] = self._acc.tolist()
        self._integral = 0.0  # int(d) dt [m]

    def reset(self) -> None:
        """Start anew (the controller's integrator is preset to the rolling resistance at each reset)."""
        self._integral = 0.0

    def acceleration_mps2(self, s_m: float) -> float:
        """The plan's dv/dt at s [m/s^2] (constant between its nodes)."""
        s = float(s_m)
        if s != s:  # NaN: where numpy's search puts it (the last interval)
            return self._acc_list[-1]
        i = bisect.bisect_right(self._s_list, s) - 1  # numpy's searchsorted(side="right") - 1
        return self._acc_list[min(max(i, 0), len(self._acc_list) - 1)]

    def __call__(self, s_m: float, dt_s: float) -> float:
        """The set speed [m/s, >= 0] for the next ``dt_s`` seconds with the head car at ``s_m``."""
        need = self.acceleration_mps2(s_m)
        if self.gravity_along_mps2 is not None:
            need += self.gravity_along_mps2(s_m)
        d = (self.mass_per_car_kg * need - self.ki * self._integral) / self.kp
        self._integral += d * dt_s
        return max(0.0, self.plan.speed_mps(s_m) + d)
