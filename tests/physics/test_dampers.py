"""Dampers: the passive law and the semi-active MR damper (dissipative only, lagged command)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from physics_helpers import make_sim

from monorail_env.config import load_vehicle
from monorail_env.physics import kernel as K


def bingham(v: float, current: float, mr) -> float:
    """|F| of the Bingham MR damper written from the config (independent of the kernel)."""
    c0 = mr.viscous_off_Nspm + (mr.viscous_on_Nspm - mr.viscous_off_Nspm) * current / mr.max_current_A
    frac = (1 - math.exp(-current / mr.current_scale_A)) / (1 - math.exp(-mr.max_current_A / mr.current_scale_A))
    fc = mr.yield_force_off_N + (mr.yield_force_max_N - mr.yield_force_off_N) * frac
    return c0 * abs(v) + fc * math.tanh(abs(v) / mr.smoothing_velocity_mps)


def _moving_sim():
    sim = make_sim(n_cars=1, speed_kmh=60.0, irregularity={"track_class": "B"}, seed=5)
    sim.step(200)
    return sim


def test_passive_damper_force_opposes_motion_with_blowoff():
    sec = load_vehicle().secondary_suspension
    c, blow, post = sec.lateral_damper_damping_Nspm, sec.lateral_damper_blowoff_force_N, sec.damper_post_blowoff_ratio
    for v in (-0.5, -0.1, -0.01, 0.0, 0.01, 0.2, 0.6):
        f = K.passive_damper_force(v, c, blow, post)
        linear = c * abs(v)
        mag = linear if linear <= blow else blow + post * (linear - blow)
        assert f == pytest.approx(-math.copysign(mag, v) if v else 0.0, abs=1e-9)


def test_mr_current_mode_gives_the_bingham_force_at_the_lagged_current():
    sim = _moving_sim()
    mr_lat = load_vehicle().mr_damper.lateral
    lateral = [i for i, n in enumerate(sim.damper_names) if n.endswith("lateral_damper")]
    sim.set_damper_mode(lateral, "current")
    sim.damper_command[lateral] = 1.5
    dt, tau = sim.sim_dt_s, mr_lat.lag_time_constant_s
    state = 0.0
    for _ in range(round(5 * tau / dt)):
        sim.step(1)
        state += dt / (tau + dt) * (1.5 - state)
        out = sim.outputs["damp_out"][lateral]
        for row in out:
            assert row[K.DO_STATE] == pytest.approx(state, rel=1e-9)
            v = row[K.DO_VREL]
            assert abs(row[K.DO_FORCE]) == pytest.approx(bingham(v, state, mr_lat), rel=1e-9)
            assert row[K.DO_FORCE] * v <= 0.0  # dissipative
            assert row[K.DO_POWER] >= 0.0
    # after five time constants the current is within 1 % of the command
    assert state > 0.99 * 1.5


def test_mr_force_mode_realises_the_closest_feasible_dissipative_force():
    sim = _moving_sim()
    mr_lat = load_vehicle().mr_damper.lateral
    lateral = [i for i, n in enumerate(sim.damper_names) if n.endswith("lateral_damper")]
    sim.set_damper_mode(lateral, "force")
    seen_clip_low = seen_clip_high = seen_inside = False
    rng = np.random.default_rng(0)
    for _ in range(400):
        cmd = rng.uniform(-15e3, 15e3, size=len(lateral))
        sim.damper_command[lateral] = cmd
        before = sim.outputs["damp_out"][lateral, K.DO_STATE].copy()
        sim.step(1)
        out = sim.outputs["damp_out"][lateral]
        lagged = before + sim.sim_dt_s / (mr_lat.lag_time_constant_s + sim.sim_dt_s) * (cmd - before)
        for row, want in zip(out, lagged, strict=True):
            v = row[K.DO_VREL]
            f_min, f_max = bingham(v, 0.0, mr_lat), bingham(v, mr_lat.max_current_A, mr_lat)
            dissipative = -want * np.sign(v)  # commanded magnitude in the direction that dissipates
            expected = min(max(dissipative, f_min), f_max)
            assert abs(row[K.DO_FORCE]) == pytest.approx(expected, rel=1e-9, abs=1e-9)
            assert row[K.DO_FORCE] * v <= 0.0
            seen_clip_low |= dissipative < f_min
            seen_clip_high |= dissipative > f_max
            seen_inside |= f_min < dissipative < f_max
    assert seen_clip_low and seen_clip_high and seen_inside


def test_current_for_force_inverts_the_force_law():
    sim = _moving_sim()
    f = sim.tables.damp_f
    v = np.full(len(f), 0.05)
    currents = np.linspace(0, 2, len(f))
    mr = load_vehicle().mr_damper
    forces = [bingham(0.05, i, mr.lateral if n.endswith("lateral_damper") else mr.vertical)
              for i, n in zip(currents, sim.damper_names, strict=True)]
    np.testing.assert_allclose(K.mr_current_for_force(v, np.array(forces), f), currents, atol=1e-6)


def test_the_python_force_law_equals_the_compiled_one_on_a_grid_of_velocities_and_currents():
    """kernel.mr_force_magnitude_N (the Python side's one copy of the Bingham law: the env's force
    scale, mr_current_for_force) against the compiled mr_force_magnitude the kernel steps with, and
    both against the law written from the config; the full current gives exactly c0_on v + fc_max
    tanh(v / v0), the force scale's formula before the two were one."""
    sim = make_sim(n_cars=1)
    p = sim.tables.damp_f
    mr = load_vehicle().mr_damper
    velocities = np.concatenate([np.linspace(-0.6, 0.6, 49), [-1e-4, 0.0, 1e-4, 0.1]])
    for row, name in enumerate(sim.damper_names):
        q = p[row]
        config = mr.lateral if name.endswith("lateral_damper") else mr.vertical
        imax = q[K.DF_IMAX]
        rows = np.repeat(p[row:row + 1], len(velocities), axis=0)
        for current in np.linspace(0.0, imax, 9):
            python = K.mr_force_magnitude_N(velocities, current, rows)
            compiled = [K.mr_force_magnitude(v, current, q[K.DF_C0_OFF], q[K.DF_C0_ON], q[K.DF_FC_OFF],
                                             q[K.DF_FC_MAX], q[K.DF_I0], imax, q[K.DF_V0]) for v in velocities]
            np.testing.assert_allclose(python, compiled, rtol=1e-13, atol=1e-9, err_msg=f"{name} at {current} A")
            np.testing.assert_allclose(python, [bingham(v, current, config) for v in velocities], rtol=1e-12,
                                       atol=1e-9)
        full = q[K.DF_C0_ON] * np.abs(velocities) + q[K.DF_FC_MAX] * np.tanh(np.abs(velocities) / q[K.DF_V0])
        np.testing.assert_array_equal(K.mr_force_magnitude_N(velocities, imax, rows), full)
    v_ref = 0.1
    expected = p[:, K.DF_C0_ON] * v_ref + p[:, K.DF_FC_MAX] * np.tanh(v_ref / p[:, K.DF_V0])
    np.testing.assert_array_equal(sim.damper_full_current_force_N(v_ref), expected)
    np.testing.assert_array_equal(sim.damper_full_current_force_N(-v_ref), -expected)


def test_damper_command_N_is_a_deprecated_name_of_the_same_buffer():
    """``damper_command_N`` held N, A or a force ratio by the mode; ``damper_command`` is its name now."""
    sim = make_sim(n_cars=1)
    with pytest.warns(DeprecationWarning, match="use TrainSimulator.damper_command"):
        old = sim.damper_command_N
    old[2] = 0.25
    assert sim.damper_command[2] == 0.25 and old is sim.damper_command


def test_bad_damper_mode_or_index_is_refused():
    sim = make_sim(n_cars=1)
    with pytest.raises(ValueError, match="mode = 'semi'"):
        sim.set_damper_mode([0], "semi")
    with pytest.raises(ValueError, match="must be in 0..5"):
        sim.set_damper_mode([6], "force")
