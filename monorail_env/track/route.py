"""Lines as scenarios: a route of stations, straights, clothoid transitions and canted circular curves,
its speed profile from the line's rules, a seeded route generator and the shipped reference line.

A route is built only from the alignment primitives of ``track.alignment``: straights, clothoids
(curvature linear in arc length, the cant ramped linearly with it) and arcs of constant curvature
and cant. Stations are straights with a stop point (the head car's centre when the train stands).

Gradients (optional: a route without ``vertical`` is level): a ``alignment.VerticalProfile`` laid
over the plan, as a line is designed: grades joined by vertical curves of the line's radius,
independent of where the straights and curves are. Stations stand on the level. The reference
route's grade changes are the line file's (``gradients.reference``); a generated route draws its
own from its seed (``generate_vertical_profile``), on a random stream of its own, so that the plan
of a seed is the same with or without them. The speed profile does not depend on the grades: the
train's speed controller is told the gravity force along the beam (``physics.speed_reference``).

Speeds (``SpeedProfile``), for the head car's position s:

* each curve's permitted speed from its radius R, cant (the beam's cross-slope angle theta, the
  roll of ``alignment``) and the unbalanced lateral acceleration limit a_u, in the canted plane:
  ``(v^2 / R) cos(theta) - g sin(theta) <= a_u``, so ``v_max = sqrt(R (a_u + g sin(theta)) / cos(theta))``
  (``permitted_curve_speed_mps``); it holds from the entry transition's start until the tail car
  has left the exit transition (the train's length later);
* line speed elsewhere; both less the operating margin below the permitted speed;
* zero at each station stop, reached and left at the service braking and traction rates:
  ``v^2`` changes by at most ``2 a ds`` (traction) and ``2 b ds`` (braking) per ``ds``, i.e. a
  dv/dt = v dv/ds bounded by those rates;
* jerk-limited: v^2 averaged over a window, so that dv/dt ramps instead of jumping where traction,
  cruising and braking meet, at no more than the rule's ``max_jerk_mps3`` (``SpeedProfile.build``).
"""

from __future__ import annotations

import bisect
import functools
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config.loader import read_config
from ..config.validation import ConfigError, invalid, number
from .alignment import (
    MAX_CANT_RAD,
    MAX_GRADE,
    MIN_RADIUS_M,
    GradeChange,
    SampledAlignment,
    Segment,
    VerticalProfile,
    _signed_roll,
    arc,
    clothoid,
    sample_alignment,
    straight,
)

#: Gravity [m/s^2], as vehicle.layout.GRAVITY_MPS2 (not imported: the track does not depend on the vehicle).
GRAVITY_MPS2 = 9.81
#: Default spacing of the speed profile's grid [m] (its breakpoints are added to it).
PROFILE_DS_M = 1.0
#: Shipped line file (``configs/line/``).
DEFAULT_LINE = "chongqing_line3"


