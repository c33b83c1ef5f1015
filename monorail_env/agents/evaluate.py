"""``monorail evaluate --controllers passive,skyhook,ppo:default``: controllers against passive.

Every controller runs the same held-out irregularity seeds on every scenario of the grid (an env id,
its speed, ISO 8608 class and load case). Writes ``evaluation.csv`` (one row per controller,
scenario, seed and car), ``evaluation.md`` (mean ± std over seeds per controller and car, with the
change against passive), ``sperling_vs_speed.png`` and ``psd_passive_vs_active.png`` (with matplotlib, the
``plot`` extra).

Controllers: ``passive`` (the hydraulic dampers), ``mr_off`` (MR dampers at zero current), any law
of ``monorail_env.agents.laws.LAWS`` (classical, from the vehicle's own sensors; add ``@true`` for
the simulator's exact velocities, an upper bound, or ``@offset`` for its force commanded as an
offset on the passive damper's), ``lqr_oracle`` (the full-state clipped-optimal
LQR of ``agents/oracle.py``: the simulator's exact state, so an upper reference, not deployable;
straight tracks only, skipped on a curve and a line), ``ppo:<folder>`` / ``sac:<folder>`` (a run folder
written by ``monorail train``; ``ppo:default`` and ``sac:default`` are the shipped defaults that
``agents/pretrained/defaults.yaml`` names). A policy runs each scenario's speed, class, load, track
and train in the env version it was trained on (a v1 policy on a v0 scenario runs the v1 id, and
its rows say so in ``env_id``; ``grid_env_id`` is the scenario's), on scenarios whose train length
it fits (a per-car policy fits any), and warns (``OutOfTrainingConditionsWarning``) where the
grid leaves the conditions it was trained on.

The grid: ``--grid quick`` (MonorailTrain-v0 at 80 km/h, class B, AW0), ``full`` (the default:
MonorailTrain-v0 and MonorailSingleCar-v0 at 20/50/80 km/h, classes A-C, AW0/AW3) or
``operating-range`` (issue 27: the straight MonorailTrain-v0 at 20/50/80 km/h, classes A-C,
AW0/AW3, the R100 route MonorailCurve-v0 at its own 36 km/h and class A, AW0/AW3, and the
reference line MonorailLine-v1, class B, AW0/AW3).

The line (``MonorailLine-v1``): each episode is a 25 s window of the line's fixed reference route,
the speed following the line's profile (a scenario's ``speed_kmh`` is ignored; the grid writes NaN,
the tables "profile"); the window start is drawn from the episode's seed alone (the env's own draw,
``reset(seed=...)`` with the class and load as one-item choices), so every controller rides the same
window, and the same beam, for the same seed, and more seeds cover more of the line. The rows carry
``window_start_m``. A policy trained on another family runs it with the line's speed, car-mass and
route-preview observations off (``LINE_OBSERVATIONS_OFF``: its own observation); a v0 policy has no
MonorailLine-v0 and is skipped. A policy trained on the line runs a straight or curve scenario on
the scenario's id and beams with the line's observations (``envs.route_observations``). ``--envs``
keeps the grid's ids among those named and adds the others (a route id such as MonorailCurve-v1 at
its own speed and class; a straight id at 20/50/80 km/h, classes A-C); ``--speeds``, ``--classes``
and ``--loads`` replace that axis for every id of the grid (so ``--speeds`` sets a route's speed;
not a line's, whose profile sets it).
An episode lasts ``--duration-s``, by default each id's own: 20 s on the straight (10 s on the fast
ids), the whole route on a route id (MonorailCurve: 35 s at 36 km/h, scaled by 36 km/h / speed), a
25 s window on the line (shorter where a station stop ends it).

Episodes run on ``--workers`` local processes, or with ``--engine dask`` on a Dask cluster (a
local one, or the scheduler at ``--address``; ``analysis.engines``, the ``cluster`` extra). A
policy's episodes run torch on one thread (a PPO step took 41 ms with torch's default threads, 0.6 ms
with one: issue 27's measurement). Interrupted (Ctrl-C, a kill, a crash), the same command resumes:
every finished episode is kept in ``DIR/.evaluate_cache`` (``monorail_env.resume``) until the
outputs are written whole.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import functools
import itertools
import json
import math
import os
import re
import tempfile
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..config.schema import ISO_CLASSES, LOAD_CASES, SERVICE_MAX_SPEED_KMH
from ..envs import ENV_SPECS, LINE_ENV_SPECS
from ..envs.settings import EnvSettings, without_passive_twin
from ..names import car_of
from ..resume import JobCache
from . import laws
from .train import (
    ALGOS,
    OutOfTrainingConditionsWarning,
    condition_differences,
    conditions_of_kwargs,
    describe_differences,
    policy_folder,
    training_conditions,
)

#: Held-out evaluation seeds start here (training uses seeds below EVAL_SEED_OFFSET of train.py).
EVAL_SEED_BASE = 2_000_000
HEADLINE = ("sperling_vertical", "sperling_lateral", "iso2631_vertical_rms_mps2", "iso2631_lateral_rms_mps2",
            "d2_max", "mean_damper_power_W")
#: The ``<kind>:<folder>`` policy controllers: every algorithm ``monorail train`` trains.
POLICY_KINDS = ALGOS


@dataclass(frozen=True)
class Scenario:
    """One grid point: a registered env id, its set speed (km/h), ISO 8608 class and load case. On a
    line id (``MonorailLine-v1``) the speed is ignored (the line's profile sets it; the grid writes
    LINE_SPEED_KMH, NaN) and the episode is a window of the line's fixed reference route."""

    env_id: str
    speed_kmh: float
    track_class: str
    load_case: str


