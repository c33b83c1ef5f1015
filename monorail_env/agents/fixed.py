"""Non-learned controllers by name, for evaluations and the lines beside learning curves.

``passive`` (the hydraulic dampers), ``mr_off`` (MR dampers at zero current), a law of
``laws.LAWS`` (``@true`` for the simulator's exact velocities; ``@offset`` commanding its force as an
offset on the passive damper's, ``action_mode="passive_offset"``) and ``lqr_oracle`` (the full-state
clipped-optimal LQR of ``oracle.py``: reads the exact state, an upper reference), and for the force
actuators of ``action_mode="active"`` (issue 29 §2) ``lqr_oracle_active`` (the same LQR without the
dissipativity clip) and the active law ``skyhook_active``. One place says
which env kwargs each needs and builds its policy, so ``monorail evaluate`` and the learning-curve
references cannot disagree.
"""

from __future__ import annotations

from typing import Any

from . import laws

ORACLE = "lqr_oracle"
#: The active oracle (issue 29 §2): the same design on the force actuators, unclipped.
ACTIVE_ORACLE = "lqr_oracle_active"
ORACLES = (ORACLE, ACTIVE_ORACLE)
#: A law's options after "@": the simulator's exact velocities, or its force as an offset on the
#: passive damper's (the passive part at the instant's velocity: on the development seeds it rides
#: better on both axes than the force command, docs/control_operating_range.md).
LAW_OPTIONS = ("true", "offset")


def is_fixed(controller: str) -> bool:
    """Whether ``controller`` names a non-learned controller."""
    return controller in ("passive", "mr_off", *ORACLES) or controller.split("@")[0] in laws.LAWS


def env_kwargs_for(controller: str) -> dict[str, Any]:
    """The env kwargs ``controller`` needs (merged over the scenario's)."""
    from .classical import required_env_kwargs
    from .oracle import ACTIVE_ENV_KWARGS
    from .oracle import REQUIRED_ENV_KWARGS as ORACLE_KWARGS

    if controller == "passive":
        return {"action_mode": "passive", "observe_damper_state": True}
    if controller == "mr_off":
        return {"action_mode": "force", "observe_damper_state": True}
    if controller == ORACLE:
        return {**ORACLE_KWARGS, "observe_damper_state": True}
    if controller == ACTIVE_ORACLE:
        return {**ACTIVE_ENV_KWARGS, "observe_damper_state": True}
    name, at, option = controller.partition("@")
    if name in laws.LAWS:
        if at and option not in LAW_OPTIONS:
            raise ValueError(f"controller {controller!r}: a law's option is one of {['@' + o for o in LAW_OPTIONS]}")
        kwargs = required_env_kwargs(name)
        if option == "offset":
            if kwargs["action_mode"] != "force":
                raise ValueError(f"controller {controller!r}: @offset is for the semi-active laws; {name} is active")
            kwargs["action_mode"] = "passive_offset"
        return kwargs
    raise ValueError(f"controller {controller!r}: use passive, mr_off, {ORACLE}, {ACTIVE_ORACLE} or one of "
                     f"{list(laws.LAWS)} (optionally with @true or @offset)")


#: Oracle designs already made in this process, by what they depend on (design_lqr takes ~2 s).
_DESIGNS: dict[tuple, Any] = {}


def make_policy(controller: str, env: Any, gains: dict[str, dict[str, float]] | None = None) -> Any:
    """The policy (``predict(obs)``, ``reset()``) of ``controller`` on ``env``, or None for passive and
    MR off (whose action is zero). ``gains`` overrides a law's gains file (the tuner's candidates)."""
    if controller in ("passive", "mr_off"):
        return None
    if controller in ORACLES:
        from .oracle import LQROracle, design_lqr

        u = env.unwrapped
        sc = u.simulator.scenario
        key = (sc, str(u.simulator.vehicle), tuple(u.action_names), int(u.frame_skip), u.config["action_mode"])
        if key not in _DESIGNS:
            _DESIGNS[key] = design_lqr(env)
        return LQROracle(env, design=_DESIGNS[key])
    from .classical import ClassicalPolicy

    name, _, option = controller.partition("@")
    env_kwargs_for(controller)  # the same error for an unknown name
    return ClassicalPolicy(env, name, gains=gains, velocities="true" if option == "true" else "estimated")


def ride_episode(env: Any, policy: Any, seed: int | None = None) -> dict[str, Any]:
    """One episode of ``policy`` (None: action 0) on ``env`` from ``reset(seed=seed)``; the last
    step's ``info`` (its ``episode_summary`` has the Sperling and D1/D2 figures per car)."""
    import numpy as np

    obs, _ = env.reset(seed=seed)
    if policy is not None and hasattr(policy, "reset"):
        policy.reset()
    zero = np.zeros(env.action_space.shape, np.float32)
    while True:
        obs, _, terminated, truncated, info = env.step(zero if policy is None else policy.predict(obs)[0])
        if terminated or truncated:
            return info
