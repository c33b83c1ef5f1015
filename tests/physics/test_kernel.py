"""The force kernel's plumbing: generalized forces equal MuJoCo's own mapping, and the in-step
callback gives exactly the trajectory of calling the kernel from Python before each mj_step."""

from __future__ import annotations

import mujoco
import numba as nb
import numpy as np
import pytest
from physics_helpers import make_sim

from monorail_env.physics import callback, kernel_sections
from monorail_env.physics import kernel as K


@nb.njit
def _kernel_apply(qfrc, xpos, xmat, body, dof, p, f):
    wrench = np.zeros((xpos.shape[0], 6))
    K._apply(wrench, xpos, body, p[0], p[1], p[2], f[0], f[1], f[2])
    K._flush(qfrc, xmat, wrench, np.array([[body, dof]]))


@nb.njit
def _kernel_apply_tyre(qfrc, xpos, xmat, bogie, bdof, spin, a, q, p, f):
    wrench = np.zeros((xpos.shape[0], 6))
    K._apply_tyre(wrench, qfrc, xpos, bogie, spin, a[0], a[1], a[2], q[0], q[1], q[2],
                  p[0], p[1], p[2], f[0], f[1], f[2])
    K._flush(qfrc, xmat, wrench, np.array([[bogie, bdof]]))


@nb.njit
def _kernel_apply_torque(qfrc, xmat, body, dof, t):
    wrench = np.zeros((xmat.shape[0], 6))
    K._apply_torque(wrench, body, t[0], t[1], t[2])
    K._flush(qfrc, xmat, wrench, np.array([[body, dof]]))


def _posed_sim(tyre_spin: str = "kernel"):
    sim = make_sim(n_cars=2, speed_kmh=20.0, tyre_spin=tyre_spin)
    sim.step(300)  # a generic, moving, slightly pitched and rolled state
    mujoco.mj_kinematics(sim.model, sim.data)
    mujoco.mj_comPos(sim.model, sim.data)
    return sim


def test_point_force_on_free_body_matches_mj_applyFT():
    sim = _posed_sim()
    m, d = sim.model, sim.data
    rng = np.random.default_rng(1)
    for name in ("car0", "car1_rear_bogie", "coupler0"):
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
        dof = int(m.jnt_dofadr[m.body_jntadr[body]])
        point = d.xpos[body] + rng.normal(size=3)
        force = rng.normal(size=3) * 1e4
        ours = np.zeros(m.nv)
        _kernel_apply(ours, d.xpos, d.xmat, body, dof, point, force)
        ref = np.zeros(m.nv)
        mujoco.mj_applyFT(m, d, force, np.zeros(3), point, body, ref)
        np.testing.assert_allclose(ours, ref, rtol=1e-10, atol=1e-6)
        torque = rng.normal(size=3) * 1e3
        ours[:] = 0
        _kernel_apply_torque(ours, d.xmat, body, dof, torque)
        ref[:] = 0
        mujoco.mj_applyFT(m, d, np.zeros(3), torque, d.xpos[body], body, ref)
        np.testing.assert_allclose(ours, ref, rtol=1e-10, atol=1e-6)


def test_contact_force_on_tyre_matches_mj_applyFT_on_the_tyre_body():
    sim = _posed_sim("mujoco")  # tyres as hinged bodies (the kernel formulation: tests/physics/test_tyre_spin.py)
    m, d = sim.model, sim.data
    rng = np.random.default_rng(2)
    for tyre in ("car0_front_bogie_running_fl", "car1_rear_bogie_guide_rr", "car0_rear_bogie_stabilizing_l"):
        tb = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, tyre)
        bogie = int(m.body_parentid[tb])
        bdof = int(m.jnt_dofadr[m.body_jntadr[bogie]])
        spin = int(m.jnt_dofadr[m.body_jntadr[tb]])
        axis = d.xmat[bogie].reshape(3, 3) @ m.jnt_axis[m.body_jntadr[tb]]
        q = rng.normal(size=3) * 0.4
        point = d.xipos[tb] + q
        force = rng.normal(size=3) * 1e4
        ours = np.zeros(m.nv)
        _kernel_apply_tyre(ours, d.xpos, d.xmat, bogie, bdof, spin, axis, q, point, force)
        ref = np.zeros(m.nv)
        mujoco.mj_applyFT(m, d, force, np.zeros(3), point, tb, ref)
        np.testing.assert_allclose(ours, ref, rtol=1e-9, atol=1e-6)


