"""The env's settings in one place: every ``MonorailTrainEnv`` kwarg with its default, what it means
and whether ``reset(options=...)`` may change it. The env's EzPickle kwargs, its reset options and
the kwarg table of its docstring are derived from this declaration (the constructor's explicit
signature is checked against it by a test), so a new setting is added here once."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping, Sequence
from typing import Any

from ..aero.wind import WindConfig
from ..config.schema import DEFAULT_VEHICLE
from .action_modes import names_in_words


def _setting(default: Any, meaning: str, *, reset: bool = False, table_default: str | None = None) -> Any:
    """A dataclass field carrying its docstring line and whether it is a reset option."""
    return dataclasses.field(default=default, metadata={"meaning": meaning, "reset": reset,
                                                        "table_default": table_default})


@dataclasses.dataclass(frozen=True)
class EnvSettings:
    """The constructor kwargs of ``MonorailTrainEnv`` as given (validated by the env)."""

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

    def kwargs(self) -> dict[str, Any]:
        """Every setting as the constructor's kwargs (EzPickle's, so a pickle rebuilds the same env)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def scenario(self) -> dict[str, Any]:
        """The settings that ``reset(options=...)`` may change, which fix the simulated scenario."""
        return {name: getattr(self, name) for name in RESET_OPTIONS}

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
