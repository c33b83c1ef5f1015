"""physics.assembly: a kernel-spin bogie's MuJoCo body frame at its centre of mass (0.5.7).

The same rigid body with its frame at another point: MuJoCo's mass matrix becomes diagonal (every
body "simple"), the forces and accelerations at one physical state are the same up to rounding
(the rigid-body kinematics between the two points, in closed form), and a trajectory moves only
by the explicit Euler step's own error, which halves with the step."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from monorail_env.config import load_scenario
from monorail_env.physics import assembly, simulator
from monorail_env.physics import kernel as K
from monorail_env.physics.assembly import bogie_body_origin_m, bogie_with_tyres
from monorail_env.physics.simulator import TrainSimulator

SCENARIO = {"n_cars": 2, "speed_kmh": 80.0, "irregularity": {"psd": "iso8608", "track_class": "A"}, "seed": 5}
#: Kernel state carried from one simulator to the other (MuJoCo's own arrays are posed apart).
_STATE = ("scratch", "tyre_out", "bush_out", "damp_out", "car_out", "filt_state", "acc_accum", "damp_cmd")


def _sim(layout_origin: bool, monkeypatch: pytest.MonkeyPatch, **overrides) -> TrainSimulator:
    """The default train, or (``layout_origin``) with every bogie's frame at the layout's origin as
    before 0.5.7: the inertial then sits at the centre of mass, off the frame."""
    with monkeypatch.context() as m:
        if layout_origin:
            def at_layout_origin(bogie, spin_in_kernel):
                return np.zeros(3)
            m.setattr(assembly, "bogie_body_origin_m", at_layout_origin)
            m.setattr(simulator, "bogie_body_origin_m", at_layout_origin)
        return TrainSimulator(load_scenario(overrides={**SCENARIO, **overrides}))


def _bogie_bodies(sim: TrainSimulator) -> list[int]:
    return [int(b) for b in sim.tables.bogie_i[:, K.BI_BODY]]


def _layout_bogies(sim: TrainSimulator):
    return [bg for car in sim.layout.cars for bg in car.bogies]


def test_every_body_of_the_kernel_skeleton_is_simple(monkeypatch):
    """The bogie frames sit at their centres of mass on principal axes, so MuJoCo's mass matrix is
    diagonal: dof_simplenum counts all 90 dofs from the first (the layout-origin frame had none of
    the bogies' 48 simple)."""
    sim = _sim(False, monkeypatch)
    m = sim.model
    assert m.dof_simplenum[0] == m.nv
    for b in _bogie_bodies(sim):
        np.testing.assert_array_equal(m.body_ipos[b], 0.0)
        np.testing.assert_array_equal(m.body_iquat[b], [1.0, 0.0, 0.0, 0.0])
    old = _sim(True, monkeypatch)
    assert sum(old.model.body_simple[b] for b in _bogie_bodies(old)) == 0
    hinged = TrainSimulator(load_scenario(overrides={**SCENARIO, "tyre_spin": "mujoco"}))
    for bg in _layout_bogies(hinged):  # the hinged bogie's frame stays where the layout puts it
        np.testing.assert_array_equal(bogie_body_origin_m(bg, hinged.spin_in_kernel), 0.0)


def test_bogie_points_are_written_relative_to_the_new_origin(monkeypatch):
    """Tyre centres and the suspension's bogie ends moved by the origin, and the body placed at the
    layout's bogie point plus the origin, in both representations alike."""
    new, old = _sim(False, monkeypatch), _sim(True, monkeypatch)
    for i, bg in enumerate(_layout_bogies(new)):
        origin = bogie_with_tyres(bg)[1]
        assert abs(origin[2]) > 0.01  # the tyres do lower the centre of mass
        rows = new.tables.tyre_i[:, K.TI_BOGIE] == i
        np.testing.assert_allclose(new.tables.tyre_f[rows, K.TF_POS:K.TF_POS + 3] + origin,
                                   old.tables.tyre_f[rows, K.TF_POS:K.TF_POS + 3], atol=1e-15)
        bb = _bogie_bodies(new)[i]
        # to 0.1 um: the new train starts where the old one does, 4 cm below its frame (its own
        # settling steps move both by the Euler step's error, test below)
        np.testing.assert_allclose(new.data.xpos[bb], old.data.xpos[bb] + old.data.xmat[bb].reshape(3, 3) @ origin,
                                   rtol=0, atol=1e-7)
        np.testing.assert_allclose(new.model.body_inertia[bb], np.diag(bogie_with_tyres(bg)[2]), rtol=1e-12)
    for table in ("bush", "damp"):
        i_new, f_new = getattr(new.tables, f"{table}_i"), getattr(new.tables, f"{table}_f")
        f_old = getattr(old.tables, f"{table}_f")
        pa = K.BF_PA if table == "bush" else K.DF_PA
        for e in range(i_new.shape[0]):
            body_a = int(i_new[e, 0])
            shift = np.zeros(3)
            if body_a in _bogie_bodies(new):
                shift = bogie_with_tyres(_layout_bogies(new)[_bogie_bodies(new).index(body_a)])[1]
            np.testing.assert_allclose(f_new[e, pa:pa + 3] + shift, f_old[e, pa:pa + 3], atol=1e-15)


def _transfer(old: TrainSimulator, new: TrainSimulator) -> None:
    """Put ``new`` in ``old``'s physical state: the same poses and velocities (each bogie's frame at
    its centre of mass: x_c = x_o + R c, v_c = v_o + w x R c) and the same kernel states."""
    mujoco.mj_kinematics(old.model, old.data)  # xmat of this qpos (mj_step leaves the previous one's)
    new.data.qpos[:] = old.data.qpos
    new.data.qvel[:] = old.data.qvel
    for bb, bg in zip(_bogie_bodies(new), _layout_bogies(new), strict=True):
        qa = new.model.jnt_qposadr[new.model.body_jntadr[bb]]
        va = new.model.jnt_dofadr[new.model.body_jntadr[bb]]
        rot = old.data.xmat[bb].reshape(3, 3)
        r = rot @ bogie_with_tyres(bg)[1]
        omega = rot @ old.data.qvel[va + 3:va + 6]
        new.data.qpos[qa:qa + 3] = old.data.qpos[qa:qa + 3] + r
        new.data.qvel[va:va + 3] = old.data.qvel[va:va + 3] + np.cross(omega, r)
    for name in _STATE:
        new._arrays[name][...] = old._arrays[name]


def test_one_state_gives_the_same_forces_and_accelerations(monkeypatch):
    """Mid-ride, the layout-origin train's state carried into the default one: one mj_forward (the
    kernel and MuJoCo's dynamics) gives the same tyre, suspension and damper forces, the same
    car-body accelerations, and each bogie's origin acceleration a_o = a_c + alpha x r + w x (w x r)
    with r from the centre of mass to the origin: to rounding."""
    old, new = _sim(True, monkeypatch), _sim(False, monkeypatch)
    old.step(400)
    _transfer(old, new)
    snapshot = {name: old._arrays[name].copy() for name in _STATE}
    mujoco.mj_forward(old.model, old.data)
    for name in _STATE:  # the kernel's own states advance once in each from the same values
        new._arrays[name][...] = snapshot[name]
    mujoco.mj_forward(new.model, new.data)

    def close(a, b, what):
        scale = np.abs(b).max()
        assert scale > 0, what
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9 * scale, err_msg=what)

    for col, what in ((K.TO_RADIAL, "radial"), (K.TO_SIDE, "side"), (K.TO_LONG, "long"), (K.TO_SPIN, "spin")):
        close(new.outputs["tyre_out"][:, col], old.outputs["tyre_out"][:, col], what)
    close(new.outputs["bush_out"][:, :3], old.outputs["bush_out"][:, :3], "bushing forces")
    close(new.outputs["damp_out"][:, K.DO_FORCE], old.outputs["damp_out"][:, K.DO_FORCE], "damper forces")
    cars = [int(c) for c in new.tables.car_i[:, K.BI_DOF]]
    car_dofs = np.concatenate([np.arange(d, d + 6) for d in cars])
    close(new.data.qacc[car_dofs], old.data.qacc[car_dofs], "car-body qacc")
    for bb, bg in zip(_bogie_bodies(new), _layout_bogies(new), strict=True):
        va = new.model.jnt_dofadr[new.model.body_jntadr[bb]]
        rot = new.data.xmat[bb].reshape(3, 3)
        r = -(rot @ bogie_with_tyres(bg)[1])  # centre of mass -> layout origin
        omega = rot @ new.data.qvel[va + 3:va + 6]
        alpha = rot @ new.data.qacc[va + 3:va + 6]
        origin_acc = new.data.qacc[va:va + 3] + np.cross(alpha, r) + np.cross(omega, np.cross(omega, r))
        close(origin_acc, old.data.qacc[va:va + 3], "bogie origin acceleration")
        close(new.data.qacc[va + 3:va + 6], old.data.qacc[va + 3:va + 6], "bogie angular acceleration")


def _floor_accelerations(layout_origin: bool, dt: float, monkeypatch) -> np.ndarray:
    sim = _sim(layout_origin, monkeypatch, sim_dt_s=dt)
    rows = []
    per_sample = int(round(0.02 / dt))
    for _ in range(15):  # 0.3 s
        sim.step(per_sample)
        rows.append(sim.measure_accelerations()[0].ravel())
    return np.array(rows)


def test_trajectories_differ_by_the_euler_steps_error_only(monkeypatch):
    """The explicit Euler step advances the frame's origin with its velocity, so moving the origin
    changes the discrete trajectory by the step's first-order error, not the physics: the two
    representations' floor accelerations differ less with every halving of the step, by about half
    each time (first order), and at 1 ms by a small fraction of their scale."""
    gaps = []
    for dt in (0.001, 0.0005, 0.00025):
        a = _floor_accelerations(True, dt, monkeypatch)
        b = _floor_accelerations(False, dt, monkeypatch)
        gaps.append(np.abs(a - b).max() / np.abs(a).max())
    assert gaps[0] < 1e-3, gaps
    for coarse, fine in zip(gaps[:-1], gaps[1:], strict=True):
        assert 1.6 < coarse / fine < 2.5, gaps
