"""Classical semi-active laws as policies with an SB3-like ``predict(obs)`` on the monorail envs.

A law needs, per controlled damper, the car body's absolute velocity (and for ADD its acceleration)
at the damper, the damper's relative velocity, and for groundhook the bogie's velocity. By default
they come from what a vehicle's own sensors give: the env's floor accelerometers, their leaky
integrals (``observe_velocity_estimate``) and the dampers' relative-velocity sensors
(``observe_damper_state``); roll rate, needed at the vertical dampers beside the centre line, is
integrated from the roll gyroscope channel here. The modal skyhook works on each car's rigid-body
modes instead, built from the floor velocities above both bogies and the roll rate.
``velocities="true"`` reads the simulator's exact velocities instead: the ideal-sensor case (not
always better: exact absolute velocities include the slow track-following motion that the leaky
estimate filters out, which the per-damper skyhook then fights). The law's desired force becomes
the normalised force command ``F / force_scale_N`` (``action_mode="force"``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy.signal import butter, sosfilt, sosfilt_zi

from ..names import damper_name, parse_damper_name
from ..resources import packaged_gains_file
from . import laws

#: Action modes whose action is a force added to the passive damper's: a law's desired force is
#: commanded there as its difference to the passive damper's force at the measured velocity
#: ("active": the actuator beside the damper, issue 29; "passive_offset": the semi-active damper
#: realises passive + offset, with the passive part at the instant's velocity, not the last sample's).
OFFSET_MODES = ("active", "passive_offset")
#: Env kwargs a classical policy needs (merged into whatever else the scenario sets).
REQUIRED_ENV_KWARGS = {"action_mode": "force", "observe_damper_state": True, "observe_velocity_estimate": True}


def required_env_kwargs(law: str) -> dict[str, Any]:
    """The env kwargs ``law`` needs: REQUIRED_ENV_KWARGS, with ``action_mode="active"`` for the laws
    of ``laws.ACTIVE_LAWS`` (whose forces only a force actuator can give; issue 29 §2)."""
    kwargs = dict(REQUIRED_ENV_KWARGS)
    if law in laws.ACTIVE_LAWS:
        kwargs["action_mode"] = "active"
    return kwargs
#: Time constant of the roll-rate leaky integrator (s), as the floor-velocity estimate's.
ROLL_RATE_TAU_S = 2.0
POINT_OF_BOGIE = {"front": 0, "rear": 2}  # floor point index above each bogie
FLOOR_POINTS = 3  # floor measuring points per car: above the front bogie, the centre, above the rear bogie
#: Optional keys of every law's gains, per damper group: a Butterworth high-pass on the absolute
#: velocities the law reads (corner in Hz; 0 or absent: none) and its order. Why: the leaky
#: integral of a floor accelerometer (time constant 2 s, about 0.08 Hz) turns a curve's steady
#: unbalanced lateral acceleration (0.4 m/s^2 on the R100 curve at 36 km/h) into a 0.8 m/s
#: "velocity" that the skyhook then fights; the active-lateral-suspension literature high-passes
#: the absolute velocity at 0.1-0.5 Hz (Goodall & Mei 2006; Orvnas 2010). A second order also
#: removes the ramp of the transitions, which a first order leaves as a steady offset. Measured
#: here, everywhere it costs the straights most of the law's gain (docs/control_operating_range.md):
#: the shipped gains use the curve-only high-pass below instead.
VELOCITY_FILTER_GAINS = ("velocity_highpass_hz", "velocity_highpass_order")
#: Optional gains keys (each group): the velocity high-pass applied only near curves. Where the
#: route map shows curvature or cant under the train or ``curve_lead_m`` ahead of it, and for
#: ``curve_hold_s`` after the last of it has passed (the leaky estimates' bias takes about three of
#: their 2 s time constants to fade), the law reads its velocities through a high-pass at
#: ``curve_highpass_hz``; on straight beam it reads them unfiltered, as tuned. The switch is a blend
#: with a first-order lag of ``CURVE_BLEND_TAU_S``, so no step enters the command.
CURVE_GAINS = ("curve_highpass_hz", "curve_highpass_order", "curve_lead_m", "curve_hold_s")
#: Optional gains key (each group): below this speed (km/h) the law's gains (every ``c_*`` key but
#: ``c_min`` and ``c_passive``, and ``gain``) are scaled by speed / this speed; 0 or absent: none.
#: Why: at low speed the beam excites the car at lower frequencies and less, and the skyhook tuned at
#: 80 km/h over-damps the body against the MR damper's off-state floor; halving the gains at
#: 20 km/h rode better than passive where the tuned gains rode worse (docs/control_operating_range.md).
SPEED_SCHEDULE_GAIN = "full_gain_speed_kmh"
#: Optional gains key (each group): the gains a speed schedule scales are also scaled by
#: ``(m / m_AW0) ** exponent``, m the train's mean car-body mass with its passengers (what the
#: vehicle bus's load weighing gives), m_AW0 the same empty; 0 or absent: none. Why: a skyhook's
#: damping ratio c / (2 sqrt(k m)) falls as the load rises; with air springs levelled by pressure
#: (k about proportional to m) an exponent of 1 holds it, with a fixed k one of 0.5.
LOAD_SCHEDULE_EXPONENT = "load_mass_exponent"
#: Gains keys a speed schedule leaves alone (the floor and the passive part are not skyhook gains).
UNSCHEDULED_GAINS = ("c_min", "c_passive")
#: Optional gains key (vertical group): relative roll damping near curves (N s/m; 0 or absent: none).
#: Where the curve weight of ``CURVE_GAINS`` is on (``curve_lead_m`` ahead, ``curve_hold_s`` after;
#: it needs no high-pass), each vertical damper adds ``-w c (v - v_pair) / 2`` to the law's force, v
#: the damper's extension rate and ``v_pair`` its partner's on the other side of the same bogie: it
#: asks for damping of the body's roll relative to the bogie and nothing else (bounce and pitch stay
#: the law's). The term is added after the law's semi-active clip: over each pair it only takes
#: energy out, but where one damper's sum would push, the MR damper gives its off-state force, as for
#: any command it cannot realise. Not speed-scheduled (``SPEED_SCHEDULE_GAIN`` scales ``c_*`` keys
#: only) and not tuned by ``monorail tune`` (the curve scan's rule chose it). Why: on a tight curve
#: the stabilizing tyres' peak load imbalance (D2) is the curving roll plus the roll the beam adds on
#: top of it; the skyhook damps the body's absolute roll, which leaves the relative roll that loads
#: the tyres free. Firming the dampers in cornering is what semi-active road cars do against roll;
#: firming all of them costs comfort on both axes, firming the roll alone little
#: (docs/control_operating_range.md, "Relative roll damping on curves").
CURVE_ROLL_GAIN = "curve_relative_roll_Nspm"
#: Optional gains key (vertical group, ``modal_skyhook`` only): near curves (the same curve weight w)
#: the modal roll skyhook gain ``c_roll`` is multiplied by ``1 - w (1 - scale)`` (0 <= scale <= 1;
#: absent or 1: unchanged). Why: the roll skyhook holds the body's absolute roll still by pushing
#: against the bogie, and what it pushes the stabilizing tyres carry: on the reference line's arcs the
#: law's vertical half raised the cars' D2 maximum where its lateral half did not (swept windows,
#: docs/control_operating_range.md, "Where on the line the law raises D2"). Not speed-scheduled,
#: not tuned by ``monorail tune``.
CURVE_ROLL_SKYHOOK_SCALE = "curve_roll_skyhook_scale"
#: Every optional key above: how the law estimates, schedules and handles curves, which ``monorail
#: tune`` leaves as they are.
SCHEDULE_AND_FILTER_GAINS = (*VELOCITY_FILTER_GAINS, *CURVE_GAINS, SPEED_SCHEDULE_GAIN, LOAD_SCHEDULE_EXPONENT,
                             CURVE_ROLL_GAIN, CURVE_ROLL_SKYHOOK_SCALE)
#: Time constant of the blend between unfiltered and curve-filtered velocities (s).
CURVE_BLEND_TAU_S = 0.5
#: Curvature (1/m) and cant (rad) below which the route map counts the beam as straight.
STRAIGHT_TOLERANCE = 1e-9
#: The gains each law reads, per damper group (the registry's, laws.REGISTRY).
REQUIRED_GAINS: dict[str, dict[str, tuple[str, ...]]] = {name: dict(law.gains) for name, law in laws.REGISTRY.items()}


def vertical_partners(action_names: Sequence[str]) -> np.ndarray:
    """For each controlled damper, the index of the vertical damper on the other side of the same
    bogie (-1: a lateral damper, or a partner that is not controlled)."""
    index = {name: i for i, name in enumerate(action_names)}
    out = np.full(len(action_names), -1)
    for i, name in enumerate(action_names):
        d = parse_damper_name(name)
        if d is not None and d.kind == "vertical" and d.side in ("l", "r"):
            other = damper_name(d.car, d.bogie, "vertical", "r" if d.side == "l" else "l")
            out[i] = index.get(other, -1)
    return out


def relative_roll_velocity(v_rel_mps: np.ndarray, partners: np.ndarray) -> np.ndarray:
    """Per controlled damper, half its extension rate's difference from its partner's across the bogie,
    ``(v - v_pair) / 2`` (m/s; ``partners`` from ``vertical_partners``): the body's roll relative to
    the bogie as that damper sees it; 0 where it has no partner (a lateral damper)."""
    v = np.asarray(v_rel_mps, dtype=float)
    return np.where(partners >= 0, 0.5 * (v - v[np.maximum(partners, 0)]), 0.0)


def body_point_velocity(data: Any, body: int, dof: int, offsets: np.ndarray) -> np.ndarray:
    """World-frame velocities (n, 3) of points fixed to a free-jointed body at body-frame ``offsets``
    (n, 3): the joint's linear velocity is in the world frame, its angular velocity in the body's."""
    rot = data.xmat[body].reshape(3, 3)
    omega = rot @ data.qvel[dof + 3:dof + 6]
    return data.qvel[dof:dof + 3] + np.cross(omega, np.atleast_2d(offsets) @ rot.T)


def gains_file() -> Path:
    """The gains file: ``$MONORAIL_GAINS_FILE`` if set (e.g. per-scenario gains that ``monorail tune --write``
    stored there), else agents/controllers.yaml."""
    override = os.environ.get("MONORAIL_GAINS_FILE")
    return Path(override) if override else packaged_gains_file()


def load_gains(path: str | Path | None = None) -> dict[str, dict[str, dict[str, float]]]:
    """Per-law gains for lateral and vertical dampers (``agents/controllers.yaml``)."""
    data = yaml.safe_load(Path(path or gains_file()).read_text()) or {}
    for law, groups in data.items():
        if law not in laws.LAWS:
            raise ValueError(f"controllers file: law {law!r} unknown; allowed: {list(laws.LAWS)}")
        for group, values in groups.items():
            if group not in ("lateral", "vertical"):
                raise ValueError(f"controllers file: {law}.{group}: groups are 'lateral' and 'vertical'")
            for key, value in values.items():
                try:  # PyYAML reads "3.0e4" (no exponent sign) as a string
                    values[key] = float(value)
                except (TypeError, ValueError):
                    raise ValueError(f"controllers file: {law}.{group}.{key} = {value!r}: expected a number") from None
    return data


def train_speed_kmh(env: Any) -> float:
    """The train's speed (km/h) as the vehicle bus gives it: the mean of the cars' speeds now (what
    the speed schedule and the residual gate read)."""
    from ..physics.kernel import CO_V

    return 3.6 * float(np.mean(np.abs(env.unwrapped.simulator.outputs["car_out"][:, CO_V])))


def load_mass_ratio(layout: Any) -> float:
    """The train's mean car-body mass with its passengers over the same empty (1 at AW0)."""
    m_pass = layout.vehicle.car_body.passenger_mass_kg
    loaded = sum(car.body_mass_kg for car in layout.cars)
    return float(loaded / (loaded - m_pass * sum(car.passengers for car in layout.cars)))


