"""The train's characteristic wind curve (after EN 14067-6): the gust at which D2 reaches its limit.

For each track (straight, the R100 curve) and train speed, the passive four-car train on a smooth
beam meets the Chinese-hat gust (``aero.wind.ChineseHatGust``) blowing at 90 deg to the track
(towards its right on the straight, either way on the curve: ``SIDES``), peaking at the head car;
the gust's peak wind speed Û is bisected until the episode's D2 maximum (over cars, bogies and
time, ``metrics.safety``) brackets the 0.8 limit within a tolerance. The mean wind the gust rises
from is tied to its peak by the gust factor ``GUST_FACTOR``.

``quasi_static_limit_wind_mps`` is the independent check: the steady side wind at which D2 reaches
its limit on a standing car, from a linear statics model of the car on its bogies and the bogies in
the beam (no simulator).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from ..aero.loads import AeroConfig, load_aero
from ..aero.wind import GustConfig, TurbulenceConfig, WindConfig
from ..config import ConfigError, load_scenario
from ..config.schema import ScenarioConfig, VehicleConfig
from ..metrics.safety import OVERTURNING_LIMIT, overturning_series
from ..names import parse_overturning_column
from ..physics.simulator import WIND_SETTLE_S, SimulationDiverged, TrainSimulator
from ..vehicle.layout import GRAVITY_MPS2

#: Peak-to-mean ratio of the gust [L]: EN 1991-1-4 (4.8), the peak velocity pressure
#: q_p = (1 + 7 I_v) q_m, so Û = U sqrt(1 + 7 I_v), with I_v = 0.175 (``TurbulenceConfig.intensity``,
#: z = 15 m, terrain II): Û = 1.50 U. [E] that the standard's peak gust over its mean sets the
#: Chinese hat's amplitude (EN 14067-6's own relation was not available here).
GUST_FACTOR = math.sqrt(1.0 + 7.0 * TurbulenceConfig().intensity)

#: Track name: the scenario file it runs.
TRACKS = {"straight": "train_80kmh_class_a", "curve_r100": "curve_r100"}
DEFAULT_SPEEDS_KMH = (20.0, 40.0, 60.0, 80.0)
#: The R100 curve's highest speed [S: line config, the Chinese urban-rail code's 0.4 m/s^2 of
#: unbalanced lateral acceleration] with its 6 % cant: sqrt(R (0.4 + g tan(cant))) = 35.8 km/h; the
#: curve scenario's own 36 km/h is that speed rounded, and the curve runs the default speeds below it
#: and 36 km/h.
CURVE_UNBALANCED_LIMIT_MPS2 = 0.4
#: The gust's peak time after the end of settling (s) and the simulated time after it (s): the car
#: body's roll mode (0.44 Hz) rings about one period after the peak.
GUST_PEAK_TIME_S = 2.0
AFTER_PEAK_S = 4.0
RECORD_RATE_HZ = 200.0
#: Which way the wind blows across the track, seen from the moving train: "right" is outwards on
#: the left-hand R100 curve (with the unbalanced centrifugal load above the balance speed), "left"
#: inwards (with the cant's excess below it). On the straight the two are mirror images.
SIDES = ("right", "left")


def sides_for(track: str) -> tuple[str, ...]:
    """The wind directions run on ``track``: one on the (symmetric) straight, both on the curve."""
    return ("right",) if track == "straight" else SIDES


@dataclass(frozen=True)
class CurvePoint:
    """One point of the wind curve: the bracket [low, high] of the limiting gust peak (m/s)."""

    track: str
    speed_kmh: float
    #: The side the wind blows towards, seen from the train (``SIDES``).
    towards: str
    #: Midpoint of the final bracket (m/s), NaN when the limit lies outside the searched range.
    limit_peak_mps: float
    low_mps: float
    high_mps: float
    d2_at_low: float
    d2_at_high: float
    #: "found", "above_range" (D2 below the limit at the highest gust) or "below_range".
    status: str
    runs: int
    #: The wind's yaw angle to the moving train at the limit's peak speed (deg).
    yaw_at_limit_deg: float


def curve_speed_limit_kmh(scenario: ScenarioConfig) -> float:
    """The curve's highest speed (km/h) at ``CURVE_UNBALANCED_LIMIT_MPS2`` with its cant."""
    t = scenario.track
    v = math.sqrt(t.radius_m * (CURVE_UNBALANCED_LIMIT_MPS2 + GRAVITY_MPS2 * math.tan(t.cant_rad)))
    return v * 3.6


