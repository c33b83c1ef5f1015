"""The per-env-step statistics in compiled code, each one call instead of a dozen small numpy
operations: the action's check and clip, the observation vector, and the safety statistics
(every bogie's overturning coefficients D1, running tyres, and D2, stabilizing tyres, from the
tyres' radial forces, each car's larger bogie value and the episode maxima; 15-20 us of numpy
against about 2 us here per env step on the four-car train). Same convention as
``metrics.overturning_coefficient``; the env's tests hold the two equal.

``end_of_step`` runs a step's whole end in one call (0.5.5: half of what its six calls and the
reward's numpy sums cost). Its sums add in turn, so they agree with numpy's (pairwise) sums to
rounding, about 1e-16 of their size (``tests/envs/test_step_statistics.py``)."""

from __future__ import annotations

from enum import IntEnum, auto
from typing import Any

import numba as nb
import numpy as np

from ..physics.compile_cache import configure as _configure_cache
from ..physics.kernel import (
    ACC_VELOCITY,
    CO_V,
    DO_POWER,
    DO_STROKE,
    DO_VREL,
    F_SPERLING_LATERAL,
    F_SPERLING_VERTICAL,
    N_FILTERS,
    body_accelerations,
)
from ..physics.readout import take_mean_squares

_configure_cache()


@nb.njit(cache=True)
def _coefficient(a: float, b: float) -> float:
    """|a - b| / (a + b) of two side forces (N) taken as >= 0; 1.0 where both carry nothing."""
    a = max(a, 0.0)
    b = max(b, 0.0)
    total = a + b
    return abs(a - b) / total if total > 0.0 else 1.0


@nb.njit(cache=True)
def bogie_safety(radial: np.ndarray, run_l: np.ndarray, run_r: np.ndarray, stab_l: np.ndarray,
                 stab_r: np.ndarray, d1_b: np.ndarray, d2_b: np.ndarray, d1: np.ndarray, d2: np.ndarray,
                 d1_max: np.ndarray, d2_max: np.ndarray) -> int:
    """Fill per bogie ``d1_b``/``d2_b`` (bogie b = 2 car + [front, rear]), per car ``d1``/``d2`` (the
    larger bogie) and raise the running maxima ``d1_max``/``d2_max``; returns the bogie of the
    largest D2 (the first one on a tie). ``run_l``/``run_r`` hold each bogie's two running-tyre rows
    per side, ``stab_l``/``stab_r`` its stabilizing-tyre rows, of ``radial`` (N)."""
    worst = 0
    for b in range(stab_l.shape[0]):
        d1_b[b] = _coefficient(radial[run_l[b, 0]] + radial[run_l[b, 1]], radial[run_r[b, 0]] + radial[run_r[b, 1]])
        d2_b[b] = _coefficient(radial[stab_l[b]], radial[stab_r[b]])
        if d2_b[b] > d2_b[worst]:
            worst = b
    for c in range(d1.shape[0]):
        d1[c] = max(d1_b[2 * c], d1_b[2 * c + 1])
        d2[c] = max(d2_b[2 * c], d2_b[2 * c + 1])
        d1_max[c] = max(d1_max[c], d1[c])
        d2_max[c] = max(d2_max[c], d2[c])
    return worst


@nb.njit(cache=True)
def clip_finite_action(action: np.ndarray, out: np.ndarray) -> bool:
    """``out[:] = clip(action, -1, 1)`` if every element is finite (what ``np.clip`` gives for
    finite values); False, ``out`` untouched, where one is not (the caller then takes its checks,
    which name the element). One call instead of a sum and ``np.clip`` (9 us of numpy
    per env step on the reference VM, most of it ``np.clip``'s Python wrapper)."""
    for x in action:
        if not np.isfinite(x):
            return False
    for i in range(action.shape[0]):
        out[i] = min(max(action[i], -1.0), 1.0)
    return True


class _Positional(IntEnum):
    """An IntEnum whose members' values are their positions (0, 1, ...) in the order written: a
    member added in the middle moves the later ones with it, as no value is written by hand."""

    @staticmethod
    def _generate_next_value_(name: str, start: int, count: int, last_values: list[Any]) -> int:
        return count