#: A straight id's grid axes (the operating range of issue 27): speeds (km/h), classes, load cases.
STRAIGHT_SPEEDS_KMH = (20.0, 50.0, 80.0)
STRAIGHT_CLASSES = ("A", "B", "C")
GRID_LOADS = ("AW0", "AW3")
#: A line scenario's speed: none (NaN), the speed follows the line's profile. One object, so that
#: scenarios built with it compare equal (NaN == NaN is false, but a tuple compares the same object as equal).
LINE_SPEED_KMH = math.nan
#: A line id's own class: B, that of the v1 straight ids and of docs/lines.md's reference-line figures.
LINE_CLASSES = ("B",)


@dataclass(frozen=True)
class GridBlock:
    """One id's part of a grid: its speeds (km/h), classes and loads; None: the id's own (``own_axes``)."""

    env_id: str
    speeds_kmh: tuple[float, ...] | None = None
    classes: tuple[str, ...] | None = None
    loads: tuple[str, ...] = GRID_LOADS


#: The named grids of ``--grid``.
GRIDS: dict[str, tuple[GridBlock, ...]] = {
    "quick": (GridBlock("MonorailTrain-v0", (80.0,), ("B",), ("AW0",)),),
    "full": (GridBlock("MonorailTrain-v0"), GridBlock("MonorailSingleCar-v0")),
    "operating-range": (GridBlock("MonorailTrain-v0"), GridBlock("MonorailCurve-v0"), GridBlock("MonorailLine-v1")),
}


def _family(env_id: str) -> str:
    """The id without its ``-vN`` version: the scenario family (MonorailTrain, MonorailCurve, ...)."""
    return re.sub(r"-v\d+$", "", env_id)


def _env_version(env_id: str) -> str:
    """The ``-vN`` suffix of a registered id."""
    m = re.search(r"-v\d+$", env_id)
    if m is None:
        raise ValueError(f"env id {env_id!r}: no -vN version suffix")
    return m.group(0)


def _check_env_id(env_id: str) -> None:
    if env_id not in ENV_SPECS and env_id not in LINE_ENV_SPECS:
        raise ValueError(f"env id {env_id!r}: not a registered single-env id; allowed: "
                         f"{[*ENV_SPECS, *LINE_ENV_SPECS]}")


def is_line(env_id: str) -> bool:
    """Whether the id is a line id (``envs.LINE_ENV_SPECS``): evaluated on the line's reference route,
    the speed following its profile, the window start drawn from the seed."""
    _check_env_id(env_id)
    return env_id in LINE_ENV_SPECS


def is_route(env_id: str) -> bool:
    """Whether the id registers a track of its own (a route, such as MonorailCurve's R100 curve, or a
    line), which it runs at its own speed and class, rather than the default straight beam."""
    _check_env_id(env_id)
    return is_line(env_id) or "track" in ENV_SPECS[env_id]


def own_axes(env_id: str) -> tuple[tuple[float, ...], tuple[str, ...]]:
    """An id's own grid speeds (km/h) and classes: a route's registered speed and class, a line's
    LINE_SPEED_KMH (none: its profile) and LINE_CLASSES, a straight id's STRAIGHT_SPEEDS_KMH and
    STRAIGHT_CLASSES."""
    if is_line(env_id):
        return (LINE_SPEED_KMH,), LINE_CLASSES
    if not is_route(env_id):
        return STRAIGHT_SPEEDS_KMH, STRAIGHT_CLASSES
    spec, defaults = ENV_SPECS[env_id], EnvSettings()
    return (float(spec.get("speed_kmh", defaults.speed_kmh)),), (str(spec.get("track_class", defaults.track_class)),)


def own_duration_s(env_id: str, speed_kmh: float) -> float:
    """An id's own episode length (s) at ``speed_kmh``: its registered one; on a route, scaled by its
    registered speed over ``speed_kmh``, so that the episode covers the same stretch of the route (a
    line's window: its registered length, the speed is the profile's)."""
    _check_env_id(env_id)
    if is_line(env_id):
        return float(LINE_ENV_SPECS[env_id].get("episode_duration", EnvSettings().episode_duration))
    spec, defaults = ENV_SPECS[env_id], EnvSettings()
    duration = float(spec.get("episode_duration", defaults.episode_duration))
    if is_route(env_id) and speed_kmh > 0.0:
        duration *= float(spec.get("speed_kmh", defaults.speed_kmh)) / speed_kmh
    return duration


def _checked_axes(speeds: Sequence[float] | None, classes: Sequence[str] | None,
                  loads: Sequence[str] | None) -> None:
    for v in speeds or ():
        if not (isinstance(v, int | float) and 0.0 <= v <= SERVICE_MAX_SPEED_KMH):
            raise ValueError(f"speeds: {v!r} km/h: each must be a number in 0..{SERVICE_MAX_SPEED_KMH:g} km/h")
    for c in classes or ():
        if c not in ISO_CLASSES:
            raise ValueError(f"classes: {c!r}: allowed values are {list(ISO_CLASSES)}")
    for load in loads or ():
        if load not in LOAD_CASES:
            raise ValueError(f"loads: {load!r}: allowed values are {list(LOAD_CASES)}")


def build_grid(grid: str = "full", envs: Sequence[str] | None = None, speeds: Sequence[float] | None = None,
               classes: Sequence[str] | None = None, loads: Sequence[str] | None = None) -> list[Scenario]:
    """The scenarios of the named grid (``GRIDS``). ``envs`` keeps its blocks of those ids and adds
    the others: the grid's block of the same family in the named version, else the id's own axes;
    ``speeds``, ``classes`` and ``loads`` replace that axis of every block (a route's speed too; a
    line's speed stays LINE_SPEED_KMH: its profile sets it)."""
    if grid not in GRIDS:
        raise ValueError(f"grid = {grid!r}: allowed values are {list(GRIDS)}")
    _checked_axes(speeds, classes, loads)
    blocks = list(GRIDS[grid])
    if envs is not None:
        chosen: list[GridBlock] = []
        for env_id in envs:
            _check_env_id(env_id)
            same = [b for b in blocks if b.env_id == env_id]
            same = same or [dataclasses.replace(b, env_id=env_id) for b in blocks
                            if _family(b.env_id) == _family(env_id)]
            chosen += same or [GridBlock(env_id)]
        blocks = chosen
    out: list[Scenario] = []
    for b in blocks:
        own_speeds, own_classes = own_axes(b.env_id)
        block_speeds = own_speeds if is_line(b.env_id) else speeds or b.speeds_kmh or own_speeds
        for v, c, load in itertools.product(block_speeds, classes or b.classes or own_classes, loads or b.loads):
            sc = Scenario(b.env_id, v if is_line(b.env_id) else float(v), c, load)
            if sc not in out:
                out.append(sc)
    return out