def test_callback_trajectory_equals_python_loop_trajectory():
    sim = make_sim(n_cars=2, speed_kmh=60.0, irregularity={"track_class": "B"})
    m, d = sim.model, sim.data
    qpos0, qvel0 = d.qpos.copy(), d.qvel.copy()
    scratch0, car0, tyre0 = sim.scratch.copy(), sim.outputs["car_out"].copy(), sim.outputs["tyre_out"].copy()
    sim.step(400)
    with_callback = d.qpos.copy()
    # replay from the same state with the kernel called from Python and MuJoCo's callback off
    d.qpos[:], d.qvel[:] = qpos0, qvel0
    d.time = 0.0
    sim.scratch[:], sim.outputs["car_out"][:], sim.outputs["tyre_out"][:] = scratch0, car0, tyre0  # spins too
    args = list(sim.kernel_arrays())
    mujoco.set_mjcb_control(None)
    try:
        for _ in range(400):
            mujoco.mj_forward(m, d)  # poses and velocities for the kernel, as mj_step computes them
            K.compute_forces(*args)
            mujoco.mj_step(m, d)
    finally:
        callback.install()
    np.testing.assert_array_equal(d.qpos, with_callback)


def test_the_bogie_scratch_blocks_hold_what_their_names_say():
    """Each bogie's scratch block, written by the kernel's bogie section for the current state: its
    world angular velocity and velocity (SCB_OMEGA, SCB_VELOCITY) are MuJoCo's mj_objectVelocity of
    the bogie's frame, its beam point and tangent (SCB_POINT, SCB_TANGENT) the straight beam's axis
    abreast of the bogie, and its s guess the bogie's distance along it."""
    sim = make_sim(n_cars=1, speed_kmh=40.0)
    m, d = sim.model, sim.data
    sim.step(50)
    d.qvel[:] += np.random.default_rng(1).normal(size=m.nv) * 0.1  # rates of all sizes, not just the ride's
    mujoco.mj_forward(m, d)
    kernel_sections.bogies_and_flush(1, sim.kernel_arrays())
    bogie_i = sim.tables.bogie_i
    n_bogies = bogie_i.shape[0]
    assert sim.scratch.shape[0] == K.scratch_size(n_bogies) == K.SC_BOGIE_S0 + n_bogies * (1 + K.SC_PER_BOGIE)
    frame = np.zeros(6)
    for b in range(n_bogies):
        body = bogie_i[b, K.BI_BODY]
        o = K.SC_BOGIE_S0 + n_bogies + K.SC_PER_BOGIE * b
        block = sim.scratch[o:o + K.SC_PER_BOGIE]
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, body, frame, 0)  # [angular, linear], world
        np.testing.assert_allclose(block[K.SCB_OMEGA:K.SCB_OMEGA + 3], frame[:3], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(block[K.SCB_VELOCITY:K.SCB_VELOCITY + 3], frame[3:], rtol=1e-12, atol=1e-12)
        tangent = block[K.SCB_TANGENT:K.SCB_TANGENT + 3]
        assert abs(np.linalg.norm(tangent) - 1.0) < 1e-9
        offset = d.xpos[body] - block[K.SCB_POINT:K.SCB_POINT + 3]
        assert abs(offset @ tangent) < 1e-9  # abreast of the bogie: the rest of the offset is across the beam
    # the beam points lie apart by the difference of the bogies' s along the (straight) beam
    s = sim.scratch[K.SC_BOGIE_S0:K.SC_BOGIE_S0 + n_bogies]
    point = [sim.scratch[K.SC_BOGIE_S0 + n_bogies + K.SC_PER_BOGIE * b + K.SCB_POINT:][:3] for b in range(n_bogies)]
    tangent = sim.scratch[K.SC_BOGIE_S0 + n_bogies + K.SCB_TANGENT:][:3]
    assert s[0] - s[1] > 5.0  # the front bogie ahead by about their spacing
    np.testing.assert_allclose(point[0] - point[1], (s[0] - s[1]) * tangent, rtol=0, atol=1e-9)


def test_other_mujoco_models_are_untouched_by_the_callback():
    make_sim(n_cars=1)
    other = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body><freejoint/><geom size="0.1"/></body></worldbody></mujoco>')
    data = mujoco.MjData(other)
    mujoco.mj_step(other, data, nstep=100)
    assert np.all(data.qfrc_applied == 0)
    np.testing.assert_allclose(data.qvel[2], -9.81 * 100 * other.opt.timestep, rtol=1e-9)  # v = g t


def test_dof_count_is_38_per_car_plus_6_per_coupler():
    for n in (1, 2, 4):
        assert make_sim(n_cars=n).dof == 38 * n + 6 * (n - 1)


def test_kernel_ride_sensors_equal_offline_weighting_of_the_recorded_accelerations():
    """The in-kernel Sperling B(f) filter at the physics rate against scipy's sosfilt of the
    accelerations recorded at every physics step (the kernel sees them one step late)."""
    from scipy.signal import lfilter, sosfilt

    from monorail_env.metrics import sperling_weighting_filter_sos

    sim = make_sim(n_cars=2, speed_kmh=60.0, irregularity={"track_class": "B"}, seed=2)
    import pandas as pd

    from monorail_env.metrics import ISO2631_WD, ISO2631_WK, weighting_sos
    from monorail_env.physics.simulator import VELOCITY_ESTIMATE_TAU_S

    lead = sim.run(duration_s=2.0, record_rate_hz=1000.0)  # both filters forget their start here
    sim.take_weighted_acceleration_mean_square()
    sim.take_iso2631_mean_square()
    velocity0 = sim.floor_velocity_estimate()  # the integrator has seen lead[:-1]
    tail = sim.run(duration_s=4.0, record_rate_hz=1000.0)
    kernel_ms = sim.take_weighted_acceleration_mean_square()
    kernel_iso = sim.take_iso2631_mean_square()
    velocity = sim.floor_velocity_estimate()
    run = pd.concat([lead, tail], ignore_index=True)
    n_tail = len(tail)
    for c in range(2):
        for p, point in enumerate(("front", "centre", "rear")):
            for d, direction in enumerate(("vertical", "lateral")):
                x = run[f"car{c}_{point}_acc_{direction}_mps2"].to_numpy()
                y = sosfilt(sperling_weighting_filter_sos(direction, 1000.0), x)
                offline = float(np.mean(y[-n_tail - 1:-1] ** 2))  # the kernel is one step behind
                assert kernel_ms[c, p, d] == pytest.approx(offline, rel=0.01), (c, point, direction)
                iso = sosfilt(weighting_sos(ISO2631_WK if d == 0 else ISO2631_WD, 1000.0), x)
                assert kernel_iso[c, p, d] == pytest.approx(float(np.mean(iso[-n_tail - 1:-1] ** 2)), rel=0.01)
                # leaky integral v[n] = r v[n-1] + dt a[n], r = 1 - dt/tau, continued from the state
                # after lead[:-1] over lead[-1] and tail[:-1] (the kernel is one step behind)
                dt = 1e-3
                r = 1.0 - dt / VELOCITY_ESTIMATE_TAU_S
                v, _ = lfilter([dt], [1.0, -r], x[-n_tail - 1:-1], zi=[r * velocity0[c, p, d]])
                # the kernel projects gravity with the pose one step later than the recording does:
                # g times a ~1e-5 rad angle difference, integrated over tau: up to ~2e-4 m/s here
                assert velocity[c, p, d] == pytest.approx(v[-1], rel=0.02, abs=3e-4)


def test_the_former_ms_names_warn_and_take_the_same_mean_squares():
    """``take_weighted_acceleration_ms`` / ``take_iso2631_ms`` ("ms" read as milliseconds) are
    deprecated aliases of the ``*_mean_square`` methods: the same values, the same reset."""
    sim = make_sim(n_cars=1, speed_kmh=60.0, irregularity={"track_class": "B"}, seed=4)
    sim.step(300)
    for old, new in (("take_weighted_acceleration_ms", "take_weighted_acceleration_mean_square"),
                     ("take_iso2631_ms", "take_iso2631_mean_square")):
        saved = sim.weighted_acc_accum.copy()
        want = getattr(sim, new)()
        after_new = sim.weighted_acc_accum.copy()
        sim.weighted_acc_accum[:] = saved
        with pytest.warns(DeprecationWarning, match=f"TrainSimulator.{old} is deprecated; use TrainSimulator.{new}"):
            got = getattr(sim, old)()
        assert (want > 0).all()
        np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(sim.weighted_acc_accum, after_new)


def test_internal_forces_conserve_momentum_and_angular_momentum():
    """Every suspension and coupler element is an action-reaction pair: on a train floating in free
    space (no tyres, no gravity) the generalized forces do no net work on rigid motions, i.e. the
    total force and the total moment about the origin of all element forces vanish."""
    sim = make_sim(n_cars=2, speed_kmh=30.0, irregularity={"track_class": "C"}, seed=4)
    sim.step(500)  # sheared springs, stroked dampers, an engaged draft gear
    m, d = sim.model, sim.data
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    args = {n: sim._arrays[n] for n in callback.ARRAY_ORDER}
    args["tyre_i"] = sim.tables.tyre_i[:0].copy()  # drop the beam contacts: only internal elements
    args["tyre_f"] = sim.tables.tyre_f[:0].copy()
    args["tyre_out"] = sim.outputs["tyre_out"][:0].copy()
    args["gp"] = sim.gp.copy()
    args["gp"][K.GP_FMAX] = 0.0  # no traction
    args["gp"][K.GP_SENSORS_ON] = 0.0
    K.compute_forces(*[args[n] for n in callback.ARRAY_ORDER])
    qfrc = args["qfrc"].copy()
    # rigid translations and rigid rotations about the world axes: the power of qfrc must vanish
    for axis in np.eye(3):
        vel = np.zeros(m.nv)
        for b in range(1, m.nbody):
            if m.body_jntnum[b] and m.jnt_type[m.body_jntadr[b]] == mujoco.mjtJoint.mjJNT_FREE:
                dof = m.jnt_dofadr[m.body_jntadr[b]]
                vel[dof:dof + 3] = axis  # translation
        assert abs(vel @ qfrc) < 1e-6 * np.abs(qfrc).max()
        vel[:] = 0
        for b in range(1, m.nbody):
            if m.body_jntnum[b] and m.jnt_type[m.body_jntadr[b]] == mujoco.mjtJoint.mjJNT_FREE:
                dof = m.jnt_dofadr[m.body_jntadr[b]]
                vel[dof:dof + 3] = np.cross(axis, d.xpos[b])  # rigid rotation: v = w x r ...
                vel[dof + 3:dof + 6] = d.xmat[b].reshape(3, 3).T @ axis  # ... and body-frame w
        # the old end-point application left ~140 N m here (sheared air springs); rounding is ~1 N m
        assert abs(vel @ qfrc) < 1e-4 * np.abs(qfrc).max()


def test_kernel_arrays_are_declared_once():
    """The signature, the registry's order and the callback's call all follow KERNEL_ARRAYS."""
    import inspect

    names = tuple(name for name, _, _ in K.KERNEL_ARRAYS)
    assert tuple(inspect.signature(K.compute_forces.py_func).parameters) == names == callback.ARRAY_ORDER
    source = callback._callback_source()
    assert all(f"(row, {j})" in source for j in range(len(names)))
    sim = make_sim(n_cars=1)
    arrays = {k: v for k, v in sim._arrays.items() if k != "gp"}
    with pytest.raises(TypeError, match=r"missing \['gp'\]"):
        callback.register(sim.data, {**arrays, "extra": np.zeros(1)})
    with pytest.raises(TypeError, match="'gp' must be a C-contiguous 1-D float64"):
        callback.register(sim.data, {**arrays, "gp": np.zeros((2, 2))})


def test_a_kernel_signature_out_of_step_with_its_declaration_fails_at_import(monkeypatch):
    swapped = (K.KERNEL_ARRAYS[1], K.KERNEL_ARRAYS[0], *K.KERNEL_ARRAYS[2:])
    monkeypatch.setattr(K, "KERNEL_ARRAYS", swapped)
    with pytest.raises(ImportError, match="argument 0 is 'xpos' but KERNEL_ARRAYS declares 'xmat'"):
        K._check_interface()
