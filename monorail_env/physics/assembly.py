"""Turn a train layout into a MuJoCo model (rigid bodies only) and the force kernel's element tables.

Bodies: per car a car body and two bogies on free joints, per coupler a bar on a free joint, and
the 20 tyres of a car either as bodies on spin hinges (``tyre_spin="mujoco"``) or, by default
(``"kernel"``), as parts of their bogie (its mass and transverse inertia include theirs) whose spin
the force kernel integrates: the same degrees of freedom, with MuJoCo left the 16-body skeleton
that costs a fifth of the full tree per step. No MuJoCo contacts, springs or actuators: every
force element is in the kernel's tables, built here from the same layout as the bodies.

With ``car_body.flexible.enabled`` each car body is two free bodies, its front half (named as the
car) and its rear half (``names.rear_half_name``), joined at the car's centre by kernel bushings
(vehicle.flexible); every element attached to the car body goes to the half its point is on.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from ..names import BOGIES, damper_name, inter_car_damper_name, rear_half_name
from ..sensors.accelerometers import floor_points
from ..vehicle.flexible import flexible_body
from ..vehicle.layout import GRAVITY_MPS2, GUIDE, RUNNING, STABILIZING, CarLayout, TrainLayout
from . import kernel as K
from .stability import explicit_step_limit_s

#: MuJoCo stages the model never needs: no contacts, constraints, joint springs or sensors.
_DISABLED_FLAGS = (
    'contact="disable" constraint="disable" equality="disable" frictionloss="disable" '
    'limit="disable" spring="disable" damper="disable" eulerdamp="disable" midphase="disable" '
    'warmstart="disable" filterparent="disable" clampctrl="disable" sensor="disable"'
)
#: Visual-only geometry colours (RGBA): car body, bogie frame, tyre, beam, window band, livery
#: stripe, tyre hub, coupler bar.
_BODY_RGBA, _BOGIE_RGBA, _TYRE_RGBA = "0.9 0.9 0.92 1", "0.22 0.3 0.45 1", "0.08 0.08 0.08 1"
_BEAM_RGBA, _WINDOW_RGBA, _STRIPE_RGBA = "0.6 0.6 0.55 1", "0.12 0.16 0.22 1", "0.8 0.1 0.12 1"
_HUB_RGBA, _COUPLER_RGBA = "0.75 0.75 0.72 1", "0.95 0.55 0.05 1"
#: Visual sizes of the car body (m): it straddles the beam, so its skirts reach below the beam top.
_BODY_VISUAL_WIDTH_M, _BODY_VISUAL_TOP_M = 2.98, 3.9
#: Drawn only (m above the beam top): the window band's bottom and top, the livery stripe's; the
#: window band and stripe stand this far proud of the body's sides (m), the windscreen this far
#: proud of the cab end; the tyre hub's radius as a share of the tyre's, and the coupler bar's radius.
_WINDOW_BOTTOM_M, _WINDOW_TOP_M, _STRIPE_BOTTOM_M, _STRIPE_TOP_M = 2.35, 3.35, 1.55, 1.8
_PROUD_M, _HUB_SHARE, _COUPLER_VISUAL_RADIUS_M = 0.02, 0.55, 0.3
#: Rendering assets (textures and materials for the renderer's scenery, a gradient sky) and the
#: visual settings of the drawn scene: only with the geoms (``visual=True``).
_VISUAL_ASSETS = (
    '  <asset>',
    '    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.82" rgb2="0.8 0.87 0.95" '
    'width="256" height="1536"/>',
    '    <texture name="ground" type="2d" builtin="checker" rgb1="0.44 0.52 0.35" rgb2="0.42 0.5 0.33" '
    'width="128" height="128"/>',
    '    <material name="ground" texture="ground" texrepeat="1 1" texuniform="true" reflectance="0"/>',
    '    <material name="beam" specular="0.1" shininess="0.1"/>',
    '    <material name="pier" specular="0.05" shininess="0.1"/>',
    '  </asset>',
)
#: The same without the geoms: the offscreen buffer only (the model of 0.5.7 and before).
_PLAIN_VISUAL_SETTINGS = '  <visual><global offwidth="1280" offheight="720"/><map znear="0.05"/></visual>'
_VISUAL_SETTINGS = ('  <visual><global offwidth="1280" offheight="720"/><map znear="0.05"/>'
                    '<headlight ambient="0.1 0.1 0.1" diffuse="0.25 0.25 0.25"/></visual>')
#: Rolling-resistance sign smoothing: tanh(omega / this), rad/s.
SPIN_SIGN_EPS_RADPS = 0.5
#: Sampling of the beam drawn for rendering (m between box segments).
_BEAM_VISUAL_SEGMENT_M = 5.0
#: Where each tyre's spin is integrated: as a MuJoCo hinge body, or as a state of the force kernel.
TYRE_SPIN_FORMULATIONS = ("kernel", "mujoco")
#: Width of the tyre as a disc (m), for its inertia about a diameter.
_TYRE_DISC_WIDTH_M = 0.3
#: Blow-off force of a damper without a relief valve (N): finite, since the kernel runs with
#: fastmath (which assumes no infinities), and far above any force the model can reach.
NO_BLOWOFF_N = 1.0e12
#: Height above the flexible car body's joint of its preload row (m): the static bending moment at
#: the car's centre enters as a couple of two opposed longitudinal forces this far apart.
FLEX_PRELOAD_ARM_M = 1.0


def tyre_inertia_in_bogie(tyre) -> tuple[float, float, float]:
    """Principal inertias of a tyre about its centre along the bogie's x, y, z axes (kg m^2): the
    spin inertia about its axle, a disc's about the other two."""
    i_spin = tyre.spin_inertia_kgm2
    i_other = i_spin / 2 + tyre.mass_kg * _TYRE_DISC_WIDTH_M**2 / 12
    return (i_other, i_spin, i_other) if tyre.kind == RUNNING else (i_other, i_other, i_spin)


