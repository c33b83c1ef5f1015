"""Learning curves on the reference line: each saved checkpoint of a training run, ridden on the line.

    python experiments/line_learning_curves.py \
        --group "PPO per car, from scratch=runs/curves/ppo_s0,runs/curves/ppo_s1,runs/curves/ppo_s2" \
        --group "SAC per car, from scratch=runs/curves/sac_s0,runs/curves/sac_s1,runs/curves/sac_s2" \
        --seed-base 9100000 --seeds 5 --workers 2 --out docs/control_operating_range/line_learning_curves

``monorail train`` validates a line run on windows of generated routes of its own
(``experiments/learning_curves.py`` plots those). This script asks the question a user of the line
task asks instead: how does the policy at each saved step ride the fixed reference line
(``MonorailLine-v1`` as ``monorail evaluate`` runs it: 25 s windows, class B, AW0 and AW3), paired
with passive on the same windows, beside the best law (``modal_skyhook@offset``) and any other
``--reference`` controller (the shipped defaults). The LQR oracle cannot be linearised about a line,
so it has no line here. Nothing selects on these seeds: they are a figure, not a test.

Each run's saved policies (``agents.train.run_checkpoints``: its checkpoints, and the final
``model.zip`` where no checkpoint was saved at the run's last step; a checkpoint there is what the
run's own last validation rode, ``model.zip`` may be one update later) are ridden at up to
``--points`` evenly spaced saved steps, the last always among them. The runs of a group must be
ridden at the same steps (their band and mean are over the same policies). With ``--cache DIR`` the
checkpoint folders (named by the run's path and their files' bytes, so a retrained run is copied
afresh) and the finished episodes are kept there, so an interrupted run resumes.

Writes ``curves.csv`` (one row per group, run, saved step and load), ``references.csv``,
``evaluation.csv`` (every car of every episode, as ``monorail evaluate`` writes it), ``curves.md``
and ``curves.png``; staged, then moved in whole.
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from monorail_env.agents import evaluate as ev
from monorail_env.agents.evaluate import LINE_CLASSES, LINE_SPEED_KMH, Scenario, evaluate
from monorail_env.agents.floors import evaluation_floors
from monorail_env.agents.train import (
    RUN_RECORD_FILES,
    OutOfTrainingConditionsWarning,
    checkpoint_run_folder,
    run_checkpoints,
)
from monorail_env.config.schema import LOAD_CASES
from monorail_env.plotting import pyplot
from monorail_env.resume import JobCache, staged_outputs

LINE_ID = "MonorailLine-v1"
#: The fixed controllers beside the curves unless --reference says otherwise: the best law.
DEFAULT_REFERENCES = ("modal_skyhook@offset",)
#: Columns of a paired row that the outputs keep.
CHANGES = ["seeds", "d_lateral_pct", "d_vertical_pct", "d_d2_max", "lateral", "vertical", "d2_max",
           "lateral_passive", "vertical_passive", "d2_max_passive"]


def parse_group(spec: str) -> tuple[str, list[Path]]:
    """``NAME=run[,run...]`` as (name, run folders); each folder must be a ``monorail train`` run."""
    name, sep, folders = spec.partition("=")
    runs = [Path(f) for f in folders.split(",") if f]
    if not sep or not name or not runs:
        raise ValueError(f"--group {spec!r}: write NAME=run_folder[,run_folder...]")
    for run in runs:
        missing = [f for f in RUN_RECORD_FILES if not (run / f).is_file()]
        if missing:
            raise ValueError(f"--group {spec!r}: {run} is not a run folder of monorail train (no {', '.join(missing)})")
    return name, runs


def chosen_steps(steps: list[int], points: int) -> list[int]:
    """Up to ``points`` of a run's saved steps, evenly spaced over them, the last always among them."""
    if points < 1:
        raise ValueError(f"--points = {points}: must be at least 1")
    if len(steps) <= points:
        return list(steps)
    index = np.unique(np.round(np.linspace(len(steps) - 1, 0, points)).astype(int))
    return [steps[i] for i in index]


def _unique(flag: str, values: list[str]) -> list[str]:
    repeated = sorted({v for v in values if values.count(v) > 1})
    if repeated:
        raise ValueError(f"{flag}: {repeated} given more than once; each may appear once")
    return values


def _loads(text: str) -> list[str]:
    loads = [x.strip() for x in text.split(",") if x.strip()]
    bad = [x for x in loads if x not in LOAD_CASES]
    if not loads or bad:
        raise ValueError(f"--loads = {text!r}: each must be one of {list(LOAD_CASES)}")
    return _unique(f"--loads = {text!r}", loads)