class CurveProximity:
    """Per car, a weight in [0, 1] that follows 1 while the route map shows curvature or cant from
    ``hold`` behind the car's rear end to ``lead_m`` ahead of its front end, else 0 (a first-order
    lag of ``CURVE_BLEND_TAU_S``); ``hold_s`` is turned into a distance at the car's speed.
    ``radius_below_m``: only curvature tighter than that radius counts (cant alone does not)."""

    def __init__(self, env: Any, lead_m: float, hold_s: float, radius_below_m: float | None = None) -> None:
        from ..physics.kernel import CO_S, CO_V

        u = env.unwrapped
        self._sim, self._dt, self._cols = u.simulator, float(u.dt), (CO_S, CO_V)
        a = self._sim.alignment
        if radius_below_m is None:
            curved = (np.abs(a.curvature_1pm) > STRAIGHT_TOLERANCE) | (np.abs(a.roll_rad) > STRAIGHT_TOLERANCE)
        else:
            curved = np.abs(a.curvature_1pm) > 1.0 / radius_below_m
        self._s, self._curved_count = a.s_m, np.cumsum(curved)
        x = self._sim.floor_point_offsets_m()[:, :, 0]
        self._front_m, self._rear_m = x.max(axis=1), x.min(axis=1)
        self._lead_m, self._hold_s = lead_m, hold_s
        self.reset()

    def reset(self) -> None:
        self._weight: np.ndarray | None = None

    def step(self) -> np.ndarray:
        car_out = self._sim.outputs["car_out"]
        s_car, v = car_out[:, self._cols[0]], car_out[:, self._cols[1]]
        ahead = np.interp(s_car + self._front_m + self._lead_m, self._s, self._curved_count)
        behind = np.interp(s_car + self._rear_m - np.abs(v) * self._hold_s, self._s, self._curved_count)
        target = (ahead - behind > 0.5).astype(float)
        if self._weight is None:
            self._weight = target
        self._weight = self._weight + self._dt / CURVE_BLEND_TAU_S * (target - self._weight)
        return self._weight


