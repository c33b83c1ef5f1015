"""The per-physics-step force kernel: tyres, secondary suspension, couplers and traction.

MuJoCo integrates the rigid bodies; every force element is computed here, in one numba-compiled
function, because per-step numpy force laws are about 20x too slow for this model (measured when
the kernel was designed; README's performance section has today's step costs). The kernel reads
poses and velocities from mjData and writes ``qfrc_applied`` directly: every force-carrying body
is either a free root body or (``tyre_spin="mujoco"``) a tyre hinged to one, so the generalized
forces are cheap closed forms (MuJoCo's ``xfrc_applied`` would build a dense Jacobian per body,
which costs more than the whole kernel). With ``tyre_spin="kernel"`` (the default) the tyres are
parts of their bogie and their spins are states integrated here (``_spin_tyre``). It allocates
nothing.

Conventions: x forward, y left, z up. Free-joint qvel is [v_world(3), omega_local(3)], the linear
velocity that of the body frame's origin; forces are accumulated as wrenches about that origin
(``_apply``), so a body whose centre of mass is off its origin (a bogie carrying its tyres) is
handled alike.
"""

from __future__ import annotations

import inspect
import itertools
import math

from .compile_cache import configure as _configure_cache

_configure_cache()  # before numba compiles anything here: a read-only install caches elsewhere

import numba as nb  # noqa: E402
import numpy as np  # noqa: E402

from ..config.schema import MAX_RUNOUT_HARMONICS  # noqa: E402  (the vehicle file's limit is the table's)
from ..vehicle.layout import RUNNING  # noqa: E402  (the tyre kinds are named there)

# ---- column layouts of the element tables (shared with the assembly code) -----------------------
# tyre_i: integer columns
# TI_NEW_STATION: 1 where a tyre is the first at its longitudinal station in the bogie (the beam
# frame is evaluated there and reused by the tyre beside it on the same axle)
TI_BODY, TI_BOGIE, TI_SPIN_DOF, TI_KIND, TI_PROFILE, TI_CAR, TI_NEW_STATION, TI_NCOL = range(8)
# tyre_f: float columns
# TF_ROLL_RADIUS: effective rolling radius for the slip (the static-load value, held constant:
# a tyre's rolling radius hardly follows its dynamic deflection, and letting it do so turns every
# vertical load change into a spurious longitudinal slip force)
# TF_POS: the tyre centre in the bogie frame (m); TF_SPIN_INERTIA: about its axle (kg m^2)
# TF_RUNOUT_N: how many harmonics of radial run-out the tyre has (0: perfectly round, the default);
# TF_RUNOUT_COS/SIN: their coefficients (m), e(theta) = sum_h C_h cos(h theta) + S_h sin(h theta), theta
# the angle rolled (``_runout``), MAX_RUNOUT_HARMONICS columns each
(TF_SIDE, TF_RADIUS, TF_K, TF_C, TF_CALPHA, TF_CKAPPA, TF_MU, TF_FRR, TF_ROLL_RADIUS, TF_POS,
 TF_SPIN_INERTIA, TF_RUNOUT_N, TF_RUNOUT_COS) = (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 12, 13, 14)
TF_RUNOUT_SIN = TF_RUNOUT_COS + MAX_RUNOUT_HARMONICS
TF_NCOL = TF_RUNOUT_SIN + MAX_RUNOUT_HARMONICS
# tyre_out columns: radial, side, longitudinal force (N), radial deflection (m), spin rate relative
# to the bogie (rad/s), and with the spin integrated here (GP_SPIN_IN_KERNEL) the spin state: the
# absolute angular velocity about the axle (rad/s) and the spin angle relative to the bogie (rad)
TO_RADIAL, TO_SIDE, TO_LONG, TO_DEFLECTION, TO_SPIN, TO_SPIN_ABS, TO_SPIN_ANGLE, TO_NCOL = range(8)
# bogie_i / car_i / free_i: body id, dof address of its free joint
BI_BODY, BI_DOF = 0, 1
# bush_i: bodyA, dofA, bodyB, dofB (A's frame is the element frame); BU_PARTNER: -1 where the
# rotational spring and damper are explicit, else the row of the other joint on the same body A (a
# coupler bar), the pair's rotation then being updated implicitly in A (``_implicit_bar_joints``)
BU_A, BU_ADOF, BU_B, BU_BDOF, BU_PARTNER, BU_NCOL = 0, 1, 2, 3, 4, 5
# bush_f: pA(3) pB(3) k(3) c(3) F0(3) gap(3) kgap(3) krot(3) crot(3) draft[on, clearance, k1, knee, k2, c]
# and for a row with a partner: BF_IA(3), body A's principal inertia in its frame (kg m^2), and
# BF_IMPLICIT(3), 1 where that axis of A's rotation is updated implicitly, 0 where explicitly
BF_PA, BF_PB, BF_K, BF_C, BF_F0, BF_GAP, BF_KGAP, BF_KROT, BF_CROT = 0, 3, 6, 9, 12, 15, 18, 21, 24
BF_DRAFT_ON, BF_CLEAR, BF_K1, BF_KNEE, BF_K2, BF_CDRAFT, BF_IA, BF_IMPLICIT, BF_NCOL = (
    27, 28, 29, 30, 31, 32, 33, 36, 39)
# bush_out: local force on A (3), local deflection (3)
BO_FORCE, BO_DEFLECTION, BO_NCOL = 0, 3, 6
# damp_i: bodyA, dofA, bodyB, dofB, mode
DI_A, DI_ADOF, DI_B, DI_BDOF, DI_MODE = 0, 1, 2, 3, 4
#: Damper modes: the passive hydraulic damper; an MR damper commanded by force (the realised force
#: is the feasible one closest to the lagged command); an MR damper commanded by coil current; an MR
#: damper commanded by a force ratio r to the passive damper (the realised force is the feasible
#: one closest to r times the passive damper's force at this velocity; r = 1 is the passive damper);
#: an MR damper commanded by a force added to the passive damper's force at this velocity (the
#: realised force is the feasible one closest to the sum; 0 is the passive damper).
#: MODE_ACTIVE (issue 29 §2): a force actuator (``vehicle.actuator``) in parallel with the passive
#: hydraulic damper, or replacing it (DF_ACT_PARALLEL 0: the actuator then also carries the passive
#: damper's force at this velocity in its command, so a zero command emulates that damper); its
#: command (N, added to the passive force) is clipped to +-DF_ACT_FMAX, lagged first order with the
#: time constant DF_ACT_TAU (implicit Euler, as the MR lag), and an actuator at its stroke limit
#: DF_ACT_STROKE cannot push further out (``_actuator_stroke_gate``).
MODE_PASSIVE, MODE_MR_FORCE, MODE_MR_CURRENT, MODE_MR_DAMPING, MODE_MR_PASSIVE_OFFSET, MODE_ACTIVE = 0, 1, 2, 3, 4, 5
# damp_f: pA(3) pB(3) axis in A(3); passive: damping, blow-off force, post-blow-off ratio;
# MR (Bingham, smooth sign): viscous c0 off/on (N s/m), yield force off/max (N), current scale I0 (A),
# maximum current (A), smoothing velocity v0 (m/s), command lag time constant (s)
DF_PA, DF_PB, DF_AXIS, DF_C, DF_BLOW, DF_POST = 0, 3, 6, 9, 10, 11
# actuator (MODE_ACTIVE): force limit (N), stroke limit (m, from the static length), lag time constant
# 1 / (2 pi bandwidth) (s), efficiency of motoring and of regeneration (0-1], 1 in parallel with the
# passive damper / 0 replacing it
DF_C0_OFF, DF_C0_ON, DF_FC_OFF, DF_FC_MAX, DF_I0, DF_IMAX, DF_V0, DF_TAU = range(12, 20)
DF_ACT_FMAX, DF_ACT_STROKE, DF_ACT_TAU, DF_ACT_EFF, DF_ACT_PARALLEL, DF_NCOL = range(20, 26)
#: Fraction of the stroke limit over which an actuator's outward force fades to 0 (``_actuator_stroke_gate``).
ACTUATOR_STROKE_FADE = 0.1
# damp_out: relative velocity (m/s, extension +), stroke (m), force on B along the axis (N),
# lagged command (N or A: the MR damper's state; the actuator's lagged force), coil current (A),
# dissipated power (W)
# (the passive part's in MODE_ACTIVE); then the actuator's (MODE_ACTIVE, else 0): its force on B along the
# axis (N, included in DO_FORCE), mechanical power delivered, force x relative velocity (W, + motoring),
# electrical power drawn (W, - regenerated), and the integrals of the two since the reset (J)
DO_VREL, DO_STROKE, DO_FORCE, DO_STATE, DO_CURRENT, DO_POWER = range(6)
DO_ACT_FORCE, DO_ACT_POWER, DO_ACT_ELECTRIC, DO_ACT_WORK, DO_ACT_ENERGY, DO_NCOL = range(6, 12)
# car_out: s of the body CoM (m), speed along the track (m/s), traction force on the car (N)
CO_S, CO_V, CO_TRACTION, CO_NCOL = 0, 1, 2, 3
# gp: global parameters
# GP_SPIN_IN_KERNEL: 1 when the tyres are not MuJoCo bodies and their spin is integrated here
(GP_DT, GP_VREF, GP_KP, GP_KI, GP_FMAX, GP_FADE_START, GP_FADE_LEN, GP_HALF_WIDTH, GP_SLIP_FLOOR,
 GP_TRACK_DS, GP_PROF_DS, GP_IRR_GAIN, GP_SPIN_SIGN_EPS, GP_SENSORS_ON, GP_GRAVITY, GP_VELOCITY_TAU,
 GP_SPIN_IN_KERNEL, GP_NCOL) = range(18)
