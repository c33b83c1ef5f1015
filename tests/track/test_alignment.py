"""Alignment geometry against closed forms (circle, Fresnel integrals, grade) and frame identities."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from scipy.special import fresnel

from monorail_env.track import (
    MIN_RADIUS_M,
    Segment,
    arc,
    clothoid,
    curve_route,
    sample_alignment,
    straight,
)

POS_TOL_M = 1e-6  # required accuracy of the integrated centreline over 1 km [m]
UNIT_TOL = 1e-12


def clothoid_from_zero(length_m: float, radius_m: float) -> complex:
    """End point x + iy of a clothoid with κ: 0 -> 1/R over L, from the origin heading +x (Fresnel)."""
    scale = math.sqrt(radius_m * length_m * math.pi)  # A·sqrt(π), A² = R L
    s_f, c_f = fresnel(length_m / scale)
    return complex(scale * c_f, scale * s_f)


def test_straight_is_a_line() -> None:
    a = sample_alignment([straight(100.0)], ds_m=0.5)
    assert a.s_m.shape == (201,)
    np.testing.assert_allclose(a.position_m, np.column_stack([a.s_m, 0 * a.s_m, 0 * a.s_m]), atol=1e-12)
    np.testing.assert_allclose(a.tangent, np.tile([1.0, 0.0, 0.0], (201, 1)), atol=UNIT_TOL)
    np.testing.assert_allclose(a.lateral, np.tile([0.0, 1.0, 0.0], (201, 1)), atol=UNIT_TOL)
    np.testing.assert_allclose(a.normal, np.tile([0.0, 0.0, 1.0], (201, 1)), atol=UNIT_TOL)
    assert np.all(a.curvature_1pm == 0.0) and np.all(a.roll_rad == 0.0)


@pytest.mark.parametrize("direction, sign", [("left", 1.0), ("right", -1.0)])
def test_arc_end_point_and_heading(direction: str, sign: float) -> None:
    radius, theta = 120.0, 1.25  # length 150 m: a whole number of 0.25 m steps
    a = sample_alignment([arc(radius * theta, radius, direction)], ds_m=0.25)
    end = [radius * math.sin(theta), sign * radius * (1.0 - math.cos(theta)), 0.0]
    np.testing.assert_allclose(a.position_m[-1], end, atol=POS_TOL_M)
    assert a.heading_rad[-1] == pytest.approx(sign * theta, abs=1e-12)
    # Every sample lies on the circle about (0, ±R).
    radius_err = np.hypot(a.position_m[:, 0], a.position_m[:, 1] - sign * radius) - radius
    assert np.max(np.abs(radius_err)) < POS_TOL_M
    np.testing.assert_allclose(a.curvature_1pm, sign / radius)


def test_clothoid_end_matches_fresnel() -> None:
    length, radius = 60.0, 100.0
    a = sample_alignment([clothoid(length, None, radius)], ds_m=0.25)
    expected = clothoid_from_zero(length, radius)
    assert abs(complex(*a.position_m[-1, :2]) - expected) < POS_TOL_M
    assert a.heading_rad[-1] == pytest.approx(length / (2.0 * radius), abs=1e-12)
    np.testing.assert_allclose(a.curvature_1pm, a.s_m / (radius * length), atol=1e-15)


def test_one_km_curve_route_end_point_closed_form() -> None:
    """Straight + clothoid + arc + clothoid + straight, 1 km, against circle and Fresnel pieces."""
    lead_in, lt, radius, arc_len, lead_out = 300.0, 60.0, 150.0, 280.0, 300.0
    a = sample_alignment(curve_route(lead_in, lt, radius, arc_len, lead_out, 0.05), ds_m=0.25)
    assert a.length_m == pytest.approx(1000.0)
    p = complex(lead_in, 0.0)
    p += clothoid_from_zero(lt, radius)  # entry transition, heading 0 -> ψ1
    psi1 = lt / (2.0 * radius)
    psi2 = psi1 + arc_len / radius
    p += radius * (np.exp(1j * psi2) - np.exp(1j * psi1)) / 1j  # ∫ e^{iψ} ds over the arc
    psi3 = psi2 + lt / (2.0 * radius)
    # Exit transition: ψ(u) = ψ3 - v²/(2RL), v = L - u, so the chord is e^{iψ3}·conj(entry chord).
    p += np.exp(1j * psi3) * np.conj(clothoid_from_zero(lt, radius))
    p += lead_out * np.exp(1j * psi3)
    assert abs(complex(*a.position_m[-1, :2]) - p) < POS_TOL_M
    assert a.heading_rad[-1] == pytest.approx(psi3, abs=1e-12)


def _canted_graded_route() -> list[Segment]:
    g = 0.04  # one grade throughout, so the tangent is smooth and finite differences apply
    return [
        Segment("straight", 30.0, grade=g),
        Segment("clothoid", 40.0, 0.0, 1 / 100.0, 0.0, 0.1, g),
        Segment("arc", 50.0, 1 / 100.0, 1 / 100.0, 0.1, 0.1, g),
        Segment("clothoid", 40.0, 1 / 100.0, -1 / 80.0, 0.1, 0.0, g),
        Segment("clothoid", 20.0, -1 / 80.0, -1 / 80.0, 0.0, 0.08, g),
    ]


def test_frames_are_orthonormal_and_right_handed() -> None:
    a = sample_alignment(_canted_graded_route(), ds_m=0.2)
    t, lat, nor = a.tangent, a.lateral, a.normal
    for v in (t, lat, nor):
        np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0, atol=UNIT_TOL)
    for u, v in ((t, lat), (t, nor), (lat, nor)):
        assert np.max(np.abs(np.sum(u * v, axis=1))) < UNIT_TOL
    np.testing.assert_allclose(np.cross(t, lat), nor, atol=UNIT_TOL)
    assert np.any(np.abs(a.roll_rad) > 0.05)  # the test really covers rolled frames


def test_tangent_is_derivative_of_position() -> None:
    a = sample_alignment(_canted_graded_route(), ds_m=0.2)
    fd = np.gradient(a.position_m, a.ds_m, axis=0, edge_order=2)
    # Central difference error ≈ ds²·κ²/6 ≈ 1e-6; a wrong tangent would be off by >= 1e-3.
    assert np.max(np.abs(fd - a.tangent)) < 1e-5


@pytest.mark.parametrize("direction, sign", [("left", 1.0), ("right", -1.0)])
def test_cant_banks_into_the_curve(direction: str, sign: float) -> None:
    radius, cant = 100.0, 0.1
    a = sample_alignment([arc(60.0, radius, direction, cant_rad=cant)], ds_m=0.25)
    centre = np.array([0.0, sign * radius, 0.0])
    to_centre = centre - a.position_m
    assert np.all(np.sum(a.normal * to_centre, axis=1) > 0.0)
    np.testing.assert_allclose(a.roll_rad, -sign * cant)
    horizontal_in = to_centre / np.linalg.norm(to_centre, axis=1, keepdims=True)
    np.testing.assert_allclose(np.sum(a.normal * horizontal_in, axis=1), math.sin(cant), atol=1e-12)
    np.testing.assert_allclose(a.normal[:, 2], math.cos(cant), atol=1e-12)
    # The outer rail side is lifted: for a left curve the lateral (left) vector points down.
    np.testing.assert_allclose(a.lateral[:, 2], -sign * math.sin(cant), atol=1e-12)


def test_cant_ramps_linearly_in_transitions() -> None:
    cant = 0.06
    a = sample_alignment(curve_route(10.0, 40.0, 100.0, 20.0, 10.0, cant, "right"), ds_m=0.25)
    expected = np.interp(a.s_m, [0.0, 10.0, 50.0, 70.0, 110.0, 120.0], [0, 0, cant, cant, 0, 0])
    np.testing.assert_allclose(a.roll_rad, expected, atol=1e-12)  # right curve: roll = +cant


def test_total_length_and_grid() -> None:
    segs = curve_route(12.3, 40.1, 100.0, 33.3, 7.7, 0.0)
    a = sample_alignment(segs, ds_m=0.25)
    total = 12.3 + 2 * 40.1 + 33.3 + 7.7
    assert a.length_m == pytest.approx(total, abs=1e-12)
    np.testing.assert_allclose(np.diff(a.s_m), 0.25, atol=1e-12)
    assert total <= a.s_m[-1] < total + 0.25
    np.testing.assert_allclose(a.segment_start_m, np.cumsum([0.0, 12.3, 40.1, 33.3, 40.1, 7.7]))


@pytest.mark.parametrize("g", [0.06, -0.1])
def test_grade_profile(g: float) -> None:
    a = sample_alignment([straight(200.0, grade=g)], ds_m=0.5)
    gamma = math.atan(g)
    np.testing.assert_allclose(a.position_m[:, 2], a.s_m * math.sin(gamma), atol=1e-12)
    np.testing.assert_allclose(a.position_m[:, 0], a.s_m * math.cos(gamma), atol=1e-12)
    np.testing.assert_allclose(a.grade, g)


def test_frames_layout() -> None:
    a = sample_alignment(_canted_graded_route(), ds_m=0.5)
    f = a.frames()
    assert f.shape == (a.s_m.size, 12) and f.dtype == np.float64 and f.flags.c_contiguous
    np.testing.assert_array_equal(f[:, 0:3], a.position_m)
    np.testing.assert_array_equal(f[:, 3:6], a.tangent)
    np.testing.assert_array_equal(f[:, 6:9], a.lateral)
    np.testing.assert_array_equal(f[:, 9:12], a.normal)


@pytest.mark.parametrize(
    "make, name",
    [
        (lambda: sample_alignment([]), "segments"),
        (lambda: straight(0.0), "length_m"),
        (lambda: straight(-5.0), "length_m"),
        (lambda: arc(10.0, MIN_RADIUS_M - 1.0), "radius_m"),
        (lambda: Segment("arc", 10.0, 1 / 40.0, 1 / 40.0), "curvature_start_1pm"),
        (lambda: clothoid(10.0, None, 30.0), "radius_end_m"),
        (lambda: arc(10.0, 100.0, cant_rad=0.16), "cant_start_rad"),
        (lambda: Segment("clothoid", 10.0, 0.0, 0.01, 0.0, -0.01), "cant_end_rad"),
        (lambda: straight(10.0, grade=0.11), "grade"),
        (lambda: Segment("spiral", 10.0), "kind"),
        (lambda: arc(10.0, 100.0, direction="up"), "direction"),  # type: ignore[arg-type]
        (lambda: sample_alignment([straight(10.0)], ds_m=0.0), "ds_m"),
        (lambda: sample_alignment([straight(10.0)], ds_m=1.5), "ds_m"),
        (lambda: curve_route(-1.0, 40.0, 100.0, 50.0, 10.0, 0.0), "lead_in_m"),
        (lambda: sample_alignment([straight(10.0), arc(10.0, 100.0)]), r"segments\[1\].curvature_start_1pm"),
        (
            lambda: sample_alignment([clothoid(10.0, None, 100.0), arc(10.0, 100.0, cant_rad=0.05)]),
            r"segments\[1\].cant_start_rad",
        ),
    ],
)
def test_validation_names_the_parameter(make: Callable[[], object], name: str) -> None:
    with pytest.raises(ValueError, match=rf"{name} = .+: must be "):
        make()


def test_roll_sign_on_reverse_curve_and_canted_straight() -> None:
    """S-curve: the bank follows each curve; cant on a straight takes the next curve's side."""
    segs = [
        Segment("straight", 20.0, 0.0, 0.0, 0.0, 0.02),  # cant run-up on the straight, before a left curve
        Segment("clothoid", 40.0, 0.0, 1 / 100.0, 0.02, 0.1),
        Segment("clothoid", 40.0, 1 / 100.0, -1 / 80.0, 0.1, 0.0),  # reverse transition
        Segment("arc", 20.0, -1 / 80.0, -1 / 80.0, 0.0, 0.0),
    ]
    a = sample_alignment(segs, ds_m=0.25)
    expected = np.interp(a.s_m, [0.0, 20.0, 60.0, 100.0, 120.0], [0.0, -0.02, -0.1, 0.0, 0.0])
    np.testing.assert_allclose(a.roll_rad, expected, atol=1e-12)