class QuasiStaticVertical:
    """Per car and floor point, what the route map and the bus speed say the vertical floor
    accelerometer reads on a graded beam that is not the body's motion: a vertical curve's
    centripetal acceleration ``v^2 dgamma/ds`` (+ in a sag, gamma = atan(grade)) and the weight's
    component that the pitched body no longer reads as g, ``g (cos gamma - 1)`` (-0.018 m/s^2 at
    6 %); and its leaky integral with the env's velocity estimate's time constant, which the law
    subtracts from that estimate. Why: the leaky estimate turns a 3 000 m crest at 80 km/h (0.16 m/s^2
    for 10 s) into a 0.3 m/s "velocity" that the skyhook then fights (docs/robustness.md, the graded
    line). ``for_env`` gives None on a level beam, where it would subtract zeros."""

    def __init__(self, env: Any) -> None:
        from ..physics.kernel import CO_S, CO_V
        from ..physics.simulator import VELOCITY_ESTIMATE_TAU_S
        from ..vehicle.layout import GRAVITY_MPS2

        u = env.unwrapped
        self._sim, self._dt, self._cols = u.simulator, float(u.dt), (CO_S, CO_V)
        a = self._sim.alignment
        gamma = np.arctan(a.grade)
        self._s, self._gamma, self._rate = a.s_m, gamma, np.gradient(gamma, a.ds_m)
        self._x = self._sim.floor_point_offsets_m()[:, :, 0]  # (n_cars, 3), forward of each car's centre
        self._tau, self._g = VELOCITY_ESTIMATE_TAU_S, GRAVITY_MPS2
        self.reset()

    @classmethod
    def for_env(cls, env: Any) -> QuasiStaticVertical | None:
        """The compensation for the env's present beam; None where it is level."""
        return cls(env) if np.any(env.unwrapped.simulator.alignment.grade != 0.0) else None

    def reset(self) -> None:
        """Start anew: the first step starts the integral at its steady state for that reading (the
        env's estimate has run through the settle before the episode's first step)."""
        self._velocity: np.ndarray | None = None

    def acceleration_mps2(self) -> np.ndarray:
        """The quasi-static vertical reading at each floor point now (n_cars, 3; m/s^2)."""
        car_out = self._sim.outputs["car_out"]
        s = car_out[:, self._cols[0]][:, None] + self._x
        v = car_out[:, self._cols[1]][:, None]
        return v * v * np.interp(s, self._s, self._rate) + self._g * (np.cos(np.interp(s, self._s, self._gamma)) - 1)

    def step(self) -> np.ndarray:
        """Advance one control step: the leaky integral of ``acceleration_mps2`` (n_cars, 3; m/s)."""
        a = self.acceleration_mps2()
        if self._velocity is None:
            self._velocity = self._tau * a
        else:
            self._velocity = self._velocity + self._dt * a - self._dt / self._tau * self._velocity
        return self._velocity


