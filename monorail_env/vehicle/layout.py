"""Geometry and mass properties of an N-car train, derived from the vehicle configuration.

Everything here is plain numbers in a car-local frame at static equilibrium on a straight beam
(x forward, y left, z up from the beam top); the MJCF builder and the force-element tables are
both generated from this one description so they cannot disagree.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..config.schema import LOAD_CASES, VehicleConfig
from ..names import BOGIES, TYRE_KINDS, TYRE_LABELS, bogie_name, car_name, coupler_name, tyre_name

GRAVITY_MPS2 = 9.81
#: Tyre kinds, also the integer codes used by the force kernel.
RUNNING, GUIDE, STABILIZING = 0, 1, 2
TYRE_KIND_NAMES = TYRE_KINDS  # names.TYRE_KINDS, in the codes' order
#: Beam-profile columns (see track.irregularity.BeamProfiles.as_array).
PROFILE_RUNNING_LEFT, PROFILE_RUNNING_RIGHT = 0, 1
PROFILE_GUIDE_LEFT, PROFILE_GUIDE_RIGHT = 2, 3
PROFILE_STAB_LEFT, PROFILE_STAB_RIGHT = 4, 5
BOGIE_NAMES = BOGIES
_SIDE_PROFILE_COLUMN = {
    (GUIDE, 1): PROFILE_GUIDE_LEFT, (GUIDE, -1): PROFILE_GUIDE_RIGHT,
    (STABILIZING, 1): PROFILE_STAB_LEFT, (STABILIZING, -1): PROFILE_STAB_RIGHT,
}


@dataclass(frozen=True)
class TyreLayout:
    name: str  # e.g. "car0_front_bogie_running_fl"
    label: str  # fl, fr, rl, rr, l, r
    kind: int
    side: int  # +1 left, -1 right
    profile_column: int
    position_in_bogie_m: tuple[float, float, float]  # tyre centre relative to the bogie CG
    radius_m: float
    mass_kg: float
    spin_inertia_kgm2: float
    static_load_N: float
    stiffness_Npm: float

    @property
    def spin_axis_in_bogie(self) -> tuple[float, float, float]:
        """Running tyres spin about the bogie's y axis, guide and stabilizing tyres about its z axis."""
        return (0.0, 1.0, 0.0) if self.kind == RUNNING else (0.0, 0.0, 1.0)

    @property
    def rolling_radius_m(self) -> float:
        """Radius at the static load (the slip law's effective rolling radius)."""
        return self.radius_m - self.static_load_N / self.stiffness_Npm


@dataclass(frozen=True)
class BogieLayout:
    name: str
    x_in_car_m: float  # bogie centre relative to the car-body CG, along the car
    z_m: float  # CG height above the beam top at static equilibrium
    mass_kg: float  # frame only; tyres are separate bodies
    inertia_kgm2: tuple[float, float, float]
    tyres: tuple[TyreLayout, ...]


@dataclass(frozen=True)
class CarLayout:
    index: int
    variant: str  # "head" or "middle"
    name: str
    s_offset_m: float  # car-body CG behind the head car's CG, along the track
    length_m: float
    passengers: int
    body_mass_kg: float  # body plus passengers
    body_inertia_kgm2: tuple[float, float, float]
    body_z_m: float  # CG height above the beam top at static equilibrium
    floor_z_m: float
    sink_m: float  # static running-tyre deflection: how far the whole car sits below its design height
    bogies: tuple[BogieLayout, ...]

    @property
    def total_mass_kg(self) -> float:
        return self.body_mass_kg + sum(
            b.mass_kg + sum(t.mass_kg for t in b.tyres) for b in self.bogies
        )


@dataclass(frozen=True)
class CouplerLayout:
    index: int
    name: str
    front_car: int
    rear_car: int
    front_pivot_in_car_m: tuple[float, float, float]  # on the front car, relative to its CG
    rear_pivot_in_car_m: tuple[float, float, float]  # on the rear car, relative to its CG
    s_offset_m: float  # bar centre behind the head car's CG
    z_m: float
    length_m: float
    mass_kg: float
    inertia_kgm2: tuple[float, float, float]


