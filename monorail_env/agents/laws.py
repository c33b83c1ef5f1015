"""Classical semi-active damper laws (each function cites its source), as desired damper forces.

Conventions, for one damper: ``v_body`` is the car body's absolute velocity at the damper along its
axis, ``v_wheel`` the bogie's, ``v_rel = v_body - v_wheel`` the damper's extension rate, ``a_body``
the body's absolute acceleration there. Every law returns the desired force on the car body along
the axis (N); a passive damper gives ``-c * v_rel``. The laws only ever ask for forces that oppose
``v_rel`` (or the minimum damping), so a semi-active damper can realise them up to its limits.
All functions are vectorised over dampers (numpy arrays of the same shape).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def passive(v_rel: ArrayLike, c: float) -> Array:
    """A linear viscous damper."""
    return -c * np.asarray(v_rel, float)


def skyhook_on_off(v_body: ArrayLike, v_rel: ArrayLike, c_min: float, c_max: float) -> Array:
    """Karnopp, Crosby & Harwood (1974): c_max when v_body * v_rel > 0, else c_min."""
    vb, vr = np.asarray(v_body, float), np.asarray(v_rel, float)
    return -np.where(vb * vr > 0.0, c_max, c_min) * vr


def skyhook_continuous(v_body: ArrayLike, v_rel: ArrayLike, c_sky: float, c_min: float) -> Array:
    """Clipped continuous skyhook: -c_sky * v_body when v_body * v_rel > 0, else -c_min * v_rel."""
    vb, vr = np.asarray(v_body, float), np.asarray(v_rel, float)
    return np.where(vb * vr > 0.0, -c_sky * vb, -c_min * vr)


def groundhook(v_wheel: ArrayLike, v_rel: ArrayLike, c_gnd: float, c_min: float) -> Array:
    """Valasek et al. (1997): +c_gnd * v_wheel when -v_wheel * v_rel > 0, else -c_min * v_rel.

    The force on the body is the reaction of -c_gnd * v_wheel on the bogie; it opposes v_rel exactly
    when -v_wheel * v_rel > 0.
    """
    vw, vr = np.asarray(v_wheel, float), np.asarray(v_rel, float)
    return np.where(-vw * vr > 0.0, c_gnd * vw, -c_min * vr)


def hybrid(v_body: ArrayLike, v_wheel: ArrayLike, v_rel: ArrayLike, gain: float, alpha: float,
           c_min: float) -> Array:
    """Ahmadian & Pare (2000): F = -G [alpha sigma_sky - (1 - alpha) sigma_gnd], minimum damping otherwise.

    sigma_sky = v_body if v_body * v_rel > 0 else 0; sigma_gnd = v_wheel if -v_wheel * v_rel > 0 else 0;
    the force is kept dissipative (it never pushes along v_rel).
    """
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha = {alpha!r}: must be in [0, 1]")
    vb, vw, vr = (np.asarray(x, float) for x in (v_body, v_wheel, v_rel))
    s_sky = np.where(vb * vr > 0.0, vb, 0.0)
    s_gnd = np.where(-vw * vr > 0.0, vw, 0.0)
    f = -gain * (alpha * s_sky - (1.0 - alpha) * s_gnd)
    f = np.where(f * vr > 0.0, 0.0, f)  # cannot push
    return np.where(np.abs(f) > c_min * np.abs(vr), f, -c_min * vr)


def add(a_body: ArrayLike, v_rel: ArrayLike, c_min: float, c_max: float) -> Array:
    """Savaresi et al. (2005), acceleration-driven damper: c_max when a_body * v_rel > 0, else c_min."""
    ab, vr = np.asarray(a_body, float), np.asarray(v_rel, float)
    return -np.where(ab * vr > 0.0, c_max, c_min) * vr


def sh_add(a_body: ArrayLike, v_body: ArrayLike, v_rel: ArrayLike, crossover_radps: float, c_min: float,
           c_max: float) -> Array:
    """Savaresi & Spelta (2007): skyhook below the crossover frequency, ADD above it."""
    ab, vb, vr = (np.asarray(x, float) for x in (a_body, v_body, v_rel))
    use_sky = ab**2 - crossover_radps**2 * vb**2 <= 0.0
    on = np.where(use_sky, vb * vr > 0.0, ab * vr > 0.0)
    return -np.where(on, c_max, c_min) * vr


def modal_skyhook(f_sky: ArrayLike, v_rel: ArrayLike, c_min: float, c_passive: float = 0.0) -> Array:
    """Modal skyhook, clipped: ``f_sky`` is each damper's share of the skyhook forces on the car body's
    rigid modes (``ClassicalPolicy`` builds it from sway, yaw, roll, bounce and pitch velocities, as
    in modal control of active secondary suspensions: Goodall & Mei, Handbook of Railway Vehicle
    Dynamics, 2006, ch. 11), plus ``-c_passive * v_rel``, a passive part (skyhook-plus-passive, as
    active secondary suspensions keep a passive damper in parallel; 0 by default). A damper gives
    that force where it resists ``v_rel``, else ``-c_min * v_rel``; with equal modal gains and no
    passive part this is the per-damper continuous skyhook, with no skyhook gain the passive damper."""
    vr = np.asarray(v_rel, float)
    f = np.asarray(f_sky, float) - c_passive * vr
    return np.where(f * vr < 0.0, f, -c_min * vr)


def skyhook_active(v_body: ArrayLike, v_rel: ArrayLike, c_sky: float, c_rel: float) -> Array:
    """Karnopp, Crosby & Harwood (1974), the ideal (fully active) skyhook with a relative damper:
    ``-c_sky * v_body - c_rel * v_rel`` at every instant, pushing where it must. The semi-active
    ``skyhook_continuous`` is this law clipped to the dissipative half-plane (with c_min for c_rel);
    only a force actuator (``action_mode="active"``) can realise it, within its force limit."""
    vb, vr = np.asarray(v_body, float), np.asarray(v_rel, float)
    return -c_sky * vb - c_rel * vr


@dataclass(frozen=True)
class Signals:
    """What a law reads for a group of dampers (arrays of one shape): the body's and the bogie's
    absolute velocities along each damper's axis, its extension rate, the body's acceleration there,
    and, for the modal skyhook, each damper's share of the modal skyhook forces."""

    v_body: Array
    v_wheel: Array
    v_rel: Array
    a_body: Array
    modal_share: Array | None = None


