"""Gymnasium environments: semi-active MR-damper control of the straddle monorail train.

Importing this package is cheap: the ids and their defaults are plain data here, and the env
class (which pulls in MuJoCo, numba and the simulator) loads on first use, so that
``import monorail_env`` can register the ids without building anything.

    import gymnasium as gym
    env = gym.make("monorail_env:MonorailTrain-v0")
"""

from __future__ import annotations

from typing import Any

#: Where Gymnasium finds the env class (a string, so registration imports nothing heavy).
ENTRY_POINT = "monorail_env.envs.monorail_train:MonorailTrainEnv"
#: ``gym.make_vec``'s default for every id: N envs stepped on a thread pool (envs/vector.py).
VECTOR_ENTRY_POINT = "monorail_env.envs.vector:make_threaded_vector_env"

#: Registered ids: constructor kwargs on top of the class defaults. No id registers a TimeLimit:
#: the env truncates by itself at episode_duration, so lengthening an episode is one kwarg. (Until
#: 0.2.0 the v0 ids carried a TimeLimit of the same length, which cut longer episodes short without
#: their summary.)
ENV_SPECS: dict[str, dict[str, Any]] = {
    "MonorailTrain-v0": {},
    "MonorailSingleCar-v0": {"n_cars": 1},
    "MonorailCurve-v0": {"track": "curve_r100", "speed_kmh": 36.0, "episode_duration": 35.0},
    # Cheaper per simulated second: 1.25 ms physics step (the model diverges at 1.5 ms), 50 Hz
    # control, 10 s episodes; see the class docstring for what that drops.
    "MonorailTrain-fast-v0": {"sim_dt": 0.00125, "ctrl_dt": 0.02, "episode_duration": 10.0},
}

#: What the v1 ids change against v0 (see the class docstring's Version History): an action added to
#: the passive damper's force, the sensors a controller acts on, comfort measured against a passive
#: twin on the same beam (same optimum, far lower variance) with both directions weighted alike,
#: class B beams (the curve keeps class A).
V1_KWARGS: dict[str, Any] = {
    "action_mode": "passive_offset", "comfort_baseline": "passive_twin", "comfort_weight_lateral": 4.0,
    "observe_damper_state": True, "observe_velocity_estimate": True, "observe_angular_velocity": True,
    "observe_previous_action": True,
}
ENV_SPECS.update({
    "MonorailTrain-v1": {**V1_KWARGS, "track_class": "B"},
    "MonorailSingleCar-v1": {**V1_KWARGS, "track_class": "B", "n_cars": 1},
    "MonorailCurve-v1": {**V1_KWARGS, **ENV_SPECS["MonorailCurve-v0"]},
    "MonorailTrain-fast-v1": {**V1_KWARGS, "track_class": "B", **ENV_SPECS["MonorailTrain-fast-v0"]},
})

#: The fully active ids (issue 29 §2, docs/active.md): the v1 scenarios with a force actuator beside each
#: controlled damper (``action_mode="active"``; action 0 is the passive damper, as in v1) and the
#: actuators' net electrical power in the reward at ACTUATOR_POWER_WEIGHT (``actuator_power_weight``).
#: Their own names rather than a v2 of the semi-active ids: the action means another machine, and the
#: semi-active ids stay the project's main task. Straight (class B) and the R100 curve, as the v1 pair.
#: Weight 1: 100 W per actuator (the energy term's reference power) costs one unit, as much as a comfort
#: term at Sperling 2.5; measured on MonorailTrainActive-v1, the active oracle's 69 W per actuator cost
#: 0.69 a step where it gains 8.4 a step of comfort over the passive twin (docs/active.md).
ACTUATOR_POWER_WEIGHT = 1.0
ACTIVE_KWARGS: dict[str, Any] = {**V1_KWARGS, "action_mode": "active",
                                 "actuator_power_weight": ACTUATOR_POWER_WEIGHT}
ENV_SPECS.update({
    "MonorailTrainActive-v1": {**ACTIVE_KWARGS, "track_class": "B"},
    "MonorailCurveActive-v1": {**ACTIVE_KWARGS, **ENV_SPECS["MonorailCurve-v0"]},
})