# scratch: [integral of speed error, bogie s guesses (nbogie), per bogie: beam point and tangent at
# its s, its world angular velocity, its CoM velocity (SC_PER_BOGIE values each)]; within a bogie's
# block (from o = SC_BOGIE_S0 + nbogie + SC_PER_BOGIE * b), SCB_*: the first of each 3-vector (world axes)
SC_INTEGRAL, SC_BOGIE_S0 = 0, 1
SCB_POINT, SCB_TANGENT, SCB_OMEGA, SCB_VELOCITY = 0, 3, 6, 9
SC_PER_BOGIE = SCB_VELOCITY + 3


# Ride sensors in the kernel. sens_points (n_cars*3, 3): floor points relative to each car body's
# CoM (front, centre, rear); with a flexible car body (n_cars*3, SP_NCOL): the point in the frame of
# the half it is on (from the car's centre, that half's origin), then that body's id and dof address
# as floats (SP_BODY, SP_DOF). A bank of N_FILTERS weighting filters per point, each fed the vertical or
# the lateral floor acceleration (FILTER_INPUT): Sperling B(f) vertical and lateral, ISO 2631-1 Wk
# (vertical) and Wd (lateral). sos (N_FILTERS*n_sections, 6), padded with pass-through sections;
# filt_state (n_channels, 2*n_sections); acc_accum (n_channels, 3) = [sum of squared weighted
# acceleration, samples, leaky-integrated raw acceleration = a velocity estimate (m/s), on the
# Sperling rows]. Channel = (car*3 + point)*N_FILTERS + filter. They process the previous step's
# qacc (one physics step late), at the physics rate, with no Python per step.
N_SENSOR_POINTS = 3
F_SPERLING_VERTICAL, F_SPERLING_LATERAL, F_ISO_WK, F_ISO_WD, N_FILTERS = range(5)
INPUT_VERTICAL, INPUT_LATERAL = 0, 1  # which floor acceleration a filter is fed
FILTER_INPUT = (INPUT_VERTICAL, INPUT_LATERAL, INPUT_VERTICAL, INPUT_LATERAL)  # by filter F_*
ACC_SUM, ACC_COUNT, ACC_VELOCITY, ACC_NCOL = 0, 1, 2, 3
SP_X, SP_BODY, SP_DOF, SP_NCOL = 0, 3, 4, 5


