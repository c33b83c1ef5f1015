"""Controllers through the EN 14067-6 "Chinese hat" gust at the line speed: ride and overturning margin.

    python experiments/gust_evaluation.py --out docs/wind/gust_evaluation

The four-car train at 80 km/h (the line speed) on a class B beam, AW0 and AW3, meets a Chinese-hat
gust blowing across the track towards its right (``aero.wind``: peak ``--peak-fraction`` of the
passive train's characteristic-wind limit at 80 km/h, 18.28 m/s in docs/wind/wind_curve.md, over the
mean wind peak / 1.492 of EN 1991-1-4), its peak at the head car 3 s into the episode. Each
controller rides the same beams and the same gust as passive (paired seeds). The table: the car-mean
Sperling indices and the episode's D2 maximum (over cars, bogies and time) with their change against
passive. No controller shipped here was trained with wind: the gust tests whether they keep the
overturning margin they were never taught. Writes ``gust_evaluation.csv`` (per car and seed),
``gust_evaluation.md`` and ``gust_evaluation.png``, staged and moved in whole.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pandas as pd
from tqdm.auto import tqdm

from monorail_env.agents.evaluate import Scenario, run_episode
from monorail_env.plotting import pyplot
from monorail_env.resume import staged_outputs

#: The passive train's limit gust peak at 80 km/h on the straight (docs/wind/wind_curve.md, ``monorail wind-curve``).
LIMIT_GUST_80_KMH_MPS = 18.28
#: EN 1991-1-4's peak factor at I_v = 0.175: the mean wind under a gust peak is peak / 1.492 (as the wind curve).
PEAK_FACTOR = 1.492
CONTROLLERS = "passive,modal_skyhook,ppo:default,sac:default"


def gust(peak_mps: float, peak_time_s: float) -> dict:
    return {"mean_speed_mps": peak_mps / PEAK_FACTOR, "toward_deg": -90.0,
            "gust": {"enabled": True, "peak_speed_mps": peak_mps, "peak_time_s": peak_time_s}}


def _job(args: tuple[str, str, int, float, dict]) -> list[dict]:
    controller, load, seed, duration_s, wind = args
    rows = run_episode(controller, Scenario("MonorailTrain-v1", 80.0, "B", load), seed, duration_s,
                       env_kwargs={"wind": wind})["rows"]
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controllers", default=CONTROLLERS)
    parser.add_argument("--loads", default="AW0,AW3")
    parser.add_argument("--seed-base", type=int, default=7300000, help="beams never used by another study")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--peak-fraction", type=float, default=0.8,
                        help="the gust peak as a fraction of the passive limit at 80 km/h (18.28 m/s)")
    parser.add_argument("--peak-time-s", type=float, default=3.0)
    parser.add_argument("--duration-s", type=float, default=8.0, help="the episode: the gust and the ring-down")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default="docs/wind/gust_evaluation")
    args = parser.parse_args(argv)
    if not 0.0 < args.peak_fraction <= 1.5:
        parser.error(f"--peak-fraction = {args.peak_fraction}: must be in (0, 1.5]")
    controllers = [c for c in args.controllers.split(",") if c]
    loads = [x for x in args.loads.split(",") if x]
    peak = args.peak_fraction * LIMIT_GUST_80_KMH_MPS
    wind = gust(peak, args.peak_time_s)
    jobs = [(c, load, args.seed_base + k, args.duration_s, wind)
            for c, load, k in itertools.product(controllers, loads, range(args.seeds))]
    t0 = time.perf_counter()
    rows: list[dict] = []
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        for out in tqdm(pool.map(_job, jobs), total=len(jobs), desc="gust episodes"):
            rows += out
    wall = time.perf_counter() - t0
    df = pd.DataFrame(rows)
    per_seed = df.groupby(["controller", "load_case", "seed"]).agg(
        sperling_lateral=("sperling_lateral", "mean"), sperling_vertical=("sperling_vertical", "mean"),
        d2_max=("d2_max", "max")).reset_index()
    passive = per_seed[per_seed.controller == "passive"].set_index(["load_case", "seed"])
    paired = per_seed.join(passive, on=["load_case", "seed"], rsuffix="_passive")
    paired["d_lateral_pct"] = 100 * (paired.sperling_lateral / paired.sperling_lateral_passive - 1)
    paired["d_vertical_pct"] = 100 * (paired.sperling_vertical / paired.sperling_vertical_passive - 1)
    paired["d_d2_max"] = paired.d2_max - paired.d2_max_passive
    table = paired.groupby(["load_case", "controller"], sort=False).agg(
        seeds=("seed", "count"), sperling_lateral=("sperling_lateral", "mean"), d_lateral_pct=("d_lateral_pct", "mean"),
        sperling_vertical=("sperling_vertical", "mean"), d_vertical_pct=("d_vertical_pct", "mean"),
        d2_max=("d2_max", "mean"), d2_max_worst=("d2_max", "max"), d_d2_max=("d_d2_max", "mean")).reset_index()
    cmd = "python experiments/gust_evaluation.py " + " ".join(sys.argv[1:] if argv is None else argv)
    head = (f"# Controllers through the Chinese-hat gust at 80 km/h\n\nCommand: `{cmd.strip()}`  \n"
            f"Gust: peak {peak:.2f} m/s ({args.peak_fraction:g} of the passive limit {LIMIT_GUST_80_KMH_MPS} m/s), "
            f"mean wind {peak / PEAK_FACTOR:.2f} m/s, across the track towards the train's right, peak at the head car "
            f"{args.peak_time_s:g} s in; class B beam; seeds {args.seed_base}-{args.seed_base + args.seeds - 1}; "
            f"{args.duration_s:g} s episodes.  \nWall time: {wall:.0f} s on {args.workers} workers.\n\n"
            "D2 max: the episode's maximum over cars, bogies and time (mean over seeds; worst seed beside it); "
            "Δ against passive on the same beams and gust.\n\n")
    plt = pyplot()
    with staged_outputs(Path(args.out)) as stage:
        df.to_csv(stage / "gust_evaluation.csv", index=False)
        (stage / "gust_evaluation.md").write_text(head + table.to_markdown(index=False, floatfmt=".3f") + "\n")
        if plt is not None:
            fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
            for ax, load in zip(axes, loads, strict=False):
                sub = table[table.load_case == load]
                ax.bar(sub.controller, sub.d2_max, color=["C7", "C0", "C1", "C2", "C3", "C4"][:len(sub)])
                ax.axhline(0.8, color="r", ls="--", lw=1, label="D2 limit 0.8")
                ax.set_title(f"{load}: episode D2 max through the gust")
                ax.tick_params(axis="x", rotation=20)
                ax.legend(fontsize=8)
            fig.tight_layout()
            fig.savefig(stage / "gust_evaluation.png", dpi=110)
            plt.close(fig)
    print((Path(args.out) / "gust_evaluation.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
