"""Routes of a line (track/route.py) against closed forms: clothoid curvature and cant linear in arc
length, each curve's permitted speed from an independent hand calculation, the speed profile's
rates, the seeded generator and the shipped reference line."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from monorail_env.config import ConfigError
from monorail_env.config.loader import read_config
from monorail_env.track.route import (
    GRAVITY_MPS2,
    Route,
    load_line,
    permitted_curve_speed_mps,
)

TRAIN_M = 60.2  # four-car train, head front to tail back [m]


@pytest.fixture(scope="module")
def line():
    return load_line()


def _routes(line) -> list[Route]:
    return [line.reference] + [line.generate(seed) for seed in range(20)]


def test_permitted_speed_matches_the_hand_calculation_and_parameters_md() -> None:
    """(v^2/R) cos(theta) - g sin(theta) = a_u solved by hand for R100 at 10 % and at 6 % cross-slope;
    parameters.md §1.3 quotes 36 km/h for R100 at 6 % and 0.4 m/s^2."""
    theta = math.atan(0.10)
    hand = math.sqrt(100.0 * (0.4 + 9.81 * 0.0995037) / 0.9950372)  # sin, cos of atan(0.1) = 0.1/√1.01, 1/√1.01
    assert permitted_curve_speed_mps(100.0, theta, 0.4) == pytest.approx(hand, rel=1e-6)
    assert permitted_curve_speed_mps(100.0, math.atan(0.06), 0.4) * 3.6 == pytest.approx(36.0, abs=0.5)
    # the canted-plane balance holds at the permitted speed
    for radius, cant in ((100.0, 0.0997), (650.0, 0.03), (1500.0, 0.0)):
        v = permitted_curve_speed_mps(radius, cant, 0.4)
        assert v * v / radius * math.cos(cant) - GRAVITY_MPS2 * math.sin(cant) == pytest.approx(0.4, rel=1e-12)


def test_permitted_speed_refuses_bad_input() -> None:
    with pytest.raises(ValueError, match="radius_m = 20"):
        permitted_curve_speed_mps(20.0, 0.05, 0.4)
    with pytest.raises(ValueError, match="cant_rad"):
        permitted_curve_speed_mps(100.0, 0.5, 0.4)


def test_curvature_and_cant_are_continuous_and_linear_in_the_transitions(line) -> None:
    for route in _routes(line):
        starts = route.segment_start_m
        eps = 1e-7
        inner = starts[1:-1]
        for f in (route.curvature_1pm, route.roll_rad):
            np.testing.assert_allclose(f(inner - eps), f(inner + eps), atol=1e-8, err_msg=route.name)
        for c in route.curves:
            sign = 1.0 if c.direction == "left" else -1.0
            u = np.linspace(0.0, c.transition_m, 41)
            # closed form of the entry clothoid: kappa = sign u / (R T), roll = -sign cant u / T
            np.testing.assert_allclose(route.curvature_1pm(c.start_m + u), sign * u / (c.radius_m * c.transition_m),
                                       atol=1e-12)
            np.testing.assert_allclose(route.roll_rad(c.start_m + u), -sign * c.cant_rad * u / c.transition_m,
                                       atol=1e-12)
            exit_start = c.start_m + c.transition_m + c.arc_m
            np.testing.assert_allclose(route.curvature_1pm(exit_start + u),
                                       sign * (1.0 - u / c.transition_m) / c.radius_m, atol=1e-12)
            mid = c.start_m + c.transition_m + c.arc_m / 2
            assert route.curvature_1pm(mid) == pytest.approx(sign / c.radius_m)
        # the sampled alignment the physics reads agrees with the closed form
        a = route.sample(0.25)
        np.testing.assert_allclose(a.curvature_1pm, route.curvature_1pm(a.s_m), atol=1e-12)
        np.testing.assert_allclose(a.roll_rad, route.roll_rad(a.s_m), atol=1e-12)
        assert np.abs(np.diff(a.curvature_1pm)).max() <= 0.25 / (100.0 * 20.0) + 1e-12  # steepest clothoid


def test_speed_profile_never_exceeds_a_curves_permitted_speed(line) -> None:
    for route in _routes(line):
        rules = route.rules
        p = route.speed_profile(TRAIN_M)
        s = np.linspace(0.0, route.length_m, 200_001)
        v = p.speed_mps(s)
        for c in route.curves:
            th = c.cant_rad
            hand = math.sqrt(c.radius_m * (rules.unbalanced_lateral_acceleration_mps2 + 9.81 * math.sin(th))
                             / math.cos(th))
            zone = (s >= c.start_m) & (s <= c.end_m + TRAIN_M)  # until the tail has left the exit transition
            assert v[zone].max() <= hand - rules.speed_margin_mps + 1e-9, (route.name, c)
        assert v.max() <= rules.line_speed_kmh / 3.6 - rules.speed_margin_mps + 1e-9
        for st in route.stations:
            assert p.speed_mps(st.stop_m) == 0.0


def test_speed_profile_rates_and_jerk_hold_and_the_rates_are_reached(line) -> None:
    """dv/dt = d(v^2)/ds / 2 between nodes: within the traction and braking rates, both reached out
    of and into every station; the jerk v d(dv/dt)/ds within the rule's limit."""
    for route in _routes(line):
        rules = route.rules
        p = route.speed_profile(TRAIN_M)
        acc = p.acceleration_mps2()
        assert acc.max() <= rules.traction_acceleration_mps2 + 1e-9
        assert acc.min() >= -rules.service_braking_mps2 - 1e-9
        mid = 0.5 * (p.s_m[1:] + p.s_m[:-1])
        for st in route.stations[1:-1]:
            before = acc[(mid > st.stop_m - 100.0) & (mid < st.stop_m)]
            after = acc[(mid > st.stop_m) & (mid < st.stop_m + 100.0)]
            assert np.isclose(before, -rules.service_braking_mps2, rtol=1e-9).sum() >= 10
            assert np.isclose(after, rules.traction_acceleration_mps2, rtol=1e-9).sum() >= 10
            # on the braking ramp v^2 falls by 2 b per metre (by hand: v dv/dt = -b)
            v2 = p.speed_mps(np.array([st.stop_m - 90.0, st.stop_m - 80.0])) ** 2
            assert v2[0] - v2[1] == pytest.approx(2 * rules.service_braking_mps2 * 10.0, rel=1e-6)
        jerk = np.diff(acc) / np.diff(mid) * p.v_mps[1:-1]
        assert np.abs(jerk).max() <= rules.max_jerk_mps3 + 1e-9, route.name


