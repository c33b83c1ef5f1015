"""The LQR oracle's cost weights on tuning beams: which action weight and cost the shipped default uses.

    python experiments/oracle_scan.py --out docs/learning/oracle_scan

The full-state clipped-optimal LQR (``monorail_env.agents.oracle``) on MonorailTrain-v1's physics
(80 km/h, class B, AW0, 20 s) over tuning beams 1000-1002 (never used to evaluate), for each cost
("sperling": the floor accelerations through B(f); "acceleration": unweighted), lateral weight and
action weight; Δ paired against passive on the same beams. Writes ``oracle_scan.csv`` and
``oracle_scan.md`` (staged, moved in whole).
"""

from __future__ import annotations

import argparse
import itertools
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pandas as pd
from tqdm.auto import tqdm

import monorail_env  # noqa: F401
from monorail_env.agents import fixed, oracle
from monorail_env.resume import staged_outputs

SEEDS = (1000, 1001, 1002)
KW = {"comfort_baseline": "none", "track_class": "B", "episode_duration": 20.0, "max_episode_steps": -1}


def ride(env: gym.Env, policy, seed: int) -> tuple[float, float, float]:
    s = fixed.ride_episode(env, policy, seed)["episode_summary"]
    return float(np.mean(s["sperling_lateral"])), float(np.mean(s["sperling_vertical"])), float(max(s["d2_max"]))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/learning/oracle_scan")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    passive_env = gym.make("monorail_env:MonorailTrain-v1", action_mode="passive", **KW)
    env = gym.make("monorail_env:MonorailTrain-v1", **fixed.env_kwargs_for(fixed.ORACLE), **KW)
    base = {s: ride(passive_env, None, s) for s in SEEDS}
    grid = list(itertools.product(oracle.COSTS, (4.0, 16.0), (3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4)))
    rows = []
    for cost, lw, cw in tqdm(grid, desc="oracle scan", unit="design"):
        design = oracle.design_lqr(env, lateral_weight=lw, control_weight=cw, cost=cost)
        policy = oracle.LQROracle(env, design=design)
        res = np.array([ride(env, policy, s) for s in SEEDS])
        ref = np.array([base[s] for s in SEEDS])
        rows.append({"cost": cost, "lateral_weight": lw, "control_weight": cw,
                     "d_lateral_pct": 100 * (res[:, 0].mean() / ref[:, 0].mean() - 1),
                     "d_vertical_pct": 100 * (res[:, 1].mean() / ref[:, 1].mean() - 1),
                     "d2_max": res[:, 2].max(), "passive_d2_max": ref[:, 2].max(),
                     "default": (cost, lw, cw) == ("sperling", oracle.DEFAULT_WEIGHTS["lateral_weight"],
                                                    oracle.DEFAULT_WEIGHTS["control_weight"])})
    df = pd.DataFrame(rows)
    wall = time.perf_counter() - t0
    out = Path(args.out)
    with staged_outputs(out) as stage:
        df.to_csv(stage / "oracle_scan.csv", index=False)
        head = (f"# LQR oracle: cost weights on tuning beams {', '.join(map(str, SEEDS))}\n\n"
                f"`python experiments/oracle_scan.py --out {args.out}` ({wall:.0f} s); Δ against passive on the "
                "same beams, mean of the four cars; the row marked default is the shipped design.\n\n")
        (stage / "oracle_scan.md").write_text(head + df.to_markdown(index=False, floatfmt=".3g") + "\n")
    print((out / "oracle_scan.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
