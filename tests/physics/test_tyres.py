"""Tyre force laws, evaluated by the kernel on a constructed state and compared with the closed
forms: radial spring-damper, slip-angle side force and slip-ratio longitudinal force saturating
at mu*Fz, no pulling force after lift-off."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from physics_helpers import make_sim

from monorail_env.config import load_vehicle
from monorail_env.physics import kernel as K


def _forces(sim):
    mujoco.mj_kinematics(sim.model, sim.data)
    mujoco.mj_comPos(sim.model, sim.data)
    K.compute_forces(*sim.kernel_arrays())
    return sim.outputs["tyre_out"].copy()


def _saturated(fx: float, fy: float, limit: float) -> tuple[float, float]:
    """Combined-slip saturation: the force vector scaled by tanh(|F|/limit) / (|F|/limit)."""
    mag = math.hypot(fx, fy)
    if mag == 0:
        return 0.0, 0.0
    scale = math.tanh(mag / limit) / (mag / limit)
    return fx * scale, fy * scale


@pytest.mark.parametrize("tyre_spin", ["kernel", "mujoco"])
def test_side_slip_gives_the_cornering_force_and_spin_slip_the_longitudinal_force(tyre_spin):
    tc = load_vehicle().tyres.running
    sim = make_sim(n_cars=1, speed_kmh=72.0, tyre_spin=tyre_spin)  # 20 m/s, smooth straight beam
    m, d = sim.model, sim.data
    bogie = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "car0_front_bogie")
    bdof = m.jnt_dofadr[m.body_jntadr[bogie]]
    base = _forces(sim)
    names = sim.tables.tyre_names
    run_rows = [i for i, n in enumerate(names) if n.startswith("car0_front_bogie_running")]
    v_lat = 0.3  # m/s sideways: slip angle atan(0.3 / 20)
    d.qvel[bdof + 1] += v_lat
    tyre = run_rows[0]
    if sim.spin_in_kernel:  # the kernel's state: the absolute rate, the bogie's own ~0 here
        sim.outputs["tyre_out"][tyre, K.TO_SPIN_ABS] *= 1.002  # spinning 0.2 % faster than rolling
    else:
        d.qvel[sim.tables.tyre_i[tyre, K.TI_SPIN_DOF]] *= 1.002
    out = _forces(sim)
    v = float(d.qvel[bdof])
    for i in run_rows:
        fz = out[i, K.TO_RADIAL]
        assert fz == pytest.approx(base[i, K.TO_RADIAL], rel=1e-3)  # vertical state unchanged
        alpha = math.atan(v_lat / v)
        # the tyres already carry the traction at their steady slip kappa0 (tiny: linear range);
        # spinning 0.2 % faster adds 0.002 (1 + kappa0) to the slip ratio (omega R - v) / v
        kappa0 = base[i, K.TO_LONG] / tc.longitudinal_slip_stiffness_N
        kappa = kappa0 + (0.002 * (1.0 + kappa0) if i == tyre else 0.0)
        fx, fy = _saturated(tc.longitudinal_slip_stiffness_N * kappa, -tc.cornering_stiffness_Nprad * alpha,
                            tc.friction_coefficient * fz)
        assert out[i, K.TO_SIDE] == pytest.approx(fy, rel=0.02)
        assert out[i, K.TO_LONG] == pytest.approx(fx, rel=0.02)


def test_large_slip_saturates_at_mu_times_normal_force():
    tc = load_vehicle().tyres.running
    sim = make_sim(n_cars=1, speed_kmh=36.0)
    m, d = sim.model, sim.data
    bogie = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "car0_rear_bogie")
    d.qvel[m.jnt_dofadr[m.body_jntadr[bogie]] + 1] += 5.0  # a 27 degree slip angle
    out = _forces(sim)
    rows = [i for i, n in enumerate(sim.tables.tyre_names) if n.startswith("car0_rear_bogie_running")]
    for i in rows:
        total = math.hypot(out[i, K.TO_SIDE], out[i, K.TO_LONG])
        limit = tc.friction_coefficient * out[i, K.TO_RADIAL]
        assert total <= limit * (1 + 1e-9)
        assert total > 0.99 * limit


def test_radial_force_is_spring_plus_damper_and_never_pulls():
    tc = load_vehicle().tyres.guide
    sim = make_sim(n_cars=1)
    m, d = sim.model, sim.data
    bogie = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "car0_front_bogie")
    bq = m.jnt_qposadr[m.body_jntadr[bogie]]
    bdof = m.jnt_dofadr[m.body_jntadr[bogie]]
    names = sim.tables.tyre_names
    left = names.index("car0_front_bogie_guide_fl")
    right = names.index("car0_front_bogie_guide_fr")
    base = _forces(sim)
    shift, speed = 0.004, 0.05  # bogie 4 mm to the left, moving left at 5 cm/s
    d.qpos[bq + 1] += shift
    d.qvel[bdof + 1] += speed
    out = _forces(sim)
    # the left guide tyre sits outside the left face: moving left opens it, the right one closes
    k, c = tc.radial_stiffness_Npm, tc.radial_damping_Nspm
    assert out[left, K.TO_RADIAL] == pytest.approx(base[left, K.TO_RADIAL] - k * shift - c * speed, rel=1e-3)
    assert out[right, K.TO_RADIAL] == pytest.approx(base[right, K.TO_RADIAL] + k * shift + c * speed, rel=1e-3)
    d.qpos[bq + 1] += 0.05  # far off the left face: lifted off, force exactly zero, not negative
    out = _forces(sim)
    assert out[left, K.TO_RADIAL] == 0.0
    assert out[left, K.TO_DEFLECTION] < 0.0
    assert np.all(out[:, K.TO_RADIAL] >= 0.0)


@pytest.mark.parametrize("ratio", [1e-4, 0.05, 0.15, 0.1999, 0.2001, 0.3, 0.6, 1.5, 4.0])
def test_friction_saturation_is_tanh_of_the_force_ratio_on_both_sides_of_the_series_switch(ratio):
    """_slip_forces switches from tanh(r)/r to its series at r = 0.2 (it compares r^2 with 0.04):
    either side gives the closed form to 1e-7, along any direction of the slip."""
    fn, mu, c_kappa, c_alpha = 2.0e4, 0.7, 3.0e5, 2.0e5
    for angle in (0.0, 0.7, 2.0, 4.0):
        kappa = ratio * mu * fn * math.cos(angle) / c_kappa  # unsaturated force ratio * limit along angle
        alpha = -ratio * mu * fn * math.sin(angle) / c_alpha
        tan_alpha = math.tan(alpha)
        fl, fs, scale = K._slip_forces(kappa, tan_alpha, fn, c_kappa, c_alpha, mu)
        expected_fl, expected_fs = _saturated(c_kappa * kappa, -c_alpha * alpha, mu * fn)
        assert scale == pytest.approx(math.tanh(ratio) / ratio, rel=1e-7)
        assert fl == pytest.approx(expected_fl, rel=1e-7, abs=1e-9 * mu * fn)
        assert fs == pytest.approx(expected_fs, rel=1e-7, abs=1e-9 * mu * fn)
