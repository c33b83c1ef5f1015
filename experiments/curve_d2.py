"""How much of the R100 route's D2 maximum a damper controller can move: the curve's own part (a
perfectly smooth beam) against the part the beam's irregularity adds (its own class A).

    python experiments/curve_d2.py --controllers passive,modal_skyhook@offset,ppo:default \
        --seed-base 4100000 --seeds 2 --out docs/control_operating_range/curve_d2

Issue 27 asks a learned controller to lower the R100 route's per-episode D2 maximum by at least half
of what the law lowers it by. On the smooth beam (``track_class=None``) the D2 maximum is the
curving load transfer (unbalanced lateral acceleration, cant, the transitions) that the springs
carry; semi-active dampers act only on the dynamic part, which the class A beam adds. Each controller
rides the whole route (``MonorailCurve-v1`` at its own 36 km/h, ``own_duration_s``) at AW0 and AW3 on
the smooth beam (one episode: nothing is random) and on class A (``--seeds`` seeds from
``--seed-base``, the same beams for every controller). Writes ``curve_d2.csv`` (one row per car and
episode) and ``curve_d2.md`` (per load: each controller's D2 maximum over cars, the mean over seeds,
and its change against passive's), staged and moved in whole.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import pandas as pd
from tqdm import tqdm

from monorail_env.agents.evaluate import Scenario, own_duration_s, run_env_id, run_episode
from monorail_env.agents.train import OutOfTrainingConditionsWarning
from monorail_env.resume import staged_outputs

ENV_ID = "MonorailCurve-v1"
#: The route's own speed (km/h) and class: the operating-range grid's R100 scenario (which runs passive and
#: the laws on MonorailCurve-v0: the same vehicle and route, another observation and reward).
ROUTE_SPEED_KMH, ROUTE_CLASS = 36.0, "A"
LOADS = ("AW0", "AW3")
SMOOTH = "smooth"


def run(controllers: list[str], seed_base: int, seeds: int, progress: bool = True) -> pd.DataFrame:
    """Every controller on the smooth beam (seed ``seed_base``, unused by the beam) and on class A."""
    jobs = [(c, load, beam, seed) for load in LOADS for c in controllers
            for beam, seed_list in ((SMOOTH, [seed_base]), (ROUTE_CLASS, range(seed_base, seed_base + seeds)))
            for seed in seed_list]
    duration_s = own_duration_s(ENV_ID, ROUTE_SPEED_KMH)
    rows = []
    with warnings.catch_warnings():
        # the route (and a smooth beam) lies outside a line policy's recorded conditions on every episode here:
        # one warning per episode would say only that
        warnings.simplefilter("ignore", OutOfTrainingConditionsWarning)
        for controller, load, beam, seed in tqdm(jobs, desc="episodes", disable=not progress):
            scenario = Scenario(ENV_ID, ROUTE_SPEED_KMH, None if beam == SMOOTH else beam, load)  # type: ignore[arg-type]
            for row in run_episode(controller, scenario, seed, duration_s)["rows"]:
                rows.append(row | {"beam": beam})
    return pd.DataFrame(rows)


def summarise(df: pd.DataFrame) -> pd.DataFrame:
    """Per load, beam and controller: the episode D2 maximum over cars (mean over seeds) and its change
    against passive's on the same beams."""
    per_episode = df.groupby(["load_case", "beam", "controller", "seed"], sort=False)["d2_max"].max().reset_index()
    passive = per_episode[per_episode["controller"] == "passive"].set_index(["load_case", "beam", "seed"])["d2_max"]
    per_episode["d2_change"] = per_episode["d2_max"].to_numpy() - passive.loc[
        list(zip(per_episode["load_case"], per_episode["beam"], per_episode["seed"], strict=True))].to_numpy()
    return per_episode.groupby(["load_case", "beam", "controller"], sort=False)[["d2_max", "d2_change"]].mean() \
        .reset_index()


def report(table: pd.DataFrame, command: str) -> str:
    """The Markdown page: per load, passive's smooth-beam D2 (the curve's part), the part the beam adds,
    and each controller's change on each beam."""
    lines = ["# The R100 route's D2 maximum: the curve's part and the beam's", "", f"`{command}`", "",
             "| load | controller | D2 max, smooth beam | change vs passive | D2 max, class A | change vs passive |",
             "|---|---|---|---|---|---|"]
    for (load, controller), g in table.groupby(["load_case", "controller"], sort=False):
        smooth, rough = g[g["beam"] == SMOOTH].iloc[0], g[g["beam"] == ROUTE_CLASS].iloc[0]
        lines.append(f"| {load} | {controller} | {smooth.d2_max:.3f} | {smooth.d2_change:+.4f} | "
                     f"{rough.d2_max:.3f} | {rough.d2_change:+.4f} |")
    lines.append("")
    for load, g in table[table["controller"] == "passive"].groupby("load_case", sort=False):
        smooth = float(g[g["beam"] == SMOOTH]["d2_max"].iloc[0])
        rough = float(g[g["beam"] == ROUTE_CLASS]["d2_max"].iloc[0])
        lines.append(f"- {load}: passive's D2 maximum is {smooth:.3f} on the smooth beam and {rough:.3f} on "
                     f"class A: the beam adds {rough - smooth:+.3f}, the part a damper can act on.")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controllers", default="passive,modal_skyhook@offset,ppo:default",
                        help="comma-separated, as monorail evaluate names them (passive always joins)")
    parser.add_argument("--seed-base", type=int, default=4100000)
    parser.add_argument("--seeds", type=int, default=2, help="class A beams per load (>= 1)")
    parser.add_argument("--out", required=True)
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error(f"--seeds = {args.seeds}: must be at least 1")
    controllers = ["passive"] + [c for c in args.controllers.split(",") if c and c != "passive"]
    for controller in controllers:  # before any episode: a bad name is refused at once
        try:
            env_id, why = run_env_id(controller, Scenario(ENV_ID, ROUTE_SPEED_KMH, ROUTE_CLASS, LOADS[0]))
        except ValueError as err:
            parser.error(f"--controllers: {err}")
        if env_id is None:
            parser.error(f"--controllers: {controller!r} does not run {ENV_ID}: {why}")
    df = run(controllers, args.seed_base, args.seeds, not args.no_progress)
    table = summarise(df)
    command = "python experiments/curve_d2.py " + " ".join(sys.argv[1:] if argv is None else argv)
    with staged_outputs(args.out) as stage:
        df.to_csv(stage / "curve_d2.csv", index=False)
        (stage / "curve_d2.md").write_text(report(table, command))
    print((Path(args.out) / "curve_d2.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
