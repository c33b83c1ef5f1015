"""The kernel-spin tyres as a structure of arrays for SIMD, timed against the kernel's scalar tyre
loop: the experiment behind docs/scaling.md's "The tyre loop in SIMD form was tried and did not pay".

    python experiments/simd_tyres.py [--repeats 9] [--calls 2000]

The train's 80 tyres in a 12-lane block per bogie (``tyre_work``): a scalar gather (the bogie's
pose once per block; per tyre its centre, the station's beam frame, the profile, the run-out, its
parameters), the per-tyre arithmetic in one loop LLVM vectorizes (the constant row stride spares
it any aliasing check), a scalar redo of the rare tyre that needs an arctangent or a tanh, and a
scalar pass adding the forces to the bogies in tyre order. The kernel's ``_tyres`` does the same
physics in one scalar loop (``physics/kernel.py``). Both run on the four-car train after 300 steps
at 80 km/h on the class A beam (as in kernel_sections.py), in turn, each in a compiled loop; the
script prints their medians, the gather's and the lane loop's alone, and checks that the two give
the same tyre forces and wrenches (to 1e-9 relative: fast-math may contract the lanes differently).
This code was a branch of the kernel (``experiment/simd-tyres``), not merged: no gain.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numba as nb
import numpy as np

from monorail_env.bench import bench_simulator
from monorail_env.physics import kernel as K
from monorail_env.physics.kernel import (
    BI_BODY,
    CO_TRACTION,
    GP_SPIN_SIGN_EPS,
    RUNNING,
    SC_BOGIE_S0,
    SC_PER_BOGIE,
    TF_C,
    TF_CALPHA,
    TF_CKAPPA,
    TF_FRR,
    TF_K,
    TF_MU,
    TF_RADIUS,
    TF_ROLL_RADIUS,
    TF_RUNOUT_N,
    TF_SIDE,
    TF_SPIN_INERTIA,
    TI_BOGIE,
    TI_CAR,
    TI_KIND,
    TI_NEW_STATION,
    TI_PROFILE,
    TO_DEFLECTION,
    TO_LONG,
    TO_RADIAL,
    TO_SIDE,
    TO_SPIN,
    TO_SPIN_ABS,
    TO_SPIN_ANGLE,
    _apply,
    _apply_torque,
    _profile,
    _runout,
    _track_frame,
    _tyre_centre,
)
from monorail_env.physics.simulator import TrainSimulator

# tyre_work: one block per bogie, in it one row of TW_LANES values per quantity (a lane per tyre;
# the lanes past the bogie's tyres repeat its last tyre and are never read back)
TW_LANES = 12  # at least the tyres of a bogie (10 on the Line 3 bogie); a multiple of the SIMD width 4
(TW_M, TW_BPOS, TW_BW, TW_BV, TW_CEN, TW_FP, TW_FT, TW_FN, TW_FU) = (0, 9, 12, 15, 18, 21, 24, 27, 30)
(TW_PROF, TW_SLOPE, TW_E, TW_EDOT, TW_DRIVE, TW_SPIN, TW_SIDE, TW_RUNNING, TW_RADIUS, TW_K, TW_C, TW_CALPHA,
 TW_CKAPPA, TW_MU, TW_FRR, TW_RROLL, TW_INERTIA) = range(33, 50)
(TW_OUT_F, TW_OUT_P, TW_OUT_TORQUE) = (50, 53, 56)
(TW_OUT_RADIAL, TW_OUT_SIDE, TW_OUT_LONG, TW_OUT_DEFLECTION, TW_OUT_SPIN_ABS, TW_OUT_SPIN, TW_OUT_ANGLE_STEP,
 TW_EXACT, TW_NCOL) = range(59, 68)


def tyre_work_size(tyre_bogie: np.ndarray, n_bogies: int) -> int:
    """Length of ``tyre_work`` for tyres on the bogies ``tyre_bogie`` (their TI_BOGIE column): a block
    per bogie. The tyres must come bogie by bogie, at most TW_LANES on one."""
    tyre_bogie = np.asarray(tyre_bogie)
    if np.any(np.diff(tyre_bogie) < 0):
        raise ValueError("tyre table: the tyres must be listed bogie by bogie (kernel.tyre_work lays them out so)")
    counts = np.bincount(tyre_bogie, minlength=n_bogies) if tyre_bogie.size else np.zeros(n_bogies, int)
    if counts.size and counts.max() > TW_LANES:
        raise ValueError(f"tyre table: bogie {int(counts.argmax())} has {int(counts.max())} tyres; the kernel "
                         f"takes at most kernel.TW_LANES = {TW_LANES} per bogie (raise it for such a bogie)")
    return max(1, n_bogies) * TW_NCOL * TW_LANES


@nb.njit(inline="always", fastmath=True, error_model="numpy")
def _get(tw, k, row):
    """``tyre_work``'s value in row ``row`` at k = block start + lane (``_put`` writes it)."""
    return tw[k + row * TW_LANES]