def scratch_size(n_bogies: int) -> int:
    return SC_BOGIE_S0 + (1 + SC_PER_BOGIE) * n_bogies


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _track_frame(frames, ds, s):
    """Beam frame at arc length s: cubic Hermite position, linearly interpolated unit vectors."""
    n = frames.shape[0]
    x = s / ds
    i = int(math.floor(x))
    if i < 0:
        i = 0
    elif i > n - 2:
        i = n - 2
    u = x - i
    if u < 0.0:
        u = 0.0
    elif u > 1.0:
        u = 1.0
    u2 = u * u
    u3 = u2 * u
    h00 = 2 * u3 - 3 * u2 + 1
    h10 = (u3 - 2 * u2 + u) * ds
    h01 = -2 * u3 + 3 * u2
    h11 = (u3 - u2) * ds
    a = frames[i]
    b = frames[i + 1]
    w0 = 1.0 - u
    px = h00 * a[0] + h10 * a[3] + h01 * b[0] + h11 * b[3]
    py = h00 * a[1] + h10 * a[4] + h01 * b[1] + h11 * b[4]
    pz = h00 * a[2] + h10 * a[5] + h01 * b[2] + h11 * b[5]
    tx = w0 * a[3] + u * b[3]
    ty = w0 * a[4] + u * b[4]
    tz = w0 * a[5] + u * b[5]
    nx = w0 * a[6] + u * b[6]
    ny = w0 * a[7] + u * b[7]
    nz = w0 * a[8] + u * b[8]
    ux = w0 * a[9] + u * b[9]
    uy = w0 * a[10] + u * b[10]
    uz = w0 * a[11] + u * b[11]
    return px, py, pz, tx, ty, tz, nx, ny, nz, ux, uy, uz


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _profile(profiles, ds, s, col):
    """Beam profile value and slope d/ds at s (linear interpolation; zero beyond the ends)."""
    n = profiles.shape[0]
    x = s / ds
    i = int(math.floor(x))
    if i < 0 or i > n - 2:
        return 0.0, 0.0
    u = x - i
    a = profiles[i, col]
    b = profiles[i + 1, col]
    return a + u * (b - a), (b - a) / ds


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _point_velocity(xpos, xmat, qvel, body, dof, px, py, pz):
    """World velocity of a world point rigidly attached to a free body."""
    wlx = qvel[dof + 3]
    wly = qvel[dof + 4]
    wlz = qvel[dof + 5]
    m = xmat[body]
    wx = m[0] * wlx + m[1] * wly + m[2] * wlz
    wy = m[3] * wlx + m[4] * wly + m[5] * wlz
    wz = m[6] * wlx + m[7] * wly + m[8] * wlz
    rx = px - xpos[body, 0]
    ry = py - xpos[body, 1]
    rz = pz - xpos[body, 2]
    return (qvel[dof] + wy * rz - wz * ry,
            qvel[dof + 1] + wz * rx - wx * rz,
            qvel[dof + 2] + wx * ry - wy * rx)


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _apply(wrench, xpos, body, px, py, pz, fx, fy, fz):
    """Accumulate a world force at world point p on a free body: force and moment about its origin.

    ``_flush`` turns the accumulated wrench into the free joint's generalized forces once per body
    and step (one rotation per body instead of one per force element).
    """
    rx = px - xpos[body, 0]
    ry = py - xpos[body, 1]
    rz = pz - xpos[body, 2]
    wrench[body, 0] += fx
    wrench[body, 1] += fy
    wrench[body, 2] += fz
    wrench[body, 3] += ry * fz - rz * fy
    wrench[body, 4] += rz * fx - rx * fz
    wrench[body, 5] += rx * fy - ry * fx


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _apply_torque(wrench, body, tx, ty, tz):
    """Accumulate a world torque on a free body."""
    wrench[body, 3] += tx
    wrench[body, 4] += ty
    wrench[body, 5] += tz


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _apply_tyre(wrench, qfrc, xpos, bogie, spin_dof, ax, ay, az, qx, qy, qz, px, py, pz, fx, fy, fz):
    """A force on a tyre hinged to a free bogie, at world point p = tyre centre + q.

    The tyre moves with the bogie except for its spin, so the force acts on the bogie's free joint
    as if applied at p, and on the spin hinge (world axis a) through its moment about the axle.
    """
    _apply(wrench, xpos, bogie, px, py, pz, fx, fy, fz)
    qfrc[spin_dof] += ax * (qy * fz - qz * fy) + ay * (qz * fx - qx * fz) + az * (qx * fy - qy * fx)


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _tyre_centre(spin_in_kernel, xpos, xmat, xipos, row, tyre_body, bogie):
    """World position of a tyre's centre: a point of its bogie (kernel spins), or its body's CoM."""
    if spin_in_kernel:
        cx, cy, cz = _local_to_world(xmat[bogie], row[TF_POS], row[TF_POS + 1], row[TF_POS + 2])
        return cx + xpos[bogie, 0], cy + xpos[bogie, 1], cz + xpos[bogie, 2]
    return xipos[tyre_body, 0], xipos[tyre_body, 1], xipos[tyre_body, 2]


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _runout(row, theta, theta_dot, n_harmonics):
    """Radial run-out e (m) of a tyre at the angle it has rolled, theta (rad), and its rate (m/s).

    theta = distance rolled along the beam / rolling radius, so each harmonic h has the spatial
    period 2 pi R_roll / h (the tyre's slip, about 1e-3, is neglected); e > 0 is a radius larger
    than nominal, i.e. more deflection at the contact.
    """
    e = 0.0
    e_rate = 0.0
    for h in range(n_harmonics):
        k = h + 1.0
        c = row[TF_RUNOUT_COS + h]
        s = row[TF_RUNOUT_SIN + h]
        ck = math.cos(k * theta)
        sk = math.sin(k * theta)
        e += c * ck + s * sk
        e_rate += k * theta_dot * (s * ck - c * sk)
    return e, e_rate


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _with_runout(row, s_t, s_dot, delta, dist_dot):
    """Deflection and deflection-rate terms of a tyre whose radius at the contact is R + e (its
    TF_RUNOUT columns; a round tyre, TF_RUNOUT_N = 0, is returned untouched): delta + e and
    dist_dot - de/dt, the tyre at arc length s_t rolling at s_dot along the beam."""
    n_harmonics = int(row[TF_RUNOUT_N])
    if n_harmonics > 0:
        r_roll = row[TF_ROLL_RADIUS]
        e, e_rate = _runout(row, s_t / r_roll, s_dot / r_roll, n_harmonics)
        return delta + e, dist_dot - e_rate
    return delta, dist_dot


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _rolling_directions(m, bnx, bny, bnz):
    """Rolling direction e (the bogie's x axis, rotation matrix ``m``, projected on the contact plane
    of normal bn) and the side direction bn x e, for the tyres of one station."""
    hn = m[0] * bnx + m[3] * bny + m[6] * bnz
    ex = m[0] - hn * bnx
    ey = m[3] - hn * bny
    ez = m[6] - hn * bnz
    inv = 1.0 / math.sqrt(ex * ex + ey * ey + ez * ez)
    ex *= inv
    ey *= inv
    ez *= inv
    return ex, ey, ez, bny * ez - bnz * ey, bnz * ex - bnx * ez, bnx * ey - bny * ex


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _slip_forces(kappa, tan_alpha, fn, c_kappa, c_alpha, mu):
    """Longitudinal and side force of a tyre in contact (N) from its slip ratio and slip-angle
    tangent, saturated on the friction ellipse mu * fn by tanh(|F| / limit); and that scale."""
    if abs(tan_alpha) < 0.05:
        alpha = tan_alpha * (1.0 - tan_alpha * tan_alpha * (1.0 / 3.0 - 0.2 * tan_alpha * tan_alpha))
    else:
        alpha = math.atan(tan_alpha)
    fl = c_kappa * kappa
    fs = -c_alpha * alpha
    f_lim = mu * fn
    # r^2 = (|F| / limit)^2 without the square root: the series below needs only r^2, and a tyre's
    # critical path is its latency (without the square root the tyre loop took 0.93-0.98 of its time)
    r2 = (fl * fl + fs * fs) / (f_lim * f_lim)
    if r2 > 0.04:  # r > 0.2
        ratio = math.sqrt(r2)
        scale = math.tanh(ratio) / ratio
    else:  # series of tanh(r)/r, error below 1e-7
        scale = 1.0 - r2 * (1.0 / 3.0 - r2 * (2.0 / 15.0 - r2 * (17.0 / 315.0)))
    return fl * scale, fs * scale, scale


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _slip_torque_slope(fn, scale, c_kappa, rroll, denom, ax, ay, az, qx, qy, qz, ex, ey, ez, nx, ny, nz):
    """d(axle torque of the contact force)/d(spin rate) (N m s/rad, <= 0): the stiff spin-slip
    coupling that ``_spin_tyre`` integrates implicitly. The longitudinal force's slope in the slip
    (with the friction saturation's scale at this slip, not its derivative) times the slip's in the spin."""
    if fn <= 0.0:
        return 0.0
    # d kappa / d w = rroll ((a x n) . e) / denom; d(torque)/d fl = a . (q x e)
    dk_dw = rroll * ((ay * nz - az * ny) * ex + (az * nx - ax * nz) * ey + (ax * ny - ay * nx) * ez) / denom
    lever = ax * (qy * ez - qz * ey) + ay * (qz * ex - qx * ez) + az * (qx * ey - qy * ex)
    slope = lever * c_kappa * scale * dk_dw
    return slope if slope < 0.0 else 0.0


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _spin_tyre(wrench, xpos, tyre_out, t, bogie, inertia, dt, wbx, wby, wbz, w_bogie, ax, ay, az, qx, qy, qz,
               px, py, pz, fx, fy, fz, tau_rr, tau_drive, slope):
    """A tyre whose spin is a kernel state: the bogie carries its mass and transverse inertia.

    The contact force acts on the bogie through the axle bearing, less its moment about the axle,
    which with the rolling resistance and the motor torque turns the tyre: I dw/dt = tau (exact for
    an axisymmetric rotor about its own axis). The step is explicit while the spin-slip coupling
    (``slope``) is slow against it and limited to the slip equilibrium when it is not, so no speed
    floor is needed for stability (an exponential update was tried: it gets the slip's quasi-static
    lag behind a changing rolling speed wrong by x/2, x = slope dt / I, 3 % in the tyre forces).
    The motor's reaction and the spin's gyroscopic moment, -I w (omega_bogie x a), act on the bogie.
    """
    tau_contact = ax * (qy * fz - qz * fy) + ay * (qz * fx - qx * fz) + az * (qx * fy - qy * fx)
    spin = tyre_out[t, TO_SPIN_ABS]
    h = inertia * spin
    react = -tau_contact - tau_drive
    _apply(wrench, xpos, bogie, px, py, pz, fx, fy, fz)
    _apply_torque(wrench, bogie, react * ax - h * (wby * az - wbz * ay), react * ay - h * (wbz * ax - wbx * az),
                  react * az - h * (wbx * ay - wby * ax))
    # explicit Euler while the spin-slip time constant I / |slope| is longer than the step (MuJoCo's
    # own scheme for the hinge formulation, and exact for the slip's quasi-static lag); past that,
    # the slip equilibrium reached within the step (a deadbeat update): stable at any stiffness
    gain = dt / inertia if slope * dt >= -inertia else -1.0 / slope
    spin_new = spin + (tau_contact + tau_rr + tau_drive) * gain
    tyre_out[t, TO_SPIN_ABS] = spin_new
    tyre_out[t, TO_SPIN] = spin - w_bogie
    tyre_out[t, TO_SPIN_ANGLE] += dt * (spin_new - w_bogie)


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _flush(qfrc, xmat, wrench, free_i):
    """Generalized forces of every free body from its accumulated world wrench.

    Free-joint dofs are [origin translation (world), rotation (body frame)], so the force enters
    unchanged and the moment about the origin rotated into the body frame: what MuJoCo's
    xfrc_applied would do, without its dense nv-wide Jacobian per body.
    """
    for k in range(free_i.shape[0]):
        body = free_i[k, BI_BODY]
        dof = free_i[k, BI_DOF]
        m = xmat[body]
        qfrc[dof] += wrench[body, 0]
        qfrc[dof + 1] += wrench[body, 1]
        qfrc[dof + 2] += wrench[body, 2]
        tx = wrench[body, 3]
        ty = wrench[body, 4]
        tz = wrench[body, 5]
        qfrc[dof + 3] += m[0] * tx + m[3] * ty + m[6] * tz
        qfrc[dof + 4] += m[1] * tx + m[4] * ty + m[7] * tz
        qfrc[dof + 5] += m[2] * tx + m[5] * ty + m[8] * tz


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _local_to_world(m, lx, ly, lz):
    return (m[0] * lx + m[1] * ly + m[2] * lz,
            m[3] * lx + m[4] * ly + m[5] * lz,
            m[6] * lx + m[7] * ly + m[8] * lz)


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _world_to_local(m, wx, wy, wz):
    return (m[0] * wx + m[3] * wy + m[6] * wz,
            m[1] * wx + m[4] * wy + m[7] * wz,
            m[2] * wx + m[5] * wy + m[8] * wz)


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _two_point_state(xpos, xmat, qvel, a, adof, b, bdof, p):
    """World positions and velocities of a two-body element's attachment points.

    ``p[0:3]`` is the point in A's frame and ``p[3:6]`` the point in B's frame (the bushing and the
    damper tables share this layout).
    """
    wax, way, waz = _local_to_world(xmat[a], p[0], p[1], p[2])
    pax = xpos[a, 0] + wax
    pay = xpos[a, 1] + way
    paz = xpos[a, 2] + waz
    wbx, wby, wbz = _local_to_world(xmat[b], p[3], p[4], p[5])
    pbx = xpos[b, 0] + wbx
    pby = xpos[b, 1] + wby
    pbz = xpos[b, 2] + wbz
    vax, vay, vaz = _point_velocity(xpos, xmat, qvel, a, adof, pax, pay, paz)
    vbx, vby, vbz = _point_velocity(xpos, xmat, qvel, b, bdof, pbx, pby, pbz)
    return pax, pay, paz, pbx, pby, pbz, vax, vay, vaz, vbx, vby, vbz


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def draft_gear_force(x, v, clearance, k1, knee, k2, c):
    """Bilinear draft-gear law with clearance: force opposing the axial deflection x (N).

    |x| <= clearance: 0; clearance < |x| <= knee: k1 (|x| - clearance);
    beyond: k1 (knee - clearance) + k2 (|x| - knee); plus damping c*v while engaged.
    """
    ax = abs(x)
    if ax <= clearance:
        return 0.0
    if ax <= knee:
        f = k1 * (ax - clearance)
    else:
        f = k1 * (knee - clearance) + k2 * (ax - knee)
    f = f if x > 0 else -f
    return f + c * v


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def passive_damper_force(v, c, blowoff, post_ratio):
    """Force along the damper axis on the B end (N): linear up to the blow-off force, then flatter."""
    f = c * abs(v)
    if f > blowoff:
        f = blowoff + post_ratio * (f - blowoff)
    return -f if v > 0 else f


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def mr_yield_force(current, fc_off, fc_max, i0, imax):
    """Yield force of the MR damper at a coil current: saturating exponential from off to max."""
    return fc_off + (fc_max - fc_off) * (1.0 - math.exp(-current / i0)) / (1.0 - math.exp(-imax / i0))


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def mr_force_magnitude(v, current, c0_off, c0_on, fc_off, fc_max, i0, imax, v0):
    """|force| of a Bingham MR damper with a smooth sign, at relative velocity v and a current."""
    c0 = c0_off + (c0_on - c0_off) * current / imax
    fc = mr_yield_force(current, fc_off, fc_max, i0, imax)
    return c0 * abs(v) + fc * math.tanh(abs(v) / v0)