def bogie_with_tyres(bogie) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre of mass (bogie frame) and inertia tensor about it of a bogie frame carrying its
    tyres as rigid parts, without their inertia about their axles (that is the spin state's)."""
    mass = bogie.mass_kg
    moment = np.zeros(3)
    for tyre in bogie.tyres:
        mass += tyre.mass_kg
        moment += tyre.mass_kg * np.asarray(tyre.position_in_bogie_m)
    com = moment / mass

    def parallel_axis(m: float, r: np.ndarray) -> np.ndarray:
        return m * (float(r @ r) * np.eye(3) - np.outer(r, r))

    inertia = np.diag(bogie.inertia_kgm2) + parallel_axis(bogie.mass_kg, -com)
    for tyre in bogie.tyres:
        own = np.array(tyre_inertia_in_bogie(tyre))
        own[np.flatnonzero(tyre.spin_axis_in_bogie)[0]] = 0.0
        inertia += np.diag(own) + parallel_axis(tyre.mass_kg, np.asarray(tyre.position_in_bogie_m) - com)
    return mass, com, inertia


#: Products of inertia below this fraction of the trace are rounding (the tyres sit symmetrically
#: about the bogie's centre planes): a kernel-spin bogie's inertia is then written diagonal.
DIAGONAL_INERTIA_RTOL = 1e-12


def bogie_body_origin_m(bogie, spin_in_kernel: bool) -> np.ndarray:
    """Where the bogie's MuJoCo body frame sits in the layout's bogie frame (m): at the centre of
    mass of the bogie with its tyres when the kernel holds the spins, else at the layout's origin.

    Why: a free body whose frame is its principal inertial frame is one of MuJoCo's "simple" bodies
    (``body_simple``): its block of the mass matrix is diagonal, so ``mj_crb``, ``mj_factorM`` and
    the solves skip it, and the skeleton's ``mj_step`` takes about three quarters of its time with
    the frame at the layout origin (the same rigid body: only the point its pose names moves). Every
    bogie-frame point (tyre centres, attachment points, geoms) is written relative to this origin.
    """
    return bogie_with_tyres(bogie)[1] if spin_in_kernel else np.zeros(3)


def _kernel_bogie_inertial(bogie, origin: np.ndarray) -> str:
    """The kernel-spin bogie's ``<inertial>`` in its body frame (whose origin is ``origin`` in the
    layout's bogie frame): diagonal when the products of inertia are rounding, so that with the
    origin at the centre of mass the body is simple; full otherwise."""
    mass, com, inertia = bogie_with_tyres(bogie)

    def exact(x) -> str:  # every digit: the body is the sum bogie_with_tyres makes
        return " ".join(repr(float(a)) for a in x)

    pos = exact(com - origin)
    off = max(abs(inertia[0, 1]), abs(inertia[0, 2]), abs(inertia[1, 2]))
    if off <= DIAGONAL_INERTIA_RTOL * float(np.trace(inertia)):
        return f'<inertial pos="{pos}" mass="{mass!r}" diaginertia="{exact(np.diag(inertia))}"/>'
    full = (inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2])
    return f'<inertial pos="{pos}" mass="{mass!r}" fullinertia="{exact(full)}"/>'


@dataclass
class KernelTables:
    """Element tables and names, in the kernel's column layouts (see physics.kernel)."""

    tyre_i: np.ndarray
    tyre_f: np.ndarray
    tyre_names: list[str]
    bogie_i: np.ndarray
    bogie_names: list[str]
    car_i: np.ndarray
    bush_i: np.ndarray
    bush_f: np.ndarray
    bush_names: list[str]
    damp_i: np.ndarray
    damp_f: np.ndarray
    damp_names: list[str]
    coupler_front_bush: list[int]  # bush row of each coupler's draft-gear end
    free_i: np.ndarray  # (body id, dof address) of every free body: the kernel's wrench accumulators
    #: Damper rows of the inter-car dampers (passive only, never a semi-active slot); [] when off.
    inter_car_dampers: list[int] = field(default_factory=list)
    #: (body id, dof address) of the car-body part each floor point is on, (n_cars, 3 points, 2):
    #: the car body, or with a flexible body the half the point is on (the centre: the front half).
    floor_point_i: np.ndarray = field(default_factory=lambda: np.zeros((0, 3, 2), dtype=np.int64))
    #: Bush rows of the flexible car bodies' joints; [] when the bodies are rigid.
    body_joints: list[int] = field(default_factory=list)


