"""A full-state clipped-optimal oracle: LQR on the linearised train, clipped to what MR dampers can do.

How much a controller could gain, as an evaluation row. The design (``design_lqr``):

1. a copy of the env's train settles on a **smooth** beam at the running speed, its controlled
   dampers in ``passive_offset`` mode with a zero offset (the hydraulic damper's force);
2. one physics step is linearised about that running state (``analysis.linear.linearize``, with the
   kernel's tyre, suspension and coupler forces) and the controlled dampers' force pairs give the
   input matrix (``damper_input_matrix``), scaled by the env's ``force_scale_N`` so that the input
   is the env's action; the control step is ``frame_skip`` physics steps with the action held;
3. the cost is the floor accelerations at every car's three accelerometer points through Sperling's
   B(f) weighting (its filters' states join the design's state; ``cost="acceleration"``: unweighted,
   integrated over each control step), lateral weighted ``lateral_weight``, vertical
   ``vertical_weight``, plus ``control_weight`` times the action squared;
4. the modes on or near the unit circle (tyre spin angles, the train's common position along the
   beam, slow longitudinal modes: the cost does not see them, dampers hardly move them) are split
   off with an ordered real Schur form, and the discrete Riccati equation is solved on the rest (an
   orthonormal, well-conditioned basis).

At run time (``LQROracle.predict``) the state deviation from that running state is read from the
simulator (the train's advance along the beam and the tyre spin angles taken out), the optimal
offset ``-K dx`` becomes the action, and the kernel clips the passive force plus the offset to the
feasible dissipative range of each MR damper at every physics step: the clipped-optimal scheme
(Dyke et al., 1996) with a continuous current. It reads the simulator's exact state, so it is an
**oracle**: an upper reference, not a deployable controller. The MR coil's lag and the beam input
are not in the design (an LQR, not an LQG with a shaped disturbance). Straight beams only.

The **active oracle** (issue 29 §2; ``lqr_oracle_active`` in ``agents/fixed.py``) is the same design
for an env in ``action_mode="active"``: the plant is linearised with every damper passive (a force
actuator at zero force beside its hydraulic damper), the input scaled by the actuators' force limits,
and the kernel realises ``-K dx`` within the force limit, the actuator's bandwidth and stroke, without
the dissipativity clip; the actuator's lag, like the MR coil's, is not in the design.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import scipy.linalg

from ..analysis.linear import damper_input_matrix, floor_acceleration_rows, linearize, spin_states
from ..physics.simulator import TrainSimulator

#: Env kwargs the oracle needs: its action is the offset on the passive damper's force.
REQUIRED_ENV_KWARGS = {"action_mode": "passive_offset"}
#: Env kwargs the active oracle needs (issue 29 §2): the offset is a force actuator's.
ACTIVE_ENV_KWARGS = {"action_mode": "active"}
#: The action modes a design is made for, each with the damper mode its plant is linearised in.
DESIGN_DAMPER_MODES = {"passive_offset": "passive_offset", "active": "passive"}
#: Default cost weights: lateral as the v1 reward (comfort_weight_lateral = 4), vertical 1; the
#: action weight was chosen on tuning seeds (see docs/learning.md, "The oracle").
DEFAULT_WEIGHTS = {"lateral_weight": 4.0, "vertical_weight": 1.0, "control_weight": 3e-4}
#: Modes slower than this (decay time constant, s), or growing, are split off before the Riccati
#: equation: the tyre spin angles and the train's common position (exactly on the unit circle) and
#: the slow longitudinal modes of traction and the held speed-controller integral (some grow by
#: ~2e-5 per ms in the linearisation). No ride mode comes near: the slowest car-body mode decays in ~3 s.
SPLIT_TIME_CONSTANT_S = 10.0


@dataclass(frozen=True)
class LQRDesign:
    """The oracle's gain and the running state it regulates about."""

    gain: np.ndarray  # (n_actions, n_state): action = -gain @ [dq, dv, dw] - filter_gain @ f
    filter_gain: np.ndarray  # (n_actions, n_f): on the B(f) filter states (empty for cost="acceleration")
    filter_A: np.ndarray  # f_next = filter_A f + filter_B * mean floor accelerations of the last step
    filter_B: np.ndarray
    acceleration_rows: np.ndarray  # (2 * n_points, nv): floor lateral then vertical accelerations
    qpos_nominal: np.ndarray
    qvel_nominal: np.ndarray
    spin_nominal: np.ndarray  # the kernel's tyre spin states (empty when MuJoCo integrates them)
    kept_modes: int  # the Schur block the Riccati equation was solved on
    split_modes: int  # the unit-circle block left out
    closed_loop_spectral_radius: float  # of the kept block under the (unclipped) gain
    weights: dict[str, float]
    ctrl_dt_s: float = 0.01
    cost: str = "sperling"