def track_speeds_kmh(track: str, speeds_kmh: tuple[float, ...]) -> tuple[float, ...]:
    """The speeds run on ``track``: all on the straight; on the curve those at or below its limit,
    and the curve scenario's speed."""
    if track == "straight":
        return tuple(speeds_kmh)
    sc = load_scenario(TRACKS[track])
    limit = curve_speed_limit_kmh(sc)
    return tuple(sorted({float(v) for v in speeds_kmh if v <= limit} | {float(sc.speed_kmh)}))


class GustRunner:
    """One simulator per (track, speed), reused for every gust amplitude of the bisection."""

    def __init__(self, track: str, speed_kmh: float, n_cars: int = 4, seed: int = 0,
                 vehicle: VehicleConfig | None = None, aero: AeroConfig | None = None, towards: str = "right"):
        if towards not in SIDES:
            raise ValueError(f"towards = {towards!r}: allowed values are {list(SIDES)}")
        if track not in TRACKS:
            raise ValueError(f"track = {track!r}: allowed values are {list(TRACKS)}")
        if not speed_kmh > 0:
            raise ValueError(f"speed_kmh = {speed_kmh!r}: must be > 0 (a gust is met by a moving train)")
        self.track, self.speed_kmh, self.seed = track, float(speed_kmh), int(seed)
        v = self.speed_kmh / 3.6
        overrides: dict = {"speed_kmh": self.speed_kmh, "n_cars": n_cars, "irregularity": {"psd": "none"},
                           "seed": self.seed}
        base = load_scenario(TRACKS[track])
        settle = max(base.settle_time_s, WIND_SETTLE_S)
        if track != "straight":  # the head car at the middle of the circular arc at the gust's peak
            t = base.track
            self.peak_s_m = t.lead_in_m + t.transition_m + t.arc_m / 2
            overrides["start_position_m"] = self.peak_s_m - v * (settle + GUST_PEAK_TIME_S)
        try:
            sc = load_scenario(TRACKS[track], overrides=overrides)
        except ConfigError as exc:
            raise ValueError(f"speed_kmh = {speed_kmh!r} on {track}: {exc}") from exc
        self.sim = TrainSimulator(sc, vehicle=vehicle, aero=aero if aero is not None else load_aero())
        if track == "straight":
            self.peak_s_m = self.sim.start_s_m + v * (settle + GUST_PEAK_TIME_S)
        a = self.sim.alignment
        i = int(round(self.peak_s_m / a.ds_m))
        heading = math.degrees(math.atan2(a.tangent[i, 1], a.tangent[i, 0]))
        #: The wind blows across the track at the peak, towards the train's ``towards`` side.
        self.toward_deg = heading - 90.0 if towards == "right" else heading + 90.0
        self.sim.set_wind(self.wind(20.0))
        if abs(self.sim.settle_time_s - settle) > 1e-9:
            raise RuntimeError(f"settle time {self.sim.settle_time_s} s, expected {settle} s")

    def wind(self, peak_mps: float) -> WindConfig:
        """The gust of peak ``peak_mps`` (m/s) on its mean ``peak_mps / GUST_FACTOR``."""
        return WindConfig(mean_speed_mps=peak_mps / GUST_FACTOR, toward_deg=self.toward_deg,
                          gust=GustConfig(enabled=True, peak_speed_mps=peak_mps, peak_time_s=GUST_PEAK_TIME_S,
                                          peak_position_m=self.peak_s_m))

    def d2_max(self, peak_mps: float) -> float:
        """The episode's D2 maximum over cars, bogies and time in the gust of peak ``peak_mps``;
        1.0 if the simulation diverges (the train has left the beam)."""
        self.sim.set_wind(self.wind(peak_mps))
        try:
            self.sim.reset(seed=self.seed)
            df = self.sim.run(GUST_PEAK_TIME_S + AFTER_PEAK_S, record_rate_hz=RECORD_RATE_HZ, progress=False)
        except SimulationDiverged:
            return 1.0
        return episode_d2_max(df)


