"""Time the force kernel alone (``compute_forces``) on a fixed four-car state, without MuJoCo.

    python experiments/kernel_timing.py                      # about 30 s
    python experiments/kernel_timing.py --sensors            # the ride filters' share, in one process
    python experiments/kernel_timing.py --coupler-variants   # whole steps: stiff joints under "auto"
    PYTHONPATH=<other checkout> python experiments/kernel_timing.py   # the same on another version

``monorail bench`` times whole physics steps; this isolates the kernel, so that two versions of it
can be compared on a VM whose speed drifts (run the two alternately, several times, and compare
the minima: the minimum of many short repeats is the least disturbed by other load). The state is
the four-car train after 300 steps at 80 km/h on the class A beam; calling the kernel repeatedly
on it advances only its internal states (tyre spins, ride filters), which does not change its cost.
"""

from __future__ import annotations

import argparse
import statistics
import time

from monorail_env.bench import _timed, bench_scenario, bench_simulator
from monorail_env.config import load_vehicle
from monorail_env.physics import kernel as K
from monorail_env.physics.simulator import TrainSimulator

#: Vehicle overrides timed by --coupler-variants: the default, its soft joints stepped implicitly,
#: and joints stiff enough to need the implicit step at 1 ms (docs/fidelity.md §2.2).
COUPLER_VARIANTS = {
    "default (1e4 N m/rad, explicit)": {},
    "1e4 N m/rad, implicit": {"coupler": {"joint_rotation_update": "implicit"}},
    "1e7 N m/rad, auto": {"coupler": {"joint_rotational_stiffness_Nmprad": 1e7, "joint_rotation_update": "auto"}},
}


def _coupler_variants(scenario, repeats: int, steps: int) -> int:
    """Whole physics steps (MuJoCo and the kernel) of each variant, the variants in turn."""
    sims = {}
    for name, overrides in COUPLER_VARIANTS.items():
        sims[name] = TrainSimulator(scenario, load_vehicle(overrides=overrides))
        sims[name].step(200)
    samples: dict[str, list[float]] = {name: [] for name in sims}
    for _ in range(repeats):
        for name, sim in sims.items():
            samples[name].append(_timed(sim.step, steps) * 1e6)
    base = samples[next(iter(sims))]
    for name, got in samples.items():
        ratio = statistics.median(a / b for a, b in zip(got, base, strict=True))
        print(f"{name:34s} median {statistics.median(got):7.2f} us per step, {ratio:.3f} x the default "
              f"(median of {repeats} alternating rounds of {steps} steps)")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0].replace("``", ""))
    parser.add_argument("--repeats", type=int, default=200, help="timed repeats (min, p10, median reported)")
    parser.add_argument("--calls", type=int, default=200, help="kernel calls per repeat")
    parser.add_argument("--sensors", action="store_true",
                        help="alternate repeats with the ride filters on and off (GP_SENSORS_ON)")
    parser.add_argument("--coupler-variants", action="store_true",
                        help="time whole physics steps of COUPLER_VARIANTS in turn instead (repeats x calls steps)")
    args = parser.parse_args(argv)
    for name in ("repeats", "calls"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} = {getattr(args, name)}: must be >= 1")
    if args.coupler_variants:
        return _coupler_variants(bench_scenario(), args.repeats, args.calls)
    sim = bench_simulator(warm_steps=300)
    arrays = list(sim.kernel_arrays())
    K.compute_forces(*arrays)
    settings = {"": sim.gp[K.GP_SENSORS_ON]}
    if args.sensors:
        settings = {" (ride filters on)": sim.gp[K.GP_SENSORS_ON], " (ride filters off)": 0.0}
    samples: dict[str, list[float]] = {label: [] for label in settings}
    for _ in range(args.repeats):
        for label, flag in settings.items():
            sim.gp[K.GP_SENSORS_ON] = flag
            t0 = time.perf_counter()
            for _ in range(args.calls):
                K.compute_forces(*arrays)
            samples[label].append((time.perf_counter() - t0) / args.calls * 1e6)
    for label, got in samples.items():
        got.sort()
        print(f"force kernel, four-car train{label}: min {got[0]:.2f} us, p10 {got[len(got) // 10]:.2f} us, "
              f"median {got[len(got) // 2]:.2f} us per call ({args.repeats} x {args.calls} calls)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
