"""The law's relative roll damping near curves (``curve_relative_roll_Nspm``), scanned: each value on
the law and on the composites' law halves, against passive on the R100 route and the reference line.

    python experiments/curve_roll_scan.py --values 0,24000,36000,60000,100000 \
        --controllers modal_skyhook@offset,ppo:default --seed-base 4100000 --seeds 3 \
        --out docs/control_operating_range/curve_roll_scan           # 132 episodes, 4.5 min on 2 cores

Why: the R100 route's D2 maximum is the curving load transfer plus what the beam adds on top
(``curve_d2.py``); the law raised it. Damping the body's roll relative to its bogie near curves
(``classical.CURVE_ROLL_GAIN``) lowers it. Each value replaces the key in the law's gains (for
``modal_skyhook@offset``: the gains file's; for a policy: the gains pinned in its
``env_kwargs.json``, on a copy of its folder in a temporary directory). A value of 0 is the
controller without the term. Every controller and value rides the same beams as passive (paired
seeds). Writes ``curve_roll_scan.csv`` (one row per episode: car-mean Sperling indices and the D2
maximum over cars) and ``curve_roll_scan.md`` (per scenario, controller and value, the changes
against passive as ``agents/floors.paired_change`` computes them, the issue's floor verdict among
them), staged and moved in whole.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import shutil
import sys
import tempfile
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pandas as pd
from tqdm.auto import tqdm

from monorail_env.agents.classical import CURVE_ROLL_GAIN, load_gains
from monorail_env.agents.evaluate import Scenario, own_duration_s, run_episode
from monorail_env.agents.floors import paired_with_passive
from monorail_env.agents.train import OutOfTrainingConditionsWarning, policy_folder
from monorail_env.resume import staged_outputs

LAW = "modal_skyhook"
#: The scenarios of the operating-range grid that have curves: the R100 route at its own speed and
#: class, and the reference line (its speed profile; class B), each at AW0 and AW3.
SCENARIOS = tuple(Scenario(env_id, speed, track_class, load)
                  for env_id, speed, track_class in (("MonorailCurve-v0", 36.0, "A"), ("MonorailLine-v1", 0.0, "B"))
                  for load in ("AW0", "AW3"))
KEYS = ["env_id", "load_case"]


def _policy_copy(controller: str, value: float, workdir: Path) -> str:
    """``controller`` (``ppo:<folder>`` or ``sac:<folder>``) with ``value`` pinned in a copy of its
    folder under ``workdir``: the name to run."""
    algo, _, name = controller.partition(":")
    source = policy_folder(algo, name)
    record = json.loads((source / "env_kwargs.json").read_text())
    residual = (record.get("per_car") or {}).get("residual") or {}
    gains = residual.get("gains")
    if residual.get("law") != LAW or not gains:
        raise ValueError(f"--controllers: {controller!r} has no pinned {LAW} gains to change (per_car.residual)")
    copy_dir = workdir / f"{algo}_{name.replace('/', '_')}_{value:g}"
    shutil.copytree(source, copy_dir)
    gains["vertical"][CURVE_ROLL_GAIN] = value
    (copy_dir / "env_kwargs.json").write_text(json.dumps(record, indent=2))
    return f"{algo}:{copy_dir}"


def _episode(job: tuple[str, str, float, Scenario, int]) -> dict:
    """One episode: the job's controller (its run name, its label), value, scenario and seed."""
    name, label, value, scenario, seed = job
    gains = None
    if name.startswith(LAW):
        gains = copy.deepcopy(load_gains()[LAW])
        gains["vertical"][CURVE_ROLL_GAIN] = value
    with warnings.catch_warnings():  # the R100 route lies outside a line policy's conditions: known
        warnings.simplefilter("ignore", OutOfTrainingConditionsWarning)
        duration_s = own_duration_s(scenario.env_id, scenario.speed_kmh)
        rows = run_episode(name, scenario, seed, duration_s, gains=gains)["rows"]
    cars = pd.DataFrame(rows)
    return {"controller": label, "value_Nspm": value, "env_id": scenario.env_id, "load_case": scenario.load_case,
            "seed": seed, "lateral": cars["sperling_lateral"].mean(), "vertical": cars["sperling_vertical"].mean(),
            "d2": cars["d2_max"].max()}