class VelocityHighPass:
    """A Butterworth high-pass per channel, run sample by sample at the control rate (its state kept
    between calls; ``reset`` at each episode start). A corner of 0 passes the signal unchanged."""

    def __init__(self, name: str, corner_hz: float, order: float, dt_s: float, n_channels: int) -> None:
        nyquist_hz = 0.5 / dt_s
        if not 0.0 <= corner_hz < nyquist_hz:
            raise ValueError(f"{name}.velocity_highpass_hz = {corner_hz!r}: must be in [0, {nyquist_hz:g}) Hz "
                             "(0: no filter; below the control rate's Nyquist frequency)")
        if order not in (1, 2, 3, 4):
            raise ValueError(f"{name}.velocity_highpass_order = {order!r}: allowed values are 1, 2, 3, 4")
        self.sos = None if corner_hz == 0.0 else butter(int(order), corner_hz, btype="highpass", fs=1.0 / dt_s,
                                                         output="sos")
        self.n_channels = n_channels
        self.reset()

    def reset(self) -> None:
        """Forget the state: the next sample starts the filter as if it had always been at that value
        (a high-pass's steady state, output 0), so an episode's first estimate makes no transient."""
        self._state: np.ndarray | None = None

    def __call__(self, x: np.ndarray) -> np.ndarray:
        if self.sos is None:
            return x
        row = np.reshape(np.asarray(x, float), (1, self.n_channels))
        if self._state is None:
            self._state = sosfilt_zi(self.sos)[:, :, None] * row
        y, self._state = sosfilt(self.sos, row, axis=0, zi=self._state)
        return y[0].reshape(np.shape(x))