def test_the_seed_reproduces_the_route(line) -> None:
    a, b, c = line.generate(11), line.generate(11), line.generate(12)
    assert a.segments == b.segments and a.curves == b.curves and a.stations == b.stations
    assert a.segments != c.segments
    gen = line.generator
    for route in (a, c):
        assert gen.n_stations[0] <= len(route.stations) <= gen.n_stations[1]
        for curve in route.curves:
            assert gen.radius_m[0] - 0.05 <= curve.radius_m <= gen.radius_m[1] + 0.05
            assert 0.0 < curve.cant_rad <= route.rules.max_cant_rad


def test_the_reference_line_loads(line) -> None:
    ref = line.reference
    assert ref.name == "chongqing_line3_reference"
    assert [st.name for st in ref.stations] == ["A", "B", "C", "D"]
    spacing = np.diff([st.stop_m for st in ref.stations])
    assert np.all((spacing > 900.0) & (spacing < 1600.0))
    assert min(c.radius_m for c in ref.curves) == 100.0  # the main-line minimum
    assert max(c.radius_m for c in ref.curves) <= 1500.0
    assert ref.sample(0.25).length_m == pytest.approx(ref.length_m)
    assert ref.rules.line_speed_kmh == 80.0


def test_bad_line_files_are_refused(tmp_path) -> None:
    with pytest.raises(ConfigError, match="no such line file"):
        load_line("no_such_line")
    text = read_config("line", "chongqing_line3", "line")
    bad = dict(text)
    bad["rules"] = {**text["rules"], "service_braking_mps2": -1.0}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(bad))
    with pytest.raises(ConfigError, match="service_braking_mps2 = -1.0"):
        load_line(path)
    bad = dict(text)
    bad["reference"] = {"name": "x", "elements": [{"station": "A"}, {"curve": {"radius_m": 100.0}}]}
    path.write_text(yaml.safe_dump(bad))
    with pytest.raises(ConfigError, match=r"elements\[1\]"):
        load_line(path)


# ------------------------------------------------------------------------------------ gradients
def _level_at_stations(route) -> None:
    from monorail_env.track.route import station_straights_m

    for start, end in station_straights_m(route):
        s = np.linspace(start, end, 61)
        np.testing.assert_array_equal(route.grade(s), 0.0)


