"""Beam centreline geometry (plan curves, cant and grade) sampled as frames for the physics kernel.

The grade comes either from the segments (one constant grade each: a kink where it changes) or
from a ``VerticalProfile`` laid over them, the way a line is designed: a vertical alignment of
grades joined by vertical curves, independent of the plan's straights and curves.

World axes: x forward (initial direction), y left, z up. The arc length s [m] runs along the 3-D
centreline of the beam's top (running) surface. Curvature is the heading rate dψ/ds [1/m] per metre
of that centreline, positive for a curve to the left. The roll angle φ [rad] turns the lateral
and normal vectors about the tangent (right-hand rule), so φ > 0 lifts the LEFT side of the beam.
Cant is given as a magnitude and is signed here so that the beam always banks into the curve.

Checks at the boundary only: ``Segment`` checks its values when built, the public functions their
arguments; ``track.beam.build_alignment`` builds a validated ``TrackConfig``'s route through the
private cores (``_curve_route``, ``_sample_alignment``, ``Segment(..., check=False)``), which trust them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import InitVar, dataclass
from typing import Any, Literal

import numpy as np

from ..config.validation import invalid, number

#: Smallest beam radius allowed [m]. Source: parameters.md §1.2, Chongqing Line 3: depot minimum
#: about 50 m, main-line minimum 100 m. The beam geometry allows no less.
MIN_RADIUS_M = 50.0
#: Largest allowed |curvature| [1/m], from MIN_RADIUS_M.
MAX_CURVATURE_1PM = 1.0 / MIN_RADIUS_M
#: Largest allowed cant [rad] (about 8.6°). [E] project limit; it is also the range of the
#: TrackConfig.cant_rad field. No published straddle-monorail maximum was found.
MAX_CANT_RAD = 0.15
#: Largest allowed |grade| (rise per run). [E] project limit, well above the 6 % design maximum of
#: the Hitachi Large type (parameters.md §1.1).
MAX_GRADE = 0.1
#: Smallest allowed vertical curve radius [m]. [E] project limit: at the 80 km/h design speed it
#: gives 1.0 m/s^2 of vertical acceleration, several times any metro comfort limit (0.1-0.3 m/s^2).
MIN_VERTICAL_CURVE_RADIUS_M = 500.0
#: Largest allowed sample spacing [m]. [E] project limit: the 1.5 m running wheelbase needs several
#: samples; it matches TrackConfig.sample_spacing_m.
MAX_DS_M = 1.0
#: Tolerance for continuity of curvature [1/m] and roll [rad] between segments.
CONTINUITY_TOL = 1e-9
#: Gauss-Legendre nodes per integration interval. With intervals <= 1 m and |κ| <= 0.02 1/m the
#: rule's error is far below 1e-12 m per interval (it is exact for polynomials of degree 9).
_GAUSS_NODES = 5

SegmentKind = Literal["straight", "clothoid", "arc"]
Direction = Literal["left", "right"]
_KINDS = ("straight", "clothoid", "arc")


@dataclass(frozen=True)
class Segment:
    """One alignment element; curvature and cant vary linearly in s within it, grade is constant."""

    kind: SegmentKind
    length_m: float
    curvature_start_1pm: float = 0.0
    curvature_end_1pm: float = 0.0
    cant_start_rad: float = 0.0
    cant_end_rad: float = 0.0
    grade: float = 0.0
    #: False: the values are already checked (a validated TrackConfig's route); not a field.
    check: InitVar[bool] = True

    def __post_init__(self, check: bool) -> None:
        if not check:
            return
        if self.kind not in _KINDS:
            raise invalid("kind", self.kind, f"one of {_KINDS}")
        number("length_m", self.length_m, lo=0.0, lo_open=True)
        for name in ("curvature_start_1pm", "curvature_end_1pm"):
            k = number(name, getattr(self, name))
            if abs(k) > MAX_CURVATURE_1PM:
                raise invalid(
                    name, k, f"within ±{MAX_CURVATURE_1PM} 1/m (radius >= MIN_RADIUS_M = {MIN_RADIUS_M} m)"
                )
        for name in ("cant_start_rad", "cant_end_rad"):
            number(name, getattr(self, name), 0.0, MAX_CANT_RAD, unit="rad (a magnitude; the sign is automatic)")
        g = number("grade", self.grade)
        if abs(g) > MAX_GRADE:
            raise invalid("grade", g, f"within ±{MAX_GRADE}")
        if self.kind == "straight" and (self.curvature_start_1pm != 0.0 or self.curvature_end_1pm != 0.0):
            raise invalid(
                "curvature_start_1pm/curvature_end_1pm",
                (self.curvature_start_1pm, self.curvature_end_1pm),
                "0 for a straight",
            )
        if self.kind == "arc" and self.curvature_start_1pm != self.curvature_end_1pm:
            raise invalid(
                "curvature_end_1pm",
                self.curvature_end_1pm,
                f"equal to curvature_start_1pm ({self.curvature_start_1pm}) for an arc",
            )

    @property
    def reference_curvature_1pm(self) -> float:
        """The curvature whose sign sets the side the cant banks to.

        That is the curvature at the end with the larger cant (so a reverse-curvature clothoid
        that runs its cant out keeps the bank of the curve it leaves), else the largest-magnitude one.
        """
        k0, k1 = self.curvature_start_1pm, self.curvature_end_1pm
        if self.cant_start_rad > self.cant_end_rad and k0 != 0.0:
            return k0
        if self.cant_end_rad > self.cant_start_rad and k1 != 0.0:
            return k1
        return k1 if abs(k1) >= abs(k0) else k0


@dataclass(frozen=True)
class GradeChange:
    """A point of vertical intersection: the grade becomes ``grade`` (rise per run) around ``at_m``."""

    at_m: float
    grade: float


@dataclass(frozen=True, eq=False)
class VerticalProfile:
    """The beam's grade (rise per run) along its arc length s: ``start_grade``, then at each change
    the new grade, reached through a vertical curve of ``vertical_curve_radius_m`` centred on the
    change's point: over R |Δg| the grade is linear in s (the parabola of railway practice, whose
    curvature is 1/R within a factor 1 + g², below 0.4 % at 6 %). Curves may not overlap."""

    start_grade: float
    changes: tuple[GradeChange, ...]
    vertical_curve_radius_m: float

    def __post_init__(self) -> None:
        radius = number("vertical_curve_radius_m", self.vertical_curve_radius_m, MIN_VERTICAL_CURVE_RADIUS_M,
                        unit="m")
        grades = [number("start_grade", self.start_grade, -MAX_GRADE, MAX_GRADE)]
        knots_s: list[float] = []
        knots_g: list[float] = []
        previous_end = -math.inf
        for i, change in enumerate(self.changes):
            if not isinstance(change, GradeChange):
                raise invalid(f"changes[{i}]", change, "a GradeChange")
            at = number(f"changes[{i}].at_m", change.at_m, 0.0, unit="m")
            g = number(f"changes[{i}].grade", change.grade, -MAX_GRADE, MAX_GRADE)
            half = 0.5 * radius * abs(g - grades[-1])
            if at - half < max(previous_end, 0.0):
                raise invalid(f"changes[{i}].at_m", at,
                              f"at least {max(previous_end, 0.0) + half:g} m: its vertical curve (R {radius:g} m, "
                              f"{2 * half:g} m long) may not start before s = 0 or overlap the previous one")
            knots_s += [at - half, at + half]
            knots_g += [grades[-1], g]
            grades.append(g)
            previous_end = at + half
        s_arr, g_arr = np.array(knots_s or [0.0]), np.array(knots_g or [grades[0]])
        for arr in (s_arr, g_arr):
            arr.setflags(write=False)
        object.__setattr__(self, "_knots_s", s_arr)
        object.__setattr__(self, "_knots_g", g_arr)

    @property
    def knots_m(self) -> np.ndarray:
        """Where each vertical curve starts and ends [m] (the grade is linear between knots)."""
        return self._knots_s  # type: ignore[attr-defined]

    @property
    def end_grade(self) -> float:
        """The grade after the last change."""
        return float(self.changes[-1].grade) if self.changes else float(self.start_grade)

    def grade(self, s_m: Any) -> Any:
        """The grade at arc length s (a float for a float; the end grades beyond the knots)."""
        out = np.interp(s_m, self._knots_s, self._knots_g)  # type: ignore[attr-defined]
        return float(out) if np.ndim(out) == 0 else out


def _direction_sign(direction: str) -> float:
    if direction == "left":
        return 1.0
    if direction == "right":
        return -1.0
    raise invalid("direction", direction, "'left' or 'right'")


def _curvature_from_radius(name: str, radius_m: float | None, sign: float) -> float:
    if radius_m is None or radius_m == math.inf:
        return 0.0
    radius = number(name, radius_m)
    if radius < MIN_RADIUS_M:
        raise invalid(name, radius_m, f">= MIN_RADIUS_M = {MIN_RADIUS_M} m (or None for a straight end)")
    return sign / radius


def straight(length_m: float, grade: float = 0.0) -> Segment:
    """A straight, uncanted segment."""
    return Segment("straight", length_m, grade=grade)


def arc(
    length_m: float,
    radius_m: float,
    direction: Direction = "left",
    cant_rad: float = 0.0,
    grade: float = 0.0,
) -> Segment:
    """A circular arc of constant curvature ±1/radius_m and constant cant."""
    k = _curvature_from_radius("radius_m", radius_m, _direction_sign(direction))
    if radius_m is None or k == 0.0:
        raise invalid("radius_m", radius_m, f"a finite radius >= {MIN_RADIUS_M} m")
    return Segment("arc", length_m, k, k, cant_rad, cant_rad, grade)


def clothoid(
    length_m: float,
    radius_start_m: float | None,
    radius_end_m: float | None,
    direction: Direction = "left",
    cant_start_rad: float = 0.0,
    cant_end_rad: float = 0.0,
    grade: float = 0.0,
) -> Segment:
    """A transition whose curvature runs linearly from 1/radius_start_m to 1/radius_end_m (None = ∞)."""
    sign = _direction_sign(direction)
    k0 = _curvature_from_radius("radius_start_m", radius_start_m, sign)
    k1 = _curvature_from_radius("radius_end_m", radius_end_m, sign)
    return Segment("clothoid", length_m, k0, k1, cant_start_rad, cant_end_rad, grade)


def curve_route(
    lead_in_m: float,
    transition_m: float,
    radius_m: float,
    arc_m: float,
    lead_out_m: float,
    cant_rad: float,
    direction: Direction = "left",
) -> list[Segment]:
    """Straight, clothoid, arc, clothoid, straight: the usual test curve (zero-length parts omitted)."""
    for name, value in (("lead_in_m", lead_in_m), ("arc_m", arc_m), ("lead_out_m", lead_out_m)):
        number(name, value, lo=0.0, unit="(0 leaves the part out)")
    number("transition_m", transition_m, lo=0.0, lo_open=True, unit="(curvature must be continuous)")
    segments: list[Segment] = []
    if lead_in_m > 0.0:
        segments.append(straight(lead_in_m))
    segments.append(clothoid(transition_m, None, radius_m, direction, 0.0, cant_rad))
    if arc_m > 0.0:
        segments.append(arc(arc_m, radius_m, direction, cant_rad))
    segments.append(clothoid(transition_m, radius_m, None, direction, cant_rad, 0.0))
    if lead_out_m > 0.0:
        segments.append(straight(lead_out_m))
    return segments


def _curve_route(lead_in_m: float, transition_m: float, radius_m: float, arc_m: float, lead_out_m: float,
                 cant_rad: float, sign: float) -> list[Segment]:
    """``curve_route`` on checked values (``sign``: +1 left, -1 right): the same segments, unchecked."""
    k = sign / radius_m
    segments: list[Segment] = []
    if lead_in_m > 0.0:
        segments.append(Segment("straight", lead_in_m, check=False))
    segments.append(Segment("clothoid", transition_m, 0.0, k, 0.0, cant_rad, check=False))
    if arc_m > 0.0:
        segments.append(Segment("arc", arc_m, k, k, cant_rad, cant_rad, check=False))
    segments.append(Segment("clothoid", transition_m, k, 0.0, cant_rad, 0.0, check=False))
    if lead_out_m > 0.0:
        segments.append(Segment("straight", lead_out_m, check=False))
    return segments


@dataclass(frozen=True, eq=False)
class SampledAlignment:
    """The centreline and its right-handed frame (tangent, lateral, normal) on a uniform s grid.

    The grid s = 0, ds, 2ds, ... covers the whole route: its last sample lies in
    [length_m, length_m + ds), the last segment being continued with its end values.
    """

    s_m: np.ndarray
    position_m: np.ndarray
    tangent: np.ndarray
    lateral: np.ndarray
    normal: np.ndarray
    curvature_1pm: np.ndarray
    roll_rad: np.ndarray
    grade: np.ndarray
    heading_rad: np.ndarray
    ds_m: float
    #: Arc length at the start of each segment plus the route end, shape (n_segments + 1,).
    segment_start_m: np.ndarray

    @property
    def length_m(self) -> float:
        """Route length [m]: the sum of the segment lengths."""
        return float(self.segment_start_m[-1])

    def frames(self) -> np.ndarray:
        """(N, 12) float64 C-contiguous [position, tangent, lateral, normal] for the physics kernel."""
        return np.ascontiguousarray(
            np.hstack([self.position_m, self.tangent, self.lateral, self.normal]), dtype=np.float64
        )


def _signed_roll(segments: Sequence[Segment]) -> np.ndarray:
    """(n, 2) signed roll at each segment's start and end: φ = -sign(κ_ref)·cant (bank into the curve)."""
    n = len(segments)
    ref = [seg.reference_curvature_1pm for seg in segments]
    out = np.zeros((n, 2))
    for i, seg in enumerate(segments):
        if seg.cant_start_rad == 0.0 and seg.cant_end_rad == 0.0:
            continue
        k_ref = ref[i]
        # No curvature here: take the nearest segment that has some, the next one first.
        for dist in range(1, n):
            if k_ref != 0.0:
                break
            for j in (i + dist, i - dist):
                if 0 <= j < n and ref[j] != 0.0:
                    k_ref = ref[j]
                    break
        if k_ref == 0.0:
            raise invalid(
                f"segments[{i}].cant_start_rad/cant_end_rad",
                (seg.cant_start_rad, seg.cant_end_rad),
                "0 on a route without curvature (the bank direction is undefined)",
            )
        out[i] = -math.copysign(1.0, k_ref) * np.array([seg.cant_start_rad, seg.cant_end_rad])
    return out