@nb.njit(inline="always", fastmath=True, error_model="numpy")
def _put(tw, k, row, value):
    tw[k + row * TW_LANES] = value


@nb.njit(fastmath=True, error_model="numpy")
def _spin_tyres(xpos, xmat, tyre_i, tyre_f, bogie_i, gp, frames, profiles, scratch, tyre_out, car_out, wrench,
                tw, track_ds, prof_ds, half_w, v_floor, dt, gain):
    """The tyres with kernel-integrated spins (``_tyres``' physics, arranged for SIMD): a scalar
    gather of what each tyre needs into ``tw`` (the beam frame is found once per station, as in
    ``_tyres``), the per-tyre arithmetic over all tyres at once (``_spin_tyre_lanes``), the rare
    tyre that needs an arctangent or a tanh redone on its own (``_spin_tyre_exact``), and a scalar
    pass that adds the forces to the bogies' wrenches in tyre order."""
    _gather_tyres(xpos, xmat, tyre_i, tyre_f, bogie_i, frames, profiles, scratch, tyre_out, car_out, tw,
                  track_ds, prof_ds, gain)
    _spin_tyre_lanes(tw, half_w, v_floor, dt, gp[GP_SPIN_SIGN_EPS])
    n_tyres = tyre_i.shape[0]
    t = 0
    for block in range(bogie_i.shape[0]):
        base = block * TW_NCOL * TW_LANES
        bb = bogie_i[block, BI_BODY]
        lane = 0
        while t < n_tyres and tyre_i[t, TI_BOGIE] == block:  # the bogie's tyres, in the table's order
            k = base + lane
            if _get(tw, k, TW_EXACT) > 0.0:
                _spin_tyre_exact(tw, base, k, half_w, v_floor, dt, gp[GP_SPIN_SIGN_EPS])
            _apply(wrench, xpos, bb, _get(tw, k, TW_OUT_P), _get(tw, k, TW_OUT_P + 1), _get(tw, k, TW_OUT_P + 2),
                   _get(tw, k, TW_OUT_F), _get(tw, k, TW_OUT_F + 1), _get(tw, k, TW_OUT_F + 2))
            _apply_torque(wrench, bb, _get(tw, k, TW_OUT_TORQUE), _get(tw, k, TW_OUT_TORQUE + 1),
                          _get(tw, k, TW_OUT_TORQUE + 2))
            tyre_out[t, TO_DEFLECTION] = _get(tw, k, TW_OUT_DEFLECTION)
            tyre_out[t, TO_SPIN_ABS] = _get(tw, k, TW_OUT_SPIN_ABS)
            tyre_out[t, TO_SPIN] = _get(tw, k, TW_OUT_SPIN)
            tyre_out[t, TO_SPIN_ANGLE] += _get(tw, k, TW_OUT_ANGLE_STEP)
            tyre_out[t, TO_RADIAL] = _get(tw, k, TW_OUT_RADIAL)
            tyre_out[t, TO_SIDE] = _get(tw, k, TW_OUT_SIDE)
            tyre_out[t, TO_LONG] = _get(tw, k, TW_OUT_LONG)
            t += 1
            lane += 1

