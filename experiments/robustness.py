"""Controllers on vehicles and sensors they were not tuned or trained on (issue 27 §3, "Robustness").

    nice python experiments/robustness.py --out docs/robustness

Each controller (``--controllers``, as ``monorail evaluate`` names them; passive always joins) runs
every scenario (the straight at 80 km/h, class B and at 20 km/h, class A, both AW0, on
``MonorailTrain-v1``; the R100 route ``MonorailCurve-v1`` at its own 36 km/h, class A, AW0; ``--load``
sets another load case for all of them) on every condition:

* ``default``: the default vehicle (``chongqing_line3``), the one every controller was tuned or trained on;
* ``calibrated``: each shipped calibrated variant (``reproduction.cli.CALIBRATED_VEHICLES``: today
  ``chongqing_line3_intercar_lateral``, a passive lateral damper per coupler), as ``vehicle=``;
* ``draw k``: ``--draws`` vehicles drawn from ``--draw-seed``: the ``--parameters`` of the sensitivity
  study (``analysis.sensitivity_ranges.PARAMETERS``; default the four its Sobol stage took as the
  influential ones, docs/fidelity.md §4) drawn uniformly (log-uniformly where the study does) in
  their plausible ranges, every other value the default's, as ``vehicle_overrides=``;
* ``noise low`` / ``noise high``: the default vehicle with white noise on the observed
  accelerometers (``sensor_noise_std``, linear m/s² and angular rad/s², ``NOISE_LEVELS``);
* ``graded line`` (``--gradients``; line scenarios only): the default vehicle on the reference line
  with the line file's grades and vertical curves (``MonorailLine-v1``'s ``gradients=True``), which
  no controller was tuned or trained on (their lines were level).

``--scenarios 3`` adds the reference line (``MonorailLine-v1``, class B, a 25 s window drawn from
each seed) to the three default scenarios' choice.

Paired: on each condition, every controller rides the same beams (the same seeds) on the same
vehicle as passive. Per condition, scenario and controller: the change of the car-mean Sperling
index against passive's (mean over seeds), laterally and vertically, and the mean over seeds of the
paired difference of the episode D2 maximum (over cars, bogies and time); "worse than passive" is
issue 27's rule (either index more than 0.5 % above, or that D2 difference above +0.01). Episodes
come from ``monorail_env.agents.evaluate.run_episode`` (a policy in its own env version, on one torch
thread). Writes ``robustness.csv`` (one row per car and episode), ``paired.csv`` (one row per
episode with passive's beside it), ``robustness.md`` and ``robustness.png``, staged and moved in
whole; finished episodes are kept in ``OUT/.robustness_cache`` (``monorail_env.resume``) until
then, so the same command resumes after an interruption.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from monorail_env.agents import evaluate as ev
from monorail_env.agents.evaluate import LINE_SPEED_KMH, Scenario, own_duration_s, run_episode
from monorail_env.agents.floors import MAX_D2_RISE, MAX_INDEX_RISE_PCT, paired_change, with_line_speed_key
from monorail_env.agents.train import OutOfTrainingConditionsWarning
from monorail_env.analysis.sensitivity import overrides_for, to_values
from monorail_env.analysis.sensitivity_ranges import PARAMETERS, Parameter
from monorail_env.config.schema import LOAD_CASES
from monorail_env.reproduction.cli import CALIBRATED_VEHICLES
from monorail_env.resume import JobCache, staged_outputs

CONTROLLERS = "passive,modal_skyhook,ppo:default"
#: The scenarios: issue 27's training point, the low-speed smooth-beam corner where the law and the
#: earlier PPO rode worse than passive, and the R100 route (its own speed and class).
#: Index 3, the reference line, is chosen with ``--scenarios`` (the default set is the first three).
SCENARIOS = (Scenario("MonorailTrain-v1", 80.0, "B", "AW0"), Scenario("MonorailTrain-v1", 20.0, "A", "AW0"),
             Scenario("MonorailCurve-v1", 36.0, "A", "AW0"), Scenario("MonorailLine-v1", LINE_SPEED_KMH, "B", "AW0"))
DEFAULT_SCENARIOS = (0, 1, 2)
#: The graded line's condition (``--gradients``): env kwargs for line scenarios only.
GRADED_LINE = "graded line"
#: The influential [E] values: the four the sensitivity study's Sobol stage took from its Morris
#: ranking (docs/fidelity.md §4): the coupler joints' rotational stiffness (most of the comfort
#: statistics' variance), the running tyres' radial stiffness (the curve's D1), the secondary vertical
#: dampers (the dampers the controllers command) and the stabilizing tyres' radial stiffness (the curve's D2).
INFLUENTIAL = ("coupler.joint_rotational_stiffness_Nmprad", "tyres.running.radial_stiffness_Npm",
               "secondary_suspension.vertical_damper_damping_Nspm", "tyres.stabilizing.radial_stiffness_Npm")
#: Sensor-noise levels [E]: white noise (linear m/s², angular rad/s²) per 0.01 s sample on the
#: acceleration channels. Low: a low-cost MEMS accelerometer (a few hundred µg/√Hz over the 50 Hz
#: band, about 0.02 m/s²) [E, not re-read]; high: five times that, about 40 % of the passive train's
#: floor-lateral RMS at 80 km/h class B (0.26 m/s², seed 6400000) and above the whole signal at
#: 20 km/h class A (0.04 m/s²). The angular channels get half (their RMS is 0.05-0.12 rad/s² at 80 km/h).
NOISE_LEVELS: dict[str, tuple[float, float]] = {"noise low": (0.02, 0.01), "noise high": (0.1, 0.05)}
SEED_BASE = 6_400_000
KEYS = ["condition", "grid_env_id", "speed_kmh", "track_class", "load_case"]


@dataclass(frozen=True)
class Condition:
    """One vehicle/sensor condition: its name, kind and the env kwargs that make it (JSON, hashable)."""

    name: str
    kind: str  # "default", "calibrated", "draw", "noise"
    kwargs_json: str = "{}"
    note: str = ""

    @property
    def env_kwargs(self) -> dict[str, Any]:
        kwargs: dict[str, Any] = json.loads(self.kwargs_json)
        return kwargs


def _parameters(paths: tuple[str, ...]) -> tuple[Parameter, ...]:
    known = {p.path: p for p in PARAMETERS}
    missing = [p for p in paths if p not in known]
    if missing:
        raise ValueError(f"parameters: {missing[0]!r} is not a parameter of the sensitivity study "
                         f"(analysis.sensitivity_ranges.PARAMETERS); e.g. {', '.join(INFLUENTIAL)}")
    return tuple(known[p] for p in paths)


def draw_values(k: int, seed: int, paths: tuple[str, ...] = INFLUENTIAL) -> np.ndarray:
    """``k`` draws (k, len(paths)) of the parameters in their ranges: uniform, or log-uniform where the
    study samples them so (``sensitivity.to_values``); values in the parameter's unit, or factors."""
    if k < 0:
        raise ValueError(f"draws = {k}: must be >= 0")
    params = _parameters(paths)
    unit = np.random.default_rng(seed).random((k, len(params)))
    return to_values(unit, params)


