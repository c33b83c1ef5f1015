"""What a car's controller reads from the vehicle bus and the route map, for any track.

``RouteObservations`` adds to a ``MonorailTrainEnv`` subclass the observation blocks a line
controller has (``envs/line.py`` documents them): ``car_mass`` (t per car, load weighing) and
``route_preview`` (curvature, 1/m + left, and cant, rad, at and ahead of the head car or of each
car). The line env reads the preview from its route; ``MonorailTrackPreviewEnv`` reads it from the
sampled alignment of any track (a straight gives zeros, the R100 route its curve), so that a
policy trained on the line runs the straight and curve scenarios with the observation it was
trained on, on the same beams as every other controller there (``agents.evaluate``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from .. import names
from .monorail_train import MonorailTrainEnv

#: Where the route preview is read: ahead of the head car (one block), or ahead of each car (a block per car).
PREVIEW_AT = ("head_car", "each_car")
#: Default preview distances ahead of the head car (m).
PREVIEW_DISTANCES_M = (0.0, 10.0, 20.0, 40.0)
#: The kwargs this mixin owns, with their defaults (on: a line controller's observations).
ROUTE_OBSERVATION_DEFAULTS: dict[str, Any] = {"observe_load": True, "observe_route_preview": True,
                                              "preview_distances_m": PREVIEW_DISTANCES_M,
                                              "route_preview_at": "head_car"}


class RouteObservations:
    """Mixin (before ``MonorailTrainEnv`` in the bases): the ``car_mass`` and ``route_preview`` blocks,
    filled after every step and reset; subclasses give ``_route_preview(s_m)``."""

    observe_load: bool
    observe_route_preview: bool
    preview_distances_m: np.ndarray
    route_preview_at: str

    def _set_route_observations(self, observe_load: bool, observe_route_preview: bool,
                                preview_distances_m: Sequence[float], route_preview_at: str) -> dict[str, Any]:
        """Check and keep the settings; returns them as kwargs (for pickling)."""
        dist = np.asarray(preview_distances_m, dtype=float)
        if dist.ndim != 1 or dist.size == 0 or not np.all(np.isfinite(dist)) or np.any(dist < 0) or dist.max() > 1e3:
            raise ValueError(f"preview_distances_m = {preview_distances_m!r}: must be a non-empty list of distances "
                             "ahead in [0, 1000] m")
        if route_preview_at not in PREVIEW_AT:
            raise ValueError(f"route_preview_at = {route_preview_at!r}: allowed values are {list(PREVIEW_AT)}")
        self.observe_load, self.observe_route_preview = bool(observe_load), bool(observe_route_preview)
        self.preview_distances_m, self.route_preview_at = dist, route_preview_at
        return {"observe_load": self.observe_load, "observe_route_preview": self.observe_route_preview,
                "preview_distances_m": tuple(float(d) for d in dist), "route_preview_at": route_preview_at}

    def _route_preview(self, s_m: np.ndarray) -> tuple[Sequence[float], Sequence[float]]:
        """(curvature 1/m, cant rad) at the track positions ``s_m``."""
        raise NotImplementedError

    def _build_spaces(self) -> None:
        super()._build_spaces()  # type: ignore[misc]
        env: Any = self
        n_cars = env._require_sim().scenario.n_cars
        parts: list[tuple[str, list[str]]] = []
        if self.observe_load:
            parts.append(("car_mass", [names.car_signal(c, "mass_t") for c in range(n_cars)]))
        if self.observe_route_preview:
            cars: list[int | None] = list(range(n_cars)) if self.route_preview_at == "each_car" else [None]
            preview: list[str] = []
            for car in cars:
                preview += [names.route_curvature_name(float(d), car) for d in self.preview_distances_m]
                preview += [names.route_cant_name(float(d), car) for d in self.preview_distances_m]
            parts.append(("route_preview", preview))
        for name, labels in parts:
            start = len(env.observation_names)
            env.observation_names += labels
            env.observation_structure[name] = slice(start, len(env.observation_names))
        n_obs = len(env.observation_names)
        env.observation_space = spaces.Box(-np.inf, np.inf, shape=(n_obs,), dtype=np.float32)
        env._obs = np.zeros(n_obs, dtype=np.float32)
        self._car_mass_t = np.array([c.total_mass_kg / 1000.0 for c in env._require_sim().layout.cars])

    def _fill_route_observation(self, obs: np.ndarray) -> None:
        env: Any = self
        if self.observe_load:
            obs[env.observation_structure["car_mass"]] = self._car_mass_t
        if self.observe_route_preview:
            positions = env._require_sim().car_position_m
            cars = range(len(positions)) if self.route_preview_at == "each_car" else range(1)
            n = len(self.preview_distances_m)
            start = env.observation_structure["route_preview"].start
            for c in cars:
                obs[start:start + n], obs[start + n:start + 2 * n] = self._route_preview(
                    float(positions[c]) + self.preview_distances_m)
                start += 2 * n

    def _observe(self) -> np.ndarray:
        obs = super()._observe()  # type: ignore[misc]
        self._fill_route_observation(obs)
        return obs

    def _step_end(self) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = super()._step_end()  # type: ignore[misc]
        if not self._diverged:  # type: ignore[attr-defined]
            self._fill_route_observation(obs)
        return obs, reward, terminated, truncated, info


class MonorailTrackPreviewEnv(RouteObservations, MonorailTrainEnv):
    """``MonorailTrainEnv`` on its own track (straight, the R100 route, any track file) with a line
    controller's observations: the train's speed, each car's mass and the route preview, read from
    the sampled alignment. Every other kwarg, the dynamics, the beams and the reward are
    ``MonorailTrainEnv``'s; it has no id of its own (``agents.evaluate`` makes it for line policies)."""

    def __init__(self, observe_load: bool = True, observe_route_preview: bool = True,
                 preview_distances_m: Sequence[float] = PREVIEW_DISTANCES_M, route_preview_at: str = "head_car",
                 observe_speed: bool = True, **kwargs: Any) -> None:
        own = self._set_route_observations(observe_load, observe_route_preview, preview_distances_m,
                                           route_preview_at)
        super().__init__(observe_speed=observe_speed, **kwargs)
        self._route_kwargs = own
        self._ezpickle_kwargs = {**self._ezpickle_kwargs, **own}

    def _route_preview(self, s_m: np.ndarray) -> tuple[Sequence[float], Sequence[float]]:
        a = self._require_sim().alignment
        return np.interp(s_m, a.s_m, a.curvature_1pm), np.interp(s_m, a.s_m, a.roll_rad)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        out = super().reset(seed=seed, options=options)
        self._ezpickle_kwargs = {**self._ezpickle_kwargs, **self._route_kwargs}
        return out