class ObservationBlock(_Positional):
    """The observation blocks in their one order: the vector's, ``fill_observation``'s ``starts``
    (one entry per block, where it begins in the vector, -1 where absent) and ``OBSERVATION_BLOCKS``.
    Compiled code reads ``starts`` by these names (numba takes an IntEnum member as a constant)."""

    FLOOR_ACCELERATION = auto()
    ANGULAR_ACCELERATION = auto()
    DAMPER_VELOCITY = auto()
    DAMPER_STROKE = auto()
    PREVIOUS_ACTION = auto()
    SPEED = auto()
    FLOOR_VELOCITY_ESTIMATE = auto()
    ANGULAR_VELOCITY = auto()
    STABILIZING_IMBALANCE = auto()


#: ``fill_observation``'s ``starts``: where each observation block begins in the vector (-1: absent),
#: in this order (the env's ``observation_structure`` names the same blocks); ``ObservationBlock``'s
#: names in lower case, so entry ``ObservationBlock.X`` is block "x".
OBSERVATION_BLOCKS: tuple[str, ...] = tuple(b.name.lower() for b in ObservationBlock)


@nb.njit(cache=True)
def _put_accelerations(obs: np.ndarray, floor_start: int, angular_start: int, lin: np.ndarray, ang: np.ndarray) -> None:
    o = floor_start
    for c in range(lin.shape[0]):
        for p in range(lin.shape[1]):
            obs[o] = lin[c, p, 2]
            obs[o + 1] = lin[c, p, 1]
            o += 2
    for c in range(ang.shape[0]):
        for k in range(3):
            obs[angular_start + 3 * c + k] = ang[c, k]


@nb.njit(cache=True)
def _put_rows(obs: np.ndarray, start: int, values: np.ndarray, rows: np.ndarray) -> None:
    for i in range(rows.shape[0]):
        obs[start + i] = values[rows[i]]


@nb.njit(cache=True)
def _put_velocity_estimate(obs: np.ndarray, start: int, acc_accum: np.ndarray, n_points: int) -> None:
    """The Sperling (vertical, lateral) pair of each point: channel = point * N_FILTERS + filter."""
    o = start
    for row in range(n_points):
        obs[o] = acc_accum[row * N_FILTERS + F_SPERLING_VERTICAL, ACC_VELOCITY]
        obs[o + 1] = acc_accum[row * N_FILTERS + F_SPERLING_LATERAL, ACC_VELOCITY]
        o += 2


@nb.njit(cache=True)
def _put_imbalance(obs: np.ndarray, start: int, radial: np.ndarray, stab_l: np.ndarray, stab_r: np.ndarray) -> None:
    for b in range(stab_l.shape[0]):
        left = max(radial[stab_l[b]], 0.0)
        right = max(radial[stab_r[b]], 0.0)
        total = left + right
        obs[start + b] = (left - right) / total if total > 0.0 else 0.0


@nb.njit(cache=True)
def fill_observation(obs: np.ndarray, starts: np.ndarray, lin: np.ndarray, ang: np.ndarray,
                     damper_velocity: np.ndarray, damper_stroke: np.ndarray, ctrl_idx: np.ndarray,
                     action: np.ndarray, acc_accum: np.ndarray,
                     qvel: np.ndarray, car_dof: np.ndarray, radial: np.ndarray, stab_l: np.ndarray,
                     stab_r: np.ndarray) -> None:
    """Write every observation block into ``obs`` (float32) in one call: floor accelerations
    ``lin`` (cars, points, [long, lat, vert]) as vertical then lateral, the angular ones ``ang``,
    and where ``starts`` has them the controlled dampers' velocity and stroke (rows ``ctrl_idx``),
    the previous action, the leaky-integrated floor velocities (``acc_accum``, the
    kernel's accumulators), the car bodies' rates (``qvel`` at ``car_dof`` + 3..5) and each
    bogie's stabilizing-tyre imbalance. The same values, and the same float64 arithmetic before
    the cast, as the numpy expressions it replaces (``tests/envs/test_step_statistics.py``). The
    mean speed (block "speed") is left to the caller: numpy's sum adds in its own order."""
    _put_accelerations(obs, starts[ObservationBlock.FLOOR_ACCELERATION], starts[ObservationBlock.ANGULAR_ACCELERATION],
                       lin, ang)
    start = starts[ObservationBlock.DAMPER_VELOCITY]
    if start >= 0:
        _put_rows(obs, start, damper_velocity, ctrl_idx)
    start = starts[ObservationBlock.DAMPER_STROKE]
    if start >= 0:
        _put_rows(obs, start, damper_stroke, ctrl_idx)
    start = starts[ObservationBlock.PREVIOUS_ACTION]
    if start >= 0:
        obs[start:start + action.shape[0]] = action
    start = starts[ObservationBlock.FLOOR_VELOCITY_ESTIMATE]
    if start >= 0:
        _put_velocity_estimate(obs, start, acc_accum, lin.shape[0] * lin.shape[1])
    start = starts[ObservationBlock.ANGULAR_VELOCITY]
    if start >= 0:
        for c in range(car_dof.shape[0]):
            for k in range(3):
                obs[start + 3 * c + k] = qvel[car_dof[c] + 3 + k]
    start = starts[ObservationBlock.STABILIZING_IMBALANCE]
    if start >= 0:
        _put_imbalance(obs, start, radial, stab_l, stab_r)