def sample_alignment(segments: Sequence[Segment], ds_m: float = 0.25,
                     vertical: VerticalProfile | None = None) -> SampledAlignment:
    """Integrate the segments into centreline points and frames on a uniform grid of spacing ds_m;
    ``vertical``: the grades of a vertical profile instead of the segments' own (which must be 0)."""
    if len(segments) == 0:
        raise invalid("segments", list(segments), "a non-empty list of Segment")
    for i, seg in enumerate(segments):
        if not isinstance(seg, Segment):
            raise invalid(f"segments[{i}]", seg, "a Segment")
    ds = number("ds_m", ds_m, 0.0, MAX_DS_M, lo_open=True, unit="m")
    if vertical is not None:
        if not isinstance(vertical, VerticalProfile):
            raise invalid("vertical", vertical, "a VerticalProfile or None")
        for i, seg in enumerate(segments):
            if seg.grade != 0.0:
                raise invalid(f"segments[{i}].grade", seg.grade, "0 when a vertical profile gives the grades")

    roll_ends = _signed_roll(segments)
    for i in range(1, len(segments)):
        jump = segments[i].curvature_start_1pm - segments[i - 1].curvature_end_1pm
        if abs(jump) > CONTINUITY_TOL:
            raise invalid(
                f"segments[{i}].curvature_start_1pm",
                segments[i].curvature_start_1pm,
                f"equal to segments[{i - 1}].curvature_end_1pm = {segments[i - 1].curvature_end_1pm} "
                "(curvature must be continuous; insert a clothoid)",
            )
        roll_jump = roll_ends[i, 0] - roll_ends[i - 1, 1]
        if abs(roll_jump) > CONTINUITY_TOL:
            raise invalid(
                f"segments[{i}].cant_start_rad",
                segments[i].cant_start_rad,
                f"to continue the roll of segments[{i - 1}] ({roll_ends[i - 1, 1]} rad signed; "
                "cant must be continuous)",
            )
    return _sample_alignment(segments, ds, roll_ends, vertical)