@dataclass(frozen=True)
class TrainLayout:
    vehicle: VehicleConfig
    n_cars: int
    load_case: str
    cars: tuple[CarLayout, ...]
    couplers: tuple[CouplerLayout, ...]
    air_spring_stiffness_Npm: tuple[tuple[float, float, float], ...] = field(default=())

    @property
    def total_mass_kg(self) -> float:
        return sum(c.total_mass_kg for c in self.cars) + sum(k.mass_kg for k in self.couplers)

    @property
    def length_m(self) -> float:
        return sum(c.length_m for c in self.cars)

    @property
    def n_tyres(self) -> int:
        return sum(len(b.tyres) for c in self.cars for b in c.bogies)


def passenger_count(variant_seats: int, variant_aw3: int, load_case: str, aw2_ratio: float) -> int:
    """Passengers for a load case: AW0 empty, AW1 seated, AW2 seated + part of the standees, AW3 crush."""
    if load_case not in LOAD_CASES:
        raise ValueError(f"load_case = {load_case!r}: allowed values are {list(LOAD_CASES)}")
    standees = variant_aw3 - variant_seats
    return {
        "AW0": 0,
        "AW1": variant_seats,
        "AW2": variant_seats + round(aw2_ratio * standees),
        "AW3": variant_aw3,
    }[load_case]


def loaded_body(
    mass_kg: float, inertia: tuple[float, float, float], cg_z_m: float, n_pass: int,
    passenger_mass_kg: float, passenger_z_m: float, floor_length_m: float, floor_width_m: float,
) -> tuple[float, tuple[float, float, float], float]:
    """Mass, inertia about the combined CG, and CG height of a body carrying a uniform passenger load.

    Passengers are a uniform slab over the floor rectangle at ``passenger_z_m`` (parallel-axis theorem).
    """
    m_p = n_pass * passenger_mass_kg
    m = mass_kg + m_p
    z = (mass_kg * cg_z_m + m_p * passenger_z_m) / m
    dz_b, dz_p = cg_z_m - z, passenger_z_m - z
    ixx = inertia[0] + mass_kg * dz_b**2 + m_p * (floor_width_m**2 / 12 + dz_p**2)
    iyy = inertia[1] + mass_kg * dz_b**2 + m_p * (floor_length_m**2 / 12 + dz_p**2)
    izz = inertia[2] + m_p * (floor_length_m**2 + floor_width_m**2) / 12
    return m, (ixx, iyy, izz), z


