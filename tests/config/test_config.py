"""Configuration loading and validation: every bad value is refused with its key, value and range."""

from __future__ import annotations

import pytest

from monorail_env.config import ConfigError, from_dict, load_scenario, load_vehicle
from monorail_env.config.schema import CouplerConfig, ScenarioConfig


def test_default_vehicle_loads_with_typed_values():
    v = load_vehicle()
    assert v.car_body.middle.passengers_aw3 == 230
    assert isinstance(v.tyres.running.radial_stiffness_Npm, float)
    assert v.car_body.head.inertia_aw0_kgm2 == (2.3e4, 3.6e5, 3.6e5)


@pytest.mark.parametrize(
    ("overrides", "needle"),
    [
        ({"bogie": {"frame_mass_kg": -3.0}}, "vehicle.bogie.frame_mass_kg = -3.0: must be > 0"),
        ({"bogie": {"frame_mas_kg": 3.0}}, "vehicle.bogie.frame_mas_kg: unknown key"),
        ({"tyres": {"running": {"radial_stiffness_Npm": 0.0}}}, "radial_stiffness_Npm = 0.0: must be > 0"),
        ({"coupler": {"clearance_m": -0.001}}, "vehicle.coupler.clearance_m = -0.001: must be >= 0"),
        ({"coupler": {"knee_deflection_m": 0.001}}, "knee_deflection_m = 0.001: must exceed clearance_m"),
        ({"car_body": {"middle": {"seats": "many"}}}, "vehicle.car_body.middle.seats = 'many': expected an integer"),
        ({"secondary_suspension": {"air_spring_load_levelling": 1}}, "expected true or false"),
    ],
)
def test_bad_vehicle_values_name_key_value_and_range(overrides, needle):
    with pytest.raises(ConfigError) as info:
        load_vehicle(overrides=overrides)
    assert needle in str(info.value)


@pytest.mark.parametrize(
    ("overrides", "needle"),
    [
        ({"n_cars": 0}, "scenario.n_cars = 0: must be >= 1"),
        ({"n_cars": 2.5}, "scenario.n_cars = 2.5: expected an integer"),
        ({"speed_kmh": -1.0}, "scenario.speed_kmh = -1.0: must be >= 0"),
        ({"speed_kmh": 500.0}, "scenario.speed_kmh = 500.0: must be <= 160"),
        ({"load_case": "AW9"}, "scenario.load_case = 'AW9': allowed values are"),
        ({"irregularity": {"track_class": "F"}}, "scenario.irregularity.track_class = 'F'"),
        ({"track": {"radius_m": 20.0}}, "scenario.track.radius_m = 20.0: must be >= 50"),
        ({"track": {"layout": "spiral"}}, "scenario.track.layout = 'spiral': allowed values are"),
        ({"sim_dt_s": 0.01}, "scenario.sim_dt_s = 0.01: must be <= 0.00125"),
        ({"record_rate_hz": 300.0}, "whole number of physics steps"),
        ({"irregularity": {"wavelength_min_m": 100.0}}, "wavelength_max_m = 80.0: must exceed"),
    ],
)
def test_bad_scenario_values_name_key_value_and_range(overrides, needle):
    with pytest.raises(ConfigError) as info:
        load_scenario(overrides=overrides)
    assert needle in str(info.value)


def test_yaml_style_exponent_strings_are_numbers_and_other_strings_are_not():
    cfg = from_dict(ScenarioConfig, {"speed_kmh": "6e1"})
    assert cfg.speed_kmh == 60.0
    with pytest.raises(ConfigError, match="expected a number"):
        from_dict(ScenarioConfig, {"speed_kmh": "fast"})


def test_scenario_files_in_configs_load():
    for name in ("train_80kmh_class_a", "single_car_80kmh_class_a", "curve_r100"):
        sc = load_scenario(name)
        assert sc.n_cars >= 1


def test_missing_required_key_is_named():
    data = {k: 1.0 for k in ("pivot_inset_m", "height_m", "bar_mass_kg")}
    with pytest.raises(ConfigError, match="coupler.bar_inertia_kgm2: missing required key"):
        from_dict(CouplerConfig, data, "coupler")


def test_missing_config_file_is_reported():
    with pytest.raises(ConfigError, match=r"no such vehicle file .*no_such_vehicle\.yaml.*known: \['chongqing_line3'"):
        load_vehicle("no_such_vehicle")
    with pytest.raises(ConfigError, match=r"no such vehicle file .*missing\.yaml"):
        load_vehicle("/nonexistent/missing.yaml")
