"""A threaded vector step of 0.5.5 against the same with 0.5.4's env end and Gymnasium's info batch,
and against the same with each env's end run on the thread that stepped its physics. Four trains
on two threads, each beside a one-env vector of its own code, all in turn in one process.

    python experiments/vector_step_timing.py [--id MonorailTrain-v0] [--num-envs 4] [--threads 2]
                                             [--steps 200] [--rounds 6]

- "0.5.5": ``TrainStepper.step`` (each env's begin in turn, the physics on the threads, each env's
  end on the calling thread in env order as its physics finishes), the end one compiled call
  (``step_statistics.end_of_step``) and ``ThreadedVectorEnv._add_info``'s batch.
- "0.5.4 end and info batch": the same stepper with ``step_end_054`` (experiments/step_end_timing.py)
  as every env's end and ``gymnasium.vector.VectorEnv._add_info`` as the batch.
- "end on threads": 0.5.5 with each env's end on its physics' thread, so that one thread's Python
  could run while the other's physics steps. It looks better on paper than the calling thread doing
  every env's Python, but it measured no faster on the reference VM (speedups 1.64 against 1.71 over
  eight rounds, ceiling 1.92; not adopted): the threads then take the GIL from each other after
  every physics call, and each contended hand-over costs a wake-up.

Prints the median µs per vector step of each, the median of the rounds' speedups against its own
code's one env (env steps per second summed over the trains), and the bare physics of as many
trains on the same threads in the same rounds, the ceiling (docs/scaling.md §3).
"""

from __future__ import annotations

import argparse
import functools
import statistics
import time
from typing import Any

from gymnasium.vector import VectorEnv
from step_end_timing import step_end_054  # the scripts beside this one
from vector_pool_timing import step_phased_055

import monorail_env  # noqa: F401 - registers the ids
from monorail_env.envs import ENV_SPECS
from monorail_env.envs.bench import _physics_ceiling
from monorail_env.envs.vector import ThreadedVectorEnv, TrainStepper, make_threaded_vector_env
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

    def vector(n: int, threads: int) -> ThreadedVectorEnv:
        return make_threaded_vector_env(n, threads, **kwargs)

    variants = {"0.5.5": vector(args.num_envs, args.threads), "0.5.5 one env": vector(1, 1),
                "0.5.4 end and info batch": vector(args.num_envs, args.threads), "0.5.4 one env": vector(1, 1),
                "end on threads": vector(args.num_envs, args.threads)}
    baseline = {"0.5.5": "0.5.5 one env", "0.5.5 one env": "0.5.5 one env", "end on threads": "0.5.5 one env",
                "0.5.4 end and info batch": "0.5.4 one env", "0.5.4 one env": "0.5.4 one env"}
    for name in ("0.5.4 end and info batch", "0.5.4 one env"):
        venv = variants[name]
        venv._add_info = functools.partial(VectorEnv._add_info, venv)  # type: ignore[method-assign]
        for env in venv.envs:
            env._step_end = functools.partial(step_end_054, env)
    stepper = variants["end on threads"]._stepper
    stepper._step_dealt = lambda actions, reset, finish=None: step_end_on_threads(stepper, actions, reset)  # type: ignore[method-assign]
    for venv in variants.values():
        # 0.5.5's schedule (whole trains dealt out, the batch after the last end), which 0.5.6's step
        # pool replaced (experiments/vector_pool_timing.py): what these variants were measured on
        venv._step_phased = functools.partial(step_phased_055, venv)  # type: ignore[method-assign]
        venv.reset(seed=0)
        venv.action_space.seed(0)
    first = variants["0.5.5"].envs[0]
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
        alone, together = _physics_ceiling(simulators, variants["0.5.5"]._stepper,
                                           args.steps * first.frame_skip)
        ceilings.append(args.num_envs * alone / together)
    print(f"bare physics of {args.num_envs} trains on the same threads (the ceiling): "
          f"{statistics.median(ceilings):.2f} (rounds {', '.join(f'{c:.2f}' for c in ceilings)})")
    for name in variants:
        n = variants[name].num_envs
        speedups = [n * one / mine for one, mine in zip(us[baseline[name]], us[name], strict=True)]
        print(f"{args.id}, {name} ({n} trains): {statistics.median(us[name]):.0f} us per vector step, "
              f"speedup {statistics.median(speedups):.2f} (rounds {', '.join(f'{s:.2f}' for s in speedups)})")
    for venv in variants.values():
        venv.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