@dataclass(frozen=True)
class LineRules:
    """The operating and design rules of a line (values and sources in its ``configs/line`` file)."""

    line_speed_kmh: float
    unbalanced_lateral_acceleration_mps2: float
    traction_acceleration_mps2: float
    service_braking_mps2: float
    speed_margin_kmh: float
    max_jerk_mps3: float
    max_cant_rad: float
    cant_design_speed_kmh: float
    cant_rate_radps: float
    lateral_jerk_mps3: float
    min_transition_m: float
    station_straight_m: float
    stop_offset_m: float
    min_episode_speed_kmh: float

    def __post_init__(self) -> None:
        number("line_speed_kmh", self.line_speed_kmh, 0.0, 120.0, lo_open=True, unit="km/h")
        number("unbalanced_lateral_acceleration_mps2", self.unbalanced_lateral_acceleration_mps2, 0.0, 2.0,
               lo_open=True, unit="m/s^2")
        number("traction_acceleration_mps2", self.traction_acceleration_mps2, 0.0, 2.0, lo_open=True, unit="m/s^2")
        number("service_braking_mps2", self.service_braking_mps2, 0.0, 2.0, lo_open=True, unit="m/s^2")
        number("speed_margin_kmh", self.speed_margin_kmh, 0.0, 20.0, unit="km/h")
        number("max_jerk_mps3", self.max_jerk_mps3, 0.0, 10.0, lo_open=True, unit="m/s^3")
        number("max_cant_rad", self.max_cant_rad, 0.0, MAX_CANT_RAD, unit="rad")
        number("cant_design_speed_kmh", self.cant_design_speed_kmh, 0.0, 120.0, unit="km/h")
        number("cant_rate_radps", self.cant_rate_radps, 0.0, 1.0, lo_open=True, unit="rad/s")
        number("lateral_jerk_mps3", self.lateral_jerk_mps3, 0.0, 5.0, lo_open=True, unit="m/s^3")
        number("min_transition_m", self.min_transition_m, 0.0, 500.0, lo_open=True, unit="m")
        number("station_straight_m", self.station_straight_m, 0.0, 1000.0, lo_open=True, unit="m")
        number("stop_offset_m", self.stop_offset_m, -self.station_straight_m / 2, self.station_straight_m / 2,
               unit="m (from the station straight's middle, within it)")
        number("min_episode_speed_kmh", self.min_episode_speed_kmh, 0.0, self.line_speed_kmh, lo_open=True,
               unit="km/h")
        if self.speed_margin_kmh >= self.line_speed_kmh:
            raise invalid("speed_margin_kmh", self.speed_margin_kmh, f"below line_speed_kmh ({self.line_speed_kmh})")

    @property
    def line_speed_mps(self) -> float:
        return self.line_speed_kmh / 3.6

    @property
    def speed_margin_mps(self) -> float:
        return self.speed_margin_kmh / 3.6

    @property
    def min_episode_speed_mps(self) -> float:
        return self.min_episode_speed_kmh / 3.6


def permitted_curve_speed_mps(radius_m: float, cant_rad: float, unbalanced_mps2: float) -> float:
    """Highest speed [m/s] on an arc of radius R and cant theta for an unbalanced lateral acceleration
    limit a_u, measured in the canted plane: ``sqrt(R (a_u + g sin theta) / cos theta)``."""
    radius = number("radius_m", radius_m, MIN_RADIUS_M, unit="m")
    cant = number("cant_rad", cant_rad, 0.0, MAX_CANT_RAD, unit="rad")
    a_u = number("unbalanced_mps2", unbalanced_mps2, 0.0, lo_open=True, unit="m/s^2")
    return math.sqrt(radius * (a_u + GRAVITY_MPS2 * math.sin(cant)) / math.cos(cant))


def design_cant_rad(radius_m: float, rules: LineRules) -> float:
    """The cant that balances ``cant_design_speed_kmh`` on radius R (tan theta = v^2 / (g R)), at most
    ``max_cant_rad``."""
    v = rules.cant_design_speed_kmh / 3.6
    return min(rules.max_cant_rad, math.atan(v * v / (GRAVITY_MPS2 * radius_m)))


def design_transition_m(radius_m: float, cant_rad: float, rules: LineRules) -> float:
    """Transition length [m, whole metres]: at least ``min_transition_m``, long enough that the cant
    ramps at no more than ``cant_rate_radps`` and the unbalanced lateral acceleration at no more than
    ``lateral_jerk_mps3`` at the curve's running speed."""
    v = min(rules.line_speed_mps, permitted_curve_speed_mps(radius_m, cant_rad,
                                                          rules.unbalanced_lateral_acceleration_mps2)
            ) - rules.speed_margin_mps
    v = max(v, 0.0)
    a_unb = max(0.0, v * v / radius_m * math.cos(cant_rad) - GRAVITY_MPS2 * math.sin(cant_rad))
    need = max(rules.min_transition_m, cant_rad * v / rules.cant_rate_radps, a_unb * v / rules.lateral_jerk_mps3)
    return float(math.ceil(need - 1e-9))


@dataclass(frozen=True)
class RouteCurve:
    """One curve: entry transition, arc, exit transition (positions are arc length along the route)."""

    start_m: float
    transition_m: float
    arc_m: float
    radius_m: float
    cant_rad: float
    direction: str
    permitted_speed_mps: float

    @property
    def end_m(self) -> float:
        """Where the exit transition ends [m]."""
        return self.start_m + 2.0 * self.transition_m + self.arc_m


@dataclass(frozen=True)
class Station:
    """A station: its name and the head car's stop position [m]."""

    name: str
    stop_m: float


