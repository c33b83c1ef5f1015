"""The per-car rewards an off-policy learner's replay holds: their spread, and the outliers with the
step and the window they come from (issue 27, docs/control_operating_range.md).

    python experiments/reward_outliers.py --conf-file experiments/learning_ablation/sac_line_composite.yml \
        --seed 123 --trains 2 --steps 600 --sigma 0.0 --out runs/line/reward_outliers

Steps the training env of a ``monorail train`` config (its ``per_car`` options and env kwargs) with
the agents' actions drawn as ``tanh(N(0, sigma))`` (0: the untrained, zero-started actor) and writes
``rewards.csv`` (every car reward with its train, car, episode step and D2 beside the passive
twin's) and ``report.md`` (quantiles and the ten lowest).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from monorail_env.agents.train import load_hyperparams, make_envs, training_env_kwargs
from monorail_env.resume import staged_outputs

QUANTILES = (0.0, 0.001, 0.01, 0.5, 0.99, 0.999, 1.0)


def car_rewards_under_noise(conf_file: str, env_id: str, seed: int, trains: int, steps: int,
                            sigma: float) -> pd.DataFrame:
    """One row per car and step: the learner's reward, the train, the car, the episode step, whether
    the episode ended there, and the car's D2 beside its passive twin's (1: a tyre lifts off)."""
    hp = load_hyperparams("sac", env_id, conf_file)
    per_car = hp.get("per_car", False)
    if not per_car:
        raise ValueError(f"conf_file = {conf_file!r}: no per_car entry (this study reads a per-car config)")
    env = make_envs(env_id, trains, seed, training_env_kwargs(hp.get("env_kwargs", {}), per_car, False),
                    per_car=per_car, vec_env="dummy")
    rng = np.random.default_rng(seed)
    env.reset()
    n_cars = env.num_envs // trains
    step_in_episode = np.zeros(env.num_envs, dtype=int)
    rows = []
    for _ in range(steps):
        actions = np.tanh(rng.normal(0.0, sigma, size=(env.num_envs, env.action_space.shape[0]))).astype(np.float32)
        _, rewards, dones, infos = env.step(actions)
        for k, (r, done, info) in enumerate(zip(rewards, dones, infos, strict=True)):
            rows.append({"train": k // n_cars, "car": k % n_cars, "episode_step": int(step_in_episode[k]),
                         "reward": float(r), "done": bool(done), "d2": info["d2"],
                         "twin_d2": info.get("baseline_d2", np.nan)})
        step_in_episode += 1
        step_in_episode[dones] = 0
    env.close()
    return pd.DataFrame(rows)


def report(table: pd.DataFrame, command: str) -> str:
    q = table.reward.quantile(list(QUANTILES))
    lowest = table.nsmallest(10, "reward")
    return "\n".join([
        "# Per-car rewards under the untrained actor", "", f"Command: `{command}`", "",
        f"{len(table)} car rewards; median {table.reward.median():+.2f}.", "",
        pd.DataFrame({"quantile": q.index, "reward": q.values}).to_markdown(index=False, floatfmt=".3f"), "",
        "The ten lowest:", "", lowest.to_markdown(index=False, floatfmt=".2f"), ""])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--conf-file", default="experiments/learning_ablation/sac_line_composite.yml")
    parser.add_argument("--env", default="MonorailLine-v1")
    parser.add_argument("--seed", type=int, default=123)
    parser.add_argument("--trains", type=int, default=2)
    parser.add_argument("--steps", type=int, default=600)
    parser.add_argument("--sigma", type=float, default=0.0, help="spread of the actions before tanh (>= 0)")
    parser.add_argument("--out", default="runs/line/reward_outliers")
    args = parser.parse_args(argv)
    if not (np.isfinite(args.sigma) and args.sigma >= 0.0):
        parser.error(f"--sigma {args.sigma}: must be a finite number >= 0")
    if args.trains < 1 or args.steps < 1:
        parser.error(f"--trains {args.trains} --steps {args.steps}: each must be >= 1")
    table = car_rewards_under_noise(args.conf_file, args.env, args.seed, args.trains, args.steps, args.sigma)
    command = " ".join(["python experiments/reward_outliers.py", *(sys.argv[1:] if argv is None else argv)])
    text = report(table, command)
    with staged_outputs(Path(args.out)) as stage:
        table.to_csv(stage / "rewards.csv", index=False)
        (stage / "report.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