@nb.njit(inline="always", fastmath=True, error_model="numpy")
def _gather_tyres(xpos, xmat, tyre_i, tyre_f, bogie_i, frames, profiles, scratch, tyre_out, car_out, tw,
                  track_ds, prof_ds, gain):
    """Fill ``tw``'s input rows: per tyre its bogie's pose and motion, its centre, the beam frame at
    its station (evaluated at the station's first tyre, as ``_tyres`` does), the profile, the
    run-out, the traction torque, the spin state and the parameters."""
    frame_base = SC_BOGIE_S0 + bogie_i.shape[0]
    n_run_per_car = 0
    for t in range(tyre_i.shape[0]):
        if tyre_i[t, TI_KIND] == 0 and tyre_i[t, TI_CAR] == 0:
            n_run_per_car += 1
    n_tyres = tyre_i.shape[0]
    first = 0
    for bi in range(bogie_i.shape[0]):
        base = bi * TW_NCOL * TW_LANES
        bb = bogie_i[bi, BI_BODY]
        m = xmat[bb]
        for j in range(9):
            _put(tw, base, TW_M + j, m[j])
        o = frame_base + SC_PER_BOGIE * bi
        for j in range(3):
            _put(tw, base, TW_BPOS + j, xpos[bb, j])
            _put(tw, base, TW_BW + j, scratch[o + 6 + j])
            _put(tw, base, TW_BV + j, scratch[o + 9 + j])
        end = first
        while end < n_tyres and tyre_i[end, TI_BOGIE] == bi:
            end += 1
        if end == first:  # a bogie without tyres: its lanes are never computed from
            continue
        for lane in range(TW_LANES):
            t = first + lane if first + lane < end else end - 1  # the padding lanes repeat the last tyre
            real = first + lane < end
            k = base + lane
            row = tyre_f[t]
            cx, cy, cz = _tyre_centre(True, xpos, xmat, xpos, row, bb, bb)
            _put(tw, k, TW_CEN, cx)
            _put(tw, k, TW_CEN + 1, cy)
            _put(tw, k, TW_CEN + 2, cz)
            if tyre_i[t, TI_NEW_STATION] == 1 and real:
                s_t = (scratch[SC_BOGIE_S0 + bi] + (cx - scratch[o]) * scratch[o + 3]
                       + (cy - scratch[o + 1]) * scratch[o + 4] + (cz - scratch[o + 2]) * scratch[o + 5])
                px, py, pz, tx, ty, tz, nx, ny, nz, ux, uy, uz = _track_frame(frames, track_ds, s_t)
            _put(tw, k, TW_FP, px)
            _put(tw, k, TW_FP + 1, py)
            _put(tw, k, TW_FP + 2, pz)
            _put(tw, k, TW_FT, tx)
            _put(tw, k, TW_FT + 1, ty)
            _put(tw, k, TW_FT + 2, tz)
            _put(tw, k, TW_FN, nx)
            _put(tw, k, TW_FN + 1, ny)
            _put(tw, k, TW_FN + 2, nz)
            _put(tw, k, TW_FU, ux)
            _put(tw, k, TW_FU + 1, uy)
            _put(tw, k, TW_FU + 2, uz)
            prof, slope = _profile(profiles, prof_ds, s_t, tyre_i[t, TI_PROFILE])
            _put(tw, k, TW_PROF, prof * gain)
            _put(tw, k, TW_SLOPE, slope * gain)
            e = 0.0
            e_rate = 0.0
            n_harmonics = int(row[TF_RUNOUT_N])
            if n_harmonics > 0:  # s_dot as the lane pass computes it
                rbx = cx - xpos[bb, 0]
                rby = cy - xpos[bb, 1]
                rbz = cz - xpos[bb, 2]
                vcx = scratch[o + 9] + scratch[o + 7] * rbz - scratch[o + 8] * rby
                vcy = scratch[o + 10] + scratch[o + 8] * rbx - scratch[o + 6] * rbz
                vcz = scratch[o + 11] + scratch[o + 6] * rby - scratch[o + 7] * rbx
                r_roll = row[TF_ROLL_RADIUS]
                e, e_rate = _runout(row, s_t / r_roll, (vcx * tx + vcy * ty + vcz * tz) / r_roll, n_harmonics)
            _put(tw, k, TW_E, e)
            _put(tw, k, TW_EDOT, e_rate)
            running = tyre_i[t, TI_KIND] == RUNNING
            radius = row[TF_RADIUS]
            _put(tw, k, TW_DRIVE, car_out[tyre_i[t, TI_CAR], CO_TRACTION] * radius / n_run_per_car if running else 0.0)
            _put(tw, k, TW_SPIN, tyre_out[t, TO_SPIN_ABS])
            _put(tw, k, TW_SIDE, row[TF_SIDE])
            _put(tw, k, TW_RUNNING, 1.0 if running else 0.0)
            _put(tw, k, TW_RADIUS, radius)
            _put(tw, k, TW_K, row[TF_K])
            _put(tw, k, TW_C, row[TF_C])
            _put(tw, k, TW_CALPHA, row[TF_CALPHA])
            _put(tw, k, TW_CKAPPA, row[TF_CKAPPA])
            _put(tw, k, TW_MU, row[TF_MU])
            _put(tw, k, TW_FRR, row[TF_FRR])
            _put(tw, k, TW_RROLL, row[TF_ROLL_RADIUS])
            _put(tw, k, TW_INERTIA, row[TF_SPIN_INERTIA])
        first = end

