"""Env benchmark: env steps per second of every monorail id and of Gymnasium's HalfCheetah-v5.

    python -m monorail_env.envs.bench [--steps 5000] [--ids MonorailTrain-v0 ...] [--json]

Each env is made with ``gym.make`` (so with Gymnasium's default wrappers), reset with a seed and
stepped with random actions from its seeded action space, in one process on one thread; episodes
that end are reset and the reset time is reported apart. HalfCheetah-v5 is measured in the same
run, as the familiar yardstick. ``--vector N`` also times the threaded vector env
(``envs.vector.ThreadedVectorEnv``, ``gym.make_vec``'s default for the monorail ids) with N trains
(default: one per core) against one env of the same id, in env steps per second over all trains.
``main(argv)`` is the entry point (for ``monorail bench-env``).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import sys
import tempfile
import time
import types
from collections.abc import Iterator, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from . import ENV_IDS

#: The yardstick measured beside the monorail ids.
REFERENCE_ID = "HalfCheetah-v5"
DEFAULT_STEPS = 5000
#: Untimed steps before timing (first-call costs: numba dispatch, caches).
WARMUP_STEPS = 50
#: The ids take turns in this many rounds (a drifting VM then slows them alike).
DEFAULT_ROUNDS = 5


@contextlib.contextmanager
def _quiet_mujoco_warnings() -> Iterator[None]:
    """Keep MuJoCo's C-level warnings (HalfCheetah's XML has a deprecated attribute) off stdout and
    out of the working folder: MuJoCo prints them to stdout and writes MUJOCO_LOG.TXT where it runs."""
    old_cwd = os.getcwd()
    sys.stdout.flush()
    saved = os.dup(1)
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)
        os.dup2(2, 1)
        try:
            yield
        finally:
            sys.stdout.flush()
            os.dup2(saved, 1)
            os.close(saved)
            os.chdir(old_cwd)


def _make(env_id: str, **monorail_kwargs: Any) -> gym.Env:
    """``env_id`` made with ``gym.make``; ``monorail_kwargs`` go to the monorail ids only."""
    if env_id != REFERENCE_ID:
        monorail = env_id in ENV_IDS or env_id.startswith("monorail_env:")
        return gym.make(env_id if ":" in env_id or env_id not in ENV_IDS else f"monorail_env:{env_id}",
                        **(monorail_kwargs if monorail else {}))
    try:
        import imageio  # noqa: F401 - Gymnasium's MuJoCo renderer imports it (for saving videos)
    except ImportError:
        # HalfCheetah needs imageio only to write videos, which the benchmark never does.
        sys.modules.setdefault("imageio", types.ModuleType("imageio"))
    try:
        with _quiet_mujoco_warnings():
            return gym.make(env_id)
    except (ImportError, gym.error.DependencyNotInstalled) as exc:
        raise gym.error.DependencyNotInstalled(
            f"{env_id} (the benchmark's yardstick, Gymnasium's MuJoCo env) cannot be made: {exc}. "
            f"pip install 'monorail-env[bench]' (what Gymnasium's MuJoCo envs import), or leave {env_id} out of --ids"
        ) from exc


def _dim(space: gym.Space) -> int:
    """Numbers in one sample of a Box space (every env here has Box spaces)."""
    assert space.shape is not None
    return int(np.prod(space.shape))


class _TimedEnv:
    """One env stepped with seeded random actions; step and reset time kept apart."""

    def __init__(self, env_id: str, seed: int, **monorail_kwargs: Any) -> None:
        t0 = time.perf_counter()
        self.env_id, self.env = env_id, _make(env_id, **monorail_kwargs)
        self.make_s = time.perf_counter() - t0
        self.env.action_space.seed(seed)
        t0 = time.perf_counter()
        self.env.reset(seed=seed)
        self.first_reset_s = time.perf_counter() - t0
        self.steps, self.step_s, self.reset_s, self.resets = 0, 0.0, 0.0, 0
        for _ in range(WARMUP_STEPS):
            _, _, terminated, truncated, _ = self.env.step(self.env.action_space.sample())
            if terminated or truncated:
                self.env.reset()

    def run(self, steps: int) -> None:
        env, clock = self.env, time.perf_counter
        for _ in range(steps):
            action = env.action_space.sample()
            t = clock()
            _, _, terminated, truncated, _ = env.step(action)
            self.step_s += clock() - t
            if terminated or truncated:
                t = clock()
                env.reset()
                self.reset_s += clock() - t
                self.resets += 1
        self.steps += steps

    def result(self) -> dict[str, Any]:
        env, steps = self.env, self.steps
        dt = float(env.unwrapped.dt)  # type: ignore[attr-defined]  # every id here is a MonorailTrainEnv
        result = {
            "id": self.env_id, "steps": steps, "env_steps_per_s": steps / self.step_s,
            "env_steps_per_s_with_resets": steps / (self.step_s + self.reset_s), "resets": self.resets,
            "mean_reset_s": (self.reset_s / self.resets) if self.resets else self.first_reset_s,
            "make_s": self.make_s, "dt_s": dt, "real_time_factor": dt * steps / self.step_s,
            "obs_dim": _dim(env.observation_space), "act_dim": _dim(env.action_space),
        }
        env.close()
        return result


def _round_sizes(steps: int, rounds: int) -> list[int]:
    """Steps in each of ``rounds`` rounds, together ``steps`` (the first rounds take the remainder)."""
    if steps < 1:
        raise ValueError(f"steps = {steps!r}: must be >= 1")
    if rounds < 1 or rounds > steps:
        raise ValueError(f"rounds = {rounds!r}: must be in 1..steps ({steps})")
    return [steps // rounds + (1 if r < steps % rounds else 0) for r in range(rounds)]


def bench_envs(env_ids: Sequence[str], steps: int = DEFAULT_STEPS, seed: int = 0,
               rounds: int = DEFAULT_ROUNDS, **monorail_kwargs: Any) -> list[dict[str, Any]]:
    """Env steps/s of each id with random actions (step time only, and with the resets included).

    The ids take turns: ``rounds`` rounds of ``steps / rounds`` steps each, so that a machine whose
    speed drifts during the run (a shared VM) slows every id alike and their ratios hold."""
    blocks = _round_sizes(steps, rounds)
    timed = [_TimedEnv(env_id, seed, **monorail_kwargs) for env_id in env_ids]
    for block in blocks:
        for t in timed:
            t.run(block)
    return [t.result() for t in timed]


def bench_env(env_id: str, steps: int = DEFAULT_STEPS, seed: int = 0) -> dict[str, Any]:
    """Env steps/s of one id (see ``bench_envs``)."""
    return bench_envs([env_id], steps, seed, rounds=1)[0]


def _physics_ceiling(simulators: Sequence[Any], stepper: Any, physics_steps: int,
                     steps_per_call: int | None = None) -> tuple[float, float]:
    """Seconds for one simulator's ``physics_steps`` alone, and for every simulator's at once on
    ``stepper``'s threads with no Python between the steps: their ratio is what these cores give
    this physics (a vector env can pass it: its Python overlaps the other threads' physics, where
    one env runs its Python after its physics). ``steps_per_call`` (a vector env's ``frame_skip``):
    the simulators go through the step pool that many steps at a time, as the vector env's physics
    does (``TrainStepper.step_simulators``); None: one whole call per simulator, dealt out to the
    pool's threads in turn (``TrainStepper.map``)."""
    for sim in simulators:
        sim.reset(seed=0)
    t0 = time.perf_counter()
    simulators[0].step(physics_steps)
    alone = time.perf_counter() - t0
    for sim in simulators:
        sim.reset(seed=0)
    t0 = time.perf_counter()
    if steps_per_call is None or stepper.num_threads == 1:
        stepper.map(lambda i: simulators[i].step(physics_steps))
    else:
        for _ in range(physics_steps // steps_per_call):
            stepper.step_simulators(simulators, steps_per_call)
        if physics_steps % steps_per_call:
            stepper.step_simulators(simulators, physics_steps % steps_per_call)
    return alone, time.perf_counter() - t0


def bench_vector(env_id: str, num_envs: int, steps: int = DEFAULT_STEPS, seed: int = 0,
                 rounds: int = DEFAULT_ROUNDS, num_threads: int | None = None,
                 **monorail_kwargs: Any) -> dict[str, Any]:
    """Env steps/s (summed over the trains) of ``num_envs`` trains in the threaded vector env, and of a
    one-env vector of the same id (the same overheads), each train ``steps`` steps with its autoresets
    (the settling of a new episode included, as in training); and ``num_envs`` bare simulators of
    the same scenario, without an env around them, one alone and all on the vector env's threads
    (``_physics_ceiling``): what the machine gave the physics alone in this run. The
    three take turns over ``rounds`` rounds, and each ratio is the median of the rounds' ratios
    (a shared VM's speed, and what its cores give in parallel, drift within a minute).
    ``num_threads``: the vector env's threads (default: one per train, at most one per core)."""
    from ..physics.simulator import TrainSimulator
    from .vector import make_threaded_vector_env

    if num_envs < 1:
        raise ValueError(f"num_envs = {num_envs!r}: must be >= 1")
    blocks = _round_sizes(steps, rounds)
    name = env_id.split(":")[-1]
    specs = __import__("monorail_env.envs", fromlist=["ENV_SPECS"]).ENV_SPECS
    if name not in specs:  # a line id builds its own class, and its simulators their own beam
        raise ValueError(f"env_id = {env_id!r}: the vector benchmark times the MonorailTrainEnv ids {list(specs)}")
    kwargs = specs[name]
    venvs = {n: make_threaded_vector_env(num_envs=n, num_threads=None if n == 1 else num_threads, **kwargs,
                                         **monorail_kwargs) for n in (1, num_envs)}
    for venv in venvs.values():
        venv.action_space.seed(seed)
        venv.reset(seed=seed)
        for _ in range(WARMUP_STEPS):
            venv.step(venv.action_space.sample())
    many = venvs[num_envs]
    first: Any = many.envs[0].unwrapped  # a MonorailTrainEnv
    simulators = [TrainSimulator(first._sim.scenario, first._sim.vehicle) for _ in range(num_envs)]
    elapsed: dict[int, float] = dict.fromkeys(venvs, 0.0)
    ratios, ceilings = [], []
    for block in blocks:
        took = {}
        for n, venv in venvs.items():
            actions = [venv.action_space.sample() for _ in range(block)]  # drawn untimed, as bench_envs does
            t0 = time.perf_counter()
            for action in actions:  # every train the same steps, so the same autoresets, in both
                venv.step(action)
            took[n] = time.perf_counter() - t0
            elapsed[n] += took[n]
        ratios.append(num_envs * took[1] / took[num_envs])
        alone, together = _physics_ceiling(simulators, many._stepper, block * first.frame_skip, first.frame_skip)
        ceilings.append(num_envs * alone / together)
    threads = many.num_threads
    for venv in venvs.values():
        venv.close()
    speedup, ceiling = statistics.median(ratios), statistics.median(ceilings)
    return {"id": name, "num_envs": num_envs, "threads": threads, "rounds": rounds,
            "env_steps_per_s": num_envs * steps / elapsed[num_envs], "one_env_steps_per_s": steps / elapsed[1],
            "speedup": speedup, "speedup_rounds": ratios, "physics_ceiling": ceiling,
            "physics_ceiling_rounds": ceilings, "fraction_of_ceiling": speedup / ceiling}


def _hardware() -> dict[str, Any]:
    from ..machine import hardware

    return hardware()


def main(argv: Sequence[str] | None = None) -> int:
    """Print env steps/s for each id and for HalfCheetah-v5 (``--json`` for machine-readable output)."""
    parser = argparse.ArgumentParser(prog="monorail bench-env", description=__doc__.split("\n\n")[0].replace("``", ""))
    parser.add_argument("--ids", nargs="+", default=[*ENV_IDS, REFERENCE_ID],
                        help=f"env ids to time (default: every monorail id and {REFERENCE_ID})")
    parser.add_argument("--steps", type=int, default=DEFAULT_STEPS, help="timed env steps per id")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rounds", type=int, default=DEFAULT_ROUNDS,
                        help="the ids take turns in this many rounds of steps/rounds steps")
    parser.add_argument("--vector", type=int, nargs="?", const=os.cpu_count() or 1, default=None, metavar="N",
                        help="also time the threaded vector env with N trains (default N: one per core)")
    parser.add_argument("--vector-ids", nargs="+", default=["MonorailTrain-v0", "MonorailTrain-v1"],
                        help="ids for --vector")
    parser.add_argument("--info-level", choices=("full", "minimal"), default="full",
                        help="the monorail ids' info_level (minimal: what a training loop reads)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error(f"--steps {args.steps}: must be >= 1")
    if not 1 <= args.rounds <= args.steps:
        parser.error(f"--rounds {args.rounds}: must be in 1..--steps ({args.steps})")
    if args.vector is not None and args.vector < 1:
        parser.error(f"--vector {args.vector}: must be >= 1")
    from . import ENV_SPECS

    for vid in args.vector_ids if args.vector is not None else []:
        if vid.split(":")[-1] not in ENV_SPECS:  # e.g. a line id: its own class and beam
            parser.error(f"--vector-ids {vid!r}: the vector benchmark times the MonorailTrainEnv ids {list(ENV_SPECS)}")
    import monorail_env  # noqa: F401 - registers the ids

    extra = {"info_level": args.info_level}
    results = bench_envs(args.ids, args.steps, args.seed, args.rounds, **extra)
    vector = ([bench_vector(i, args.vector, args.steps, args.seed, args.rounds, **extra) for i in args.vector_ids]
              if args.vector is not None else [])
    if args.json:
        print(json.dumps({"hardware": _hardware(), "info_level": args.info_level, "results": results, "vector": vector},
                         indent=2))
        return 0
    hw = _hardware()
    print(f"{hw['cpu']}, python {hw['python']}, mujoco {hw['mujoco']}; one process, random actions, "
          f"{args.steps} steps each, the ids in turn over {args.rounds} rounds; info_level {args.info_level}")
    header = f"{'id':<24} {'obs':>4} {'act':>4} {'dt ms':>6} {'steps/s':>9} {'w/ resets':>9} {'x real time':>11}"
    print(header)
    print("-" * len(header))
    for r in results:
        print(f"{r['id']:<24} {r['obs_dim']:>4} {r['act_dim']:>4} {1e3 * r['dt_s']:>6.1f} "
              f"{r['env_steps_per_s']:>9.0f} {r['env_steps_per_s_with_resets']:>9.0f} {r['real_time_factor']:>11.1f}")
    ref = next((r for r in results if r["id"] == REFERENCE_ID), None)
    if ref is not None:
        for r in results:
            if r["id"] != REFERENCE_ID:
                print(f"{r['id']}: {r['env_steps_per_s'] / ref['env_steps_per_s']:.2f} x {REFERENCE_ID}")
    for v in vector:
        print(f"{v['id']}, threaded vector env, {v['num_envs']} trains on {v['threads']} threads: "
              f"{v['env_steps_per_s']:.0f} env steps/s against {v['one_env_steps_per_s']:.0f} for one env over the "
              f"run; the median of the rounds' ratios {v['speedup']:.2f} x; each env's train, its bare physics "
              f"on the same threads: {v['physics_ceiling']:.2f} x alone (what the cores gave the physics alone "
              f"in this run, median of the rounds; the env {100 * v['fraction_of_ceiling']:.0f} % of it)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
