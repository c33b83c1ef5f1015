"""What one hand-off between threads costs here: ``TrainStepper.map`` of no-op work over two
"envs" on two threads (its persistent worker and locks) against ``concurrent.futures``'s
``ThreadPoolExecutor`` submit and ``Future.result`` doing the same, in turn.

    python experiments/thread_handoff.py [--calls 3000] [--rounds 5]

A vector step makes one hand-off per worker thread, so this is a fixed cost of every batched
step (docs/scaling.md §3).
"""

from __future__ import annotations

import argparse
import statistics
import time
from concurrent.futures import ThreadPoolExecutor

from monorail_env.envs.vector import TrainStepper


def _noop(_i: int) -> None:
    return None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=3000)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args(argv)
    stepper = TrainStepper([None, None], num_threads=2)
    pool = ThreadPoolExecutor(max_workers=1)

    def executor_map() -> None:
        future = pool.submit(_noop, 1)
        _noop(0)
        future.result()

    timings: dict[str, list[float]] = {"TrainStepper.map": [], "ThreadPoolExecutor": []}
    for _ in range(args.rounds):
        for name, call in (("TrainStepper.map", lambda: stepper.map(_noop)), ("ThreadPoolExecutor", executor_map)):
            t0 = time.perf_counter()
            for _ in range(args.calls):
                call()
            timings[name].append((time.perf_counter() - t0) / args.calls * 1e6)
    for name, us in timings.items():
        print(f"{name:20s} median {statistics.median(us):6.1f} us per hand-off (rounds: "
              f"{', '.join(f'{u:.1f}' for u in us)})")
    stepper.close()
    pool.shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