@nb.njit(inline="always", fastmath=True, error_model="numpy")
def _block_bogie(tw, base):
    """A block's bogie values (lane 0 of rows TW_M to TW_BV): rotation (9), origin, world angular
    velocity and origin velocity (3 each), as one tuple."""
    return (tw[base + TW_M * TW_LANES], tw[base + (TW_M + 1) * TW_LANES], tw[base + (TW_M + 2) * TW_LANES],
            tw[base + (TW_M + 3) * TW_LANES], tw[base + (TW_M + 4) * TW_LANES], tw[base + (TW_M + 5) * TW_LANES],
            tw[base + (TW_M + 6) * TW_LANES], tw[base + (TW_M + 7) * TW_LANES], tw[base + (TW_M + 8) * TW_LANES],
            tw[base + TW_BPOS * TW_LANES], tw[base + (TW_BPOS + 1) * TW_LANES], tw[base + (TW_BPOS + 2) * TW_LANES],
            tw[base + TW_BW * TW_LANES], tw[base + (TW_BW + 1) * TW_LANES], tw[base + (TW_BW + 2) * TW_LANES],
            tw[base + TW_BV * TW_LANES], tw[base + (TW_BV + 1) * TW_LANES], tw[base + (TW_BV + 2) * TW_LANES])


