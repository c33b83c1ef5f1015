"""The env's settings in one place: every ``MonorailTrainEnv`` kwarg with its default, what it means,
whether ``reset(options=...)`` may change it, its check and its share of the simulated scenario.

``EnvSettings`` is the one form of them: building one checks every setting (an error names it, its
value and what is allowed) and normalises it (numbers as int or float, flags as bool, a path as a
string, a damper list as a tuple); ``scenario()`` maps them onto the ``ScenarioConfig`` the simulator
runs. The env builds one from its kwargs, replaces it for reset options and reads it; its EzPickle
kwargs, its reset options and the kwarg table of its docstring are derived from this declaration
(the constructor's explicit signature is checked against it by a test), so a new setting is added
here once."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..aero.wind import WindConfig, parse_wind
from ..config import ISO_CLASSES, LOAD_CASES, ConfigError, ScenarioConfig, load_scenario, read_config
from ..config.schema import DEFAULT_VEHICLE, MAX_CARS, SERVICE_MAX_SPEED_KMH
from ..config.schema import MAX_SIM_DT_S as SCHEMA_MAX_SIM_DT_S
from ..config.validation import number
from ..metrics.safety import OVERTURNING_LIMIT
from ..physics.assembly import TYRE_SPIN_FORMULATIONS
from .action_modes import ACTION_MODES, names_in_words
from .dampers import checked_controlled_dampers
from .observation import noise_pair
from .rendering import MAX_RENDER_HEIGHT, MAX_RENDER_WIDTH, check_camera_name
from .reward import MAX_D2_EXCESS_POWER

#: Largest physics step the env accepts (s): the scenario schema's limit (the four-car model
#: diverges at 1.5 ms, measured; 1.25 ms is the largest step the fast variant uses).
MAX_SIM_DT_S = SCHEMA_MAX_SIM_DT_S
#: What the comfort reward is measured against: nothing (the absolute weighted mean square), or a
#: passive twin: the same train with passive dampers on the same beam, stepped alongside.
COMFORT_BASELINES = ("none", "passive_twin")
#: What ``info_level`` may be (see the env's docstring, Episode End).
INFO_LEVELS = ("full", "minimal")
#: What ``render_mode`` may be besides None (the env's ``metadata["render_modes"]``).
RENDER_MODES = ("rgb_array",)
#: The weights and thresholds the reward reads (``reward.RewardWeights``): a training loop may
#: change one between steps (the ``lagrangian`` option sets ``d2_excess_weight``), so the env's
#: attributes of these names are settable; its other setting attributes are read-only.
REWARD_SETTINGS = ("comfort_weight_vertical", "comfort_weight_lateral", "d2_weight", "d2_threshold",
                   "d2_excess_weight", "d2_excess_power", "energy_weight", "actuator_power_weight")
#: Flags: True or False.
FLAGS = ("terminate_on_liftoff", "observe_damper_state", "observe_previous_action", "observe_speed",
         "observe_velocity_estimate", "observe_angular_velocity", "observe_stabilizing_imbalance")


def _setting(default: Any, meaning: str, *, reset: bool = False, table_default: str | None = None) -> Any:
    """A dataclass field carrying its docstring line and whether it is a reset option."""
    return dataclasses.field(default=default, metadata={"meaning": meaning, "reset": reset,
                                                        "table_default": table_default})


@dataclasses.dataclass(frozen=True)
class EnvSettings:
    """The constructor kwargs of ``MonorailTrainEnv``, checked and normalised (the module docstring);
    ``wind``, the sensor noise and ``camera_name`` stay as given (``wind_config``, the ``*_pair``
    properties and ``camera`` are their checked forms), so that a pickle and ``kwargs()`` show what
    the user wrote."""

    n_cars: int = _setting(4, "cars in the train, 1-8", reset=True)
    speed_kmh: float = _setting(80.0, "set speed, 0-80 km/h", reset=True)
    track_class: str | None = _setting("A", 'ISO 8608 class "A"-"E", or None for a perfectly smooth beam',
                                       reset=True)
    load_case: str = _setting("AW0", 'passenger load "AW0"-"AW3"', reset=True)
    ctrl_dt: float = _setting(0.01, "control step (s), a whole number of physics steps", reset=True)
    sim_dt: float = _setting(0.001, "physics step (s), at most 0.00125 (the model diverges at 1.5 ms)", reset=True)
    tyre_spin: str = _setting("kernel", '"kernel": tyre spins integrated in the force kernel; "mujoco": hinged '
                              "tyre bodies (0.2.0)", reset=True)
    episode_duration: float = _setting(20.0, "episode length (s)", reset=True)
    action_mode: str = _setting("force", names_in_words(), reset=True)
    controlled_dampers: str | Sequence[str] = _setting("all", '"all", "lateral", "vertical" or a list of damper '
                                                       "names", reset=True)
    track: str | os.PathLike[str] = _setting("straight_3km", 'a shipped track ("straight_3km", "curve_r100") or '
                                             "a YAML path", reset=True)
    irregularity: Mapping[str, Any] | None = _setting(None, 'config overrides after track_class, e.g. '
                                                      '{"gd_n0_m3": 5e-7}, {"psd": "fitted"}', reset=True)
    irregularity_seed: int | None = _setting(None, "fixes the beam realisation (None: drawn from np_random at "
                                             "each reset)", reset=True)
    vehicle: str | os.PathLike[str] = _setting(DEFAULT_VEHICLE, "a shipped vehicle file or a YAML path", reset=True)
    vehicle_overrides: Mapping[str, Any] | None = _setting(None, "nested overrides of that vehicle file",
                                                           reset=True)
    wind: WindConfig | Mapping[str, Any] | None = _setting(None, "crosswind on the car bodies: None (none) or a "
                                                           "mapping of aero.wind.WindConfig fields, e.g. "
                                                           '{"mean_speed_mps": 15.0} (docs/wind.md)', reset=True)
    comfort_weight_vertical: float = _setting(1.0, "weight of the vertical comfort term")
    comfort_weight_lateral: float = _setting(1.0, "weight of the lateral comfort term")
    d2_weight: float = _setting(1.0, "D2 penalty weight")
    d2_threshold: float = _setting(0.6, "D2 at which the penalty starts (below the 0.8 limit)")
    d2_excess_weight: float = _setting(0.0, "penalty per unit of D2 above the passive twin's (needs "
                                       'comfort_baseline="passive_twin")')
    d2_excess_power: float = _setting(1.0, "1: the D2 excess is max(0, D2 - D2_twin); p > 1: the signed "
                                      "p-power difference, aimed at the D2 maximum")
    energy_weight: float = _setting(0.0, "dissipated-power penalty weight")
    actuator_power_weight: float = _setting(0.0, 'electrical-power penalty weight of the force actuators '
                                            '(action_mode="active" only)')
    termination_penalty: float = _setting(10.0, "cost per step left when the episode terminates early")
    terminate_on_liftoff: bool = _setting(True, "end the episode when a stabilizing tyre lifts off")
    sensor_noise_std: float | Sequence[float] = _setting(0.0, "white noise on the acceleration channels: a "
                                                         "number, or (linear m/s^2, angular rad/s^2)")
    sensor_bias_std: float | Sequence[float] = _setting(0.0, "a constant per-episode bias, drawn as the noise")
    observe_damper_state: bool = _setting(False, "observe the controlled dampers' velocity and stroke")
    observe_previous_action: bool = _setting(False, "observe the previous (clipped) action")
    observe_speed: bool = _setting(False, "observe the train's mean speed")
    observe_velocity_estimate: bool = _setting(False, "observe leaky-integrated floor velocities")
    observe_angular_velocity: bool = _setting(False, "observe the car bodies' rate gyros")
    observe_stabilizing_imbalance: bool = _setting(False, "observe each bogie's signed stabilizing-tyre load "
                                                   "imbalance (D2 with its side)")
    comfort_baseline: str = _setting("none", '"none" or "passive_twin": comfort measured against a passive twin')
    info_level: str = _setting("full", '"full": every per-step statistic in info; "minimal": the reward terms, '
                               "time_s and the episode's end only, for training loops that read no more")
    twin_thread: bool | None = _setting(None, "step the passive twin on a second thread while the train steps "
                                        "(the same numbers); None: with two cores or more and two cars or more")
    render_mode: str | None = _setting(None, 'None or "rgb_array" (MUJOCO_GL=egl or osmesa when headless)')
    width: int = _setting(640, "rendered frame width in pixels (at most 1280)")
    height: int = _setting(360, "rendered frame height in pixels (at most 720)")
    camera_name: str | None = _setting(None, 'the rendered view: "overview" (None), "side_tracking", "trackside" or '
                                       '"onboard" (envs/rendering.py), as Gymnasium MuJoCo envs\' camera_name')

    def __post_init__(self) -> None:
        """Check every setting, in the order the env always checked them, and normalise it in place."""
        put = self._put
        if self.render_mode is not None and self.render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode = {self.render_mode!r}: allowed values are None, {list(RENDER_MODES)}")
        put("width", int(number("width", self.width, 1, MAX_RENDER_WIDTH, unit="pixels")))
        put("height", int(number("height", self.height, 1, MAX_RENDER_HEIGHT, unit="pixels")))
        check_camera_name(self.camera_name)  # kept as given: None is the default view
        for name in ("comfort_weight_vertical", "comfort_weight_lateral", "d2_weight"):
            put(name, number(name, getattr(self, name), lo=0.0))
        threshold = self.d2_threshold
        put("d2_threshold", number("d2_threshold", threshold, 0.0, OVERTURNING_LIMIT))
        if not self.d2_threshold < OVERTURNING_LIMIT:
            raise ValueError(f"d2_threshold = {threshold!r}: must be below the D2 limit {OVERTURNING_LIMIT}")
        weight = self.d2_excess_weight
        put("d2_excess_weight", number("d2_excess_weight", weight, lo=0.0))
        if self.d2_excess_weight > 0.0 and self.comfort_baseline != "passive_twin":
            raise ValueError(f"d2_excess_weight = {weight!r}: needs comfort_baseline='passive_twin' (the twin's D2 "
                             f"is the reference), got comfort_baseline = {self.comfort_baseline!r}")
        put("d2_excess_power", number("d2_excess_power", self.d2_excess_power, 1.0, MAX_D2_EXCESS_POWER))
        for name in ("energy_weight", "actuator_power_weight", "termination_penalty"):
            put(name, number(name, getattr(self, name), lo=0.0))
        for name in FLAGS:
            flag = getattr(self, name)
            if not isinstance(flag, bool | np.bool_):
                raise ValueError(f"{name} = {flag!r}: expected True or False")
            put(name, bool(flag))
        if self.comfort_baseline not in COMFORT_BASELINES:
            raise ValueError(f"comfort_baseline = {self.comfort_baseline!r}: allowed values are "
                             f"{list(COMFORT_BASELINES)}")
        if self.info_level not in INFO_LEVELS:
            raise ValueError(f"info_level = {self.info_level!r}: allowed values are {list(INFO_LEVELS)}")
        if self.twin_thread is not None:
            if not isinstance(self.twin_thread, bool | np.bool_):
                raise ValueError(f"twin_thread = {self.twin_thread!r}: expected True, False or None (on with two "
                                 "cores and two cars or more)")
            put("twin_thread", bool(self.twin_thread))
        put("_noise_pairs", (noise_pair("sensor_noise_std", self.sensor_noise_std),
                             noise_pair("sensor_bias_std", self.sensor_bias_std)))
        self._check_scenario()

    def _check_scenario(self) -> None:
        """The reset options' checks (what fixes the simulated scenario)."""
        put = self._put
        n = self.n_cars
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 1 <= int(n) <= MAX_CARS:
            raise ValueError(f"n_cars = {n!r}: must be an integer in 1..{MAX_CARS}")
        put("n_cars", int(n))
        # the service maximum; scenario files may go to SCENARIO_MAX_SPEED_KMH for stress tests
        put("speed_kmh", number("speed_kmh", self.speed_kmh, 0.0, SERVICE_MAX_SPEED_KMH, unit="km/h"))
        tc = self.track_class
        if tc is not None and tc not in ISO_CLASSES:
            raise ValueError(f"track_class = {tc!r}: allowed values are {list(ISO_CLASSES)} or None (smooth beam)")
        if self.load_case not in LOAD_CASES:
            raise ValueError(f"load_case = {self.load_case!r}: allowed values are {list(LOAD_CASES)}")
        sim_dt = number("sim_dt", self.sim_dt, 0.0, MAX_SIM_DT_S, lo_open=True, unit="s")
        ctrl_dt = number("ctrl_dt", self.ctrl_dt, sim_dt, 1.0, unit="s (at least sim_dt)")
        ratio = ctrl_dt / sim_dt
        if abs(ratio - round(ratio)) > 1e-6 * ratio:
            raise ValueError(f"ctrl_dt = {self.ctrl_dt!r}: must be a whole number of physics steps "
                             f"(sim_dt = {sim_dt!r} s gives {ratio:.6g})")
        put("sim_dt", sim_dt)
        put("ctrl_dt", ctrl_dt)
        if self.tyre_spin not in TYRE_SPIN_FORMULATIONS:
            raise ValueError(f"tyre_spin = {self.tyre_spin!r}: allowed values are {list(TYRE_SPIN_FORMULATIONS)}")
        put("episode_duration", number("episode_duration", self.episode_duration, ctrl_dt, 1.0e5,
                                       unit="s (at least ctrl_dt)"))
        if self.action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode = {self.action_mode!r}: allowed values are {list(ACTION_MODES)}")
        put("controlled_dampers", checked_controlled_dampers(self.controlled_dampers))
        seed = self.irregularity_seed
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
                raise ValueError(f"irregularity_seed = {seed!r}: must be None or an integer >= 0")
            put("irregularity_seed", int(seed))
        if not isinstance(self.vehicle, str | os.PathLike):
            raise ValueError(f"vehicle = {self.vehicle!r}: expected the name of a shipped vehicle file "
                             f"(e.g. {DEFAULT_VEHICLE!r}) or a .yaml path")
        put("vehicle", os.fspath(self.vehicle))
        for key in ("irregularity", "vehicle_overrides"):
            value = getattr(self, key)
            if value is not None and not isinstance(value, Mapping):
                raise ValueError(f"{key} = {value!r}: expected None or a mapping of config keys")
        put("_wind_config", parse_wind(self.wind, "wind"))  # a ConfigError (a ValueError) names the bad key
        track = self.track
        if not isinstance(track, str | os.PathLike):  # a mapping of track keys goes in a track or scenario file
            raise ValueError(f"track = {track!r} (of type {type(track).__name__}): expected the name of a file in "
                             "configs/track/ (e.g. 'straight_3km') or the path of a track .yaml file")
        put("track", os.fspath(track))

    def _put(self, name: str, value: Any) -> None:
        object.__setattr__(self, name, value)  # the normalised value in the frozen instance

    # ------------------------------------------------------------------ checked forms
    @property
    def wind_config(self) -> WindConfig:
        """``wind`` parsed (``WindConfig()``, no wind, for None)."""
        wind: WindConfig = self._wind_config  # type: ignore[attr-defined]
        return wind

    @property
    def noise_std_pair(self) -> tuple[float, float]:
        """``sensor_noise_std`` as (linear m/s^2, angular rad/s^2)."""
        pair: tuple[float, float] = self._noise_pairs[0]  # type: ignore[attr-defined]
        return pair

    @property
    def bias_std_pair(self) -> tuple[float, float]:
        """``sensor_bias_std`` as (linear m/s^2, angular rad/s^2)."""
        pair: tuple[float, float] = self._noise_pairs[1]  # type: ignore[attr-defined]
        return pair

    @property
    def camera(self) -> str:
        """The rendered view ``camera_name`` names (``rendering.DEFAULT_CAMERA`` for None)."""
        return check_camera_name(self.camera_name)

    @property
    def frame_skip(self) -> int:
        """Physics steps per control step."""
        return int(round(self.ctrl_dt / self.sim_dt))

    def kwargs(self) -> dict[str, Any]:
        """Every setting as the constructor's kwargs (EzPickle's, so a pickle rebuilds the same env)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def reset_options(self) -> dict[str, Any]:
        """The settings that ``reset(options=...)`` may change, which fix the simulated scenario (the
        env's ``config``): checked, the wind as its ``WindConfig``."""
        return {name: self.wind_config if name == "wind" else getattr(self, name) for name in RESET_OPTIONS}

    def read_track(self) -> dict[str, Any]:
        """Track keys from ``configs/track/<track>.yaml`` or the YAML path ``track`` (as the scenario loader
        reads them)."""
        try:
            return read_config("track", self.track, "track")
        except ConfigError as exc:
            raise ValueError(str(exc)) from None

    def scenario(self, track: Mapping[str, Any] | None = None) -> ScenarioConfig:
        """The ``ScenarioConfig`` these settings simulate: ``track`` the track keys (``read_track()``'s,
        which a caller may keep; None: read now), the beam's irregularity from ``track_class`` then
        ``irregularity``, every sample recorded, seed 0 (the env passes each episode's seed to the
        simulator's reset)."""
        irregularity: dict[str, Any] = (
            {"psd": "none"} if self.track_class is None else {"psd": "iso8608", "track_class": self.track_class}
        )
        if self.irregularity:
            irregularity.update(self.irregularity)
        overrides = {
            "n_cars": self.n_cars, "speed_kmh": self.speed_kmh, "load_case": self.load_case,
            "sim_dt_s": self.sim_dt, "duration_s": self.episode_duration,
            "record_rate_hz": 1.0 / self.sim_dt, "seed": 0,
            "track": self.read_track() if track is None else track, "irregularity": irregularity,
            "vehicle": self.vehicle, "tyre_spin": self.tyre_spin,
        }
        try:
            return load_scenario(None, overrides=overrides)
        except ConfigError as exc:
            raise ValueError(f"invalid environment settings: {exc}") from exc

    @classmethod
    def from_kwargs(cls, values: Mapping[str, Any]) -> EnvSettings:
        """The settings among ``values`` (e.g. the constructor's ``locals()``), every field required."""
        return cls(**{name: values[name] for name in FIELD_NAMES})

    @classmethod
    def markdown_table(cls) -> str:
        """The docstring's kwarg table: name, default, meaning."""
        rows = ["| kwarg | default | meaning |", "|---|---|---|"]
        for f in dataclasses.fields(cls):
            default = f.metadata["table_default"] or repr(f.default).replace("'", '"')
            rows.append(f"| {f.name} | {default} | {f.metadata['meaning']} |")
        return "\n".join(rows)


FIELD_NAMES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(EnvSettings))
#: Settings that ``reset(options=...)`` may change (they persist for later resets).
RESET_OPTIONS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(EnvSettings) if f.metadata["reset"])


def without_passive_twin(kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """``kwargs`` with the reward's passive twin left out (``comfort_baseline="none"`` and no reward
    term that needs the twin) and the full ``info``: for evaluation, which reads the episode summary
    and the dampers' power, not the reward, and need not step a second train."""
    return {**kwargs, "comfort_baseline": "none", "d2_excess_weight": 0.0, "info_level": "full"}
