"""The modal skyhook's velocity high-pass (and other gain variants) against passive over the
operating range: straight 20/50/80 km/h x classes A-C x AW0/AW3 and the R100 curve at AW0/AW3.

Each variant is the shipped ``modal_skyhook`` gains with some keys replaced; every variant and
passive ride the same beams (paired seeds). Prints and writes, per scenario and variant, the change
of the car-mean lateral and vertical Sperling index against passive and the paired difference of
the episode D2 maximum (mean over seeds), plus the summary counts the issue's floors use.

    python experiments/law_operating_range.py --seed-base 4100000 --seeds 3 --out runs/law_range_dev
    python experiments/law_operating_range.py --variants shipped,gains_0.5.7 --seed-base 5100000 --seeds 3 \
        --out docs/control_operating_range/heldout

``--seed-base`` 4100000 is the development set (gains were chosen on it); 5100000 is the held-out
set, run once for the decision written down in docs/evaluation.md before it was run.
"""

from __future__ import annotations

import argparse
import copy
import itertools
import json
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import pandas as pd
from tqdm.auto import tqdm

from monorail_env.agents.classical import CURVE_ROLL_GAIN, load_gains
from monorail_env.agents.evaluate import Scenario, run_episode

#: Gain replacements per variant, per damper group ("shipped": the gains file as it is).
VARIANTS: dict[str, dict[str, dict[str, float | None]]] = {
    "shipped": {},
    # the gains shipped until 0.5.7 (no speed schedule, no curve filter, no relative roll term); None
    # removes a key
    "gains_0.5.7": {g: {"full_gain_speed_kmh": None, "curve_highpass_hz": None, "curve_lead_m": None,
                        "curve_hold_s": None, CURVE_ROLL_GAIN: None} for g in ("lateral", "vertical")},
    "mr_off": {},  # not a variant of the law: the MR dampers at zero current
    "unfiltered": {"lateral": {"velocity_highpass_hz": 0.0}, "vertical": {"velocity_highpass_hz": 0.0}},
    "hp2_0.2": {"lateral": {"velocity_highpass_hz": 0.2, "velocity_highpass_order": 2},
                "vertical": {"velocity_highpass_hz": 0.2, "velocity_highpass_order": 2}},
    "hp2_0.3": {"lateral": {"velocity_highpass_hz": 0.3, "velocity_highpass_order": 2},
                "vertical": {"velocity_highpass_hz": 0.3, "velocity_highpass_order": 2}},
    "hp2_0.4": {"lateral": {"velocity_highpass_hz": 0.4, "velocity_highpass_order": 2},
                "vertical": {"velocity_highpass_hz": 0.4, "velocity_highpass_order": 2}},
    "hp1_0.3": {"lateral": {"velocity_highpass_hz": 0.3, "velocity_highpass_order": 1},
                "vertical": {"velocity_highpass_hz": 0.3, "velocity_highpass_order": 1}},
    "hp2_0.4_pass25": {"lateral": {"velocity_highpass_hz": 0.4, "velocity_highpass_order": 2, "c_passive": 7.5e3},
                       "vertical": {"velocity_highpass_hz": 0.4, "velocity_highpass_order": 2, "c_passive": 3.0e3}},
    "pass25": {"lateral": {"c_passive": 7.5e3}, "vertical": {"c_passive": 3.0e3}},
    "pass50": {"lateral": {"c_passive": 1.5e4}, "vertical": {"c_passive": 6.0e3}},
    "pass100": {"lateral": {"c_passive": 3.0e4}, "vertical": {"c_passive": 1.2e4}},
    "curve_hp2_0.3": {g: {"curve_highpass_hz": 0.3, "curve_lead_m": 10.0, "curve_hold_s": 6.0}
                      for g in ("lateral", "vertical")},
    "curve_hp2_0.5": {g: {"curve_highpass_hz": 0.5, "curve_lead_m": 10.0, "curve_hold_s": 6.0}
                      for g in ("lateral", "vertical")},
    "curve_hp2_0.8": {g: {"curve_highpass_hz": 0.8, "curve_lead_m": 10.0, "curve_hold_s": 6.0}
                      for g in ("lateral", "vertical")},
    "soft": {"lateral": {"scale": 0.5}, "vertical": {"scale": 0.5}},
    "soft_lat": {"lateral": {"scale": 0.5}},
    "hard": {"lateral": {"scale": 1.5}, "vertical": {"scale": 1.5}},
    **{f"sched{v}": {g: {"full_gain_speed_kmh": float(v)} for g in ("lateral", "vertical")} for v in (30, 40, 60)},
    **{f"sched{v}_curve0.5": {g: {"full_gain_speed_kmh": float(v), "curve_highpass_hz": 0.5, "curve_lead_m": 10.0,
                                  "curve_hold_s": 6.0} for g in ("lateral", "vertical")} for v in (40, 60)},
    "sched60_curve0.8": {g: {"full_gain_speed_kmh": 60.0, "curve_highpass_hz": 0.8, "curve_lead_m": 10.0,
                             "curve_hold_s": 6.0} for g in ("lateral", "vertical")},
    "hp2_0.3_lat": {"lateral": {"velocity_highpass_hz": 0.3, "velocity_highpass_order": 2}},
}