# The floor accelerometers' formula, in one place for the two readers of it: the kernel's ride
# sensors below (the reward's weighted accelerations, compiled with fastmath like the rest of the
# kernel) and body_accelerations (the observation, read after mj_step, compiled without). Inlined
# into each, they keep their own compile flags. Both live in this file because numba's cache only
# notices a change of the file a cached function is in.
@nb.njit(inline="always", cache=True)
def body_specific_force(m, qacc, dof, gravity):
    """Body-frame specific force at the CoM of a free body: R^T (a - g_vec), g_vec = (0, 0, -g)."""
    ax = qacc[dof]
    ay = qacc[dof + 1]
    az = qacc[dof + 2] + gravity
    return (m[0] * ax + m[3] * ay + m[6] * az, m[1] * ax + m[4] * ay + m[7] * az,
            m[2] * ax + m[5] * ay + m[8] * az)


@nb.njit(inline="always", cache=True)
def floor_point_acceleration(fx, fy, fz, al0, al1, al2, w0, w1, w2, r0, r1, r2, gravity):
    """What an accelerometer at body point r (body frame, from the CoM) reads, the static 1 g taken
    off the vertical: f + alpha x r + w x (w x r), with f the CoM's body-frame specific force."""
    wr0 = w1 * r2 - w2 * r1
    wr1 = w2 * r0 - w0 * r2
    wr2 = w0 * r1 - w1 * r0
    return (fx + (al1 * r2 - al2 * r1) + (w1 * wr2 - w2 * wr1),
            fy + (al2 * r0 - al0 * r2) + (w2 * wr0 - w0 * wr2),
            fz + (al0 * r1 - al1 * r0) + (w0 * wr1 - w1 * wr0) - gravity)


