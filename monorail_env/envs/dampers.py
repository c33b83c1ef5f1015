"""Which dampers the agent commands: the ``controlled_dampers`` setting checked, and the chosen
dampers set up on the train (their mode, their rest command, the scales their actions map through).

The env (``MonorailTrainEnv``) calls ``checked_controlled_dampers`` when it validates its settings
and ``select_dampers`` once the train is built, since only the train knows its dampers' names.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..names import parse_damper_name
from ..physics.simulator import TrainSimulator

#: What ``controlled_dampers`` may name besides a list of dampers: every bogie damper, or one kind.
DAMPER_GROUPS = ("all", "lateral", "vertical")
#: Relative velocity (m/s) at which a damper's full-current force sets its force-command scale.
REFERENCE_DAMPER_VELOCITY_MPS = 0.1


def checked_controlled_dampers(cd: Any) -> str | tuple[str, ...]:
    """The ``controlled_dampers`` setting checked: a group name, or a tuple of distinct damper names
    (whether they exist is checked against the train, once it is built)."""
    if isinstance(cd, str):
        if cd not in DAMPER_GROUPS:
            raise ValueError(f"controlled_dampers = {cd!r}: allowed values are {list(DAMPER_GROUPS)} "
                             "or a list of damper names")
        return cd
    if not isinstance(cd, Sequence) or not cd or not all(isinstance(x, str) for x in cd):
        raise ValueError(f"controlled_dampers = {cd!r}: expected {list(DAMPER_GROUPS)} or a non-empty "
                         "list of damper names")
    if len(set(cd)) != len(cd):
        raise ValueError(f"controlled_dampers = {list(cd)!r}: each damper may appear only once")
    return tuple(cd)


@dataclass(frozen=True)
class DamperSelection:
    """The controlled dampers, in action order."""

    #: their rows among the simulator's dampers
    indices: np.ndarray
    #: their names (the env's ``action_names``)
    names: list[str]
    #: the force (N) action 1 commands in force mode: the full-current force at REFERENCE_DAMPER_VELOCITY_MPS;
    #: in active mode the actuators' force limit (issue 29 §2)
    force_scale_N: np.ndarray
    #: the coil current (A) action 1 commands in current mode
    max_current_A: np.ndarray


def select_dampers(sim: TrainSimulator, controlled: str | Sequence[str], mode: str) -> DamperSelection:
    """The dampers ``controlled`` names (``checked_controlled_dampers``' value) on ``sim``, put in
    action mode ``mode``; every other damper passive, and every damper at its rest command. Only the
    bogies' secondary dampers can be controlled (the inter-car dampers stay passive)."""
    slots = [int(i) for i in sim.controllable_damper_indices]
    all_names = sim.damper_names
    names = [all_names[i] for i in slots]
    if controlled == "all":
        idx = slots
    elif controlled in ("lateral", "vertical"):
        parsed = [parse_damper_name(all_names[i]) for i in slots]
        idx = [i for i, d in zip(slots, parsed, strict=True) if d is not None and d.kind == controlled]
    else:
        lookup = {all_names[i]: i for i in slots}
        unknown = [n for n in controlled if n not in lookup]
        if unknown and unknown[0] in all_names:
            raise ValueError(f"controlled_dampers: {unknown[0]!r} is a passive inter-car damper; only the "
                             "bogies' secondary dampers can be controlled")
        if unknown:
            raise ValueError(f"controlled_dampers: unknown damper {unknown[0]!r}; the {len(names)} dampers are "
                             f"named like {names[0]!r}, {names[1]!r}, {names[2]!r} (car0..car"
                             f"{sim.scenario.n_cars - 1}, front/rear bogie)")
        idx = [lookup[n] for n in controlled]
    ctrl_idx = np.array(idx, dtype=np.intp)
    sim.set_damper_mode(np.arange(len(all_names)), "passive")
    if mode != "passive":
        sim.set_damper_mode(ctrl_idx, mode)
    sim.damper_command[:] = sim.damper_rest_command
    force_scale_N = sim.damper_full_current_force_N(REFERENCE_DAMPER_VELOCITY_MPS)[ctrl_idx]
    if mode == "active":  # issue 29 §2: action 1 is the actuator's force limit
        force_scale_N = sim.actuator_force_limit_N[ctrl_idx].copy()
    return DamperSelection(indices=ctrl_idx, names=[all_names[i] for i in idx], force_scale_N=force_scale_N,
                           max_current_A=sim.damper_max_current_A[ctrl_idx])


__all__ = ["DAMPER_GROUPS", "REFERENCE_DAMPER_VELOCITY_MPS", "DamperSelection", "checked_controlled_dampers",
           "select_dampers"]
