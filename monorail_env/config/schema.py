"""Typed configuration of the vehicle, the track and a scenario (SI units throughout).

The default values live in YAML files under ``configs/`` with a source tag beside each number;
these classes only fix the names, the types and the physically allowed ranges.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from .validation import ConfigError, bounded, field, non_negative, positive, validate

LOAD_CASES = ("AW0", "AW1", "AW2", "AW3")
ISO_CLASSES = ("A", "B", "C", "D", "E")
#: Chongqing Line 3's service maximum (km/h): the highest ``speed_kmh`` the env's kwargs accept.
SERVICE_MAX_SPEED_KMH = 80.0
#: Highest speed a scenario file may ask for (km/h): twice the service maximum covers any stress test.
SCENARIO_MAX_SPEED_KMH = 2 * SERVICE_MAX_SPEED_KMH
#: Smallest beam radius the bogie geometry allows (Chongqing depot minimum, about 50 m [L]).
MIN_CURVE_RADIUS_M = 50.0
#: Largest physics step (s): the four-car model diverges at 1.5 ms with the default stiffnesses
#: (measured, explicit Euler); 1.25 ms is stable.
MAX_SIM_DT_S = 0.00125
#: Trains longer than this are outside what the model was built for (Line 3 runs 4-8 cars).
MAX_CARS = 8
#: Longest run (s): one day of simulated time, far beyond any ride study (and its recording buffers).
MAX_DURATION_S = 86_400.0
#: Longest settle a scenario may ask for (s).
MAX_SCENARIO_SETTLE_S = 600.0
#: The shipped vehicle file that scenarios use unless they name another one.
DEFAULT_VEHICLE = "chongqing_line3"


@dataclass(frozen=True)
class CarBodyVariant:
    """Head or middle car body: the parts that differ between the two."""

    length_over_couplers_m: float = field(meta=positive())
    mass_aw0_kg: float = field(meta=positive())
    inertia_aw0_kgm2: tuple[float, float, float] = field(meta=positive())
    cg_height_aw0_m: float = field(meta=positive())
    seats: int = field(meta=non_negative())
    passengers_aw3: int = field(meta=non_negative())
    floor_length_m: float = field(meta=positive())

    def check(self, path: str) -> None:
        if self.passengers_aw3 < self.seats:
            raise ConfigError(
                f"{path}.passengers_aw3 = {self.passengers_aw3}: must be >= seats ({self.seats})"
            )


@dataclass(frozen=True)
class FlexibleCarBodyConfig:
    """A flexible car body (issue 14's candidate mechanism; docs/fidelity.md, "Flexible car body"):
    each car body as two rigid halves joined at its centre by a stiff translational joint and three
    rotational springs and dampers, set in closed form (``vehicle.flexible``) so that the free body's
    first vertical bending, first torsion and first lateral bending have the given frequencies and
    damping ratios. Off by default: the car body is then one rigid body, exactly as before.

    ``joint_hz`` and ``joint_damping_ratio`` are numerical: the frequency and damping of the two
    halves' relative translation at the joint (a stiff spring standing in for the continuous body),
    high against the ride band and low enough for the explicit 1 ms step. The upper bounds keep
    every joint mode inside the explicit step's stability limit up to the largest step allowed,
    MAX_SIM_DT_S ((omega dt)^2 + 4 zeta omega dt < 4; structural damping is a few per cent anyway).
    """

    enabled: bool = False
    vertical_bending_hz: float = field(10.0, meta=bounded(1.0, 100.0))
    vertical_bending_damping_ratio: float = field(0.02, meta=bounded(0.0, 0.5))
    torsion_hz: float = field(13.0, meta=bounded(1.0, 100.0))
    torsion_damping_ratio: float = field(0.02, meta=bounded(0.0, 0.5))
    lateral_bending_hz: float = field(15.0, meta=bounded(1.0, 100.0))
    lateral_bending_damping_ratio: float = field(0.02, meta=bounded(0.0, 0.5))
    joint_hz: float = field(120.0, meta=bounded(20.0, 150.0))
    joint_damping_ratio: float = field(0.1, meta=bounded(0.0, 0.3))

    def check(self, path: str) -> None:
        for name in ("vertical_bending_hz", "torsion_hz", "lateral_bending_hz"):
            if getattr(self, name) >= self.joint_hz:
                raise ConfigError(f"{path}.{name} = {getattr(self, name)}: must be below joint_hz ({self.joint_hz}), "
                                  "the frequency of the halves' stiff translational joint")


@dataclass(frozen=True)
class CarBodyConfig:
    head: CarBodyVariant
    middle: CarBodyVariant
    bogie_centre_distance_m: float = field(meta=positive())
    floor_height_m: float = field(meta=positive())
    floor_width_m: float = field(meta=positive())
    accelerometer_inboard_m: float = field(meta=non_negative())
    passenger_mass_kg: float = field(meta=positive())
    passenger_cg_above_floor_m: float = field(meta=non_negative())
    aw2_standing_density_ratio: float = field(meta=bounded(0.0, 1.0))
    #: Off unless the vehicle file enables it (a candidate mechanism of issue 14).
    flexible: FlexibleCarBodyConfig = FlexibleCarBodyConfig()

    def check(self, path: str) -> None:
        for name in ("head", "middle"):
            variant: CarBodyVariant = getattr(self, name)
            if self.bogie_centre_distance_m >= variant.length_over_couplers_m:
                raise ConfigError(
                    f"{path}.bogie_centre_distance_m = {self.bogie_centre_distance_m}: must be shorter "
                    f"than the {name} car ({variant.length_over_couplers_m} m)"
                )


@dataclass(frozen=True)
class BogieConfig:
    frame_mass_kg: float = field(meta=positive())
    frame_inertia_kgm2: tuple[float, float, float] = field(meta=positive())
    cg_height_m: float = field(meta=positive())
    running_wheelbase_m: float = field(meta=positive())
    running_tyre_half_track_m: float = field(meta=positive())
    guide_wheelbase_m: float = field(meta=positive())
    guide_tyre_height_m: float = field(meta=bounded(-1.5, 0.0))
    stabilizing_tyre_height_m: float = field(meta=bounded(-1.5, 0.0))

    def check(self, path: str) -> None:
        if self.stabilizing_tyre_height_m >= self.guide_tyre_height_m:
            raise ConfigError(
                f"{path}.stabilizing_tyre_height_m = {self.stabilizing_tyre_height_m}: must be below "
                f"guide_tyre_height_m ({self.guide_tyre_height_m})"
            )


@dataclass(frozen=True)
class TyreConfig:
    radius_m: float = field(meta=positive())
    mass_kg: float = field(meta=positive())
    spin_inertia_kgm2: float = field(meta=positive())
    radial_stiffness_Npm: float = field(meta=positive())
    radial_damping_Nspm: float = field(meta=non_negative())
    preload_N: float = field(meta=non_negative())
    cornering_stiffness_Nprad: float = field(meta=non_negative())
    longitudinal_slip_stiffness_N: float = field(meta=non_negative())
    friction_coefficient: float = field(meta=bounded(0.0, 2.0))
    rolling_resistance_coefficient: float = field(meta=bounded(0.0, 0.1))


@dataclass(frozen=True)
class TyresConfig:
    running: TyreConfig
    guide: TyreConfig
    stabilizing: TyreConfig
    slip_speed_floor_mps: float = field(meta=positive())


@dataclass(frozen=True)
class SecondarySuspensionConfig:
    air_spring_half_spacing_m: float = field(meta=positive())
    air_spring_height_m: float = field(meta=positive())
    air_spring_stiffness_aw0_Npm: tuple[float, float, float] = field(meta=positive())
    air_spring_damping_Nspm: tuple[float, float, float] = field(meta=non_negative())
    air_spring_load_levelling: bool = field()  # a field() call, as its neighbours: no default
    vertical_damper_half_spacing_m: float = field(meta=positive())
    vertical_damper_height_m: float = field(meta=positive())
    vertical_damper_damping_Nspm: float = field(meta=non_negative())
    vertical_damper_blowoff_force_N: float = field(meta=positive())
    lateral_damper_height_m: float = field(meta=positive())
    lateral_damper_damping_Nspm: float = field(meta=non_negative())
    lateral_damper_blowoff_force_N: float = field(meta=positive())
    damper_post_blowoff_ratio: float = field(meta=bounded(0.0, 1.0))
    bump_stop_gap_m: float = field(meta=non_negative())
    bump_stop_stiffness_Npm: float = field(meta=non_negative())
    bump_stop_height_m: float = field(meta=positive())
    traction_link_stiffness_Npm: float = field(meta=positive())
    traction_link_damping_Nspm: float = field(meta=non_negative())
    traction_link_height_m: float = field(meta=positive())


@dataclass(frozen=True)
class CouplerConfig:
    pivot_inset_m: float = field(meta=positive())
    height_m: float = field(meta=positive())
    bar_mass_kg: float = field(meta=positive())
    bar_inertia_kgm2: tuple[float, float, float] = field(meta=positive())
    clearance_m: float = field(meta=non_negative())
    first_slope_Npm: float = field(meta=positive())
    knee_deflection_m: float = field(meta=positive())
    second_slope_Npm: float = field(meta=positive())
    draft_gear_damping_Nspm: float = field(meta=non_negative())
    joint_translational_stiffness_Npm: float = field(meta=positive())
    joint_translational_damping_Nspm: float = field(meta=non_negative())
    #: Rubber-joint rotational stiffness, one number for every axis or [torsion (about the bar),
    #: pitch (vertical bending), yaw (horizontal bending)], at each end of the bar.
    joint_rotational_stiffness_Nmprad: float | tuple[float, float, float] = field(meta=non_negative())
    joint_rotational_damping_Nmsprad: float | tuple[float, float, float] = field(meta=non_negative())
    #: How the joints' rotational springs and dampers are stepped: "explicit" (each joint's torque
    #: from the state at the start of the step, as until 0.5.0), "implicit" (each bar's two joints
    #: together, backward Euler in the bar's rotation: stable at any stiffness at the 1 ms step;
    #: physics.kernel._implicit_bar_joints), or "auto" (implicit on each bar axis where the explicit
    #: step would be unstable, explicit elsewhere; docs/fidelity.md §2.2).
    joint_rotation_update: str = field("explicit", meta={"choices": {"explicit", "implicit", "auto"}})

    def per_axis(self, name: str) -> tuple[float, float, float]:
        """A rotational joint value as (torsion, pitch, yaw)."""
        value = getattr(self, name)
        return tuple(value) if isinstance(value, tuple) else (value, value, value)

    def check(self, path: str) -> None:
        if self.knee_deflection_m <= self.clearance_m:
            raise ConfigError(
                f"{path}.knee_deflection_m = {self.knee_deflection_m}: must exceed clearance_m "
                f"({self.clearance_m})"
            )


#: Most harmonics of radial run-out a tyre may have (the force kernel's table has this many columns).
MAX_RUNOUT_HARMONICS = 4
#: Largest run-out harmonic amplitude a vehicle file may set (m): far beyond any serviceable tyre
#: (service limits are about 1.5 mm peak to peak, docs/parameters.md §2.3), so that a unit slip
#: (mm for m) is refused.
MAX_RUNOUT_AMPLITUDE_M = 0.01


@dataclass(frozen=True)
class TyreNonuniformityConfig:
    """Radial run-out of the tyres (issue 14's "tyre non-uniformity"; docs/fidelity.md §6): per tyre
    kind, the amplitude (m) of each harmonic h = 1, 2, ... of the tyre's radius over one revolution,
    e(theta) = sum_h a_h cos(h theta + phi_h), theta = distance rolled / rolling radius, so the
    radial force varies by about k_radial e at the rotation frequency v / (2 pi R_roll) and its
    harmonics. Every tyre gets its own phase per harmonic, drawn from the scenario's seed
    (``TrainSimulator.reset``). An empty list means a perfectly round tyre (the default: off).
    """

    running_runout_harmonics_m: tuple[float, ...] = field((), meta=bounded(0.0, MAX_RUNOUT_AMPLITUDE_M))
    guide_runout_harmonics_m: tuple[float, ...] = field((), meta=bounded(0.0, MAX_RUNOUT_AMPLITUDE_M))
    stabilizing_runout_harmonics_m: tuple[float, ...] = field((), meta=bounded(0.0, MAX_RUNOUT_AMPLITUDE_M))

    def check(self, path: str) -> None:
        prefix = f"{path}." if path else ""
        for kind in ("running", "guide", "stabilizing"):
            name = f"{kind}_runout_harmonics_m"
            value = getattr(self, name)
            if len(value) > MAX_RUNOUT_HARMONICS:
                raise ConfigError(f"{prefix}{name} = {list(value)}: at most {MAX_RUNOUT_HARMONICS} harmonics "
                                  "(amplitudes of harmonics 1, 2, ... in m)")

    def harmonics_m(self, kind: str) -> tuple[float, ...]:
        """The run-out amplitudes (m) of a tyre kind: "running", "guide" or "stabilizing"."""
        if kind not in ("running", "guide", "stabilizing"):
            raise ValueError(f"kind = {kind!r}: allowed values are ['guide', 'running', 'stabilizing']")
        return tuple(getattr(self, f"{kind}_runout_harmonics_m"))

    @property
    def enabled(self) -> bool:
        return any(a > 0.0 for k in ("running", "guide", "stabilizing") for a in self.harmonics_m(k))


@dataclass(frozen=True)
class InterCarDamperConfig:
    """Inter-car (anti-)yaw dampers: a pair of longitudinal dampers between the facing ends of each
    two neighbouring car bodies, at lateral offsets +-half_spacing_m, so that a relative yaw rate
    between the bodies strokes them by -+y times that rate (a yaw damping of 2 c y^2 per coupler),
    while the quasi-static curving angle, held still, gives no force. Passive hydraulic dampers
    (the kernel's damper law: linear to the blow-off force, then the post-blow-off slope); never a
    semi-active slot. ``damping_Nspm = 0`` means absent: no rows in the kernel's tables.

    ``lateral_damping_Nspm`` adds, per coupler, one lateral damper between the same facing ends on
    the centre line (relative lateral "shear" of the two car ends, which the coupler bar with soft
    rubber joints leaves free); 0 means absent. Both kinds share the height and the blow-off law.
    """

    damping_Nspm: float = field(0.0, meta=non_negative())
    lateral_damping_Nspm: float = field(0.0, meta=non_negative())
    #: Lateral offset of each damper from the car's centre line (m); the car body is 2.98 m wide.
    half_spacing_m: float = field(1.1, meta=bounded(0.0, 1.49, lo_open=True))
    #: Height above the beam top (m).
    height_m: float = field(1.05, meta=positive())
    #: Relief-valve force (N); None: linear at every velocity.
    blowoff_force_N: float | None = field(None, meta=positive())
    post_blowoff_ratio: float = field(0.1, meta=bounded(0.0, 1.0))

    @property
    def enabled(self) -> bool:
        return self.damping_Nspm > 0.0 or self.lateral_damping_Nspm > 0.0


@dataclass(frozen=True)
class MRDamperConfig:
    """Bingham MR damper with a smooth sign: |F| = c0(I)|v| + f_c(I) tanh(|v|/v0), current lagged."""

    viscous_off_Nspm: float = field(meta=non_negative())
    viscous_on_Nspm: float = field(meta=non_negative())
    yield_force_off_N: float = field(meta=non_negative())
    yield_force_max_N: float = field(meta=positive())
    current_scale_A: float = field(meta=positive())
    max_current_A: float = field(meta=positive())
    smoothing_velocity_mps: float = field(meta=positive())
    lag_time_constant_s: float = field(meta=positive())

    def check(self, path: str) -> None:
        if self.viscous_on_Nspm < self.viscous_off_Nspm:
            raise ConfigError(f"{path}.viscous_on_Nspm = {self.viscous_on_Nspm}: must be >= viscous_off_Nspm")
        if self.yield_force_max_N < self.yield_force_off_N:
            raise ConfigError(f"{path}.yield_force_max_N = {self.yield_force_max_N}: must be >= yield_force_off_N")


@dataclass(frozen=True)
class MRDampersConfig:
    lateral: MRDamperConfig
    vertical: MRDamperConfig


@dataclass(frozen=True)
class ActuatorConfig:
    """The force actuator of the fully active mode (``action_mode="active"``, issue 29 §2) in one damper
    slot: a force limit, a stroke limit (from the static length), a first-order bandwidth, one
    efficiency for motoring and for regeneration, and whether it sits in parallel with the passive
    hydraulic damper (True) or replaces it (False: it then carries the damper's force too)."""

    force_limit_N: float = field(1.0e4, meta=positive())
    stroke_limit_m: float = field(0.03, meta=positive())
    bandwidth_Hz: float = field(10.0, meta=positive())
    efficiency: float = field(0.8, meta=bounded(0.0, 1.0, lo_open=True))
    parallel_to_passive_damper: bool = True

    @property
    def lag_time_constant_s(self) -> float:
        """The first-order lag's time constant, 1 / (2 pi bandwidth) (s)."""
        return 1.0 / (2.0 * math.pi * self.bandwidth_Hz)


@dataclass(frozen=True)
class ActuatorsConfig:
    """The actuators of the lateral and the vertical damper slots (defaults: the shipped vehicle's)."""

    lateral: ActuatorConfig = ActuatorConfig()
    vertical: ActuatorConfig = ActuatorConfig(force_limit_N=8.0e3, stroke_limit_m=0.04)


@dataclass(frozen=True)
class TractionConfig:
    speed_gain_Nspm: float = field(meta=non_negative())
    integral_gain_Npm: float = field(meta=non_negative())
    max_tractive_force_per_car_N: float = field(meta=positive())


@dataclass(frozen=True)
class VehicleConfig:
    """One car type (head and middle variants) with its bogies, tyres, suspension and couplers."""

    car_body: CarBodyConfig
    bogie: BogieConfig
    tyres: TyresConfig
    secondary_suspension: SecondarySuspensionConfig
    coupler: CouplerConfig
    traction: TractionConfig
    mr_damper: MRDampersConfig
    #: Off unless the vehicle file sets a damping (an option of issue 14; docs/fidelity.md §2.1).
    inter_car_damper: InterCarDamperConfig = InterCarDamperConfig()
    #: Perfectly round tyres unless the vehicle file sets run-out (an option of issue 14; docs/fidelity.md §6).
    tyre_nonuniformity: TyreNonuniformityConfig = TyreNonuniformityConfig()
    #: The force actuators of ``action_mode="active"`` (issue 29 §2; unused by the other modes).
    actuator: ActuatorsConfig = ActuatorsConfig()


@dataclass(frozen=True)
class TrackConfig:
    """Beam alignment (straight, or transition - circular curve - transition) and cross-section."""

    layout: Literal["straight", "curve"] = "straight"
    length_m: float = field(3000.0, meta=positive())
    lead_in_m: float = field(150.0, meta=non_negative())
    transition_m: float = field(40.0, meta=positive())
    radius_m: float = field(100.0, meta=bounded(MIN_CURVE_RADIUS_M, 1.0e5))
    arc_m: float = field(120.0, meta=positive())
    lead_out_m: float = field(150.0, meta=non_negative())
    cant_rad: float = field(0.0599, meta=bounded(0.0, 0.15))
    direction: Literal["left", "right"] = "left"
    grade: float = field(0.0, meta=bounded(-0.1, 0.1))
    beam_width_m: float = field(0.85, meta=positive())
    beam_height_m: float = field(1.5, meta=positive())
    sample_spacing_m: float = field(0.25, meta=bounded(0.0, 1.0, lo_open=True))


@dataclass(frozen=True)
class DeterministicInputConfig:
    """Deterministic beam inputs, added on top of the random irregularity (all off by default)."""

    bump_height_m: float = field(0.0, meta=bounded(-0.05, 0.05))
    bump_length_m: float = field(2.0, meta=positive())
    bump_position_m: float = field(0.0, meta=non_negative())
    sine_amplitude_m: float = field(0.0, meta=bounded(0.0, 0.05))
    sine_wavelength_m: float = field(10.0, meta=positive())
    joint_step_m: float = field(0.0, meta=bounded(0.0, 0.02))
    #: Span length (m): the spacing of the finger-plate joints, also the period of the joint steps,
    #: dips and span camber. 22 m: the standard PC track-beam span (docs/parameters.md §2.3) [L].
    joint_spacing_m: float = field(22.0, meta=positive())
    #: Finger-plate joints as a (1 - cos) dip of the running surfaces at every joint, this deep (m)
    #: and joint_dip_length_m long, centred on the joint (issue 14; docs/fidelity.md §6). 0 = off.
    joint_dip_depth_m: float = field(0.0, meta=bounded(0.0, 0.02))
    #: Length of each joint dip along the beam (m): the finger plate and the gap the tyre bridges [E].
    joint_dip_length_m: float = field(0.3, meta=positive())
    #: The same dip on the four side faces, each face receding (the beam narrowing) by this much (m). 0 = off.
    joint_side_dip_depth_m: float = field(0.0, meta=bounded(0.0, 0.02))
    #: Span-periodic residual camber of the running surfaces (m, + up = pre-camber exceeding the dead-
    #: load deflection, - = sag): the height at mid-span over the joints, shaped by span_camber_shape.
    #: 0 = off.
    span_camber_m: float = field(0.0, meta=bounded(-0.05, 0.05))
    span_camber_shape: str = field("half_sine", meta={"choices": {"half_sine", "parabola"}})

    def check(self, path: str) -> None:
        prefix = f"{path}." if path else ""
        if self.joint_dip_length_m >= self.joint_spacing_m:
            raise ConfigError(f"{prefix}joint_dip_length_m = {self.joint_dip_length_m}: must be shorter than "
                              f"joint_spacing_m ({self.joint_spacing_m} m), the span")


PSD_FORMS = ("iso8608", "fitted", "none")


@dataclass(frozen=True)
class IrregularityConfig:
    """Random beam roughness (ISO 8608 class or the fitted monorail form) and its synthesis band.

    The one description of the roughness: the scenario's ``irregularity:`` block and the argument
    of ``track.generate_beam_profiles`` (``track.IrregularitySpec`` is this class). Checked when
    built, so a direct construction is refused as a YAML file would be; [E] values are
    parameters.md §2.1 estimates.
    """

    #: Running-surface PSD: ISO 8608 (class or gd_n0_m3), the fitted alpha/(beta^2 + n^2)^(exponent/2)
    #: form, or none (a smooth beam; the deterministic inputs still apply).
    psd: Literal["iso8608", "fitted", "none"] = "iso8608"
    track_class: str | None = field("A", meta={"choices": set(ISO_CLASSES)})
    #: Overrides the class value of Gd(n0) [m³] when set.
    gd_n0_m3: float | None = field(None, meta=positive())
    alpha: float = field(2.0e-7, meta=positive())
    beta_cyc_per_m: float = field(0.05, meta=positive())
    exponent: float = field(2.0, meta=bounded(1.0, 3.0))
    #: Common-profile fraction of the running-line PSD: "common profile plus an independent part
    #: of about 20 %" [E]. The left/right MSC is its square.
    vertical_coherence: float = field(0.8, meta=bounded(0.0, 1.0))
    #: Alignment PSD / vertical PSD: α_lat ≈ 0.5 α_vert [E].
    lateral_scale: float = field(0.5, meta=non_negative())
    #: Beam-width variation amplitude / alignment amplitude, 10 % (PSD factor 0.01) [E].
    width_variation_scale: float = field(0.1, meta=non_negative())
    #: Synthesis band [m] (the monorail literature's is 1-80 m [E]).
    wavelength_min_m: float = field(0.3, meta=positive())
    wavelength_max_m: float = field(80.0, meta=positive())
    #: Raised-cosine fade-in of the roughness over the first metres the train runs, so that its
    #: start transient is small (the kernel fades over distance run; generate_beam_profiles alone
    #: fades the beam's first metres).
    fade_in_length_m: float = field(20.0, meta=non_negative())
    #: Moving-average length [m] over the tyre contact patch; 0 = off.
    envelope_length_m: float = field(0.2, meta=non_negative())
    sample_spacing_m: float = field(0.05, meta=bounded(0.0, 0.5, lo_open=True))
    deterministic: DeterministicInputConfig = DeterministicInputConfig()

    def __post_init__(self) -> None:
        validate(self)  # from_dict puts the dotted path in front of what this raises

    def check(self, path: str) -> None:
        prefix = f"{path}." if path else ""
        if self.psd not in PSD_FORMS:
            raise ConfigError(f"{prefix}psd = {self.psd!r}: allowed values are {list(PSD_FORMS)}")
        if self.wavelength_max_m <= self.wavelength_min_m:
            raise ConfigError(
                f"{prefix}wavelength_max_m = {self.wavelength_max_m}: must exceed wavelength_min_m "
                f"({self.wavelength_min_m})"
            )
        if self.psd != "none" and self.wavelength_min_m < 2.0 * self.sample_spacing_m:
            raise ConfigError(
                f"{prefix}wavelength_min_m = {self.wavelength_min_m}: must be >= 2 sample_spacing_m = "
                f"{2.0 * self.sample_spacing_m} m (the Nyquist limit of the sampled profile)"
            )
        if self.psd == "iso8608" and self.track_class is None and self.gd_n0_m3 is None:
            raise ConfigError(f"{prefix}track_class = None: iso8608 needs a class A-E or gd_n0_m3")


@dataclass(frozen=True)
class ScenarioConfig:
    """What to run: train length, speed, load, track, irregularity and the integration settings."""

    n_cars: int = field(4, meta=bounded(1, MAX_CARS))
    #: The vehicle: a file name in the shipped ``configs/vehicle/`` (without ``.yaml``) or a YAML path.
    vehicle: str = field(DEFAULT_VEHICLE)
    speed_kmh: float = field(80.0, meta=bounded(0.0, SCENARIO_MAX_SPEED_KMH))
    load_case: str = field("AW0", meta={"choices": set(LOAD_CASES)})
    sim_dt_s: float = field(0.001, meta=bounded(0.0, MAX_SIM_DT_S, lo_open=True))
    duration_s: float = field(20.0, meta=bounded(0.0, MAX_DURATION_S, lo_open=True))
    settle_time_s: float = field(2.0, meta=bounded(0.0, MAX_SCENARIO_SETTLE_S))
    record_rate_hz: float = field(500.0, meta=positive())
    seed: int | None = field(0, meta=non_negative())
    #: Where the head car's CoM starts along the beam (m); None: just far enough for the tail car.
    #: Set it to run a single car over the same stretch of beam as a train's head car.
    start_position_m: float | None = field(None, meta=non_negative())
    #: Where the tyres' spin is integrated: "kernel" (the force kernel; MuJoCo steps the 16-body
    #: skeleton) or "mujoco" (each tyre a body on a hinge, the formulation of 0.2.0). Same DOF.
    tyre_spin: str = field("kernel", meta={"choices": {"kernel", "mujoco"}})
    track: TrackConfig = TrackConfig()
    irregularity: IrregularityConfig = IrregularityConfig()

    def check(self, path: str) -> None:
        if self.record_rate_hz * self.sim_dt_s > 1.0 + 1e-9:
            raise ConfigError(
                f"{path}.record_rate_hz = {self.record_rate_hz}: must be <= 1/sim_dt_s "
                f"({1.0 / self.sim_dt_s:g} Hz)"
            )
        ratio = 1.0 / (self.record_rate_hz * self.sim_dt_s)
        if abs(ratio - round(ratio)) > 1e-6:
            raise ConfigError(
                f"{path}.record_rate_hz = {self.record_rate_hz}: 1/(record_rate_hz*sim_dt_s) must be "
                f"a whole number of physics steps (got {ratio:g})"
            )

    @property
    def speed_mps(self) -> float:
        return self.speed_kmh / 3.6