def episode_d2_max(df: pd.DataFrame) -> float:
    """The largest D2 of any car at any time in a recorded run."""
    d = overturning_series(df)
    parsed = {c: parse_overturning_column(c) for c in d.columns}
    cols = [c for c, p in parsed.items() if p is not None and p.coefficient == "d2" and p.bogie is None]
    return float(d[cols].to_numpy().max())


def bisect_limit(d2_of: Callable[[float], float], low_mps: float, high_mps: float, tolerance_mps: float,
                 limit: float = OVERTURNING_LIMIT) -> tuple[float, float, float, float, str, int]:
    """Bisect the wind speed at which ``d2_of`` reaches ``limit`` in [low, high] until the bracket is
    at most ``tolerance_mps`` wide: (low, high, d2 at low, d2 at high, status, runs)."""
    if not 0 < low_mps < high_mps:
        raise ValueError(f"low_mps = {low_mps!r}, high_mps = {high_mps!r}: need 0 < low < high")
    if not tolerance_mps > 0:
        raise ValueError(f"tolerance_mps = {tolerance_mps!r}: must be > 0")
    d_lo, d_hi = d2_of(low_mps), d2_of(high_mps)
    runs = 2
    if d_hi <= limit:
        return low_mps, high_mps, d_lo, d_hi, "above_range", runs
    if d_lo > limit:
        return low_mps, high_mps, d_lo, d_hi, "below_range", runs
    while high_mps - low_mps > tolerance_mps:
        mid = 0.5 * (low_mps + high_mps)
        d = d2_of(mid)
        runs += 1
        if d > limit:
            high_mps, d_hi = mid, d
        else:
            low_mps, d_lo = mid, d
    return low_mps, high_mps, d_lo, d_hi, "found", runs


def curve_point(track: str, speed_kmh: float, low_mps: float, high_mps: float, tolerance_mps: float,
                n_cars: int = 4, seed: int = 0, towards: str = "right") -> CurvePoint:
    """One point of the wind curve (see the module docstring)."""
    runner = GustRunner(track, speed_kmh, n_cars=n_cars, seed=seed, towards=towards)
    lo, hi, d_lo, d_hi, status, runs = bisect_limit(runner.d2_max, low_mps, high_mps, tolerance_mps)
    limit = 0.5 * (lo + hi) if status == "found" else math.nan
    yaw = math.degrees(math.atan2(limit, speed_kmh / 3.6)) if status == "found" else math.nan
    return CurvePoint(track, float(speed_kmh), towards, limit, lo, hi, d_lo, d_hi, status, runs, yaw)


