"""``MonorailLine-v1``: episodes as windows of a line, the train following the line's speed profile.

A line (``configs/line/<name>.yaml``, ``track.route``) is a route of stations, straights and canted
curves with transitions, and the rules its speed profile follows (line speed, each curve's
permitted speed, traction out of and braking into the stations). Each episode is a window of a
route: a start position, a load case and an ISO 8608 class drawn from the env's ``np_random``, on a
generated route (a new one drawn at every reset unless ``route_seed`` fixes it) or on the line's
fixed reference route (``route="reference"``, for evaluation). The speed controller's set speed
follows the profile at the head car's position, updated every control step (and every 10 ms while
the train settles), so traction and braking forces act on every car and pass through the couplers.

The reward and the v1 observations are ``MonorailTrainEnv``'s; added, each an option:

* ``speed`` (m/s, the train's mean: ``observe_speed``, on by default here) and ``car_mass`` (t per
  car, ``observe_load``): what the vehicle bus carries (load weighing);
* ``route_preview`` (``observe_route_preview``): the route map's curvature (1/m, + left) and cant
  (rad, the beam's signed roll: + lifts the left side) at the head car's position plus each of
  ``preview_distances_m``, curvatures first. ``route_preview_at="each_car"`` gives every car its own
  preview from its own position instead (``car{c}_route_curvature_...``, car by car), which is what
  one controller per car reads (``per_car.MonorailPerCarEnv`` gives each agent its car's channels and
  the train's shared ones, such as ``speed_mps``).

Gradients (``gradients``, off by default: routes are level, as through 0.17.0): the line file's
vertical alignment, grades up to its maximum joined by vertical curves, on the reference route and
on every generated one (drawn from the route's seed; the same plan). The cars then climb and
descend, gravity acts along the beam and the speed controller feeds its force forward
(``physics.speed_reference``); the observations and the reward are unchanged.

An episode also ends (truncated, ``"station_stop"``) when the planned speed at the head car falls
below the line's ``min_episode_speed_kmh`` on the approach to a station; windows start where the
planned speed is above it with room to settle and run. The base env's ``speed_kmh``, ``load_case``,
``track_class`` and ``track`` are set by the line and refused here.

Version History: v1 (0.6.0) the first line id; 0.7.0 the optional kwarg ``route_preview_at``
(default ``"head_car"``, the 0.6.0 observation), and the threaded vector envs step it in phases
(the same episodes); 0.18.0 the optional kwarg ``gradients`` (default ``False``: the level routes
and episodes of before).
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium.utils import EzPickle, seeding

from ..config import ISO_CLASSES, LOAD_CASES, ScenarioConfig, load_vehicle
from ..config.schema import IrregularityConfig
from ..config.validation import ConfigError
from ..physics.simulator import MAX_SETTLE_S, SETTLE_AFTER_FADE_S, START_MARGIN_M, TrainSimulator
from ..physics.speed_reference import ProfileFollower
from ..track.alignment import SampledAlignment
from ..track.route import DEFAULT_LINE, Line, Route, SpeedProfile, load_line
from ..vehicle.layout import GRAVITY_MPS2, TrainLayout, build_layout
from .monorail_train import MonorailTrainEnv
from .route_observations import PREVIEW_AT, PREVIEW_DISTANCES_M, RouteObservations
from .settings import EnvSettings

__all__ = ["PREVIEW_AT", "PREVIEW_DISTANCES_M", "MonorailLineEnv", "make_line_vector_env"]

#: Route choices: a new generated route per reset (or the one ``route_seed`` fixes), or the line's reference.
ROUTES = ("generated", "reference")
#: Settings of the line env that ``reset(options=...)`` may change (they persist for later resets).
LINE_RESET_OPTIONS = ("route", "route_seed", "window_start_m", "load_cases", "track_classes")
#: Base settings the line sets itself (refused as kwargs and as reset options).
LINE_OWNED = ("speed_kmh", "load_case", "track_class", "track")
#: A window leaves at least this much running time after settling before a station stop ends it (s).
MIN_RUN_AFTER_SETTLE_S = 5.0
#: Generated routes kept per env (a route is rebuilt from its seed when it falls out).
ROUTE_CACHE = 8
#: Simulator pairs of other load cases kept per env besides the one in use (so each load case has one).
SPARE_SIMULATORS = len(LOAD_CASES) - 1


def gravity_along_mps2(route: Route, layout: TrainLayout) -> Any:
    """For a graded route: the head car's position -> the train's mean g sin(gamma) over its cars
    (m/s^2, mass-weighted, > 0 climbing), each car at its own position; None on a level route."""
    if route.vertical is None:
        return None
    vertical = route.vertical
    offsets = np.array([car.s_offset_m for car in layout.cars])
    masses = np.array([car.total_mass_kg for car in layout.cars])
    weights = GRAVITY_MPS2 * masses / masses.sum()

    def along(s_m: float) -> float:
        g = vertical.grade(s_m - offsets)
        return float(weights @ (g / np.sqrt(1.0 + g * g)))  # sin(atan(g))

    return along


def _choices(name: str, value: Any, allowed: Sequence[Any]) -> tuple[Any, ...]:
    if isinstance(value, str) or not isinstance(value, Sequence) or len(value) == 0:
        raise ValueError(f"{name} = {value!r}: must be a non-empty list of values from {list(allowed)}")
    bad = [v for v in value if v not in allowed]
    if bad:
        raise ValueError(f"{name} = {list(value)!r}: {bad[0]!r} is not allowed; allowed values are {list(allowed)}")
    return tuple(value)


class MonorailLineEnv(RouteObservations, MonorailTrainEnv):
    """Semi-active damper control over windows of a line (see the module docstring); every other
    kwarg is ``MonorailTrainEnv``'s."""

    #: Private: keep the train and the twin across routes, windows and load cases, re-posed
    #: (``_apply_config``, ``_new_simulator``), and build new ones without the constructor's settle.
    #: False: the former path (both rebuilt at every new window, the constructor settling before the
    #: reset settles again), the same episodes (tests/envs/test_line_reset.py compares the two bit for
    #: bit; experiments/line_reset_timing.py times them).
    _reuse_simulators: bool = True

    def __init__(
        self,
        line: str | os.PathLike[str] = DEFAULT_LINE,
        route: str = "generated",
        route_seed: int | None = None,
        window_start_m: float | None = None,
        load_cases: Sequence[str] = LOAD_CASES,
        track_classes: Sequence[str | None] = ("A", "B"),
        observe_load: bool = True,
        observe_route_preview: bool = True,
        preview_distances_m: Sequence[float] = PREVIEW_DISTANCES_M,
        route_preview_at: str = "head_car",
        observe_speed: bool = True,
        episode_duration: float = 25.0,
        gradients: bool = False,
        **kwargs: Any,
    ) -> None:
        owned = sorted(set(kwargs) & set(LINE_OWNED))
        if owned:
            raise ValueError(f"{owned[0]} = {kwargs[owned[0]]!r}: set by the line in MonorailLine (the speed "
                             "follows its profile; load_cases and track_classes choose the load and the beam)")
        try:
            self._line: Line = load_line(line)
        except ConfigError as exc:
            raise ValueError(str(exc)) from None
        if not isinstance(gradients, bool | np.bool_):
            raise ValueError(f"gradients = {gradients!r}: must be True (the line file's grades) or False (level)")
        self._gradients = bool(gradients)
        try:
            self._reference_route = self._line.graded_reference if self._gradients else self._line.reference
        except ValueError as exc:
            raise ValueError(f"{exc}; leave gradients False or give the line one") from None
        self._line_kwargs: dict[str, Any] = {}
        self._set_line_options({"route": route, "route_seed": route_seed, "window_start_m": window_start_m,
                                "load_cases": load_cases, "track_classes": track_classes})
        route_observations = self._set_route_observations(observe_load, observe_route_preview, preview_distances_m,
                                                          route_preview_at)
        self._routes: dict[int, Route] = {}
        self._followers: dict[int, ProfileFollower] = {}  # by id() of the train's and the twin's simulator
        self._profile_cache: dict[tuple[str, float], SpeedProfile] = {}
        self._train_length_cache: dict[tuple[Any, ...], tuple[float, float]] = {}
        self._alignments: dict[tuple[Any, ...], SampledAlignment] = {}
        #: Simulator pairs (train, twin) of other models (load cases) kept for later episodes (fast path).
        self._spare_simulators: list[tuple[TrainSimulator | None, TrainSimulator | None]] = []
        self._served_twin: TrainSimulator | None = None
        self._new_calls = 0
        # the first episode's window, so that the constructor can build a train (reset draws anew)
        n_cars = int(kwargs.get("n_cars", 4))
        self._route_seed = -1 if route == "reference" else (route_seed or 0)
        self._route = self._reference_route if route == "reference" else self._generated(self._route_seed)
        length_m, earliest_m = self._train_extent(kwargs, n_cars)
        self._fade_in_m = self._fade_in_length(kwargs.get("irregularity"))
        self._profile = self._speed_profile(self._route, length_m)
        self._window_start_m = float(self._window_candidates(self._profile, earliest_m)[0])
        first_class = self._line_kwargs["track_classes"][0]
        super().__init__(speed_kmh=self._pose_speed_kmh(), load_case=self._line_kwargs["load_cases"][0],
                         track_class=first_class, observe_speed=observe_speed, episode_duration=episode_duration,
                         **kwargs)
        self._user_kwargs = {**self.settings.kwargs(), "line": line, "gradients": self._gradients, **route_observations}
        for key in LINE_OWNED:
            self._user_kwargs.pop(key, None)
        self._set_pickle_kwargs()

    # ------------------------------------------------------------------ line settings
    def _set_pickle_kwargs(self) -> None:
        EzPickle.__init__(self, **{**self._user_kwargs, **self._line_kwargs})

    def _set_line_options(self, values: Mapping[str, Any]) -> None:
        """Check and store line settings (``LINE_RESET_OPTIONS``)."""
        out = dict(self._line_kwargs)
        for key, value in values.items():
            if key == "route":
                if value not in ROUTES:
                    raise ValueError(f"route = {value!r}: allowed values are {list(ROUTES)}")
            elif key == "route_seed":
                if value is not None and (isinstance(value, bool) or not isinstance(value, int | np.integer)
                                          or value < 0):
                    raise ValueError(f"route_seed = {value!r}: must be None (drawn at each reset) or an integer >= 0")
                value = None if value is None else int(value)
            elif key == "window_start_m":
                if value is not None:
                    if isinstance(value, bool) or not isinstance(value, int | float | np.number) or not math.isfinite(
                            float(value)):
                        raise ValueError(f"window_start_m = {value!r}: must be None (drawn) or a position on the "
                                         "route (m)")
                    value = float(value)
            elif key == "load_cases":
                value = _choices("load_cases", value, LOAD_CASES)
            elif key == "track_classes":
                value = _choices("track_classes", value, (*ISO_CLASSES, None))
            out[key] = value
        self._line_kwargs = out

    def _generated(self, seed: int) -> Route:
        route = self._routes.get(seed)
        if route is None:
            if len(self._routes) >= ROUTE_CACHE:
                self._routes.pop(next(iter(self._routes)))
            route = self._routes[seed] = self._line.generate(seed, gradients=self._gradients)
        return route

    def _train_extent(self, cfg: Mapping[str, Any], n_cars: int) -> tuple[float, float]:
        """(train length from the head car's front to the tail car's back, the smallest head-car
        position with the whole train on the beam) in m, for the train these settings build."""
        key = (n_cars, os.fspath(cfg.get("vehicle", "chongqing_line3")), repr(cfg.get("vehicle_overrides")))
        if key not in self._train_length_cache:
            vehicle = load_vehicle(key[1], overrides=cfg.get("vehicle_overrides"))
            cars = build_layout(vehicle, n_cars).cars
            head, tail = cars[0], cars[-1]
            self._train_length_cache[key] = (head.length_m / 2 + tail.s_offset_m + tail.length_m / 2,
                                             tail.s_offset_m + tail.length_m / 2 + START_MARGIN_M)
        return self._train_length_cache[key]

    @staticmethod
    def _fade_in_length(irregularity: Mapping[str, Any] | None) -> float:
        """The roughness fade-in length (m) these settings give (the settle time follows from it)."""
        value = (irregularity or {}).get("fade_in_length_m", IrregularityConfig().fade_in_length_m)
        return float(value)

    def _speed_profile(self, route: Route, train_length_m: float) -> SpeedProfile:
        key = (route.name, train_length_m)
        if key not in self._profile_cache:
            if len(self._profile_cache) >= ROUTE_CACHE:
                self._profile_cache.pop(next(iter(self._profile_cache)))
            self._profile_cache[key] = route.speed_profile(train_length_m)
        return self._profile_cache[key]

    def _window_candidates(self, profile: SpeedProfile, earliest_m: float) -> np.ndarray:
        """Profile nodes where a window may start: past the first stop and ``earliest_m``, the planned
        speed at least the line's minimum, and the speed staying above it for the settling run plus
        MIN_RUN_AFTER_SETTLE_S."""
        v_min = self._route.rules.min_episode_speed_mps
        s, v = profile.s_m, profile.v_mps
        low = v < v_min
        # the next node ahead (index) where the speed is below the minimum
        idx = np.where(low, np.arange(len(s)), len(s) - 1)
        next_low = np.minimum.accumulate(idx[::-1])[::-1]
        # settling lasts the fade-in / v + 1 s, 2 s to 10 s (TrainSimulator.settle_time_s)
        settle = np.clip(self._fade_in_m / np.maximum(v, 1e-9) + SETTLE_AFTER_FADE_S, 2.0, MAX_SETTLE_S)
        need = v * (settle + MIN_RUN_AFTER_SETTLE_S)
        ok = (~low) & (s >= max(earliest_m, self._route.stations[0].stop_m)) & (s[next_low] - s >= need)
        cand = s[ok]
        if cand.size == 0:
            raise ValueError(f"route {self._route.name!r}: no position where a window can start")
        return cand

    def _pose_speed_kmh(self) -> float:
        return min(80.0, self._profile.speed_mps(self._window_start_m) * 3.6)

    # ------------------------------------------------------------------ hooks of MonorailTrainEnv
    def _route_key(self) -> tuple[Any, ...]:
        """What identifies the current route (generated routes share a name: their seed tells them apart)."""
        return ("reference",) if self._route is self._reference_route else ("generated", self._route_seed)

    def _alignment(self, ds_m: float) -> SampledAlignment:
        """The current route sampled every ``ds_m`` (m), kept per route (sampling one takes ~0.1 s)."""
        key = (*self._route_key(), ds_m)
        alignment = self._alignments.get(key)
        if alignment is None:
            if len(self._alignments) >= ROUTE_CACHE:
                self._alignments.pop(next(iter(self._alignments)))
            alignment = self._alignments[key] = self._route.sample(ds_m)
        return alignment

    def _place(self, sim: TrainSimulator) -> None:
        """Move a kept simulator onto the current route and window (a new one is built there)."""
        alignment = self._alignment(sim.scenario.track.sample_spacing_m)
        if sim.alignment is not alignment:
            sim.set_alignment(alignment, self._window_start_m)
        elif sim.start_s_m != self._window_start_m:
            sim.set_start_position_m(self._window_start_m)

    def _simulator_key_extra(self) -> tuple[Any, ...]:
        if self._reuse_simulators:  # the route and the window do not need a new simulator: _apply_config
            return ()
        return (*self._route_key(), self._window_start_m)

    def _apply_config(self, cfg: EnvSettings) -> None:
        """The base's, with the train and the twin kept (``_reuse_simulators``): moved first to the
        episode's route and window (the model and its tables depend on neither), and where the base
        builds new ones (another load case) kept aside, to be handed back by ``_new_simulator``."""
        if not self._reuse_simulators:
            super()._apply_config(cfg)
            return
        former = (self._sim, self._twin)
        for sim in former:
            if sim is not None:
                self._place(sim)
        self._new_calls = 0
        try:
            super()._apply_config(cfg)
        finally:
            self._served_twin = None
            if former[0] is not None and self._sim is not former[0]:
                if len(self._spare_simulators) >= SPARE_SIMULATORS:
                    self._spare_simulators.pop(0)
                self._spare_simulators.append(former)

    @staticmethod
    def _model_key(scenario: ScenarioConfig) -> tuple[Any, ...]:
        """The scenario's fields that fix a simulator's model and tables (not the window: it is re-posed)."""
        return (*(getattr(scenario, f) for f in TrainSimulator.MODEL_FIELDS if f != "start_position_m"),
                scenario.irregularity.sample_spacing_m)

    def _new_simulator(self, scenario: ScenarioConfig, vehicle: Any, visual: bool) -> TrainSimulator:
        """The train (first call of an ``_apply_config``) and the twin (second) on the route's
        alignment: on the fast path a kept pair of this model if there is one, re-posed, else a new
        one without the constructor's settle (the env's reset settles it before anything reads it)."""
        if not self._reuse_simulators:  # as before: the route sampled for each simulator
            return TrainSimulator(scenario, vehicle, visual=visual,
                                  alignment=self._route.sample(scenario.track.sample_spacing_m))
        alignment = self._alignment(scenario.track.sample_spacing_m)
        role, self._new_calls = self._new_calls, self._new_calls + 1
        sim: TrainSimulator | None = None
        if role == 0:
            key = self._model_key(scenario)
            for i, (train, twin) in enumerate(self._spare_simulators):
                if train is not None and self._model_key(train.scenario) == key and train.vehicle == vehicle:
                    sim, self._served_twin = train, twin
                    del self._spare_simulators[i]
                    break
        elif role == 1 and self._served_twin is not None:
            sim, self._served_twin = self._served_twin, None
        if sim is None:
            return TrainSimulator(scenario, vehicle, visual=visual, alignment=alignment, settle=False)
        self._place(sim)
        sim.set_scenario(scenario)
        return sim

    def _scenario(self, cfg: EnvSettings) -> ScenarioConfig:
        return dataclasses.replace(super()._scenario(cfg), start_position_m=self._window_start_m)

    def _settling_speed_reference(self, sim: TrainSimulator) -> Any:
        """A new follower of the plan for ``sim`` (one per simulator: each keeps its own state)."""
        traction = sim.vehicle.traction
        follower = ProfileFollower(self._profile, sim.layout.total_mass_kg / sim.scenario.n_cars,
                                   traction.speed_gain_Nspm, traction.integral_gain_Npm,
                                   gravity_along_mps2(self._route, sim.layout))
        self._followers[id(sim)] = follower
        return follower

    def _reference_speed(self, s_m: float) -> float:
        return float(self._profile.speed_mps(s_m))

    # ------------------------------------------------------------------ episodes
    @property
    def route(self) -> Route:
        """The route of the current episode."""
        return self._route

    @property
    def speed_profile(self) -> SpeedProfile:
        """The current route's speed profile for this train (head car position -> m/s)."""
        return self._profile

    def window_candidates_m(self) -> np.ndarray:
        """The window starts a reset of the current route draws from (head car position, m): where
        the train fits behind it and the planned speed is high enough (a study sweeping the line reads them)."""
        return self._window_candidates(self._profile, self._train_extent(self.config, int(self.config["n_cars"]))[1])

    @property
    def line(self) -> Line:
        return self._line

    @property
    def gradients(self) -> bool:
        """Whether the routes carry the line file's grades (the ``gradients`` kwarg)."""
        return self._gradients

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Draw the episode's route (unless fixed), window start, load case and class, then start as
        ``MonorailTrainEnv.reset`` does; ``options`` may hold ``LINE_RESET_OPTIONS`` besides the base's."""
        base_opts = dict(options or {})
        if options is not None and not isinstance(options, Mapping):
            raise ValueError(f"options = {options!r}: expected a dict")
        owned = sorted(set(base_opts) & set(LINE_OWNED))
        if owned:
            raise ValueError(f"options[{owned[0]!r}]: set by the line in MonorailLine; use load_cases, "
                             "track_classes or window_start_m")
        line_opts = {k: base_opts.pop(k) for k in LINE_RESET_OPTIONS if k in base_opts}
        user_base_opts = dict(base_opts)  # the user's base settings: they persist, as in MonorailTrainEnv
        previous_line = dict(self._line_kwargs)
        previous_window = (self._route, self._route_seed, self._profile, self._window_start_m)
        self._followers.clear()  # the reset makes new ones for the simulators it settles
        self._set_line_options(line_opts)
        if seed is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seed)
        rng = self.np_random
        lk = self._line_kwargs
        cfg = {**self.config, **base_opts}
        n_cars = int(cfg["n_cars"])
        try:
            if lk["route"] == "reference":
                route_seed = -1  # an int either way, so that a vector env batches it as one
                route = self._reference_route
            else:
                route_seed = lk["route_seed"] if lk["route_seed"] is not None else int(rng.integers(0, 2**31 - 1))
                route = self._generated(route_seed)
            load = lk["load_cases"][int(rng.integers(len(lk["load_cases"])))]
            track_class = lk["track_classes"][int(rng.integers(len(lk["track_classes"])))]
            length_m, earliest_m = self._train_extent(cfg, n_cars)
            self._fade_in_m = self._fade_in_length(cfg.get("irregularity"))
            profile = self._speed_profile(route, length_m)
            self._route, self._route_seed, self._profile = route, route_seed, profile
            candidates = self._window_candidates(profile, earliest_m)
            start = lk["window_start_m"]
            if start is None:
                start = float(candidates[int(rng.integers(candidates.size))])
            elif start < candidates[0] or start > candidates[-1] or profile.speed_mps(start) < \
                    route.rules.min_episode_speed_mps:
                raise ValueError(f"window_start_m = {start!r}: must be where the planned speed is at least "
                                 f"{route.rules.min_episode_speed_kmh} km/h on route {route.name!r}, between "
                                 f"{candidates[0]:.0f} and {candidates[-1]:.0f} m")
            self._window_start_m = float(start)
            base_opts.update(load_case=load, track_class=track_class, speed_kmh=self._pose_speed_kmh())
            obs, info = super().reset(seed=None, options=base_opts)
        except Exception:  # refused options leave the env as it was
            self._line_kwargs = previous_line
            self._route, self._route_seed, self._profile, self._window_start_m = previous_window
            raise
        self._user_kwargs.update(user_base_opts)
        self._set_pickle_kwargs()
        info.update(route=route.name, route_seed=route_seed, window_start_m=self._window_start_m,
                    load_case=load, track_class=track_class,
                    planned_speed_mps=self._reference_speed(float(self._require_sim().car_position_m[0])))
        return obs, info

    def _step_begin(self, action: Any) -> None:
        super()._step_begin(action)
        for sim in self._physics_simulators():
            sim.set_speed_reference_mps(self._followers[id(sim)](float(sim.car_position_m[0]), self.dt))

    def _episode_end(self, worst_bogie: int) -> dict[str, str]:
        ends = super()._episode_end(worst_bogie)
        if not ends:
            s = float(self._require_sim().car_position_m[0])
            if self._reference_speed(s) < self._route.rules.min_episode_speed_mps:
                return {"truncation_reason": "station_stop"}
        return ends

    def _step_end(self) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = super()._step_end()
        if not self._diverged:
            if "speed_mps" in info:
                info["planned_speed_mps"] = self._reference_speed(float(self._require_sim().car_position_m[0]))
        return obs, reward, terminated, truncated, info

    def _route_preview(self, s_m: np.ndarray) -> tuple[Sequence[float], Sequence[float]]:
        return self._route.preview(s_m)


def make_line_vector_env(num_envs: int = 1, num_threads: int | None = None, autoreset_mode: Any = None,
                         max_episode_steps: int | None = None, **env_kwargs: Any) -> Any:
    """The line ids' ``vector_entry_point``: ``num_envs`` ``MonorailLineEnv`` stepped on a thread pool
    (``envs.vector.threaded_vector_env``, as ``make_threaded_vector_env`` does for the train ids)."""
    from gymnasium.vector import AutoresetMode

    from .vector import threaded_vector_env

    mode = AutoresetMode.NEXT_STEP if autoreset_mode is None else autoreset_mode
    return threaded_vector_env(MonorailLineEnv, num_envs, num_threads, mode, max_episode_steps, **env_kwargs)