def _v(x: tuple[float, ...] | np.ndarray) -> str:
    return " ".join(f"{float(a):.9g}" for a in x)


def _body_trim(car: CarLayout, x_m: float, half_len_m: float, n_cars: int, ends: tuple[bool, bool]) -> list[str]:
    """Drawn-only geoms of a car body (or half) centred ``x_m`` along it, ``half_len_m`` long each way: the
    window band and livery stripe along both sides, and a windscreen on a cab end (the train's front
    and rear; ``ends`` says whether this part holds the car's front and rear faces)."""
    w = _BODY_VISUAL_WIDTH_M / 2 + _PROUD_M
    out = []
    for bottom, top, rgba in ((_WINDOW_BOTTOM_M, _WINDOW_TOP_M, _WINDOW_RGBA),
                              (_STRIPE_BOTTOM_M, _STRIPE_TOP_M, _STRIPE_RGBA)):
        z, hz = (top + bottom) / 2 - car.body_z_m, (top - bottom) / 2
        out.append(f'      <geom type="box" pos="{x_m:.6g} 0 {z:.6g}" size="{half_len_m - 0.4:.6g} {w:.6g} {hz:.6g}" '
                   f'rgba="{rgba}"/>')
    z, hz = (_WINDOW_TOP_M + _WINDOW_BOTTOM_M) / 2 - car.body_z_m, (_WINDOW_TOP_M - _WINDOW_BOTTOM_M) / 2
    cabs = ((ends[0] and car.index == 0, 1.0), (ends[1] and car.index == n_cars - 1, -1.0))
    for is_cab, sign in cabs:
        if is_cab:
            out.append(f'      <geom type="box" pos="{x_m + sign * half_len_m:.6g} 0 {z:.6g}" '
                       f'size="{_PROUD_M * 2:.6g} {_BODY_VISUAL_WIDTH_M / 2 - 0.25:.6g} {hz:.6g}" '
                       f'rgba="{_WINDOW_RGBA}"/>')
    return out


