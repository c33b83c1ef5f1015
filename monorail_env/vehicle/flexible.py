"""The flexible car body option (``car_body.flexible``): two rigid halves and their joint, in closed form.

A car body of mass m and inertia (I_xx, I_yy, I_zz) about its centre of mass is split at its centre
into two equal halves, each a uniform beam's half: mass m/2 with its centre of mass d = L/4 from the
car's centre (L the length over couplers) and inertia about it (I_xx/2, I_yy/2 - m d^2/2,
I_zz/2 - m d^2/2), so that the two together have the rigid body's mass, centre of mass and inertia.
Both halves keep the car's centre as their body-frame origin (every attachment point keeps its
coordinates); the joint between them sits there.

In the free body's antisymmetric modes the halves turn by +theta and -theta about their own centres
of mass, which stay still, and the joint point moves alike on both, so the translational joint is
not strained: I_h theta'' + c (2 theta') + k (2 theta) = 0 per axis, i.e.

    k = omega^2 I_h / 2,    c = zeta omega I_h

with I_h the half's inertia about that axis: x for the first torsion, y for the first vertical
bending, z for the first lateral bending. The joint's translational springs are a numerical stand-in
for the continuous body, set per axis on the reduced mass of the halves' relative translation there
(``joint_reduced_masses_kg``) from ``joint_hz`` and ``joint_damping_ratio``. The two-half body's
bending mode has its nodes at L/4 from the centre, a free-free uniform beam's first bending at
0.276 L (the bogie centres, at 0.33 L, are outside both).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..config import ConfigError
from ..config.schema import FlexibleCarBodyConfig
from ..names import REAR_HALF_SUFFIX as REAR_HALF_SUFFIX  # re-exported: declared in names
from .layout import CarLayout

#: Axes of the joint's rotational springs, in order: the half's x, y and z.
JOINT_AXES = ("torsion", "vertical_bending", "lateral_bending")


@dataclass(frozen=True)
class FlexibleBody:
    """The two halves of one car body and the springs and dampers of their joint (SI units)."""

    half_mass_kg: float
    half_com_offset_m: float  # d: each half's centre of mass from the car's centre, along x
    half_inertia_kgm2: tuple[float, float, float]  # about the half's own centre of mass
    rotational_stiffness_Nmprad: tuple[float, float, float]  # x torsion, y vertical, z lateral bending
    rotational_damping_Nmsprad: tuple[float, float, float]
    joint_stiffness_Npm: tuple[float, float, float]  # along x, y, z: each relative translation at joint_hz
    joint_damping_Nspm: tuple[float, float, float]


def target_frequencies_hz(flex: FlexibleCarBodyConfig) -> tuple[float, float, float]:
    """(torsion, vertical bending, lateral bending) target frequencies, in the joint's axis order."""
    return flex.torsion_hz, flex.vertical_bending_hz, flex.lateral_bending_hz


def target_damping_ratios(flex: FlexibleCarBodyConfig) -> tuple[float, float, float]:
    return flex.torsion_damping_ratio, flex.vertical_bending_damping_ratio, flex.lateral_bending_damping_ratio


def flexible_body(car: CarLayout, flex: FlexibleCarBodyConfig) -> FlexibleBody:
    """The halves and joint of ``car``'s body (see the module docstring for the closed forms)."""
    m_h = car.body_mass_kg / 2
    d = car.length_m / 4
    ixx, iyy, izz = car.body_inertia_kgm2
    inertia = (ixx / 2, iyy / 2 - m_h * d**2, izz / 2 - m_h * d**2)
    for axis, value, whole in (("pitch", inertia[1], iyy), ("yaw", inertia[2], izz)):
        if not value > 0.0:
            raise ConfigError(
                f"car_body.flexible.enabled = True: the {car.variant} car body's {axis} inertia {whole:g} kg m^2 "
                f"(with its passengers) is below that of two point halves at d = L/4 = {d:.3f} m "
                f"({2 * m_h * d**2:g} kg m^2); a body split in two needs a larger {axis} inertia"
            )
    k, c = [], []
    for f_hz, zeta, i_h in zip(target_frequencies_hz(flex), target_damping_ratios(flex), inertia, strict=True):
        omega = 2 * math.pi * f_hz
        k.append(omega**2 * i_h / 2)
        c.append(zeta * omega * i_h)
    omega_j = 2 * math.pi * flex.joint_hz
    m_red = joint_reduced_masses_kg(m_h, d, inertia)
    return FlexibleBody(
        half_mass_kg=m_h, half_com_offset_m=d, half_inertia_kgm2=inertia,
        rotational_stiffness_Nmprad=(k[0], k[1], k[2]), rotational_damping_Nmsprad=(c[0], c[1], c[2]),
        joint_stiffness_Npm=tuple(omega_j**2 * mu for mu in m_red),  # type: ignore[arg-type]
        joint_damping_Nspm=tuple(2 * flex.joint_damping_ratio * omega_j * mu for mu in m_red),  # type: ignore[arg-type]
    )


def joint_reduced_masses_kg(half_mass_kg: float, d_m: float, inertia: tuple[float, float, float]
                            ) -> tuple[float, float, float]:
    """Reduced mass of the two halves' relative translation at the joint, along x, y and z: a force
    at the joint, d from each half's centre of mass, also turns the half across the car (yaw for y,
    pitch for z), so 1/mu = 2 (1/m_h + d^2/I_h) there and 2/m_h along the car."""
    return (half_mass_kg / 2, 1.0 / (2 * (1.0 / half_mass_kg + d_m**2 / inertia[2])),
            1.0 / (2 * (1.0 / half_mass_kg + d_m**2 / inertia[1])))


def free_body_frequency_hz(body: FlexibleBody, axis: int) -> float:
    """The free two-half body's undamped frequency about ``axis`` (0 torsion, 1 vertical, 2 lateral
    bending) from its joint stiffness: the inverse of the closed form (for checks)."""
    return math.sqrt(2 * body.rotational_stiffness_Nmprad[axis] / body.half_inertia_kgm2[axis]) / (2 * math.pi)