def operating_range() -> list[tuple[Scenario, float]]:
    """(scenario, episode duration in s): the straight grid, then the R100 curve route."""
    straight = [(Scenario("MonorailTrain-v0", v, c, load), 20.0)
                for v, c, load in itertools.product((20.0, 50.0, 80.0), ("A", "B", "C"), ("AW0", "AW3"))]
    curve = [(Scenario("MonorailCurve-v0", 36.0, "A", load), 35.0) for load in ("AW0", "AW3")]
    return straight + curve


def _episode(job: tuple[str, str, Scenario, int, float, dict | None]) -> list[dict]:
    import torch

    torch.set_num_threads(1)
    name, controller, scenario, seed, duration, gains = job
    rows = run_episode(controller, scenario, seed, duration, gains=gains)["rows"]
    return [{**r, "variant": name} for r in rows]


def paired_table(df: pd.DataFrame) -> pd.DataFrame:
    """Per scenario and variant: % change of the car-mean Sperling indices against passive (the mean
    over seeds of each index, then the ratio), and the mean over seeds of the paired D2 difference."""
    keys = ["env_id", "speed_kmh", "track_class", "load_case"]
    per_seed = df.groupby([*keys, "variant", "seed"]).agg(
        lat=("sperling_lateral", "mean"), vert=("sperling_vertical", "mean"), d2=("d2_max", "max")).reset_index()
    base = per_seed[per_seed["variant"] == "passive"].drop(columns="variant")
    merged = per_seed[per_seed["variant"] != "passive"].merge(base, on=[*keys, "seed"], suffixes=("", "_p"))
    merged["d2_diff"] = merged["d2"] - merged["d2_p"]
    out = merged.groupby([*keys, "variant"]).agg(lat=("lat", "mean"), lat_p=("lat_p", "mean"), vert=("vert", "mean"),
                                                 vert_p=("vert_p", "mean"), d2_diff=("d2_diff", "mean"))
    out["d_lat_pct"] = 100 * (out["lat"] / out["lat_p"] - 1)
    out["d_vert_pct"] = 100 * (out["vert"] / out["vert_p"] - 1)
    return out.reset_index()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variants", default=",".join(VARIANTS), help=f"comma-separated, of {list(VARIANTS)}")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--seed-base", type=int, default=4_100_000)
    parser.add_argument("--only", default=None, help="only scenarios whose env id contains this (e.g. Curve)")
    parser.add_argument("--speeds", default=None, help="only these speeds (km/h), e.g. 20,50")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--out", default="runs/law_operating_range")
    args = parser.parse_args(argv)
    names = [v for v in args.variants.split(",") if v]
    unknown = [v for v in names if v not in VARIANTS]
    if unknown:
        parser.error(f"--variants: unknown {unknown}; allowed: {list(VARIANTS)}")
    shipped = load_gains()["modal_skyhook"]
    jobs = []
    speeds = None if args.speeds is None else {float(v) for v in args.speeds.split(",")}
    grid = [(sc, d) for sc, d in operating_range()
            if (args.only is None or args.only in sc.env_id) and (speeds is None or sc.speed_kmh in speeds)]
    seeds = [args.seed_base + i for i in range(args.seeds)]
    for (sc, duration), seed in itertools.product(grid, seeds):
        jobs.append(("passive", "passive", sc, seed, duration, None))
        for name in names:
            if name == "mr_off":
                jobs.append((name, "mr_off", sc, seed, duration, None))
                continue
            gains = copy.deepcopy(shipped)
            for group, values in VARIANTS[name].items():
                values = dict(values)
                factor = values.pop("scale", 1.0)  # every skyhook gain of the group times this
                gains[group].update({k: v * factor for k, v in gains[group].items() if k.startswith("c_")
                                     and k not in ("c_min", "c_passive")})
                gains[group].update({k: v for k, v in values.items() if v is not None})
                for key in [k for k, v in values.items() if v is None]:
                    gains[group].pop(key, None)
            jobs.append((name, "modal_skyhook", sc, seed, duration, gains))
    rows: list[dict] = []
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        futures = [pool.submit(_episode, j) for j in jobs]
        for f in tqdm(as_completed(futures), total=len(futures), desc="episodes"):
            rows += f.result()
    df = pd.DataFrame(rows)
    table = paired_table(df)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    df.to_csv(out / "episodes.csv", index=False)
    table.to_csv(out / "paired.csv", index=False)
    worse = table.assign(worse=(table["d_lat_pct"] > 0.5) | (table["d_vert_pct"] > 0.5) | (table["d2_diff"] > 0.01))
    summary = worse.groupby("variant").agg(scenarios=("worse", "size"), worse_than_passive=("worse", "sum"),
                                           mean_d_lat_pct=("d_lat_pct", "mean"), max_d_lat_pct=("d_lat_pct", "max"),
                                           mean_d_vert_pct=("d_vert_pct", "mean"),
                                           max_d_vert_pct=("d_vert_pct", "max"), max_d2_diff=("d2_diff", "max"))
    (out / "report.md").write_text(
        f"# modal skyhook variants against passive\n\nseeds {seeds}\n\n"
        + summary.to_markdown(floatfmt=".2f") + "\n\n"
        + table.drop(columns=["lat_p", "vert_p"]).to_markdown(index=False, floatfmt=".3f") + "\n")
    (out / "variants.json").write_text(json.dumps({n: VARIANTS[n] for n in names}, indent=1))
    pd.set_option("display.width", 200)
    print(table.drop(columns=["lat", "lat_p", "vert", "vert_p"]).round(3).to_string(index=False))
    print(summary.round(3).to_string())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