def build_mjcf(layout: TrainLayout, sim_dt_s: float, beam_length_m: float = 0.0, visual: bool = True,
               tyre_spin: str = "kernel") -> str:
    """MJCF of the train at static equilibrium on a straight beam (the simulator re-poses it).

    ``visual=False`` leaves out the geoms, which only rendering needs (they cost about 4 % of a step).
    ``tyre_spin``: one of ``TYRE_SPIN_FORMULATIONS`` (see the module docstring).
    """
    if tyre_spin not in TYRE_SPIN_FORMULATIONS:
        raise ValueError(f"tyre_spin = {tyre_spin!r}: allowed values are {list(TYRE_SPIN_FORMULATIONS)}")
    v = layout.vehicle
    lines = [
        '<mujoco model="monorail_train">',
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep="{sim_dt_s:.9g}" integrator="Euler" gravity="0 0 {-GRAVITY_MPS2}">',
        f"    <flag {_DISABLED_FLAGS}/>",
        "  </option>",
        _VISUAL_SETTINGS if visual else _PLAIN_VISUAL_SETTINGS,
        *(_VISUAL_ASSETS if visual else ()),
        # every geom is drawn only (group 1: visuals): no contacts, no mass (the bodies' <inertial> are theirs)
        '  <default><geom contype="0" conaffinity="0" density="0" group="1"/></default>',
        "  <worldbody>",
        '    <light name="sun" directional="true" pos="0 0 50" dir="0.3 0.5 -1" diffuse="0.6 0.6 0.57" '
        'ambient="0.3 0.3 0.32" specular="0.2 0.2 0.2"/>',
        # the sky's light, casting no shadow: shadowed faces stay readable
        '    <light name="sky" directional="true" castshadow="false" pos="0 0 50" dir="-0.3 -0.4 -1" '
        'diffuse="0.3 0.3 0.33" specular="0 0 0"/>',
    ]
    if beam_length_m > 0:
        lines.append(
            f'    <geom name="beam_visual" type="box" pos="{beam_length_m / 2} 0 -0.75" '
            f'size="{beam_length_m / 2} 0.425 0.75" rgba="{_BEAM_RGBA}"/>'
        )
    for car in layout.cars:
        x_c = -car.s_offset_m
        half_len = car.length_m / 2 - v.coupler.pivot_inset_m
        body_bottom = v.car_body.floor_height_m - car.sink_m - car.body_z_m
        body_top = _BODY_VISUAL_TOP_M - car.body_z_m
        zc, hz = (body_top + body_bottom) / 2, (body_top - body_bottom) / 2
        if v.car_body.flexible.enabled:
            fb = flexible_body(car, v.car_body.flexible)
            for name, sign in ((car.name, 1.0), (rear_half_name(car.index), -1.0)):
                lines.append(f'    <body name="{name}" pos="{x_c:.9g} 0 {car.body_z_m:.9g}">')
                lines.append(f'      <freejoint name="{name}_free"/>')
                lines.append(f'      <inertial pos="{sign * fb.half_com_offset_m:.12g} 0 0" '
                             f'mass="{fb.half_mass_kg:.12g}" diaginertia="{_v(fb.half_inertia_kgm2)}"/>')
                lines.append(f'      <geom name="{name}_shell" type="box" pos="{sign * half_len / 2:.6g} 0 {zc:.6g}" '
                             f'size="{half_len / 2:.6g} {_BODY_VISUAL_WIDTH_M / 2} {hz:.6g}" rgba="{_BODY_RGBA}"/>')
                lines += _body_trim(car, sign * half_len / 2, half_len / 2, layout.n_cars,
                                    ends=(sign > 0, sign < 0))
                lines.append("    </body>")
        else:
            lines.append(f'    <body name="{car.name}" pos="{x_c:.9g} 0 {car.body_z_m:.9g}">')
            lines.append(f'      <freejoint name="{car.name}_free"/>')
            lines.append(f'      <inertial pos="0 0 0" mass="{car.body_mass_kg:.9g}" '
                         f'diaginertia="{_v(car.body_inertia_kgm2)}"/>')
            lines.append(f'      <geom name="{car.name}_shell" type="box" pos="0 0 {zc:.6g}" '
                         f'size="{half_len:.6g} {_BODY_VISUAL_WIDTH_M / 2} {hz:.6g}" rgba="{_BODY_RGBA}"/>')
            lines += _body_trim(car, 0.0, half_len, layout.n_cars, ends=(True, True))
            lines.append("    </body>")
        for bogie in car.bogies:
            origin = bogie_body_origin_m(bogie, tyre_spin == "kernel")
            pos = np.array([x_c + bogie.x_in_car_m, 0.0, bogie.z_m]) + origin  # the bogie starts level
            lines.append(f'    <body name="{bogie.name}" pos="{_v(pos)}">')
            lines.append(f'      <freejoint name="{bogie.name}_free"/>')
            if tyre_spin == "kernel":
                lines.append(f"      {_kernel_bogie_inertial(bogie, origin)}")
            else:
                lines.append(f'      <inertial pos="0 0 0" mass="{bogie.mass_kg:.9g}" '
                             f'diaginertia="{_v(bogie.inertia_kgm2)}"/>')
            lines.append(f'      <geom type="box" pos="{_v(-origin)}" size="1.2 0.6 0.15" rgba="{_BOGIE_RGBA}"/>')
            for tyre in bogie.tyres:
                spin_axis = "0 1 0" if tyre.kind == RUNNING else "0 0 1"
                tyre_inertia = tyre_inertia_in_bogie(tyre)
                zaxis = "0 1 0" if tyre.kind == RUNNING else "0 0 1"
                if tyre_spin == "kernel":  # drawn on the bogie; it does not turn in the picture
                    centre = np.asarray(tyre.position_in_bogie_m) - origin
                    lines.append(f'      <geom name="{tyre.name}" type="cylinder" size="{tyre.radius_m:.6g} 0.12" '
                                 f'pos="{_v(centre)}" zaxis="{zaxis}" rgba="{_TYRE_RGBA}"/>')
                    lines.append(f'      <geom type="cylinder" size="{_HUB_SHARE * tyre.radius_m:.6g} 0.125" '
                                 f'pos="{_v(centre)}" zaxis="{zaxis}" rgba="{_HUB_RGBA}"/>')
                    continue
                lines.append(f'      <body name="{tyre.name}" pos="{_v(tyre.position_in_bogie_m)}">')
                lines.append(f'        <joint name="{tyre.name}_spin" type="hinge" axis="{spin_axis}"/>')
                lines.append(f'        <inertial pos="0 0 0" mass="{tyre.mass_kg:.9g}" '
                             f'diaginertia="{_v(tyre_inertia)}"/>')
                lines.append(f'        <geom type="cylinder" size="{tyre.radius_m:.6g} 0.12" zaxis="{zaxis}" '
                             f'rgba="{_TYRE_RGBA}"/>')
                lines.append(f'        <geom type="cylinder" size="{_HUB_SHARE * tyre.radius_m:.6g} 0.125" '
                             f'zaxis="{zaxis}" rgba="{_HUB_RGBA}"/>')
                lines.append("      </body>")
            lines.append("    </body>")
    for cp in layout.couplers:
        lines.append(f'    <body name="{cp.name}" pos="{-cp.s_offset_m:.9g} 0 {cp.z_m:.9g}">')
        lines.append(f'      <freejoint name="{cp.name}_free"/>')
        lines.append(f'      <inertial pos="0 0 0" mass="{cp.mass_kg:.9g}" diaginertia="{_v(cp.inertia_kgm2)}"/>')
        lines.append(f'      <geom name="{cp.name}_bar" type="capsule" size="{_COUPLER_VISUAL_RADIUS_M}" '
                     f'fromto="{-cp.length_m / 2} 0 0 {cp.length_m / 2} 0 0" rgba="{_COUPLER_RGBA}"/>')
        lines.append("    </body>")
    lines += ["  </worldbody>", "</mujoco>"]
    if not visual:
        lines = [ln for ln in lines if "<geom " not in ln and "<light " not in ln]
    return "\n".join(lines)