# ------------------------------------------------------------------------------ vertical profiles
def _elevation_closed_form(s: np.ndarray, start_grade: float, changes: list[tuple[float, float]],
                           radius: float) -> np.ndarray:
    """z(s) = integral of sin(atan g) ds with g piecewise linear: g / sqrt(1 + g^2) u on a constant
    piece, (sqrt(1 + g1^2) - sqrt(1 + g0^2)) / k on a piece where g = g0 + k u (written here from
    the profile's definition, not from the code)."""
    knots = [(0.0, start_grade)]
    g_prev = start_grade
    for at, g in changes:
        half = 0.5 * radius * abs(g - g_prev)
        knots += [(at - half, g_prev), (at + half, g)]
        g_prev = g
    knots.append((math.inf, g_prev))

    def z_of(x: float) -> float:
        z = 0.0
        for (a, ga), (b, gb) in zip(knots, knots[1:], strict=False):
            end = min(x, b)
            if end <= a:
                break
            u = end - a
            if ga == gb or b == math.inf:
                z += ga / math.sqrt(1 + ga * ga) * u
            else:
                k = (gb - ga) / (b - a)
                g_end = ga + k * u
                z += (math.sqrt(1 + g_end**2) - math.sqrt(1 + ga**2)) / k
        return z

    return np.array([z_of(float(x)) for x in s])


