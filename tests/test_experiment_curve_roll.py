"""experiments/curve_roll_scan.py and experiments/curve_d2_firming.py: the policy copy that pins a
value (the source folder untouched), the paired table against a hand computation, the firming
actions' closed forms, and the arguments each refuses."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pandas as pd
import pytest
from experiment_script import load_script

from monorail_env.agents.classical import CURVE_ROLL_GAIN, CURVE_ROLL_SKYHOOK_SCALE
from monorail_env.agents.train import policy_folder


def test_a_policy_copy_pins_the_value_and_leaves_the_source_alone(tmp_path):
    scan = load_script("curve_roll_scan")
    source = policy_folder("ppo", "default")
    before = (source / "env_kwargs.json").read_text()
    name = scan._policy_copy("ppo:default", 12345.0, tmp_path)
    algo, _, folder = name.partition(":")
    assert algo == "ppo"
    pinned = json.loads((policy_folder("ppo", folder) / "env_kwargs.json").read_text())
    assert pinned["per_car"]["residual"]["gains"]["vertical"][CURVE_ROLL_GAIN] == 12345.0
    assert (source / "env_kwargs.json").read_text() == before
    assert (policy_folder("ppo", folder) / "model.zip").read_bytes() == (source / "model.zip").read_bytes()


def test_a_policy_copy_pins_the_scanned_key(tmp_path):
    scan = load_script("curve_roll_scan")
    name = scan._policy_copy("ppo:default", 0.25, tmp_path, key=CURVE_ROLL_SKYHOOK_SCALE)
    pinned = json.loads((policy_folder("ppo", name.partition(":")[2]) / "env_kwargs.json").read_text())
    vertical = pinned["per_car"]["residual"]["gains"]["vertical"]
    assert vertical[CURVE_ROLL_SKYHOOK_SCALE] == 0.25
    assert vertical[CURVE_ROLL_GAIN] == 36000.0  # the folder's own relative roll, untouched


def test_the_line_runs_on_its_own_seeds(tmp_path):
    scan = load_script("curve_roll_scan")
    jobs = scan.jobs_of(["modal_skyhook@offset"], [1.0, 0.5], [7], tmp_path, CURVE_ROLL_SKYHOOK_SCALE, [7, 8, 9])
    seeds = {(j[1], j[3], j[4].env_id, j[4].load_case): set() for j in jobs}
    for j in jobs:
        seeds[(j[1], j[3], j[4].env_id, j[4].load_case)].add(j[5])
    for (_, _, env_id, _), s in seeds.items():
        assert s == ({7, 8, 9} if env_id == "MonorailLine-v1" else {7})
    assert {j[2] for j in jobs} == {CURVE_ROLL_SKYHOOK_SCALE}


def test_a_policy_without_a_pinned_law_is_refused(tmp_path):
    scan = load_script("curve_roll_scan")
    plain = tmp_path / "plain"
    shutil.copytree(policy_folder("ppo", "agents/pretrained/ppo_per_car_MonorailLine-v1"), plain)
    with pytest.raises(ValueError, match="no pinned modal_skyhook gains"):
        scan._policy_copy(f"ppo:{plain}", 1.0, tmp_path / "work")


def test_the_table_pairs_each_value_with_passive_on_the_same_seed():
    scan = load_script("curve_roll_scan")
    rows = []
    for seed, (lat_p, ver_p, d2_p) in zip((1, 2), ((2.0, 2.5, 0.40), (2.2, 2.7, 0.44)), strict=True):
        rows.append({"controller": "passive", "key": CURVE_ROLL_GAIN, "value": 0.0, "env_id": "E", "load_case": "AW0",
                     "seed": seed, "lateral": lat_p, "vertical": ver_p, "d2": d2_p})
        rows.append({"controller": "law", "key": CURVE_ROLL_GAIN, "value": 5.0, "env_id": "E", "load_case": "AW0",
                     "seed": seed, "lateral": lat_p * 1.004, "vertical": ver_p * 0.97, "d2": d2_p - 0.004 * seed})
    out = scan.table(pd.DataFrame(rows)).iloc[0]
    assert out["controller"] == "law @ 5"
    assert out["d_lateral_pct"] == pytest.approx(0.4)
    assert out["d_vertical_pct"] == pytest.approx(-3.0)
    assert out["d_d2_max"] == pytest.approx(-0.006)
    assert not out["worse_than_passive"]  # +0.4 % is inside the floor's 0.5 %; a large rise is not
    rows[1]["lateral"] = rows[3]["lateral"] = 9.0
    assert bool(scan.table(pd.DataFrame(rows)).iloc[0]["worse_than_passive"])


@pytest.mark.parametrize(("argv", "match"), [
    (["--values", "1,-2"], "every value of curve_relative_roll_Nspm must be a finite number >= 0"),
    (["--values", "1,inf"], "every value of curve_relative_roll_Nspm must be a finite number >= 0"),
    (["--key", "curve_roll_skyhook_scale", "--values", "1,1.5"],
     "every value of curve_roll_skyhook_scale must be a number from 0 to 1"),
    (["--line-seeds", "0"], "each must be at least 1"),
    (["--values", "0,24000,0"], "each once"),
    (["--values", "a"], "comma-separated numbers"),
    (["--controllers", "skyhook"], "neither modal_skyhook@offset"),
    (["--seeds", "0"], "each must be at least 1"),
])
def test_the_scan_refuses_bad_arguments(argv, match, tmp_path, capsys):
    scan = load_script("curve_roll_scan")
    with pytest.raises(SystemExit):
        scan.main([*argv, "--out", str(tmp_path / "out")])
    assert match in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


NAMES = ["car0_front_bogie_lateral_damper", "car0_front_bogie_vertical_damper_l", "car0_front_bogie_vertical_damper_r"]
PAIR = np.array([-1, 2, 1])


def test_firming_a_group_commands_only_that_group():
    firming = load_script("curve_d2_firming")
    v = np.array([0.1, 0.2, -0.3])
    scale = np.ones(3)
    np.testing.assert_array_equal(firming.command("firm_vertical", "vertical", 0.5, NAMES, PAIR, scale)(v),
                                  [0.0, 0.5, 0.5])
    np.testing.assert_array_equal(firming.command("firm_lateral", "lateral", -1.0, NAMES, PAIR, scale)(v),
                                  [-1.0, 0.0, 0.0])
    np.testing.assert_array_equal(firming.command("firm_all", "all", 1.0, NAMES, PAIR, scale)(v), [1.0, 1.0, 1.0])
    np.testing.assert_array_equal(firming.command("passive", "", 0.0, NAMES, PAIR, scale)(v), [0.0, 0.0, 0.0])


def test_relative_roll_is_minus_c_times_half_the_velocity_difference_over_the_scale():
    firming = load_script("curve_d2_firming")
    v = np.array([0.1, 0.02, -0.01])
    scale = np.array([1.0e4, 6.6e3, 6.6e3])
    a = firming.command("relative_roll", "vertical", 3.6e4, NAMES, PAIR, scale)(v)
    half_difference = 0.5 * (0.02 - (-0.01))
    np.testing.assert_allclose(a, [0.0, -3.6e4 * half_difference / 6.6e3, 3.6e4 * half_difference / 6.6e3],
                               rtol=1e-6)
    assert a[0] == 0.0  # the lateral damper has no partner: nothing added
