"""A vector step with the full ``info`` against ``info_level="minimal"``: two trains in the threaded
vector env, the two levels in turn in one process.

    python experiments/info_level_timing.py [--ids MonorailTrain-v0 MonorailTrain-v1] [--steps 200] [--rounds 6]

Prints the median µs per vector step of each level and the median of the rounds' ratios
(docs/scaling.md §3).
"""

from __future__ import annotations

import argparse
import statistics
import time

import monorail_env  # noqa: F401 - registers the ids
from monorail_env.envs import ENV_SPECS
from monorail_env.envs.vector import make_threaded_vector_env

LEVELS = ("full", "minimal")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0].replace("``", ""))
    parser.add_argument("--ids", nargs="+", default=["MonorailTrain-v0", "MonorailTrain-v1"])
    parser.add_argument("--num-envs", type=int, default=2)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=6)
    args = parser.parse_args(argv)
    for env_id in args.ids:
        venvs = {lvl: make_threaded_vector_env(num_envs=args.num_envs, **{**ENV_SPECS[env_id], "info_level": lvl})
                 for lvl in LEVELS}
        for venv in venvs.values():
            venv.reset(seed=0)
            venv.action_space.seed(0)
        actions = [venvs["full"].action_space.sample() for _ in range(args.steps)]
        us: dict[str, list[float]] = {lvl: [] for lvl in LEVELS}
        for _ in range(args.rounds):
            for lvl, venv in venvs.items():
                t0 = time.perf_counter()
                for action in actions:
                    venv.step(action)
                us[lvl].append((time.perf_counter() - t0) / args.steps * 1e6)
        ratio = statistics.median(f / m for f, m in zip(us["full"], us["minimal"], strict=True))
        print(f"{env_id}, {args.num_envs} trains: full {statistics.median(us['full']):.0f} us, minimal "
              f"{statistics.median(us['minimal']):.0f} us per vector step; full / minimal {ratio:.2f}")
        for venv in venvs.values():
            venv.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
