"""The inter-car yaw damper option (vehicle.inter_car_damper): its table rows, the force and yaw
moment of a relative yaw rate against the closed form, and nothing at all when it is off."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from physics_helpers import make_sim

from monorail_env.physics import kernel as K

C_NSPM, Y_M, H_M = 2.0e5, 1.15, 1.2
ON = {"inter_car_damper": {"damping_Nspm": C_NSPM, "half_spacing_m": Y_M, "height_m": H_M}}


@pytest.fixture(scope="module")
def two_cars():
    return make_sim(ON, n_cars=2)


def _evaluate(sim) -> np.ndarray:
    """One kernel evaluation at the current qpos/qvel; returns the accumulated world wrenches."""
    mujoco.mj_kinematics(sim.model, sim.data)
    mujoco.mj_comPos(sim.model, sim.data)
    K.compute_forces(*sim.kernel_arrays())
    return sim._arrays["wrench"].copy()


def _body(sim, name: str) -> int:
    return mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, name)


def _dof(sim, body: int) -> int:
    return int(sim.model.jnt_dofadr[sim.model.body_jntadr[body]])


def test_tables_hold_a_left_and_right_damper_per_coupler():
    sim = make_sim(ON, n_cars=4)
    t = sim.tables
    off = make_sim(n_cars=4)
    n_bogie = len(off.damper_names)
    assert t.damp_names[:n_bogie] == off.damper_names  # the bogie dampers first, unchanged
    assert t.damp_names[n_bogie:] == [f"coupler{k}_yaw_damper_{s}" for k in range(3) for s in ("l", "r")]
    assert t.inter_car_dampers == list(range(n_bogie, n_bogie + 6))
    np.testing.assert_array_equal(sim.controllable_damper_indices, np.arange(n_bogie))
    for k, cp in enumerate(sim.layout.couplers):
        front, rear = sim.layout.cars[k], sim.layout.cars[k + 1]
        for j, side in enumerate((1.0, -1.0)):
            row = n_bogie + 2 * k + j
            assert t.damp_i[row, K.DI_A] == _body(sim, f"car{k}") == _body(sim, f"car{cp.front_car}")
            assert t.damp_i[row, K.DI_B] == _body(sim, f"car{k + 1}")
            assert t.damp_i[row, K.DI_MODE] == K.MODE_PASSIVE
            p = t.damp_f[row]
            # facing over-coupler ends, at +-y and the damper's height above the beam top
            np.testing.assert_allclose(p[K.DF_PA:K.DF_PA + 3],
                                       (-front.length_m / 2, side * Y_M, H_M - front.body_z_m - front.sink_m))
            np.testing.assert_allclose(p[K.DF_PB:K.DF_PB + 3],
                                       (rear.length_m / 2, side * Y_M, H_M - rear.body_z_m - rear.sink_m))
            np.testing.assert_array_equal(p[K.DF_AXIS:K.DF_AXIS + 3], (1.0, 0.0, 0.0))
            assert p[K.DF_C] == C_NSPM and p[K.DF_BLOW] >= 1e12  # no relief valve unless one is set
    # at rest on the straight the two ends coincide along the axis: zero stroke
    np.testing.assert_allclose(sim.damper_stroke_m[t.inter_car_dampers], 0.0, atol=1e-4)


def test_option_off_gives_exactly_the_old_tables():
    off = make_sim(n_cars=4)
    zero = make_sim({"inter_car_damper": {"damping_Nspm": 0.0, "half_spacing_m": 1.0}}, n_cars=4)
    assert off.tables.inter_car_dampers == [] == zero.tables.inter_car_dampers
    assert len(off.damper_names) == 4 * 2 * 3  # lateral + two vertical per bogie
    assert all("_bogie_" in n for n in off.damper_names)
    assert zero.damper_names == off.damper_names
    np.testing.assert_array_equal(zero.tables.damp_f, off.tables.damp_f)
    np.testing.assert_array_equal(zero.tables.damp_i, off.tables.damp_i)
    np.testing.assert_array_equal(off.controllable_damper_indices, np.arange(len(off.damper_names)))


def test_relative_yaw_rate_gives_c_y_rate_per_damper_and_the_yaw_moment(two_cars):
    sim = two_cars
    d = sim.data
    rows = sim.tables.inter_car_dampers
    car0, car1 = _body(sim, "car0"), _body(sim, "car1")
    q0 = d.qvel.copy()
    _evaluate(sim)
    v0 = sim.damper_velocity_mps[rows].copy()
    assert np.abs(v0).max() < 1e-4  # settled at rest
    for rate in (0.02, -0.05):  # rad/s of car 1 against car 0 (body-frame z = world z at rest)
        d.qvel[:] = q0
        d.qvel[_dof(sim, car1) + 5] += rate
        wrench = _evaluate(sim)
        v = sim.damper_velocity_mps[rows] - v0
        f = sim.damper_force_N[rows]
        # stroke rate of the left (+y) damper -y r, of the right one +y r; force on car 1: -c v
        np.testing.assert_allclose(v, [-Y_M * rate, Y_M * rate], rtol=1e-3)
        np.testing.assert_allclose(f, [C_NSPM * Y_M * rate, -C_NSPM * Y_M * rate], rtol=1e-3, atol=2.0)
        assert (sim.damper_power_W[rows] >= 0).all()
        # the pair: no net force, a yaw moment -2 c y^2 r on car 1 and the opposite one on car 0
        expected = -2 * C_NSPM * Y_M**2 * rate
        # (the rest of the train, tyres and coupler, sees the same yaw rate: compare with c = 0)
        sim.tables.damp_f[rows, K.DF_C] = 0.0
        bare = _evaluate(sim)
        sim.tables.damp_f[rows, K.DF_C] = C_NSPM
        m1 = wrench[car1, 5] - bare[car1, 5]
        m0 = wrench[car0, 5] - bare[car0, 5]
        assert m1 == pytest.approx(expected, rel=1e-3)
        assert m0 == pytest.approx(-expected, rel=1e-3)
        # no net force beyond the few newtons of the settled state's residual velocities
        assert abs(wrench[car1, 0] - bare[car1, 0]) < 5.0
    d.qvel[:] = q0


def test_equal_yaw_rates_and_a_held_relative_angle_give_no_damper_force(two_cars):
    """What separates the damper from a stiff joint: the quasi-static curving angle costs nothing."""
    sim = two_cars
    d, m = sim.data, sim.model
    rows = sim.tables.inter_car_dampers
    car0, car1 = _body(sim, "car0"), _body(sim, "car1")
    q0, p0 = d.qvel.copy(), d.qpos.copy()
    _evaluate(sim)
    v0 = sim.damper_velocity_mps[rows].copy()
    d.qvel[_dof(sim, car0) + 5] += 0.05
    d.qvel[_dof(sim, car1) + 5] += 0.05
    _evaluate(sim)
    np.testing.assert_allclose(sim.damper_velocity_mps[rows] - v0, 0.0, atol=1e-6)  # y r = 0.06 m/s
    # car 1 turned by 0.05 rad about its centre, at rest: the strokes differ by -2 y sin(angle)
    d.qvel[:] = q0
    angle = 0.05
    adr = m.jnt_qposadr[m.body_jntadr[car1]]
    quat = d.qpos[adr + 3:adr + 7].copy()
    turn = np.array([np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)])
    mujoco.mju_mulQuat(d.qpos[adr + 3:adr + 7], turn, quat)
    _evaluate(sim)
    stroke = sim.damper_stroke_m[rows]
    assert stroke[0] - stroke[1] == pytest.approx(-2 * Y_M * np.sin(angle), rel=2e-3)
    np.testing.assert_allclose(sim.damper_velocity_mps[rows] - v0, 0.0, atol=1e-6)  # y r = 0.06 m/s
    np.testing.assert_allclose(sim.damper_force_N[rows], 0.0, atol=5.0)
    d.qpos[:], d.qvel[:] = p0, q0


def test_blowoff_limits_the_force():
    sim = make_sim({"inter_car_damper": {"damping_Nspm": C_NSPM, "half_spacing_m": Y_M,
                                         "blowoff_force_N": 1.0e4, "post_blowoff_ratio": 0.2}}, n_cars=2)
    rows = sim.tables.inter_car_dampers
    car1 = _body(sim, "car1")
    rate = 0.2  # stroke rate 0.23 m/s: 46 kN linear, beyond the 10 kN relief
    sim.data.qvel[_dof(sim, car1) + 5] += rate
    _evaluate(sim)
    v = sim.damper_velocity_mps[rows]
    for vi, fi in zip(v, sim.damper_force_N[rows], strict=True):
        assert abs(fi) == pytest.approx(1.0e4 + 0.2 * (C_NSPM * abs(vi) - 1.0e4), rel=1e-9)
        assert fi * vi < 0


def test_inter_car_dampers_are_never_semi_active_slots(two_cars):
    sim = two_cars
    rows = sim.tables.inter_car_dampers
    with pytest.raises(ValueError, match="passive inter-car damper"):
        sim.set_damper_mode(rows, "force")
    sim.set_damper_mode(np.arange(len(sim.damper_names)), "passive")  # allowed: what the envs do


def test_lateral_damper_row_and_its_force_on_a_relative_lateral_velocity():
    """lateral_damping_Nspm: one damper per coupler along the front car's y on the centre line; a
    lateral velocity u of car 1 gives the stroke rate u and the force -c u on car 1."""
    c_lat = 3.0e5
    sim = make_sim({"inter_car_damper": {"lateral_damping_Nspm": c_lat, "height_m": H_M}}, n_cars=2)
    t = sim.tables
    (row,) = t.inter_car_dampers
    assert t.damp_names[row] == "coupler0_shear_damper" and len(t.damp_names) == 12 + 1
    front, rear = sim.layout.cars
    p = t.damp_f[row]
    np.testing.assert_allclose(p[K.DF_PA:K.DF_PA + 3], (-front.length_m / 2, 0.0, H_M - front.body_z_m - front.sink_m))
    np.testing.assert_allclose(p[K.DF_PB:K.DF_PB + 3], (rear.length_m / 2, 0.0, H_M - rear.body_z_m - rear.sink_m))
    np.testing.assert_array_equal(p[K.DF_AXIS:K.DF_AXIS + 3], (0.0, 1.0, 0.0))
    assert p[K.DF_C] == c_lat
    car0, car1 = _body(sim, "car0"), _body(sim, "car1")
    _evaluate(sim)
    v0 = float(sim.damper_velocity_mps[row])
    u = 0.01
    sim.data.qvel[_dof(sim, car1) + 1] += u
    wrench = _evaluate(sim)
    v = float(sim.damper_velocity_mps[row])
    assert v - v0 == pytest.approx(u, rel=1e-6)
    assert float(sim.damper_force_N[row]) == pytest.approx(-c_lat * v, rel=1e-9)
    sim.tables.damp_f[row, K.DF_C] = 0.0
    bare = _evaluate(sim)
    assert wrench[car1, 1] - bare[car1, 1] == pytest.approx(-c_lat * v, rel=1e-6)
    assert wrench[car0, 1] - bare[car0, 1] == pytest.approx(c_lat * v, rel=1e-6)
    # the controllable slots are still the twelve bogie dampers, and the yaw pair is absent
    np.testing.assert_array_equal(sim.controllable_damper_indices, np.arange(12))
    assert not any("yaw_damper" in n for n in t.damp_names)