def build_layout(
    vehicle: VehicleConfig, n_cars: int, load_case: str = "AW0", beam_width_m: float = 0.85
) -> TrainLayout:
    """Lay out ``n_cars`` cars (head and tail cars use the head variant) with static tyre loads."""
    if not isinstance(n_cars, int) or n_cars < 1:
        raise ValueError(f"n_cars = {n_cars!r}: must be an integer >= 1")
    cb, bg, ty, sec, cp = (
        vehicle.car_body, vehicle.bogie, vehicle.tyres, vehicle.secondary_suspension, vehicle.coupler,
    )
    g = GRAVITY_MPS2
    variants = ["head" if c in (0, n_cars - 1) else "middle" for c in range(n_cars)]
    lengths = [getattr(cb, v).length_over_couplers_m for v in variants]
    half_b = cb.bogie_centre_distance_m / 2
    tyre_mass_per_bogie = 4 * ty.running.mass_kg + 4 * ty.guide.mass_kg + 2 * ty.stabilizing.mass_kg
    bogie_total = bg.frame_mass_kg + tyre_mass_per_bogie

    cars: list[CarLayout] = []
    air_k: list[tuple[float, float, float]] = []
    s_offset = 0.0
    for c, variant_name in enumerate(variants):
        if c > 0:
            s_offset += (lengths[c - 1] + lengths[c]) / 2
        var = getattr(cb, variant_name)
        n_pass = passenger_count(var.seats, var.passengers_aw3, load_case, cb.aw2_standing_density_ratio)
        m_body, inertia, z_cg = loaded_body(
            var.mass_aw0_kg, var.inertia_aw0_kgm2, var.cg_height_aw0_m, n_pass, cb.passenger_mass_kg,
            cb.floor_height_m + cb.passenger_cg_above_floor_m, var.floor_length_m, cb.floor_width_m,
        )
        # Couplers hang half their bar weight on each car end; the static tyre loads include it.
        n_couplers_on_car = (c > 0) + (c < n_cars - 1)
        coupler_share_N = n_couplers_on_car * cp.bar_mass_kg * g / 2
        run_load = (m_body * g / 2 + bogie_total * g + coupler_share_N / 2) / 4
        deflection = run_load / ty.running.radial_stiffness_Npm
        bogie_z = bg.cg_height_m - deflection
        if sec.air_spring_load_levelling:
            scale = m_body / var.mass_aw0_kg
        else:
            scale = 1.0
        kx, ky, kz = sec.air_spring_stiffness_aw0_Npm
        air_k.append((kx, ky, kz * scale))

        bogies = []
        for b, bname in enumerate(BOGIE_NAMES):
            x_b = half_b if b == 0 else -half_b
            prefix = bogie_name(c, bname)
            tyres: list[TyreLayout] = []
            zr = ty.running.radius_m - bg.cg_height_m  # tyre centre above the bogie CG (undeflected)
            for lab, dx, side in zip(TYRE_LABELS["running"], (1, 1, -1, -1), (1, -1, 1, -1), strict=True):
                tyres.append(TyreLayout(
                    tyre_name(c, bname, "running", lab), lab, RUNNING, side,
                    PROFILE_RUNNING_LEFT if side > 0 else PROFILE_RUNNING_RIGHT,
                    (dx * bg.running_wheelbase_m / 2, side * bg.running_tyre_half_track_m, zr),
                    ty.running.radius_m, ty.running.mass_kg, ty.running.spin_inertia_kgm2, run_load,
                    ty.running.radial_stiffness_Npm,
                ))
            half_w = beam_width_m / 2
            side_tyres = (
                (GUIDE, ty.guide, TYRE_LABELS["guide"], bg.guide_tyre_height_m, (1, 1, -1, -1)),
                (STABILIZING, ty.stabilizing, TYRE_LABELS["stabilizing"], bg.stabilizing_tyre_height_m, (0, 0)),
            )
            for kind, tc, labels, z_t, dxs in side_tyres:
                pre = tc.preload_N / tc.radial_stiffness_Npm
                for lab, dx in zip(labels, dxs, strict=True):
                    side = 1 if lab.endswith("l") else -1
                    tyres.append(TyreLayout(
                        tyre_name(c, bname, TYRE_KINDS[kind], lab), lab, kind, side,
                        _SIDE_PROFILE_COLUMN[(kind, side)],
                        (dx * bg.guide_wheelbase_m / 2, side * (half_w + tc.radius_m - pre),
                         z_t - bg.cg_height_m),
                        tc.radius_m, tc.mass_kg, tc.spin_inertia_kgm2, tc.preload_N, tc.radial_stiffness_Npm,
                    ))
            bogies.append(BogieLayout(
                prefix, x_b, bogie_z, bg.frame_mass_kg, bg.frame_inertia_kgm2, tuple(tyres),
            ))
        cars.append(CarLayout(
            c, variant_name, car_name(c), s_offset, lengths[c], n_pass, m_body, inertia,
            z_cg - deflection, cb.floor_height_m - deflection, deflection, tuple(bogies),
        ))

    couplers = []
    for k in range(n_cars - 1):
        front, rear = cars[k], cars[k + 1]
        # Pivots sit at the coupler height of the unloaded-tyre design; the bar sinks with the cars.
        pivot_f = (-(front.length_m / 2 - cp.pivot_inset_m), 0.0, cp.height_m - front.body_z_m - front.sink_m)
        pivot_r = (rear.length_m / 2 - cp.pivot_inset_m, 0.0, cp.height_m - rear.body_z_m - rear.sink_m)
        s_bar = front.s_offset_m + front.length_m / 2  # the joint between the two cars' over-coupler ends
        couplers.append(CouplerLayout(
            k, coupler_name(k), k, k + 1, pivot_f, pivot_r, s_bar,
            cp.height_m - (front.sink_m + rear.sink_m) / 2, 2 * cp.pivot_inset_m,
            cp.bar_mass_kg, cp.bar_inertia_kgm2,
        ))
    return TrainLayout(vehicle, n_cars, load_case, tuple(cars), tuple(couplers), tuple(air_k))