def conditions(draws: int = 4, draw_seed: int = 0, paths: tuple[str, ...] = INFLUENTIAL,
               calibrated: tuple[str, ...] = CALIBRATED_VEHICLES,
               noise: dict[str, tuple[float, float]] | None = None, gradients: bool = False) -> list[Condition]:
    """The default vehicle, the calibrated variants, the drawn vehicles, the noise levels and
    (``gradients``) the graded line."""
    out = [Condition("default", "default", note="chongqing_line3, noiseless sensors")]
    out += [Condition(f"calibrated {v}", "calibrated", json.dumps({"vehicle": v}), f"vehicle={v}") for v in calibrated]
    for i, values in enumerate(draw_values(draws, draw_seed, paths)):
        note = ", ".join(f"{'.'.join(p.split('|')[0].split('.')[-2:])} = {v:.4g}"
                         for p, v in zip(paths, values, strict=True))
        out.append(Condition(f"draw {i + 1}", "draw",
                             json.dumps({"vehicle_overrides": overrides_for(values, paths)}, sort_keys=True), note))
    for name, pair in (NOISE_LEVELS if noise is None else noise).items():
        out.append(Condition(name, "noise", json.dumps({"sensor_noise_std": list(pair)}),
                             f"sensor_noise_std = ({pair[0]:g} m/s², {pair[1]:g} rad/s²)"))
    if gradients:
        out.append(Condition(GRADED_LINE, "gradients", json.dumps({"gradients": True}),
                             "the reference line with the line file's grades (gradients=True); line scenarios only"))
    return out


