"""The law's roll handling near curves, scanned: its relative roll damping (``curve_relative_roll_Nspm``)
or its roll skyhook's scale (``curve_roll_skyhook_scale``), each value on the law and on the
composites' law halves, against passive on the R100 route and the reference line.

    python experiments/curve_roll_scan.py --values 0,24000,36000,60000,100000 \
        --controllers modal_skyhook@offset,ppo:default --seed-base 4100000 --seeds 3 \
        --out docs/control_operating_range/curve_roll_scan           # 132 episodes, 4.5 min on 2 cores
    python experiments/curve_roll_scan.py --key curve_roll_skyhook_scale --values 1,0.5,0.25,0 \
        --controllers modal_skyhook@offset --seed-base 4100000 --seeds 3 --line-seeds 12 \
        --out docs/control_operating_range/roll_skyhook_scan         # the law's roll skyhook near curves

Why: the R100 route's D2 maximum is the curving load transfer plus what the beam adds on top
(``curve_d2.py``); the law raised it. Damping the body's roll relative to its bogie near curves
(``classical.CURVE_ROLL_GAIN``) lowers it; so may a weaker roll skyhook there
(``classical.CURVE_ROLL_SKYHOOK_SCALE``: what it pushes against the bogie, the stabilizing tyres
carry). Each value replaces the key (``--key``) in the law's gains (for ``modal_skyhook@offset``: the
gains file's; for a policy: the gains pinned in its ``env_kwargs.json``, on a copy of its folder in a
temporary directory). A relative roll of 0, or a scale of 1, is the controller without it. Every
controller and value rides the same beams as passive (paired seeds); the line's window is drawn
from the seed, so ``--line-seeds`` (default ``--seeds``) more seeds there cover more of the line.
Writes ``curve_roll_scan.csv`` (one row per episode: car-mean Sperling indices and the D2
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

from monorail_env.agents.classical import CURVE_ROLL_GAIN, CURVE_ROLL_SKYHOOK_SCALE, load_gains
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
#: The gains keys the scan can vary (vertical group), each with its default values and allowed range.
SCANNED = {CURVE_ROLL_GAIN: ("0,24000,36000,60000,100000", 0.0, math.inf, "N s/m"),
           CURVE_ROLL_SKYHOOK_SCALE: ("1,0.5,0.25,0", 0.0, 1.0, "")}


def _policy_copy(controller: str, value: float, workdir: Path, key: str = CURVE_ROLL_GAIN) -> str:
    """``controller`` (``ppo:<folder>`` or ``sac:<folder>``) with ``value`` pinned in a copy of its
    folder under ``workdir``: the name to run."""
    algo, _, name = controller.partition(":")
    source = policy_folder(algo, name)
    record = json.loads((source / "env_kwargs.json").read_text())
    residual = (record.get("per_car") or {}).get("residual") or {}
    gains = residual.get("gains")
    if residual.get("law") != LAW or not gains:
        raise ValueError(f"--controllers: {controller!r} has no pinned {LAW} gains to change (per_car.residual)")
    copy_dir = workdir / f"{algo}_{name.replace('/', '_')}_{key}_{value:g}"
    shutil.copytree(source, copy_dir)
    gains["vertical"][key] = value
    (copy_dir / "env_kwargs.json").write_text(json.dumps(record, indent=2))
    return f"{algo}:{copy_dir}"


def _episode(job: tuple[str, str, str, float, Scenario, int]) -> dict:
    """One episode: the job's controller (its run name, its label), key, value, scenario and seed."""
    name, label, key, value, scenario, seed = job
    gains = None
    if name.startswith(LAW):
        gains = copy.deepcopy(load_gains()[LAW])
        gains["vertical"][key] = value
    with warnings.catch_warnings():  # the R100 route lies outside a line policy's conditions: known
        warnings.simplefilter("ignore", OutOfTrainingConditionsWarning)
        duration_s = own_duration_s(scenario.env_id, scenario.speed_kmh)
        rows = run_episode(name, scenario, seed, duration_s, gains=gains)["rows"]
    cars = pd.DataFrame(rows)
    return {"controller": label, "key": key, "value": value, "env_id": scenario.env_id, "load_case": scenario.load_case,
            "seed": seed, "lateral": cars["sperling_lateral"].mean(), "vertical": cars["sperling_vertical"].mean(),
            "d2": cars["d2_max"].max()}


def jobs_of(controllers: list[str], values: list[float], seeds: list[int], workdir: Path,
            key: str = CURVE_ROLL_GAIN, line_seeds: list[int] | None = None) -> list[tuple]:
    """Every episode's job: passive once per scenario and seed, each controller at each value (a
    policy's copies made in ``workdir`` now, so that a policy without a pinned law is refused before
    any episode runs); the line's scenarios on ``line_seeds`` (default ``seeds``)."""
    def seeds_of(sc: Scenario) -> list[int]:
        return seeds if line_seeds is None or sc.env_id != "MonorailLine-v1" else line_seeds

    jobs: list[tuple] = [("passive", "passive", key, math.nan, sc, seed) for sc in SCENARIOS for seed in seeds_of(sc)]
    for controller in controllers:
        for value in values:
            name = controller if controller.startswith(LAW) else _policy_copy(controller, value, workdir, key)
            jobs += [(name, controller, key, value, sc, seed) for sc in SCENARIOS for seed in seeds_of(sc)]
    return jobs


