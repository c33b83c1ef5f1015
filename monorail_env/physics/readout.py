"""Compiled reads of a simulator's state after a step: the weighted mean squares and the
finiteness check, each one call instead of several small numpy operations.

An env step reads these once or twice per train; as numpy they were 8-11 us (mean squares) and
4-8 us (finiteness) per call on the reference VM, about a fifth of the env step's Python, and
that Python is the part of a batched step that holds the GIL (``envs/vector.py``). The
arithmetic is numpy's (the same divisions and comparisons), so the results are bit for bit
the same (``tests/physics/test_readout.py`` holds them to the numpy expressions).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .compile_cache import configure as _configure_cache
from .kernel import ACC_COUNT, ACC_SUM, N_FILTERS, N_SENSOR_POINTS

_configure_cache()


@nb.njit(cache=True)
def take_mean_squares(acc_accum: np.ndarray, first_filter: int, out: np.ndarray) -> np.ndarray:
    """Mean squares of the filter pair ``first_filter``, ``first_filter + 1`` (the kernel's channel
    layout: channel = (car * N_SENSOR_POINTS + point) * N_FILTERS + filter) into ``out`` (n_cars,
    N_SENSOR_POINTS, 2): sum / max(count, 1); those accumulators are then zeroed. Returns ``out``."""
    for c in range(out.shape[0]):
        for p in range(N_SENSOR_POINTS):
            for k in range(2):
                ch = (c * N_SENSOR_POINTS + p) * N_FILTERS + first_filter + k
                out[c, p, k] = acc_accum[ch, ACC_SUM] / max(acc_accum[ch, ACC_COUNT], 1.0)
                acc_accum[ch, ACC_SUM] = 0.0
                acc_accum[ch, ACC_COUNT] = 0.0
    return out


@nb.njit(cache=True)
def all_finite(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether every element of the 1-D arrays ``a`` and ``b`` is finite (neither NaN nor inf)."""
    for x in a:
        if not np.isfinite(x):
            return False
    for x in b:
        if not np.isfinite(x):
            return False
    return True
