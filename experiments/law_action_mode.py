"""The same law commanded two ways: as a force (``action_mode="force"``, ``modal_skyhook``) and as
an offset on the passive damper's force (``"passive_offset"``, ``modal_skyhook@offset``), against
passive on paired development beams.

    python experiments/law_action_mode.py --seeds 4100000,4100001 --out runs/law_action_mode

In force mode the whole damper force is commanded from the last 10 ms sample of the damper's
velocity; as an offset, the damper's passive part follows the instant's velocity and only the law's
correction is sampled. Writes ``law_action_mode.csv`` (per car and seed) and ``law_action_mode.md``
(per-cent changes against passive, ΔD2 max), staged and moved in whole.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd
from tqdm import tqdm

from monorail_env.agents.evaluate import Scenario, own_duration_s, run_episode
from monorail_env.resume import staged_outputs

SCENARIOS = (Scenario("MonorailTrain-v0", 80.0, "B", "AW0"), Scenario("MonorailTrain-v0", 20.0, "A", "AW0"),
             Scenario("MonorailTrain-v0", 50.0, "C", "AW3"), Scenario("MonorailCurve-v0", 36.0, "A", "AW0"),
             Scenario("MonorailLine-v1", -1.0, "B", "AW3"))
CONTROLLERS = ("passive", "modal_skyhook", "modal_skyhook@offset")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="4100000,4100001", help="comma-separated irregularity seeds")
    parser.add_argument("--out", required=True)
    args = parser.parse_args(argv)
    seeds = [int(s) for s in args.seeds.split(",")]
    jobs = [(sc, seed, c) for sc in SCENARIOS for seed in seeds for c in CONTROLLERS]
    rows = []
    for sc, seed, ctrl in tqdm(jobs, desc="law_action_mode: episodes"):
        for r in run_episode(ctrl, sc, seed, own_duration_s(sc.env_id, sc.speed_kmh))["rows"]:
            speed = "the line's profile" if sc.speed_kmh < 0 else f"{sc.speed_kmh:g} km/h"  # a line: no set speed
            rows.append({"scenario": f"{sc.env_id} {speed} {sc.track_class} {sc.load_case}",
                         "seed": seed, **{k: r[k] for k in ("controller", "car", "sperling_lateral",
                                                           "sperling_vertical", "d2_max")}})
    df = pd.DataFrame(rows)
    mean = df.groupby(["scenario", "controller"])[["sperling_lateral", "sperling_vertical", "d2_max"]].mean()
    table = []
    for scenario, g in mean.groupby(level=0):
        p = g.loc[(scenario, "passive")]
        for ctrl in CONTROLLERS[1:]:
            x = g.loc[(scenario, ctrl)]
            table.append({"scenario": scenario, "controller": ctrl,
                          "d_lateral_pct": 100 * (x.sperling_lateral / p.sperling_lateral - 1),
                          "d_vertical_pct": 100 * (x.sperling_vertical / p.sperling_vertical - 1),
                          "d_d2_max": x.d2_max - p.d2_max})
    md = (f"# The law as a force and as an offset on the passive damper\n\nSeeds {seeds}; mean over cars and "
          f"seeds.\n\n" + pd.DataFrame(table).round(3).to_markdown(index=False) + "\n")
    with staged_outputs(Path(args.out)) as stage:
        df.to_csv(stage / "law_action_mode.csv", index=False)
        (stage / "law_action_mode.md").write_text(md)
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
