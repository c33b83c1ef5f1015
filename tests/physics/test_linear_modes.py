"""Modes of the linearised train against independent calculations: the hand models of test_modes
(undamped, slip-free single car at rest) and a damped free decay of the same model fitted in time."""

from __future__ import annotations

import functools

import mujoco
import numpy as np
import pytest
import scipy.optimize
from test_modes import (
    UNDAMPED_TOL,
    _simulator,
    hand_bounce_hz,
    hand_pitch_hz,
    hand_sway_roll_hz,
    hand_yaw_hz,
)

from monorail_env.analysis.linear import linearize, modes
from monorail_env.config import load_scenario
from monorail_env.physics.simulator import TrainSimulator

FREE_DECAY_TOL = 0.05  # eigenvalue against the time-domain fit: frequency and damping ratio


@functools.cache
def _undamped_modes():
    sim = _simulator("AW0", "slip_free_tyres")
    sim.reset(seed=0, settle=True)
    return sim, modes(linearize(sim), f_max_hz=3.0)


def _mode(df, name: str) -> float:
    return float(df.loc[df.name == name, "frequency_hz"].iloc[0])


@pytest.mark.parametrize("mode", ["bounce", "pitch", "sway", "yaw"])
def test_car_body_modes_match_the_hand_models(mode):
    sim, df = _undamped_modes()
    veh, width = sim.vehicle, sim.scenario.track.beam_width_m
    hand = {"bounce": hand_bounce_hz(veh, "AW0"), "pitch": hand_pitch_hz(veh),
            "sway": hand_sway_roll_hz(veh, width)[0], "yaw": hand_yaw_hz(veh, width)}[mode]
    got = _mode(df, f"car0 {mode}")
    assert got == pytest.approx(hand, rel=UNDAMPED_TOL), (mode, got, hand)
    assert (df.damping_ratio.abs() < 0.02).all()  # dampers and slip off: nearly undamped


def _decay_fit(t, x):
    """Frequency (Hz) and damping ratio of x(t) = a exp(-zeta w t) sin(w_d t + phi) + c."""
    def f(t, a, zw, wd, phi, c):
        return a * np.exp(-zw * t) * np.sin(wd * t + phi) + c
    peak = np.fft.rfftfreq(16 * t.size, t[1] - t[0])[np.argmax(np.abs(np.fft.rfft(x - x.mean(), 16 * t.size)))]
    p, _ = scipy.optimize.curve_fit(f, t, x, p0=(np.abs(x).max(), 1.0, 2 * np.pi * peak, 0.0, x.mean()), maxfev=20000)
    zw, wd = p[1], abs(p[2])
    return wd / (2 * np.pi), zw / np.hypot(zw, wd)


def test_damped_bounce_eigenvalue_matches_a_free_decay_at_speed():
    """Single car at 80 km/h on a smooth beam, every damper on: the bounce eigenvalue (frequency
    and damping ratio) against a damped sinusoid fitted to the body's vertical free decay."""
    sim = TrainSimulator(load_scenario(overrides={"n_cars": 1, "speed_kmh": 80.0, "irregularity": {"psd": "none"}}))
    sim.reset(seed=0, settle=True)
    df = modes(linearize(sim), f_max_hz=3.0)
    row = df[df.name == "car0 bounce"].iloc[0]
    m, d = sim.model, sim.data
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "car0")
    qa, va = int(m.jnt_qposadr[m.body_jntadr[body]]), int(m.jnt_dofadr[m.body_jntadr[body]])
    d.qvel[va + 2] += 0.01
    steps, n = 5, 600  # 200 Hz for 3 s: the mode decays to 2 % of its amplitude
    z = np.empty(n)
    for i in range(n):
        sim.step(steps)
        z[i] = d.qpos[qa + 2]
    f_fit, zeta_fit = _decay_fit(np.arange(1, n + 1) * steps * sim.sim_dt_s, z)
    assert row.frequency_hz == pytest.approx(f_fit, rel=FREE_DECAY_TOL)
    assert row.damping_ratio == pytest.approx(zeta_fit, rel=FREE_DECAY_TOL)
    assert 0.1 < zeta_fit < 0.4  # a damped mode: the damping comparison means something


def test_linearize_leaves_the_simulation_where_it_was():
    sim = TrainSimulator(load_scenario(overrides={"n_cars": 1, "speed_kmh": 60.0}))
    other = TrainSimulator(load_scenario(overrides={"n_cars": 1, "speed_kmh": 60.0}))
    linearize(sim)
    sim.step(200)
    other.step(200)
    np.testing.assert_array_equal(sim.data.qpos, other.data.qpos)
    np.testing.assert_array_equal(sim.outputs["tyre_out"], other.outputs["tyre_out"])
