"""Where a threaded vector step runs each env's end (observation, reward, ``info``): on the calling
thread in env order as each train's physics finishes (``TrainStepper.step``), against on the
thread that stepped that train's physics. Four trains on two threads and one env alone, the
three in turn in one process.

The second looks better on paper (each thread's Python could run while the other thread's physics
steps, where the first runs all of it on one thread), but it measured no faster on the reference VM
(0.5.5, eight rounds: speedups 1.64 against 1.71, ceiling 1.92): the threads then take the GIL
from each other after every physics call, and each contended hand-over costs a wake-up.

    python experiments/vector_end_on_threads.py [--id MonorailTrain-v0] [--num-envs 4] [--threads 2]
                                                [--steps 200] [--rounds 6]

Prints the median µs per vector step of each, the median of the rounds' speedups against the one
env (env steps per second summed over the trains), and the bare physics of as many trains on the
same threads in the same rounds, the ceiling (docs/scaling.md §3).
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

import monorail_env  # noqa: F401 - registers the ids
from monorail_env.envs import ENV_SPECS
from monorail_env.envs.bench import _physics_ceiling
from monorail_env.envs.vector import TrainStepper, make_threaded_vector_env
from monorail_env.physics.simulator import TrainSimulator


def step_end_on_threads(stepper: TrainStepper, actions: Any, reset: Any = None) -> list[tuple]:
    """``TrainStepper.step`` with each env's end run on the thread that stepped its physics, so that
    one thread's Python could run while the other's physics steps (not adopted: see the docstring)."""
    reset = [False] * len(stepper.envs) if reset is None else list(reset)
    for i, env in enumerate(stepper.envs):
        if not reset[i]:
            env._step_begin(actions[i])
    twin_thread = None if stepper.num_threads == 1 else False

    def work(i: int) -> Any:
        env = stepper.envs[i]
        if reset[i]:
            return env.reset()
        env._step_physics(twin_thread)
        return env._step_end()

    return stepper._run(work, lambda _i, out: out, range(len(stepper.envs)))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0].replace("``", ""))
    parser.add_argument("--id", default="MonorailTrain-v0")
    parser.add_argument("--num-envs", type=int, default=4)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=6)
    args = parser.parse_args(argv)
    kwargs = ENV_SPECS[args.id]
    variants = {"end on threads": make_threaded_vector_env(args.num_envs, args.threads, **kwargs),
                "end on caller": make_threaded_vector_env(args.num_envs, args.threads, **kwargs),
                "one env": make_threaded_vector_env(1, 1, **kwargs)}
    new = variants["end on threads"]._stepper
    new.step = lambda actions, reset=None: step_end_on_threads(new, actions, reset)  # type: ignore[method-assign]
    for venv in variants.values():
        venv.reset(seed=0)
        venv.action_space.seed(0)
    first = variants["end on threads"].envs[0]
    simulators = [TrainSimulator(first._sim.scenario, first._sim.vehicle) for _ in range(args.num_envs)]
    us: dict[str, list[float]] = {name: [] for name in variants}
    ceilings = []
    for _ in range(args.rounds):
        for name, venv in variants.items():
            actions = [venv.action_space.sample() for _ in range(args.steps)]
            t0 = time.perf_counter()
            for action in actions:
                venv.step(action)
            us[name].append((time.perf_counter() - t0) / args.steps * 1e6)
        alone, together = _physics_ceiling(simulators, variants["end on threads"]._stepper,
                                           args.steps * first.frame_skip)
        ceilings.append(args.num_envs * alone / together)
    print(f"bare physics of {args.num_envs} trains on the same threads (the ceiling): "
          f"{statistics.median(ceilings):.2f} (rounds {', '.join(f'{c:.2f}' for c in ceilings)})")
    for name in variants:
        n = variants[name].num_envs
        speedups = [n * one / mine for one, mine in zip(us["one env"], us[name], strict=True)]
        print(f"{args.id}, {name} ({n} trains): {statistics.median(us[name]):.0f} us per vector step, "
              f"speedup {statistics.median(speedups):.2f} (rounds {', '.join(f'{s:.2f}' for s in speedups)})")
    for venv in variants.values():
        venv.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