#: Vector-only ids (not in ENV_SPECS: ``gym.make`` of them raises, saying to use ``gym.make_vec``).
#: ``MonorailTrainPerCar-v1``: the cars of ``num_envs / n_cars`` MonorailTrain-v1 trains, each car a
#: sub-env with its own observation, dampers and reward (``envs/per_car_vector.py``).
PER_CAR_ENTRY_POINT = "monorail_env.envs.per_car_vector:refuse_single_env"
PER_CAR_VECTOR_ENTRY_POINT = "monorail_env.envs.per_car_vector:make_per_car_vector_env"
PER_CAR_ENV_SPECS: dict[str, dict[str, Any]] = {"MonorailTrainPerCar-v1": dict(ENV_SPECS["MonorailTrain-v1"])}

#: The line ids: their own class (envs/line.py, a MonorailTrainEnv subclass), episodes as windows of a
#: line (configs/line/), the speed following the line's profile; the v1 reward and observations plus
#: the bus's speed and car masses and the route map's preview. Kept apart from ENV_SPECS, whose ids
#: all build MonorailTrainEnv (the threaded vector env and the benchmarks make that class from them).
LINE_ENTRY_POINT = "monorail_env.envs.line:MonorailLineEnv"
LINE_VECTOR_ENTRY_POINT = "monorail_env.envs.line:make_line_vector_env"
LINE_ENV_SPECS: dict[str, dict[str, Any]] = {
    "MonorailLine-v1": {**V1_KWARGS, "episode_duration": 25.0},
}
LINE_ENV_IDS: tuple[str, ...] = tuple(LINE_ENV_SPECS)
#: ``MonorailLinePerCar-v1``: the cars of ``num_envs / n_cars`` MonorailLine-v1 trains, each car its own
#: route preview (the line policies' setting; ``envs/per_car_vector.py``).
PER_CAR_LINE_ENTRY_POINT = "monorail_env.envs.per_car_vector:refuse_single_line_env"
PER_CAR_LINE_VECTOR_ENTRY_POINT = "monorail_env.envs.per_car_vector:make_line_per_car_vector_env"
PER_CAR_LINE_ENV_SPECS: dict[str, dict[str, Any]] = {
    "MonorailLinePerCar-v1": {**LINE_ENV_SPECS["MonorailLine-v1"], "route_preview_at": "each_car"},
}

#: Every id ``gym.make`` builds: the ones the tools iterate (fuzz, the benchmark, the wheel check,
#: ``monorail train --env``). ENV_SPECS's MonorailTrainEnv ids first, then the line ids (whose class
#: is a MonorailTrainEnv subclass; a reset there builds the train anew at its window, a second or two).
ENV_IDS: tuple[str, ...] = (*ENV_SPECS, *LINE_ENV_IDS)


def register_envs() -> None:
    """Register every id with Gymnasium; a no-op for ids already registered (idempotent)."""
    from gymnasium.envs.registration import register, registry

    for env_id, spec in ENV_SPECS.items():
        if env_id in registry:
            continue
        register(id=env_id, entry_point=ENTRY_POINT, vector_entry_point=VECTOR_ENTRY_POINT, kwargs=dict(spec))
    for env_id, spec in PER_CAR_ENV_SPECS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=PER_CAR_ENTRY_POINT, vector_entry_point=PER_CAR_VECTOR_ENTRY_POINT,
                     kwargs=dict(spec))
    for env_id, spec in LINE_ENV_SPECS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=LINE_ENTRY_POINT, vector_entry_point=LINE_VECTOR_ENTRY_POINT,
                     kwargs=dict(spec))
    for env_id, spec in PER_CAR_LINE_ENV_SPECS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=PER_CAR_LINE_ENTRY_POINT,
                     vector_entry_point=PER_CAR_LINE_VECTOR_ENTRY_POINT, kwargs=dict(spec))


def __getattr__(name: str) -> Any:
    """Load the env class lazily (it imports the physics)."""
    if name == "MonorailTrainEnv":
        from .monorail_train import MonorailTrainEnv

        return MonorailTrainEnv
    if name == "MonorailLineEnv":
        from .line import MonorailLineEnv

        return MonorailLineEnv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["ACTIVE_KWARGS", "ACTUATOR_POWER_WEIGHT",
           "ENTRY_POINT", "ENV_IDS", "ENV_SPECS", "LINE_ENTRY_POINT", "LINE_ENV_IDS", "LINE_ENV_SPECS",
           "PER_CAR_ENTRY_POINT", "PER_CAR_ENV_SPECS", "PER_CAR_LINE_ENTRY_POINT", "PER_CAR_LINE_ENV_SPECS",
           "PER_CAR_LINE_VECTOR_ENTRY_POINT", "PER_CAR_VECTOR_ENTRY_POINT", "VECTOR_ENTRY_POINT",
           "MonorailLineEnv", "MonorailTrainEnv", "register_envs"]