def _add_inter_car_dampers(layout: TrainLayout, car_part, add_damper, first_row: int) -> list[int]:
    """Rows of the inter-car dampers (``vehicle.inter_car_damper``), appended after every other
    damper: per coupler k a left and a right longitudinal damper, ``coupler{k}_yaw_damper_l/_r``
    (when ``damping_Nspm`` > 0).

    Body A is the front car, body B the rear car; both ends sit at the cars' facing over-coupler
    ends (which meet at the bar centre at rest, so the stroke is zero there) at +-half_spacing_m and
    the damper's height; the axis is A's x. A relative yaw rate r of B against A strokes the left
    damper by -y r and the right one by +y r; equal yaw rates, or a held relative angle, give none.
    With ``lateral_damping_Nspm`` one more row per coupler, ``coupler{k}_shear_damper``: the same
    ends on the centre line, axis A's y (the relative lateral velocity of the two car ends).
    """
    icd = layout.vehicle.inter_car_damper
    if not icd.enabled:
        return []
    blow = NO_BLOWOFF_N if icd.blowoff_force_N is None else icd.blowoff_force_N
    rows: list[int] = []

    def add(name: str, front, rear, y: float, axis: tuple[int, int, int], c: float) -> None:
        pa = (-front.length_m / 2, y, icd.height_m - front.body_z_m - front.sink_m)
        pb = (rear.length_m / 2, y, icd.height_m - rear.body_z_m - rear.sink_m)
        # the MR and actuator columns are filled (the lateral damper's) only so that per-damper arrays
        # stay finite; these rows are never put in an MR mode (TrainSimulator.set_damper_mode refuses)
        add_damper(name, car_part(front, pa[0]), pa, car_part(rear, pb[0]), pb, axis, c, blow,
                   icd.post_blowoff_ratio, layout.vehicle.mr_damper.lateral, layout.vehicle.actuator.lateral)
        rows.append(first_row + len(rows))

    for cp in layout.couplers:
        front, rear = layout.cars[cp.front_car], layout.cars[cp.rear_car]
        if icd.damping_Nspm > 0.0:
            for side, lab in ((1, "l"), (-1, "r")):
                add(inter_car_damper_name(cp.index, "yaw", lab), front, rear, side * icd.half_spacing_m, (1, 0, 0),
                    icd.damping_Nspm)
        if icd.lateral_damping_Nspm > 0.0:
            add(inter_car_damper_name(cp.index, "shear"), front, rear, 0.0, (0, 1, 0), icd.lateral_damping_Nspm)
    return rows


def implicit_bar_axes(cp, krot, crot, half_length_m: float, inertia_kgm2, sim_dt_s: float) -> tuple[bool, bool, bool]:
    """Which of a coupler bar's rotation axes (torsion, pitch, yaw) the kernel steps implicitly.

    ``coupler.joint_rotation_update``: "explicit" none, "implicit" all three, "auto" each axis whose
    explicit step limit is at or below sim_dt: the bar's two joints in rotation plus their
    translational springs on the lever of half the bar (pitch and yaw), against its inertia. Where
    the explicit step is stable it is the more accurate one (docs/fidelity.md §2.2), so "auto"
    keeps it there.
    """
    mode = cp.joint_rotation_update
    if mode != "auto":
        return (mode == "implicit",) * 3
    kt, ct = cp.joint_translational_stiffness_Npm, cp.joint_translational_damping_Nspm
    lever = 0.0, half_length_m, half_length_m

    def unstable(i: int) -> bool:
        k = 2 * krot[i] + 2 * kt * lever[i] ** 2
        c = 2 * crot[i] + 2 * ct * lever[i] ** 2
        return explicit_step_limit_s(k, c, inertia_kgm2[i]) <= sim_dt_s

    return unstable(0), unstable(1), unstable(2)


def _add_coupler_joints(layout: TrainLayout, body, car_part, add_bush, bush_i: list, bush_f: list,
                        sim_dt_s: float) -> list[int]:
    """Per coupler the bar's front joint (with the draft gear) and rear joint to the two car bodies;
    returns the front joints' rows. With ``coupler.joint_rotation_update`` other than explicit the
    two rows name each other as partners, for the kernel's implicit update in the bar."""
    cp = layout.vehicle.coupler
    g = GRAVITY_MPS2
    kt, ct = cp.joint_translational_stiffness_Npm, cp.joint_translational_damping_Nspm
    # the bar's frame: x along the bar (torsion), y pitch (vertical bending), z yaw (horizontal bending)
    krot = cp.per_axis("joint_rotational_stiffness_Nmprad")
    crot = cp.per_axis("joint_rotational_damping_Nmsprad")
    fronts = []
    for c in layout.couplers:
        bar = body(c.name)
        half = c.length_m / 2
        f0 = (0.0, 0.0, c.mass_kg * g / 2)
        draft = (1.0, cp.clearance_m, cp.first_slope_Npm, cp.knee_deflection_m, cp.second_slope_Npm,
                 cp.draft_gear_damping_Nspm)
        front = add_bush(
            f"{c.name}_front_joint", bar, (half, 0, 0), car_part(layout.cars[c.front_car], c.front_pivot_in_car_m[0]),
            c.front_pivot_in_car_m,
            k=(0, kt, kt), c=(0, ct, ct), f0=f0, krot=krot, crot=crot, draft=draft,
        )
        rear = add_bush(f"{c.name}_rear_joint", bar, (-half, 0, 0),
                        car_part(layout.cars[c.rear_car], c.rear_pivot_in_car_m[0]), c.rear_pivot_in_car_m,
                        k=(kt, kt, kt), c=(ct, ct, ct), f0=f0, krot=krot, crot=crot)
        fronts.append(front)
        implicit = implicit_bar_axes(cp, krot, crot, half, c.inertia_kgm2, sim_dt_s)
        if any(implicit):
            # the pair's rotation is updated together in the bar (kernel._implicit_bar_joints)
            bush_i[front][K.BU_PARTNER], bush_i[rear][K.BU_PARTNER] = rear, front
            for row in (bush_f[front], bush_f[rear]):
                row[K.BF_IA:K.BF_IA + 3] = c.inertia_kgm2
                row[K.BF_IMPLICIT:K.BF_IMPLICIT + 3] = implicit
    return fronts