@dataclass(frozen=True, eq=False)
class Route:
    """A line's alignment (segments), its curves and stations, and the rules its speeds follow."""

    name: str
    segments: tuple[Segment, ...]
    curves: tuple[RouteCurve, ...]
    stations: tuple[Station, ...]
    rules: LineRules
    #: The grades (None: level throughout).
    vertical: VerticalProfile | None = None

    def __post_init__(self) -> None:
        if self.vertical is not None:
            if not isinstance(self.vertical, VerticalProfile):
                raise invalid("vertical", self.vertical, "a VerticalProfile or None (level)")
            length = sum(seg.length_m for seg in self.segments)
            ends = self.vertical.knots_m[1::2]  # each change's curve's end (none without changes)
            for i, (change, end) in enumerate(zip(self.vertical.changes, ends, strict=True)):
                if end > length:
                    raise invalid(f"vertical.changes[{i}].at_m", change.at_m,
                                  f"a vertical curve that ends on the route (this one ends at {end:g} m; the route "
                                  f"is {length:g} m long)")
        if len(self.stations) < 2:
            raise invalid("stations", [s.name for s in self.stations], "at least two stations (a run between them)")
        stops = [s.stop_m for s in self.stations]
        if any(b <= a for a, b in zip(stops, stops[1:], strict=False)):
            raise invalid("stations", stops, "stop positions increasing along the route")
        roll = _signed_roll(self.segments)  # also checks the bank direction of every canted segment
        object.__setattr__(self, "_roll_ends", roll)
        starts = np.concatenate([[0.0], np.cumsum([seg.length_m for seg in self.segments])])
        object.__setattr__(self, "_starts", starts)
        # per-segment arrays read at every control step (the preview): built once, not per call
        lengths = np.array([seg.length_m for seg in self.segments])
        k0 = np.array([seg.curvature_start_1pm for seg in self.segments])
        k1 = np.array([seg.curvature_end_1pm for seg in self.segments])
        for name, value in (("_lengths", lengths), ("_k0", k0), ("_k1", k1), ("_start_list", starts.tolist()),
                            ("_length_list", lengths.tolist()), ("_k0_list", k0.tolist()), ("_k1_list", k1.tolist()),
                            ("_r0_list", roll[:, 0].tolist()), ("_r1_list", roll[:, 1].tolist()),
                            ("_end_m", float(starts[-1]))):
            object.__setattr__(self, name, value)

    @property
    def length_m(self) -> float:
        return float(self._starts[-1])  # type: ignore[attr-defined]

    @property
    def segment_start_m(self) -> np.ndarray:
        """Arc length at each segment's start, and the route's end [m]."""
        return self._starts.copy()  # type: ignore[attr-defined]

    def _locate(self, s_m: Any) -> tuple[np.ndarray, np.ndarray]:
        s = np.clip(np.asarray(s_m, dtype=float), 0.0, self.length_m)
        starts = self._starts  # type: ignore[attr-defined]
        idx = np.clip(np.searchsorted(starts, s, side="right") - 1, 0, len(self.segments) - 1)
        return idx, (s - starts[idx]) / self._lengths[idx]  # type: ignore[attr-defined]

    def _curvature_at(self, idx: np.ndarray, f: np.ndarray) -> np.ndarray:
        k0, k1 = self._k0, self._k1  # type: ignore[attr-defined]
        return k0[idx] + (k1[idx] - k0[idx]) * f

    def _roll_at(self, idx: np.ndarray, f: np.ndarray) -> np.ndarray:
        ends = self._roll_ends  # type: ignore[attr-defined]
        return ends[idx, 0] + (ends[idx, 1] - ends[idx, 0]) * f

    def curvature_1pm(self, s_m: Any) -> np.ndarray:
        """Curvature [1/m, + left] at arc length s (closed form: linear within each segment; the end
        values beyond the route)."""
        return self._curvature_at(*self._locate(s_m))

    def roll_rad(self, s_m: Any) -> np.ndarray:
        """Signed cant [rad] at arc length s: the beam's roll as ``alignment`` defines it (> 0 lifts
        the left side; it banks into the curve), linear within each segment."""
        return self._roll_at(*self._locate(s_m))

    def preview(self, s_m: Sequence[float] | np.ndarray) -> tuple[list[float], list[float]]:
        """``curvature_1pm(s)`` and ``roll_rad(s)`` (the same values, the same arithmetic) for a few
        positions, in Python floats: a line env's route preview reads both at every control step,
        where numpy's per-call overhead on four values is most of the time."""
        starts, lengths = self._start_list, self._length_list  # type: ignore[attr-defined]
        k0, k1, r0, r1 = self._k0_list, self._k1_list, self._r0_list, self._r1_list  # type: ignore[attr-defined]
        last, length = len(lengths) - 1, self._end_m  # type: ignore[attr-defined]
        curvature, roll = [], []
        for x in s_m:
            x = min(max(float(x), 0.0), length)  # np.clip's, for a finite x
            i = last if x != x else min(max(bisect.bisect_right(starts, x) - 1, 0), last)
            f = (x - starts[i]) / lengths[i]
            curvature.append(k0[i] + (k1[i] - k0[i]) * f)
            roll.append(r0[i] + (r1[i] - r0[i]) * f)
        return curvature, roll

    def grade(self, s_m: Any) -> Any:
        """The grade (rise per run) at arc length s: the vertical profile's, 0 on a level route."""
        if self.vertical is None:
            return 0.0 if np.ndim(s_m) == 0 else np.zeros(np.shape(s_m))
        return self.vertical.grade(s_m)

    def with_vertical(self, vertical: VerticalProfile | None, name: str | None = None) -> Route:
        """This plan with other grades (``name`` defaults to this route's)."""
        return Route(self.name if name is None else name, self.segments, self.curves, self.stations, self.rules,
                     vertical)

    def sample(self, ds_m: float = 0.25) -> SampledAlignment:
        """The alignment as the physics kernel reads it."""
        return sample_alignment(list(self.segments), ds_m=ds_m, vertical=self.vertical)

    def speed_profile(self, train_length_m: float, ds_m: float = PROFILE_DS_M) -> SpeedProfile:
        """The speed profile of the head car (see the module docstring) for a train this long [m]."""
        return SpeedProfile.build(self, train_length_m, ds_m)

    def run_index(self, s_m: float) -> int:
        """Which run between stations s lies in: 0 between the first two stations, ... (-1 before the first)."""
        stops = np.array([st.stop_m for st in self.stations])
        return int(np.searchsorted(stops, s_m, side="right")) - 1


