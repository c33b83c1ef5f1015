"""Bad configuration files and extreme values: each a ConfigError naming the file or key and the limit."""

from __future__ import annotations

import gymnasium as gym
import pytest

from monorail_env.config import ConfigError, load_scenario, load_vehicle, read_config
from monorail_env.config.schema import MAX_DURATION_S


def test_yaml_syntax_error_names_the_file_and_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("layout: straight\nlength_m: [1, 2\n")
    for load in (lambda: load_vehicle(bad), lambda: load_scenario(bad), lambda: read_config("track", bad, "track")):
        with pytest.raises(ConfigError, match=r"bad\.yaml.*YAML syntax error at line \d+, column \d+"):
            load()
    with pytest.raises(ValueError, match=r"bad\.yaml.*YAML syntax error at line"):
        gym.make("monorail_env:MonorailSingleCar-v1", track=str(bad))


@pytest.mark.parametrize("kind", ["vehicle", "scenario", "track"])
def test_empty_file_is_an_error(tmp_path, kind):
    empty = tmp_path / "empty.yaml"
    empty.write_text("# nothing but a comment\n")
    load = {"vehicle": lambda: load_vehicle(empty), "scenario": lambda: load_scenario(empty),
            "track": lambda: read_config("track", empty, "track")}[kind]
    with pytest.raises(ConfigError, match=r"empty\.yaml' is empty"):
        load()


def test_a_directory_is_not_a_config_file(tmp_path):
    folder = tmp_path / "folder.yaml"
    folder.mkdir()
    with pytest.raises(ConfigError, match=r"folder\.yaml' is a directory"):
        load_vehicle(folder)


@pytest.mark.parametrize(("overrides", "needle"), [
    ({"tyres": {"running": {"radial_stiffness_Npm": 1.25e30}}}, r"radial_stiffness_Npm = 1\.25e\+30: beyond the "
     r"plausible magnitude 1e\+10 N/m"),
    ({"car_body": {"middle": {"mass_aw0_kg": 1e30}}}, r"mass_aw0_kg = 1e\+30: beyond the plausible magnitude "
     r"1e\+06 kg"),
    ({"coupler": {"bar_inertia_kgm2": [2.0, 1e12, 12.5]}}, r"bar_inertia_kgm2\[1\] = 1000000000000\.0: beyond"),
])
def test_implausible_vehicle_values_are_refused(overrides, needle):
    with pytest.raises(ConfigError, match=needle):
        load_vehicle(overrides=overrides)


def test_implausible_scenario_values_are_refused():
    with pytest.raises(ConfigError, match=r"track\.length_m = 1000000000\.0: beyond the plausible magnitude 100000 m"):
        load_scenario(overrides={"track": {"length_m": 1e9}})
    with pytest.raises(ConfigError, match=rf"duration_s = 1000000000000\.0: must be <= {MAX_DURATION_S}"):
        load_scenario(overrides={"duration_s": 1e12})
    # the shipped files are all inside the limits
    for name in ("paper_straight", "paper_curve", "curve_r100", "single_car_80kmh_class_a", "train_80kmh_class_a"):
        load_scenario(name)


def test_missing_keys_take_their_documented_defaults(tmp_path):
    """Decided: scenario and track keys are optional (n_cars 4, layout straight); vehicle keys are not."""
    sc_file = tmp_path / "sc.yaml"
    sc_file.write_text("speed_kmh: 40.0\n")
    sc = load_scenario(sc_file)
    assert sc.n_cars == 4 and sc.speed_kmh == 40.0
    track = read_config("track", _write(tmp_path / "t.yaml", "length_m: 500.0\n"), "track")
    assert load_scenario(None, overrides={"track": track}).track.layout == "straight"
    with pytest.raises(ConfigError, match="missing required key"):
        load_vehicle(_write(tmp_path / "v.yaml", "bogie: {}\n"))


def _write(path, text):
    path.write_text(text)
    return path
