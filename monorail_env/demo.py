"""``monorail demo``: the passive four-car train at 80 km/h on a class-A beam, one table per car.

Writes the recorded run (Parquet if pyarrow is installed, else CSV), the metrics summary (CSV and
Markdown) into ``--out`` and prints the per-car table: Sperling index (vertical, lateral, at the
floor above each bogie), ISO 2631 weighted r.m.s., maximum running/guide/stabilizing tyre forces,
and the D1/D2 maxima.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import pandas as pd

from .config import ConfigError, load_scenario
from .metrics import summarize_run
from .metrics.sperling import SPERLING_WINDOW_DEFAULT_S
from .names import parse_tyre_force_column
from .physics.simulator import TrainSimulator


def _write_atomic(path: Path, writer) -> None:
    """Write via a temporary file in the same folder, then move it into place (never half a file)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        writer(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _is_radial_force(column: str, car: int, kind: str) -> bool:
    """Whether a recorded column is the radial force of one of ``car``'s tyres of ``kind``."""
    parsed = parse_tyre_force_column(column)
    return (parsed is not None and parsed.component == "radial" and parsed.tyre.car == car
            and parsed.tyre.kind == kind)


def per_car_table(run: pd.DataFrame, summary: pd.DataFrame, n_cars: int) -> pd.DataFrame:
    """One row per car with the headline numbers an engineer looks at first."""
    names = ["head", *["middle"] * (n_cars - 2), "tail"] if n_cars > 1 else ["single"]
    rows = []
    for c in range(n_cars):
        s = summary[summary["car"] == c]

        def pick(index: str, direction: str = "", position: str | None = None, how: str = "max",
                 s: pd.DataFrame = s) -> float:
            q = s[(s["index"] == index) & ((s["direction"] == direction) if direction else True)]
            if position is not None:
                q = q[q["position"] == position]
            return float(q["value"].max() if how == "max" else q["value"].mean())

        forces = {}
        for kind in ("running", "guide", "stabilizing"):
            cols = [k for k in run.columns if _is_radial_force(k, c, kind)]
            forces[kind] = float(run[cols].to_numpy().max()) / 1e3
        rows.append({
            "car": f"{c} ({names[c]})",
            "W_vert_max_point": pick("sperling", "vertical", how="max"),
            "W_lat_max_point": pick("sperling", "lateral", how="max"),
            "iso2631_vert_rms_mps2": pick("iso2631_rms", "vertical", "centre"),
            "iso2631_lat_rms_mps2": pick("iso2631_rms", "lateral", "centre"),
            "running_max_kN": forces["running"],
            "guide_max_kN": forces["guide"],
            "stabilizing_max_kN": forces["stabilizing"],
            "D1_max": pick("d1_max", position="car"),
            "D2_max": pick("d2_max", position="car"),
        })
    return pd.DataFrame(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="monorail demo", description=__doc__.splitlines()[0].replace("``", ""))
    parser.add_argument("--cars", type=int, default=4, help="number of cars (1 = single car)")
    parser.add_argument("--speed-kmh", type=float, default=80.0)
    parser.add_argument("--track-class", default="A", help="ISO 8608 class A-E")
    parser.add_argument("--duration-s", type=float, default=20.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="runs/demo", help="folder for the run and the summary")
    args = parser.parse_args(argv)
    if not args.duration_s >= SPERLING_WINDOW_DEFAULT_S:  # also refuses NaN
        parser.error(f"--duration-s {args.duration_s:g}: must be at least {SPERLING_WINDOW_DEFAULT_S:g} s, the "
                     "Sperling window the per-car table is computed over")
    try:
        scenario = load_scenario(overrides={
            "n_cars": args.cars, "speed_kmh": args.speed_kmh, "duration_s": args.duration_s,
            "seed": args.seed, "irregularity": {"track_class": args.track_class},
        })
    except ConfigError as exc:
        parser.error(str(exc))
    sim = TrainSimulator(scenario)
    print(f"{scenario.n_cars}-car train, {sim.dof} DOF, {scenario.speed_kmh:g} km/h, ISO 8608 class "
          f"{args.track_class}, {scenario.duration_s:g} s, seed {scenario.seed}")
    run = sim.run(progress=True)
    summary = summarize_run(run)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    try:
        import pyarrow  # noqa: F401

        run_path = out / "run.parquet"
        _write_atomic(run_path, lambda p: run.to_parquet(p, index=False))
    except ImportError:
        run_path = out / "run.csv"
        _write_atomic(run_path, lambda p: run.to_csv(p, index=False))
    _write_atomic(out / "summary.csv", lambda p: summary.to_csv(p, index=False))
    table = per_car_table(run, summary, scenario.n_cars)
    _write_atomic(out / "cars.md", lambda p: Path(p).write_text(table.to_markdown(index=False, floatfmt=".3f")
                                                                 if _has_tabulate() else table.to_string()))
    with pd.option_context("display.width", 200, "display.max_columns", 20, "display.precision", 3):
        print(table.to_string(index=False))
    print(f"wrote {run_path}, {out / 'summary.csv'}, {out / 'cars.md'}")
    return 0


def _has_tabulate() -> bool:
    try:
        import tabulate  # noqa: F401
    except ImportError:
        return False
    return True