def _sample_alignment(segments: Sequence[Segment], ds: float, roll_ends: np.ndarray | None = None,
                      vertical: VerticalProfile | None = None) -> SampledAlignment:
    """``sample_alignment`` on checked segments (continuous curvature and roll) and spacing ``ds``;
    ``roll_ends``: their signed roll (``_signed_roll``), if already computed; ``vertical``: a
    checked profile whose grades replace the segments' zeros."""
    if roll_ends is None:
        roll_ends = _signed_roll(segments)
    lengths = np.array([seg.length_m for seg in segments])
    seg_start = np.concatenate([[0.0], np.cumsum(lengths)])
    total = float(seg_start[-1])
    n_samples = math.ceil(total / ds - CONTINUITY_TOL) + 1
    s = np.arange(n_samples) * ds

    # Pieces = segments plus, if the grid overruns the route, a continuation with the end values.
    k0 = np.array([seg.curvature_start_1pm for seg in segments])
    k1 = np.array([seg.curvature_end_1pm for seg in segments])
    phi0, phi1 = roll_ends[:, 0].copy(), roll_ends[:, 1].copy()
    grades = np.array([seg.grade for seg in segments])
    piece_len = lengths.copy()
    overrun = s[-1] - total
    if overrun > 0.0:
        k0, k1 = np.append(k0, k1[-1]), np.append(k1, k1[-1])
        phi0, phi1 = np.append(phi0, phi1[-1]), np.append(phi1, phi1[-1])
        grades = np.append(grades, grades[-1])
        piece_len = np.append(piece_len, overrun)
    gamma = np.arctan(grades)
    piece_start = np.concatenate([[0.0], np.cumsum(piece_len)])[:-1]
    dk = (k1 - k0) / piece_len  # curvature rate [1/m²]
    psi0 = np.concatenate([[0.0], np.cumsum(k0 * piece_len + 0.5 * dk * piece_len**2)])[:-1]

    def piece_of(x: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(piece_start, x, side="right") - 1, 0, len(piece_len) - 1)

    def heading(x: np.ndarray, idx: np.ndarray) -> np.ndarray:
        u = x - piece_start[idx]
        return psi0[idx] + k0[idx] * u + 0.5 * dk[idx] * u**2

    # Integrate dp/ds on intervals split at every grid point and segment boundary, so that the
    # integrand is smooth (analytic heading, constant grade) inside each interval.
    # A vertical profile's knots split the intervals too: its grade is linear between them.
    knots = np.clip(vertical.knots_m, 0.0, s[-1]) if vertical is not None else np.empty(0)
    breaks = np.union1d(np.union1d(s, np.clip(piece_start, 0.0, s[-1])), knots)
    a, b = breaks[:-1], breaks[1:]
    idx_iv = piece_of(0.5 * (a + b))
    nodes, weights = np.polynomial.legendre.leggauss(_GAUSS_NODES)
    half = 0.5 * (b - a)
    x_nodes = (0.5 * (a + b))[:, None] + half[:, None] * nodes[None, :]
    psi_nodes = heading(x_nodes, idx_iv[:, None])
    if vertical is None:
        cos_g, sin_g = np.cos(gamma[idx_iv]), np.sin(gamma[idx_iv])
        dx = half * cos_g * (np.cos(psi_nodes) @ weights)
        dy = half * cos_g * (np.sin(psi_nodes) @ weights)
        dz = 2.0 * half * sin_g
    else:  # the elevation angle varies within an interval: integrated at the nodes as the heading is
        gamma_nodes = np.arctan(vertical.grade(x_nodes))
        cos_n = np.cos(gamma_nodes)
        dx = half * ((cos_n * np.cos(psi_nodes)) @ weights)
        dy = half * ((cos_n * np.sin(psi_nodes)) @ weights)
        dz = half * (np.sin(gamma_nodes) @ weights)
    steps = np.column_stack([dx, dy, dz])
    position_breaks = np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])
    position = position_breaks[np.searchsorted(breaks, s)]

    idx = piece_of(s)
    u = s - piece_start[idx]
    psi = heading(s, idx)
    kappa = k0[idx] + dk[idx] * u
    roll = phi0[idx] + (phi1[idx] - phi0[idx]) * (u / piece_len[idx])
    grade_arr = grades[idx] if vertical is None else np.asarray(vertical.grade(s), dtype=float)
    g = gamma[idx] if vertical is None else np.arctan(grade_arr)
    cp, sp, cg, sg = np.cos(psi), np.sin(psi), np.cos(g), np.sin(g)
    tangent = np.column_stack([cp * cg, sp * cg, sg])
    lat0 = np.column_stack([-sp, cp, np.zeros_like(sp)])
    nor0 = np.column_stack([-sg * cp, -sg * sp, cg])  # = tangent × lat0
    cr, sr = np.cos(roll)[:, None], np.sin(roll)[:, None]
    lateral = cr * lat0 + sr * nor0
    normal = cr * nor0 - sr * lat0

    arrays = [s, position, tangent, lateral, normal, kappa, roll, grade_arr, psi, seg_start]
    for arr in arrays:
        arr.setflags(write=False)
    return SampledAlignment(
        s_m=s,
        position_m=position,
        tangent=tangent,
        lateral=lateral,
        normal=normal,
        curvature_1pm=kappa,
        roll_rad=roll,
        grade=grade_arr,
        heading_rad=psi,
        ds_m=ds,
        segment_start_m=seg_start,
    )