def test_a_vertical_profile_integrates_to_the_closed_form_elevation() -> None:
    """Over a plan curve and its transitions, the heights follow z(s) within 1e-6 m over 1.2 km and
    the horizontal distance sqrt(1 - sin^2) of each step; the frames stay orthonormal, the tangent
    is dp/ds (central differences) and its elevation is atan of the profile's grade."""
    from monorail_env.track import GradeChange, VerticalProfile

    changes = [(200.0, 0.05), (700.0, -0.03), (1000.0, 0.0)]
    vp = VerticalProfile(0.0, tuple(GradeChange(a, g) for a, g in changes), 2500.0)
    segs = curve_route(150.0, 60.0, 300.0, 250.0, 0.0, 0.05) + [straight(1200.0 - 520.0)]
    a = sample_alignment(segs, ds_m=0.25, vertical=vp)
    z = _elevation_closed_form(a.s_m, 0.0, changes, 2500.0)
    assert np.abs(a.position_m[:, 2] - z).max() < POS_TOL_M
    np.testing.assert_allclose(a.grade, vp.grade(a.s_m), rtol=0, atol=1e-15)
    np.testing.assert_allclose(np.arctan2(a.tangent[:, 2], np.hypot(a.tangent[:, 0], a.tangent[:, 1])),
                               np.arctan(a.grade), atol=1e-12)
    for frame in (a.tangent, a.lateral, a.normal):
        np.testing.assert_allclose(np.linalg.norm(frame, axis=1), 1.0, atol=UNIT_TOL)
    np.testing.assert_allclose(np.einsum("ij,ij->i", a.tangent, a.normal), 0.0, atol=UNIT_TOL)
    fd = (a.position_m[2:] - a.position_m[:-2]) / (2 * a.ds_m)
    # central differences across a knot (where dg/ds jumps by 1/R) are off by ds / (4 R) = 2.5e-5
    np.testing.assert_allclose(fd, a.tangent[1:-1], atol=5e-5)
    # the vertical curvature, from the tangent's elevation: (1/R) / (1 + g^2) inside a vertical curve
    gamma = np.arctan(a.grade)
    inside = (a.s_m > 200.0 - 0.5 * 2500 * 0.05 + 1) & (a.s_m < 200.0 + 0.5 * 2500 * 0.05 - 1)
    rate = np.gradient(gamma, a.ds_m)[inside]
    np.testing.assert_allclose(rate, (1 / 2500.0) / (1 + a.grade[inside] ** 2), rtol=1e-6)