@nb.njit(fastmath=True, error_model="numpy")
def _spin_tyre_lanes(tw, half_w, v_floor, dt, spin_eps):
    """Every tyre's arithmetic, one loop the compiler vectorizes (no call, no branch it cannot
    turn into a select)."""
    for block in range(tw.shape[0] // (TW_NCOL * TW_LANES)):
        base = block * TW_NCOL * TW_LANES
        bogie = _block_bogie(tw, base)  # held in registers: the loop then loads only its lanes' rows
        for lane in range(TW_LANES):  # a constant trip count and row stride: one SIMD loop
            _spin_tyre_arithmetic(tw, base + lane, bogie, half_w, v_floor, dt, spin_eps, False)


@nb.njit(fastmath=True, error_model="numpy")
def _spin_tyre_exact(tw, base, k, half_w, v_floor, dt, spin_eps):
    """One tyre's arithmetic with the arctangent and tanh where ``_tyres`` takes them (a function of
    its own, so the lane loop stays free of calls)."""
    _spin_tyre_arithmetic(tw, k, _block_bogie(tw, base), half_w, v_floor, dt, spin_eps, True)


@nb.njit(inline="always", fastmath=True, error_model="numpy")
def _spin_tyre_arithmetic(tw, k, bogie, half_w, v_floor, dt, spin_eps, exact):
    """Tyre t's forces and spin update from ``tw``'s input rows (``_tyres`` and ``_spin_tyre``'s
    expressions, in their order). With ``exact`` False the slip angle, the friction saturation and
    the rolling resistance's sign take their series or saturated branches, and TW_EXACT marks the
    tyre where ``_tyres`` would have taken the arctangent or a tanh."""
    running = _get(tw, k, TW_RUNNING) > 0.0
    side = _get(tw, k, TW_SIDE)
    radius = _get(tw, k, TW_RADIUS)
    m0, m1, m2 = bogie[0], bogie[1], bogie[2]
    m3, m4, m5 = bogie[3], bogie[4], bogie[5]
    m6, m7, m8 = bogie[6], bogie[7], bogie[8]
    cx, cy, cz = _get(tw, k, TW_CEN), _get(tw, k, TW_CEN + 1), _get(tw, k, TW_CEN + 2)
    nx, ny, nz = _get(tw, k, TW_FN), _get(tw, k, TW_FN + 1), _get(tw, k, TW_FN + 2)
    ux, uy, uz = _get(tw, k, TW_FU), _get(tw, k, TW_FU + 1), _get(tw, k, TW_FU + 2)
    if running:
        vx_, vy_, vz_ = ux, uy, uz  # running surface normal: beam "up"
        offset = 0.0
        sgn = 1.0
        bnx, bny, bnz = ux, uy, uz
        ax, ay, az = m1, m4, m7  # spin axis: the bogie's y axis
    else:
        vx_, vy_, vz_ = side * nx, side * ny, side * nz  # side face normal, pointing outward
        offset = half_w
        sgn = side
        bnx, bny, bnz = nx, ny, nz
        ax, ay, az = m2, m5, m8  # the bogie's z axis
    rx = cx - _get(tw, k, TW_FP)
    ry = cy - _get(tw, k, TW_FP + 1)
    rz = cz - _get(tw, k, TW_FP + 2)
    dist = rx * vx_ + ry * vy_ + rz * vz_ - offset - sgn * _get(tw, k, TW_PROF)
    delta = radius - dist
    rbx = cx - bogie[9]
    rby = cy - bogie[10]
    rbz = cz - bogie[11]
    wbx, wby, wbz = bogie[12], bogie[13], bogie[14]
    vcx = bogie[15] + wby * rbz - wbz * rby
    vcy = bogie[16] + wbz * rbx - wbx * rbz
    vcz = bogie[17] + wbx * rby - wby * rbx
    s_dot = vcx * _get(tw, k, TW_FT) + vcy * _get(tw, k, TW_FT + 1) + vcz * _get(tw, k, TW_FT + 2)
    dist_dot = vcx * vx_ + vcy * vy_ + vcz * vz_ - sgn * _get(tw, k, TW_SLOPE) * s_dot
    delta = delta + _get(tw, k, TW_E)
    dist_dot = dist_dot - _get(tw, k, TW_EDOT)
    fn = _get(tw, k, TW_K) * delta - _get(tw, k, TW_C) * dist_dot
    if fn < 0.0 or delta <= 0.0:
        fn = 0.0
    in_contact = fn > 0.0
    # rolling direction: the bogie's x axis projected on the contact plane; the side direction
    hn = m0 * bnx + m3 * bny + m6 * bnz
    ex = m0 - hn * bnx
    ey = m3 - hn * bny
    ez = m6 - hn * bnz
    inv = 1.0 / math.sqrt(ex * ex + ey * ey + ez * ez)
    ex *= inv
    ey *= inv
    ez *= inv
    face = 1.0 if running else side
    sx = face * (bny * ez - bnz * ey)
    sy = face * (bnz * ex - bnx * ez)
    sz = face * (bnx * ey - bny * ex)
    reff = radius - (delta if delta > 0.0 else 0.0)
    qx = -reff * vx_  # contact point relative to the tyre centre
    qy = -reff * vy_
    qz = -reff * vz_
    rroll = _get(tw, k, TW_RROLL)
    spin = _get(tw, k, TW_SPIN)
    w_bogie = wbx * ax + wby * ay + wbz * az
    w = spin - w_bogie
    slx = vcx - w * rroll * (ay * vz_ - az * vy_)
    sly = vcy - w * rroll * (az * vx_ - ax * vz_)
    slz = vcz - w * rroll * (ax * vy_ - ay * vx_)
    v_roll = vcx * ex + vcy * ey + vcz * ez
    denom = abs(v_roll)
    if denom < v_floor:
        denom = v_floor
    # _slip_forces, its branches as selects (a lane out of contact computes with a unit load)
    kappa = -(slx * ex + sly * ey + slz * ez) / denom
    tan_alpha = (vcx * sx + vcy * sy + vcz * sz) / denom
    c_kappa = _get(tw, k, TW_CKAPPA)
    needs_exact = 0.0
    if exact and abs(tan_alpha) >= 0.05:
        alpha = math.atan(tan_alpha)
    else:
        alpha = tan_alpha * (1.0 - tan_alpha * tan_alpha * (1.0 / 3.0 - 0.2 * tan_alpha * tan_alpha))
        if in_contact and abs(tan_alpha) >= 0.05:
            needs_exact = 1.0
    fl = c_kappa * kappa
    fs = -_get(tw, k, TW_CALPHA) * alpha
    f_lim = _get(tw, k, TW_MU) * (fn if in_contact else 1.0)
    f_t = math.sqrt(fl * fl + fs * fs)
    ratio = f_t / f_lim
    if exact and ratio > 0.2:
        scale = math.tanh(ratio) / ratio
    else:  # series of tanh(r)/r, error below 1e-7
        r2 = ratio * ratio
        scale = 1.0 - r2 * (1.0 / 3.0 - r2 * (2.0 / 15.0 - r2 * (17.0 / 315.0)))
        if in_contact and ratio > 0.2:
            needs_exact = 1.0
    if in_contact:
        fl = fl * scale
        fs = fs * scale
    else:
        fl = 0.0
        fs = 0.0
        scale = 1.0
    fx = fn * vx_ + fl * ex + fs * sx
    fy = fn * vy_ + fl * ey + fs * sy
    fz = fn * vz_ + fl * ez + fs * sz
    # rolling resistance: a moment from the contact patch opposing the spin
    wr = w / spin_eps
    if exact and abs(wr) < 20.0:
        sign_w = math.tanh(wr)
    else:
        sign_w = 1.0 if wr > 0 else -1.0
        if abs(wr) < 20.0:
            needs_exact = 1.0
    tau_rr = -_get(tw, k, TW_FRR) * fn * rroll * sign_w
    tau_drive = _get(tw, k, TW_DRIVE)
    inertia = _get(tw, k, TW_INERTIA)
    # _slip_torque_slope
    slope = 0.0
    if in_contact:
        dk_dw = rroll * ((ay * vz_ - az * vy_) * ex + (az * vx_ - ax * vz_) * ey + (ax * vy_ - ay * vx_) * ez) / denom
        lever = ax * (qy * ez - qz * ey) + ay * (qz * ex - qx * ez) + az * (qx * ey - qy * ex)
        slope = lever * c_kappa * scale * dk_dw
        if slope >= 0.0:
            slope = 0.0
    # _spin_tyre
    tau_contact = ax * (qy * fz - qz * fy) + ay * (qz * fx - qx * fz) + az * (qx * fy - qy * fx)
    h = inertia * spin
    react = -tau_contact - tau_drive
    _put(tw, k, TW_OUT_F, fx)
    _put(tw, k, TW_OUT_F + 1, fy)
    _put(tw, k, TW_OUT_F + 2, fz)
    _put(tw, k, TW_OUT_P, cx + qx)
    _put(tw, k, TW_OUT_P + 1, cy + qy)
    _put(tw, k, TW_OUT_P + 2, cz + qz)
    _put(tw, k, TW_OUT_TORQUE, react * ax - h * (wby * az - wbz * ay))
    _put(tw, k, TW_OUT_TORQUE + 1, react * ay - h * (wbz * ax - wbx * az))
    _put(tw, k, TW_OUT_TORQUE + 2, react * az - h * (wbx * ay - wby * ax))
    gain = dt / inertia if slope * dt >= -inertia else -1.0 / slope
    spin_new = spin + (tau_contact + tau_rr + tau_drive) * gain
    _put(tw, k, TW_OUT_SPIN_ABS, spin_new)
    _put(tw, k, TW_OUT_SPIN, spin - w_bogie)
    _put(tw, k, TW_OUT_ANGLE_STEP, dt * (spin_new - w_bogie))
    _put(tw, k, TW_OUT_RADIAL, fn)
    _put(tw, k, TW_OUT_SIDE, fs)
    _put(tw, k, TW_OUT_LONG, fl)
    _put(tw, k, TW_OUT_DEFLECTION, delta)
    _put(tw, k, TW_EXACT, needs_exact)


def _timed(fn, calls: int, a) -> float:
    t0 = time.perf_counter()
    fn(calls, a)
    return (time.perf_counter() - t0) / calls * 1e6


@nb.njit(fastmath=True, error_model="numpy")
def _scalar(n, a):
    (xpos, xmat, xipos, qvel, qfrc, tyre_i, tyre_f, bogie_i, gp, frames, profiles, scratch, tyre_out, car_out,
     wrench, tw) = a
    for _ in range(n):
        K._tyres(xpos, xmat, xipos, qvel, qfrc, tyre_i, tyre_f, bogie_i, gp, frames, profiles, scratch, tyre_out,
                 car_out, wrench, gp[K.GP_TRACK_DS], gp[K.GP_PROF_DS], gp[K.GP_HALF_WIDTH], gp[K.GP_SLIP_FLOOR],
                 gp[K.GP_DT], 1.0)


@nb.njit(fastmath=True, error_model="numpy")
def _soa(n, a):
    (xpos, xmat, xipos, qvel, qfrc, tyre_i, tyre_f, bogie_i, gp, frames, profiles, scratch, tyre_out, car_out,
     wrench, tw) = a
    for _ in range(n):
        _spin_tyres(xpos, xmat, tyre_i, tyre_f, bogie_i, gp, frames, profiles, scratch, tyre_out, car_out, wrench,
                    tw, gp[K.GP_TRACK_DS], gp[K.GP_PROF_DS], gp[K.GP_HALF_WIDTH], gp[K.GP_SLIP_FLOOR], gp[K.GP_DT],
                    1.0)


@nb.njit(fastmath=True, error_model="numpy")
def _gather(n, a):
    (xpos, xmat, xipos, qvel, qfrc, tyre_i, tyre_f, bogie_i, gp, frames, profiles, scratch, tyre_out, car_out,
     wrench, tw) = a
    for _ in range(n):
        _gather_tyres(xpos, xmat, tyre_i, tyre_f, bogie_i, frames, profiles, scratch, tyre_out, car_out, tw,
                      gp[K.GP_TRACK_DS], gp[K.GP_PROF_DS], 1.0)


@nb.njit(fastmath=True, error_model="numpy")
def _lanes(n, a):
    gp, tw = a[8], a[15]
    for _ in range(n):
        _spin_tyre_lanes(tw, gp[K.GP_HALF_WIDTH], gp[K.GP_SLIP_FLOOR], gp[K.GP_DT], gp[K.GP_SPIN_SIGN_EPS])


def _arrays(sim: TrainSimulator, tyre_out: np.ndarray, wrench: np.ndarray, tw: np.ndarray) -> tuple:
    s = sim._arrays
    return (s["xpos"], s["xmat"], s["xipos"], s["qvel"], s["qfrc"], s["tyre_i"], s["tyre_f"], s["bogie_i"], s["gp"],
            s["frames"], s["profiles"], s["scratch"], tyre_out, s["car_out"], wrench, tw)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--calls", type=int, default=2000)
    args = parser.parse_args(argv)
    sim = bench_simulator(warm_steps=300)
    t = sim.tables
    tw = np.zeros(tyre_work_size(t.tyre_i[:, K.TI_BOGIE], len(t.bogie_names)))
    base_out, base_wrench = sim._arrays["tyre_out"].copy(), sim._arrays["wrench"]
    runs = {}
    for name, fn in (("scalar", _scalar), ("soa", _soa)):  # one call each from the same state: same results?
        out, wrench = base_out.copy(), np.zeros_like(base_wrench)
        fn(1, _arrays(sim, out, wrench, tw))
        runs[name] = (out, wrench)
    for i in (0, 1):
        ref, got = runs["scalar"][i], runs["soa"][i]
        err = np.abs(got - ref).max() / (np.abs(ref).max() + 1e-30)
        print(f"{('tyre outputs', 'bogie wrenches')[i]:15s} largest difference {err:.1e} of their scale")
        if err > 1e-9:
            raise SystemExit(f"the SoA tyres differ from the scalar ones by {err:.1e}: not the same physics")
    a = _arrays(sim, base_out.copy(), np.zeros_like(base_wrench), tw)
    timings = {"scalar _tyres (the kernel's)": _scalar, "SoA tyre pass, whole": _soa, "  its gather": _gather,
               "  its lane loop": _lanes}
    samples: dict[str, list[float]] = {name: [] for name in timings}
    for _ in range(args.repeats):  # in turn
        for name, fn in timings.items():
            samples[name].append(_timed(fn, args.calls, a))
    for name, us in samples.items():
        print(f"{name:30s} median {statistics.median(us):6.2f} us per call, min {min(us):6.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