def jobs_of(controllers: list[str], values: list[float], seeds: list[int], workdir: Path) -> list[tuple]:
    """Every episode's job: passive once per scenario and seed, each controller at each value (a
    policy's copies made in ``workdir`` now, so that a policy without a pinned law is refused before
    any episode runs)."""
    jobs: list[tuple] = [("passive", "passive", 0.0, sc, seed) for sc in SCENARIOS for seed in seeds]
    for controller in controllers:
        for value in values:
            name = controller if controller.startswith(LAW) else _policy_copy(controller, value, workdir)
            jobs += [(name, controller, value, sc, seed) for sc in SCENARIOS for seed in seeds]
    return jobs


def run(jobs: list[tuple], workers: int, progress: bool = True) -> pd.DataFrame:
    """The episodes of ``jobs`` on ``workers`` processes."""
    with ProcessPoolExecutor(max_workers=workers) as pool:
        rows = list(tqdm(pool.map(_episode, jobs), total=len(jobs), desc="episodes", disable=not progress))
    return pd.DataFrame(rows)


def table(df: pd.DataFrame) -> pd.DataFrame:
    """Per scenario, controller and value: ``paired_change`` against passive on the same seeds."""
    value = " @ " + df["value_Nspm"].map("{:g}".format)
    labelled = df.assign(controller=df["controller"].where(df["controller"] == "passive", df["controller"] + value))
    return paired_with_passive(labelled.drop(columns="value_Nspm"), KEYS, sort=False)


def report(out: pd.DataFrame, command: str) -> str:
    cols = [*KEYS, "controller", "d_lateral_pct", "d_vertical_pct", "d_d2_max", "worse_than_passive"]
    return "\n".join([
        "# Relative roll damping near curves: the scan", "", f"`{command}`", "",
        f"Each row: the controller with `{CURVE_ROLL_GAIN}` (N s/m) at the value after `@` (0: without the "
        "term), against passive on the same seeds: the change of the seed-mean car-mean Sperling indices (%) "
        "and the mean paired change of the episode's D2 maximum over cars; worse than passive as the issue's "
        "floor counts it (an index more than 0.5 % above passive's, or the D2 change above +0.01).", "",
        out[cols].to_markdown(index=False, floatfmt=".3f"), ""])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--values", default="0,24000,36000,60000,100000", help="N s/m, comma-separated (>= 0)")
    parser.add_argument("--controllers", default="modal_skyhook@offset,ppo:default",
                        help=f"{LAW}@offset and policies whose law half is {LAW} (ppo:<folder>, sac:<folder>)")
    parser.add_argument("--seed-base", type=int, default=4100000)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", required=True)
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    try:
        values = [float(v) for v in args.values.split(",")]
    except ValueError:
        parser.error(f"--values = {args.values!r}: comma-separated numbers (N s/m)")
    if not values or any(not (math.isfinite(v) and v >= 0.0) for v in values) or len(set(values)) < len(values):
        parser.error(f"--values = {args.values!r}: every value must be a finite number >= 0 (N s/m), each once")
    if args.seeds < 1 or args.workers < 1:
        parser.error(f"--seeds = {args.seeds}, --workers = {args.workers}: each must be at least 1")
    controllers = [c for c in args.controllers.split(",") if c]
    for c in controllers:
        if c != f"{LAW}@offset" and not c.startswith(("ppo:", "sac:")):
            parser.error(f"--controllers: {c!r} is neither {LAW}@offset nor ppo:<folder> / sac:<folder>")
    seeds = list(range(args.seed_base, args.seed_base + args.seeds))
    with tempfile.TemporaryDirectory(prefix="curve_roll_scan.") as workdir:
        try:
            jobs = jobs_of(controllers, values, seeds, Path(workdir))
        except (ValueError, OSError) as err:  # a policy without a pinned law, or no such folder
            parser.error(str(err))
        df = run(jobs, args.workers, not args.no_progress)
    command = "python experiments/curve_roll_scan.py " + " ".join(sys.argv[1:] if argv is None else argv)
    out = table(df)
    with staged_outputs(args.out) as stage:
        df.to_csv(stage / "curve_roll_scan.csv", index=False)
        (stage / "curve_roll_scan.md").write_text(report(out, command))
    print((Path(args.out) / "curve_roll_scan.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