def full_grid() -> list[Scenario]:
    return build_grid("full")


def quick_grid() -> list[Scenario]:
    return build_grid("quick")


def operating_range_grid() -> list[Scenario]:
    return build_grid("operating-range")


def _policy_kind(controller: str) -> str | None:
    kind = controller.split(":", 1)[0]
    return kind if kind in POLICY_KINDS and ":" in controller else None


@functools.lru_cache(maxsize=64)
def _policy_record(controller: str) -> tuple[Path, dict[str, Any], dict[str, Any]]:
    """(run folder, env_kwargs.json, train_info.json or {}) of ``ppo:<folder>``/``sac:<folder>``, without
    loading the model; refuses a folder of the other algorithm."""
    kind = _policy_kind(controller)
    assert kind is not None
    folder = policy_folder(kind, controller.split(":", 1)[1])
    if not (folder / "env_kwargs.json").is_file():
        raise ValueError(f"controller {controller!r}: {folder} is not a run folder of monorail train (no "
                         "env_kwargs.json)")
    record = json.loads((folder / "env_kwargs.json").read_text())
    info = json.loads((folder / "train_info.json").read_text()) if (folder / "train_info.json").is_file() else {}
    if info.get("algo", kind) != kind:
        raise ValueError(f"controller {controller!r}: {folder} holds a {info['algo']} policy; write "
                         f"{info['algo']}:{controller.split(':', 1)[1]}")
    return folder, record, info


def _unknown_controller(controller: str) -> ValueError:
    from . import fixed

    return ValueError(f"controller {controller!r}: use passive, mr_off, {fixed.ORACLE}, {fixed.ACTIVE_ORACLE}, "
                      f"one of {list(laws.LAWS)} "
                      "(optionally with @true or @offset), ppo:<folder>, sac:<folder>, tqc:<folder>, crossq:<folder>, "
                      "ppo:default or "
                      "sac:default, each optionally as guarded:<controller> (the D2 safety layer, agents/safety.py)")


def run_env_id(controller: str, scenario: Scenario) -> tuple[str | None, str]:
    """(the id ``controller`` runs ``scenario`` on, "") or (None, why it does not apply there): a fixed
    controller runs the scenario's id (the LQR oracle straight tracks only), a policy the scenario's
    family in the version it was trained on, where its train length fits (a per-car policy: any)."""
    from . import fixed
    from .safety import split_guarded

    _check_env_id(scenario.env_id)
    controller = split_guarded(controller)[0]  # the guard runs where its controller does
    if fixed.is_fixed(controller):
        if controller in fixed.ORACLES:
            from ..config.loader import read_config

            if is_line(scenario.env_id):
                return None, (f"the LQR oracle is designed about straight running at a constant speed; "
                              f"{scenario.env_id} is a line (curves, transitions, a speed profile)")

            track = conditions_of_kwargs(scenario.env_id, {})["track"]
            layout = read_config("track", track, "track").get("layout")
            if layout != "straight":
                return None, f"the LQR oracle is designed about straight running; {scenario.env_id} is a {layout}"
        return scenario.env_id, ""
    if _policy_kind(controller) is None:
        raise _unknown_controller(controller)
    _, record, _ = _policy_record(controller)
    env_id = _family(scenario.env_id) + _env_version(record["env_id"])
    if env_id not in ENV_SPECS and env_id not in LINE_ENV_SPECS:
        return None, f"no {env_id} (the scenario's {_family(scenario.env_id)} in the policy's version)"
    if not record.get("per_car"):
        trained = conditions_of_kwargs(record["env_id"], record.get("env_kwargs", {}))["n_cars"]
        here = conditions_of_kwargs(env_id, {})["n_cars"]
        if trained != here:
            return None, f"trained on {trained} car(s), {env_id} has {here}"
    return env_id, ""


#: The line env's observations beyond the v1 ones (``envs/line.py``): a policy trained on another
#: family runs the line with them off, so that its observation is the one it was trained on.
LINE_OBSERVATIONS_OFF = {"observe_speed": False, "observe_load": False, "observe_route_preview": False}
#: A line policy's kwargs that only a line has (dropped where it runs a straight or a curve id).
LINE_ONLY_KWARGS = ("line", "route", "route_seed", "window_start_m", "load_cases", "track_classes", "gradients")
#: The env a line policy runs a straight or curve id on: the id's env with the line's observations
#: (speed, car mass, route preview from the track's alignment), on the id's beams.
TRACK_PREVIEW_ENTRY_POINT = "monorail_env.envs.route_observations:MonorailTrackPreviewEnv"


def _line_policy_off_line(controller: str, env_id: str) -> bool:
    """Whether ``controller`` is a policy trained on a line id that runs ``env_id``, a straight or curve id."""
    return bool(_policy_kind(controller)) and env_id not in LINE_ENV_SPECS and \
        _policy_record(controller)[1]["env_id"] in LINE_ENV_SPECS