def run(jobs: list[tuple], workers: int, progress: bool = True) -> pd.DataFrame:
    """The episodes of ``jobs`` on ``workers`` processes."""
    with ProcessPoolExecutor(max_workers=workers) as pool:
        rows = list(tqdm(pool.map(_episode, jobs), total=len(jobs), desc="episodes", disable=not progress))
    return pd.DataFrame(rows)


def table(df: pd.DataFrame) -> pd.DataFrame:
    """Per scenario, controller and value: ``paired_change`` against passive on the same seeds."""
    value = " @ " + df["value"].map("{:g}".format)
    labelled = df.assign(controller=df["controller"].where(df["controller"] == "passive", df["controller"] + value))
    return paired_with_passive(labelled.drop(columns=["key", "value"]), KEYS, sort=False)


def report(out: pd.DataFrame, command: str, key: str = CURVE_ROLL_GAIN) -> str:
    cols = [*KEYS, "controller", "d_lateral_pct", "d_vertical_pct", "d_d2_max", "worse_than_passive"]
    title, neutral = (("Relative roll damping near curves", "N s/m; 0: without the term") if key == CURVE_ROLL_GAIN
                      else ("The roll skyhook's scale near curves", "1: the law's c_roll unchanged"))
    return "\n".join([
        f"# {title}: the scan", "", f"`{command}`", "",
        f"Each row: the controller with `{key}` ({neutral}) at the value after `@`, against passive on the same "
        "seeds: the change of the seed-mean car-mean Sperling indices (%) "
        "and the mean paired change of the episode's D2 maximum over cars; worse than passive as the issue's "
        "floor counts it (an index more than 0.5 % above passive's, or the D2 change above +0.01).", "",
        out[cols].to_markdown(index=False, floatfmt=".3f"), ""])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--key", default=CURVE_ROLL_GAIN, choices=list(SCANNED), help="the vertical gain to scan")
    parser.add_argument("--values", default=None, help="comma-separated; default: the key's "
                        + "; ".join(f"{k}: {v[0]}" for k, v in SCANNED.items()))
    parser.add_argument("--controllers", default="modal_skyhook@offset,ppo:default",
                        help=f"{LAW}@offset and policies whose law half is {LAW} (ppo:<folder>, sac:<folder>)")
    parser.add_argument("--seed-base", type=int, default=4100000)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--line-seeds", type=int, default=None, help="seeds on the line (default --seeds)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", required=True)
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    default, lo, hi, unit = SCANNED[args.key]
    text = default if args.values is None else args.values
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        parser.error(f"--values = {text!r}: comma-separated numbers")
    allowed = f"a finite number >= {lo:g}" if hi == math.inf else f"a number from {lo:g} to {hi:g}"
    if not values or any(not (math.isfinite(v) and lo <= v <= hi) for v in values) or len(set(values)) < len(values):
        units = f" ({unit})" if unit else ""
        parser.error(f"--values = {text!r}: every value of {args.key} must be {allowed}{units}, each once")
    line_seeds = args.seeds if args.line_seeds is None else args.line_seeds
    if args.seeds < 1 or args.workers < 1 or line_seeds < 1:
        parser.error(f"--seeds = {args.seeds}, --line-seeds = {args.line_seeds}, --workers = {args.workers}: each "
                     "must be at least 1")
    controllers = [c for c in args.controllers.split(",") if c]
    for c in controllers:
        if c != f"{LAW}@offset" and not c.startswith(("ppo:", "sac:")):
            parser.error(f"--controllers: {c!r} is neither {LAW}@offset nor ppo:<folder> / sac:<folder>")
    seeds = list(range(args.seed_base, args.seed_base + args.seeds))
    with tempfile.TemporaryDirectory(prefix="curve_roll_scan.") as workdir:
        try:
            jobs = jobs_of(controllers, values, seeds, Path(workdir), args.key,
                           list(range(args.seed_base, args.seed_base + line_seeds)))
        except (ValueError, OSError) as err:  # a policy without a pinned law, or no such folder
            parser.error(str(err))
        df = run(jobs, args.workers, not args.no_progress)
    command = "python experiments/curve_roll_scan.py " + " ".join(sys.argv[1:] if argv is None else argv)
    out = table(df)
    with staged_outputs(args.out) as stage:
        df.to_csv(stage / "curve_roll_scan.csv", index=False)
        (stage / "curve_roll_scan.md").write_text(report(out, command, args.key))
    print((Path(args.out) / "curve_roll_scan.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