@dataclass(frozen=True, eq=False)
class SpeedProfile:
    """The planned speed v(s) [m/s] of the head car's centre on a uniform grid, v^2 linear between
    nodes (constant acceleration between them)."""

    s_m: np.ndarray
    v_mps: np.ndarray
    limit_mps: np.ndarray  # the limit at each node, each zone widened by half the averaging window
    traction_mps2: float
    braking_mps2: float

    @classmethod
    def build(cls, route: Route, train_length_m: float, ds_m: float = PROFILE_DS_M) -> SpeedProfile:
        """Limits, then the traction and braking passes on v^2, then v^2 averaged over a window w.

        The average makes dv/dt ramp over w instead of jumping, a jerk v d(dv/dt)/ds of at most
        v_max (a + b) / w, so w = v_max (a + b) / max_jerk bounds it by the rule's; the average of
        differences and of values keeps the rates and, with every limit zone widened by half a
        window and a node before the average, each zone's limit (stops stand a window wide).
        """
        length = route.length_m
        train = number("train_length_m", train_length_m, 0.0, unit="m")
        ds_max = number("ds_m", ds_m, 0.0, 10.0, lo_open=True, unit="m")
        rules = route.rules
        margin = rules.speed_margin_mps
        line = rules.line_speed_mps - margin
        a_t, b_s = rules.traction_acceleration_mps2, rules.service_braking_mps2
        n = max(2, math.ceil(length / ds_max - 1e-9))
        s = np.linspace(0.0, length, n + 1)
        ds = length / n
        window = line * (a_t + b_s) / rules.max_jerk_mps3
        half = math.ceil(window / (2.0 * ds) - 1e-9)
        widen = (half + 1) * ds
        first, last = route.stations[0].stop_m, route.stations[-1].stop_m
        lim = np.full(s.shape, line)
        for c in route.curves:
            v_c = max(0.0, min(line, c.permitted_speed_mps - margin))
            inside = (s >= c.start_m - widen) & (s <= min(c.end_m + train, length) + widen)
            lim[inside] = np.minimum(lim[inside], v_c)
        lim[(s <= first + widen) | (s >= last - widen)] = 0.0  # the train stands at the first and last stations
        for st in route.stations:
            lim[np.abs(s - st.stop_m) <= widen] = 0.0
        v2 = lim**2
        for i in range(1, len(s)):  # acceleration limit: v^2 grows at most 2 a ds
            v2[i] = min(v2[i], v2[i - 1] + 2.0 * a_t * ds)
        for i in range(len(s) - 2, -1, -1):  # braking limit, backwards
            v2[i] = min(v2[i], v2[i + 1] + 2.0 * b_s * ds)
        if half > 0:
            kernel = np.full(2 * half + 1, 1.0 / (2 * half + 1))
            v2 = np.convolve(v2, kernel, mode="same")  # zero beyond the ends, where the train stands anyway
        v = np.sqrt(np.maximum(v2, 0.0))
        for st in route.stations:  # exactly 0 where the average of zeros rounds to a tiny number
            v[np.abs(s - st.stop_m) <= ds] = 0.0
        for arr in (s, v, lim):
            arr.setflags(write=False)
        return cls(s, v, lim, a_t, b_s)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_v2", self.v_mps**2)  # read at every control step: squared once

    def speed_mps(self, s_m: Any) -> Any:
        """Planned speed at s [m/s] (a float for a float): v^2 interpolated linearly."""
        out = np.sqrt(np.interp(s_m, self.s_m, self._v2))  # type: ignore[attr-defined]
        return float(out) if np.ndim(out) == 0 else out

    def acceleration_mps2(self) -> np.ndarray:
        """dv/dt = d(v^2)/ds / 2 on each interval between nodes [m/s^2]."""
        return 0.5 * np.diff(self.v_mps**2) / np.diff(self.s_m)


