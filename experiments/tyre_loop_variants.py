"""The kernel's tyre loop rewritten five ways and timed against it: the experiment behind
docs/scaling.md's "Specialising the tyre loop and taking libm out of it (0.5.8)" (not merged).

    python experiments/tyre_loop_variants.py [--repeats 41] [--calls 500] [--whole]

Each variant is ``physics/kernel.py``'s own source with a few lines replaced (``VARIANTS``), loaded
as a separate module and compiled without numba's disk cache; a replacement that no longer applies
stops the script, naming it. The variants:

- ``spin flag constant``: the loop compiled for ``tyre_spin="kernel"`` only (the branches on the
  formulation fold away).
- ``per-kind passes``: that, and two passes, the running tyres and then the side tyres, each
  compiled for its kind (the branches on the kind fold away; the forces reach each bogie in another
  order, so the outputs move at the rounding level).
- ``rolling directions by series``: the normalisation 1 / sqrt(1 - h^2) of the rolling direction
  (h: the bogie's x axis along the contact normal, about 1e-3) as 1 + h^2/2 + 3h^4/8 where h^2 <
  1e-6 (error below 1e-18): no square root and no division on the station's path.
- ``no libm calls`` and ``per-kind passes, no libm calls``: timing only, not the physics. The calls
  into the C library on branches that this state never takes (run-out's cosine and sine, the
  arctangent of a slip angle past 0.05, the tanh of the friction saturation and of the rolling
  resistance's sign) replaced by arithmetic stand-ins, to measure what their presence costs: a call
  clobbers every floating-point register, and the register allocator then keeps the loop's values
  on the stack.

With ``--whole`` the whole kernel (``compute_forces``) is timed instead, with the rewrites
together (``WHOLE_KERNEL_VARIANTS``): the physics-preserving ones, and those with the dampers'
MR calls replaced by stand-ins as well.

The state is kernel_sections.py's (the four-car train after 300 steps at 80 km/h on the class A
beam); the loops are timed in turn, each in a compiled loop, the ratios the median of the
per-round ratios to the kernel's loop. The physics-preserving variants are checked against the
kernel (tyre outputs and bogie wrenches to 1e-12 of their scale).
"""

from __future__ import annotations

import argparse
import inspect
import statistics
import sys
import time
import types

import numba as nb
import numpy as np

from monorail_env.bench import bench_simulator
from monorail_env.physics import kernel as K

_SPIN_CONSTANT = [("    spin_in_kernel = gp[GP_SPIN_IN_KERNEL] > 0.0\n    for t in range(tyre_i.shape[0]):\n",
                   "    spin_in_kernel = True\n    for t in range(tyre_i.shape[0]):\n")]
_PER_KIND = [  # the loop becomes _tyre_pass(..., running); _tyres calls it for each kind
    ("def _tyres(xpos, xmat, xipos, qvel, qfrc, tyre_i, tyre_f, bogie_i, gp, frames, profiles, scratch, tyre_out,\n"
     "           car_out, wrench, track_ds, prof_ds, half_w, v_floor, dt, gain):\n",
     "def _tyre_pass(xpos, xmat, xipos, qvel, qfrc, tyre_i, tyre_f, bogie_i, gp, frames, profiles, scratch, tyre_out,\n"
     "               car_out, wrench, track_ds, prof_ds, half_w, v_floor, dt, gain, running):\n"),
    ("        kind = tyre_i[t, TI_KIND]\n",
     "        if (tyre_i[t, TI_KIND] == RUNNING) != running:\n            continue\n"),
    ("kind == RUNNING", "running"),
    ("@nb.njit(inline=\"always\", fastmath=True, error_model=\"numpy\")\ndef _bushings(",
     "@nb.njit(inline=\"always\", fastmath=True, error_model=\"numpy\")\n"
     "def _tyres(xpos, xmat, xipos, qvel, qfrc, tyre_i, tyre_f, bogie_i, gp, frames, profiles, scratch, tyre_out,\n"
     "           car_out, wrench, track_ds, prof_ds, half_w, v_floor, dt, gain):\n"
     "    _tyre_pass(xpos, xmat, xipos, qvel, qfrc, tyre_i, tyre_f, bogie_i, gp, frames, profiles, scratch, tyre_out,\n"
     "               car_out, wrench, track_ds, prof_ds, half_w, v_floor, dt, gain, True)\n"
     "    _tyre_pass(xpos, xmat, xipos, qvel, qfrc, tyre_i, tyre_f, bogie_i, gp, frames, profiles, scratch, tyre_out,\n"
     "               car_out, wrench, track_ds, prof_ds, half_w, v_floor, dt, gain, False)\n\n\n"
     "@nb.njit(inline=\"always\", fastmath=True, error_model=\"numpy\")\ndef _bushings("),
]
_SERIES = [("    inv = 1.0 / math.sqrt(ex * ex + ey * ey + ez * ez)\n",
            "    h2 = hn * hn\n    if h2 < 1e-6:\n        inv = 1.0 + h2 * (0.5 + 0.375 * h2)\n"
            "    else:\n        inv = 1.0 / math.sqrt(ex * ex + ey * ey + ez * ez)\n")]