def _env_kwargs(controller: str, scenario: Scenario, duration_s: float) -> tuple[str, dict[str, Any]]:
    """(the id run, its ``gym.make`` kwargs) for ``controller`` on ``scenario``: the scenario's speed,
    class, load and duration over the controller's kwargs (a policy's own env kwargs, its track and
    train length replaced by the id's), with no passive twin and the full info (the evaluation
    reads the episode summary and the dampers' power, not the reward). On a line id: the reference
    route, level (a policy's own ``gradients`` is not passed on; ``run_episode``'s ``env_kwargs`` may
    set it for every controller alike), its class and load the scenario's alone, the window start
    left to the reset's seed (so every controller rides the same window for the same seed), a
    policy from another family with the line's extra observations off (LINE_OBSERVATIONS_OFF)."""
    from . import fixed
    from .safety import split_guarded

    env_id, why = run_env_id(controller, scenario)
    if env_id is None:
        raise ValueError(f"controller {controller!r} does not apply to {scenario.env_id}: {why}")
    controller, guarded = split_guarded(controller)
    line = is_line(env_id)
    kwargs: dict[str, Any] = {"episode_duration": duration_s}
    if line:  # the scenario's beam: level unless the caller's env_kwargs ask for grades (run_episode)
        kwargs.update(route="reference", window_start_m=None, load_cases=[scenario.load_case],
                      track_classes=[scenario.track_class], gradients=False)
    else:
        kwargs.update(speed_kmh=scenario.speed_kmh, track_class=scenario.track_class, load_case=scenario.load_case)
    if fixed.is_fixed(controller):
        kwargs.update(fixed.env_kwargs_for(controller))
        if guarded:  # the guard's sensor (a policy's env has it from training or refuses the guard)
            kwargs["observe_stabilizing_imbalance"] = True
    else:
        record = _policy_record(controller)[1]
        own = conditions_of_kwargs(env_id, {})  # the scenario's track and train, not the training env's
        if line:
            from ..envs.line import LINE_OWNED

            theirs = {k: v for k, v in record["env_kwargs"].items() if k not in LINE_OWNED}
            if record["env_id"] not in LINE_ENV_SPECS:
                theirs = {**theirs, **LINE_OBSERVATIONS_OFF, "observe_speed": theirs.get("observe_speed", False)}
            kwargs = {**theirs, **kwargs, "n_cars": own["n_cars"]}
        else:
            theirs = {k: v for k, v in record["env_kwargs"].items() if k not in LINE_ONLY_KWARGS}
            kwargs = {**theirs, **kwargs, "track": own["track"], "n_cars": own["n_cars"]}
    return env_id, without_passive_twin(kwargs)


#: Policies loaded in this process, by run folder and its model file's size and time (loading one
#: takes about a second; a folder written again is loaded again).
_POLICIES: dict[tuple[str, int, int], Any] = {}


def _load_policy(controller: str) -> Any:
    from .train import SB3Policy

    folder = _policy_record(controller)[0]
    stat = (folder / "model.zip").stat()
    key = (str(folder), stat.st_size, stat.st_mtime_ns)
    if key not in _POLICIES:
        _POLICIES[key] = SB3Policy(folder)
    return _POLICIES[key]


@contextlib.contextmanager
def one_torch_thread() -> Iterator[None]:
    """Torch on one thread meanwhile: a small policy's forward pass on many threads costs far more in
    synchronisation than it computes (a PPO step: 41 ms on torch's default threads, 0.6 ms on one, as
    measured for issue 27),
    and parallel episodes already take the cores. The thread count is restored afterwards."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def run_episode(controller: str, scenario: Scenario, seed: int, duration_s: float,
                record_psd: bool = False, gains: dict[str, dict[str, float]] | None = None,
                env_kwargs: dict[str, Any] | None = None) -> dict[str, Any]:
    """One episode of ``controller`` on ``scenario`` (any registered id; a policy runs it in its own
    env version, ``run_env_id``); per-car rows (``env_id`` the id run, ``grid_env_id`` the
    scenario's) plus, optionally, the floor-centre accelerations for PSDs. ``gains`` overrides a
    classical law's gains file (the tuner's candidates). A policy outside its training conditions
    warns (``OutOfTrainingConditionsWarning``); its torch runs on one thread meanwhile.
    ``env_kwargs`` adds env settings the scenario does not name (e.g. ``wind``), over the
    controller's own; the scenario's speed, class, load and track stay the scenario's."""
    from .safety import split_guarded

    with one_torch_thread() if _policy_kind(split_guarded(controller)[0]) else contextlib.nullcontext():
        return _run_episode(controller, scenario, seed, duration_s, record_psd, gains, env_kwargs)


def episode_env(controller: str, env_id: str, kwargs: dict[str, Any]) -> Any:
    """The env an episode of ``controller`` (unguarded) runs on: ``env_id`` with ``kwargs``
    (``_env_kwargs``), no time limit; a line policy off the line on that track with the line's route
    observations (``TRACK_PREVIEW_ENTRY_POINT``)."""
    import gymnasium as gym

    import monorail_env  # noqa: F401 - registers the ids gym.spec reads

    spec: Any = f"monorail_env:{env_id}"
    if _line_policy_off_line(controller, env_id):
        spec = dataclasses.replace(gym.spec(env_id), entry_point=TRACK_PREVIEW_ENTRY_POINT)
    return gym.make(spec, max_episode_steps=-1, **kwargs)