# ---------------------------------------------------------------------------------------------- building

def _curve_segments(radius_m: float, arc_m: float, transition_m: float, cant_rad: float,
                    direction: str) -> list[Segment]:
    return [clothoid(transition_m, None, radius_m, direction, 0.0, cant_rad),  # type: ignore[arg-type]
            arc(arc_m, radius_m, direction, cant_rad),  # type: ignore[arg-type]
            clothoid(transition_m, radius_m, None, direction, cant_rad, 0.0)]  # type: ignore[arg-type]


class _Builder:
    """Appends stations, straights and curves, keeping their positions."""

    def __init__(self, rules: LineRules) -> None:
        self.rules = rules
        self.segments: list[Segment] = []
        self.curves: list[RouteCurve] = []
        self.stations: list[Station] = []
        self.s = 0.0

    def straight(self, length_m: float) -> None:
        self.segments.append(straight(length_m))
        self.s += length_m

    def station(self, name: str) -> None:
        r = self.rules
        self.stations.append(Station(name, self.s + r.station_straight_m / 2 + r.stop_offset_m))
        self.straight(r.station_straight_m)

    def curve(self, radius_m: float, arc_m: float, direction: str, cant_rad: float | None = None,
              transition_m: float | None = None) -> None:
        r = self.rules
        cant = design_cant_rad(radius_m, r) if cant_rad is None else cant_rad
        trans = design_transition_m(radius_m, cant, r) if transition_m is None else transition_m
        segs = _curve_segments(radius_m, arc_m, trans, cant, direction)
        v = permitted_curve_speed_mps(radius_m, cant, r.unbalanced_lateral_acceleration_mps2)
        self.curves.append(RouteCurve(self.s, trans, arc_m, radius_m, cant, direction, v))
        self.segments += segs
        self.s += 2 * trans + arc_m

    def route(self, name: str) -> Route:
        return Route(name, tuple(self.segments), tuple(self.curves), tuple(self.stations), self.rules)


def _rules(data: Mapping[str, Any], where: str) -> LineRules:
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}.rules = {data!r}: expected a mapping")
    names = set(LineRules.__dataclass_fields__)
    unknown = sorted(set(data) - names)
    missing = sorted(names - set(data))
    if unknown or missing:
        raise ConfigError(f"{where}.rules: unknown keys {unknown}, missing keys {missing}")
    try:
        return LineRules(**{k: data[k] for k in names})
    except ValueError as exc:
        raise ConfigError(f"{where}.rules.{exc}") from None