_NO_CALLS = [  # stand-ins: timing only
    ("        alpha = math.atan(tan_alpha)", "        alpha = tan_alpha * 0.9"),
    ("        scale = math.tanh(ratio) / ratio", "        scale = 0.9 / ratio"),
    ("        sign_w = math.tanh(wr) if abs(wr) < 20.0", "        sign_w = wr * 0.05 if abs(wr) < 20.0"),
    ("        e, e_rate = _runout(row, s_t / r_roll, s_dot / r_roll, n_harmonics)",
     "        e, e_rate = s_t * 1e-9, s_dot * 1e-9"),
]
_NO_MR_CALLS = [  # stand-ins: timing only (the dampers' MR branches, never taken with passive dampers)
    ("(1.0 - math.exp(-current / i0)) / (1.0 - math.exp(-imax / i0))", "(current / i0) / (imax / i0)"),
    ("fc * math.tanh(abs(v) / v0)", "fc * (abs(v) / v0)"),
]
#: name: (replacements, whether the variant keeps the physics)
VARIANTS: dict[str, tuple[list[tuple[str, str]], bool]] = {
    "spin flag constant": (_SPIN_CONSTANT, True),
    "per-kind passes": (_SPIN_CONSTANT + _PER_KIND, True),
    "rolling directions by series": (_SERIES, True),
    "no libm calls": (_NO_CALLS, False),
    "per-kind passes, no libm calls": (_SPIN_CONSTANT + _PER_KIND + _NO_CALLS, False),
}
_BUSHING_CLASSES = [  # two passes: the plain rows (no gap, draft gear or rotational element), then the rest
    ("def _bushings(xpos, xmat, qvel, bush_i, bush_f, bush_out, wrench):\n",
     "def _bushing_pass(xpos, xmat, qvel, bush_i, bush_f, bush_out, wrench, plain):\n"),
    ("        p = bush_f[e]\n        ma = xmat[a]\n",
     "        p = bush_f[e]\n"
     "        if (p[BF_KGAP] == 0.0 and p[BF_KGAP + 1] == 0.0 and p[BF_KGAP + 2] == 0.0 and p[BF_DRAFT_ON] <= 0.0\n"
     "                and p[BF_KROT] == 0.0 and p[BF_KROT + 1] == 0.0 and p[BF_KROT + 2] == 0.0 and p[BF_CROT] == 0.0\n"
     "                and p[BF_CROT + 1] == 0.0 and p[BF_CROT + 2] == 0.0) != plain:\n"
     "            continue\n"
     "        ma = xmat[a]\n"),
    ("            if kg > 0.0 and abs(d3[k]) > gap:", "            if not plain and kg > 0.0 and abs(d3[k]) > gap:"),
    ("            if k == 0 and p[BF_DRAFT_ON] > 0.0:",
     "            if not plain and k == 0 and p[BF_DRAFT_ON] > 0.0:"),
    ("        if bush_i[e, BU_PARTNER] < 0 and (p[BF_KROT] > 0.0",
     "        if not plain and bush_i[e, BU_PARTNER] < 0 and (p[BF_KROT] > 0.0"),
    ("@nb.njit(inline=\"always\", fastmath=True, error_model=\"numpy\")\ndef _relative_rotation(",
     "@nb.njit(inline=\"always\", fastmath=True, error_model=\"numpy\")\n"
     "def _bushings(xpos, xmat, qvel, bush_i, bush_f, bush_out, wrench):\n"
     "    _bushing_pass(xpos, xmat, qvel, bush_i, bush_f, bush_out, wrench, True)\n"
     "    _bushing_pass(xpos, xmat, qvel, bush_i, bush_f, bush_out, wrench, False)\n\n\n"
     "@nb.njit(inline=\"always\", fastmath=True, error_model=\"numpy\")\ndef _relative_rotation("),
]
_DAMPER_MODES = [  # two passes: the passive dampers, then the MR ones
    ("def _dampers(xpos, xmat, qvel, damp_i, damp_f, damp_cmd, damp_out, wrench, dt):\n",
     "def _damper_pass(xpos, xmat, qvel, damp_i, damp_f, damp_cmd, damp_out, wrench, dt, passive):\n"),
    ("        p = damp_f[e]\n        ma = xmat[a]\n",
     "        p = damp_f[e]\n        if (damp_i[e, DI_MODE] == MODE_PASSIVE) != passive:\n            continue\n"
     "        ma = xmat[a]\n"),
    ("        if mode == MODE_PASSIVE:\n", "        if passive:\n"),
    ("\n\n#: The kernel's arrays in compute_forces' argument order",
     "\n\n@nb.njit(inline=\"always\", fastmath=True, error_model=\"numpy\")\n"
     "def _dampers(xpos, xmat, qvel, damp_i, damp_f, damp_cmd, damp_out, wrench, dt):\n"
     "    _damper_pass(xpos, xmat, qvel, damp_i, damp_f, damp_cmd, damp_out, wrench, dt, True)\n"
     "    _damper_pass(xpos, xmat, qvel, damp_i, damp_f, damp_cmd, damp_out, wrench, dt, False)\n"
     "\n\n#: The kernel's arrays in compute_forces' argument order"),
]
_BEST_TYRES = _SPIN_CONSTANT + _PER_KIND + _SERIES  # the tyre loop's physics-preserving rewrites together
_WITH_CLASSES = _BEST_TYRES + _BUSHING_CLASSES + _DAMPER_MODES
_STAND_INS = _NO_CALLS + _NO_MR_CALLS
#: The whole kernel (``compute_forces``) with the tyre loop's rewrites together (``--whole``).
WHOLE_KERNEL_VARIANTS: dict[str, tuple[list[tuple[str, str]], bool]] = {
    "per-kind passes and series": (_BEST_TYRES, True),
    "that, and no libm calls in tyres or dampers (timing only)": (_BEST_TYRES + _STAND_INS, False),
    "per-kind, series, per-class bushings, per-mode dampers": (_WITH_CLASSES, True),
    "that, and no libm calls (timing only)": (_WITH_CLASSES + _STAND_INS, False),
}