@nb.njit(cache=True)
def body_accelerations(xmat, qvel, qacc, car_i, points, point_i, dt, gravity, out_lin, out_ang):
    """Fill out_lin (n_cars, n_points, 3) and out_ang (n_cars, 3) from the last step's qacc.

    ``points`` (n_cars, n_points, 3) are floor points in the frame of the body they are on, from its
    origin (the car body's CoM); ``point_i`` (n_cars, n_points, 2) that body's id and dof address (the
    car body, or the half of a flexible one); the angular channels are car_i's body's.
    xmat is still the pose at the start of the step (MuJoCo does not redo kinematics after
    integrating), so the start-of-step angular velocity qvel - dt*qacc is used with it.
    """
    for c in range(car_i.shape[0]):
        body = car_i[c, BI_BODY]
        dof = car_i[c, BI_DOF]
        fx, fy, fz = body_specific_force(xmat[body], qacc, dof, gravity)
        al0 = qacc[dof + 3]
        al1 = qacc[dof + 4]
        al2 = qacc[dof + 5]
        w0 = qvel[dof + 3] - dt * al0
        w1 = qvel[dof + 4] - dt * al1
        w2 = qvel[dof + 5] - dt * al2
        out_ang[c, 0] = al0
        out_ang[c, 1] = al1
        out_ang[c, 2] = al2
        for p in range(points.shape[1]):
            if point_i[c, p, 0] == body:
                lon, lat, vert = floor_point_acceleration(fx, fy, fz, al0, al1, al2, w0, w1, w2, points[c, p, 0],
                                                          points[c, p, 1], points[c, p, 2], gravity)
            else:  # a flexible body's other half
                pd = point_i[c, p, 1]
                gx, gy, gz = body_specific_force(xmat[point_i[c, p, 0]], qacc, pd, gravity)
                lon, lat, vert = floor_point_acceleration(
                    gx, gy, gz, qacc[pd + 3], qacc[pd + 4], qacc[pd + 5], qvel[pd + 3] - dt * qacc[pd + 3],
                    qvel[pd + 4] - dt * qacc[pd + 4], qvel[pd + 5] - dt * qacc[pd + 5], points[c, p, 0],
                    points[c, p, 1], points[c, p, 2], gravity)
            out_lin[c, p, 0] = lon
            out_lin[c, p, 1] = lat
            out_lin[c, p, 2] = vert


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _ride_sensors(xmat, qvel, qacc, car_i, sens_points, sos, filt_state, acc_accum, dt, gravity, tau):
    """Weighted floor accelerations of the last step, accumulated, and leaky velocity estimates."""
    n_sec = sos.shape[0] // N_FILTERS
    leak = dt / tau
    for c in range(car_i.shape[0]):
        dof = car_i[c, BI_DOF]
        fx, fy, fz = body_specific_force(xmat[car_i[c, BI_BODY]], qacc, dof, gravity)
        al0 = qacc[dof + 3]
        al1 = qacc[dof + 4]
        al2 = qacc[dof + 5]
        w0 = qvel[dof + 3]
        w1 = qvel[dof + 4]
        w2 = qvel[dof + 5]
        for p in range(N_SENSOR_POINTS):
            row = c * N_SENSOR_POINTS + p
            _, lat, vert = floor_point_acceleration(fx, fy, fz, al0, al1, al2, w0, w1, w2, sens_points[row, SP_X],
                                                    sens_points[row, SP_X + 1], sens_points[row, SP_X + 2],
                                                    gravity)
            for d in range(N_FILTERS):
                ch = row * N_FILTERS + d
                x = vert if FILTER_INPUT[d] == INPUT_VERTICAL else lat
                if d <= F_SPERLING_LATERAL:  # the Sperling rows' velocity estimate: leaky integral of raw acc.
                    acc_accum[ch, ACC_VELOCITY] += dt * x - leak * acc_accum[ch, ACC_VELOCITY]
                for k in range(n_sec):
                    cf = sos[d * n_sec + k]
                    z1 = filt_state[ch, 2 * k]
                    z2 = filt_state[ch, 2 * k + 1]
                    y = cf[0] * x + z1
                    filt_state[ch, 2 * k] = cf[1] * x - cf[4] * y + z2
                    filt_state[ch, 2 * k + 1] = cf[2] * x - cf[5] * y
                    x = y
                acc_accum[ch, ACC_SUM] += x * x
                acc_accum[ch, ACC_COUNT] += 1.0


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _filter_point(row, vert, lat, sos, filt_state, acc_accum, n_sec, dt, leak):
    """One floor point's weighting filters, accumulators and velocity estimates (as _ride_sensors)."""
    for d in range(N_FILTERS):
        ch = row * N_FILTERS + d
        x = vert if FILTER_INPUT[d] == INPUT_VERTICAL else lat
        if d <= F_SPERLING_LATERAL:
            acc_accum[ch, ACC_VELOCITY] += dt * x - leak * acc_accum[ch, ACC_VELOCITY]
        for k in range(n_sec):
            cf = sos[d * n_sec + k]
            z1 = filt_state[ch, 2 * k]
            z2 = filt_state[ch, 2 * k + 1]
            y = cf[0] * x + z1
            filt_state[ch, 2 * k] = cf[1] * x - cf[4] * y + z2
            filt_state[ch, 2 * k + 1] = cf[2] * x - cf[5] * y
            x = y
        acc_accum[ch, ACC_SUM] += x * x
        acc_accum[ch, ACC_COUNT] += 1.0


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _ride_sensors_by_point(xmat, qvel, qacc, sens_points, sos, filt_state, acc_accum, dt, gravity, tau):
    """_ride_sensors for a sensor table that names each point's body (SP_NCOL columns: a flexible
    car body's points are on its two halves). A separate function, so that the rigid body's
    sensors compile as they always have (their last bits follow the compiler's scheduling)."""
    n_sec = sos.shape[0] // N_FILTERS
    leak = dt / tau
    for row in range(sens_points.shape[0]):
        body = int(sens_points[row, SP_BODY])
        dof = int(sens_points[row, SP_DOF])
        fx, fy, fz = body_specific_force(xmat[body], qacc, dof, gravity)
        _, lat, vert = floor_point_acceleration(fx, fy, fz, qacc[dof + 3], qacc[dof + 4], qacc[dof + 5],
                                                qvel[dof + 3], qvel[dof + 4], qvel[dof + 5], sens_points[row, SP_X],
                                                sens_points[row, SP_X + 1], sens_points[row, SP_X + 2], gravity)
        _filter_point(row, vert, lat, sos, filt_state, acc_accum, n_sec, dt, leak)


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _cars(xpos, qvel, car_i, frames, track_ds, car_out):
    """Car bodies: position along the beam and speed (for traction and output); their mean speed."""
    n_cars = car_i.shape[0]
    v_mean = 0.0
    for c in range(n_cars):
        body = car_i[c, BI_BODY]
        dof = car_i[c, BI_DOF]
        # one Newton step from last step's value (error ~ curvature * (distance moved)^2)
        s_old = car_out[c, CO_S]
        fx, fy, fz, tx, ty, tz, _nx, _ny, _nz, _ux, _uy, _uz = _track_frame(frames, track_ds, s_old)
        s = s_old + (xpos[body, 0] - fx) * tx + (xpos[body, 1] - fy) * ty + (xpos[body, 2] - fz) * tz
        car_out[c, CO_S] = s
        v = qvel[dof] * tx + qvel[dof + 1] * ty + qvel[dof + 2] * tz
        car_out[c, CO_V] = v
        v_mean += v
    v_mean /= n_cars
    return v_mean


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _speed_controller(gp, scratch, car_out, v_mean, dt):
    """Train speed controller: one notch for every motor, as from a single master controller."""
    err = gp[GP_VREF] - v_mean
    f_max = gp[GP_FMAX]
    integ = scratch[SC_INTEGRAL]
    f_trac = gp[GP_KP] * err + gp[GP_KI] * integ
    if abs(f_trac) < f_max or f_trac * err < 0.0:
        integ += err * dt  # anti-windup: stop integrating while saturated in the same direction
        scratch[SC_INTEGRAL] = integ
    if f_trac > f_max:
        f_trac = f_max
    elif f_trac < -f_max:
        f_trac = -f_max
    for c in range(car_out.shape[0]):
        car_out[c, CO_TRACTION] = f_trac


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _fade_gain(gp, car_out):
    """The irregularity gain: faded in by the distance the head car has travelled."""
    gain = gp[GP_IRR_GAIN]
    fade_len = gp[GP_FADE_LEN]
    if fade_len > 0.0:
        travelled = car_out[0, CO_S] - gp[GP_FADE_START]
        if travelled <= 0.0:
            gain = 0.0
        elif travelled < fade_len:
            gain *= 0.5 - 0.5 * math.cos(math.pi * travelled / fade_len)
    return gain


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _bogies(xpos, xmat, qvel, bogie_i, frames, track_ds, scratch):
    """Bogies: position along the beam, the beam point and tangent there, their velocities (scratch)."""
    n_bogies = bogie_i.shape[0]
    frame_base = SC_BOGIE_S0 + n_bogies
    for b in range(n_bogies):
        body = bogie_i[b, BI_BODY]
        # one Newton step from last step's value (error ~ curvature * (distance moved)^2); the beam
        # point at the new s is the tangent line's, to the same order
        s_old = scratch[SC_BOGIE_S0 + b]
        fx, fy, fz, tx, ty, tz, _nx, _ny, _nz, _ux, _uy, _uz = _track_frame(frames, track_ds, s_old)
        ds_b = (xpos[body, 0] - fx) * tx + (xpos[body, 1] - fy) * ty + (xpos[body, 2] - fz) * tz
        sb = s_old + ds_b
        scratch[SC_BOGIE_S0 + b] = sb
        fx += ds_b * tx
        fy += ds_b * ty
        fz += ds_b * tz
        o = frame_base + SC_PER_BOGIE * b
        scratch[o + SCB_POINT] = fx
        scratch[o + SCB_POINT + 1] = fy
        scratch[o + SCB_POINT + 2] = fz
        scratch[o + SCB_TANGENT] = tx
        scratch[o + SCB_TANGENT + 1] = ty
        scratch[o + SCB_TANGENT + 2] = tz
        dof = bogie_i[b, BI_DOF]
        wx, wy, wz = _local_to_world(xmat[body], qvel[dof + 3], qvel[dof + 4], qvel[dof + 5])
        scratch[o + SCB_OMEGA] = wx
        scratch[o + SCB_OMEGA + 1] = wy
        scratch[o + SCB_OMEGA + 2] = wz
        scratch[o + SCB_VELOCITY] = qvel[dof]
        scratch[o + SCB_VELOCITY + 1] = qvel[dof + 1]
        scratch[o + SCB_VELOCITY + 2] = qvel[dof + 2]


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _tyres(xpos, xmat, xipos, qvel, qfrc, tyre_i, tyre_f, bogie_i, gp, frames, profiles, scratch, tyre_out,
           car_out, wrench, track_ds, prof_ds, half_w, v_floor, dt, gain):
    """Tyres: radial, side and longitudinal forces on the bogies, and the spins."""
    frame_base = SC_BOGIE_S0 + bogie_i.shape[0]
    n_run_per_car = 0
    for t in range(tyre_i.shape[0]):
        if tyre_i[t, TI_KIND] == RUNNING and tyre_i[t, TI_CAR] == 0:
            n_run_per_car += 1
    spin_in_kernel = gp[GP_SPIN_IN_KERNEL] > 0.0
    for t in range(tyre_i.shape[0]):
        tb = tyre_i[t, TI_BODY]
        bi = tyre_i[t, TI_BOGIE]
        bb = bogie_i[bi, BI_BODY]
        kind = tyre_i[t, TI_KIND]
        side = tyre_f[t, TF_SIDE]
        radius = tyre_f[t, TF_RADIUS]
        cx, cy, cz = _tyre_centre(spin_in_kernel, xpos, xmat, xipos, tyre_f[t], tb, bb)
        # beam frame at the tyre's station: one Newton step from the bogie's projection
        o = frame_base + SC_PER_BOGIE * bi
        if tyre_i[t, TI_NEW_STATION] == 1:
            s_t = (scratch[SC_BOGIE_S0 + bi] + (cx - scratch[o + SCB_POINT]) * scratch[o + SCB_TANGENT]
                   + (cy - scratch[o + SCB_POINT + 1]) * scratch[o + SCB_TANGENT + 1]
                   + (cz - scratch[o + SCB_POINT + 2]) * scratch[o + SCB_TANGENT + 2])
            px, py, pz, tx, ty, tz, nx, ny, nz, ux, uy, uz = _track_frame(frames, track_ds, s_t)
        prof, slope = _profile(profiles, prof_ds, s_t, tyre_i[t, TI_PROFILE])
        prof *= gain
        slope *= gain
        if kind == RUNNING:
            vx_, vy_, vz_ = ux, uy, uz  # running surface normal: beam "up"
            offset = 0.0
            sgn = 1.0
        else:
            vx_, vy_, vz_ = side * nx, side * ny, side * nz  # side face normal, pointing outward
            offset = half_w
            sgn = side
        rx = cx - px
        ry = cy - py
        rz = cz - pz
        dist = rx * vx_ + ry * vy_ + rz * vz_ - offset - sgn * prof
        delta = radius - dist
        # tyre centre velocity from the bogie's rigid motion
        rbx = cx - xpos[bb, 0]
        rby = cy - xpos[bb, 1]
        rbz = cz - xpos[bb, 2]
        vcx = scratch[o + SCB_VELOCITY] + scratch[o + SCB_OMEGA + 1] * rbz - scratch[o + SCB_OMEGA + 2] * rby
        vcy = scratch[o + SCB_VELOCITY + 1] + scratch[o + SCB_OMEGA + 2] * rbx - scratch[o + SCB_OMEGA] * rbz
        vcz = scratch[o + SCB_VELOCITY + 2] + scratch[o + SCB_OMEGA] * rby - scratch[o + SCB_OMEGA + 1] * rbx
        s_dot = vcx * tx + vcy * ty + vcz * tz
        dist_dot = vcx * vx_ + vcy * vy_ + vcz * vz_ - sgn * slope * s_dot
        delta, dist_dot = _with_runout(tyre_f[t], s_t, s_dot, delta, dist_dot)
        fn = 0.0
        fs = 0.0
        fl = 0.0
        if delta > 0.0:
            fn = tyre_f[t, TF_K] * delta - tyre_f[t, TF_C] * dist_dot
            if fn < 0.0:
                fn = 0.0
        tyre_out[t, TO_DEFLECTION] = delta
        # rolling direction: the bogie's x axis projected on the contact plane; the side direction
        # normal x rolling. Both tyres of a station share them (the side flips with the face).
        m = xmat[bb]
        if tyre_i[t, TI_NEW_STATION] == 1:
            if kind == RUNNING:
                ex, ey, ez, s0x, s0y, s0z = _rolling_directions(m, ux, uy, uz)
            else:
                ex, ey, ez, s0x, s0y, s0z = _rolling_directions(m, nx, ny, nz)
        face = 1.0 if kind == RUNNING else side
        sx = face * s0x
        sy = face * s0y
        sz = face * s0z
        # contact point and its slip velocity (tyre spin included)
        if kind == RUNNING:  # spin axis: the bogie's y axis for running tyres, its z axis for side tyres
            ax, ay, az = m[1], m[4], m[7]
        else:
            ax, ay, az = m[2], m[5], m[8]
        reff = radius - (delta if delta > 0.0 else 0.0)
        qx = -reff * vx_  # contact point relative to the tyre centre
        qy = -reff * vy_
        qz = -reff * vz_
        rroll = tyre_f[t, TF_ROLL_RADIUS]
        spin_dof = tyre_i[t, TI_SPIN_DOF]
        if spin_in_kernel:  # relative spin = absolute axial rate - the bogie's rate about the axle
            w_bogie = (scratch[o + SCB_OMEGA] * ax + scratch[o + SCB_OMEGA + 1] * ay
                       + scratch[o + SCB_OMEGA + 2] * az)
            w = tyre_out[t, TO_SPIN_ABS] - w_bogie
        else:
            w = qvel[spin_dof]
        slx = vcx - w * rroll * (ay * vz_ - az * vy_)
        sly = vcy - w * rroll * (az * vx_ - ax * vz_)
        slz = vcz - w * rroll * (ax * vy_ - ay * vx_)
        v_roll = vcx * ex + vcy * ey + vcz * ez
        denom = abs(v_roll)
        if denom < v_floor:
            denom = v_floor
        scale = 1.0
        if fn > 0.0:
            fl, fs, scale = _slip_forces(-(slx * ex + sly * ey + slz * ez) / denom,
                                         (vcx * sx + vcy * sy + vcz * sz) / denom, fn, tyre_f[t, TF_CKAPPA],
                                         tyre_f[t, TF_CALPHA], tyre_f[t, TF_MU])
        fx = fn * vx_ + fl * ex + fs * sx
        fy = fn * vy_ + fl * ey + fs * sy
        fz = fn * vz_ + fl * ez + fs * sz
        # rolling resistance: a moment from the contact patch opposing the spin
        wr = w / gp[GP_SPIN_SIGN_EPS]
        sign_w = math.tanh(wr) if abs(wr) < 20.0 else (1.0 if wr > 0 else -1.0)
        tau_rr = -tyre_f[t, TF_FRR] * fn * rroll * sign_w
        # traction motor torque, between bogie and tyre
        tau_drive = car_out[tyre_i[t, TI_CAR], CO_TRACTION] * radius / n_run_per_car if kind == RUNNING else 0.0
        if spin_in_kernel:
            _spin_tyre(wrench, xpos, tyre_out, t, bb, tyre_f[t, TF_SPIN_INERTIA], dt,
                       scratch[o + SCB_OMEGA], scratch[o + SCB_OMEGA + 1], scratch[o + SCB_OMEGA + 2], w_bogie,
                       ax, ay, az, qx, qy, qz, cx + qx, cy + qy, cz + qz, fx, fy, fz, tau_rr, tau_drive,
                       _slip_torque_slope(fn, scale, tyre_f[t, TF_CKAPPA], rroll, denom,
                                          ax, ay, az, qx, qy, qz, ex, ey, ez, vx_, vy_, vz_))
        else:
            _apply_tyre(wrench, qfrc, xpos, bb, spin_dof, ax, ay, az, qx, qy, qz, cx + qx, cy + qy, cz + qz,
                        fx, fy, fz)
            _apply_torque(wrench, bb, tau_rr * ax, tau_rr * ay, tau_rr * az)
            qfrc[spin_dof] += tau_rr
            qfrc[spin_dof] += tau_drive  # the hinge carries the motor's reaction to the bogie
            tyre_out[t, TO_SPIN] = w
        tyre_out[t, TO_RADIAL] = fn
        tyre_out[t, TO_SIDE] = fs
        tyre_out[t, TO_LONG] = fl


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _bushings(xpos, xmat, qvel, bush_i, bush_f, bush_out, wrench):
    """Bushings: air springs, traction links, bump stops, coupler rubber joints and draft gears."""
    for e in range(bush_i.shape[0]):
        a = bush_i[e, BU_A]
        adof = bush_i[e, BU_ADOF]
        bb = bush_i[e, BU_B]
        bdof = bush_i[e, BU_BDOF]
        p = bush_f[e]
        ma = xmat[a]
        mb = xmat[bb]
        pax, pay, paz, pbx, pby, pbz, vax, vay, vaz, vbx, vby, vbz = _two_point_state(
            xpos, xmat, qvel, a, adof, bb, bdof, p)
        dx, dy, dz = _world_to_local(ma, pbx - pax, pby - pay, pbz - paz)
        rvx, rvy, rvz = _world_to_local(ma, vbx - vax, vby - vay, vbz - vaz)
        d3 = (dx, dy, dz)
        v3 = (rvx, rvy, rvz)
        f_loc0 = 0.0
        f_loc1 = 0.0
        f_loc2 = 0.0
        for k in range(3):
            f = p[BF_F0 + k] + p[BF_K + k] * d3[k] + p[BF_C + k] * v3[k]
            gap = p[BF_GAP + k]
            kg = p[BF_KGAP + k]
            if kg > 0.0 and abs(d3[k]) > gap:
                f += kg * (abs(d3[k]) - gap) * (1.0 if d3[k] > 0 else -1.0)
            if k == 0 and p[BF_DRAFT_ON] > 0.0:
                f += draft_gear_force(d3[0], v3[0], p[BF_CLEAR], p[BF_K1], p[BF_KNEE], p[BF_K2],
                                      p[BF_CDRAFT] if abs(d3[0]) > p[BF_CLEAR] else 0.0)
            if k == 0:
                f_loc0 = f
            elif k == 1:
                f_loc1 = f
            else:
                f_loc2 = f
        bush_out[e, BO_FORCE] = f_loc0
        bush_out[e, BO_FORCE + 1] = f_loc1
        bush_out[e, BO_FORCE + 2] = f_loc2
        bush_out[e, BO_DEFLECTION] = dx
        bush_out[e, BO_DEFLECTION + 1] = dy
        bush_out[e, BO_DEFLECTION + 2] = dz
        fwx, fwy, fwz = _local_to_world(ma, f_loc0, f_loc1, f_loc2)
        # both forces act at the midpoint of the two attachment points: applied at pA and pB they
        # would leave a net couple (pA - pB) x F as soon as the element shears
        mx = 0.5 * (pax + pbx)
        my = 0.5 * (pay + pby)
        mz = 0.5 * (paz + pbz)
        _apply(wrench, xpos, a, mx, my, mz, fwx, fwy, fwz)
        _apply(wrench, xpos, bb, mx, my, mz, -fwx, -fwy, -fwz)
        if bush_i[e, BU_PARTNER] < 0 and (p[BF_KROT] > 0.0 or p[BF_KROT + 1] > 0.0 or p[BF_KROT + 2] > 0.0
                                          or p[BF_CROT] > 0.0 or p[BF_CROT + 1] > 0.0 or p[BF_CROT + 2] > 0.0):
            th0, th1, th2 = _relative_rotation(ma, mb)
            wa0, wa1, wa2 = qvel[adof + 3], qvel[adof + 4], qvel[adof + 5]
            wb0, wb1, wb2 = _rate_in_frame(ma, mb, qvel, bdof)
            t0 = p[BF_KROT] * th0 + p[BF_CROT] * (wb0 - wa0)
            t1 = p[BF_KROT + 1] * th1 + p[BF_CROT + 1] * (wb1 - wa1)
            t2 = p[BF_KROT + 2] * th2 + p[BF_CROT + 2] * (wb2 - wa2)
            twx, twy, twz = _local_to_world(ma, t0, t1, t2)
            _apply_torque(wrench, a, twx, twy, twz)
            _apply_torque(wrench, bb, -twx, -twy, -twz)


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _relative_rotation(ma, mb):
    """Small-angle rotation of frame B in frame A's axes: vee(Rrel - Rrel^T)/2, Rrel = Ra^T Rb."""
    r12 = ma[0] * mb[1] + ma[3] * mb[4] + ma[6] * mb[7]
    r21 = ma[1] * mb[0] + ma[4] * mb[3] + ma[7] * mb[6]
    r13 = ma[0] * mb[2] + ma[3] * mb[5] + ma[6] * mb[8]
    r31 = ma[2] * mb[0] + ma[5] * mb[3] + ma[8] * mb[6]
    r23 = ma[1] * mb[2] + ma[4] * mb[5] + ma[7] * mb[8]
    r32 = ma[2] * mb[1] + ma[5] * mb[4] + ma[8] * mb[7]
    return 0.5 * (r32 - r23), 0.5 * (r13 - r31), 0.5 * (r21 - r12)


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _rate_in_frame(ma, mb, qvel, bdof):
    """Body B's angular velocity (its free joint's, in B's frame) in frame A's axes."""
    wbw0, wbw1, wbw2 = _local_to_world(mb, qvel[bdof + 3], qvel[bdof + 4], qvel[bdof + 5])
    return _world_to_local(ma, wbw0, wbw1, wbw2)


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _implicit_bar_joints(xmat, qvel, bush_i, bush_f, wrench, dt):
    """Rotational springs and dampers of a coupler bar's two joints, linearly implicit in the bar.

    The bar is light (2 kg m^2 about its axis) between two heavy car bodies, so stiff joints make
    its own rotation a mode of several hundred Hz (250 and 500 Hz at 1e7 N m/rad, 0.65 and 1.6 kHz
    at 1e8) that MuJoCo's explicit Euler step cannot follow. Per bar axis i the
    joints' torques are taken at the end of the step: tau_j = K_j th_j + (dt K_j + C_j)(w_j - W),
    with W the bar's rate after the step from I (W - w) = dt (sum_j tau_j + tau_t) (tau_t: the
    moment of the joints' translational forces, already in ``wrench``), the car bodies' rates w_j
    held. Solved for W in closed form, this is backward Euler for the bar's rotation (stable at any
    stiffness; it damps the bar's own mode where dt*omega is large) and leaves the cars' coupling
    as it is: with the bar turning with the cars, tau_j = K_j th_j exactly. MuJoCo's step then
    reproduces W up to the bar's gyroscopic term w x I w (second order in its small rates), since
    only these joints act on the bar (physics.assembly checks that). An axis flagged explicit (BF_IMPLICIT 0)
    takes tau_j = K_j th_j + C_j (w_j - w), the explicit torque. Rows with ``BU_PARTNER`` >= 0 come
    in pairs; the first of a pair does the pair.
    """
    for e in range(bush_i.shape[0]):
        f = bush_i[e, BU_PARTNER]
        if f <= e:
            continue
        bar = bush_i[e, BU_A]
        bar_dof = bush_i[e, BU_ADOF]
        mbar = xmat[bar]
        p = bush_f[e]
        q = bush_f[f]
        car_e = bush_i[e, BU_B]
        car_f = bush_i[f, BU_B]
        mce = xmat[car_e]
        mcf = xmat[car_f]
        the = _relative_rotation(mbar, mce)
        thf = _relative_rotation(mbar, mcf)
        we = _rate_in_frame(mbar, mce, qvel, bush_i[e, BU_BDOF])
        wf = _rate_in_frame(mbar, mcf, qvel, bush_i[f, BU_BDOF])
        tt = _world_to_local(mbar, wrench[bar, 3], wrench[bar, 4], wrench[bar, 5])
        te0 = 0.0
        te1 = 0.0
        te2 = 0.0
        tf0 = 0.0
        tf1 = 0.0
        tf2 = 0.0
        for i in range(3):
            inertia = p[BF_IA + i]
            ke = p[BF_KROT + i]
            kf = q[BF_KROT + i]
            se = dt * ke + p[BF_CROT + i]
            sf = dt * kf + q[BF_CROT + i]
            if p[BF_IMPLICIT + i] > 0.0:
                w_after = ((inertia * qvel[bar_dof + 3 + i]
                            + dt * (ke * the[i] + se * we[i] + kf * thf[i] + sf * wf[i] + tt[i]))
                           / (inertia + dt * (se + sf)))
            else:
                w_after = qvel[bar_dof + 3 + i]
                se = p[BF_CROT + i]
                sf = q[BF_CROT + i]
            tau_e = ke * the[i] + se * (we[i] - w_after)
            tau_f = kf * thf[i] + sf * (wf[i] - w_after)
            if i == 0:
                te0, tf0 = tau_e, tau_f
            elif i == 1:
                te1, tf1 = tau_e, tau_f
            else:
                te2, tf2 = tau_e, tau_f
        ex, ey, ez = _local_to_world(mbar, te0, te1, te2)
        fx, fy, fz = _local_to_world(mbar, tf0, tf1, tf2)
        _apply_torque(wrench, bar, ex + fx, ey + fy, ez + fz)
        _apply_torque(wrench, car_e, -ex, -ey, -ez)
        _apply_torque(wrench, car_f, -fx, -fy, -fz)


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _actuator_stroke_gate(force, stroke, limit):
    """The actuator's force with its outward part faded out at the end of its stroke: a force that
    would extend the stroke beyond +limit (force > 0 there) or compress it beyond -limit (force < 0)
    falls linearly from full at (1 - ACTUATOR_STROKE_FADE) * limit to 0 at the limit and stays 0
    beyond (the actuator's end-of-travel protection; the suspension's own stops are the model's
    elsewhere). A force pulling back towards the centre is never cut."""
    if force * stroke <= 0.0:
        return force
    band = ACTUATOR_STROKE_FADE * limit
    x = (limit - abs(stroke)) / band
    if x >= 1.0:
        return force
    if x <= 0.0:
        return 0.0
    return force * x


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _actuator(p, v, stroke, command, damp_out, e, dt):
    """MODE_ACTIVE: the total force on B (N) of the passive damper (where in parallel) and the force
    actuator, whose state (lagged force), power and energies go into ``damp_out`` row e.

    Command: ``command`` (N) plus, where the actuator replaces the damper, the passive damper's force
    at this velocity, clipped to the force limit; lag: implicit Euler of tau dF/dt = F_cmd - F; the
    stroke gate after it. Electrical power P_e = P_m / eta where the actuator delivers power
    (P_m = F v > 0, motoring) and P_e = eta P_m where it absorbs it (regenerating, P_e < 0)."""
    passive = passive_damper_force(v, p[DF_C], p[DF_BLOW], p[DF_POST])
    parallel = p[DF_ACT_PARALLEL] > 0.0
    want = command if parallel else command + passive
    f_max = p[DF_ACT_FMAX]
    want = min(max(want, -f_max), f_max)
    lag = dt / (p[DF_ACT_TAU] + dt)
    state = damp_out[e, DO_STATE] + lag * (want - damp_out[e, DO_STATE])
    damp_out[e, DO_STATE] = state
    f_act = _actuator_stroke_gate(state, stroke, p[DF_ACT_STROKE])
    p_mech = f_act * v
    eta = p[DF_ACT_EFF]
    p_elec = p_mech / eta if p_mech > 0.0 else p_mech * eta
    damp_out[e, DO_ACT_FORCE] = f_act
    damp_out[e, DO_ACT_POWER] = p_mech
    damp_out[e, DO_ACT_ELECTRIC] = p_elec
    damp_out[e, DO_ACT_WORK] += p_mech * dt
    damp_out[e, DO_ACT_ENERGY] += p_elec * dt
    return f_act + passive if parallel else f_act


