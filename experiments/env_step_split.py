"""Where an env step's time goes: its three phases (``_step_begin``: the action's checks and the
damper commands; ``_step_physics``: the physics steps, no GIL; ``_step_end``: sensors, reward,
``info``) timed apart, and the Python share of the step.

    python experiments/env_step_split.py [--ids MonorailTrain-v0 MonorailTrain-v1] [--steps 300] [--rounds 7]
    PYTHONPATH=<other checkout> python experiments/env_step_split.py   # the same on another version

The medians over the rounds are printed (the VM's speed drifts; compare two versions by running
them alternately, docs/scaling.md §2).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import monorail_env  # noqa: F401 - registers the ids


def split(env_id: str, steps: int, rounds: int) -> tuple[float, float, float]:
    """Median µs per step of the begin, physics and end phases of ``env_id`` over ``rounds``."""
    env = gym.make(f"monorail_env:{env_id}").unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (64, *env.action_space.shape)).astype(np.float32)
    for k in range(30):
        env.step(actions[k])
    phases: list[list[float]] = [[], [], []]
    for _ in range(rounds):
        spent = [0.0, 0.0, 0.0]
        for k in range(steps):
            t0 = time.perf_counter()
            env._step_begin(actions[k % 64])
            t1 = time.perf_counter()
            env._step_physics()
            t2 = time.perf_counter()
            _, _, terminated, truncated, _ = env._step_end()
            t3 = time.perf_counter()
            spent = [spent[0] + t1 - t0, spent[1] + t2 - t1, spent[2] + t3 - t2]
            if terminated or truncated:
                env.reset()
        for phase, total in zip(phases, spent, strict=True):
            phase.append(total / steps * 1e6)
    env.close()
    begin, physics, end = (statistics.median(p) for p in phases)
    return begin, physics, end


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ids", nargs="+", default=["MonorailTrain-v0", "MonorailTrain-v1"])
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args(argv)
    for env_id in args.ids:
        begin, physics, end = split(env_id, args.steps, args.rounds)
        share = (begin + end) / (begin + physics + end)
        print(f"{env_id}: begin {begin:.1f} us, physics {physics:.1f} us, end {end:.1f} us per step; "
              f"Python {100 * share:.0f} % of the step (code in {Path(monorail_env.__file__).parent})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