def solve_dare(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, N: np.ndarray,
               tol: float = 1e-11, max_iterations: int = 100) -> np.ndarray:
    """P of the discrete Riccati equation with cross term N, by the structure-preserving doubling
    algorithm (Chu et al., 2004): quadratic convergence, and unlike the QZ method of
    ``scipy.linalg.solve_discrete_are`` it does not break down on the train's many nearly repeated
    eigenvalues (four alike cars). Checked by the equation's residual."""
    R_inv_Nt = np.linalg.solve(R, N.T)
    Ak = A - B @ R_inv_Nt
    Hk = Q - N @ R_inv_Nt
    Hk = 0.5 * (Hk + Hk.T)
    Gk = B @ np.linalg.solve(R, B.T)
    eye = np.eye(A.shape[0])
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging iteration is caught below
        for _ in range(max_iterations):
            W = eye + Gk @ Hk
            AW = np.linalg.solve(W.T, Ak.T).T  # Ak W^-1
            G_next = Gk + AW @ Gk @ Ak.T
            H_next = Hk + Ak.T @ Hk @ np.linalg.solve(W, Ak)
            Ak = AW @ Ak
            change = np.linalg.norm(H_next - Hk) / max(float(np.linalg.norm(H_next)), 1e-300)
            Gk, Hk = 0.5 * (G_next + G_next.T), 0.5 * (H_next + H_next.T)
            if not np.isfinite(change) or change < tol:
                break
    P = Hk
    if not np.all(np.isfinite(P)) or not np.all(np.abs(P) < 1e150):
        raise RuntimeError("the Riccati equation did not converge (the doubling iteration diverged); "
                           "is the system stabilisable?")
    gain = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A + N.T)
    residual = A.T @ P @ A - P - (A.T @ P @ B + N) @ gain + Q
    scale = max(float(np.linalg.norm(Q)), float(np.linalg.norm(P)), 1e-300)
    converged = np.isfinite(scale) and np.linalg.norm(residual) <= 1e-6 * scale
    if not converged or np.max(np.abs(np.linalg.eigvals(A - B @ gain))) >= 1.0:
        raise RuntimeError(f"the Riccati equation has no stabilising solution here (relative residual "
                           f"{np.linalg.norm(residual) / scale:.2e}); is the system stabilisable?")
    return P


def _design_simulator(env: Any) -> tuple[TrainSimulator, np.ndarray]:
    """A copy of the env's train, settled on a smooth beam, its controlled dampers at zero offset."""
    u = env.unwrapped
    src = u.simulator
    if src.scenario.track.layout != "straight":
        raise ValueError(f"track layout = {src.scenario.track.layout!r}: the LQR oracle is designed about "
                         "straight running; use a straight track")
    mode = u.config["action_mode"]
    if mode not in DESIGN_DAMPER_MODES:
        raise ValueError(f"action_mode = {mode!r}: the LQR oracle needs 'passive_offset' (semi-active, clipped) "
                         "or 'active' (the force actuators)")
    sim = TrainSimulator(src.scenario, src.vehicle, ride_sensors=False)
    ctrl = np.array([src.damper_names.index(n) for n in u.action_names], dtype=int)
    sim.set_damper_mode(np.arange(len(sim.damper_names)), "passive")
    # the semi-active plant: the MR damper at zero offset; the active one: the passive damper beside
    # an actuator at zero force (in the replacing layout the actuator emulates it, its lag aside)
    sim.set_damper_mode(ctrl, DESIGN_DAMPER_MODES[mode])
    sim.reset(profiles=np.zeros_like(sim.profiles))
    return sim, ctrl


#: What the LQR minimises: the floor accelerations through Sperling's B(f) weighting (the index the
#: evaluation reports; filter states join the design), or the unweighted accelerations.
COSTS = ("sperling", "acceleration")


def _weighting_state_space(direction: str, fs_hz: float) -> tuple[np.ndarray, ...]:
    """Discrete state space (A, B, C, D) of Sperling's B(f) weighting filter at ``fs_hz``."""
    from scipy import signal

    from ..metrics.sperling import sperling_weighting_filter_sos

    z, p, k = signal.sos2zpk(sperling_weighting_filter_sos(direction, fs_hz))
    return tuple(np.atleast_2d(np.asarray(m, dtype=float)) for m in signal.zpk2ss(z, p, k))


