"""Early stopping by the validation curve: the saved policy of a training run that was best on its
own held-out validation beams, copied as a run folder that ``monorail evaluate`` and ``SB3Policy`` read.

    python experiments/select_checkpoint.py runs/ablation/ppo_v1_per_car_offset_worstpoint_d2_s0 \
        --out agents/pretrained/ppo_per_car_MonorailTrain-v1

(``monorail_env.agents.train.select_checkpoint``: the checkpoint steps of the run's
``learning_curve.csv`` with the lowest mean lateral Sperling index, the final model included;
writes ``selected_checkpoint.json`` with every candidate's value.)
"""

from __future__ import annotations

import argparse
import json

from monorail_env.agents.train import select_checkpoint


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="a run folder written by monorail train")
    parser.add_argument("--out", required=True)
    parser.add_argument("--metric", default="sperling_lateral", help="a learning_curve.csv column, lower is better")
    args = parser.parse_args(argv)
    print(json.dumps(select_checkpoint(args.run, args.out, args.metric), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
