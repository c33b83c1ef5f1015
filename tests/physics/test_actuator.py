"""The force actuator of the fully active mode (issue 29 §2): its force, stroke and bandwidth limits and
its power balance, each against a calculation written here from the vehicle file, not the kernel's."""

from __future__ import annotations

import math

import numpy as np
import pytest
from physics_helpers import make_sim

from monorail_env.config import load_vehicle
from monorail_env.physics import kernel as K

DT = 0.001  # the scenarios' physics step (s)


def _sim(vehicle_overrides=None, **scenario):
    """A single car running at 60 km/h on a class B beam, its lateral and vertical dampers active."""
    sim = make_sim(vehicle_overrides, n_cars=1, speed_kmh=60.0, irregularity={"track_class": "B"}, seed=5,
                   **scenario)
    ctrl = sim.controllable_damper_indices
    sim.set_damper_mode(ctrl, "active")
    sim.step(100)
    return sim, ctrl


def _record(sim, ctrl, command, n: int) -> dict[str, np.ndarray]:
    """``n`` physics steps, one at a time, with ``command(k)`` (N per controlled damper) before step k;
    per step the outputs of that step's force evaluation."""
    names = ("act", "state", "vrel", "stroke", "force", "p_mech", "p_elec", "work", "energy")
    cols = (K.DO_ACT_FORCE, K.DO_STATE, K.DO_VREL, K.DO_STROKE, K.DO_FORCE, K.DO_ACT_POWER, K.DO_ACT_ELECTRIC,
            K.DO_ACT_WORK, K.DO_ACT_ENERGY)
    out = {k: np.empty((n, len(ctrl))) for k in names}
    out["work0"] = sim.outputs["damp_out"][ctrl, K.DO_ACT_WORK].copy()
    out["energy0"] = sim.outputs["damp_out"][ctrl, K.DO_ACT_ENERGY].copy()
    out["gap"] = np.empty((n, len(ctrl), 3))  # world pB - pA from MuJoCo's poses (no velocity involved)
    out["axis"] = np.empty((n, len(ctrl), 3))  # the world axis
    t, d = sim.tables, sim.data
    a, b = t.damp_i[ctrl, K.DI_A], t.damp_i[ctrl, K.DI_B]
    pa, pb = t.damp_f[ctrl, K.DF_PA:K.DF_PA + 3], t.damp_f[ctrl, K.DF_PB:K.DF_PB + 3]
    axis = t.damp_f[ctrl, K.DF_AXIS:K.DF_AXIS + 3]
    for k in range(n):
        sim.damper_command[ctrl] = command(k)
        sim.step(1)
        row = sim.outputs["damp_out"][ctrl]
        for name, col in zip(names, cols, strict=True):
            out[name][k] = row[:, col]
        # after mj_step the poses are those this step's forces were computed at
        ra, rb = d.xmat[a].reshape(-1, 3, 3), d.xmat[b].reshape(-1, 3, 3)
        out["gap"][k] = (d.xpos[b] + np.einsum("nij,nj->ni", rb, pb)) - (d.xpos[a] + np.einsum("nij,nj->ni", ra, pa))
        out["axis"][k] = np.einsum("nij,nj->ni", ra, axis)
    return out


def _passive(sim, ctrl, v):
    p = sim.tables.damp_f[ctrl]
    return np.array([K.passive_damper_force(float(x), p[i, K.DF_C], p[i, K.DF_BLOW], p[i, K.DF_POST])
                     for i, x in enumerate(v)])


def test_force_limit_holds_and_is_reached():
    """A command of five times the limit, either sign, gives the limit and never more; the lagged state
    is clipped before the lag, so it never overshoots."""
    act = load_vehicle().actuator
    sim, ctrl = _sim()
    limit = sim.actuator_force_limit_N[ctrl]
    lateral = np.array(["lateral" in sim.damper_names[i] for i in ctrl])
    np.testing.assert_array_equal(limit, np.where(lateral, act.lateral.force_limit_N, act.vertical.force_limit_N))
    for sign in (1.0, -1.0):
        rec = _record(sim, ctrl, lambda k, s=sign: s * 5.0 * limit, 300)
        assert np.all(np.abs(rec["act"]) <= limit * (1 + 1e-12))
        assert np.all(np.abs(rec["state"]) <= limit * (1 + 1e-12))
        # after 300 ms (19 time constants) the state is at the limit; where the stroke gate leaves it, so is the force
        np.testing.assert_allclose(rec["state"][-1], sign * limit, rtol=1e-6)