Job = tuple[str, Scenario, int, float, Condition]


def check_graded_line(conds: list[Condition], scenarios: tuple[Scenario, ...] | list[Scenario]) -> None:
    """Refuse the graded line's condition where no scenario is a line (it would ride nothing)."""
    if any(c.kind == "gradients" for c in conds) and not any(ev.is_line(sc.env_id) for sc in scenarios):
        raise ValueError("the graded line needs a line scenario (--scenarios 3)")


def jobs(controllers: list[str], scenarios: tuple[Scenario, ...] | list[Scenario], seeds: list[int],
         conds: list[Condition], duration_s: float | None = None) -> list[Job]:
    """Every (controller, scenario, seed, duration, condition) episode; ``duration_s`` None: each
    scenario's own (``evaluate.own_duration_s``: 20 s on the straight, the whole R100 route)."""
    check_graded_line(conds, scenarios)
    out = []
    for cond, sc, ctrl, seed in itertools.product(conds, scenarios, controllers, seeds):
        if cond.kind == "gradients" and not ev.is_line(sc.env_id):
            continue  # grades are a line's: the straight and the curve ids have none
        env_id, why = ev.run_env_id(ctrl, sc)
        if env_id != sc.env_id:
            raise ValueError(f"controller {ctrl!r} runs {env_id} on {sc.env_id} ({why or 'another version'}): "
                             "every controller must ride the same id as passive")
        dur = own_duration_s(sc.env_id, sc.speed_kmh) if duration_s is None else float(duration_s)
        out.append((ctrl, sc, seed, dur, cond))
    return out


def warn_outside_training(controllers: list[str], job_list: list[Job]) -> None:
    """One warning per policy over the whole study, with each condition's env kwargs (a graded line
    is another track) over the scenario's."""
    from monorail_env.agents.safety import split_guarded

    for ctrl in controllers:
        inner = split_guarded(ctrl)[0]  # a guarded policy is warned as its policy
        if ev._policy_kind(inner):
            runs = dict.fromkeys((sc, dur, cond) for c, sc, _, dur, cond in job_list if c == ctrl)
            made = []
            for sc, dur, cond in runs:
                env_id, kwargs = ev._env_kwargs(ctrl, sc, dur)
                made.append((env_id, {**kwargs, **cond.env_kwargs}))
            ev._warn_outside_training(inner, made)


def run_job(job: Job) -> list[dict[str, Any]]:
    """One episode's per-car rows, labelled with its condition (the policy's out-of-training warning
    is given once for the whole study by ``main``)."""
    ctrl, sc, seed, dur, cond = job
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OutOfTrainingConditionsWarning)
        rows = run_episode(ctrl, sc, seed, dur, env_kwargs=cond.env_kwargs)["rows"]
    return [{**r, "condition": cond.name, "condition_kind": cond.kind, "condition_kwargs": cond.kwargs_json}
            for r in rows]


def run_study(job_list: list[Job], workers: int = 1, cache: Any = None, progress: bool = True) -> pd.DataFrame:
    """Every job's rows (finished ones from ``cache``, a ``resume.JobCache``; the key holds the policy's
    or gains file's bytes, so a changed input runs again)."""
    from monorail_env.analysis.engines import run_cached

    digests = {c: ev._inputs_digest(c) for c in dict.fromkeys(j[0] for j in job_list)}
    done = run_cached(run_job, job_list, cache if cache is not None else ev._NoCache(),
                      lambda j: ("robustness", j, digests[j[0]]), workers=workers, progress=progress,
                      desc="robustness: episodes")
    return pd.DataFrame([row for rows in done for row in rows])


def paired(df: pd.DataFrame) -> pd.DataFrame:
    """One row per episode: its car-mean Sperling indices and D2 maximum, passive's on the same
    condition, scenario and seed beside them, and the changes (passive's own row: 0 by construction).
    A line's NaN speed becomes -1, so that its rows are grouped (a NaN key would drop them)."""
    df = with_line_speed_key(df)
    episode = df.groupby([*KEYS, "controller", "seed"], sort=False).agg(
        lateral=("sperling_lateral", "mean"), vertical=("sperling_vertical", "mean"),
        d2=("d2_max", "max"), env_id=("env_id", "first")).reset_index()
    passive = episode[episode.controller == "passive"].drop(columns=["controller", "env_id"])
    out = episode.merge(passive, on=[*KEYS, "seed"], suffixes=("", "_passive"), how="left")
    if out["lateral_passive"].isna().any():
        missing = out[out["lateral_passive"].isna()].iloc[0]
        raise ValueError(f"no passive episode for {missing['condition']}, {missing['grid_env_id']}, seed "
                         f"{missing['seed']}: passive must run every condition, scenario and seed")
    out["d_lateral_pct"] = 100 * (out.lateral / out.lateral_passive - 1)
    out["d_vertical_pct"] = 100 * (out.vertical / out.vertical_passive - 1)
    out["d_d2_max"] = out.d2 - out.d2_passive
    return out