def _check_bars_only_jointed(layout: TrainLayout, body, bush_i: list, damp_i: list) -> None:
    """Each coupler bar is body A of exactly its two joints and of nothing else: the kernel's
    implicit bar update (kernel._implicit_bar_joints) takes these as every force on the bar."""
    for c in layout.couplers:
        bar = body(c.name)
        rows = [r for r in bush_i if bar in (r[0], r[2])]
        if len(rows) != 2 or any(r[0] != bar for r in rows) or any(bar in (r[0], r[2]) for r in damp_i):
            raise AssertionError(f"physics.assembly: {c.name} must be body A of its two joints only")


def _add_body_joints(layout: TrainLayout, body, add_bush, bush_i: list, bush_f: list) -> list[int]:
    """Bush rows of the flexible car bodies' joints, appended after every other bushing (so the
    static loads on each half are known): per car ``car{c}_body_joint`` between the front half (A)
    and the rear half (B) at the car's centre, with the translational and rotational springs and
    dampers of vehicle.flexible, and ``car{c}_body_joint_preload``, a constant force FLEX_PRELOAD_ARM_M
    above it that with the joint row's own preload makes the static bending moment at the centre
    (a pure couple and the static shear), so that the straight body is in equilibrium as the rigid
    one is. The static loads are each half's weight and the preloads (F0) of the bushings on it at
    rest; the joint takes from the front half all but its share (half) of the whole car's net load.
    """
    g = GRAVITY_MPS2
    rows: list[int] = []
    for car in layout.cars:
        fb = flexible_body(car, layout.vehicle.car_body.flexible)
        front, rear = body(car.name), body(rear_half_name(car.index))
        # net static vertical force and moment about the car's centre (pitch, y) on each half
        load = {front: [-fb.half_mass_kg * g, fb.half_mass_kg * g * fb.half_com_offset_m],
                rear: [-fb.half_mass_kg * g, -fb.half_mass_kg * g * fb.half_com_offset_m]}
        for (a, _adof, b, _bdof, _partner), row in zip(bush_i, bush_f, strict=True):
            if b in load:  # the force on B is -F0 at its point (A's frame is the world's at rest)
                fz = -row[K.BF_F0 + 2]
                fx = -row[K.BF_F0]
                x, z = row[K.BF_PB], row[K.BF_PB + 2]
                load[b][0] += fz
                load[b][1] += z * fx - x * fz
            if a in load:
                raise AssertionError("physics.assembly: a car body half is body A of a bushing")
        fz_tot = load[front][0] + load[rear][0]
        m_tot = load[front][1] + load[rear][1]
        j_fz = -load[front][0] + 0.5 * fz_tot  # the joint's force and moment on the front half
        j_my = -load[front][1] + 0.5 * m_tot
        fx_couple = -j_my / FLEX_PRELOAD_ARM_M  # -arm * (-fx_couple) = j_my from the preload row
        kt, ct = fb.joint_stiffness_Npm, fb.joint_damping_Nspm
        rows.append(add_bush(f"{car.name}_body_joint", front, (0, 0, 0), rear, (0, 0, 0), k=kt,
                             c=ct, f0=(fx_couple, 0.0, j_fz), krot=fb.rotational_stiffness_Nmprad,
                             crot=fb.rotational_damping_Nmsprad))
        arm = (0.0, 0.0, FLEX_PRELOAD_ARM_M)
        add_bush(f"{car.name}_body_joint_preload", front, arm, rear, arm, f0=(-fx_couple, 0.0, 0.0))
    return rows