def design_lqr(env: Any, lateral_weight: float = DEFAULT_WEIGHTS["lateral_weight"],
               vertical_weight: float = DEFAULT_WEIGHTS["vertical_weight"],
               control_weight: float = DEFAULT_WEIGHTS["control_weight"], cost: str = "sperling") -> LQRDesign:
    """The clipped-optimal oracle's LQR gain for ``env`` (an env in ``passive_offset`` mode), or the
    active oracle's (an env in ``active`` mode)."""
    for name, value in (("lateral_weight", lateral_weight), ("vertical_weight", vertical_weight)):
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"{name} = {value!r}: must be a finite number >= 0")
    if not (np.isfinite(control_weight) and control_weight > 0):
        raise ValueError(f"control_weight = {control_weight!r}: must be a finite number > 0")
    if cost not in COSTS:
        raise ValueError(f"cost = {cost!r}: allowed values are {list(COSTS)}")
    u = env.unwrapped
    sim, ctrl = _design_simulator(env)
    nv = sim.model.nv
    dt = sim.sim_dt_s
    n_sub = int(u.frame_skip)
    ctrl_dt = n_sub * dt
    lin = linearize(sim)
    A = lin.A
    B = damper_input_matrix(sim)[:, ctrl] * np.asarray(u.force_scale_N)[None, :]
    lateral, vertical = floor_acceleration_rows(sim)
    n_points = lateral.shape[0]
    select = np.vstack([lateral, vertical])
    w = np.concatenate([np.full(n_points, lateral_weight), np.full(n_points, vertical_weight)]) / n_points
    n_x, n_u = A.shape[0], B.shape[1]
    n_spin = n_x - 2 * nv
    # the control step: x_i = A^i x + G_i u with the action held, G_i = sum_{j<i} A^j B
    powers, inputs = [np.eye(n_x)], [np.zeros((n_x, n_u))]
    for _ in range(n_sub):
        inputs.append(A @ inputs[-1] + B)
        powers.append(A @ powers[-1])
    Ad, Bd = powers[-1], inputs[-1]
    # unit-circle block first, then the kept block: x = Z [z1; z2], z2 evolves on its own
    slow = np.exp(-ctrl_dt / SPLIT_TIME_CONSTANT_S)
    T, Z, n_split = scipy.linalg.schur(Ad, output="real", sort=lambda lam: abs(lam) > slow)
    Z2 = Z[:, n_split:]
    A2, B2 = T[n_split:, n_split:], Z2.T @ Bd
    n2 = A2.shape[0]
    R = control_weight * np.eye(n_u)
    velocity = np.hstack([np.zeros((nv, nv)), np.eye(nv), np.zeros((nv, n_spin))])
    if cost == "acceleration":
        # the integral over the control step of the accelerations of each physics step
        Ca = select @ (A[nv:2 * nv] - velocity) / dt
        Da = select @ B[nv:2 * nv] / dt
        Q = np.zeros((n_x, n_x))
        N = np.zeros((n_x, n_u))
        for Ai, Gi in zip(powers[:-1], inputs[:-1], strict=True):
            Ci, Di = Ca @ Ai, Ca @ Gi + Da
            Q += dt * Ci.T @ (w[:, None] * Ci)
            N += dt * Ci.T @ (w[:, None] * Di)
            R += dt * Di.T @ (w[:, None] * Di)
        Aa, Ba, Qa, Na = A2, B2, Z2.T @ Q @ Z2, Z2.T @ N
        filt = (np.zeros((0, 0)), np.zeros((0, 2 * n_points)))
    else:
        # the mean acceleration over the control step, through B(f) at the control rate
        Cm = select @ (Ad[nv:2 * nv] - velocity) / ctrl_dt @ Z2
        Dm = select @ Bd[nv:2 * nv] / ctrl_dt
        blocks = [_weighting_state_space(d, 1.0 / ctrl_dt) for d in ("lateral", "vertical")]
        n_f = blocks[0][0].shape[0]
        Af = scipy.linalg.block_diag(*[blocks[0][0]] * n_points, *[blocks[1][0]] * n_points)
        Bf = scipy.linalg.block_diag(*[blocks[0][1]] * n_points, *[blocks[1][1]] * n_points)
        Cf = scipy.linalg.block_diag(*[blocks[0][2]] * n_points, *[blocks[1][2]] * n_points)
        Df = np.concatenate([np.full(n_points, blocks[0][3].item()), np.full(n_points, blocks[1][3].item())])
        # X = [z2; f]: f_next = Af f + Bf (Cm z2 + Dm u); weighted output Cf f + Df (Cm z2 + Dm u)
        Aa = np.block([[A2, np.zeros((n2, Af.shape[0]))], [Bf @ Cm, Af]])
        Ba = np.vstack([B2, Bf @ Dm])
        H = np.hstack([Df[:, None] * Cm, Cf])
        J = Df[:, None] * Dm
        Qa = ctrl_dt * H.T @ (w[:, None] * H)
        Na = ctrl_dt * H.T @ (w[:, None] * J)
        R = R + ctrl_dt * J.T @ (w[:, None] * J)
        filt = (Af, Bf)
        del n_f
    Qa = 0.5 * (Qa + Qa.T)
    P = solve_dare(Aa, Ba, Qa, R, Na)
    Ka = np.linalg.solve(R + Ba.T @ P @ Ba, Ba.T @ P @ Aa + Na.T)
    radius = float(np.max(np.abs(np.linalg.eigvals(Aa - Ba @ Ka))))
    gain = Ka[:, :n2] @ Z2.T
    if not (np.all(np.isfinite(gain)) and np.all(np.isfinite(Ka))):
        raise RuntimeError("the LQR design gave a non-finite gain")
    return LQRDesign(gain=gain, filter_gain=Ka[:, n2:], filter_A=filt[0], filter_B=filt[1],
                     acceleration_rows=select, qpos_nominal=sim.data.qpos.copy(),
                     qvel_nominal=sim.data.qvel.copy(), spin_nominal=spin_states(sim).copy(),
                     ctrl_dt_s=ctrl_dt, kept_modes=int(n2),
                     split_modes=int(n_split), closed_loop_spectral_radius=radius,
                     weights={"lateral_weight": lateral_weight, "vertical_weight": vertical_weight,
                              "control_weight": control_weight}, cost=cost)


