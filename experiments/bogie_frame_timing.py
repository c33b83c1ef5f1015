"""The kernel-spin bogie's MuJoCo frame at its centre of mass (0.5.7) against the layout's origin
(0.5.6), timed in turn in one process: the four-car step with every force, and each model's bare
``mj_step`` (the 15-body skeleton).

    python experiments/bogie_frame_timing.py [--rounds 9] [--steps 3000]

With the frame at the centre of mass on principal axes every body of the skeleton is one of
MuJoCo's "simple" bodies (a diagonal mass matrix), which ``mj_crb``, ``mj_factorM`` and the
solves skip; the physics is the same rigid body (tests/physics/test_assembly.py). The 0.5.6
representation is built by putting the layout origin back for the bogies, as that test does.
Both start from ``monorail_env.bench``'s state (80 km/h on the class A beam after its warm steps).
"""

from __future__ import annotations

import argparse
import statistics
import time

import mujoco
import numpy as np

from monorail_env.bench import BENCH_WARM_STEPS, bench_scenario
from monorail_env.physics import assembly, callback, simulator
from monorail_env.physics.simulator import TrainSimulator

LAYOUT_ORIGIN, CENTRE_OF_MASS = "0.5.6 layout origin", "0.5.7 centre of mass"


def _at_layout_origin(bogie, spin_in_kernel: bool) -> np.ndarray:  # noqa: ARG001 - same signature
    return np.zeros(3)


def make(layout_origin: bool) -> tuple[TrainSimulator, mujoco.MjData]:
    """The bench train in one representation, warmed up, and a bare copy of its MuJoCo state."""
    saved = assembly.bogie_body_origin_m, simulator.bogie_body_origin_m
    if layout_origin:
        assembly.bogie_body_origin_m = simulator.bogie_body_origin_m = _at_layout_origin
    try:
        sim = TrainSimulator(bench_scenario(4, "kernel"))
    finally:
        assembly.bogie_body_origin_m, simulator.bogie_body_origin_m = saved
    sim.step(BENCH_WARM_STEPS)
    bare = mujoco.MjData(sim.model)
    bare.qpos[:] = sim.data.qpos
    bare.qvel[:] = sim.data.qvel
    return sim, bare


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=9)
    parser.add_argument("--steps", type=int, default=3000)
    args = parser.parse_args(argv)
    sims = {LAYOUT_ORIGIN: make(True), CENTRE_OF_MASS: make(False)}
    full: dict[str, list[float]] = {name: [] for name in sims}
    skeleton: dict[str, list[float]] = {name: [] for name in sims}
    for r in range(args.rounds):  # the two in turn, in the reverse order every other round
        for name in (list(sims) if r % 2 == 0 else list(reversed(sims))):
            sim, bare = sims[name]
            t0 = time.perf_counter()
            sim.step(args.steps)
            full[name].append((time.perf_counter() - t0) / args.steps * 1e6)
            mujoco.set_mjcb_control(None)
            try:
                t0 = time.perf_counter()
                mujoco.mj_step(sim.model, bare, nstep=args.steps)
                skeleton[name].append((time.perf_counter() - t0) / args.steps * 1e6)
            finally:
                callback.install()
    for name in sims:
        ratio = statistics.median(a / b for a, b in zip(full[name], skeleton[name], strict=True))
        print(f"{name:22s} step {statistics.median(full[name]):6.2f} us, bare skeleton "
              f"{statistics.median(skeleton[name]):6.2f} us, step / skeleton {ratio:.2f}")
    per_round = [b / a for a, b in zip(full[LAYOUT_ORIGIN], full[CENTRE_OF_MASS], strict=True)]
    print(f"step 0.5.7 / 0.5.6 per round: {', '.join(f'{x:.3f}' for x in per_round)} "
          f"(median {statistics.median(per_round):.3f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