@nb.njit(inline="always", cache=True, fastmath=True, error_model="numpy")
def _dampers(xpos, xmat, qvel, damp_i, damp_f, damp_cmd, damp_out, wrench, dt):
    """Dampers: the slots a semi-active controller takes over (passive, or an MR damper by mode)."""
    for e in range(damp_i.shape[0]):
        a = damp_i[e, DI_A]
        adof = damp_i[e, DI_ADOF]
        bb = damp_i[e, DI_B]
        bdof = damp_i[e, DI_BDOF]
        p = damp_f[e]
        ma = xmat[a]
        pax, pay, paz, pbx, pby, pbz, vax, vay, vaz, vbx, vby, vbz = _two_point_state(
            xpos, xmat, qvel, a, adof, bb, bdof, p)
        nx_, ny_, nz_ = _local_to_world(ma, p[DF_AXIS], p[DF_AXIS + 1], p[DF_AXIS + 2])
        v = (vbx - vax) * nx_ + (vby - vay) * ny_ + (vbz - vaz) * nz_
        stroke = (pbx - pax) * nx_ + (pby - pay) * ny_ + (pbz - paz) * nz_
        mode = damp_i[e, DI_MODE]
        current = 0.0
        if mode == MODE_PASSIVE:
            f = passive_damper_force(v, p[DF_C], p[DF_BLOW], p[DF_POST])
        elif mode == MODE_ACTIVE:
            f = _actuator(p, v, stroke, damp_cmd[e], damp_out, e, dt)
        else:
            # first-order lag of the command (coil inductance and field build-up), implicit Euler
            lag = dt / (p[DF_TAU] + dt)
            state = damp_out[e, DO_STATE] + lag * (damp_cmd[e] - damp_out[e, DO_STATE])
            damp_out[e, DO_STATE] = state
            imax = p[DF_IMAX]
            f_min = mr_force_magnitude(v, 0.0, p[DF_C0_OFF], p[DF_C0_ON], p[DF_FC_OFF], p[DF_FC_MAX],
                                       p[DF_I0], imax, p[DF_V0])
            if mode == MODE_MR_CURRENT:
                current = min(max(state, 0.0), imax)
                mag = mr_force_magnitude(v, current, p[DF_C0_OFF], p[DF_C0_ON], p[DF_FC_OFF],
                                         p[DF_FC_MAX], p[DF_I0], imax, p[DF_V0])
            else:
                # the feasible dissipative force closest to the command: opposite to v, between the
                # off-state and the full-current force at this velocity
                f_max = mr_force_magnitude(v, imax, p[DF_C0_OFF], p[DF_C0_ON], p[DF_FC_OFF],
                                           p[DF_FC_MAX], p[DF_I0], imax, p[DF_V0])
                if mode == MODE_MR_DAMPING:
                    # the force ratio is what lags (the coil's field); the force follows the velocity
                    # at once, as in the hydraulic damper, so r = 1 reproduces it wherever the MR can
                    want = max(state, 0.0) * abs(passive_damper_force(v, p[DF_C], p[DF_BLOW], p[DF_POST]))
                else:
                    desired = state
                    if mode == MODE_MR_PASSIVE_OFFSET:
                        # the lagged offset on top of the passive force at this instant's velocity
                        desired += passive_damper_force(v, p[DF_C], p[DF_BLOW], p[DF_POST])
                    want = -desired if v > 0 else desired  # commanded magnitude in the dissipative sense
                mag = min(max(want, f_min), f_max)
                current = -1.0  # not computed per step: see mr_current_for_force
            f = -mag if v > 0 else mag
        damp_out[e, DO_CURRENT] = current
        if mode == MODE_ACTIVE:
            damp_out[e, DO_POWER] = -(f - damp_out[e, DO_ACT_FORCE]) * v  # the passive part's dissipation
        else:
            damp_out[e, DO_POWER] = -f * v
        damp_out[e, DO_VREL] = v
        damp_out[e, DO_STROKE] = stroke
        damp_out[e, DO_FORCE] = f
        mx = 0.5 * (pax + pbx)  # action and reaction at one point: no spurious couple
        my = 0.5 * (pay + pby)
        mz = 0.5 * (paz + pbz)
        _apply(wrench, xpos, bb, mx, my, mz, f * nx_, f * ny_, f * nz_)
        _apply(wrench, xpos, a, mx, my, mz, -f * nx_, -f * ny_, -f * nz_)