def kernel_variant(name: str, replacements: list[tuple[str, str]]) -> types.ModuleType:
    """physics/kernel.py with ``replacements`` applied, as a module of its own (no disk cache)."""
    source = inspect.getsource(K)
    for old, new in [("from .compile_cache import", "from monorail_env.physics.compile_cache import"),
                     ("from ..", "from monorail_env."), ("cache=True, ", ""), ("cache=True", "")]:
        source = source.replace(old, new)
    for old, new in replacements:
        if old not in source:
            raise SystemExit(f"variant {name!r}: the kernel no longer has {old.strip()[:70]!r}")
        source = source.replace(old, new)
    module = types.ModuleType(f"tyre_loop_variant_{abs(hash(name))}")
    sys.modules[module.__name__] = module
    exec(compile(source, f"<kernel variant {name}>", "exec"), module.__dict__)
    return module


def timed_loop(module: types.ModuleType):
    """``module._tyres`` called n times in a compiled loop, as kernel_sections.py calls the kernel's."""
    tyres = module._tyres

    @nb.njit(fastmath=True, error_model="numpy")
    def loop(n, a):
        xpos, xmat, xipos, qvel, qfrc, tyre_i, tyre_f, bogie_i = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
        gp, frames, profiles, scratch, tyre_out, car_out, wrench = a[14], a[15], a[16], a[17], a[18], a[21], a[27]
        for _ in range(n):
            tyres(xpos, xmat, xipos, qvel, qfrc, tyre_i, tyre_f, bogie_i, gp, frames, profiles, scratch, tyre_out,
                  car_out, wrench, gp[K.GP_TRACK_DS], gp[K.GP_PROF_DS], gp[K.GP_HALF_WIDTH], gp[K.GP_SLIP_FLOOR],
                  gp[K.GP_DT], 1.0)

    return loop