def route_from_elements(name: str, elements: Sequence[Mapping[str, Any]], rules: LineRules) -> Route:
    """A route from a list of ``{station: NAME}``, ``{straight: LENGTH_M}`` and
    ``{curve: {radius_m, arc_m, direction[, cant_rad, transition_m]}}`` items, in order."""
    b = _Builder(rules)
    for i, item in enumerate(elements):
        where = f"{name}.elements[{i}]"
        if not isinstance(item, Mapping) or len(item) != 1:
            raise ConfigError(f"{where} = {item!r}: expected one of {{station: NAME}}, {{straight: LENGTH_M}}, "
                              "{curve: {radius_m, arc_m, direction}}")
        (kind, value), = item.items()
        try:
            if kind == "station":
                b.station(str(value))
            elif kind == "straight":
                b.straight(number("straight", value, 0.0, lo_open=True, unit="m"))
            elif kind == "curve":
                if not isinstance(value, Mapping):
                    raise ValueError(f"curve = {value!r}: must be a mapping with radius_m, arc_m, direction")
                allowed = {"radius_m", "arc_m", "direction", "cant_rad", "transition_m"}
                extra = sorted(set(value) - allowed)
                if extra or not {"radius_m", "arc_m", "direction"} <= set(value):
                    raise ValueError(f"curve keys {sorted(value)}: must be radius_m, arc_m, direction and optionally "
                                     "cant_rad, transition_m")
                b.curve(value["radius_m"], value["arc_m"], value["direction"], value.get("cant_rad"),
                        value.get("transition_m"))
            else:
                raise ValueError(f"{kind!r}: must be station, straight or curve")
        except ValueError as exc:
            raise ConfigError(f"{where}: {exc}") from None
    return b.route(name)


@dataclass(frozen=True)
class GeneratorSpec:
    """Ranges a generated route draws from (values and sources in the line file's ``generator:``)."""

    n_stations: tuple[int, int]
    run_length_m: tuple[float, float]
    radius_m: tuple[float, float]
    arc_m: tuple[float, float]
    straight_m: tuple[float, float]
    curve_probability: float

    def __post_init__(self) -> None:
        for name in ("n_stations", "run_length_m", "radius_m", "arc_m", "straight_m"):
            pair = getattr(self, name)
            if len(pair) != 2 or not pair[0] <= pair[1]:
                raise invalid(name, pair, "a [low, high] pair with low <= high")
        if self.n_stations[0] < 2:
            raise invalid("n_stations", self.n_stations, "at least 2 stations")
        if self.radius_m[0] < MIN_RADIUS_M:
            raise invalid("radius_m", self.radius_m, f"radii >= MIN_RADIUS_M = {MIN_RADIUS_M} m")
        number("curve_probability", self.curve_probability, 0.0, 1.0)


def generate_route(seed: int, rules: LineRules, spec: GeneratorSpec, name: str = "generated") -> Route:
    """A route drawn from ``seed``: stations, and between them straights and curves (log-uniform
    radius, the cant and transitions from the rules, left or right) until each run's drawn length
    is reached. Curves are always separated by a straight (no reverse curves back to back)."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise invalid("seed", seed, "an integer >= 0")
    rng = np.random.default_rng([0x6C696E65, int(seed)])  # "line"
    b = _Builder(rules)
    n = int(rng.integers(spec.n_stations[0], spec.n_stations[1] + 1))
    b.station("S0")
    for k in range(1, n):
        run = float(rng.uniform(*spec.run_length_m))
        target = b.s + run - rules.station_straight_m
        b.straight(float(rng.uniform(*spec.straight_m)))
        while b.s < target:
            if rng.random() < spec.curve_probability:
                radius = float(np.exp(rng.uniform(math.log(spec.radius_m[0]), math.log(spec.radius_m[1]))))
                b.curve(round(radius, 1), float(round(rng.uniform(*spec.arc_m))), "left" if rng.random() < 0.5
                        else "right")
            b.straight(float(round(rng.uniform(*spec.straight_m))))
        b.station(f"S{k}")
    return b.route(f"{name}-{int(seed)}")


@dataclass(frozen=True)
class GradientSpec:
    """A line's vertical alignment (its file's ``gradients:``): the vertical curve radius, the
    reference route's grade changes and what a generated route draws its grades from."""

    vertical_curve_radius_m: float
    reference: tuple[GradeChange, ...]
    grade: tuple[float, float]
    sections_per_run: tuple[int, int]

    def __post_init__(self) -> None:
        self.reference_profile()  # checks the radius and the changes
        if len(self.grade) != 2 or not -MAX_GRADE <= self.grade[0] <= self.grade[1] <= MAX_GRADE:
            raise invalid("grade", self.grade, f"a [low, high] pair with -{MAX_GRADE} <= low <= high <= {MAX_GRADE}")
        low, high = self.sections_per_run
        if isinstance(low, bool) or isinstance(high, bool) or not 1 <= int(low) <= int(high) or low != int(low) \
                or high != int(high):
            raise invalid("sections_per_run", self.sections_per_run, "a [low, high] pair of integers, 1 <= low <= high")

    def reference_profile(self) -> VerticalProfile:
        """The reference route's grades: level at its start, then ``reference``'s changes."""
        return VerticalProfile(0.0, self.reference, self.vertical_curve_radius_m)


