"""Issue 27's floor table from `monorail evaluate` CSVs: every controller against passive, per scenario.

    D=docs/control_operating_range/heldout_learned
    python experiments/operating_range_floors.py $D/evaluation.csv $D/evaluation_sac.csv --out $D

Per scenario (id, speed, class, load) and controller, paired with passive on the same seeds: the
change of the car-mean Sperling index (mean over seeds), laterally and vertically, and the mean over
seeds of the paired difference of the episode D2 maximum (over cars, bogies and time). "Worse than
passive" is issue 27's floor: either index more than 0.5 % above passive's, or that D2 difference
above +0.01. Several CSVs are joined (their passive rows must agree where they overlap; CSVs of other
seeds pool, ``--controllers`` keeping only the controllers they share). Writes
``floors.csv`` (one row per scenario and controller) and ``floors.md`` (the count per controller and
the scenarios that fail), staged and moved in whole.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from monorail_env.agents.floors import EVALUATION_KEYS as KEYS
from monorail_env.agents.floors import MAX_D2_RISE, MAX_INDEX_RISE_PCT
from monorail_env.agents.floors import evaluation_floors as floors
from monorail_env.resume import staged_outputs


def apply_renames(paths: list[Path], frames: list[pd.DataFrame], renames: dict[str, str],
                  file_renames: dict[Path, dict[str, str]]) -> None:
    """``load``'s renames, in place: ``renames`` in every CSV, ``file_renames[path]`` in that one only;
    a ValueError for a name no CSV (or not that CSV) has, or two controllers of one CSV named alike."""
    resolved = {Path(p).resolve(): p for p in paths}
    for path in list(file_renames):
        if Path(path).resolve() not in resolved:
            raise ValueError(f"--rename-in {path}: not one of the CSVs given")
    file_renames = {resolved[Path(path).resolve()]: own for path, own in file_renames.items()}
    for old, new in renames.items():
        if not any((f.controller == old).any() for f in frames):
            raise ValueError(f"--rename {old}={new}: no CSV has a controller {old!r}")
    for path, frame in zip(paths, frames, strict=True):
        own = file_renames.get(path, {})
        for old, new in own.items():
            if not (frame.controller == old).any():
                raise ValueError(f"--rename-in {path} {old}={new}: that CSV has no controller {old!r}")
            if old in renames:
                raise ValueError(f"--rename-in {path} {old}={new}: {old!r} is renamed by --rename too")
        mapping = {**renames, **own}
        names = sorted(set(frame.controller))
        for target in {mapping.get(c, c) for c in names}:
            sources = [c for c in names if mapping.get(c, c) == target]
            if len(sources) > 1:
                raise ValueError(f"--rename: {path} would name {sources} alike ({target!r})")
        frame["controller"] = frame["controller"].map(lambda c, m=mapping: m.get(c, c))  # at once: no chains


def load(paths: list[Path], controllers: list[str] | None = None,
         renames: dict[str, str] | None = None,
         file_renames: dict[Path, dict[str, str]] | None = None) -> pd.DataFrame:
    """The CSVs joined: CSVs of other seeds pool, those of the same seeds add controllers. A controller
    in several CSVs must ride alike where they share a scenario and seed (passive included: the same
    beams; any other: the same policy under one name). With ``controllers``, only theirs (and
    passive's) rows, each required in every CSV, e.g. to pool held-out sets that ran the same
    controllers beside different others. ``renames`` (old name: new name) first, in each CSV: one
    controller under the names of different runs (a folder path, then ``ppo:default``), all at
    once; refused where it would give two controllers of one CSV the same name. ``file_renames``
    (a CSV's path: its own renames) apply in that CSV only, beside ``renames``: ``ppo:default`` named
    different folders in runs of different versions."""
    frames = [pd.read_csv(p) for p in paths]
    apply_renames(paths, frames, renames or {}, file_renames or {})
    if controllers is not None:
        for path, frame in zip(paths, frames, strict=True):
            missing = [c for c in controllers if not (frame.controller == c).any()]
            if missing:
                raise ValueError(f"--controllers: {missing} not in {path}, which has {sorted(set(frame.controller))}")
        frames = [f[f.controller.isin(["passive", *controllers])] for f in frames]
    if not any((f.controller == "passive").any() for f in frames):
        raise ValueError("no passive rows: evaluate with --controllers passive,...")
    rows = pd.concat(frames, ignore_index=True)
    check = rows.groupby(["controller", *KEYS, "seed", "car"], dropna=False)["sperling_lateral"].agg(np.ptp)
    differ = sorted(set(check[check > 1e-12].index.get_level_values("controller")))
    if "passive" in differ:
        raise ValueError("the CSVs' passive rows differ on the same scenario and seed: not the same beams")
    if differ:
        raise ValueError(f"controller(s) {differ} ride differently in two CSVs on the same scenario and seed: "
                         "not the same policy under one name (evaluate again, or leave one CSV out)")
    return rows.drop_duplicates(subset=["controller", *KEYS, "seed", "car"], ignore_index=True)


def markdown(out: pd.DataFrame, command: str) -> str:
    count = out.groupby("controller", sort=False).agg(
        worse=("worse_than_passive", "sum"), scenarios=("worse_than_passive", "size"),
        mean_d_lateral_pct=("d_lateral_pct", "mean"), worst_d_lateral_pct=("d_lateral_pct", "max"),
        mean_d_vertical_pct=("d_vertical_pct", "mean"), worst_d_vertical_pct=("d_vertical_pct", "max"),
        largest_d_d2_max=("d_d2_max", "max")).reset_index()
    cols = [*KEYS, "controller", "d_lateral_pct", "d_vertical_pct", "d_d2_max"]
    speed = out["speed_kmh"].map(lambda v: "profile" if v < 0 else f"{v:g}")
    wide = out.assign(speed_kmh=speed)
    return (f"# Worse than passive? (issue 27's floor)\n\nCommand: `{command}`\n\n"
            f"Worse: lateral or vertical Sperling more than {MAX_INDEX_RISE_PCT} % above passive's, or the mean "
            f"paired episode-D2-maximum difference above +{MAX_D2_RISE}.\n\n"
            + count.to_markdown(index=False, floatfmt=".3f") + "\n\n## Every scenario\n\n"
            + wide[cols + ["worse_than_passive"]].to_markdown(index=False, floatfmt=".3f") + "\n")


def main(argv: list[str] | None = None) -> int:
    import sys

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("csv", nargs="+", type=Path, help="evaluation.csv files of monorail evaluate")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--controllers", default=None,
                        help="comma-separated: only these (and passive), each required in every CSV")
    parser.add_argument("--rename", action="append", default=[], metavar="OLD=NEW",
                        help="read controller OLD as NEW in every CSV, before --controllers (repeatable)")
    parser.add_argument("--rename-in", action="append", default=[], nargs=2, metavar=("CSV", "OLD=NEW"),
                        help="read controller OLD as NEW in that CSV only (repeatable)")
    args = parser.parse_args(argv)

    def pair(item: str, flag: str) -> tuple[str, str]:
        old, sep, new = item.partition("=")
        if not (sep and old and new):
            parser.error(f"{flag} {item!r}: expected OLD=NEW (two controller names)")
        return old, new

    renames: dict[str, str] = {}
    for item in args.rename:
        old, new = pair(item, "--rename")
        if old in renames:
            parser.error(f"--rename {item!r}: {old!r} is renamed twice")
        renames[old] = new
    file_renames: dict[Path, dict[str, str]] = {}
    for path, item in args.rename_in:
        old, new = pair(item, f"--rename-in {path}")
        own = file_renames.setdefault(Path(path), {})
        if old in own:
            parser.error(f"--rename-in {path} {item!r}: {old!r} is renamed twice there")
        own[old] = new
    try:
        rows = load(args.csv, None if args.controllers is None else args.controllers.split(","), renames,
                    file_renames)
    except ValueError as err:
        parser.error(str(err))
    out = floors(rows)
    command = "python experiments/operating_range_floors.py " + " ".join(sys.argv[1:] if argv is None else argv)
    with staged_outputs(args.out) as stage:
        out.to_csv(stage / "floors.csv", index=False)
        (stage / "floors.md").write_text(markdown(out, command))
    print((args.out / "floors.md").read_text().split("## Every scenario")[0])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
