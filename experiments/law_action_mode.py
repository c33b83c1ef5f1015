"""The same law commanded two ways: as a force (``action_mode="force"``, ``modal_skyhook``) and as
an offset on the passive damper's force (``"passive_offset"``, ``modal_skyhook@offset``), against
passive on paired development beams.

    python experiments/law_action_mode.py --seeds 4100000,4100001 --out docs/control_operating_range/law_action_mode

In force mode the whole damper force is commanded from the last 10 ms sample of the damper's
velocity; as an offset, the damper's passive part follows the instant's velocity and only the law's
correction is sampled. Episodes through ``monorail evaluate``'s ``evaluate``; the table is issue 27's
(``agents.floors.evaluation_floors``: per-cent changes of the car-mean indices against passive,
the mean paired change of the episode D2 maximum). Writes ``law_action_mode.csv`` (per car and
seed) and ``law_action_mode.md``, staged and moved in whole.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from monorail_env.agents.evaluate import Scenario, evaluate
from monorail_env.agents.floors import EVALUATION_KEYS, evaluation_floors
from monorail_env.resume import staged_outputs

SCENARIOS = (Scenario("MonorailTrain-v0", 80.0, "B", "AW0"), Scenario("MonorailTrain-v0", 20.0, "A", "AW0"),
             Scenario("MonorailTrain-v0", 50.0, "C", "AW3"), Scenario("MonorailCurve-v0", 36.0, "A", "AW0"),
             Scenario("MonorailLine-v1", float("nan"), "B", "AW3"))
CONTROLLERS = ["passive", "modal_skyhook", "modal_skyhook@offset"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="4100000,4100001", help="comma-separated irregularity seeds")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", required=True)
    args = parser.parse_args(argv)
    seeds = [int(s) for s in args.seeds.split(",")]
    df, _ = evaluate(CONTROLLERS, list(SCENARIOS), seeds, None, args.workers)
    table = evaluation_floors(df)
    table["speed_kmh"] = table["speed_kmh"].map(lambda v: "profile" if v < 0 else f"{v:g}")
    md = (f"# The law as a force and as an offset on the passive damper\n\nSeeds {seeds}; the change of the "
          "car-mean Sperling indices against passive (mean over seeds), the mean paired change of the episode D2 "
          "maximum.\n\n" + table[[*EVALUATION_KEYS, "controller", "d_lateral_pct", "d_vertical_pct", "d_d2_max"]]
          .round(3).to_markdown(index=False) + "\n")
    with staged_outputs(Path(args.out)) as stage:
        df.to_csv(stage / "law_action_mode.csv", index=False)
        (stage / "law_action_mode.md").write_text(md)
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
