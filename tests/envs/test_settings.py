"""The env's settings are declared once (EnvSettings): the constructor, EzPickle, reset options and
the docstring's table must all agree with that declaration."""

from __future__ import annotations

import dataclasses
import inspect
import pickle

import gymnasium as gym
import numpy as np
import pytest

import monorail_env  # noqa: F401
from monorail_env.envs.monorail_train import MonorailTrainEnv
from monorail_env.envs.settings import FIELD_NAMES, RESET_OPTIONS, EnvSettings


def test_the_constructor_signature_is_the_settings_declaration():
    params = list(inspect.signature(MonorailTrainEnv.__init__).parameters.values())[1:]
    assert [p.name for p in params] == list(FIELD_NAMES)
    defaults = {f.name: f.default for f in dataclasses.fields(EnvSettings)}
    assert {p.name: p.default for p in params} == defaults


def test_the_docstring_table_lists_every_setting_with_its_default():
    doc = MonorailTrainEnv.__doc__
    assert "{kwarg_table}" not in doc
    rows = [line.strip() for line in doc.splitlines() if line.strip().startswith("| ")][1:]
    assert [r.split("|")[1].strip() for r in rows] == list(FIELD_NAMES)
    assert '| track_class | "A" |' in doc and "| n_cars | 4 |" in doc


def test_reset_options_change_the_pickled_settings():
    env = gym.make("monorail_env:MonorailSingleCar-v0", episode_duration=0.05).unwrapped
    assert set(RESET_OPTIONS) <= set(FIELD_NAMES) and "d2_weight" not in RESET_OPTIONS
    env.reset(seed=0, options={"speed_kmh": 40.0, "load_case": "AW3"})
    assert env.settings.speed_kmh == 40.0 and env.settings.episode_duration == 0.05
    clone = pickle.loads(pickle.dumps(env))
    assert clone.config["speed_kmh"] == 40.0 and clone.config["load_case"] == "AW3"
    with pytest.raises(dataclasses.FrozenInstanceError):
        env.settings.speed_kmh = 10.0  # type: ignore[misc]


def test_evaluation_kwargs_leave_out_the_twin_and_the_terms_that_need_it():
    from monorail_env.envs.settings import without_passive_twin

    trained = {"d2_excess_weight": 40.0, "comfort_weight_lateral": 4.0}
    with pytest.raises(ValueError, match="d2_excess_weight"):
        gym.make("monorail_env:MonorailSingleCar-v1", **{**trained, "comfort_baseline": "none"})
    env = gym.make("monorail_env:MonorailSingleCar-v1", episode_duration=0.05, **without_passive_twin(trained))
    env.reset(seed=0)
    info = env.step(np.zeros(env.action_space.shape))[4]
    assert env.unwrapped._twin is None and "baseline_d2" not in info
    assert env.unwrapped.comfort_weight_lateral == 4.0


def test_the_settings_check_themselves_with_the_env_messages():
    """EnvSettings is where the checks live: the same errors with or without an env."""
    with pytest.raises(ValueError, match=r"n_cars = 0: must be an integer in 1\.\.8"):
        EnvSettings(n_cars=0)
    with pytest.raises(ValueError, match="d2_excess_weight = 1.0: needs comfort_baseline='passive_twin'"):
        EnvSettings(d2_excess_weight=1.0)
    with pytest.raises(ValueError, match="ctrl_dt = 0.0105: must be a whole number of physics steps"):
        EnvSettings(ctrl_dt=0.0105)
    with pytest.raises(ValueError, match="observe_speed = 1: expected True or False"):
        EnvSettings(observe_speed=1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="speed_kmh"):
        dataclasses.replace(EnvSettings(), speed_kmh=120.0)  # a replacement is checked too
    s = EnvSettings(n_cars=np.int64(2), speed_kmh=np.float32(60.0), observe_speed=np.bool_(True),
                    controlled_dampers=["car0_front_bogie_lateral_damper"], wind={"mean_speed_mps": 10.0})
    assert type(s.n_cars) is int and type(s.speed_kmh) is float and s.speed_kmh == 60.0
    assert s.controlled_dampers == ("car0_front_bogie_lateral_damper",) and s.observe_speed is True
    assert s.wind == {"mean_speed_mps": 10.0} and s.wind_config.mean_speed_mps == 10.0  # as given, and parsed
    assert s.camera_name is None and s.camera == "overview" and s.frame_skip == 10
    assert EnvSettings(sensor_noise_std=(0.1, 0.2)).noise_std_pair == (0.1, 0.2)


def test_the_settings_map_onto_the_scenario():
    sc = EnvSettings(n_cars=2, speed_kmh=50.0, track_class="C", load_case="AW2", sim_dt=0.0005,
                     episode_duration=3.0, irregularity={"gd_n0_m3": 5e-7}).scenario()
    assert (sc.n_cars, sc.speed_kmh, sc.load_case, sc.sim_dt_s, sc.duration_s) == (2, 50.0, "AW2", 0.0005, 3.0)
    assert sc.record_rate_hz == 2000.0 and sc.seed == 0 and sc.tyre_spin == "kernel"
    assert sc.irregularity.psd == "iso8608" and sc.irregularity.track_class == "C"
    assert sc.irregularity.gd_n0_m3 == 5e-7
    assert EnvSettings(track_class=None).scenario().irregularity.psd == "none"
    assert EnvSettings(track="curve_r100").scenario().track.layout != "straight"
    with pytest.raises(ValueError, match="no_such_track"):
        EnvSettings(track="no_such_track").scenario()


def test_the_env_reads_its_settings_and_only_the_reward_weights_are_assignable():
    env = gym.make("monorail_env:MonorailSingleCar-v1", episode_duration=0.05).unwrapped
    assert env.observe_damper_state is True and env.observe_speed is False and env.info_level == "full"
    assert env.config == env.settings.reset_options() and env.config["n_cars"] == 1
    with pytest.raises(AttributeError, match="observe_speed is a setting of the env: read-only"):
        env.observe_speed = True
    env.d2_excess_weight = 3.0  # as the lagrangian option does between steps
    assert env.settings.d2_excess_weight == 3.0 and env.d2_excess_weight == 3.0
    assert env._ezpickle_kwargs["d2_excess_weight"] == 0.0  # a pickle rebuilds the construction's settings
    with pytest.raises(ValueError, match="d2_excess_weight = -1.0"):
        env.d2_excess_weight = -1.0
    passive = gym.make("monorail_env:MonorailSingleCar-v0", episode_duration=0.05).unwrapped
    with pytest.raises(ValueError, match="needs comfort_baseline='passive_twin'"):
        passive.d2_excess_weight = 1.0