def summary(pairs: pd.DataFrame) -> pd.DataFrame:
    """Per condition, scenario and controller: the change of the seeds' mean car-mean index against
    passive's, the mean paired ΔD2 of the episode maximum, issue 27's verdict, and the lateral and
    vertical change's shift from the same controller's on the default vehicle (points of %)."""
    out = paired_change(pairs, KEYS, sort=False)
    base = out[out.condition == "default"][[*KEYS[1:], "controller", "d_lateral_pct", "d_vertical_pct"]]
    if not base.empty:
        ref = out.merge(base, on=[*KEYS[1:], "controller"], how="left", suffixes=("", "_default"))
        out["shift_lateral_pts"] = (ref["d_lateral_pct"] - ref["d_lateral_pct_default"]).to_numpy()
        out["shift_vertical_pts"] = (ref["d_vertical_pct"] - ref["d_vertical_pct_default"]).to_numpy()
    return out


def _scenario_label(env_id: str, speed_kmh: float, track_class: str, load_case: str) -> str:
    if ev.is_line(env_id):
        return f"reference line {track_class} {load_case}"
    name = "R100 route" if env_id.startswith("MonorailCurve") else "straight"
    return f"{name} {speed_kmh:g} km/h {track_class} {load_case}"


def markdown(table: pd.DataFrame, conds: list[Condition], command: str, wall_s: float, seeds: list[int],
             episodes: int, passive_noise_identical: bool | None, cached: int = 0) -> str:
    """The report: the verdict counts, the table, the conditions, and the checks."""
    t = table.assign(scenario=[_scenario_label(*k) for k in zip(table.grid_env_id, table.speed_kmh,
                                                                   table.track_class, table.load_case, strict=True)])
    others = t[t.controller != "passive"]
    count = others.groupby(["controller", "condition"], sort=False).agg(
        worse=("worse_than_passive", "sum"), scenarios=("worse_than_passive", "size")).reset_index()
    wide = count.pivot(index="controller", columns="condition", values="worse").reindex(
        columns=[c.name for c in conds if c.name in set(count.condition)])
    n_sc = int(count.scenarios.max()) if not count.empty else 0
    cells = ["| condition | scenario | controller | ΔW lateral | ΔW vertical | ΔD2 episode max | worse | "
             "shift lat. vs default | shift vert. vs default |", "|---|---|---|---|---|---|---|---|---|"]
    for _, r in others.iterrows():
        shift_l = "" if r.condition == "default" else f"{r.get('shift_lateral_pts', np.nan):+.1f}"
        shift_v = "" if r.condition == "default" else f"{r.get('shift_vertical_pts', np.nan):+.1f}"
        cells.append(f"| {r.condition} | {r.scenario} | {r.controller} | {r.d_lateral_pct:+.1f} % | "
                     f"{r.d_vertical_pct:+.1f} % | {r.d_d2_max:+.3f} | {'**yes**' if r.worse_than_passive else 'no'} "
                     f"| {shift_l} | {shift_v} |")
    cond_rows = ["| condition | kind | what |", "|---|---|---|"]
    cond_rows += [f"| {c.name} | {c.kind} | {c.note} |" for c in conds]
    check = ("" if passive_noise_identical is None else
             f"\nPassive with sensor noise rides exactly as passive without it (it reads no sensor; the noise "
             f"draws leave the beams alone): **{'yes' if passive_noise_identical else 'NO'}**.\n")
    return (f"# Robustness: controllers on vehicles and sensors they were not trained on\n\n"
            f"Command: `{command}`  \nWall time: {wall_s:.0f} s for {episodes} episodes"
            + (f" ({cached} of them from an interrupted run's cache)" if cached else "") + "; seeds "
            f"{seeds[0]}-{seeds[-1]}.\n\n"
            f"Worse than passive (issue 27): either car-mean Sperling index more than {MAX_INDEX_RISE_PCT} % above "
            f"passive's on the same vehicle and beams, or the mean paired episode-D2-maximum difference above "
            f"+{MAX_D2_RISE}. Scenarios worse than passive, of {n_sc}, per controller and condition:\n\n"
            + wide.to_markdown() + "\n\n## Every condition, scenario and controller\n\n"
            "Δ against passive on the same condition (vehicle, sensors) and seeds; the shift: the Δ here minus "
            "the same controller's Δ on the default vehicle (points of %).\n\n"
            + "\n".join(cells) + "\n\n## Conditions\n\n" + "\n".join(cond_rows) + "\n" + check)