class LQROracle:
    """The clipped-optimal LQR as a policy with an SB3-like ``predict(obs)`` (reads the exact state)."""

    def __init__(self, env: Any, design: LQRDesign | None = None, **design_kwargs: Any):
        self.env = env
        self.design = design if design is not None else design_lqr(env, **design_kwargs)
        sim = env.unwrapped.simulator
        m = sim.model
        self._free = [(int(m.jnt_qposadr[j])) for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
        self._hinge_q = np.array([int(m.jnt_qposadr[j]) for j in range(m.njnt)
                                  if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE], dtype=int)
        self._lead_q = int(m.jnt_qposadr[m.body_jntadr[int(sim.car_body_ids[0])]])
        self._dq = np.zeros(m.nv)
        self._x = np.zeros(2 * m.nv + self.design.spin_nominal.size)
        self.reset()

    def reset(self) -> None:
        """Forget the weighting filters' states (call at each episode start)."""
        self._filter = np.zeros(self.design.filter_A.shape[0])
        self._last_dv: np.ndarray | None = None

    def state_deviation(self) -> np.ndarray:
        """[dq, dv, dw] from the running state (dw: the kernel's tyre spin rates, if it integrates
        them), with the train's advance along the beam and the tyre spin angles taken out (neither is
        a deviation the suspension could act on)."""
        sim = self.env.unwrapped.simulator
        m, d = sim.model, sim.data
        q_nom = self.design.qpos_nominal.copy()
        advance = d.qpos[self._lead_q] - q_nom[self._lead_q]
        for adr in self._free:
            q_nom[adr] += advance
        q_nom[self._hinge_q] = d.qpos[self._hinge_q]
        mujoco.mj_differentiatePos(m, self._dq, 1.0, q_nom, d.qpos)
        nv = m.nv
        self._x[:nv] = self._dq
        self._x[nv:2 * nv] = d.qvel - self.design.qvel_nominal
        self._x[2 * nv:] = spin_states(sim) - self.design.spin_nominal
        return self._x

    def predict(self, obs: Any = None, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        des = self.design
        x = self.state_deviation()
        nv = des.qvel_nominal.shape[0]
        if self._filter.size:
            dv = x[nv:2 * nv].copy()
            if self._last_dv is not None:  # the floor's mean accelerations over the last control step
                mean_acc = des.acceleration_rows @ (dv - self._last_dv) / des.ctrl_dt_s
                self._filter = des.filter_A @ self._filter + des.filter_B @ mean_acc
            self._last_dv = dv
        action = -des.gain @ x - des.filter_gain @ self._filter
        return np.clip(action, -1.0, 1.0).astype(np.float32), None
