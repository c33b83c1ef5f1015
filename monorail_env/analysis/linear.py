"""Linearisation of the train about its running state, and its modes.

``linearize(sim)`` differentiates one physics step of the full model (MuJoCo's rigid-body dynamics
with the force kernel's tyre, suspension and coupler forces) by central finite differences in
MuJoCo's tangent space: ``dx_next = A dx`` with ``dx = [dq (nv), dv (nv), dw (n_spin)]``, where
``dw`` are the tyres' spin rates when the kernel integrates them (``scenario.tyre_spin="kernel"``;
with ``"mujoco"`` they are hinge dofs inside dq, dv and n_spin is 0). Every other kernel state
(damper lag, speed-controller integral, sensor filters) is restored before each perturbed step, so
the columns are derivatives of the step map alone; the speed controller's integral is therefore
held, not part of the state (the longitudinal speed loop is far below the ride modes).

``modes(lin)`` turns the eigenvalues of A into frequencies and damping ratios and names each mode by
where its kinetic energy sits (body and direction). The same A serves controllers (an LQR oracle
needs A and the damper input matrix ``damper_input_matrix``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
import pandas as pd

from ..names import REAR_HALF_SUFFIX, body_kind
from ..physics import kernel as K
from ..physics.simulator import TrainSimulator

#: Kernel arrays that belong to MuJoCo's mjData (restored with the MuJoCo state, not copied).
_MJDATA_ARRAYS = ("xpos", "xmat", "xipos", "qvel", "qfrc", "qacc")
#: Finite-difference step in the tangent space (m, rad, m/s, rad/s): small against the mm-level
#: ride motion, large against round-off in the 1e5 N force sums.
FD_STEP = 1e-6
#: Direction names of a free joint's six dofs: world translations, then body-frame rotations.
FREE_DOF_NAMES = ("longitudinal", "lateral", "vertical", "roll", "pitch", "yaw")
#: What each car-body direction is called as a mode.
CAR_BODY_MODE = {"vertical": "bounce", "lateral": "sway", "roll": "roll", "pitch": "pitch", "yaw": "yaw",
                 "longitudinal": "longitudinal"}


@dataclass(frozen=True)
class LinearModel:
    """One physics step, linearised: ``dx_next = A dx`` with ``dx = [dq, dv, dw]`` (see the module)."""

    A: np.ndarray
    dt_s: float
    mass_matrix: np.ndarray  # (nv, nv) at the linearisation point
    dof_labels: tuple[str, ...]  # "<body> <direction>" per dof, e.g. "car1 yaw", "car0_front_bogie lateral"
    speed_kmh: float
    n_cars: int
    spin_labels: tuple[str, ...] = ()  # "<tyre> spin" per kernel spin state (the last n_spin rows)
    spin_inertia_kgm2: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def nv(self) -> int:
        return int(self.mass_matrix.shape[0])


def spin_states(sim: TrainSimulator) -> np.ndarray:
    """The kernel's tyre spin states (absolute rates about the axles, rad/s): a view, or an empty
    array when MuJoCo integrates the spins (hinge dofs)."""
    if not sim.spin_in_kernel:
        return np.zeros(0)
    return sim.outputs["tyre_out"][:, K.TO_SPIN_ABS]


def dof_labels(model: mujoco.MjModel) -> tuple[str, ...]:
    """A label per dof: the body name and, for free joints, the direction; for hinges "spin"."""
    labels = []
    for j in range(model.njnt):
        body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.jnt_bodyid[j]))
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            labels += [f"{body} {d}" for d in FREE_DOF_NAMES]
        else:
            labels.append(f"{body} spin")
    return tuple(labels)


class _KernelState:
    """Snapshot of the MuJoCo state and every kernel array the callback writes."""

    def __init__(self, sim: TrainSimulator):
        self.sim = sim
        self.spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self.state = np.empty(mujoco.mj_stateSize(sim.model, self.spec))
        mujoco.mj_getState(sim.model, sim.data, self.state, self.spec)
        self.arrays = {k: v.copy() for k, v in sim._arrays.items()
                       if k not in _MJDATA_ARRAYS and isinstance(v, np.ndarray) and v.flags.writeable}

    def restore(self) -> None:
        sim = self.sim
        mujoco.mj_setState(sim.model, sim.data, self.state, self.spec)
        for k, v in self.arrays.items():
            sim._arrays[k][...] = v


def linearize(sim: TrainSimulator, step: float = FD_STEP) -> LinearModel:
    """A of one physics step about the simulator's current state (the state is left as it was)."""
    m, d = sim.model, sim.data
    nv = m.nv
    saved = _KernelState(sim)
    q0 = d.qpos.copy()
    v0 = d.qvel.copy()
    mujoco.mj_forward(m, d)
    mass = np.zeros((nv, nv))
    mujoco.mj_fullM(m, d, mass)
    saved.restore()

    n_spin = spin_states(sim).size
    n_x = 2 * nv + n_spin

    def step_from(dx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        saved.restore()
        qpos = q0.copy()
        mujoco.mj_integratePos(m, qpos, dx[:nv], 1.0)
        d.qpos[:] = qpos
        d.qvel[:] = v0 + dx[nv:2 * nv]
        spin = spin_states(sim)
        spin += dx[2 * nv:]
        mujoco.mj_step(m, d)
        return d.qpos.copy(), np.concatenate([d.qvel, spin_states(sim)])

    A = np.zeros((n_x, n_x))
    dq_out = np.zeros(nv)
    for i in range(n_x):
        e = np.zeros(n_x)
        e[i] = step
        qp, vp = step_from(e)
        qm, vm = step_from(-e)
        mujoco.mj_differentiatePos(m, dq_out, 1.0, qm, qp)
        A[:nv, i] = dq_out / (2 * step)
        A[nv:, i] = (vp - vm) / (2 * step)
    saved.restore()
    t = sim.tables
    spin_labels = tuple(f"{name} spin" for name in t.tyre_names) if n_spin else ()
    return LinearModel(A=A, dt_s=float(m.opt.timestep), mass_matrix=mass, dof_labels=dof_labels(m),
                       speed_kmh=float(sim.scenario.speed_kmh), n_cars=int(sim.scenario.n_cars),
                       spin_labels=spin_labels,
                       spin_inertia_kgm2=t.tyre_f[:, K.TF_SPIN_INERTIA].copy() if n_spin else np.zeros(0))


def _group(label: str) -> tuple[str, str]:
    """(body kind, body and direction as a mode name) of a dof label."""
    body, direction = label.rsplit(" ", 1)
    kind = body_kind(body) or "tyre"
    if kind == "car body":
        return kind, f"{body} {CAR_BODY_MODE[direction]}"
    return kind, f"{body} {direction}"


#: A flexible car body's elastic modes, by the direction its two halves turn in against each other.
FLEXIBLE_MODE = {"roll": "torsion", "pitch": "vertical bending", "yaw": "lateral bending"}


def _flexible_body_name(name: str, v: np.ndarray, index: dict[str, int]) -> str:
    """A car-body mode's name ("car1 pitch") for a flexible car body: by the car when its two halves
    move together; where they turn against each other the elastic mode ("car1 vertical bending",
    FLEXIBLE_MODE), where they translate against each other the joint's numerical mode ("car1 joint
    sway"). A rigid body's name is returned as it is."""
    body, mode = name.rsplit(" ", 1)
    car = body.removesuffix(REAR_HALF_SUFFIX)
    direction = next((d for d, m in CAR_BODY_MODE.items() if m == mode), "")
    front, rear = index.get(f"{car} {direction}"), index.get(f"{car}{REAR_HALF_SUFFIX} {direction}")
    if front is None or rear is None:
        return name
    if float(np.real(v[front] * np.conj(v[rear]))) >= 0.0:
        return f"{car} {mode}"
    return f"{car} {FLEXIBLE_MODE[mode]}" if mode in FLEXIBLE_MODE else f"{car} joint {mode}"


def modes(lin: LinearModel, f_min_hz: float = 0.1, f_max_hz: float = 100.0, top: int = 3) -> pd.DataFrame:
    """Oscillatory modes between f_min_hz and f_max_hz, lowest first.

    Columns: ``frequency_hz`` (damped), ``damping_ratio``, ``kind`` (the body kind holding most of
    the mode's kinetic energy: car body, bogie, coupler, tyre), ``car_body_share`` etc. (energy
    fractions per kind), ``dominant`` (the ``top`` body directions with their energy shares) and
    ``name`` (the largest one, e.g. "car1 yaw"; for a flexible car body whose halves turn against
    each other, the elastic mode: "car1 vertical bending", "car1 torsion", "car1 lateral bending").
    """
    nv = lin.nv
    lam, vec = np.linalg.eig(lin.A)
    with np.errstate(divide="ignore"):
        s = np.log(lam.astype(complex)) / lin.dt_s
    freq = np.abs(s.imag) / (2 * np.pi)
    keep = np.flatnonzero((s.imag > 0) & (freq >= f_min_hz) & (freq <= f_max_hz))
    diag_m = np.concatenate([np.diag(lin.mass_matrix), lin.spin_inertia_kgm2])
    groups = [_group(lab) for lab in (*lin.dof_labels, *lin.spin_labels)]
    kinds = ("car body", "bogie", "coupler", "tyre")
    index = {lab: i for i, lab in enumerate(lin.dof_labels)}
    rows = []
    for i in keep:
        v = vec[nv:, i]  # velocity part of the mode shape (and the kernel's spin rates)
        energy = diag_m * np.abs(v) ** 2
        total = energy.sum()
        if not total > 0:
            continue
        share = energy / total
        by_name: dict[str, float] = {}
        by_kind = dict.fromkeys(kinds, 0.0)
        for (kind, name), e in zip(groups, share, strict=True):
            by_name[name] = by_name.get(name, 0.0) + e
            by_kind[kind] += e
        ranked = sorted(by_name.items(), key=lambda kv: -kv[1])[:top]
        rows.append({
            "frequency_hz": float(freq[i]),
            "damping_ratio": float(-s[i].real / abs(s[i])),
            "kind": max(by_kind, key=by_kind.__getitem__),
            **{f"{k.replace(' ', '_')}_share": by_kind[k] for k in kinds},
            "name": _flexible_body_name(ranked[0][0], v, index) if ranked[0][0].startswith("car") else ranked[0][0],
            "dominant": ", ".join(f"{n} {100 * e:.0f} %" for n, e in ranked),
        })
    out = pd.DataFrame(rows)
    return out.sort_values("frequency_hz", ignore_index=True) if not out.empty else out


def damper_input_matrix(sim: TrainSimulator) -> np.ndarray:
    """B of one physics step for a unit force pair along each damper's axis (N -> the state of
    ``linearize``; the kernel's spin states, if any, are not moved by a damper within the step).

    A force F on the car body (B end) and -F on the bogie (A end), at the damper's midpoint, enters as
    generalised force J^T F; semi-implicit Euler gives dv = dt M^-1 J^T F and dq = dt dv.
    """
    m, d = sim.model, sim.data
    nv = m.nv
    dt = float(m.opt.timestep)
    mass = np.zeros((nv, nv))
    mujoco.mj_fullM(m, d, mass)
    t = sim.tables
    B = np.zeros((2 * nv + spin_states(sim).size, len(t.damp_names)))
    jac_a, jac_b = np.zeros((3, nv)), np.zeros((3, nv))
    for e in range(len(t.damp_names)):
        a, b = int(t.damp_i[e, K.DI_A]), int(t.damp_i[e, K.DI_B])
        p = t.damp_f[e]
        ra = d.xmat[a].reshape(3, 3)
        rb = d.xmat[b].reshape(3, 3)
        pa = d.xpos[a] + ra @ p[K.DF_PA:K.DF_PA + 3]
        pb = d.xpos[b] + rb @ p[K.DF_PB:K.DF_PB + 3]
        mid = 0.5 * (pa + pb)
        axis = ra @ p[K.DF_AXIS:K.DF_AXIS + 3]
        mujoco.mj_jac(m, d, jac_a, None, mid, a)
        mujoco.mj_jac(m, d, jac_b, None, mid, b)
        gen = (jac_b - jac_a).T @ axis
        dv = dt * np.linalg.solve(mass, gen)
        B[nv:2 * nv, e] = dv
        B[:nv, e] = dt * dv
    return B


def floor_acceleration_rows(sim: TrainSimulator) -> tuple[np.ndarray, np.ndarray]:
    """Rows mapping generalised accelerations to the floor points' lateral and vertical accelerations
    in each car body's frame: (n_cars * 3, nv) each (linear part; centripetal terms left out). The
    output matrix of the frequency response (``analysis.frf``) and of the LQR oracle's cost
    (``agents.oracle``)."""
    m, d = sim.model, sim.data
    mujoco.mj_forward(m, d)
    points = sim.floor_point_offsets_m()
    jac = np.zeros((3, m.nv))
    lateral, vertical = [], []
    for c, (body, _dof) in enumerate(sim.tables.car_i):
        rot = d.xmat[body].reshape(3, 3)
        for p in points[c]:
            mujoco.mj_jac(m, d, jac, None, d.xpos[body] + rot @ p, int(body))
            local = rot.T @ jac
            lateral.append(local[1].copy())
            vertical.append(local[2].copy())
    return np.array(lateral), np.array(vertical)