def test_bandwidth_first_order_step_and_minus_3_dB_at_the_bandwidth():
    """A step of 1 kN reaches 1 - 1/e of it one time constant 1 / (2 pi f_bw) later (continuous
    first-order lag, within the implicit Euler step's error), and a sine at f_bw comes out at
    1/sqrt(2) of its amplitude, lagging 45 degrees."""
    act = load_vehicle().actuator.lateral
    tau = 1.0 / (2 * math.pi * act.bandwidth_Hz)
    sim, ctrl = _sim()
    one = np.full(len(ctrl), 1.0e3)
    rec = _record(sim, ctrl, lambda k: one, 200)
    t = DT * np.arange(1, 201)
    expected = 1.0e3 * (1.0 - np.exp(-t / tau))
    assert np.abs(rec["state"] - expected[:, None]).max() < 0.03 * 1.0e3
    k_tau = int(round(tau / DT)) - 1
    np.testing.assert_allclose(rec["state"][k_tau], 1.0e3 * (1 - math.exp(-1)), rtol=0.05)
    # a sine at the bandwidth after the step's transient has gone: amplitude and phase by projection
    sim, ctrl = _sim()
    w = 2 * math.pi * act.bandwidth_Hz
    n = 1000
    rec = _record(sim, ctrl, lambda k: 1.0e3 * math.sin(w * DT * k) * np.ones(len(ctrl)), n)
    k = np.arange(n)[300:]  # 3 periods of transient dropped, 7 whole periods kept
    basis = np.stack([np.sin(w * DT * k), np.cos(w * DT * k)], axis=1)
    coef, *_ = np.linalg.lstsq(basis, rec["state"][300:], rcond=None)
    gain = np.hypot(coef[0], coef[1]) / 1.0e3
    phase = np.degrees(np.arctan2(coef[1], coef[0]))
    np.testing.assert_allclose(gain, 1 / math.sqrt(2), rtol=0.03)
    np.testing.assert_allclose(phase, -45.0, atol=3.0)


def test_stroke_limit_no_outward_force_beyond_it_and_the_fade_before_it():
    """With a 5 mm stroke limit and a full outward command on every actuator, the force never pushes
    the stroke further out beyond the limit, is the lagged command inside 90 % of it, and in between
    the linear fade (limit - |s|) / (0.1 limit) of it; the mean stroke stays near the limit."""
    limit = 0.005
    overrides = {"actuator": {g: {"stroke_limit_m": limit} for g in ("lateral", "vertical")}}
    sim, ctrl = _sim(overrides)
    f_max = sim.actuator_force_limit_N[ctrl]
    rec = _record(sim, ctrl, lambda k: f_max, 1500)
    s, f, state = rec["stroke"], rec["act"], rec["state"]
    outward = f * s > 0
    beyond = np.abs(s) >= limit
    assert beyond.any(), "the test must drive some actuator to its stroke limit"
    assert not np.any(outward & beyond)
    inside = np.abs(s) <= 0.9 * limit
    np.testing.assert_array_equal(f[inside], state[inside])
    band = ~inside & ~beyond & (state * s > 0)
    fade = state * (limit - np.abs(s)) / (0.1 * limit)
    np.testing.assert_allclose(f[band], fade[band], rtol=1e-9, atol=1e-6)
    # the suspension still moves on the beam (+-1 cm here, and a few mm of mean offset at zero force),
    # but the mean stroke the actuators hold stays within twice the limit, where the same command
    # without the gate holds 2-3 cm (measured: 22-33 mm)
    assert np.all(np.abs(s[500:].mean(axis=0)) < 2.0 * limit)


