"""A composite controller on development beams: each car's lateral dampers driven by the offset law
(``modal_skyhook@offset``), its vertical dampers by ``ppo:default`` (both command an offset on the
passive damper's force, so one env runs both), against passive, the law and the policy alone.

    python experiments/composite_dev.py --seed-base 4100000 --seeds 2 --out runs/composite_dev

Why: over the operating range the law rides best laterally and the default PPO best vertically
(docs/control_operating_range.md); this measures whether the two halves combine before anything
is trained or shipped. Development seeds only: nothing here is a held-out result. Writes
``evaluation.csv`` and ``floors.md`` (``agents.floors``' rule), staged and moved in whole.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from tqdm import tqdm

from monorail_env.agents import evaluate
from monorail_env.agents.classical import ClassicalPolicy
from monorail_env.agents.floors import paired_change
from monorail_env.names import parse_damper_name
from monorail_env.resume import staged_outputs

POLICY = "ppo:default"
LABEL = "composite: law lateral, ppo:default vertical"


class LateralLawVerticalPolicy:
    """``ppo:default``'s action on the vertical dampers, the offset law's on the lateral ones."""

    def __init__(self, policy: Any) -> None:
        self.policy = policy
        self.law: ClassicalPolicy | None = None
        self.lateral = np.zeros(0, dtype=bool)

    def bind(self, env: Any) -> None:
        self.policy.bind(env)
        self.law = ClassicalPolicy(env, "modal_skyhook")  # the env is in passive_offset mode: the offset law
        self.lateral = np.array([parse_damper_name(n).kind == "lateral" for n in env.unwrapped.action_names])

    def predict(self, obs: np.ndarray, *args: Any, **kwargs: Any) -> tuple[np.ndarray, Any]:
        assert self.law is not None
        learned = self.policy.predict(obs)[0]
        law = self.law.predict(obs)[0]
        return np.where(self.lateral, law, learned).astype(np.float32), None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed-base", type=int, default=4_100_000)
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", required=True)
    args = parser.parse_args(argv)
    seeds = [args.seed_base + k for k in range(args.seeds)]
    grid = evaluate.operating_range_grid()
    df, _ = evaluate.evaluate(["passive", "modal_skyhook@offset", POLICY], grid, seeds, None, args.workers)
    shipped_load = evaluate._load_policy  # the composite rides the policy's own env, through run_episode
    composite = LateralLawVerticalPolicy(shipped_load(POLICY))
    evaluate._load_policy = lambda controller: composite if controller == POLICY else shipped_load(controller)
    rows = []
    try:
        for sc in tqdm(grid, desc="composite: scenarios"):
            for seed in seeds:
                run = evaluate.run_episode(POLICY, sc, seed, evaluate.own_duration_s(sc.env_id, sc.speed_kmh))
                rows += [{**r, "controller": LABEL, "grid_env_id": sc.env_id} for r in run["rows"]]
    finally:
        evaluate._load_policy = shipped_load
    df = pd.concat([df, pd.DataFrame(rows)], ignore_index=True)
    keys = ["grid_env_id", "speed_kmh", "track_class", "load_case"]
    per = df.groupby([*keys, "controller", "seed"], dropna=False).agg(
        lateral=("sperling_lateral", "mean"), vertical=("sperling_vertical", "mean"),
        d2=("d2_max", "max")).reset_index()
    passive = per[per.controller == "passive"].drop(columns="controller")
    paired = per[per.controller != "passive"].merge(passive, on=[*keys, "seed"], suffixes=("", "_passive"))
    table = paired_change(paired, keys)
    summary = table.groupby("controller").agg(worse=("worse_than_passive", "sum"),
                                              mean_d_lateral_pct=("d_lateral_pct", "mean"),
                                              mean_d_vertical_pct=("d_vertical_pct", "mean"))
    md = (f"# A composite controller on development seeds {seeds}\n\n" + summary.round(3).to_markdown() + "\n\n"
          + table[[*keys, "controller", "d_lateral_pct", "d_vertical_pct", "d_d2_max", "worse_than_passive"]]
          .round(3).to_markdown(index=False) + "\n")
    with staged_outputs(Path(args.out)) as stage:
        df.to_csv(stage / "evaluation.csv", index=False)
        (stage / "floors.md").write_text(md)
    print(md.split("\n\n")[1])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
