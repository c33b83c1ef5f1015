"""MonorailTrain-v0 and -v1 env steps against HalfCheetah-v5's in one process, the three in turn:
the per-round ratio's median, to compare two checkouts on a drifting VM.

    python experiments/env_vs_halfcheetah.py [--rounds 5]
    (cd /tmp && PYTHONPATH=<other checkout> python /path/to/experiments/env_vs_halfcheetah.py)

Run the two alternately, several times (docs/scaling.md §2: 0.5.1 against 0.5.2). Each round
steps each monorail id 300 times and HalfCheetah-v5 1 500 times with a fixed cycle of 64 seeded
random actions, resetting where an episode ends (the reset is timed too).
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym

import monorail_env  # noqa: F401 - registers the ids

IDS = ("monorail_env:MonorailTrain-v0", "monorail_env:MonorailTrain-v1")
REFERENCE = "HalfCheetah-v5"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args(argv)
    envs = {env_id: gym.make(env_id) for env_id in IDS}
    envs[REFERENCE] = gym.make(REFERENCE)
    for env in envs.values():
        env.reset(seed=0)
        env.action_space.seed(0)
    actions = {k: [env.action_space.sample() for _ in range(64)] for k, env in envs.items()}
    for k, env in envs.items():
        for j in range(30):
            env.step(actions[k][j])
    us: dict[str, list[float]] = {k: [] for k in envs}
    for _ in range(args.rounds):
        for k, env in envs.items():
            n = 1500 if k == REFERENCE else 300
            t0 = time.perf_counter()
            for j in range(n):
                _, _, terminated, truncated, _ = env.step(actions[k][j % 64])
                if terminated or truncated:
                    env.reset()
            us[k].append((time.perf_counter() - t0) / n * 1e6)
    ref = us[REFERENCE]
    print(" ".join(f"{k.split(':')[-1]} {statistics.median(v):.1f} us "
                   f"x{statistics.median(r / m for r, m in zip(ref, v, strict=True)):.3f}" for k, v in us.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