def test_power_balance_work_from_the_poses_and_the_efficiency_model():
    """Over 1.5 s of a varying command on a rough beam: the kernel's work integral is force x
    relative velocity summed; the same work from the force times the attachment points' displacement
    along the axis (MuJoCo's poses, not velocities) agrees within 2 % of the energy moved; the
    electrical energy is P / eta while motoring and eta P while regenerating, summed; and the total
    damper force is the passive damper's plus the actuator's."""
    eta = load_vehicle().actuator.lateral.efficiency
    assert load_vehicle().actuator.vertical.efficiency == eta
    sim, ctrl = _sim()
    f_max = sim.actuator_force_limit_N[ctrl]
    phase = np.arange(len(ctrl))
    n = 1500
    rec = _record(sim, ctrl, lambda k: 0.6 * f_max * np.sin(2 * math.pi * 3.0 * DT * k + phase), n)
    f, v, s = rec["act"], rec["vrel"], rec["stroke"]
    np.testing.assert_allclose(rec["p_mech"], f * v, rtol=1e-12, atol=1e-9)
    work = rec["work"][-1] - rec["work0"]
    np.testing.assert_allclose(work, (f * v).sum(axis=0) * DT, rtol=1e-9, atol=1e-6)
    # the force of step k, along the axis, acts while the attachment points move from their poses of
    # step k to those of step k + 1: its work from MuJoCo's poses alone
    moved = np.einsum("kni,kni->kn", rec["axis"][:-1], np.diff(rec["gap"], axis=0))
    from_poses = (f[:-1] * moved).sum(axis=0)
    gross = np.abs(f[:-1] * v[:-1]).sum(axis=0) * DT  # J moved either way: the scale of the comparison
    assert gross.min() > 100.0
    # MuJoCo's semi-implicit Euler moves the points by the step's new velocity: exactly that work ...
    np.testing.assert_array_less(np.abs(from_poses - (f[:-1] * v[1:]).sum(axis=0) * DT), 1e-4 * gross)
    # ... and the kernel's rectangle rule (the step's force x its velocity) within its O(dt) error
    np.testing.assert_array_less(np.abs(from_poses - (rec["work"][-2] - rec["work0"])), 0.02 * gross)
    assert s.shape == f.shape
    p = f * v
    p_elec = np.where(p > 0, p / eta, p * eta)
    np.testing.assert_allclose(rec["p_elec"], p_elec, rtol=1e-12, atol=1e-9)
    energy = rec["energy"][-1] - rec["energy0"]
    np.testing.assert_allclose(energy, p_elec.sum(axis=0) * DT, rtol=1e-9, atol=1e-6)
    assert (p > 0).any() and (p < 0).any()  # it both motored and regenerated
    assert np.all(energy >= work - 1e-9)  # losses either way
    for k in (0, n // 2, n - 1):
        sim_v = v[k]
        np.testing.assert_allclose(rec["force"][k], _passive(sim, ctrl, sim_v) + f[k], rtol=1e-12, atol=1e-9)


def test_replacing_the_damper_the_actuator_carries_its_force_through_the_lag():
    """``parallel_to_passive_damper: false``: no passive damper; at zero command the actuator's
    state follows the passive damper's force at each step's velocity through the lag (implicit
    Euler, recomputed here), and it is the whole damper force."""
    act = load_vehicle().actuator
    overrides = {"actuator": {g: {"parallel_to_passive_damper": False} for g in ("lateral", "vertical")}}
    sim, ctrl = _sim(overrides)
    rec = _record(sim, ctrl, lambda k: np.zeros(len(ctrl)), 300)
    lateral = np.array(["lateral" in sim.damper_names[i] for i in ctrl])
    tau = np.where(lateral, act.lateral.lag_time_constant_s, act.vertical.lag_time_constant_s)
    lag = DT / (tau + DT)
    state = rec["state"][0].copy()
    for k in range(1, 300):
        want = np.clip(_passive(sim, ctrl, rec["vrel"][k]), -sim.actuator_force_limit_N[ctrl],
                       sim.actuator_force_limit_N[ctrl])
        state = state + lag * (want - state)
        np.testing.assert_allclose(rec["state"][k], state, rtol=1e-9, atol=1e-6)
    np.testing.assert_array_equal(rec["force"], rec["act"])
    assert np.abs(rec["force"]).max() > 10.0


@pytest.mark.parametrize("key, value, fragment", [
    ("force_limit_N", 0.0, "force_limit_N"), ("stroke_limit_m", -0.01, "stroke_limit_m"),
    ("bandwidth_Hz", 0.0, "bandwidth_Hz"), ("efficiency", 1.2, "efficiency")])
def test_bad_actuator_parameters_are_refused_naming_them(key, value, fragment):
    from monorail_env.config import ConfigError

    with pytest.raises(ConfigError, match=fragment):
        load_vehicle(overrides={"actuator": {"lateral": {key: value}}})
