"""The Gymnasium environment: semi-active MR-damper control of a straddle monorail train.

One class serves every registered id (see ``monorail_env.envs.ENV_SPECS``); the ids differ only in
their constructor kwargs. The physics is ``TrainSimulator``: the force kernel runs inside
``mj_step``, so one env step is ``ctrl_dt / sim_dt`` physics steps in compiled code plus a few
small numpy operations for the observation, the reward and ``info``.

The class holds the Gymnasium API, the settings and the step's phases; each job has a module of
its own: the reward's terms ``envs/reward.py``, the observation's blocks and sensor noise
``envs/observation.py``, the controlled dampers ``envs/dampers.py``, the passive twin
``envs/twin.py``, and the step's compiled reads ``envs/step_statistics.py``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import textwrap
from collections.abc import Mapping, Sequence
from typing import Any, Generic, TypeVar, overload

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from .. import names
from ..aero.wind import WindConfig
from ..config import ConfigError, ScenarioConfig, load_vehicle
from ..config.schema import DEFAULT_VEHICLE
from ..metrics.sperling import sperling_from_weighted_rms
from ..physics import compile_cache
from ..physics.kernel import compute_forces
from ..physics.readout import all_finite
from ..physics.simulator import START_MARGIN_M, SimulationDiverged, TrainSimulator
from ..sensors.accelerometers import POINTS
from ..vehicle.layout import GRAVITY_MPS2
from . import observation, twin
from .action_modes import DAMPING_RATIO_MAX as DAMPING_RATIO_MAX  # re-exported (deprecated name)
from .action_modes import FORCE_RATIO_MAX as FORCE_RATIO_MAX  # re-exported
from .action_modes import MODE_BY_NAME
from .action_modes import damping_ratio as damping_ratio  # re-exported (deprecated name)
from .action_modes import force_ratio as force_ratio  # re-exported
from .dampers import DAMPER_GROUPS as DAMPER_GROUPS  # re-exported
from .dampers import REFERENCE_DAMPER_VELOCITY_MPS as REFERENCE_DAMPER_VELOCITY_MPS  # re-exported
from .dampers import select_dampers
from .rendering import TrainRenderer
from .reward import MAX_D2_EXCESS_POWER as MAX_D2_EXCESS_POWER  # re-exported
from .reward import REFERENCE_DAMPER_POWER_W as REFERENCE_DAMPER_POWER_W  # re-exported
from .reward import REFERENCE_SPERLING as REFERENCE_SPERLING  # re-exported
from .reward import REFERENCE_WEIGHTED_MEAN_SQUARE as REFERENCE_WEIGHTED_MEAN_SQUARE  # re-exported
from .reward import REWARD_TERMS as REWARD_TERMS  # re-exported
from .reward import d2_cost as d2_cost  # re-exported
from .reward import d2_excess as d2_excess  # re-exported
from .reward import d2_penalty as d2_penalty  # re-exported
from .reward import diverged_reward, termination_term, train_reward
from .settings import COMFORT_BASELINES as COMFORT_BASELINES  # re-exported
from .settings import INFO_LEVELS as INFO_LEVELS  # re-exported
from .settings import MAX_SIM_DT_S as MAX_SIM_DT_S  # re-exported
from .settings import RENDER_MODES, RESET_OPTIONS, EnvSettings
from .step_statistics import bogie_safety, clip_finite_action, end_of_step
from .threads import PhysicsPool, usable_cores
from .twin import TWIN_THREAD_MIN_CARS as TWIN_THREAD_MIN_CARS  # re-exported

#: D2 at which a stabilizing tyre's load is zero: it lifts off (by D2's definition; the episode ends there).
LIFT_OFF_D2 = 1.0

#: ``reward.REFERENCE_WEIGHTED_MEAN_SQUARE`` (m^2/s^4) by its earlier name ("ms": mean square).
REFERENCE_WEIGHTED_MS = REFERENCE_WEIGHTED_MEAN_SQUARE
T = TypeVar("T")
# What _step_begin leaves for _step_physics and _step_end: (action mode, damper command, divergence)
_PendingStep = tuple[str, np.ndarray | None, SimulationDiverged | None]


def _settling_diverged(settings: EnvSettings, exc: Exception) -> SimulationDiverged:
    return SimulationDiverged(
        f"the train diverged while settling into equilibrium (sim_dt = {settings.sim_dt} s, speed_kmh = "
        f"{settings.speed_kmh}, track_class = {settings.track_class!r}): {exc}"
    )


class Setting(Generic[T]):
    """An env attribute that reads its setting of the same name off ``env.settings`` (the one place
    the settings live); ``settable``: assigning it replaces the settings with that value, checked."""

    def __init__(self, *, settable: bool = False) -> None:
        self.settable = settable
        self.name = ""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    @overload
    def __get__(self, env: None, owner: type) -> Setting[T]: ...
    @overload
    def __get__(self, env: object, owner: type) -> T: ...
    def __get__(self, env: object | None, owner: type) -> Setting[T] | T:
        if env is None:
            return self
        value: T = getattr(env.settings, self.name)  # type: ignore[attr-defined]
        return value

    def __set__(self, env: Any, value: T) -> None:
        if not self.settable:
            raise AttributeError(f"{self.name} is a setting of the env: read-only (reset(options=...) changes the "
                                 f"reset options {list(RESET_OPTIONS)}, a new env any other)")
        env.settings = dataclasses.replace(env.settings, **{self.name: value})


class MonorailTrainEnv(gym.Env[np.ndarray, np.ndarray], EzPickle):
    r"""Semi-active (MR) damper control of a straddle-type monorail train on a rough beam.

    ## Description
    A single car or an N-car train (Chongqing Line 3 type: rubber running tyres on a concrete beam,
    guide and stabilizing tyres on its sides, bar couplers) runs at a set speed, held by a speed
    controller, along a straight or curved beam with ISO 8608 irregularity. The agent commands the
    secondary dampers, which are magnetorheological (MR) dampers: they can only dissipate, so the
    controller chooses how hard each damper resists, never the direction it pushes. The aim is ride
    comfort (low Sperling index on the car floor) without letting the stabilizing tyres unload
    (overturning coefficient D2 below its 0.8 limit).

    ## Action Space
    ``Box(-1, 1, (n_dampers,), float32)``: one action per controlled damper, in ``action_names``
    order. Default (``controlled_dampers="all"``): per bogie the lateral damper and the left and
    right vertical dampers, car by car from the head, front bogie first (24 actions for 4 cars).
    ``"lateral"`` or ``"vertical"`` control only those; a list of damper names
    (``car{c}_{front|rear}_bogie_{lateral_damper|vertical_damper_l|vertical_damper_r}``) controls
    exactly those, in that order. Dampers that are not controlled stay passive hydraulic dampers,
    as do the vehicle option ``inter_car_damper``'s dampers between the car bodies, which are never
    controlled (the spaces are the same with it on).

    Actions outside [-1, 1] are clipped to it (``info`` then shows the clipped command); NaN or inf
    entries and arrays of the wrong shape raise ``ValueError`` naming the index (or the shape).

    * ``action_mode="force"``: the action is a signed force command, ``F_cmd = a * F_scale`` (N) on
      the car body along the damper axis (+ pushes the body left for a lateral damper, up for a
      vertical one), with ``F_scale`` (``force_scale_N``) the full-current force at 0.1 m/s
      (12.8 kN lateral, 6.6 kN vertical with the default parameters). The damper realises the
      feasible force closest to the lagged command: opposite to its relative velocity, with magnitude
      between its off-state force ``F_min(v)`` and full-current force ``F_max(v)``. This is what any
      active law (skyhook, LQR, ...) outputs; a command the damper cannot produce (pushing instead
      of resisting) gives ``F_min(v)``. Action 0 therefore means "MR damper off" (zero current), the softest setting;
      measured on the defaults it rides close to the passive dampers (Sperling within about 0.15).
    * ``action_mode="damping"``: the action sets how hard each damper resists
      relative to the passive hydraulic damper it replaces. The damper is asked for ``r(a)`` times
      the passive damper's force at its current velocity, ``r = 1 + a`` for ``a <= 0`` (0 is the
      passive damper, -1 the MR damper's off state) and ``r = 8**a`` above (+1: eight times,
      capped by the full-current force), and realises the feasible dissipative force closest to
      that, ``min(max(r |F_passive(v)|, F_min(v)), F_max(v))`` opposite to v. The ratio passes the
      20 ms lag (the coil's field); the force follows the velocity at once, as the hydraulic
      damper's does, so an untrained policy (action 0) rides as the passive train does (measured:
      Sperling within 0.05 %). ``info["commanded_damping_ratio"]`` holds ``r``.
    * ``action_mode="passive_offset"`` (the v1 default): the action is a force added to the passive
      damper's:
      the damper is asked for ``F_passive(v) + a * F_scale`` (``F_scale`` as in force mode, the
      offset lagged 20 ms, the passive part following the velocity at once) and realises the
      feasible dissipative force closest to it. Action 0 is the passive damper (where the MR can
      produce its force), and a controller that adds an active law's force (skyhook's ``-c v_abs``)
      is a linear function of the observations.
    * ``action_mode="current"``: the action is the normalised coil current,
      ``I = (a + 1) / 2 * I_max`` (A, ``I_max`` = 2 A): -1 is off, 0 is half current, +1 is full.
    * ``action_mode="active"`` (fully active, issue 29 §2; docs/active.md): a force actuator in each
      controlled slot, in parallel with the passive damper (or replacing it, per vehicle file:
      ``vehicle.actuator``), adds ``a * F_limit`` (its force limit, 10 kN lateral, 8 kN vertical by
      default) to the passive damper's force, and may push as well as resist: the command is clipped
      to the force limit, lagged first order (10 Hz), and faded out where it would push the stroke
      past its limit (3 cm lateral, 4 cm vertical). Action 0 is the passive damper.
      ``info["actuator_force"]`` (N) and ``info["actuator_electric_power"]`` (W, the step's mean; one
      efficiency, 0.8, for motoring and regeneration) report it per controlled damper.
    * ``action_mode="passive"``: the baseline; actions are validated and ignored, and every damper
      is the passive hydraulic damper (same reward and summary, for comparison).

    The MR model is Bingham with a smooth sign, ``|F| = c0(I)|v| + f_c(I) tanh(|v|/v0)``, and the
    command passes a first-order lag (20 ms) for the coil current and field build-up. ``info``
    reports the commanded force (or current), the realised force and the dissipated power.

    ## Observation Space
    ``Box(-inf, inf, (n,), float32)``, what a vehicle's floor sensors would read at the end of the
    step (the last physics step's accelerations), car by car from the head:

    * ``floor_acceleration`` (m/s^2): per car, at the floor above the front bogie, at the centre and
      above the rear bogie, vertical then lateral (car-body frame, static 1 g removed): 6 per car;
    * ``angular_acceleration`` (rad/s^2): per car roll, pitch, yaw: 3 per car;
    * optional, off by default: ``damper_velocity`` (m/s, extension +) and ``damper_stroke`` (m)
      of each controlled damper (``observe_damper_state``), ``previous_action`` (the clipped one,
      ``observe_previous_action``), ``speed`` (train mean, m/s, ``observe_speed``), and
      ``floor_velocity_estimate`` (m/s, ``observe_velocity_estimate``): the floor accelerations
      leaky-integrated at the physics rate (time constant 2 s), vertical then lateral per point, as a
      semi-active controller would estimate absolute velocities from its accelerometers;
      ``angular_velocity`` (rad/s, ``observe_angular_velocity``): per car the roll, pitch and yaw
      rates in the car-body frame, as rate gyros on the floor read them;
      ``stabilizing_imbalance`` (``observe_stabilizing_imbalance``): per bogie, front then rear, the
      signed load imbalance of its stabilizing tyres, ``(F_l - F_r) / (F_l + F_r)`` (|.| is D2; 0 when
      both are unloaded), as load cells or strain gauges on the stabilizing-wheel arms would read it.

    ``observation_structure`` maps these names to their slices; ``observation_names`` names every
    element. Sensor noise (white, ``sensor_noise_std``) and a constant per-episode bias
    (``sensor_bias_std``) can be added to the acceleration channels; both are drawn from the env's
    ``np_random``, so they follow ``reset(seed=...)``.

    ## Rewards
    ``reward = reward_comfort_vertical + reward_comfort_lateral + reward_d2 + reward_energy +
    reward_termination`` (every term is in ``info``; the reward is their correctly rounded sum,
    ``math.fsum``; ``envs/reward.py`` declares the terms, for the train and per car):

    * ``reward_comfort_<dir> = -comfort_weight_<dir> * mean(mean_square_<dir>) / mean_square_ref``:
      ``mean_square`` is the mean square, over the step, of the Sperling B(f)-weighted floor
      accelerations at every car's three floor points, filtered at the physics rate (the filter form
      of the Sperling index); ``mean_square_ref`` = 0.0225 m^2/s^4 is the mean square at W = 2.5.
      Over an episode the comfort return is ``-w * n_steps * mean_channels (W_c / 2.5)^6.67`` with
      W_c the episode's filter-form Sperling index of each channel, so it ranks runs exactly as the
      Sperling index does for one channel, and as the 6.67-power mean of the channels' indices
      (dominated by the worst) for many.
    * ``comfort_baseline="passive_twin"`` (the v1 default): ``mean_square`` above is replaced by
      ``mean_square - mean_square_twin``, the same quantity of a passive twin: the same train with
      passive dampers on the same beam realisation, stepped alongside (its cost: a second
      simulation). The twin's term does not depend on the actions, so the optimum is unchanged, but
      most of the beam-to-beam and step-to-step variance of the comfort reward cancels (measured on
      class B: per-episode return std 492 absolute against the 1354 return that separates passive
      from the modal skyhook; docs/learning.md). A return above 0 means better than passive.
      ``info["baseline_weighted_acceleration_ms"]`` holds the twin's ``mean_square``.
    * ``reward_d2 = -d2_weight * ((D2 - d2_threshold) / (0.8 - d2_threshold))^2`` for the worst
      bogie's current D2 above ``d2_threshold`` (0.6), else 0: 1 unit at the 0.8 limit, 4 at lift-off.
    * with ``d2_excess_weight`` (default 0; needs the passive twin): ``reward_d2`` also holds
      ``-d2_excess_weight * max(0, D2 - D2_twin)``, the worst bogie's D2 above the passive twin's worst
      on the same beam: a low-variance signal for "this action raised the stabilizing tyres'
      imbalance over passive", where the threshold penalty only sees rare peaks (passive's D2 on
      class B exceeds 0.3 on 0.1-0.2 % of the steps). ``info["baseline_d2"]`` holds the twin's per car.
      With ``d2_excess_power`` p > 1 the term is instead the signed
      ``-d2_excess_weight * (0.8 / p) * ((D2 / 0.8)^p - (D2_twin / 0.8)^p)`` (``d2_excess``): summed
      over an episode it compares the p-norms of the two D2 histories, which approach their maxima
      as p grows, so it aims at the D2 maximum (a policy that lowers the peaks below passive's earns
      it back). ``monorail train``'s ``lagrangian`` option adapts the weight during training.
    * ``reward_energy = -energy_weight * sum(P) / (n_controlled * 100 W)``: the dissipated power of
      the controlled dampers at the end of the step (default weight 0). In ``action_mode="active"`` it
      also holds ``-actuator_power_weight * sum(P_e) / (n_controlled * 100 W)``, the actuators' net
      electrical power (drawn less regenerated, mean over the step; ``info["actuator_electric_power"]``,
      per actuator).
    * ``reward_termination = -termination_penalty * steps_left`` on a terminating step, else 0, so
      that ending the episode early never pays (a passive class-A step costs about 1.2).

    A constrained-MDP cost, apart from the reward, for safe RL (Safety-Gymnasium and OmniSafe read
    it from ``info``; ``envs.wrappers.SafetyGymnasiumStep`` returns their six-tuple step):
    ``info["cost"]`` is 1.0 on a step whose worst bogie's D2 (the largest of ``info["d2"]``) is
    above ``d2_threshold`` (0.6, three quarters of the 0.8 limit; the threshold where ``reward_d2``
    starts), else 0.0, and 1.0 on a diverged step. An episode's cost is then the number of its steps
    spent near overturning, and a budget ``E[sum of cost] <= b`` bounds that count (of 2000 steps in
    a 20 s episode). A budget idea: passive's own episode cost on the same scenario and seeds (a
    controller no less safe than the dampers it replaces); at the default threshold that is 0 on
    class B at 80 km/h (passive's D2 maximum there is about 0.45), so ``b = 0``, and a lower
    ``d2_threshold`` (e.g. 0.3, which passive's D2 on class B exceeds on 0.1-0.2 % of the steps)
    makes the constraint bind more often. With the constraint in the cost, ``d2_weight=0`` leaves
    D2 out of the reward.

    ## Starting State
    Static equilibrium at the set speed (the simulator settles the train for about 2 s with the
    controlled dampers at zero command while the irregularity fades in), on a new irregularity
    realisation drawn from ``np_random`` (so it follows ``reset(seed=...)``), unless
    ``irregularity_seed`` fixes the beam. With ``wind`` the train settles for at least 6 s while the
    steady wind ramps in over the first 4 s, so the episode starts at rest in the steady wind; a gust
    and turbulence start at t = 0.

    ## Episode End
    * terminated: a stabilizing tyre lifts off (D2 = 1 at a step's end; ``terminate_on_liftoff``)
      or the simulation diverges; ``info["termination_reason"]`` says which.
    * truncated: ``episode_duration`` is reached (``"time_limit"``) or the head car reaches the end
      of the beam (``"end_of_track"``), in ``info["truncation_reason"]``. The env truncates by
      itself; the ids register no TimeLimit, so an ``episode_duration`` kwarg is all it takes to
      lengthen an episode (a ``max_episode_steps`` passed to ``gym.make`` still adds one).

    After an episode has ended, ``step()`` raises ``RuntimeError`` until ``reset()`` (as after a
    divergence).

    On the last step, ``info["episode_summary"]`` holds lists with one value per car (head first):
    ``sperling_vertical`` and ``sperling_lateral`` (filter form over the episode, the worst of the
    three floor points), ``d1_max`` and ``d2_max`` (largest bogie value sampled at the end of each
    step).

    Every step's ``info`` also holds ``d1`` and ``d2`` (per car, the larger of its bogies' current
    values), ``realised_damper_force`` (N), ``damper_power`` (W), ``commanded_damper_force`` (N,
    force mode) or ``commanded_damper_current`` and ``damper_current`` (A, current mode),
    ``weighted_acceleration_ms`` (m^2/s^4, (cars, points, [vertical, lateral])), ``time_s``,
    ``head_position_m``, ``speed_mps`` and ``cost`` (see Rewards). With ``info_level="minimal"`` a
    step's ``info`` holds only the reward terms, ``cost``, ``time_s`` and, where the episode ends, its reason and
    ``episode_summary`` (the same values): a training loop that reads no more skips building and
    batching the per-damper and per-car arrays (the per-car view and the ``lagrangian`` option
    read them, and refuse "minimal"; evaluation makes its envs with "full").

    ## Arguments
    ``gym.make(id, **kwargs)``; those in ``RESET_OPTIONS`` can also change per episode through
    ``reset(options={...})`` and then stay in force for later resets. Changing ``n_cars`` or
    ``controlled_dampers`` changes the action and observation spaces (not inside a vector env).

    {kwarg_table}

    ``wind`` (kwarg or reset option, default None: no wind, and nothing of the wind code runs, so
    every trajectory is as without it bit for bit): crosswind on each car body, as
    ``TrainSimulator(wind=...)`` applies it (``aero.wind``, ``aero.loads``, docs/wind.md). A mapping
    of ``WindConfig`` fields: ``mean_speed_mps``, ``toward_deg`` (90 blows towards +y, from the
    train's right on a straight along +x), ``air_density_kgpm3``, and the nested ``gust`` (the
    EN 14067-6 "Chinese hat": ``enabled``, ``peak_speed_mps``, ``peak_time_s``, ...) and
    ``turbulence`` (von Karman or Kaimal, ``enabled``, ``intensity``, ...); a ``WindConfig`` is taken
    as it is. A bad key or value raises ``ValueError`` naming it (``wind.gust.peak_speed_mps``). As a
    reset option it replaces the whole wind setting (it is not merged into the previous one), e.g.
    ``reset(options={"wind": {"mean_speed_mps": 15.0, "gust": {"enabled": True, "peak_speed_mps":
    30.0}}})``. The turbulence is drawn from the episode's beam seed (its own stream), so it follows
    ``reset(seed=...)``; the passive twin rides the same wind. Without ``peak_position_m`` the gust
    peaks where the head car's centre is at ``peak_time_s`` at the set speed (on a line, where
    the train follows a profile, it passes the head car near that time).

    Ids: ``MonorailTrain-v0`` (these defaults), ``MonorailSingleCar-v0`` (one car),
    ``MonorailCurve-v0`` (four cars through transition - R100 curve - transition at 36 km/h,
    class A, 35 s: lead-in, both transitions, the arc and the tail car's exit), and
    ``MonorailTrain-fast-v0`` (sim_dt 1.25 ms, ctrl_dt 20 ms, 10 s: about 2.5x cheaper per
    episode; it drops the control rate to 50 Hz, shortens the Sperling averaging to 10 s and runs
    at 83 % of the physics step where the model diverges; class-A Sperling indices agree with
    1 ms within 0.2 %).

    Known limit of the current [E] tyre pre-loads (measured, zero action and passive): at 80 km/h
    the train stays on the beam on classes A-C (class C reaches D2 of about 0.8), a stabilizing
    tyre lifts off within 2 s on class D and at once on class E; class A is the default. On
    MonorailCurve-v0 (class A) D2 peaks at about 0.45.

    The v1 ids (``MonorailTrain-v1``, ``MonorailSingleCar-v1``, ``MonorailCurve-v1``,
    ``MonorailTrain-fast-v1``) are the same scenarios with ``action_mode="passive_offset"``,
    ``comfort_baseline="passive_twin"``, ``comfort_weight_lateral=4``, every ``observe_*`` channel
    but speed on and class B beams (the curve stays on class A).

    The fully active ids (``MonorailTrainActive-v1``, ``MonorailCurveActive-v1``; issue 29 §2,
    docs/active.md) are MonorailTrain-v1 and MonorailCurve-v1 with ``action_mode="active"`` (a force
    actuator beside each controlled damper) and ``actuator_power_weight=1``.

    ## Version History
    * v1 (0.2.0): made for learning (docs/learning.md has the measurements behind each change). The
      action is a force added to the passive damper's (passive_offset), so action 0 is the passive
      damper instead of the MR damper's off state, which rode 7.4 % worse laterally than passive,
      and an active law's force is a linear function of the observations (a damping-ratio action,
      also centred on passive, led PPO to a static softening that raised the lateral index); the
      observations include what a semi-active law acts on (damper velocity and stroke, floor
      velocity estimates, rate gyros, the previous action); comfort is measured against a passive
      twin on the same beam (same optimum; the per-episode comfort return at action 0 falls from
      about -10 200 to about 0, so the return measures what the controller changes), with the
      lateral term weighted 4x (passive on class B has a lateral weighted mean square a quarter of
      the vertical one, so equal relative changes in either direction now count alike); class B
      beams.
    * 0.4.0, every id: reward, action and observation unchanged (0.3.0's observations bit for bit);
      new optional kwargs ``d2_excess_weight`` and ``observe_stabilizing_imbalance`` (off by default),
      and ``info["baseline_d2"]`` where a passive twin is stepped. 0.5.0: new optional kwarg
      ``d2_excess_power`` (default 1: the 0.4.0 term). 0.5.2: new optional kwarg ``info_level``
      (default "full": the info as before). 0.5.3: new optional kwarg ``twin_thread`` (the passive
      twin stepped on a thread of its own beside the train; the same numbers bit for bit). 0.6.0:
      ``info["cost"]`` on every step (the CMDP cost of Rewards; an info key, the reward,
      action and observation unchanged); the optional kwarg ``camera_name`` (the rendered view only);
      the optional kwarg and reset option ``wind`` (crosswind, default None: off, every trajectory
      unchanged bit for bit, so no id changes version). 0.7.0: the settings are checked and held by
      ``EnvSettings`` (the same kwargs, defaults and errors); ``action_mode="active"`` and the
      optional kwarg ``actuator_power_weight`` (the fully active actuator; the semi-active modes'
      trajectories bit for bit), with the new ids ``MonorailTrainActive-v1`` and
      ``MonorailCurveActive-v1`` for it. 0.10.0: one concurrency mechanism
      (``envs.threads.PhysicsPool``); ``twin_thread`` keeps its meaning, every trajectory unchanged
      bit for bit, the reward's sums added in turn (within 1e-14 of before: no new version).
    * 0.3.0, every id: the tyre spins are integrated in the force kernel (``tyre_spin="kernel"``)
      instead of as 80 hinged MuJoCo bodies: the same physics (floor accelerations within 0.1 %,
      tyre, traction and coupler forces within 2 %, modes within 1 %: tests/physics/test_tyre_spin.py)
      at about half the cost per step; ``tyre_spin="mujoco"`` gives 0.2.0's trajectories bit for bit.
    * v0: initial release. (0.2.0 fixes for every id: no registered TimeLimit, the env truncates at
      episode_duration itself, so a longer episode needs no ``max_episode_steps``; step() after the
      episode's end raises until reset(); non-real actions are refused.)
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 100}

    # The settings other modules read off the env, each ``self.settings``' value; the reward's
    # weights may be changed between steps (``reward.RewardWeights``), the rest only through reset
    # options or a new env.
    render_mode = Setting[str | None]()
    width = Setting[int]()
    height = Setting[int]()
    comfort_weight_vertical = Setting[float](settable=True)
    comfort_weight_lateral = Setting[float](settable=True)
    d2_weight = Setting[float](settable=True)
    d2_threshold = Setting[float](settable=True)
    d2_excess_weight = Setting[float](settable=True)
    d2_excess_power = Setting[float](settable=True)
    energy_weight = Setting[float](settable=True)
    actuator_power_weight = Setting[float](settable=True)
    termination_penalty = Setting[float]()
    terminate_on_liftoff = Setting[bool]()
    observe_damper_state = Setting[bool]()
    observe_previous_action = Setting[bool]()
    observe_speed = Setting[bool]()
    observe_velocity_estimate = Setting[bool]()
    observe_angular_velocity = Setting[bool]()
    observe_stabilizing_imbalance = Setting[bool]()
    comfort_baseline = Setting[str]()
    info_level = Setting[str]()
    #: Whether ``step`` runs the passive twin's physics on a second thread beside the train's
    #: (a two-thread ``threads.PhysicsPool``; MuJoCo and the force kernel hold no GIL), the same
    #: numbers bit for bit; None: where this process has two cores or more and the train at least
    #: TWIN_THREAD_MIN_CARS cars. A vector env (``envs.vector.TrainStepper``) steps every train and
    #: twin through a pool of its own instead.
    twin_thread = Setting[bool | None]()

    def __init__(
        self,
        n_cars: int = 4,
        speed_kmh: float = 80.0,
        track_class: str | None = "A",
        load_case: str = "AW0",
        ctrl_dt: float = 0.01,
        sim_dt: float = 0.001,
        tyre_spin: str = "kernel",
        episode_duration: float = 20.0,
        action_mode: str = "force",
        controlled_dampers: str | Sequence[str] = "all",
        track: str = "straight_3km",
        irregularity: Mapping[str, Any] | None = None,
        irregularity_seed: int | None = None,
        vehicle: str | os.PathLike[str] = DEFAULT_VEHICLE,
        vehicle_overrides: Mapping[str, Any] | None = None,
        wind: WindConfig | Mapping[str, Any] | None = None,
        comfort_weight_vertical: float = 1.0,
        comfort_weight_lateral: float = 1.0,
        d2_weight: float = 1.0,
        d2_threshold: float = 0.6,
        d2_excess_weight: float = 0.0,
        d2_excess_power: float = 1.0,
        energy_weight: float = 0.0,
        actuator_power_weight: float = 0.0,
        termination_penalty: float = 10.0,
        terminate_on_liftoff: bool = True,
        sensor_noise_std: float | Sequence[float] = 0.0,
        sensor_bias_std: float | Sequence[float] = 0.0,
        observe_damper_state: bool = False,
        observe_previous_action: bool = False,
        observe_speed: bool = False,
        observe_velocity_estimate: bool = False,
        observe_angular_velocity: bool = False,
        observe_stabilizing_imbalance: bool = False,
        comfort_baseline: str = "none",
        info_level: str = "full",
        twin_thread: bool | None = None,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 360,
        camera_name: str | None = None,
    ) -> None:
        # the explicit signature above is the user's; EnvSettings declares the same kwargs once (tested),
        # checks them and maps them onto the scenario: the env reads its settings there
        self.settings = EnvSettings.from_kwargs(locals())
        EzPickle.__init__(self, **self.settings.kwargs())
        self._cores = usable_cores()
        self._twin_pool: PhysicsPool | None = None  # the twin's second thread, started on the first threaded step
        self._twin: TrainSimulator | None = None
        #: the action whose step a vector env has begun and stepped (``step`` then only ends it)
        self._physics_ahead: Any = None
        self._actuator_energy_J = np.zeros(0)  # issue 29 §2: the actuators' electrical energy before a step (J)

        self._sim: TrainSimulator | None = None
        self._sim_key: tuple | None = None
        self._renderer: TrainRenderer | None = None
        self._track_cache: dict[str, dict[str, Any]] = {}
        self._diverged = False
        #: whether this env's first step ends the first compile's note (numba compiles the step's helpers then)
        self._compile_note_open = compile_cache.begin_first_compile(compute_forces)
        self._apply_config(self.settings)
        self._reset_episode_state()

    # ------------------------------------------------------------------ configuration
    def _scenario(self, settings: EnvSettings) -> ScenarioConfig:
        """``settings.scenario()`` on the track's keys, read once per track file and env."""
        track = os.fspath(settings.track)  # a string already (EnvSettings)
        if track not in self._track_cache:
            self._track_cache[track] = settings.read_track()
        return settings.scenario(self._track_cache[track])

    def _apply_config(self, settings: EnvSettings) -> None:
        """Build (or reuse) the simulator for ``settings`` and set up the spaces and index tables; the
        env's settings are ``settings`` from here on."""
        self._end_args: tuple[tuple[Any, ...], tuple[Any, ...]] | None = None  # names arrays rebuilt here
        cfg = settings
        scenario = self._scenario(cfg)
        key = (cfg.n_cars, cfg.load_case, cfg.track, cfg.sim_dt, cfg.tyre_spin, scenario.irregularity.sample_spacing_m,
               cfg.vehicle, repr(cfg.vehicle_overrides), cfg.render_mode is not None) + self._simulator_key_extra()
        if self._sim is None or key != self._sim_key:
            try:
                vehicle = load_vehicle(cfg.vehicle, overrides=cfg.vehicle_overrides)
            except ConfigError as exc:
                raise ValueError(f"vehicle = {cfg.vehicle!r}, vehicle_overrides = "
                                 f"{cfg.vehicle_overrides!r}: {exc}") from exc
            self._close_renderer()
            self._sim = None
            self._twin = None
            try:
                self._sim = self._new_simulator(scenario, vehicle, cfg.render_mode is not None)
                if cfg.comfort_baseline == "passive_twin":
                    self._twin = twin.build_twin(self._new_simulator, scenario, vehicle)
            except SimulationDiverged as exc:
                raise _settling_diverged(cfg, exc) from exc
            self._sim_key = key
            self._index_tyres()
        else:
            # Speed and irregularity are read from the scenario at every reset; the model, the
            # layout and the beam alignment (what the key holds) are unchanged.
            self._require_sim().set_scenario(scenario)
            if self._twin is not None:
                self._twin.set_scenario(scenario)
        self.settings = cfg
        sim = self._require_sim()
        # the wind (or none) from the next reset on, the twin's too: the baseline rides the same gust
        for simulator in (sim, self._twin):
            if simulator is not None:
                simulator.set_wind(cfg.wind_config)
        self.frame_skip = cfg.frame_skip
        self.dt = self.frame_skip * sim.sim_dt_s
        self.metadata = {**type(self).metadata, "render_fps": int(round(1.0 / self.dt))}
        self._max_steps = max(1, int(math.floor(cfg.episode_duration / self.dt + 1e-9)))
        head = sim.layout.cars[0]
        self._end_of_track_m = float(sim.alignment.length_m) - head.length_m / 2 - START_MARGIN_M
        dampers = select_dampers(sim, cfg.controlled_dampers, cfg.action_mode)
        self._ctrl_idx, self.action_names = dampers.indices, dampers.names
        self._force_scale_N, self._max_current_A = dampers.force_scale_N, dampers.max_current_A
        self._build_spaces()

    # Hooks for a subclass that builds its simulators on another beam (envs/line.py: a line's route).
    def _simulator_key_extra(self) -> tuple[Any, ...]:
        """What else, beyond the settings, makes a new simulator necessary when it changes (nothing here)."""
        return ()

    def _new_simulator(self, scenario: ScenarioConfig, vehicle: Any, visual: bool) -> TrainSimulator:
        """The train (and the passive twin) for ``scenario``: on the beam ``scenario.track`` describes."""
        return TrainSimulator(scenario, vehicle, visual=visual)

    def _settling_speed_reference(self, sim: TrainSimulator) -> Any:
        """``sim``'s set speed while it settles (``TrainSimulator.reset``'s ``speed_reference``), or
        None: the scenario's constant speed (here, always)."""
        return None

    def _index_tyres(self) -> None:
        """Rows of the stabilizing and running tyres of every bogie (bogie b = 2 * car + [front, rear])."""
        sim = self._require_sim()
        row = {name: i for i, name in enumerate(sim.tables.tyre_names)}
        stab_l, stab_r, run_l, run_r = [], [], [], []
        self._bogie_names = []
        for c in range(sim.scenario.n_cars):
            for bogie in names.BOGIES:
                self._bogie_names.append(names.bogie_name(c, bogie))
                stab_l.append(row[names.tyre_name(c, bogie, "stabilizing", "l")])
                stab_r.append(row[names.tyre_name(c, bogie, "stabilizing", "r")])
                run_l.append([row[names.tyre_name(c, bogie, "running", label)] for label in ("fl", "rl")])
                run_r.append([row[names.tyre_name(c, bogie, "running", label)] for label in ("fr", "rr")])
        self._stab_l, self._stab_r = np.array(stab_l), np.array(stab_r)
        self._run_l, self._run_r = np.array(run_l), np.array(run_r)

    def _build_spaces(self) -> None:
        """The observation's blocks (``observation.observation_blocks``), the spaces, and the buffers
        sized by them (a subclass adds its own blocks after these: envs/line.py)."""
        n_cars, n_act = self._require_sim().scenario.n_cars, len(self._ctrl_idx)
        blocks = observation.observation_blocks(
            n_cars, self.action_names, self._bogie_names, damper_state=self.observe_damper_state,
            previous_action=self.observe_previous_action, speed=self.observe_speed,
            velocity_estimate=self.observe_velocity_estimate, angular_velocity=self.observe_angular_velocity,
            stabilizing_imbalance=self.observe_stabilizing_imbalance)
        self.observation_names, self.observation_structure = observation.lay_out(blocks)
        self._obs_starts = observation.block_starts(self.observation_structure)
        n_obs = len(self.observation_names)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(n_obs,), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n_act,), dtype=np.float32)
        self._obs = np.zeros(n_obs, dtype=np.float32)
        self._action = np.zeros(n_act)
        self._sensor_noise = observation.SensorNoise(n_cars, self.settings.noise_std_pair, self.settings.bias_std_pair)

    # ------------------------------------------------------------------ gymnasium properties
    @property
    def model(self) -> mujoco.MjModel:
        """The MuJoCo model of the current train (it changes when a reset option rebuilds it)."""
        return self._require_sim().model

    @property
    def data(self) -> mujoco.MjData:
        return self._require_sim().data

    @property
    def simulator(self) -> TrainSimulator:
        """The underlying ``TrainSimulator`` (for recording or inspection; do not reset it directly)."""
        return self._require_sim()

    @property
    def camera_name(self) -> str:
        """The rendered view (``settings.camera``: ``camera_name`` checked, the default for None)."""
        return self.settings.camera

    @property
    def force_scale_N(self) -> np.ndarray:
        """Per action, the force (N) that action 1 commands in force mode: a control law's desired
        force F on the car body becomes the action F / force_scale_N."""
        return self._force_scale_N.copy()

    @property
    def config(self) -> dict[str, Any]:
        """The scenario settings in force (kwargs updated by reset options), checked
        (``EnvSettings.reset_options``)."""
        return self.settings.reset_options()

    def _require_sim(self) -> TrainSimulator:
        if self._sim is None:
            raise RuntimeError("the environment is closed; call reset() to rebuild it")
        return self._sim

    def _pending_step(self) -> _PendingStep:
        if self._pending is None:
            raise RuntimeError("no step in progress: _step_begin() comes before _step_physics() and _step_end()")
        return self._pending

    # ------------------------------------------------------------------ episode
    def _reset_episode_state(self) -> None:
        n_cars = self._require_sim().scenario.n_cars
        self._step_count = 0
        self._diverged = False
        self._ended: str | None = None  # why the episode ended, until the next reset()
        self._pending: _PendingStep | None = None  # between _step_begin and _step_end
        self._end_args = None  # end_of_step's arguments: they name the arrays below
        self._mean_square_sum = np.zeros((n_cars, len(POINTS), 2))  # the weighted mean squares' sum over the steps
        self._mean_square_steps = 0
        self._d1_max = np.zeros(n_cars)
        self._d2_max = np.zeros(n_cars)
        self._d1, self._d2 = np.zeros(n_cars), np.zeros(n_cars)  # per car now: the larger bogie's
        self._d1_b, self._d2_b = np.zeros(2 * n_cars), np.zeros(2 * n_cars)  # per bogie now
        self._twin_safety = twin.TwinSafety(n_cars)  # the passive twin's, as a reference
        self._action[:] = 0.0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode in equilibrium on a new beam realisation; ``options`` change the scenario."""
        super().reset(seed=seed)
        if options:
            if not isinstance(options, Mapping):
                raise ValueError(f"options = {options!r}: expected a dict of settings {list(RESET_OPTIONS)}")
            unknown = sorted(set(options) - set(RESET_OPTIONS))
            if unknown:
                raise ValueError(f"options[{unknown[0]!r}]: unknown reset option; allowed: {list(RESET_OPTIONS)}")
            previous = self.settings
            new = dataclasses.replace(previous, **options)  # checks them
            try:
                self._apply_config(new)
            except Exception:
                self._apply_config(previous)  # refused options leave the env as it was
                raise
            # the pickle rebuilds the construction's settings with the options since
            self._ezpickle_kwargs = {**self._ezpickle_kwargs, **{k: getattr(new, k) for k in options}}
        elif self._sim is None:
            self._apply_config(self.settings)
        sim = self._require_sim()
        rng = self.np_random
        drawn = int(rng.integers(0, 2**31 - 1))
        fixed = self.settings.irregularity_seed
        self._irregularity_seed = drawn if fixed is None else int(fixed)
        self._reset_episode_state()
        try:
            # dampers at their rest command while settling
            sim.reset(seed=self._irregularity_seed, speed_reference=self._settling_speed_reference(sim))
            if self._twin is not None:
                twin.reset_twin(self._twin, sim, self._irregularity_seed, self._settling_speed_reference(self._twin))
        except SimulationDiverged as exc:
            raise _settling_diverged(self.settings, exc) from exc
        self._sensor_noise.new_episode(rng)
        self._update_safety()  # D1/D2 now, for the info; the episode's maxima start at its first step
        self._d1_max[:], self._d2_max[:] = 0.0, 0.0
        obs = self._observe()
        info = {"time_s": sim.time_s, "irregularity_seed": self._irregularity_seed,
                "d1": self._d1.copy(), "d2": self._d2.copy(), **self._motion()}
        return obs, info

    def _validate_action(self, action: Any) -> np.ndarray:
        # the usual call (a float array of the right shape, all finite) is one compiled check and
        # clip; anything else takes the checks below, which name what is wrong
        if (type(action) is np.ndarray and action.dtype.char in "df" and action.dtype.isnative
                and action.shape == self._action.shape and clip_finite_action(action, self._action)):
            return self._action
        n = len(self._ctrl_idx)
        try:
            raw = np.asarray(action)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"action = {action!r}: expected a numeric array of shape ({n},)") from exc
        if raw.dtype.kind not in "fiu":  # booleans, complex numbers, strings and objects are refused
            raise ValueError(f"action has dtype {raw.dtype}: expected real numbers (float or int), a numeric "
                             f"array of shape ({n},)")
        a = raw.astype(np.float64, copy=False)
        if a.shape != (n,):
            raise ValueError(f"action has shape {a.shape}: expected ({n},), one value per controlled damper "
                             f"({self.action_names[0]}, ...)")
        finite = np.isfinite(a)
        if not finite.all():
            i = int(np.flatnonzero(~finite)[0])
            raise ValueError(f"action[{i}] = {float(a[i])!r} ({self.action_names[i]}): must be finite (NaN and inf are "
                             "refused; finite values outside [-1, 1] are clipped)")
        np.clip(a, -1.0, 1.0, out=self._action)
        return self._action

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply the damper commands for ``ctrl_dt`` and return what the floor sensors read."""
        if self._physics_ahead is not None:
            # a vector env has begun this step and run its physics, and now runs the wrappers' step
            # around this env (envs.vector.TrainStepper._end): only the end is left
            if action is not self._physics_ahead:
                raise RuntimeError("step(): a vector env ran this step's physics for another action object; a "
                                   "wrapper between it and this env changed the action (envs.vector.phased_env)")
            self._physics_ahead = None
            return self._step_end()
        self._step_begin(action)
        self._step_physics()
        return self._step_end()

    # A step in three phases, so that a batch of envs (envs/vector.py) can run the middle one, which
    # holds no GIL (MuJoCo and the compiled kernel), on several cores at once.
    def _step_begin(self, action: Any) -> None:
        """Check the call and the action, and set the damper commands."""
        sim = self._require_sim()
        if self._diverged:
            raise RuntimeError("the simulation diverged in the last step; call reset() before step()")
        if self._ended is not None:
            raise RuntimeError(f"the episode has ended ({self._ended}); call reset() before step()")
        a = self._validate_action(action)
        mode = self.settings.action_mode
        command = None
        to_command = MODE_BY_NAME[mode].command  # envs/action_modes.py: the action's map per mode
        if to_command is not None:
            command = to_command(a, self._force_scale_N, self._max_current_A)
            sim.damper_command[self._ctrl_idx] = command
        if mode == "active":  # issue 29 §2: the actuators' electrical energy before the step
            self._actuator_energy_J = sim.actuator_electric_energy_J[self._ctrl_idx]  # a copy (fancy index)
        self._step_count += 1
        self._pending = (mode, command, None)

    def _step_physics(self) -> None:
        """Advance the train (and its passive twin) by ``frame_skip`` physics steps, then keep their
        account (``_physics_stepped``): the two through a two-thread ``threads.PhysicsPool`` where
        ``twin_thread`` says so (as a vector env steps its trains and twins), else in turn."""
        sims = self._physics_simulators()
        if len(sims) > 1 and twin.twin_on_thread(self.settings.twin_thread, self._cores, sims[0].scenario.n_cars):
            if self._twin_pool is None:
                # no parking between steps: a single env's own Python is no vector step, and a helper
                # spinning for the next one would take a core from the processes beside it
                self._twin_pool = PhysicsPool(2, "monorail-env-twin", grace_ns=0)
            self._twin_pool.step_simulators([sims], [self.frame_skip], lambda _owner: None)
            self._physics_stepped()
            return
        mode, command, _ = self._pending_step()
        error = None
        for sim in sims:
            try:
                sim.step(self.frame_skip)
            except SimulationDiverged as exc:
                error = exc
                break  # stepping in turn: the twin after a diverged train is not stepped
        if error is not None:
            self._pending = (mode, command, error)

    def _physics_simulators(self) -> list[TrainSimulator]:
        """What ``_step_physics`` steps by ``frame_skip``: the train, then its passive twin if it has one."""
        sim = self._require_sim()
        return [sim] if self._twin is None else [sim, self._twin]

    def _physics_stepped(self) -> None:
        """``_step_physics``'s account after ``physics.step_pool`` ran the ``frame_skip`` steps of each
        of ``_physics_simulators()``: the train's divergence first, then the twin's, as stepping them
        in turn reports it."""
        mode, command, _ = self._pending_step()
        try:
            for sim in self._physics_simulators():
                sim.stepped(self.frame_skip)
        except SimulationDiverged as exc:
            self._pending = (mode, command, exc)

    @property
    def _twin_worker(self) -> Any:
        """The passive twin's pool (``envs.threads.PhysicsPool``), or None before its first threaded step."""
        return self._twin_pool

    def _step_end(self) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Read the sensors, the reward terms and the episode's end."""
        sim = self._require_sim()
        mode, command, error = self._pending_step()
        self._pending = None
        steps_left = self._max_steps - self._step_count
        mean_square_twin = None
        try:
            if error is not None:
                raise error
            if self._twin is not None:
                mean_square_twin = self._twin.take_weighted_acceleration_mean_square()
            mean_square = np.empty(self._mean_square_sum.shape)
            head, tail = self._end_args or self._end_of_step_args()
            # the compiled reads: the observation, the safety statistics and the reward's sums
            finite, worst_bogie, sum_vertical, sum_lateral, power_sum, speed = end_of_step(
                *head, mean_square, mean_square if mean_square_twin is None else mean_square_twin,
                mean_square_twin is not None, *tail)
            if self._compile_note_open:
                self._compile_note_open = False
                compile_cache.finish_first_compile()
            if finite and self._sensor_noise.add(self._obs, self.np_random):
                finite = all_finite(mean_square.reshape(-1), self._obs)
            if not finite:
                raise SimulationDiverged(f"a sensor reading became non-finite at t = {sim.time_s:.4f} s")
            obs = self._obs.copy()
        except SimulationDiverged as exc:
            return self._diverged_step(str(exc), steps_left)
        d2_twin_worst = None
        if self._twin is not None:
            d2_twin_worst = self._twin_safety.update(self._twin, self._run_l, self._run_r, self._stab_l, self._stab_r)
        self._mean_square_steps += 1
        ends = self._episode_end(worst_bogie)
        terminated = "termination_reason" in ends
        truncated = "truncation_reason" in ends
        d2_worst = float(self._d2_b[worst_bogie])
        # issue 29 §2: each actuator's mean electrical power over the step (W), and their sum; active mode only
        actuator_each_W = ((sim.actuator_electric_energy_J[self._ctrl_idx] - self._actuator_energy_J) / self.dt
                           if mode == "active" else None)
        actuator_W = None if actuator_each_W is None else float(actuator_each_W.sum())
        settings = self.settings  # read once: the per-step path reads its fields, not the env's Setting attributes
        reward, terms = train_reward(settings, sum_vertical, sum_lateral, mean_square.shape[0] * mean_square.shape[1],
                                     d2_worst, d2_twin_worst, power_sum, len(self._ctrl_idx),
                                     termination_term(settings.termination_penalty, terminated, steps_left), actuator_W)
        cost = d2_cost(d2_worst, settings.d2_threshold)
        if settings.info_level == "minimal":
            info = {**terms, **ends, "cost": cost, "time_s": sim.time_s}
            if terminated or truncated:
                info["episode_summary"] = self._episode_summary()
                self._ended = ends.get("termination_reason") or ends.get("truncation_reason")
            return obs, reward, terminated, truncated, info
        info = {**terms, **ends, "cost": cost, "time_s": sim.time_s, **self._motion(speed), "d1": self._d1.copy(),
                "d2": self._d2.copy(), "realised_damper_force": sim.damper_force_N[self._ctrl_idx],
                "damper_power": sim.damper_power_W[self._ctrl_idx], "weighted_acceleration_ms": mean_square}
        if mean_square_twin is not None:
            info["baseline_weighted_acceleration_ms"] = mean_square_twin
            info["baseline_d2"] = self._twin_safety.d2.copy()
        spec = MODE_BY_NAME[mode]
        if spec.info_key is not None and command is not None:  # None in passive mode, which commands nothing
            info[spec.info_key] = command.copy()
        if spec.reports_current:
            info["damper_current"] = sim.damper_current_A[self._ctrl_idx]
        if actuator_each_W is not None:  # issue 29 §2
            info["actuator_force"] = sim.actuator_force_N[self._ctrl_idx]
            info["actuator_electric_power"] = actuator_each_W
        if terminated or truncated:
            info["episode_summary"] = self._episode_summary()
            self._ended = ends.get("termination_reason") or ends.get("truncation_reason")
        return obs, reward, terminated, truncated, info

    def _end_of_step_args(self) -> tuple[tuple[Any, ...], tuple[Any, ...]]:
        """``end_of_step``'s arguments before and after (the mean squares, the twin's, whether it has
        one): views of the simulator's arrays and the episode's, which stay the same objects until the
        next reset (``_reset_episode_state`` and ``_apply_config`` drop them), so a step reads no
        attributes."""
        sim = self._require_sim()
        d, t = sim.data, sim.tables
        head = (self._obs, self._obs_starts, d.xmat, d.qvel, d.qacc, t.car_i, sim._floor_points, t.floor_point_i,
                sim.sim_dt_s, GRAVITY_MPS2, sim._lin, sim._ang, sim.weighted_acc_accum)
        tail = (self._mean_square_sum, sim.outputs["damp_out"], self._ctrl_idx, self._action, sim.car_body_dofs,
                sim.outputs["car_out"], sim.tyre_radial_force_N, self._run_l, self._run_r, self._stab_l, self._stab_r,
                self._d1_b, self._d2_b, self._d1, self._d2, self._d1_max, self._d2_max)
        self._end_args = (head, tail)
        return head, tail

    def _episode_end(self, worst_bogie: int) -> dict[str, str]:
        """``termination_reason`` (a stabilizing tyre lifted off) or ``truncation_reason`` (time limit,
        end of the beam), or neither."""
        sim = self._require_sim()
        if self.settings.terminate_on_liftoff and self._d2_b[worst_bogie] >= LIFT_OFF_D2:
            return {"termination_reason": f"stabilizing tyre lift-off: {self._bogie_names[worst_bogie]} D2 = 1 at "
                                          f"t = {sim.time_s:.2f} s"}
        if self._step_count >= self._max_steps:
            return {"truncation_reason": "time_limit"}
        if float(sim.car_position_m[0]) >= self._end_of_track_m:
            return {"truncation_reason": "end_of_track"}
        return {}

    def _diverged_step(self, message: str, steps_left: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """A finite zero observation, the termination penalty, and the reason."""
        self._diverged = True
        reward, terms = diverged_reward(termination_term(self.termination_penalty, True, steps_left))
        self._obs[:] = 0.0
        n_act = len(self._ctrl_idx)
        sim = self._require_sim()
        info = {**terms, "termination_reason": f"simulation diverged: {message}", "cost": 1.0, "time_s": sim.time_s,
                "head_position_m": math.nan, "speed_mps": math.nan,
                "d1": np.full(sim.scenario.n_cars, math.nan), "d2": np.full(sim.scenario.n_cars, math.nan),
                "realised_damper_force": np.full(n_act, math.nan), "damper_power": np.full(n_act, math.nan),
                "episode_summary": self._episode_summary()}
        return self._obs.copy(), reward, True, False, info

    def _update_safety(self) -> int:
        """D1 and D2 of every bogie now (``metrics.overturning_coefficient``'s convention, compiled in
        ``step_statistics``: the tests hold the two equal), per car and their episode maxima; returns
        the bogie with the largest D2."""
        radial = self._require_sim().tyre_radial_force_N
        return int(bogie_safety(radial, self._run_l, self._run_r, self._stab_l, self._stab_r,
                                self._d1_b, self._d2_b, self._d1, self._d2, self._d1_max, self._d2_max))

    def _motion(self, speed_mps: float | None = None) -> dict[str, float]:
        """The head car's position and the mean car speed (``speed_mps`` where the caller has it)."""
        sim = self._require_sim()
        if speed_mps is None:
            speed = sim.car_speed_mps
            speed_mps = float(speed.sum()) / len(speed)
        return {"head_position_m": float(sim.car_position_m[0]), "speed_mps": speed_mps}

    def _observe(self) -> np.ndarray:
        """The observation now (reset's; a step's comes from ``end_of_step``, the same blocks), with
        the sensor noise."""
        observation.observe(self._require_sim(), self._obs, self._obs_starts, self._ctrl_idx, self._action,
                            self._stab_l, self._stab_r, self.observation_structure.get("speed"))
        self._sensor_noise.add(self._obs, self.np_random)
        return self._obs.copy()

    def _episode_summary(self) -> dict[str, list[float]]:
        """Per car, head first: filter-form Sperling (worst floor point), D1 and D2 maxima."""
        n_cars = self._require_sim().scenario.n_cars
        if self._mean_square_steps:
            mean_square = self._mean_square_sum / self._mean_square_steps
            w = np.array([[[sperling_from_weighted_rms(math.sqrt(mean_square[c, p, d])) for d in range(2)]
                           for p in range(len(POINTS))] for c in range(n_cars)])
        else:
            w = np.full((n_cars, len(POINTS), 2), math.nan)
        steps = self._mean_square_steps > 0
        return {
            "sperling_vertical": w[:, :, 0].max(axis=1).tolist(),
            "sperling_lateral": w[:, :, 1].max(axis=1).tolist(),
            "d1_max": self._d1_max.tolist() if steps else [math.nan] * n_cars,
            "d2_max": self._d2_max.tolist() if steps else [math.nan] * n_cars,
        }

    # ------------------------------------------------------------------ rendering
    def render(self) -> np.ndarray | None:
        """An RGB frame (height, width, 3) of the train on its viaduct from the camera ``camera_name``
        (``envs/rendering.py``: the beam and piers drawn from the alignment, so curves and cant show)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to gym.make")
            return None
        sim = self._require_sim()
        if self._renderer is None:
            self._renderer = TrainRenderer(sim, self.width, self.height, self.camera_name)
        return self._renderer.render(sim)

    def _close_renderer(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def close(self) -> None:
        """Release the renderer and the simulator (a later reset() rebuilds them)."""
        self._close_renderer()
        self._sim = None
        self._twin = None
        self._sim_key = None
        if self._twin_pool is not None:
            self._twin_pool.close()
            self._twin_pool = None


MonorailTrainEnv.__doc__ = (MonorailTrainEnv.__doc__ or "").replace(
    "{kwarg_table}", textwrap.indent(EnvSettings.markdown_table(), "    ").lstrip())