#: The kernel's arrays in compute_forces' argument order: (name, "f" float64 or "i" int64, ndim).
#: The one declaration of the interface: the callback's registry rows and its call are made from
#: it, the simulator's arrays are checked against it when registered, and the signature below is
#: checked against it when this module is imported.
KERNEL_ARRAYS: tuple[tuple[str, str, int], ...] = (
    ("xpos", "f", 2), ("xmat", "f", 2), ("xipos", "f", 2), ("qvel", "f", 1), ("qfrc", "f", 1),
    ("tyre_i", "i", 2), ("tyre_f", "f", 2), ("bogie_i", "i", 2), ("car_i", "i", 2), ("bush_i", "i", 2),
    ("bush_f", "f", 2), ("damp_i", "i", 2), ("damp_f", "f", 2), ("damp_cmd", "f", 1),
    ("gp", "f", 1), ("frames", "f", 2), ("profiles", "f", 2), ("scratch", "f", 1), ("tyre_out", "f", 2),
    ("bush_out", "f", 2), ("damp_out", "f", 2), ("car_out", "f", 2),
    ("qacc", "f", 1), ("sens_points", "f", 2), ("sos", "f", 2), ("filt_state", "f", 2), ("acc_accum", "f", 2),
    ("wrench", "f", 2), ("free_i", "i", 2),
)


