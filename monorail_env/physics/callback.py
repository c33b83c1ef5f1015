"""Run the force kernel inside ``mj_step`` as MuJoCo's control callback, with no Python per step.

MuJoCo's callback is process-global and gets only (mjModel*, mjData*). Each simulator registers
its mjData address with the raw addresses of the arrays the kernel needs in a registry table; the
callback finds its row by the mjData address and does nothing for any other mjData (so other
MuJoCo models in the same process, e.g. Gymnasium's own envs, are unaffected apart from one
table scan). The registry's address is a compile-time constant of the callback, so the thin
callback is compiled once per process (about a second); the kernel itself is cached on disk.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence

import mujoco
import numba as nb
import numpy as np
from numba import carray, types
from numba.core import cgutils
from numba.extending import intrinsic

from .compile_cache import note_first_compile
from .kernel import compute_forces

#: Simulators alive at once in one process (each registry row is one mjData).
MAX_REGISTERED = 256
# Row layout: [mjData address, n_bodies, nv, then (address, rows, cols) for each kernel array].
ARRAY_ORDER = (
    "xpos", "xmat", "xipos", "qvel", "qfrc",
    "tyre_i", "tyre_f", "bogie_i", "car_i", "bush_i", "bush_f", "damp_i", "damp_f", "damp_cmd",
    "gp", "frames", "profiles", "scratch", "tyre_out", "bush_out", "damp_out", "car_out",
    "qacc", "sens_points", "sos", "filt_state", "acc_accum", "wrench", "free_i",
)
INT_ARRAYS = frozenset({"tyre_i", "bogie_i", "car_i", "bush_i", "damp_i", "free_i"})
ROW_WIDTH = 1 + 3 * len(ARRAY_ORDER)

_registry = np.zeros((MAX_REGISTERED, ROW_WIDTH), dtype=np.int64)
_lock = threading.Lock()
_callback = None


@intrinsic
def _as_ptr(typingctx, address):  # noqa: ARG001 - numba intrinsic signature
    """Reinterpret an int64 address as a void pointer (for numba.carray)."""
    sig = types.voidptr(address)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], cgutils.voidptr_t)

    return sig, codegen


@nb.njit(inline="always")
def _f2(row, j):
    """The j-th registered array as a 2-D float64 view."""
    return carray(_as_ptr(row[1 + 3 * j]), (row[2 + 3 * j], row[3 + 3 * j]), dtype=np.float64)


@nb.njit(inline="always")
def _f1(row, j):
    return carray(_as_ptr(row[1 + 3 * j]), (row[2 + 3 * j],), dtype=np.float64)


@nb.njit(inline="always")
def _i2(row, j):
    return carray(_as_ptr(row[1 + 3 * j]), (row[2 + 3 * j], row[3 + 3 * j]), dtype=np.int64)


def _make_callback(registry_address: int):
    reg_addr = registry_address
    n_rows = MAX_REGISTERED
    width = ROW_WIDTH

    @nb.cfunc(types.void(types.voidptr, types.voidptr), nopython=True)
    def control_callback(model_ptr, data_ptr):  # noqa: ARG001 - MuJoCo's callback signature
        reg = carray(_as_ptr(reg_addr), (n_rows, width), dtype=np.int64)
        key = cgutils_address(data_ptr)
        for r in range(n_rows):
            if reg[r, 0] == key:
                row = reg[r]
                compute_forces(
                    _f2(row, 0), _f2(row, 1), _f2(row, 2), _f1(row, 3), _f1(row, 4),
                    _i2(row, 5), _f2(row, 6), _i2(row, 7), _i2(row, 8), _i2(row, 9), _f2(row, 10),
                    _i2(row, 11), _f2(row, 12), _f1(row, 13), _f1(row, 14), _f2(row, 15), _f2(row, 16),
                    _f1(row, 17), _f2(row, 18), _f2(row, 19), _f2(row, 20), _f2(row, 21),
                    _f1(row, 22), _f2(row, 23), _f2(row, 24), _f2(row, 25), _f2(row, 26),
                    _f2(row, 27), _i2(row, 28),
                )
                return

    return control_callback


@intrinsic
def cgutils_address(typingctx, ptr):  # noqa: ARG001
    """The integer value of a void pointer."""
    sig = types.int64(ptr)

    def codegen(context, builder, signature, args):
        return builder.ptrtoint(args[0], cgutils.intp_t)

    return sig, codegen


def install() -> None:
    """Compile (once per process) and install the callback as MuJoCo's control callback."""
    global _callback
    with _lock:
        if _callback is None:
            note_first_compile()
            _callback = _make_callback(_registry.ctypes.data)
        current = mujoco.get_mjcb_control()
        if current is None or getattr(current, "value", current) != _callback.address:
            mujoco.set_mjcb_control(_callback.ctypes)


def register(data: mujoco.MjData, arrays: dict[str, np.ndarray]) -> int:
    """Add a row for ``data``; the arrays must stay alive (the caller keeps them) until unregister."""
    install()
    row = np.zeros(ROW_WIDTH, dtype=np.int64)
    row[0] = data._address
    for j, name in enumerate(ARRAY_ORDER):
        arr = arrays[name]
        want = np.int64 if name in INT_ARRAYS else np.float64
        if arr.dtype != want or not arr.flags.c_contiguous:
            raise TypeError(f"kernel array {name!r} must be C-contiguous {np.dtype(want).name}")
        shape: Sequence[int] = arr.shape if arr.ndim == 2 else (arr.shape[0], 1)
        row[1 + 3 * j] = arr.ctypes.data
        row[2 + 3 * j] = shape[0]
        row[3 + 3 * j] = shape[1]
    with _lock:
        free = np.flatnonzero(_registry[:, 0] == 0)
        existing = np.flatnonzero(_registry[:, 0] == row[0])
        if existing.size:
            index = int(existing[0])
        elif free.size:
            index = int(free[0])
        else:
            raise RuntimeError(f"more than {MAX_REGISTERED} simulators alive in one process")
        _registry[index, 1:] = row[1:]
        _registry[index, 0] = row[0]
    return index


def unregister(index: int, data_address: int) -> None:
    """Remove a simulator's row (before its mjData is freed, so a new one at the same address is safe)."""
    with _lock:
        if _registry[index, 0] == data_address:
            _registry[index, :] = 0
