"""The force kernel's sections timed apart on a fixed four-car state, each called in a compiled
loop (no dispatch per call): the tyres, the bushings with the coupler joints' implicit pass, the
dampers, the ride filters, the bogies' beam frames with the final flush, and the whole kernel.

    python experiments/kernel_sections.py [--repeats 15] [--calls 2000]

The state is the four-car train after 300 steps at 80 km/h on the class A beam (as in
kernel_timing.py); calling a section repeatedly advances only its internal states, which does
not change its cost. The sections' medians need not add up to the whole (the speed controller
and the cars' positions are not timed apart).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numba as nb

from monorail_env.bench import bench_simulator
from monorail_env.physics import kernel as K


@nb.njit(fastmath=True, error_model="numpy")
def _whole(n, a):
    for _ in range(n):
        K.compute_forces(*a)


@nb.njit(fastmath=True, error_model="numpy")
def _tyres(n, a):
    xpos, xmat, xipos, qvel, qfrc, tyre_i, tyre_f, bogie_i = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
    gp, frames, profiles, scratch, tyre_out, car_out, wrench = a[14], a[15], a[16], a[17], a[18], a[21], a[27]
    for _ in range(n):
        K._tyres(xpos, xmat, xipos, qvel, qfrc, tyre_i, tyre_f, bogie_i, gp, frames, profiles, scratch, tyre_out,
                 car_out, wrench, gp[K.GP_TRACK_DS], gp[K.GP_PROF_DS], gp[K.GP_HALF_WIDTH], gp[K.GP_SLIP_FLOOR],
                 gp[K.GP_DT], 1.0)


@nb.njit(fastmath=True, error_model="numpy")
def _bushings(n, a):
    xpos, xmat, qvel, bush_i, bush_f, gp, bush_out, wrench = a[0], a[1], a[3], a[9], a[10], a[14], a[19], a[27]
    for _ in range(n):
        K._bushings(xpos, xmat, qvel, bush_i, bush_f, bush_out, wrench)
        K._implicit_bar_joints(xmat, qvel, bush_i, bush_f, wrench, gp[K.GP_DT])


@nb.njit(fastmath=True, error_model="numpy")
def _dampers(n, a):
    xpos, xmat, qvel, damp_i, damp_f, damp_cmd, gp, damp_out, wrench = (a[0], a[1], a[3], a[11], a[12], a[13], a[14],
                                                                        a[20], a[27])
    for _ in range(n):
        K._dampers(xpos, xmat, qvel, damp_i, damp_f, damp_cmd, damp_out, wrench, gp[K.GP_DT])


@nb.njit(fastmath=True, error_model="numpy")
def _ride_filters(n, a):
    xmat, qvel, car_i, gp, qacc, sens, sos, filt, acc = a[1], a[3], a[8], a[14], a[22], a[23], a[24], a[25], a[26]
    for _ in range(n):
        K._ride_sensors(xmat, qvel, qacc, car_i, sens, sos, filt, acc, gp[K.GP_DT], gp[K.GP_GRAVITY],
                        gp[K.GP_VELOCITY_TAU])


@nb.njit(fastmath=True, error_model="numpy")
def _bogies_and_flush(n, a):
    xpos, xmat, qvel, qfrc, bogie_i, gp, frames, scratch, wrench, free_i = (a[0], a[1], a[3], a[4], a[7], a[14], a[15],
                                                                            a[17], a[27], a[28])
    for _ in range(n):
        K._bogies(xpos, xmat, qvel, bogie_i, frames, gp[K.GP_TRACK_DS], scratch)
        K._flush(qfrc, xmat, wrench, free_i)


SECTIONS = {"whole kernel": _whole, "tyres": _tyres, "bushings + coupler joints": _bushings, "dampers": _dampers,
            "ride filters": _ride_filters, "bogie frames + flush": _bogies_and_flush}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--calls", type=int, default=2000)
    args = parser.parse_args(argv)
    arrays = bench_simulator(warm_steps=300).kernel_arrays()
    for fn in SECTIONS.values():
        fn(2, arrays)  # compile
    samples: dict[str, list[float]] = {name: [] for name in SECTIONS}
    for _ in range(args.repeats):  # the sections in turn
        for name, fn in SECTIONS.items():
            t0 = time.perf_counter()
            fn(args.calls, arrays)
            samples[name].append((time.perf_counter() - t0) / args.calls * 1e6)
    whole = statistics.median(samples["whole kernel"])
    for name, us in samples.items():
        med = statistics.median(us)
        print(f"{name:28s} median {med:6.2f} us per call ({100 * med / whole:3.0f} % of the whole), min {min(us):6.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
