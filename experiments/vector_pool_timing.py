"""The threaded vector step of 0.5.6 (the trains' physics shared out one physics step at a time,
``physics.step_pool``, and the batch built env by env as each end is done) against 0.5.5's (whole
trains dealt out to the threads in turn, the batch built after the last end). Four trains on two
threads, each beside a one-env vector, with the bare physics' own speedup, all in turn in one process.

    python experiments/vector_pool_timing.py [--id MonorailTrain-v0] [--num-envs 4] [--threads 2]
                                             [--steps 200] [--rounds 8]

Prints, for each, the median µs per vector step and the median of the rounds' speedups against one
env (env steps per second summed over the trains), then a timeline of one median step of each:
when each env's begin and end ran on the calling thread (µs from the step's start), and for 0.5.6
the share of the physics steps the helper thread ran. On the reference VM 0.5.5's timeline shows
the calling thread busy to the end and the helper idle for about 40 % of the step: the calling
thread runs every env's Python besides half the physics.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

import monorail_env  # noqa: F401 - registers the ids
from monorail_env.envs import ENV_SPECS
from monorail_env.envs.bench import _physics_ceiling
from monorail_env.envs.vector import ThreadedVectorEnv, make_threaded_vector_env
from monorail_env.physics import step_pool
from monorail_env.physics.simulator import TrainSimulator


def step_phased_055(venv: ThreadedVectorEnv, acts: list[Any]) -> tuple:
    """0.5.5's ``ThreadedVectorEnv._step_phased``: whole trains dealt out (``TrainStepper._step_dealt``),
    the batch built once every env has ended."""
    mode = venv.autoreset_mode
    resetting = [mode == AutoresetMode.NEXT_STEP and bool(r) for r in venv._autoreset_envs]
    results = []
    for i, out in enumerate(venv._stepper._step_dealt(acts, resetting)):
        final = None
        if resetting[i]:
            (obs, info), reward, terminated, truncated = out, 0.0, False, False
        else:
            obs, reward, terminated, truncated, info = out
            if mode == AutoresetMode.SAME_STEP and (terminated or truncated):
                final = {"final_obs": obs, "final_info": info}
                obs, info = venv.envs[i].reset()
        results.append((obs, reward, terminated, truncated, info, final))
    return venv._gather(results)


def _trace(venv: ThreadedVectorEnv, steps: int) -> tuple[float, list[tuple[str, int, float, float]]]:
    """The median vector step (µs) over ``steps`` and, for it, each begin and end on the calling
    thread: (phase, env, start, end) in µs from the step's start."""
    log: list[tuple[str, int, float, float]] = []
    originals = []
    for i, env in enumerate(venv.envs):
        for phase in ("_step_begin", "_step_end"):
            fn = getattr(env, phase)
            originals.append((env, phase))

            def timed(*args: Any, _fn: Any = fn, _i: int = i, _phase: str = phase) -> Any:
                t0 = time.perf_counter()
                out = _fn(*args)
                log.append((_phase[6:], _i, t0, time.perf_counter()))
                return out

            setattr(env, phase, timed)
    runs = []
    for action in [venv.action_space.sample() for _ in range(steps)]:
        log.clear()
        t0 = time.perf_counter()
        venv.step(action)
        runs.append((time.perf_counter() - t0, t0, list(log)))
    for env, phase in originals:
        delattr(env, phase)  # back to the class's methods
    runs.sort(key=lambda r: r[0])
    total, t0, entries = runs[len(runs) // 2]
    return total * 1e6, [(phase, i, (a - t0) * 1e6, (b - t0) * 1e6) for phase, i, a, b in entries]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0].replace("``", ""))
    parser.add_argument("--id", default="MonorailTrain-v0")
    parser.add_argument("--num-envs", type=int, default=4)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=8)
    args = parser.parse_args(argv)
    kwargs = ENV_SPECS[args.id]
    variants = {"0.5.6 step pool": make_threaded_vector_env(args.num_envs, args.threads, **kwargs),
                "0.5.5 whole trains": make_threaded_vector_env(args.num_envs, args.threads, **kwargs),
                "one env": make_threaded_vector_env(1, 1, **kwargs)}
    old = variants["0.5.5 whole trains"]
    old._step_phased = lambda acts: step_phased_055(old, acts)  # type: ignore[method-assign]
    for venv in variants.values():
        venv.reset(seed=0)
        venv.action_space.seed(0)
        for _ in range(20):
            venv.step(venv.action_space.sample())
    first = variants["0.5.6 step pool"].envs[0]
    simulators = [TrainSimulator(first._sim.scenario, first._sim.vehicle) for _ in range(args.num_envs)]
    us: dict[str, list[float]] = {name: [] for name in variants}
    ceilings = []
    for r in range(args.rounds):
        order = list(variants) if r % 2 == 0 else list(reversed(variants))
        for name in order:
            venv = variants[name]
            actions = [venv.action_space.sample() for _ in range(args.steps)]
            t0 = time.perf_counter()
            for action in actions:
                venv.step(action)
            us[name].append((time.perf_counter() - t0) / args.steps * 1e6)
        alone, together = _physics_ceiling(simulators, variants["0.5.6 step pool"]._stepper,
                                           args.steps * first.frame_skip, first.frame_skip)
        ceilings.append(args.num_envs * alone / together)
    print(f"bare physics of {args.num_envs} trains on {args.threads} threads against one alone: "
          f"{statistics.median(ceilings):.2f} (rounds {', '.join(f'{c:.2f}' for c in ceilings)})")
    for name in ("0.5.6 step pool", "0.5.5 whole trains"):
        speedups = [args.num_envs * one / mine for one, mine in zip(us["one env"], us[name], strict=True)]
        wins = ""
        if name == "0.5.6 step pool":
            faster = sum(a < b for a, b in zip(us[name], us["0.5.5 whole trains"], strict=True))
            wins = f"; faster than 0.5.5 in {faster} of {args.rounds} rounds"
        print(f"{args.id}, {name} ({args.num_envs} trains): {statistics.median(us[name]):.0f} us per vector step, "
              f"speedup {statistics.median(speedups):.2f} (rounds {', '.join(f'{s:.2f}' for s in speedups)}){wins}")
    print(f"{args.id}, one env: {statistics.median(us['one env']):.0f} us per step")

    helper_steps: list[int] = []
    run_worker = step_pool.run_worker

    def counted(*a: Any) -> int:
        helper_steps.append(run_worker(*a))
        return helper_steps[-1]

    step_pool.run_worker = counted
    for name in ("0.5.6 step pool", "0.5.5 whole trains"):
        variants[name]._stepper._release_helpers()  # a parked helper reports its steps when it leaves
        helper_steps.clear()
        total, entries = _trace(variants[name], args.steps)
        variants[name]._stepper._release_helpers()
        print(f"\n{name}: timeline of the median vector step ({total:.0f} us), on the calling thread")
        for phase, i, a, b in entries:
            print(f"  env {i} {phase:5s} {a:7.0f} .. {b:7.0f} us")
        if name == "0.5.6 step pool":
            physics = args.steps * sum(len(env._physics_simulators()) * env.frame_skip for env in variants[name].envs)
            print(f"  the helper ran {100 * np.sum(helper_steps) / physics:.0f} % of the physics steps "
                  f"(an even share: {100 * (args.threads - 1) / args.threads:.0f} %)")
    step_pool.run_worker = run_worker
    for venv in variants.values():
        venv.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