def station_straights_m(route: Route) -> list[tuple[float, float]]:
    """(start, end) of each station's straight [m]: where the stop stands, by the line's rules."""
    r = route.rules
    out = []
    for st in route.stations:
        start = st.stop_m - r.station_straight_m / 2 - r.stop_offset_m
        out.append((start, start + r.station_straight_m))
    return out


def generate_vertical_profile(seed: int, route: Route, spec: GradientSpec) -> VerticalProfile:
    """Grades for ``route`` drawn from ``seed``: each run between station straights gets
    ``sections_per_run`` grades (uniform in ``spec.grade``), joined to each other and to the level
    stations by vertical curves whose points are evenly spaced along the run; where a curve would
    not fit its share of the run, the run's grades are scaled down until it does."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise invalid("seed", seed, "an integer >= 0")
    rng = np.random.default_rng([0x67726164, int(seed)])  # "grad": a stream apart from the plan's
    radius = spec.vertical_curve_radius_m
    changes: list[GradeChange] = []
    straights = station_straights_m(route)
    for (_, run_start), (run_end, _) in zip(straights, straights[1:], strict=False):
        m = int(rng.integers(spec.sections_per_run[0], spec.sections_per_run[1] + 1))
        grades = rng.uniform(spec.grade[0], spec.grade[1], m)
        spacing = (run_end - run_start) / (m + 1)
        steps = np.abs(np.diff(np.concatenate([[0.0], grades, [0.0]])))
        # each curve within its point's share of the run: R |dg| <= spacing (less a metre for rounding)
        grades *= max(0.0, min(1.0, (spacing - 1.0) / (radius * float(steps.max())))) if steps.max() > 0 else 1.0
        for j, g in enumerate([*grades.tolist(), 0.0]):
            changes.append(GradeChange(run_start + spacing * (j + 0.5), float(g)))
    return VerticalProfile(0.0, tuple(changes), radius)


@dataclass(frozen=True, eq=False)
class Line:
    """A line file: its rules, its reference route, the generator's ranges and (optional) its gradients."""

    name: str
    rules: LineRules
    reference: Route
    generator: GeneratorSpec
    gradients: GradientSpec | None = None

    def generate(self, seed: int, gradients: bool = False) -> Route:
        """A training route drawn from ``seed`` with this line's rules; ``gradients``: with grades
        drawn from the seed too (the same plan)."""
        route = generate_route(seed, self.rules, self.generator, name=f"{self.name}-generated")
        if not gradients:
            return route
        spec = self._gradient_spec()
        return route.with_vertical(generate_vertical_profile(int(seed), route, spec), f"{route.name}-graded")

    @functools.cached_property
    def graded_reference(self) -> Route:
        """The reference route with the line file's grades (``gradients.reference``)."""
        spec = self._gradient_spec()
        return self.reference.with_vertical(spec.reference_profile(), f"{self.reference.name}-graded")

    def _gradient_spec(self) -> GradientSpec:
        if self.gradients is None:
            raise ValueError(f"gradients = True: line {self.name!r} has no gradients section in its file")
        return self.gradients