def _run_episode(controller: str, scenario: Scenario, seed: int, duration_s: float, record_psd: bool,
                 gains: dict[str, dict[str, float]] | None, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    import monorail_env  # noqa: F401

    from . import fixed
    from .safety import D2Guard, GuardedPolicy, load_guard_settings, split_guarded

    env_id, kwargs = _env_kwargs(controller, scenario, duration_s)
    inner, guarded = split_guarded(controller)
    owned = sorted(set(extra or {}) & {"speed_kmh", "track_class", "load_case", "track", "episode_duration"})
    if owned:
        raise ValueError(f"env_kwargs: {owned[0]!r} is the scenario's (Scenario and duration_s set it)")
    kwargs.update(extra or {})
    env = episode_env(inner, env_id, kwargs)
    try:
        obs, reset_info = env.reset(seed=seed)  # a line: the window start drawn from the seed alone
        if fixed.is_fixed(inner):
            policy = fixed.make_policy(inner, env, gains=gains)
        else:
            policy = _load_policy(inner)
            policy.bind(env)  # refuses an observation that does not fit; warns outside the training conditions
        if guarded:
            policy = GuardedPolicy(policy, D2Guard(env, **load_guard_settings()))
        out = _ride(controller, scenario, env_id, env, policy, obs, seed, record_psd)
        for row in out["rows"]:
            row["window_start_m"] = float(reset_info.get("window_start_m", math.nan))
        return out
    finally:
        env.close()


def _ride(controller: str, scenario: Scenario, env_id: str, env: Any, policy: Any, obs: np.ndarray, seed: int,
          record_psd: bool) -> dict[str, Any]:
    """The episode from ``obs`` to its end, as per-car rows."""
    u = env.unwrapped
    n_cars = u.simulator.scenario.n_cars
    if policy is not None and env.action_space.shape[0] != len(u.action_names):
        raise ValueError(f"controller {controller!r} does not fit {env_id}")
    power, trace = [], []
    zero = np.zeros(env.action_space.shape, np.float32)
    terminated = False
    while True:
        action = zero if policy is None else policy.predict(obs)[0]
        obs, _, terminated, truncated, info = env.step(action)
        power.append(info["damper_power"])
        if record_psd:
            s = u.observation_structure["floor_acceleration"]
            trace.append(obs[s].reshape(n_cars, 3, 2)[:, 1, :].copy())  # centre point, vertical/lateral
        if terminated or truncated:
            break
    summary = info["episode_summary"]
    iso = u.simulator.take_iso2631_mean_square()  # since the settle: the whole episode
    names = u.action_names
    mean_power = np.mean(power, axis=0)
    rows = []
    for c in range(n_cars):
        mine = [i for i, n in enumerate(names) if car_of(n) == c]
        rows.append({
            "controller": controller, **asdict(scenario), "env_id": env_id, "grid_env_id": scenario.env_id,
            "seed": seed, "car": c, "n_cars": n_cars,
            "sperling_vertical": summary["sperling_vertical"][c], "sperling_lateral": summary["sperling_lateral"][c],
            "d1_max": summary["d1_max"][c], "d2_max": summary["d2_max"][c],
            "iso2631_vertical_rms_mps2": float(np.sqrt(iso[c, 1, 0])),
            "iso2631_lateral_rms_mps2": float(np.sqrt(iso[c, 1, 1])),
            "mean_damper_power_W": float(mean_power[mine].mean()) if mine else 0.0,
            "terminated": bool(terminated), "termination_reason": info.get("termination_reason", ""),
        })
    out: dict[str, Any] = {"rows": rows}
    if record_psd:
        out["trace"] = np.array(trace)
        out["dt"] = u.dt
    return out


def _job(args: tuple[str, Scenario, int, float, bool]) -> dict[str, Any]:
    """One episode on a worker (a process of the pool, a Dask worker, or this process): the grid's
    policy warnings were given once by ``evaluate``, so the worker's own are not repeated."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OutOfTrainingConditionsWarning)
        return run_episode(*args)


def _inputs_digest(controller: str) -> str:
    """What a controller's episodes depend on besides the job: a policy folder's or the gains' bytes."""
    from ..resume import file_digest
    from .classical import gains_file
    from .safety import safety_file, split_guarded

    controller, guarded = split_guarded(controller)
    if guarded:
        return file_digest(safety_file()) + _inputs_digest(controller)
    if _policy_kind(controller):
        return file_digest(_policy_record(controller)[0])
    if controller.split("@")[0] in laws.LAWS:
        return file_digest(gains_file())
    return ""


def _warn_outside_training(controller: str, runs: list[tuple[str, dict[str, Any]]]) -> None:
    """One ``OutOfTrainingConditionsWarning`` for a policy over every (id, kwargs) it runs: each
    setting with the values outside its training conditions."""
    folder, record, info = _policy_record(controller)
    trained = training_conditions(record, info)
    differing: dict[str, list[Any]] = {}
    for env_id, kwargs in runs:
        for key, value in condition_differences(trained, conditions_of_kwargs(env_id, kwargs)).items():
            if value not in differing.setdefault(key, []):
                differing[key].append(value)
    if differing:
        warnings.warn(f"{controller} (trained on {trained['env_id']}) runs outside its training conditions: "
                      f"{describe_differences(trained, differing)}", OutOfTrainingConditionsWarning, stacklevel=3)


Job = tuple[str, Scenario, int, float, bool]


def evaluate(controllers: list[str], scenarios: list[Scenario], seeds: list[int], duration_s: float | None,
             workers: int, progress: bool = True, cache: Any = None, engine: str = "local",
             address: str | None = None, psd: bool = True) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Every (controller, scenario, seed) episode where the controller applies (``run_env_id``;
    the others are reported and skipped), each episode once however many scenarios map onto it;
    ``duration_s`` None: each scenario's ``own_duration_s``. Episodes run on ``engine``
    (``analysis.engines``: "local" on ``workers`` processes, or "dask"); with a ``resume.JobCache``,
    finished episodes are taken from it and new ones stored in it as they finish, so an interrupted
    run can resume. ``psd``: one more episode per controller (the first scenario and seed) records
    the traces the PSD plots need; False: none, and no traces."""
    from ..analysis.engines import run_cached

    grid_jobs: list[tuple[Scenario, Job]] = []  # (the grid's scenario, the episode that answers it)
    runs: dict[str, list[tuple[str, dict[str, Any]]]] = {c: [] for c in controllers}
    skipped: dict[tuple[str, str], list[Scenario]] = {}
    for ctrl, sc in itertools.product(controllers, scenarios):
        env_id, why = run_env_id(ctrl, sc)
        if env_id is None:
            skipped.setdefault((ctrl, why), []).append(sc)
            continue
        dur = own_duration_s(sc.env_id, sc.speed_kmh) if duration_s is None else float(duration_s)
        runs[ctrl].append(_env_kwargs(ctrl, sc, dur))
        run_sc = dataclasses.replace(sc, env_id=env_id)
        grid_jobs += [(sc, (ctrl, run_sc, seed, dur, False)) for seed in seeds]
    for (ctrl, why), where in skipped.items():
        ids = ", ".join(dict.fromkeys(sc.env_id for sc in where))
        print(f"skipped: {ctrl} on {ids} ({len(where)} scenario{'s' if len(where) > 1 else ''}): {why}")
    from .safety import split_guarded

    for ctrl in controllers:
        inner = split_guarded(ctrl)[0]
        if _policy_kind(inner):
            _warn_outside_training(inner, runs[ctrl])
    psd_jobs = []
    if scenarios and psd:
        psd_sc = scenarios[0]
        psd_dur = own_duration_s(psd_sc.env_id, psd_sc.speed_kmh) if duration_s is None else float(duration_s)
        for ctrl in controllers:
            env_id, _ = run_env_id(ctrl, psd_sc)
            if env_id is not None:
                psd_jobs.append((ctrl, dataclasses.replace(psd_sc, env_id=env_id), seeds[0], psd_dur, True))
    jobs = list(dict.fromkeys([j for _, j in grid_jobs] + psd_jobs))  # each episode once, in order
    digests = {c: _inputs_digest(c) for c in controllers}
    done = run_cached(_job, jobs, cache if cache is not None else _NoCache(), lambda j: (j, digests[j[0]]),
                      engine=engine, workers=workers, address=address, progress=progress,
                      desc="evaluate: episodes")
    by_job = dict(zip(jobs, done, strict=True))
    results = [{**row, "grid_env_id": sc.env_id} for sc, job in grid_jobs for row in by_job[job]["rows"]]
    traces = {job[0]: (by_job[job]["trace"], by_job[job]["dt"]) for job in psd_jobs}
    return pd.DataFrame(results), traces


class _NoCache:
    """``run_cached``'s cache where the caller keeps none: nothing is finished, nothing is kept."""

    def get(self, key: Any) -> None:
        return None

    def put(self, key: Any, value: Any) -> None:
        pass


#: Two-sided 95 % normal quantile: the half-width of the paired D2 difference's interval.
Z_95 = 1.959964


def _paired_d2(per_seed: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    """Per scenario and controller: the mean over seeds of (its episode D2 maximum minus passive's
    on the same seed) and the 95 % half-width of that mean (normal approximation; NaN for 1 seed)."""
    base = per_seed[per_seed["controller"] == "passive"][[*keys, "seed", "d2"]].rename(columns={"d2": "d2_passive"})
    paired = per_seed.merge(base, on=[*keys, "seed"])
    paired["diff"] = paired["d2"] - paired["d2_passive"]
    out = paired.groupby([*keys, "controller"], dropna=False)["diff"].agg(["mean", "std", "count"]).reset_index()
    out["half"] = Z_95 * out["std"] / np.sqrt(out["count"])
    return out[[*keys, "controller", "mean", "half"]].rename(columns={"mean": "d2_diff", "half": "d2_diff_half"})


def overview_markdown(df: pd.DataFrame) -> str:
    """One row per scenario and controller: Sperling indices averaged over cars and seeds with the
    change against passive, the seeds' spread of the car-mean lateral index, the worst D2 over every
    car and seed, and, as a statistic less at the mercy of one extreme event, the mean over seeds of
    each episode's D2 maximum and its paired difference to passive's with a 95 % interval. A
    scenario is the grid's (``grid_env_id``); the env column is the id each controller ran."""
    df = _with_grid_id(df)
    keys = ["grid_env_id", "speed_kmh", "track_class", "load_case"]
    per_seed = df.groupby([*keys, "controller", "env_id", "seed"], dropna=False).agg(
        lat=("sperling_lateral", "mean"), vert=("sperling_vertical", "mean"), d2=("d2_max", "max")).reset_index()
    agg = per_seed.groupby([*keys, "controller", "env_id"], dropna=False).agg(
        lat=("lat", "mean"), lat_std=("lat", "std"), vert=("vert", "mean"), d2=("d2", "max"),
        d2_mean=("d2", "mean"), seeds=("seed", "nunique")).reset_index()
    agg = agg.merge(_paired_d2(per_seed, keys), on=[*keys, "controller"], how="left")
    lines = ["| env | km/h | class | load | controller | seeds | W lateral | ΔW_lat | W vertical | ΔW_vert | D2 max "
             "| D2 episode max, mean | ΔD2 episode max (95 %) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for sc_key, g in agg.groupby(keys, dropna=False):
        base = g[g["controller"] == "passive"]
        for _, r in g.iterrows():
            d_lat = d_vert = d_d2 = ""
            if not base.empty:
                d_lat = f"{100 * (r['lat'] / base['lat'].iloc[0] - 1):+.1f} %"
                d_vert = f"{100 * (r['vert'] / base['vert'].iloc[0] - 1):+.1f} %"
            if r["controller"] != "passive" and pd.notna(r["d2_diff"]):
                d_d2 = f"{r['d2_diff']:+.3f}" + (f" ± {r['d2_diff_half']:.3f}" if pd.notna(r["d2_diff_half"]) else "")
            spread = 0.0 if pd.isna(r["lat_std"]) else r["lat_std"]
            lines.append(f"| {r['env_id']} | {_speed_cell(sc_key[1])} | {sc_key[2]} | {sc_key[3]} | "
                         f"{r['controller']} | "
                         f"{r['seeds']} | {r['lat']:.3f} ± {spread:.3f} | {d_lat} | {r['vert']:.3f} | {d_vert} | "
                         f"{r['d2']:.3f} | {r['d2_mean']:.3f} | {d_d2} |")
    return "\n".join(lines) + "\n"


def _speed_cell(speed_kmh: float) -> str:
    """A scenario's speed in a table: km/h, or "profile" on a line (LINE_SPEED_KMH, NaN)."""
    return "profile" if math.isnan(speed_kmh) else f"{speed_kmh:g}"


def _with_grid_id(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with ``grid_env_id`` (rows written before it existed ran the grid's own id)."""
    return df if "grid_env_id" in df.columns else df.assign(grid_env_id=df["env_id"])


def summary_markdown(df: pd.DataFrame) -> str:
    """Mean ± std over seeds per scenario, controller and car, with the change against passive (a
    controller that ran another id than the scenario's, a policy in its own version, says which)."""
    df = _with_grid_id(df)
    df = df.assign(controller=[c if e == g else f"{c} ({e})"
                               for c, e, g in zip(df["controller"], df["env_id"], df["grid_env_id"], strict=True)])
    keys = ["grid_env_id", "speed_kmh", "track_class", "load_case", "car"]
    agg = df.groupby([*keys, "controller"], dropna=False)[list(HEADLINE)].agg(["mean", "std"]).reset_index()
    lines = []
    for sc_key, g in agg.groupby(keys[:-1], dropna=False):
        speed = "the line's speed profile" if math.isnan(sc_key[1]) else f"{sc_key[1]:g} km/h"
        lines += [f"### {sc_key[0]}, {speed}, class {sc_key[2]}, {sc_key[3]}", ""]
        for car, gc in g.groupby("car"):
            base = gc[gc[("controller", "")] == "passive"]
            lines += [f"Car {car}:", "", "| controller | " + " | ".join(HEADLINE) + " | ΔW_lat vs passive |",
                      "|---" * (len(HEADLINE) + 2) + "|"]
            for _, row in gc.iterrows():
                cells = [f"{row[(h, 'mean')]:.3f} ± {0.0 if pd.isna(row[(h, 'std')]) else row[(h, 'std')]:.3f}"
                         for h in HEADLINE]
                delta = ""
                if not base.empty:
                    ref = float(base[("sperling_lateral", "mean")].iloc[0])
                    delta = f"{100 * (row[('sperling_lateral', 'mean')] / ref - 1):+.1f} %"
                lines.append(f"| {row[('controller', '')]} | " + " | ".join(cells) + f" | {delta} |")
            lines.append("")
    return "\n".join(lines) + "\n"


def plots(df: pd.DataFrame, traces: dict[str, Any], out: Path) -> list[Path]:
    """The figures written into ``out`` (none without matplotlib, the ``plot`` extra)."""
    from scipy.signal import welch

    from ..plotting import pyplot

    plt = pyplot()
    if plt is None:
        return []

    from ..reproduction.figures import save_figure

    paths = []
    df = _with_grid_id(df)
    df = df[df["speed_kmh"].notna()]  # a line's rows have no set speed (its profile's)
    if not df.empty:
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
        base = df[(df["track_class"] == df["track_class"].iloc[0]) & (df["load_case"] == df["load_case"].iloc[0])
                  & (df["grid_env_id"] == df["grid_env_id"].iloc[0])]
        for ax, direction in zip(axes, ("vertical", "lateral"), strict=True):
            for ctrl, g in base.groupby("controller"):
                m = g.groupby("speed_kmh")[f"sperling_{direction}"].agg(["mean", "std"]).reset_index()
                ax.errorbar(m["speed_kmh"], m["mean"], yerr=m["std"].fillna(0), marker="o", capsize=3, label=ctrl)
            ax.set_xlabel("speed [km/h]")
            ax.set_ylabel(f"{direction} Sperling index W [-] (mean of cars)")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8)
        paths.append(save_figure(fig, out / "sperling_vs_speed.png", dpi=110))
    if traces:
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
        for ax, d, direction in zip(axes, (0, 1), ("vertical", "lateral"), strict=True):
            for ctrl, (trace, dt) in traces.items():
                f, pxx = welch(trace[:, 0, d], fs=1.0 / dt, nperseg=min(256, len(trace)))
                ax.semilogy(f[1:], pxx[1:], label=ctrl)
            ax.set_xlabel("frequency [Hz]")
            ax.set_ylabel(f"head car floor-centre {direction} PSD [(m/s²)²/Hz]")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=8)
        paths.append(save_figure(fig, out / "psd_passive_vs_active.png", dpi=110))
    return paths


def _parser() -> argparse.ArgumentParser:
    from ..analysis.engines import ENGINES

    parser = argparse.ArgumentParser(prog="monorail evaluate", description=__doc__.splitlines()[0].replace("``", ""))
    parser.add_argument("--controllers", default="passive,mr_off,skyhook,groundhook,hybrid,add,sh_add,modal_skyhook,"
                                                 "modal_skyhook@offset",
                        help="comma-separated controllers (see the module help), e.g. passive,skyhook,ppo:default")
    parser.add_argument("--grid", choices=list(GRIDS), default=None,
                        help="quick: MonorailTrain-v0, 80 km/h, class B, AW0; full (default): MonorailTrain-v0 and "
                             "MonorailSingleCar-v0, 20/50/80 km/h, classes A-C, AW0/AW3; operating-range: "
                             "MonorailTrain-v0 likewise, the R100 route MonorailCurve-v0 at 36 km/h, AW0/AW3, and "
                             "the reference line MonorailLine-v1, class B, AW0/AW3")
    parser.add_argument("--quick", action="store_true", help="--grid quick")
    parser.add_argument("--seeds", type=int, default=3, help="held-out irregularity seeds per scenario")
    parser.add_argument("--seed-base", type=int, default=EVAL_SEED_BASE,
                        help=f"first held-out seed (default {EVAL_SEED_BASE}; e.g. 3000000 for a second, confirming "
                             "set that no training, validation or evaluation used)")
    parser.add_argument("--envs", default=None,
                        help="these registered ids only, e.g. MonorailTrain-v0,MonorailCurve-v1 (one the grid lacks "
                             "joins with its own axes: a route at its own speed and class)")
    parser.add_argument("--speeds", default=None, help="the speeds of every id, e.g. 50,80 (km/h; a route's too, "
                        "not a line's: its profile sets it)")
    parser.add_argument("--classes", default=None, help="the ISO 8608 classes of every id, e.g. A,B")
    parser.add_argument("--loads", default=None, help="the load cases of every id, e.g. AW0")
    parser.add_argument("--duration-s", type=float, default=None,
                        help="seconds per episode (default: each id's own: 20 s on the straight, the whole route "
                             "on a route id)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--engine", choices=ENGINES, default="local",
                        help="local: worker processes here; dask: a Dask cluster (extra [cluster])")
    parser.add_argument("--address", default=None, help="an existing Dask scheduler, tcp://host:port (--engine dask)")
    parser.add_argument("--out", default="runs/evaluate")
    parser.add_argument("--no-progress", action="store_true")
    return parser


def _grid_from_args(parser: argparse.ArgumentParser, args: argparse.Namespace) -> list[Scenario]:
    """The grid the flags ask for, or a parser error naming the flag."""
    if args.quick and args.grid not in (None, "quick"):
        parser.error(f"--quick with --grid {args.grid}: --quick is --grid quick; give one of them")

    def items(flag: str, text: str | None) -> list[str] | None:
        if text is None:
            return None
        values = [v.strip() for v in text.split(",") if v.strip()]
        if not values:
            parser.error(f"{flag} = {text!r}: expected values separated by commas")
        return values

    speeds = None
    if args.speeds is not None:
        try:
            speeds = [float(v) for v in items("--speeds", args.speeds) or []]
        except ValueError:
            parser.error(f"--speeds = {args.speeds!r}: expected numbers (km/h) separated by commas")
    try:
        return build_grid("quick" if args.quick else args.grid or "full", items("--envs", args.envs), speeds,
                          items("--classes", args.classes), items("--loads", args.loads))
    except ValueError as exc:
        flag = next((f for f in ("speeds", "classes", "loads") if str(exc).startswith(f)), "envs")
        parser.error(f"--{flag}: {exc}")
    raise AssertionError  # parser.error exits


def _check_args(parser: argparse.ArgumentParser, args: argparse.Namespace, controllers: list[str]) -> None:
    """A parser error for a bad setting, before any episode runs."""
    if args.seeds < 1:
        parser.error(f"--seeds = {args.seeds}: must be >= 1")
    if args.seed_base < 0:
        parser.error(f"--seed-base = {args.seed_base}: must be >= 0")
    if args.duration_s is not None and not args.duration_s > 0:
        parser.error(f"--duration-s = {args.duration_s}: must be > 0 s")
    if args.workers < 1:
        parser.error(f"--workers = {args.workers}: must be >= 1")
    from ..analysis.engines import check_engine_args

    check_engine_args(parser, args.engine, args.address)
    for ctrl in controllers:  # a bad name or policy folder is refused before any episode runs
        try:
            run_env_id(ctrl, Scenario("MonorailTrain-v0", 80.0, "A", "AW0"))
        except ValueError as exc:
            parser.error(f"--controllers: {exc}")


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    controllers = [c.strip() for c in args.controllers.split(",") if c.strip()]
    if "passive" not in controllers:
        controllers.insert(0, "passive")
    _check_args(parser, args, controllers)
    scenarios = _grid_from_args(parser, args)
    if args.duration_s is not None:
        for sc in scenarios:
            own = own_duration_s(sc.env_id, sc.speed_kmh)
            if is_route(sc.env_id) and not is_line(sc.env_id) and args.duration_s < own:
                print(f"note: --duration-s {args.duration_s:g} covers part of {sc.env_id}'s route at "
                      f"{sc.speed_kmh:g} km/h (the whole route takes {own:g} s)")
    seeds = [args.seed_base + i for i in range(args.seeds)]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cache = JobCache(out / ".evaluate_cache")
    if len(cache):
        print(f"resuming: {len(cache)} finished episodes in {cache.folder}")
    df, traces = evaluate(controllers, scenarios, seeds, args.duration_s, args.workers, not args.no_progress,
                          cache=cache, engine=args.engine, address=args.address)
    with tempfile.TemporaryDirectory(dir=out) as stage:
        st = Path(stage)
        df.to_csv(st / "evaluation.csv", index=False)
        (st / "evaluation.md").write_text(
            "# Controllers against passive\n\n## Overview: mean of the cars (± the spread over seeds)\n\n"
            + overview_markdown(df) + "\n## Per car (mean ± std over seeds)\n\n" + summary_markdown(df))
        figures = [p.name for p in plots(df, traces, st)]
        for name in figures:
            os.replace(st / name, out / name)
        os.replace(st / "evaluation.csv", out / "evaluation.csv")
        os.replace(st / "evaluation.md", out / "evaluation.md")
    cache.clear()  # the outputs are complete: a rerun starts afresh
    mean = df.groupby("controller")[["sperling_lateral", "sperling_vertical", "d2_max"]].mean()
    print(mean.to_string(float_format=lambda x: f"{x:.3f}"))
    print(f"wrote {out / 'evaluation.csv'}, {out / 'evaluation.md'}" + "".join(f", {f}" for f in figures))
    return 0