def wind_curve(points: list[tuple[str, float, str]], low_mps: float, high_mps: float, tolerance_mps: float,
               n_cars: int = 4, seed: int = 0, progress: bool = True) -> pd.DataFrame:
    """The wind curve at each (track, speed_kmh, towards) of ``points``, one row each (``CurvePoint``'s fields)."""
    rows = []
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(points), desc="wind curve", unit="point")
    for track, speed, towards in points:
        rows.append(asdict(curve_point(track, speed, low_mps, high_mps, tolerance_mps, n_cars, seed, towards)))
        if bar is not None:
            bar.set_postfix_str(f"{track} {speed:g} km/h {towards}: {rows[-1]['limit_peak_mps']:.1f} m/s")
            bar.update(1)
    if bar is not None:
        bar.close()
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------- the quasi-static check
def steady_wind_d2(speed_mps: float, n_cars: int = 1, speed_kmh: float = 0.0, duration_s: float = 6.0,
                   seed: int = 0) -> float:
    """Simulated D2 maximum of the passive train (smooth straight beam) over the last half of
    ``duration_s`` in a steady side wind of ``speed_mps`` blowing towards its right."""
    sc = load_scenario(TRACKS["straight"], overrides={"speed_kmh": speed_kmh, "n_cars": n_cars, "seed": seed,
                                                      "irregularity": {"psd": "none"}})
    sim = TrainSimulator(sc, wind=WindConfig(mean_speed_mps=speed_mps, toward_deg=-90.0))
    sim.reset(seed=seed)
    df = sim.run(duration_s, record_rate_hz=RECORD_RATE_HZ, progress=False)
    return episode_d2_max(df.iloc[len(df) // 2:].reset_index(drop=True))


@dataclass(frozen=True)
class QuasiStaticBalance:
    """The quasi-static check's result: the limiting steady wind and what carries the wind's load."""

    #: The steady side wind (m/s) on the standing car at which D2 reaches the limit.
    limit_wind_mps: float
    #: Per bogie at that wind: the wind's side force (N) and rolling moment about the beam-top
    #: centreline (N m), the stabilizing tyres' force difference (N) and the largest guide-tyre load change (N).
    side_force_N: float
    roll_moment_Nm: float
    stabilizing_difference_N: float
    guide_change_N: float
    #: Whether the lateral bump stop is closed at the limit.
    bump_stop_closed: bool


def quasi_static_limit_wind_mps(vehicle: VehicleConfig | None = None, aero: AeroConfig | None = None,
                                air_density_kgpm3: float = 1.225, car: str = "head",
                                limit: float = OVERTURNING_LIMIT) -> QuasiStaticBalance:
    """The steady side wind (beta = 90 deg, a standing car) at which D2 reaches ``limit``, by linear
    statics, independent of the simulator (the hand check of the wind curve).

    One bogie carries half the car body. Generalised coordinates: the bogie's and the car body's
    sideways displacement y at beam-top level and roll angle theta (towards the lee, about the beam-top
    centreline), a point at height z moving by y + theta z. Energy terms:

    * guide (2 per side, height z_g) and stabilizing (1 per side, z_s) tyres on the beam's sides: each
      pair, one tyre compressed and one relieved by u = y_b + theta_b z about its pre-load, k u^2;
    * running tyres (4, at +-b): 2 k_r b^2 theta_b^2; they carry no static side force (their
      cornering force needs slip);
    * air springs (2, at +-e, height h_a): lateral k_y (relative sway at h_a)^2, vertical
      k_z e^2 (theta_c - theta_b)^2; the lateral bump stop (gap, k_bs at its height) once closed;
    * gravity: the bogie frame and its tyres roll about the beam's top, -g m h theta_b^2 / 2 each at
      its height h; the car body stands on the air springs, so its vertical position follows them
      (eliminated to second order): -W_c ((h_c - h_a) theta_c^2 + h_a theta_b^2) / 2 with W_c the
      half body's weight, i.e. its CG's shift over the springs and its weight carried at h_a by the
      rolling bogie (the usual quasi-static roll model of a railway car on its secondary suspension);
    * the wind's work F y_c + M theta_c, F = q A C_y(90), M = q A H C_mx(90) per car, halved.

    D2 as ``metrics.safety`` defines it with both stabilizing tyres in contact: F = P_s +- k_s u_s, so
    D2 = k_s |u_s| / P_s; at D2 = 0.8 the stabilizing tyres' force difference is 1.6 P_s. The
    wind is found by bisection on its speed (D2 is piecewise linear in q, the bump stop's kink)."""
    from ..config import load_vehicle

    v = vehicle if vehicle is not None else load_vehicle()
    a = aero if aero is not None else load_aero()
    body = getattr(v.car_body, car)
    table = a.head if car == "head" else a.middle
    ty, bg, sec = v.tyres, v.bogie, v.secondary_suspension
    kg, ks, kr = ty.guide.radial_stiffness_Npm, ty.stabilizing.radial_stiffness_Npm, ty.running.radial_stiffness_Npm
    zg, zs, b = bg.guide_tyre_height_m, bg.stabilizing_tyre_height_m, bg.running_tyre_half_track_m
    k_lat, k_vert = sec.air_spring_stiffness_aw0_Npm[1], sec.air_spring_stiffness_aw0_Npm[2]
    ha, e, hb = sec.air_spring_height_m, sec.air_spring_half_spacing_m, sec.bump_stop_height_m
    g = GRAVITY_MPS2
    mh_bogie = (bg.frame_mass_kg * bg.cg_height_m + 4 * ty.running.mass_kg * ty.running.radius_m
                + 4 * ty.guide.mass_kg * zg + 2 * ty.stabilizing.mass_kg * zs)
    # stiffness in q = (y_b, theta_b, y_c, theta_c); energy = q^T K q / 2
    K = np.zeros((4, 4))
    for k, n, z in ((kg, 2, zg), (ks, 1, zs)):  # n pairs at height z: k u^2 each, u = y_b + theta_b z
        vec = np.array([1.0, z, 0.0, 0.0])
        K += 2 * k * n * np.outer(vec, vec)
    K[1, 1] += 4 * kr * b * b
    rel_a = np.array([-1.0, -ha, 1.0, ha])  # relative sway at the air springs
    K += 2 * k_lat * np.outer(rel_a, rel_a)
    rel_roll = np.array([0.0, -1.0, 0.0, 1.0])
    K += 2 * k_vert * e * e * np.outer(rel_roll, rel_roll)
    w_body = 0.5 * body.mass_aw0_kg * g
    K[1, 1] -= g * mh_bogie + w_body * ha
    K[3, 3] -= w_body * (body.cg_height_aw0_m - ha)
    rel_b = np.array([-1.0, -hb, 1.0, hb])
    area = body.length_over_couplers_m * a.reference_height_m
    cy, cmx = table.side_force[-1], table.roll_moment[-1]

    def state(wind_mps: float) -> tuple[np.ndarray, bool, float, float]:
        q = 0.5 * air_density_kgpm3 * wind_mps**2
        f = np.array([0.0, 0.0, 0.5 * q * area * cy, 0.5 * q * area * a.reference_height_m * cmx])
        x = np.linalg.solve(K, f)
        closed = abs(rel_b @ x) > sec.bump_stop_gap_m
        if closed:  # the stop's force k_bs (d - gap sign d) on the relative sway d at its height
            sign = math.copysign(1.0, rel_b @ x)
            kb = sec.bump_stop_stiffness_Npm * np.outer(rel_b, rel_b)
            x = np.linalg.solve(K + kb, f + sec.bump_stop_stiffness_Npm * sec.bump_stop_gap_m * sign * rel_b)
        return x, bool(closed), float(f[2]), float(f[3])

    def d2(wind_mps: float) -> float:
        x = state(wind_mps)[0]
        return ks * abs(x[0] + x[1] * zs) / ty.stabilizing.preload_N

    lo, hi = 0.1, 200.0
    if d2(hi) < limit:
        raise ValueError(f"the vehicle's D2 stays below {limit} at a {hi} m/s steady wind")
    while hi - lo > 1e-6:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if d2(mid) < limit else (lo, mid)
    x, closed, force, moment = state(hi)
    guide = kg * max(abs(x[0] + x[1] * zg), 0.0)
    return QuasiStaticBalance(hi, force, moment, float(2 * ks * abs(x[0] + x[1] * zs)), float(guide), closed)