def load_line(name_or_path: str | os.PathLike[str] = DEFAULT_LINE) -> Line:
    """A line from ``configs/line/<name>.yaml`` (or a YAML path)."""
    data = read_config("line", name_or_path, "line")
    where = f"line {os.fspath(name_or_path)!r}"
    expected = {"rules", "reference", "generator"}
    if not expected <= set(data) <= expected | {"gradients"}:
        raise ConfigError(f"{where}: top-level keys {sorted(data)}: must be {sorted(expected)} and optionally "
                          "gradients")
    rules = _rules(data["rules"], where)
    ref = data["reference"]
    if not isinstance(ref, Mapping) or set(ref) != {"name", "elements"}:
        raise ConfigError(f"{where}.reference: must be a mapping with name and elements")
    reference = route_from_elements(str(ref["name"]), ref["elements"], rules)
    gen = data["generator"]
    if not isinstance(gen, Mapping):
        raise ConfigError(f"{where}.generator = {gen!r}: expected a mapping")
    fields = set(GeneratorSpec.__dataclass_fields__)
    if set(gen) != fields:
        raise ConfigError(f"{where}.generator: keys {sorted(gen)}: must be exactly {sorted(fields)}")
    try:
        def pair(key: str) -> tuple[float, float]:
            low, high = gen[key]
            return float(low), float(high)

        spec = GeneratorSpec(
            n_stations=(int(gen["n_stations"][0]), int(gen["n_stations"][1])), run_length_m=pair("run_length_m"),
            radius_m=pair("radius_m"), arc_m=pair("arc_m"), straight_m=pair("straight_m"),
            curve_probability=gen["curve_probability"],
        )
    except (TypeError, ValueError, IndexError) as exc:
        raise ConfigError(f"{where}.generator: {exc}") from None
    gradients = _gradients(data["gradients"], f"{where}.gradients", reference) if "gradients" in data else None
    return Line(os.path.splitext(os.path.basename(os.fspath(name_or_path)))[0], rules, reference, spec, gradients)


def _gradients(data: Any, where: str, reference: Route) -> GradientSpec:
    """A line file's ``gradients:`` section, its reference changes checked on the reference route."""
    fields = {"vertical_curve_radius_m", "reference", "generator"}
    if not isinstance(data, Mapping) or set(data) != fields:
        got = sorted(map(str, data)) if isinstance(data, Mapping) else data
        raise ConfigError(f"{where} = {got!r}: must be a mapping with exactly {sorted(fields)}")
    gen = data["generator"]
    if not isinstance(gen, Mapping) or set(gen) != {"grade", "sections_per_run"}:
        raise ConfigError(f"{where}.generator = {gen!r}: must be a mapping with exactly ['grade', 'sections_per_run']")
    for key in ("grade", "sections_per_run"):
        if not isinstance(gen[key], Sequence) or isinstance(gen[key], str) or len(gen[key]) != 2:
            raise ConfigError(f"{where}.generator.{key} = {gen[key]!r}: must be a [low, high] pair")
    try:
        changes = []
        for i, item in enumerate(data["reference"]):
            if not isinstance(item, Mapping) or set(item) != {"at_m", "grade"}:
                raise ValueError(f"reference[{i}] = {item!r}: must be a mapping with at_m and grade")
            changes.append(GradeChange(float(item["at_m"]), float(item["grade"])))
        spec = GradientSpec(float(data["vertical_curve_radius_m"]), tuple(changes),
                            (float(gen["grade"][0]), float(gen["grade"][1])),
                            (gen["sections_per_run"][0], gen["sections_per_run"][1]))
        profile = spec.reference_profile()
        graded = reference.with_vertical(profile)
    except (TypeError, ValueError, IndexError) as exc:  # the file's reference[i] is the profile's changes[i]
        message = str(exc).replace("vertical.changes[", "reference[").replace("changes[", "reference[")
        raise ConfigError(f"{where}: {message}") from None
    knots = profile.knots_m
    for station, (start, end) in zip(graded.stations, station_straights_m(graded), strict=True):
        # the grade is linear between knots: its ends and the knots inside tell all
        at = np.concatenate([[start, end], knots[(knots > start) & (knots < end)]])
        if np.any(graded.grade(at) != 0.0):
            raise ConfigError(f"{where}.reference: station {station.name}'s straight ({start:g} - {end:g} m) has a "
                              "grade; every station must stand on the level (move the changes off it)")
    return spec
