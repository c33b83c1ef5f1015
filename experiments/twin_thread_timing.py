"""The passive twin on a thread of its own (``twin_thread``) against stepping it after the train,
in one process, the two taking turns: env steps per second of the v1 ids, whose step runs two
trains (the controlled one and its passive twin), and a check that both give the same numbers.

    python experiments/twin_thread_timing.py [--ids MonorailTrain-v1 MonorailSingleCar-v1]
                                             [--rounds 8] [--steps 200]

Each id gets two envs made alike and reset with the same seed, one with ``twin_thread=False`` and
one with ``True``; in each round both take ``--steps`` steps with the same random actions (drawn
untimed), and their observations and rewards are compared bit for bit. Prints each mode's median
microseconds per env step over the rounds and the median of the rounds' ratios.
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np

import monorail_env  # noqa: F401  (registers the ids)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ids", nargs="+", default=["MonorailTrain-v1", "MonorailSingleCar-v1"])
    parser.add_argument("--rounds", type=int, default=8)
    parser.add_argument("--steps", type=int, default=200)
    args = parser.parse_args(argv)
    for env_id in args.ids:
        envs = {mode: gym.make(f"monorail_env:{env_id}", twin_thread=mode) for mode in (False, True)}
        for env in envs.values():
            env.reset(seed=0)
        sampler = envs[False].action_space
        sampler.seed(0)
        took: dict[bool, list[float]] = {False: [], True: []}
        for _ in range(args.rounds):
            actions = [sampler.sample() for _ in range(args.steps)]
            outputs = {}
            for mode, env in envs.items():
                obs_rewards = []
                t0 = time.perf_counter()
                for action in actions:
                    obs, reward, terminated, truncated, _ = env.step(action)
                    obs_rewards.append((obs, reward))
                    if terminated or truncated:
                        env.reset()
                took[mode].append((time.perf_counter() - t0) / args.steps * 1e6)
                outputs[mode] = obs_rewards
            for (o0, r0), (o1, r1) in zip(outputs[False], outputs[True], strict=True):
                if r0 != r1 or not np.array_equal(o0, o1):
                    raise SystemExit(f"{env_id}: twin_thread=True changed an observation or a reward")
        for env in envs.values():
            env.close()
        ratios = [a / b for a, b in zip(took[False], took[True], strict=True)]
        print(f"{env_id:22s} in turn: {statistics.median(took[False]):7.1f} us per step, twin on a thread "
              f"{statistics.median(took[True]):7.1f} us: {statistics.median(ratios):.2f} x "
              f"(rounds {min(ratios):.2f}-{max(ratios):.2f}); the same observations and rewards")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