def group_steps(groups: list[tuple[str, list[Path]]], points: int) -> dict[Path, list[int]]:
    """The saved steps each run is ridden at: the same for every run of a group. Refused: a run with
    no saved policy, a run named twice, and a group whose runs would be ridden at different steps."""
    out: dict[Path, list[int]] = {}
    for name, runs in groups:
        for run in runs:
            if run.resolve() in {r.resolve() for r in out}:
                raise ValueError(f"--group {name!r}: {run} is named more than once (in this or another group)")
            steps = chosen_steps(list(run_checkpoints(run)), points)
            if not steps:
                raise ValueError(f"--group {name!r}: {run} has no saved policy (no model.zip, no checkpoints/)")
            out[run] = steps
        ridden = {tuple(out[run]) for run in runs}
        if len(ridden) > 1:
            raise ValueError(f"--group {name!r}: its runs would be ridden at different steps "
                             f"({', '.join(f'{r}: {out[r]}' for r in runs)}); group runs saved at the same steps")
    return out


def _episodes(controllers: list[str], scenarios: list[Scenario], seeds: list[int], workers: int, cache) -> pd.DataFrame:
    """``evaluate``'s rows, its out-of-training warnings told in one line (a line run is trained on
    generated routes by design, so every checkpoint would warn that the reference line differs)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", OutOfTrainingConditionsWarning)
        df, _ = evaluate(controllers, scenarios, seeds, None, workers, cache=cache, psd=False)
    outside = [str(w.message) for w in caught if issubclass(w.category, OutOfTrainingConditionsWarning)]
    for w in caught:
        if not issubclass(w.category, OutOfTrainingConditionsWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if outside:
        n_policies = sum(1 for c in controllers if c.split(":", 1)[0] in ev.POLICY_KINDS and ":" in c)
        print(f"{len(outside)} of {n_policies} policies run outside their training conditions; the first: {outside[0]}")
    return df


def check_episodes(df: pd.DataFrame, controllers: list[str], loads: list[str], seeds: list[int]) -> None:
    """Every controller rode every load and seed with finite indices: else an error naming what is
    missing or wrong, before anything is written (a curve must not quietly lose a point, nor a mean a
    car). Episodes that ended early (a tyre lifted) are kept, counted in ``terminated_episodes``."""
    if df.empty:
        raise RuntimeError(f"no episode ran: {controllers}")
    cars = df.groupby(["controller", "load_case", "seed"]).car.agg(["count", "nunique"])
    n_cars = int(df["n_cars"].iloc[0]) if "n_cars" in df else int(cars["nunique"].max())
    short = cars[(cars["count"] != n_cars) | (cars["nunique"] != n_cars)]
    if not short.empty:
        raise RuntimeError(f"episodes without one row per car ({n_cars}): {list(short.index[:3])}")
    ran = set(zip(df.controller, df.load_case, df.seed, strict=True))
    missing = [(c, load) for c in controllers for load in loads if any((c, load, s) not in ran for s in seeds)]
    if missing:
        raise RuntimeError(f"no episode on {LINE_ID} for {missing[:3]}{' ...' if len(missing) > 3 else ''}: "
                           "every controller must ride every load and seed (was it skipped above?)")
    cols = ["sperling_lateral", "sperling_vertical", "d2_max"]
    bad = sorted(set(df.controller[~np.isfinite(df[cols].to_numpy(dtype=float)).all(axis=1)]))
    if bad:
        raise RuntimeError(f"non-finite Sperling or D2 for {bad}: nothing written")
    ended = sorted(set(df.controller[df["terminated"].astype(bool)])) if "terminated" in df else []
    if ended:
        print(f"episodes ended early (terminated) for {ended}: counted in terminated_episodes")


def terminated_episodes(df: pd.DataFrame) -> pd.DataFrame:
    """Per controller and load: how many of its episodes ended early."""
    flags = df.assign(terminated=df.get("terminated", False)).groupby(["controller", "load_case", "seed"])["terminated"]
    return flags.any().groupby(["controller", "load_case"]).sum().rename("terminated_episodes").reset_index()


def _summary(curves: pd.DataFrame, refs: pd.DataFrame) -> str:
    """Per group and load: the mean over its runs at the last step and at its best step (lateral)."""
    lines = []
    for (group, load), g in curves.groupby(["group", "load_case"], sort=False):
        per_step = g.groupby("steps")[["d_lateral_pct", "d_vertical_pct", "d_d2_max"]].mean()
        worst = g.groupby("steps")["d_lateral_pct"].max()
        best = per_step["d_lateral_pct"].idxmin()
        for label, steps in (("last", per_step.index.max()), ("best lateral (mean of runs)", best)):
            r = per_step.loc[steps]
            lines.append({"group": group, "load": load, "step": f"{label}: {steps / 1000:g} k",
                          "runs": g.run.nunique(), "Δ lateral %": r.d_lateral_pct,
                          "worst run, lateral %": worst.loc[steps], "Δ vertical %": r.d_vertical_pct,
                          "ΔD2 max": r.d_d2_max})
    for _, r in refs.iterrows():
        lines.append({"group": r.controller, "load": r.load_case, "step": "–", "runs": "–",
                      "Δ lateral %": r.d_lateral_pct, "worst run, lateral %": np.nan,
                      "Δ vertical %": r.d_vertical_pct, "ΔD2 max": r.d_d2_max})
    return pd.DataFrame(lines).to_markdown(index=False, floatfmt=".2f")


def _plot(curves: pd.DataFrame, refs: pd.DataFrame, loads: list[str], seeds: list[int]):
    plt = pyplot()  # None without matplotlib (the plot extra): no figure
    if plt is None:
        return None
    fig, axs = plt.subplots(len(loads), 3, figsize=(15, 3.8 * len(loads)), sharex=True, squeeze=False)
    styles = ["--", ":", "-.", (0, (5, 1))]
    for row, load in zip(axs, loads, strict=True):
        for i, (name, g) in enumerate(curves[curves.load_case == load].groupby("group", sort=False)):
            for ax, col in zip(row, ("d_lateral_pct", "d_vertical_pct", "d_d2_max"), strict=True):
                stats = g.groupby("steps")[col].agg(["mean", "min", "max"])
                ax.plot(stats.index, stats["mean"], color=f"C{i}", marker=".", label=f"{name} ({g.run.nunique()} runs)")
                ax.fill_between(stats.index, stats["min"], stats["max"], color=f"C{i}", alpha=0.2)
        for ax, col in zip(row, ("d_lateral_pct", "d_vertical_pct", "d_d2_max"), strict=True):
            ax.axhline(0.0, color="k", lw=0.8, label="passive")
            for j, (ctrl, r) in enumerate(refs[refs.load_case == load].set_index("controller").iterrows()):
                ax.axhline(r[col], color="k", ls=styles[j % len(styles)], lw=1.0, label=ctrl)
            ax.grid(alpha=0.3)
            ax.xaxis.set_major_formatter(lambda x, _pos: f"{x / 1000:g}")
        row[0].set_ylabel(f"{load}: Δ lateral W vs passive (%)")
        row[1].set_ylabel(f"{load}: Δ vertical W vs passive (%)")
        row[2].set_ylabel(f"{load}: D2 max − passive's")
    for ax in axs[-1]:
        ax.set_xlabel("train steps, thousands")
    axs[0][0].legend(fontsize=8)
    fig.suptitle(f"{LINE_ID}, the reference line (class B), windows of seeds {seeds[0]}–{seeds[-1]}: "
                 "saved steps, paired with passive; band: best to worst run")
    fig.tight_layout()
    return fig


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--group", action="append", required=True, help="NAME=run_folder[,run_folder...]")
    parser.add_argument("--reference", action="append", default=None,
                        help="a controller drawn as a line beside the curves (repeatable; default: "
                             f"{', '.join(DEFAULT_REFERENCES)})")
    parser.add_argument("--seed-base", type=int, default=9_100_000, help="the first window's seed")
    parser.add_argument("--seeds", type=int, default=5, help="windows per load case")
    parser.add_argument("--loads", default="AW0,AW3", help="comma-separated load cases")
    parser.add_argument("--points", type=int, default=8, help="saved steps evaluated per run, at most")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--cache", default=None, help="folder that keeps checkpoint folders and finished episodes")
    parser.add_argument("--out", default="docs/control_operating_range/line_learning_curves")
    args = parser.parse_args(argv)
    try:
        groups = [parse_group(g) for g in args.group]
        loads = _loads(args.loads)
        if args.seeds < 1:
            raise ValueError(f"--seeds = {args.seeds}: must be at least 1")
        if args.workers < 1:
            raise ValueError(f"--workers = {args.workers}: must be at least 1")
        if args.seed_base < 0:
            raise ValueError(f"--seed-base = {args.seed_base}: must be >= 0")
        chosen = group_steps(groups, args.points)
        references = _unique("--reference", args.reference or list(DEFAULT_REFERENCES))
        scenarios = [Scenario(LINE_ID, LINE_SPEED_KMH, LINE_CLASSES[0], load) for load in loads]
        for ref in references:  # a bad name or folder is refused before anything is copied or run
            if ev.run_env_id(ref, scenarios[0])[0] is None:
                raise ValueError(f"--reference {ref!r}: does not run {LINE_ID} ({ev.run_env_id(ref, scenarios[0])[1]})")
    except (ValueError, FileNotFoundError) as err:
        parser.error(str(err))
    seeds = list(range(args.seed_base, args.seed_base + args.seeds))

    work = Path(args.cache) if args.cache else Path(tempfile.mkdtemp(prefix="line_curves."))
    (work / "policies").mkdir(parents=True, exist_ok=True)
    try:
        meta: dict[str, dict] = {}
        for name, runs in groups:
            for run in runs:
                info = json.loads((run / "train_info.json").read_text())
                saved = run_checkpoints(run)
                for steps in chosen[run]:
                    folder = checkpoint_run_folder(run, f"{run.name}_{steps}", *saved[steps], work / "policies")
                    meta[f"{info['algo']}:{folder}"] = {"group": name, "run": str(run), "training_seed": info["seed"],
                                                       "algo": info["algo"], "steps": steps}
        controllers = ["passive", *references, *meta]
        df = _episodes(controllers, scenarios, seeds, args.workers, JobCache(work / "episodes") if args.cache else None)
    finally:
        if not args.cache:
            shutil.rmtree(work, ignore_errors=True)
    check_episodes(df, controllers, loads, seeds)
    paired = evaluation_floors(df)
    ended = terminated_episodes(df)
    paired = paired.merge(ended, on=["controller", "load_case"], how="left")  # each row its own count
    learned = paired[paired.controller.isin(meta)].reset_index(drop=True)
    curves = pd.concat([pd.DataFrame([meta[c] for c in learned.controller]),
                        learned[["load_case", *CHANGES, "terminated_episodes"]]], axis=1)
    curves = curves.sort_values(["group", "run", "load_case", "steps"], kind="stable").reset_index(drop=True)
    refs = paired[paired.controller.isin(references)][["controller", "load_case", *CHANGES,
                                                        "terminated_episodes"]].reset_index(drop=True)
    labels = pd.DataFrame([{"controller": c, **m} for c, m in meta.items()])
    df = df.merge(labels, on="controller", how="left")  # evaluation.csv says which run and step each row is
    df = df.astype({"training_seed": "Int64", "steps": "Int64"})  # blank, not NaN-as-float, on the references

    runs_md = pd.DataFrame([{"group": name, "run": str(run), **{k: json.loads((run / "train_info.json").read_text())
                                                                 .get(k) for k in ("seed", "timesteps", "wall_time_s")}}
                            for name, rs in groups for run in rs]).to_markdown(index=False, floatfmt=".0f")
    cmd = ("python experiments/line_learning_curves.py " + " ".join(f'--group "{g}"' for g in args.group)
           + "".join(f" --reference {r}" for r in references)
           + f" --seed-base {args.seed_base} --seeds {args.seeds} --loads {','.join(loads)} --points {args.points}"
           + f" --workers {args.workers}" + (f" --cache {args.cache}" if args.cache else "") + f" --out {args.out}")
    fig = _plot(curves, refs, loads, seeds)
    with staged_outputs(args.out) as stage:
        if fig is not None:
            fig.savefig(stage / "curves.png", dpi=110)
        curves.to_csv(stage / "curves.csv", index=False)
        refs.to_csv(stage / "references.csv", index=False)
        df.to_csv(stage / "evaluation.csv", index=False)
        (stage / "curves.md").write_text(
            f"# Learning curves on the reference line\n\n`{cmd}`\n\n{LINE_ID}, class B, windows of seeds "
            f"{seeds[0]}–{seeds[-1]} per load; paired with passive; the mean over a group's runs.\n\n"
            f"{_summary(curves, refs)}\n\n## Runs\n\n{runs_md}\n")
    if fig is None and (Path(args.out) / "curves.png").is_file():
        (Path(args.out) / "curves.png").unlink()  # an earlier run's figure is not this run's
    print(f"wrote {args.out}: {len(curves)} curve points, {len(refs)} reference rows")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