def test_a_level_profile_samples_as_the_segments_level_alignment() -> None:
    """The profile's path (the elevation angle integrated at the quadrature nodes) on zero grades
    gives the segments' path (one constant grade per interval) to rounding."""
    from monorail_env.track import VerticalProfile

    segs = curve_route(40.0, 30.0, 150.0, 60.0, 40.0, 0.06)
    flat = sample_alignment(segs, ds_m=0.25)
    levelled = sample_alignment(segs, ds_m=0.25, vertical=VerticalProfile(0.0, (), 3000.0))
    np.testing.assert_allclose(levelled.frames(), flat.frames(), atol=1e-9)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"start_grade": 0.2}, "start_grade"),
    ({"vertical_curve_radius_m": 100.0}, "vertical_curve_radius_m"),
    ({"changes": ((100.0, 0.05), (120.0, 0.0))}, r"changes\[1\]\.at_m"),
    ({"changes": ((10.0, 0.05),)}, r"changes\[0\]\.at_m"),
    ({"changes": ((300.0, 0.5),)}, r"changes\[0\]\.grade"),
])
def test_a_bad_vertical_profile_is_refused_by_name(kwargs, match) -> None:
    from monorail_env.track import GradeChange, VerticalProfile

    args = {"start_grade": 0.0, "changes": (), "vertical_curve_radius_m": 3000.0, **kwargs}
    args["changes"] = tuple(GradeChange(a, g) for a, g in args["changes"])
    with pytest.raises(ValueError, match=match):
        VerticalProfile(**args)


def test_a_vertical_profile_and_a_segment_grade_are_not_mixed() -> None:
    from monorail_env.track import VerticalProfile

    with pytest.raises(ValueError, match=r"segments\[0\]\.grade"):
        sample_alignment([straight(100.0, grade=0.01)], vertical=VerticalProfile(0.0, (), 3000.0))
