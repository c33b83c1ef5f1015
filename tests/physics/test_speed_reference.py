"""The set speed that makes the kernel's PI speed controller follow a plan (physics/speed_reference.py),
closed around an independent point-mass train with the kernel's control law."""

from __future__ import annotations

import numpy as np
import pytest
from physics_oracles import speed_reference_mps

from monorail_env.physics.speed_reference import ProfileFollower
from monorail_env.track.route import load_line

KP, KI = 4.0e4, 2.0e4  # the shipped vehicle's gains (configs/vehicle/chongqing_line3.yaml)
MASS = 41.0e3  # per car [kg]


def _run(follow: bool, s0: float, duration_s: float, dt: float = 0.01, substeps: int = 10):
    """A rigid train, m dv/dt = F per car, under F = kp e + ki int(e) dt (kernel._speed_controller,
    unsaturated) with e = v_set - v, v_set held per control step of dt; semi-implicit Euler."""
    line = load_line()
    plan = line.reference.speed_profile(60.2)
    follower = ProfileFollower(plan, MASS, KP, KI)
    s, v, integ = s0, plan.speed_mps(s0), 0.0
    h = dt / substeps
    out = []
    for _ in range(int(duration_s / dt)):
        v_set = follower(s, dt) if follow else plan.speed_mps(s)
        for _ in range(substeps):
            e = v_set - v
            force = KP * e + KI * integ
            integ += e * h
            v += force / MASS * h
            s += v * h
        out.append((s, v, plan.speed_mps(s)))
    return np.array(out)


def test_the_follower_tracks_the_plan_where_the_plain_set_speed_lags() -> None:
    """From station A's departure through the R100 curve's braking: with the feedforward the speed
    stays within 0.05 m/s of the plan (the Euler step and the set speed held per step); the plan as
    set speed alone is off it by more than 0.4 m/s (most of the 0.56 m/s operating margin) where
    braking follows traction."""
    plain = _run(False, 140.0, 30.0)
    follow = _run(True, 140.0, 30.0)
    assert np.abs(plain[:, 1] - plain[:, 2]).max() > 0.4
    assert np.abs(follow[:, 1] - follow[:, 2]).max() < 0.05


def test_the_follower_refuses_bad_gains() -> None:
    plan = load_line().reference.speed_profile(60.2)
    with pytest.raises(ValueError, match="kp_Nspm = 0"):
        ProfileFollower(plan, MASS, 0.0, KI)
    with pytest.raises(ValueError, match="mass_per_car_kg"):
        ProfileFollower(plan, -1.0, KP, KI)


def test_the_simulator_runs_on_a_given_alignment_and_checks_the_set_speed() -> None:
    """TrainSimulator(alignment=...) poses the train on that beam; set_speed_reference_mps refuses
    negative or non-finite speeds, naming the value."""
    from monorail_env.config import load_scenario
    from monorail_env.physics.simulator import TrainSimulator

    route = load_line().reference
    alignment = route.sample(0.25)
    sim = TrainSimulator(load_scenario(overrides={"n_cars": 1, "speed_kmh": 36.0, "start_position_m": 300.0,
                                                  "irregularity": {"psd": "none"}}), alignment=alignment)
    assert sim.alignment is alignment
    # settled at 10 m/s from 300 m, into the R100 curve's transition (270-302 m) and arc
    assert float(sim.car_position_m[0]) == pytest.approx(300.0 + 10.0 * sim.settle_time_s, abs=0.5)
    assert float(sim.car_speed_mps[0]) == pytest.approx(10.0, abs=0.05)
    sim.set_speed_reference_mps(5.0)
    assert speed_reference_mps(sim) == 5.0
    for bad in (-1.0, float("nan")):
        with pytest.raises(ValueError, match="speed_mps"):
            sim.set_speed_reference_mps(bad)