def figure(table: pd.DataFrame, conds: list[Condition], path: Path) -> Path | None:
    """Δ lateral, Δ vertical (%) and ΔD2 per condition, a panel per scenario and a bar per controller."""
    from monorail_env.plotting import pyplot

    plt = pyplot()
    if plt is None:
        return None
    t = table[table.controller != "passive"]
    scen = list(dict.fromkeys(zip(t.grid_env_id, t.speed_kmh, t.track_class, t.load_case, strict=True)))
    ctrls = list(dict.fromkeys(t.controller))
    names = [c.name for c in conds if c.name in set(t.condition)]
    fig, axes = plt.subplots(3, len(scen), figsize=(4.6 * len(scen), 9.0), squeeze=False, sharex=True)
    width = 0.8 / max(len(ctrls), 1)
    x = np.arange(len(names))
    rows = (("d_lateral_pct", "ΔW lateral vs passive [%]", MAX_INDEX_RISE_PCT),
            ("d_vertical_pct", "ΔW vertical vs passive [%]", MAX_INDEX_RISE_PCT),
            ("d_d2_max", "Δ episode D2 max vs passive [-]", MAX_D2_RISE))
    for j, sc in enumerate(scen):
        sub = t[(t.grid_env_id == sc[0]) & (t.speed_kmh == sc[1]) & (t.track_class == sc[2]) & (t.load_case == sc[3])]
        for i, (col, label, floor) in enumerate(rows):
            ax = axes[i, j]
            for k, ctrl in enumerate(ctrls):
                vals = sub[sub.controller == ctrl].set_index("condition")[col].reindex(names)
                ax.bar(x + (k - (len(ctrls) - 1) / 2) * width, vals.to_numpy(), width, label=ctrl, color=f"C{k}")
            ax.axhline(0.0, color="k", lw=0.8)
            ax.axhline(floor, color="r", ls="--", lw=0.8)
            ax.grid(True, axis="y", alpha=0.3)
            if j == 0:
                ax.set_ylabel(label)
            if i == 0:
                ax.set_title(_scenario_label(*sc))
            if i == len(rows) - 1:
                ax.set_xticks(x, [n.replace("calibrated ", "cal. ").replace("chongqing_line3_", "") for n in names],
                              rotation=45, ha="right", fontsize=8)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Paired against passive on the same vehicle, sensors and beams (red: issue 27's floor)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def passive_noise_check(df: pd.DataFrame) -> bool | None:
    """Whether passive's rows on every noise condition equal its default-vehicle rows (None: not run)."""
    p = with_line_speed_key(df[df.controller == "passive"])
    cols = ["sperling_lateral", "sperling_vertical", "d2_max"]
    on = ["grid_env_id", "speed_kmh", "track_class", "load_case", "seed", "car"]
    base = p[p.condition == "default"][on + cols]
    noisy = p[p.condition_kind == "noise"]
    if base.empty or noisy.empty:
        return None
    j = noisy.merge(base, on=on, how="left", suffixes=("", "_default"))
    return bool(all((j[c] == j[f"{c}_default"]).all() for c in ("sperling_lateral", "sperling_vertical", "d2_max")))


def write_outputs(df: pd.DataFrame, conds: list[Condition], out: Path, command: str, wall_s: float,
                  seeds: list[int], cached: int = 0) -> pd.DataFrame:
    """The four outputs, staged and moved into ``out`` whole; returns the summary table."""
    pairs = paired(df)
    table = summary(pairs)
    with staged_outputs(out) as stage:
        df.to_csv(stage / "robustness.csv", index=False)
        pairs.to_csv(stage / "paired.csv", index=False)
        n_episodes = len(pairs)
        (stage / "robustness.md").write_text(markdown(table, conds, command, wall_s, seeds, n_episodes,
                                                      passive_noise_check(df), cached))
        figure(table, conds, stage / "robustness.png")
    return table


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controllers", default=CONTROLLERS, help="as monorail evaluate names them (passive joins)")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--seed-base", type=int, default=SEED_BASE, help="beams no other study used")
    parser.add_argument("--draws", type=int, default=4, help="vehicles drawn from the sensitivity ranges")
    parser.add_argument("--draw-seed", type=int, default=0)
    parser.add_argument("--parameters", default=",".join(INFLUENTIAL),
                        help="the drawn parameters (paths of analysis.sensitivity_ranges.PARAMETERS)")
    parser.add_argument("--no-calibrated", action="store_true", help="leave out the calibrated vehicle(s)")
    parser.add_argument("--no-noise", action="store_true", help="leave out the sensor-noise conditions")
    parser.add_argument("--gradients", action="store_true",
                        help="add the graded line (the reference line with its file's grades; needs --scenarios 3)")
    parser.add_argument("--duration-s", type=float, default=None,
                        help="seconds per episode (default: each id's own: 20 s straight, the whole R100 route)")
    parser.add_argument("--scenarios", default=None,
                        help="indices into the scenarios (0: 80 km/h B, 1: 20 km/h A, 2: R100, 3: the reference "
                             "line; default 0,1,2), e.g. 0,2")
    parser.add_argument("--load", default=None, help="one load case for every scenario, e.g. AW3 (default: AW0)")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--out", default="runs/robustness")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    for flag, value, lo in (("--seeds", args.seeds, 1), ("--draws", args.draws, 0), ("--workers", args.workers, 1),
                            ("--seed-base", args.seed_base, 0)):
        if value < lo:
            parser.error(f"{flag} = {value}: must be >= {lo}")
    if args.duration_s is not None and not args.duration_s > 0:
        parser.error(f"--duration-s = {args.duration_s}: must be > 0 s")
    controllers = [c.strip() for c in args.controllers.split(",") if c.strip()]
    if "passive" not in controllers:
        controllers.insert(0, "passive")
    scenarios: list[Scenario] = [SCENARIOS[i] for i in DEFAULT_SCENARIOS]
    if args.scenarios is not None:
        try:
            scenarios = [SCENARIOS[int(i)] for i in args.scenarios.split(",") if i.strip()]
        except (ValueError, IndexError):
            parser.error(f"--scenarios = {args.scenarios!r}: indices 0..{len(SCENARIOS) - 1} separated by commas")
    if args.load is not None:
        if args.load not in LOAD_CASES:
            parser.error(f"--load = {args.load!r}: allowed values are {list(LOAD_CASES)}")
        scenarios = [dataclasses.replace(sc, load_case=args.load) for sc in scenarios]
    paths = tuple(p.strip() for p in args.parameters.split(",") if p.strip())
    try:
        conds = conditions(args.draws, args.draw_seed, paths, () if args.no_calibrated else CALIBRATED_VEHICLES,
                           {} if args.no_noise else None, args.gradients)
        for ctrl in controllers:
            ev.run_env_id(ctrl, scenarios[0])  # a bad name or policy folder is refused before any episode
    except ValueError as exc:
        parser.error(str(exc))
    seeds = [args.seed_base + i for i in range(args.seeds)]
    try:
        check_graded_line(conds, scenarios)
    except ValueError as exc:
        parser.error(f"--gradients: {exc}")
    try:
        job_list = jobs(controllers, scenarios, seeds, conds, args.duration_s)
    except ValueError as exc:
        parser.error(f"--controllers: {exc}")
    warn_outside_training(controllers, job_list)
    out = Path(args.out)
    cache = JobCache(out / ".robustness_cache")
    cached = len(cache)
    if cached:
        print(f"resuming: {cached} finished episodes in {cache.folder}")
    t0 = time.perf_counter()
    df = run_study(job_list, args.workers, cache, not args.no_progress)
    wall = time.perf_counter() - t0
    command = "python experiments/robustness.py " + " ".join(sys.argv[1:] if argv is None else argv)
    write_outputs(df, conds, out, command.strip(), wall, seeds, cached)
    cache.clear()  # the outputs are whole: a rerun starts afresh
    print((out / "robustness.md").read_text().split("## Every condition")[0])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