@dataclass
class ClassicalPolicy:
    """A classical law driving every controlled damper of ``env`` (an unwrapped MonorailTrainEnv)."""

    env: Any
    law: str
    gains: dict[str, dict[str, float]] | None = None
    velocities: str = "estimated"
    _roll_rate: np.ndarray = field(init=False, repr=False)  # set by reset()

    def __post_init__(self) -> None:
        if self.law not in laws.LAWS:
            raise ValueError(f"law = {self.law!r}: allowed values are {list(laws.LAWS)}")
        if self.velocities not in ("estimated", "true"):
            raise ValueError(f"velocities = {self.velocities!r}: allowed values are 'estimated', 'true'")
        env = self.env.unwrapped
        for key, value in required_env_kwargs(self.law).items():
            have = env.config.get(key, getattr(env, key, None))
            if key == "action_mode" and value == "force" and have == "passive_offset":
                continue  # the same force as an offset on the passive damper's (OFFSET_MODES)
            if have != value:
                raise ValueError(f"the env needs {key}={value!r} for the classical policy {self.law!r} (see "
                                 "required_env_kwargs)")
        self.gains = self.gains or load_gains()[self.law]
        for group, keys in REQUIRED_GAINS[self.law].items():
            missing = [k for k in keys if k not in self.gains.get(group, {})]
            if missing:
                raise ValueError(f"gains of {self.law}: {group} needs {list(keys)}; missing {missing}")
        self._parse_dampers()
        self._make_filters()
        for group, g in self.gains.items():
            exponent = g.get(LOAD_SCHEDULE_EXPONENT, 0.0)
            if isinstance(exponent, bool) or not isinstance(exponent, int | float) or not (
                    math.isfinite(exponent) and 0.0 <= exponent <= 2.0):
                raise ValueError(f"{self.law}.{group}.{LOAD_SCHEDULE_EXPONENT} = {exponent!r}: must be a number in "
                                 "[0, 2] (0: no load schedule)")
        self._bound: tuple[Any, Any] | None = None
        self.reset()

    def _bind(self) -> None:
        """The parts that read the env's present simulator and beam (its route map, its train's load):
        built again when either has changed since, e.g. a line env's reset onto another route, or
        onto another load case's simulator."""
        env = self.env.unwrapped
        sim = env.simulator
        if self._bound is not None and self._bound[0] is sim and self._bound[1] is sim.alignment:
            return
        self._bound = (sim, sim.alignment)  # the objects, not their ids: an id may be reused
        self._curve = None if self._curve_lead_hold is None else CurveProximity(env, *self._curve_lead_hold)
        self._quasi_static = QuasiStaticVertical.for_env(env) if self.velocities == "estimated" else None
        self._load_ratio = load_mass_ratio(sim.layout)

    def _make_filters(self) -> None:
        """The velocity high-passes of each damper group (``VELOCITY_FILTER_GAINS``): on the cars'
        floor velocities of that direction, the roll rate, and (exact velocities) each damper's; and
        the curve high-passes (``CURVE_GAINS``) on the floor velocities and roll rate only."""
        env = self.env.unwrapped
        n_cars = env.simulator.scenario.n_cars
        self._filters: dict[str, dict[str, VelocityHighPass]] = {}
        self._curve_filters: dict[str, dict[str, VelocityHighPass]] = {}
        curve_params = []
        for group in ("lateral", "vertical"):
            g = self._gains.get(group, {})
            name = f"{self.law}.{group}"
            n_dampers = int(np.count_nonzero(self._lateral if group == "lateral" else ~self._lateral))
            body = (("floor", n_cars * FLOOR_POINTS), ("roll", n_cars))
            corner, order = g.get("velocity_highpass_hz", 0.0), g.get("velocity_highpass_order", 2.0)
            self._filters[group] = {key: VelocityHighPass(name, corner, order, env.dt, n)
                                    for key, n in (*body, ("damper", max(n_dampers, 1)))}
            corner, order = g.get("curve_highpass_hz", 0.0), g.get("curve_highpass_order", 2.0)
            self._curve_filters[group] = {key: VelocityHighPass(name, corner, order, env.dt, n) for key, n in body}
            if corner > 0.0 or g.get(CURVE_ROLL_GAIN, 0.0) > 0.0 or g.get(CURVE_ROLL_SKYHOOK_SCALE, 1.0) != 1.0:
                curve_params.append((g.get("curve_lead_m", 0.0), g.get("curve_hold_s", 0.0)))
        self._curve = None
        for key in (CURVE_ROLL_GAIN, CURVE_ROLL_SKYHOOK_SCALE):  # the vertical dampers carry the roll
            if key in self._gains.get("lateral", {}):
                raise ValueError(f"{self.law}.lateral.{key}: a vertical-group gain (the vertical dampers damp the "
                                 "roll)")
        roll_c = self._gains.get("vertical", {}).get(CURVE_ROLL_GAIN, 0.0)
        if not (math.isfinite(roll_c) and roll_c >= 0.0):
            raise ValueError(f"{self.law}.vertical.{CURVE_ROLL_GAIN} = {roll_c!r}: must be a finite number >= 0 "
                             "(N s/m)")
        self._check_roll_skyhook_scale()
        alone = [n for n, lateral, pair in zip(env.action_names, self._lateral, self._roll_pair, strict=True)
                 if not lateral and pair < 0]
        if roll_c > 0.0 and alone:
            raise ValueError(f"{self.law}.vertical.{CURVE_ROLL_GAIN}: controlled vertical damper {alone[0]!r} needs "
                             "its partner on the other side of the same bogie controlled too")
        if curve_params:
            if len(set(curve_params)) > 1:
                raise ValueError(f"{self.law}: curve_lead_m and curve_hold_s must be the same in both groups "
                                 f"(got {curve_params})")
            lead, hold = curve_params[0]
            if lead < 0.0 or hold < 0.0:
                raise ValueError(f"{self.law}: curve_lead_m = {lead!r}, curve_hold_s = {hold!r}: must be >= 0")
            self._curve_lead_hold: tuple[float, float] | None = (lead, hold)
        else:
            self._curve_lead_hold = None

    def _check_roll_skyhook_scale(self) -> None:
        if CURVE_ROLL_SKYHOOK_SCALE not in self._gains.get("vertical", {}):
            return
        scale = self._gains["vertical"][CURVE_ROLL_SKYHOOK_SCALE]
        if self.law != "modal_skyhook":
            raise ValueError(f"{self.law}.vertical.{CURVE_ROLL_SKYHOOK_SCALE}: only modal_skyhook has a roll "
                             "skyhook gain (c_roll) to scale")
        number = not isinstance(scale, bool) and isinstance(scale, (int, float))
        if not (number and math.isfinite(scale) and 0.0 <= scale <= 1.0):
            raise ValueError(f"{self.law}.vertical.{CURVE_ROLL_SKYHOOK_SCALE} = {scale!r}: must be a number "
                             "from 0 to 1")

    def _parse_dampers(self) -> None:
        env = self.env.unwrapped
        sim = env.simulator
        names = env.action_names
        cars: list[int] = []
        points: list[int] = []
        side_y: list[float] = []
        self._group: list[str] = []
        for name in names:
            damper = parse_damper_name(name)
            if damper is None:
                raise ValueError(f"controlled damper {name!r}: not a lateral or vertical secondary damper")
            cars.append(damper.car)
            points.append(POINT_OF_BOGIE[damper.bogie])
            self._group.append(damper.kind)
            row = sim.damper_names.index(name)
            side_y.append(float(sim.damper_car_body_point_m[row, 1]))  # lateral offset of the damper
        self._car = np.array(cars)
        self._point = np.array(points)
        self._roll_pair = vertical_partners(names)
        self._lateral = np.array([g == "lateral" for g in self._group])
        self._side_y = np.array(side_y)
        self._ctrl_rows = np.array([sim.damper_names.index(n) for n in names])
        self._scale = np.asarray(env.force_scale_N, dtype=float)
        # the offset modes' action is an offset on the passive damper's force (issue 29 §2): its law per slot
        self._active = env.config["action_mode"] in OFFSET_MODES
        self._passive_law = controlled_passive_law(env)

    @property
    def _gains(self) -> dict[str, dict[str, float]]:
        """``gains``, which __post_init__ has filled in (never None after it)."""
        assert self.gains is not None
        return self.gains

    def reset(self) -> None:
        """Forget the roll-rate integral and the curve weight, and read the route map and the load
        again where the env's simulator or beam has changed (call at the start of every episode).
        A reset option that changes the controlled dampers, ``n_cars``, ``ctrl_dt``, the vehicle or
        the action mode needs a new policy: the dampers and filters are read at construction."""
        self._bind()
        self._roll_rate = np.zeros(self.env.unwrapped.simulator.scenario.n_cars)
        self._curve_weight = np.zeros_like(self._roll_rate)
        for part in (getattr(self, "_curve", None), getattr(self, "_quasi_static", None)):
            if part is not None:
                part.reset()
        for bank in (getattr(self, "_filters", {}), getattr(self, "_curve_filters", {})):
            for filters in bank.values():
                for f in filters.values():
                    f.reset()

    def _signals(self, obs: np.ndarray) -> tuple[np.ndarray, ...]:
        """(v_body, v_rel, a_body) along each controlled damper's axis, then for the modal law the
        cars' floor velocities (n_cars, 3 points, [vertical, lateral]) and roll rates (rad/s) as the
        lateral and as the vertical dampers see them: every absolute velocity through its group's
        high-pass (``VELOCITY_FILTER_GAINS``)."""
        env = self.env.unwrapped
        s = env.observation_structure
        n_cars = env.simulator.scenario.n_cars
        acc = obs[s["floor_acceleration"]].reshape(n_cars, FLOOR_POINTS, 2)  # vertical, lateral
        ang = obs[s["angular_acceleration"]].reshape(n_cars, 3)
        vel = obs[s["floor_velocity_estimate"]].reshape(n_cars, FLOOR_POINTS, 2).astype(float)
        if self._quasi_static is not None:  # a graded beam: its predicted reading out of the vertical estimate
            vel[:, :, 0] -= self._quasi_static.step()
        v_rel = np.asarray(obs[s["damper_velocity"]], dtype=float)
        dt = env.dt
        self._roll_rate += dt * ang[:, 0] - dt / ROLL_RATE_TAU_S * self._roll_rate
        roll = self._roll_rate
        direction = np.where(self._lateral, 1, 0)
        a_body = acc[self._car, self._point, direction].astype(float)
        if self.velocities == "true":
            v_exact, v_rel = self._true_velocities()
            vel, roll = self._true_floor_velocities()
        lat, ver = self._filters["lateral"], self._filters["vertical"]
        vel = np.stack([ver["floor"](vel[:, :, 0]), lat["floor"](vel[:, :, 1])], axis=-1)
        roll_lat, roll_ver = lat["roll"](roll), ver["roll"](roll)
        if self._curve is not None:  # near curves, the curve high-pass on top, blended in per car
            w = self._curve_weight = self._curve.step()
            c_lat, c_ver = self._curve_filters["lateral"], self._curve_filters["vertical"]
            near = np.stack([c_ver["floor"](vel[:, :, 0]), c_lat["floor"](vel[:, :, 1])], axis=-1)
            vel = vel + w[:, None, None] * (near - vel)
            roll_lat = roll_lat + w * (c_lat["roll"](roll_lat) - roll_lat)
            roll_ver = roll_ver + w * (c_ver["roll"](roll_ver) - roll_ver)
        if self.velocities == "true":
            v_body = np.empty_like(v_exact)
            for mask, filters in ((self._lateral, lat), (~self._lateral, ver)):
                if mask.any():
                    v_body[mask] = filters["damper"](v_exact[mask])
        else:
            v_body = vel[self._car, self._point, direction]
            v_body = v_body + np.where(self._lateral, 0.0, roll_ver[self._car] * self._side_y)
        return v_body, v_rel, a_body, vel, roll_lat, roll_ver

    def _true_floor_velocities(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact floor-point velocities in each car body's frame (n_cars, 3, [vertical, lateral]) and
        the exact roll rates, from the simulator state."""
        sim = self.env.unwrapped.simulator
        d = sim.data
        points = sim.floor_point_offsets_m()  # body frame, (n_cars, 3 points, xyz)
        vel = np.empty((len(points), 3, 2))
        roll = np.empty(len(points))
        for c, (body, dof) in enumerate(sim.tables.car_i):
            v_local = body_point_velocity(d, body, dof, points[c]) @ d.xmat[body].reshape(3, 3)
            vel[c, :, 0], vel[c, :, 1] = v_local[:, 2], v_local[:, 1]
            roll[c] = d.qvel[dof + 3]  # body-frame angular velocity about the car's x axis
        return vel, roll

    def _true_velocities(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact body-side and relative velocities along each damper axis, from the simulator state."""
        sim = self.env.unwrapped.simulator
        d = sim.data
        t = sim.tables
        v_body = np.empty(len(self._ctrl_rows))
        for i, row in enumerate(self._ctrl_rows):
            a_body, _, b_body, b_dof = t.damp_i[row, :4]
            v = body_point_velocity(d, b_body, b_dof, sim.damper_car_body_point_m[row])[0]
            axis = d.xmat[a_body].reshape(3, 3) @ sim.damper_axis[row]
            v_body[i] = float(v @ axis)
        return v_body, sim.damper_velocity_mps[self._ctrl_rows]

    def _modal_skyhook_shares(self, vel: np.ndarray, roll: np.ndarray, roll_vertical: np.ndarray | None = None,
                              gains: dict[str, dict[str, float]] | None = None) -> np.ndarray:
        """Each damper's share of the modal skyhook forces (N), from the cars' floor velocities
        ``vel`` (n_cars, 3 points, [vertical, lateral]) and roll rates ``roll`` (as the vertical
        dampers see them: ``roll_vertical``, default ``roll``), with ``gains`` (default the policy's).

        Per car: sway and yaw from the floor points above the bogies (mean and half difference of
        their lateral velocities), bounce and pitch likewise from their vertical velocities, roll
        from the roll rate. A lateral damper is asked for ``-(c_sway (v_sway + h phi') + c_yaw v_yaw)``
        with ``h = sway_point_below_floor_m`` (so the law damps the sway of a point that far below
        the floor, mixing in roll); a vertical damper at lateral offset y for
        ``-(c_bounce v_bounce + c_pitch v_pitch + c_roll y phi')``; yaw and pitch terms change sign
        between the front and rear bogie.
        """
        lateral, vertical = (gains or self._gains)["lateral"], (gains or self._gains)["vertical"]
        front_minus_rear = np.where(self._point == POINT_OF_BOGIE["front"], 1.0, -1.0)
        front, rear = POINT_OF_BOGIE["front"], POINT_OF_BOGIE["rear"]
        mean = 0.5 * (vel[:, front] + vel[:, rear])  # (n_cars, [vertical, lateral])
        half_diff = 0.5 * (vel[:, front] - vel[:, rear])
        car = self._car
        f_lat = -(lateral["c_sway"] * (mean[car, 1] + lateral["sway_point_below_floor_m"] * roll[car])
                  + lateral["c_yaw"] * front_minus_rear * half_diff[car, 1])
        roll_v = roll if roll_vertical is None else roll_vertical
        f_ver = -(vertical["c_bounce"] * mean[car, 0] + vertical["c_pitch"] * front_minus_rear * half_diff[car, 0]
                  + vertical["c_roll"] * self._side_y * roll_v[car])
        return np.where(self._lateral, f_lat, f_ver)

    def _scheduled_gains(self) -> dict[str, dict[str, float]]:
        """The gains at the train's speed (``SPEED_SCHEDULE_GAIN``; the mean of the cars' speeds, as
        the vehicle bus gives it): unchanged where a group has no schedule."""
        out = {}
        speed_kmh = None
        for group, g in self._gains.items():
            full = g.get(SPEED_SCHEDULE_GAIN, 0.0)
            exponent = g.get(LOAD_SCHEDULE_EXPONENT, 0.0)
            if full <= 0.0 and exponent == 0.0:
                out[group] = g
                continue
            scale = 1.0
            if full > 0.0:
                if speed_kmh is None:
                    speed_kmh = train_speed_kmh(self.env)
                scale = min(1.0, speed_kmh / full)
            if exponent != 0.0:
                scale *= self._load_ratio**exponent
            out[group] = {k: v * scale if (k.startswith("c_") and k not in UNSCHEDULED_GAINS) or k == "gain" else v
                          for k, v in g.items()}
        return out

    def desired_force(self, obs: np.ndarray) -> np.ndarray:
        v_body, v_rel, a_body, floor_vel, roll_lat, roll_ver = self._signals(obs)
        out = np.empty_like(v_rel)
        gains = self._scheduled_gains()
        shares = None
        if self.law == "modal_skyhook":
            scale = gains["vertical"].get(CURVE_ROLL_SKYHOOK_SCALE, 1.0)
            roll_sky = roll_ver if scale == 1.0 else roll_ver * (1.0 - self._curve_weight * (1.0 - scale))
            shares = self._modal_skyhook_shares(floor_vel, roll_lat, roll_sky, gains=gains)
        law = laws.REGISTRY[self.law]
        for group in ("lateral", "vertical"):
            mask = self._lateral if group == "lateral" else ~self._lateral
            if not mask.any():
                continue
            vb, vr = v_body[mask], v_rel[mask]
            signals = laws.Signals(v_body=vb, v_wheel=vb - vr, v_rel=vr, a_body=a_body[mask],
                                   modal_share=None if shares is None else shares[mask])
            out[mask] = law.force(signals, gains[group])
        roll_c = gains.get("vertical", {}).get(CURVE_ROLL_GAIN, 0.0)
        if roll_c > 0.0:  # the relative roll near curves, on the vertical dampers only (0 for the lateral)
            out = out - self._curve_weight[self._car] * roll_c * relative_roll_velocity(v_rel, self._roll_pair)
        return out

    def predict(self, obs: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """Normalised force commands for ``obs``. Call it once per env step: it advances the
        roll-rate integrator (``reset`` at each episode start)."""
        obs = np.asarray(obs, dtype=float)
        force = self.desired_force(obs)
        if self._active:  # the actuator gives what the passive damper beside it does not
            v_rel = obs[self.env.unwrapped.observation_structure["damper_velocity"]]
            force = force - passive_damper_force_N(v_rel, *self._passive_law.T)
        return np.clip(force / self._scale, -1.0, 1.0).astype(np.float32), None


def controlled_passive_law(env: Any) -> np.ndarray:
    """Per controlled damper of ``env`` (in its action order), the hydraulic damper's damping (N s/m),
    blow-off force (N) and post-blow-off ratio: the rows of ``passive_damper_force_N``'s last three
    arguments (``passive_damper_force_N(v, *law.T)``)."""
    from ..physics.kernel import DF_BLOW, DF_C, DF_POST

    u = env.unwrapped
    rows = [u.simulator.damper_names.index(n) for n in u.action_names]
    return u.simulator.tables.damp_f[rows][:, [DF_C, DF_BLOW, DF_POST]]


def passive_damper_force_N(v_rel_mps: np.ndarray, c_Nspm: np.ndarray, blowoff_N: np.ndarray,
                           post_ratio: np.ndarray) -> np.ndarray:
    """The hydraulic damper's force on the car body (N) at extension rate v (m/s), vectorised: the
    kernel's ``passive_damper_force`` (linear up to the blow-off force, then the post-blow-off slope)."""
    v = np.asarray(v_rel_mps, dtype=float)
    f = c_Nspm * np.abs(v)
    f = np.where(f > blowoff_N, blowoff_N + post_ratio * (f - blowoff_N), f)
    return np.where(v > 0, -f, f)