@dataclass(frozen=True)
class Law:
    """A law in the registry: the gains it reads per damper group and its desired force."""

    gains: Mapping[str, tuple[str, ...]]
    force: Callable[[Signals, Mapping[str, float]], Array]


def _modal_share(s: Signals) -> Array:
    """The modal skyhook's shares, which ClassicalPolicy computes for that law (None for the others)."""
    if s.modal_share is None:
        raise ValueError("the modal skyhook needs Signals.modal_share")
    return s.modal_share


def _both(*keys: str) -> dict[str, tuple[str, ...]]:
    return {"lateral": keys, "vertical": keys}


#: Every law: one place to add one (its function above, its gains here, their values in
#: agents/controllers.yaml). ``ClassicalPolicy`` and ``monorail evaluate`` / ``tune`` read it.
REGISTRY: dict[str, Law] = {
    "passive": Law(_both("c"), lambda s, g: passive(s.v_rel, g["c"])),
    "skyhook_on_off": Law(_both("c_min", "c_max"),
                          lambda s, g: skyhook_on_off(s.v_body, s.v_rel, g["c_min"], g["c_max"])),
    "skyhook": Law(_both("c_sky", "c_min"), lambda s, g: skyhook_continuous(s.v_body, s.v_rel, g["c_sky"], g["c_min"])),
    "skyhook_active": Law(_both("c_sky", "c_rel"),
                          lambda s, g: skyhook_active(s.v_body, s.v_rel, g["c_sky"], g["c_rel"])),
    "groundhook": Law(_both("c_gnd", "c_min"), lambda s, g: groundhook(s.v_wheel, s.v_rel, g["c_gnd"], g["c_min"])),
    "hybrid": Law(_both("gain", "alpha", "c_min"),
                  lambda s, g: hybrid(s.v_body, s.v_wheel, s.v_rel, g["gain"], g["alpha"], g["c_min"])),
    "add": Law(_both("c_min", "c_max"), lambda s, g: add(s.a_body, s.v_rel, g["c_min"], g["c_max"])),
    "sh_add": Law(_both("c_min", "c_max", "crossover_hz"),
                  lambda s, g: sh_add(s.a_body, s.v_body, s.v_rel, 2 * math.pi * g["crossover_hz"], g["c_min"],
                                      g["c_max"])),
    "modal_skyhook": Law({"lateral": ("c_sway", "c_yaw", "sway_point_below_floor_m", "c_min"),
                          "vertical": ("c_bounce", "c_pitch", "c_roll", "c_min")},
                         lambda s, g: modal_skyhook(_modal_share(s), s.v_rel, g["c_min"], g.get("c_passive", 0.0))),
}
LAWS = tuple(REGISTRY)
#: The laws that ask for forces a semi-active damper cannot give: they drive the force actuators of
#: ``action_mode="active"`` (issue 29 §2) instead of the MR dampers.
ACTIVE_LAWS: tuple[str, ...] = ("skyhook_active",)
