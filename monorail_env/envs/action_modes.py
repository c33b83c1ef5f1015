"""The env's action modes, declared once: each mode's name, what its step puts in ``info``, a one-line
description and how an action (in [-1, 1], one per controlled damper) becomes the damper command.

The env's ``action_mode`` check and its per-step command, the settings' help text and ``monorail
fuzz``'s draw are derived from ``MODES``. Each action mode drives the simulator's damper mode of the
same name (``physics.simulator.TrainSimulator.DAMPER_MODES``, which maps it to the force kernel's
mode code): the physics layer cannot import this module, so the names are matched by a test
(tests/envs/test_actions.py) rather than declared there from here. Kept free of heavy imports
(numpy only): ``envs.settings`` reads it, and ``import monorail_env`` must stay light.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable

import numpy as np

#: Damping mode: action +1 asks for this many times the passive damper's force (the MR damper's
#: full-current force caps it); 8 reaches that cap at the dampers' usual 0.02-0.1 m/s.
FORCE_RATIO_MAX = 8.0
#: Deprecated name of ``FORCE_RATIO_MAX`` (a ratio of forces, not a damping ratio zeta).
DAMPING_RATIO_MAX = FORCE_RATIO_MAX


def force_ratio(action: np.ndarray) -> np.ndarray:
    """Damping-mode command: the ratio of the commanded force to the passive damper's force at the same
    velocity (not a damping ratio zeta). 0 is the passive damper, -1 the MR damper's off state (ratio
    0), +1 FORCE_RATIO_MAX; linear below 0, geometric above."""
    return np.where(action > 0.0, FORCE_RATIO_MAX ** np.maximum(action, 0.0), 1.0 + np.minimum(action, 0.0))


def damping_ratio(action: np.ndarray) -> np.ndarray:
    """Deprecated name of ``force_ratio``."""
    warnings.warn("monorail_env.envs.action_modes.damping_ratio is deprecated (it is a force ratio, not a "
                  "damping ratio zeta); use force_ratio", DeprecationWarning, stacklevel=2)
    return force_ratio(action)


#: (action, force scale F_scale in N, maximum coil current in A), per controlled damper -> the command.
CommandMap = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


def _force_command(action: np.ndarray, force_scale_N: np.ndarray, max_current_A: np.ndarray) -> np.ndarray:
    """N: ``a * F_scale`` (force mode's force, passive_offset and active modes' offset; active mode's
    F_scale is the actuator's force limit)."""
    return action * force_scale_N


def _current_command(action: np.ndarray, force_scale_N: np.ndarray, max_current_A: np.ndarray) -> np.ndarray:
    """A: ``(a + 1) / 2 * I_max``, -1 off, +1 full current."""
    return (action + 1.0) * 0.5 * max_current_A


def _damping_command(action: np.ndarray, force_scale_N: np.ndarray, max_current_A: np.ndarray) -> np.ndarray:
    """The ratio to the passive damper's force (``force_ratio``)."""
    return force_ratio(action)


@dataclasses.dataclass(frozen=True)
class ActionMode:
    """One action mode: its ``action_mode`` name (also the simulator's damper mode it sets), the
    ``info`` key of the step's command (None: it commands nothing), what it means, the action's map
    to the damper command (None: actions are validated and ignored) and whether ``info`` also
    reports the lagged coil current (``damper_current``, A)."""

    name: str
    info_key: str | None
    description: str
    command: CommandMap | None
    reports_current: bool = False


#: Every action mode, in the order the docs and ``monorail fuzz``'s draw list them (the fuzz's
#: seeded draws index this tuple: a new mode goes at the end).
MODES: tuple[ActionMode, ...] = (
    ActionMode("force", "commanded_damper_force",
               "a signed force command a * F_scale (N); the damper realises the feasible force closest to it",
               _force_command),
    ActionMode("current", "commanded_damper_current",
               "the normalised coil current, (a + 1) / 2 * I_max (A)", _current_command, reports_current=True),
    ActionMode("damping", "commanded_damping_ratio",
               "a ratio r(a) to the passive damper's force (0: passive, -1: MR off, +1: FORCE_RATIO_MAX)",
               _damping_command),
    ActionMode("passive_offset", "commanded_damper_force_offset",
               "a force a * F_scale (N) added to the passive damper's force (0: passive)", _force_command),
    ActionMode("passive", None, "the passive hydraulic dampers; actions are validated and ignored", None),
    ActionMode("active", "commanded_actuator_force",
               "a force a * F_limit (N) of a force actuator beside the passive damper (0: passive; fully "
               "active: it may push; vehicle.actuator's force, stroke and bandwidth limits)", _force_command),
)
#: The ``action_mode`` names, in ``MODES`` order.
ACTION_MODES: tuple[str, ...] = tuple(m.name for m in MODES)
#: Each mode by its name.
MODE_BY_NAME: dict[str, ActionMode] = {m.name: m for m in MODES}
#: Per commanding action mode, the ``info`` key of the step's command (force mode's N, the current's A, ...).
COMMAND_INFO_KEYS: dict[str, str] = {m.name: m.info_key for m in MODES if m.info_key is not None}


def names_in_words() -> str:
    """The mode names as the docs list them: ``"force", "current", ... or "passive"``."""
    quoted = [f'"{name}"' for name in ACTION_MODES]
    return ", ".join(quoted[:-1]) + " or " + quoted[-1]
