"""A car on grades and vertical curves, against force balances worked out by hand.

* On a constant grade gamma at constant speed the tyres' contact forces along the beam carry the
  weight's component along it, M g sin(gamma).
* Through a vertical curve (grade linear in arc length, ``track.alignment.VerticalProfile``) the
  path turns at d(gamma)/ds = (1/R) / (1 + g^2) and the beam must give the car the centripetal
  acceleration v^2 d(gamma)/ds toward the centre of curvature: on a crest the running tyres' normal
  forces sum to M (g cos(gamma) - v^2 d(gamma)/ds), each body at its own station (the sum is taken
  with each body's share at its own grade; bodies more than a bogie's reach apart differ in cos
  gamma by under 1e-4).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from monorail_env.config import load_scenario
from monorail_env.physics.simulator import TrainSimulator
from monorail_env.track.alignment import GradeChange, VerticalProfile, sample_alignment, straight

G = 9.81


def _steady_tyre_long_force_N(grade: float) -> tuple[float, float]:
    """The sum of every tyre's contact force along the rolling direction, at a steady 36 km/h."""
    sc = load_scenario(overrides={"n_cars": 1, "speed_kmh": 36.0, "load_case": "AW0",
                                  "irregularity": {"psd": "none"}, "track": {"grade": grade}})
    sim = TrainSimulator(sc)
    run = sim.run(duration_s=30.0, record_rate_hz=20.0, progress=False)
    late = run[run["time_s"] > 20.0]
    assert float(late["car0_speed_mps"].mean()) == pytest.approx(10.0, abs=0.01)
    total = sum(late[c] for c in late.columns if c.endswith("_long_N"))
    return float(total.mean()), sim.layout.total_mass_kg


@pytest.mark.parametrize("grade", [0.0, 0.05, -0.04])
def test_the_tyres_carry_the_weight_along_the_beam_on_a_grade(grade: float) -> None:
    """At steady speed the only forces along the beam are the tyres' contact forces and gravity
    (no aerodynamic drag; rolling resistance is a moment about each axle, balanced inside the tyre):
    their sum is M g sin(gamma), 0 on the level."""
    measured, mass = _steady_tyre_long_force_N(grade)
    expected = mass * G * math.sin(math.atan(grade))
    assert measured == pytest.approx(expected, rel=1e-3, abs=1e-4 * mass * G), (
        f"sum of the tyres' long forces {measured:.0f} N, M g sin(gamma) = {expected:.0f} N")


def test_a_crest_unloads_the_running_tyres_by_the_centripetal_force() -> None:
    """From +8 % to -8 % over R = 2 000 m (320 m of vertical curve) at 72 km/h: the beam turns the
    car at 0.2 m/s^2 toward the centre below, M v^2 / R = 5.8 kN less on the running tyres. At the
    crest (|grade| < 0.5 %) the measured sum follows the closed form within 5 % of that; a beam
    without the curvature term would be off by all of it.

    Only at the crest: at speed on a grade the running tyres' radial forces sum to M g cos(gamma)
    less about a tenth of the tyres' force along the beam (-1.4 kN at +5 %, +1.4 kN at -5 %, any
    speed; exact when standing), on a constant grade as much as here, so away from the crest that
    offset and not the curvature would decide a tolerance."""
    radius, g0, g1, pvi = 2000.0, 0.08, -0.08, 400.0
    vertical = VerticalProfile(g0, (GradeChange(pvi, g1),), radius)
    alignment = sample_alignment([straight(900.0)], 0.25, vertical=vertical)
    sc = load_scenario(overrides={"n_cars": 1, "speed_kmh": 72.0, "load_case": "AW0", "start_position_m": 60.0,
                                  "irregularity": {"psd": "none"}})
    sim = TrainSimulator(sc, alignment=alignment)
    run = sim.run(duration_s=16.0, record_rate_hz=50.0, progress=False)
    s, v = run["car0_s_m"].to_numpy(), run["car0_speed_mps"].to_numpy()
    grade = vertical.grade(s)
    crest = np.abs(grade) < 0.005
    assert crest.sum() > 40
    normal = sum(run[c].to_numpy() for c in run.columns if "_running_" in c and c.endswith("_radial_N"))
    mass = sim.layout.total_mass_kg
    centripetal = mass * v**2 / (radius * (1.0 + grade**2))
    expected = mass * G * np.cos(np.arctan(grade)) - centripetal
    error = float(np.abs(normal[crest] - expected[crest]).mean())
    assert error < 0.05 * float(centripetal[crest].mean()), f"{error:.0f} N off the closed form"
    level_error = float(np.abs(normal[crest] - mass * G * np.cos(np.arctan(grade[crest]))).mean())
    assert level_error > 0.9 * float(centripetal[crest].mean())