def timed_kernel(module: types.ModuleType):
    """``module.compute_forces`` called n times in a compiled loop."""
    compute_forces = module.compute_forces

    @nb.njit(fastmath=True, error_model="numpy")
    def loop(n, a):
        for _ in range(n):
            compute_forces(*a)

    return loop


def gap_to_kernel(loop, reference, arrays: tuple[np.ndarray, ...]) -> float:
    """One call of each from the same state: the largest gap in tyre outputs, wrenches and generalized
    forces over their scale."""
    qfrc, tyre_out, wrench = arrays[4], arrays[18], arrays[27]
    states = [x.copy() for x in arrays]
    results = []
    for run in (reference, loop):
        for x, x0 in zip(arrays, states, strict=True):
            x[:] = x0
        wrench[:] = 0.0
        run(1, arrays)
        results.append(np.concatenate([tyre_out.ravel(), wrench.ravel(), qfrc.ravel()]))
    return float(np.max(np.abs(results[0] - results[1])) / np.max(np.abs(results[0])))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=41)
    parser.add_argument("--calls", type=int, default=500)
    parser.add_argument("--whole", action="store_true",
                        help="time the whole kernel with the rewrites together, not the tyre loop alone")
    args = parser.parse_args(argv)
    arrays = bench_simulator(warm_steps=300).kernel_arrays()
    if arrays[14][K.GP_SPIN_IN_KERNEL] <= 0.0:
        raise SystemExit("the bench train must have its tyre spins in the kernel")
    variants, timed, reference = ((WHOLE_KERNEL_VARIANTS, timed_kernel, "kernel.compute_forces") if args.whole
                                  else (VARIANTS, timed_loop, "kernel._tyres"))
    loops = {reference: timed(K)}
    for name, (replacements, _) in variants.items():
        loops[name] = timed(kernel_variant(name, replacements))
    own = {name: tuple(x.copy() for x in arrays) for name in loops}  # each loop advances its own states
    for name, loop in loops.items():
        loop(1, own[name])  # compile
    for name, (_, keeps_physics) in variants.items():
        if keeps_physics:
            gap = gap_to_kernel(loops[name], loops[reference], tuple(x.copy() for x in arrays))
            print(f"{name}: largest gap to the kernel {gap:.1e} of the scale")
            if not gap < 1e-12:
                raise SystemExit(f"variant {name!r} disagrees with the kernel")
    samples: dict[str, list[float]] = {name: [] for name in loops}
    for _ in range(args.repeats):  # in turn
        for name, loop in loops.items():
            t0 = time.perf_counter()
            loop(args.calls, own[name])
            samples[name].append((time.perf_counter() - t0) / args.calls * 1e6)
    base = samples[reference]
    for name, us in samples.items():
        ratios = [x / y for x, y in zip(us, base, strict=True)]
        print(f"{name:58s} median {statistics.median(us):6.2f} us per call, {statistics.median(ratios):.3f} of "
              f"{reference} (faster in {sum(r < 1 for r in ratios)} of {len(ratios)} rounds)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