@nb.njit(cache=True, fastmath=True, error_model="numpy")
def compute_forces(xpos, xmat, xipos, qvel, qfrc,
                   tyre_i, tyre_f, bogie_i, car_i, bush_i, bush_f, damp_i, damp_f, damp_cmd,
                   gp, frames, profiles, scratch, tyre_out, bush_out, damp_out, car_out,
                   qacc, sens_points, sos, filt_state, acc_accum, wrench, free_i):
    """Write every force element's generalized force into qfrc for the current state (one step)."""
    if gp[GP_SENSORS_ON] > 0.0:
        if sens_points.shape[1] == SP_NCOL:
            _ride_sensors_by_point(xmat, qvel, qacc, sens_points, sos, filt_state, acc_accum, gp[GP_DT],
                                   gp[GP_GRAVITY], gp[GP_VELOCITY_TAU])
        else:
            _ride_sensors(xmat, qvel, qacc, car_i, sens_points, sos, filt_state, acc_accum, gp[GP_DT],
                          gp[GP_GRAVITY], gp[GP_VELOCITY_TAU])
    qfrc[:] = 0.0
    for k in range(free_i.shape[0]):
        for j in range(6):
            wrench[free_i[k, BI_BODY], j] = 0.0
    track_ds = gp[GP_TRACK_DS]
    prof_ds = gp[GP_PROF_DS]
    half_w = gp[GP_HALF_WIDTH]
    v_floor = gp[GP_SLIP_FLOOR]
    dt = gp[GP_DT]

    v_mean = _cars(xpos, qvel, car_i, frames, track_ds, car_out)
    _speed_controller(gp, scratch, car_out, v_mean, dt)
    gain = _fade_gain(gp, car_out)
    _bogies(xpos, xmat, qvel, bogie_i, frames, track_ds, scratch)
    _tyres(xpos, xmat, xipos, qvel, qfrc, tyre_i, tyre_f, bogie_i, gp, frames, profiles, scratch, tyre_out,
           car_out, wrench, track_ds, prof_ds, half_w, v_floor, dt, gain)
    _bushings(xpos, xmat, qvel, bush_i, bush_f, bush_out, wrench)
    _implicit_bar_joints(xmat, qvel, bush_i, bush_f, wrench, dt)
    _dampers(xpos, xmat, qvel, damp_i, damp_f, damp_cmd, damp_out, wrench, dt)
    _flush(qfrc, xmat, wrench, free_i)


def _check_interface() -> None:
    """compute_forces' parameters are KERNEL_ARRAYS' names, in order (both are edited by hand)."""
    params = tuple(inspect.signature(compute_forces.py_func).parameters)
    declared = tuple(name for name, _, _ in KERNEL_ARRAYS)
    for i, (param, name) in enumerate(itertools.zip_longest(params, declared)):
        if param != name:
            raise ImportError(f"physics.kernel: compute_forces' argument {i} is {param!r} but KERNEL_ARRAYS "
                              f"declares {name!r} there; keep the two in the same order")


_check_interface()


def mr_force_magnitude_N(v_mps: float | np.ndarray, current_A: float | np.ndarray, damp_f: np.ndarray) -> np.ndarray:
    """|force| (N) of each ``damp_f`` row's MR damper at relative velocity v (m/s) and coil current (A),
    numpy-vectorised: the Python side's one copy of ``mr_force_magnitude``'s Bingham law (the kernel
    keeps its compiled scalar one; tests/physics/test_dampers.py holds the two equal on a grid).
    Written as interpolations ``off * (1 - s) + on * s`` so that the off state and full current
    give ``c0_off``/``fc_off`` and ``c0_on``/``fc_max`` exactly."""
    p = damp_f
    v = np.abs(np.asarray(v_mps, dtype=float))
    current = np.asarray(current_A, dtype=float)
    imax, i0 = p[:, DF_IMAX], p[:, DF_I0]
    s = current / imax
    c0 = p[:, DF_C0_OFF] * (1.0 - s) + p[:, DF_C0_ON] * s
    shape = (1.0 - np.exp(-current / i0)) / (1.0 - np.exp(-imax / i0))
    fc = p[:, DF_FC_OFF] * (1.0 - shape) + p[:, DF_FC_MAX] * shape
    return c0 * v + fc * np.tanh(v / p[:, DF_V0])


def mr_current_for_force(v: np.ndarray, force: np.ndarray, damp_f: np.ndarray, iterations: int = 40) -> np.ndarray:
    """Coil current (A) that gives |force| at relative velocity v (vectorised bisection; for reports)."""
    v = np.abs(np.asarray(v, dtype=float))
    target = np.abs(np.asarray(force, dtype=float))
    imax = damp_f[:, DF_IMAX]
    lo, hi = np.zeros_like(v), imax.copy()
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        below = mr_force_magnitude_N(v, mid, damp_f) < target
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    return 0.5 * (lo + hi)


def empty_outputs(n_tyres: int, n_bush: int, n_damp: int, n_cars: int) -> dict[str, np.ndarray]:
    """Zeroed output buffers of the right shapes."""
    return {
        "tyre_out": np.zeros((n_tyres, TO_NCOL)),
        "bush_out": np.zeros((n_bush, BO_NCOL)),
        "damp_out": np.zeros((n_damp, DO_NCOL)),
        "car_out": np.zeros((n_cars, CO_NCOL)),
    }