def test_the_graded_reference_keeps_the_plan_and_stands_its_stations_on_the_level(line) -> None:
    ref, graded = line.reference, line.graded_reference
    assert graded.segments == ref.segments and graded.curves == ref.curves and graded.stations == ref.stations
    assert ref.vertical is None and graded.name == "chongqing_line3_reference-graded"
    _level_at_stations(graded)
    s = np.linspace(0.0, ref.length_m, 8001)
    assert float(np.abs(graded.grade(s)).max()) == pytest.approx(0.06)  # the 6 % maximum, reached
    # the plan's xy is the level route's shortened by cos(gamma); the heights are the grades' integral
    a, b = ref.sample(0.25), graded.sample(0.25)
    np.testing.assert_array_equal(a.heading_rad, b.heading_rad)
    steps = np.diff(b.position_m, axis=0)
    dz = steps[:, 2]
    mid = 0.5 * (b.s_m[1:] + b.s_m[:-1])
    np.testing.assert_allclose(dz / 0.25, np.sin(np.arctan(graded.grade(mid))), atol=2e-6)
    assert ref.speed_profile(TRAIN_M).v_mps.tolist() == graded.speed_profile(TRAIN_M).v_mps.tolist()


def test_generated_grades_come_from_the_seed_apart_from_the_plan(line) -> None:
    from monorail_env.track.alignment import MAX_GRADE

    spec = line.gradients
    for seed in (0, 11, 12, 99):
        level, graded, again = line.generate(seed), line.generate(seed, gradients=True), \
            line.generate(seed, gradients=True)
        assert graded.segments == level.segments and graded.stations == level.stations
        assert graded.vertical.changes == again.vertical.changes
        assert graded.vertical.vertical_curve_radius_m == spec.vertical_curve_radius_m
        _level_at_stations(graded)
        g = graded.grade(np.linspace(0.0, graded.length_m, 4001))
        assert float(np.abs(g).max()) <= min(MAX_GRADE, max(abs(x) for x in spec.grade)) + 1e-12
        assert float(np.abs(g).max()) > 0.0
        runs = len(graded.stations) - 1
        sections = len(graded.vertical.changes) - runs  # each run: its grades plus the return to level
        assert spec.sections_per_run[0] * runs <= sections <= spec.sections_per_run[1] * runs
    assert line.generate(11, gradients=True).vertical.changes != line.generate(12, gradients=True).vertical.changes


def test_bad_gradient_sections_are_refused_by_name(tmp_path) -> None:
    text = read_config("line", "chongqing_line3", "line")
    path = tmp_path / "bad.yaml"
    cases = [
        ({**text["gradients"], "vertical_curve_radius_m": 10.0}, "vertical_curve_radius_m"),
        ({**text["gradients"], "reference": [{"at_m": 300.0, "grade": 0.3}]}, r"reference\[0\]\.grade"),
        ({**text["gradients"], "reference": [{"at_m": 9000.0, "grade": 0.01}]}, r"reference\[0\]\.at_m = 9000"),
        ({**text["gradients"], "reference": [{"at_m": 4230.0, "grade": 0.01}]}, r"ends at 4245"),
        ({**text["gradients"], "reference": [{"at_m": 1400.0, "grade": 0.01}]}, "station B's straight"),
        ({**text["gradients"], "generator": {"grade": [-0.05, 0.0, 0.05], "sections_per_run": [1, 2]}},
         r"generator\.grade = \[-0\.05, 0\.0, 0\.05\]"),
        ({**text["gradients"], "generator": {"grade": [0.05, -0.05], "sections_per_run": [1, 2]}}, "grade"),
        ({**text["gradients"], "generator": {"grade": [-0.05, 0.05], "sections_per_run": [0, 2]}},
         "sections_per_run"),
        ({**text["gradients"], "extra": 1}, "exactly"),
    ]
    for section, match in cases:
        path.write_text(yaml.safe_dump({**text, "gradients": section}))
        with pytest.raises(ConfigError, match=match):
            load_line(path)
    no_grades = {k: v for k, v in text.items() if k != "gradients"}
    path.write_text(yaml.safe_dump(no_grades))
    plain = load_line(path)
    assert plain.gradients is None
    with pytest.raises(ValueError, match="no gradients section"):
        plain.generate(3, gradients=True)