@nb.njit(cache=True)
def end_of_step(obs: np.ndarray, starts: np.ndarray, xmat: np.ndarray, qvel: np.ndarray, qacc: np.ndarray,
                car_i: np.ndarray, floor_points: np.ndarray, floor_point_i: np.ndarray, dt: float, gravity: float,
                lin: np.ndarray, ang: np.ndarray, acc_accum: np.ndarray, ms: np.ndarray, ms_base: np.ndarray,
                has_base: bool, ms_sum: np.ndarray, damp_out: np.ndarray, ctrl_idx: np.ndarray, action: np.ndarray,
                car_dof: np.ndarray, car_out: np.ndarray, radial: np.ndarray, run_l: np.ndarray, run_r: np.ndarray,
                stab_l: np.ndarray, stab_r: np.ndarray, d1_b: np.ndarray, d2_b: np.ndarray, d1: np.ndarray,
                d2: np.ndarray, d1_max: np.ndarray, d2_max: np.ndarray) -> tuple[bool, int, float, float, float, float]:
    """An env step's reads in one call (one numba dispatch instead of six, and no numpy between):
    the weighted mean squares ``ms`` since the last step (``take_mean_squares``; accumulators reset),
    the floor and angular accelerations (``body_accelerations``), the observation (``fill_observation``
    and the mean speed; before any sensor noise), then, if ``ms`` and ``obs`` are finite, the safety
    statistics (``bogie_safety``), ``ms_sum += ms`` and the reward's sums: of ``ms - ms_base`` (or of
    ``ms`` where not ``has_base``) over the cars and points, vertical and lateral, and of the
    controlled dampers' power (``damp_out``'s column DO_POWER at ``ctrl_idx``), each added in turn.

    Returns (finite, the bogie of the largest D2, vertical sum, lateral sum, power sum (W), mean car
    speed (m/s)); where not finite, nothing after the observation is touched and the rest is 0."""
    take_mean_squares(acc_accum, F_SPERLING_VERTICAL, ms)
    body_accelerations(xmat, qvel, qacc, car_i, floor_points, floor_point_i, dt, gravity, lin, ang)
    fill_observation(obs, starts, lin, ang, damp_out[:, DO_VREL], damp_out[:, DO_STROKE], ctrl_idx, action,
                     acc_accum, qvel, car_dof, radial, stab_l, stab_r)
    speed = 0.0
    for c in range(car_out.shape[0]):
        speed += car_out[c, CO_V]
    speed /= car_out.shape[0]
    speed_at = starts[ObservationBlock.SPEED]
    if speed_at >= 0:
        obs[speed_at] = speed
    for x in obs:
        if not np.isfinite(x):
            return False, 0, 0.0, 0.0, 0.0, speed
    flat = ms.reshape(-1)
    for x in flat:
        if not np.isfinite(x):
            return False, 0, 0.0, 0.0, 0.0, speed
    worst = bogie_safety(radial, run_l, run_r, stab_l, stab_r, d1_b, d2_b, d1, d2, d1_max, d2_max)
    sum_flat = ms_sum.reshape(-1)
    for i in range(flat.shape[0]):
        sum_flat[i] += flat[i]
    vertical = _excess_sum(ms, ms_base, has_base, 0)
    lateral = _excess_sum(ms, ms_base, has_base, 1)
    power = 0.0
    for i in range(ctrl_idx.shape[0]):
        power += damp_out[ctrl_idx[i], DO_POWER]
    return True, worst, vertical, lateral, power, speed


@nb.njit(cache=True)
def _excess_sum(ms: np.ndarray, ms_base: np.ndarray, has_base: bool, direction: int) -> float:
    """``(ms - ms_base)[:, :, direction].sum()`` (``ms[:, :, direction]`` where not ``has_base``), added in turn."""
    total = 0.0
    for c in range(ms.shape[0]):
        for p in range(ms.shape[1]):
            total += ms[c, p, direction] - ms_base[c, p, direction] if has_base else ms[c, p, direction]
    return total