def build_tables(layout: TrainLayout, model: mujoco.MjModel) -> KernelTables:
    """Element tables in the kernel's layouts; body ids and dof addresses come from ``model``."""
    v = layout.vehicle
    sec, ty = v.secondary_suspension, v.tyres
    g = GRAVITY_MPS2

    def body(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)

    def dof(body_id: int) -> int:
        return int(model.jnt_dofadr[model.body_jntadr[body_id]])

    flexible = v.car_body.flexible.enabled

    def car_part(car: CarLayout, x_in_car_m: float) -> int:
        """The body an element attached at x along the car is on: the car body, or the half of a
        flexible one (x < 0: the rear half; the centre belongs to the front half)."""
        return body(rear_half_name(car.index)) if flexible and x_in_car_m < 0.0 else body(car.name)

    # rows of the tables, made arrays at the end
    tyre_i: list[tuple[int, ...]] = []
    tyre_f: list[Any] = []  # tuples and arrays of floats
    tyre_names: list[str] = []
    bogie_i: list[tuple[int, ...]] = []
    bogie_names: list[str] = []
    car_i: list[tuple[int, ...]] = []
    bush_i, bush_f, bush_names = [], [], []
    damp_i, damp_f, damp_names = [], [], []

    def add_bush(name, a, pa, b, pb, k=(0, 0, 0), c=(0, 0, 0), f0=(0, 0, 0), gap=(0, 0, 0), kgap=(0, 0, 0),
                 krot=(0, 0, 0), crot=(0, 0, 0), draft=(0, 0, 0, 0, 0, 0)) -> int:
        row = np.zeros(K.BF_NCOL)
        row[K.BF_PA:K.BF_PA + 3] = pa
        row[K.BF_PB:K.BF_PB + 3] = pb
        row[K.BF_K:K.BF_K + 3] = k
        row[K.BF_C:K.BF_C + 3] = c
        row[K.BF_F0:K.BF_F0 + 3] = f0
        row[K.BF_GAP:K.BF_GAP + 3] = gap
        row[K.BF_KGAP:K.BF_KGAP + 3] = kgap
        row[K.BF_KROT:K.BF_KROT + 3] = krot
        row[K.BF_CROT:K.BF_CROT + 3] = crot
        row[K.BF_DRAFT_ON:K.BF_DRAFT_ON + 6] = draft
        bush_i.append([a, dof(a), b, dof(b), -1])
        bush_f.append(row)
        bush_names.append(name)
        return len(bush_names) - 1

    def add_damper(name, a, pa, b, pb, axis, c, blow, post, mr, act):
        row = np.zeros(K.DF_NCOL)
        row[K.DF_PA:K.DF_PA + 3] = pa
        row[K.DF_PB:K.DF_PB + 3] = pb
        row[K.DF_AXIS:K.DF_AXIS + 3] = axis
        row[K.DF_C], row[K.DF_BLOW], row[K.DF_POST] = c, blow, post
        row[K.DF_C0_OFF:K.DF_TAU + 1] = (
            mr.viscous_off_Nspm, mr.viscous_on_Nspm, mr.yield_force_off_N, mr.yield_force_max_N,
            mr.current_scale_A, mr.max_current_A, mr.smoothing_velocity_mps, mr.lag_time_constant_s,
        )
        row[K.DF_ACT_FMAX:K.DF_ACT_PARALLEL + 1] = (  # the force actuator of MODE_ACTIVE (vehicle.actuator)
            act.force_limit_N, act.stroke_limit_m, act.lag_time_constant_s, act.efficiency,
            1.0 if act.parallel_to_passive_damper else 0.0,
        )
        damp_i.append((a, dof(a), b, dof(b), 0))
        damp_f.append(row)
        damp_names.append(name)

    last_station: tuple[int, float] | None = None
    for car, air_k in zip(layout.cars, layout.air_spring_stiffness_Npm, strict=True):
        cb_front = body(car.name)
        car_i.append((cb_front, dof(cb_front)))
        sink = car.sink_m
        for bogie_key, bogie in zip(BOGIES, car.bogies, strict=True):
            bb = body(bogie.name)
            origin = bogie_body_origin_m(bogie, all(body(tyre.name) < 0 for tyre in bogie.tyres))
            b_index = len(bogie_names)
            bogie_i.append((bb, dof(bb)))
            bogie_names.append(bogie.name)
            for tyre in bogie.tyres:
                tc = {RUNNING: ty.running, GUIDE: ty.guide, STABILIZING: ty.stabilizing}[tyre.kind]
                tb = body(tyre.name)
                # a tyre that is part of its bogie has no spin dof (-1): the kernel holds its spin
                tb, spin_dof = (bb, -1) if tb < 0 else (tb, dof(tb))
                station = (tyre.kind, tyre.position_in_bogie_m[0])
                new_station = int(not tyre_i or tyre_i[-1][K.TI_BOGIE] != b_index or last_station != station)
                last_station = station
                irow = [0] * K.TI_NCOL
                irow[K.TI_BODY], irow[K.TI_BOGIE], irow[K.TI_SPIN_DOF] = tb, b_index, spin_dof
                irow[K.TI_KIND], irow[K.TI_PROFILE], irow[K.TI_CAR] = tyre.kind, tyre.profile_column, car.index
                irow[K.TI_NEW_STATION] = new_station
                tyre_i.append(tuple(irow))
                row = np.zeros(K.TF_NCOL)
                row[K.TF_SIDE], row[K.TF_RADIUS] = float(tyre.side), tc.radius_m
                row[K.TF_K], row[K.TF_C] = tc.radial_stiffness_Npm, tc.radial_damping_Nspm
                row[K.TF_CALPHA], row[K.TF_CKAPPA] = tc.cornering_stiffness_Nprad, tc.longitudinal_slip_stiffness_N
                row[K.TF_MU], row[K.TF_FRR] = tc.friction_coefficient, tc.rolling_resistance_coefficient
                row[K.TF_ROLL_RADIUS] = tyre.rolling_radius_m
                row[K.TF_POS:K.TF_POS + 3] = np.asarray(tyre.position_in_bogie_m) - origin  # body frame
                row[K.TF_SPIN_INERTIA] = tyre.spin_inertia_kgm2
                tyre_f.append(row)
                tyre_names.append(tyre.name)
            xb = bogie.x_in_car_m
            cb = car_part(car, xb)

            def pts(height_m: float, y: float = 0.0, _bz=bogie.z_m, _xb=xb, _sink=sink, _cz=car.body_z_m,
                    _o=origin):
                """Attachment points (bogie body frame, car body frame) of an element at a height above
                the beam."""
                zw = height_m - _sink
                return (-_o[0], y - _o[1], zw - _bz - _o[2]), (_xb, y, zw - _cz)

            share = car.body_mass_kg * g / 4
            for side, lab in ((1, "l"), (-1, "r")):
                pa, pb = pts(sec.air_spring_height_m, side * sec.air_spring_half_spacing_m)
                add_bush(f"{bogie.name}_air_spring_{lab}", bb, pa, cb, pb, k=air_k,
                         c=sec.air_spring_damping_Nspm, f0=(0.0, 0.0, -share))
            pa, pb = pts(sec.traction_link_height_m)
            add_bush(f"{bogie.name}_traction_link", bb, pa, cb, pb,
                     k=(sec.traction_link_stiffness_Npm, 0, 0), c=(sec.traction_link_damping_Nspm, 0, 0))
            pa, pb = pts(sec.bump_stop_height_m)
            add_bush(f"{bogie.name}_lateral_bump_stop", bb, pa, cb, pb,
                     gap=(0, sec.bump_stop_gap_m, 0), kgap=(0, sec.bump_stop_stiffness_Npm, 0))
            pa, pb = pts(sec.lateral_damper_height_m)
            add_damper(damper_name(car.index, bogie_key, "lateral"), bb, pa, cb, pb, (0, 1, 0),
                       sec.lateral_damper_damping_Nspm, sec.lateral_damper_blowoff_force_N,
                       sec.damper_post_blowoff_ratio, v.mr_damper.lateral, v.actuator.lateral)
            for side, lab in ((1, "l"), (-1, "r")):
                pa, pb = pts(sec.vertical_damper_height_m, side * sec.vertical_damper_half_spacing_m)
                add_damper(damper_name(car.index, bogie_key, "vertical", lab), bb, pa, cb, pb, (0, 0, 1),
                           sec.vertical_damper_damping_Nspm, sec.vertical_damper_blowoff_force_N,
                           sec.damper_post_blowoff_ratio, v.mr_damper.vertical, v.actuator.vertical)

    coupler_front = _add_coupler_joints(layout, body, car_part, add_bush, bush_i, bush_f,
                                        float(model.opt.timestep))

    inter_car = _add_inter_car_dampers(layout, car_part, add_damper, len(damp_names))
    body_joints = _add_body_joints(layout, body, add_bush, bush_i, bush_f) if flexible else []
    _check_bars_only_jointed(layout, body, bush_i, damp_i)
    points = floor_points(layout)
    floor_point_i = [[(car_part(car, p[0]), dof(car_part(car, p[0]))) for p in points[c]]
                     for c, car in enumerate(layout.cars)]

    def arr(rows, dtype, ncol):
        a = np.array(rows, dtype=dtype).reshape(-1, ncol)
        return np.ascontiguousarray(a)

    return KernelTables(
        tyre_i=arr(tyre_i, np.int64, K.TI_NCOL), tyre_f=arr(tyre_f, np.float64, K.TF_NCOL),
        tyre_names=tyre_names, bogie_i=arr(bogie_i, np.int64, 2), bogie_names=bogie_names,
        car_i=arr(car_i, np.int64, 2), bush_i=arr(bush_i, np.int64, K.BU_NCOL),
        bush_f=arr(bush_f, np.float64, K.BF_NCOL), bush_names=bush_names,
        damp_i=arr(damp_i, np.int64, 5), damp_f=arr(damp_f, np.float64, K.DF_NCOL), damp_names=damp_names,
        coupler_front_bush=coupler_front, inter_car_dampers=inter_car,
        floor_point_i=np.ascontiguousarray(np.array(floor_point_i, dtype=np.int64).reshape(layout.n_cars, -1, 2)),
        body_joints=body_joints,
        free_i=arr([(b, dof(b)) for b in range(1, model.nbody)
                    if model.body_jntnum[b] and model.jnt_type[model.body_jntadr[b]] == mujoco.mjtJoint.mjJNT_FREE],
                   np.int64, 2),
    )
