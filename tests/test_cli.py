"""The command line: demo writes its files and prints one row per car; bench's JSON has its fields."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from monorail_env.cli import main


def test_demo_writes_run_summary_and_car_table(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--cars", "2", "--duration-s", "6", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "0 (head)" in printed and "1 (tail)" in printed
    summary = pd.read_csv(out / "summary.csv")
    assert {"car", "position", "direction", "index", "value", "grade"} <= set(summary.columns)
    sperling = summary[(summary["index"] == "sperling")]
    assert len(sperling) == 2 * 3 * 2  # cars x floor points x directions
    assert sperling["value"].between(0.5, 5.0).all()
    run = pd.read_parquet(out / "run.parquet")
    assert run["time_s"].iloc[-1] == pytest.approx(6.0, abs=0.01)


def test_demo_rejects_a_bad_value_with_its_name(capsys):
    with pytest.raises(SystemExit):
        main(["demo", "--track-class", "Z", "--out", "/nonexistent/never"])
    assert "track_class = 'Z'" in capsys.readouterr().err


def test_bench_json_has_the_documented_fields(capsys):
    assert main(["bench", "--json", "--steps", "200", "--repeats", "2", "--cars", "1"]) == 0
    result = json.loads(capsys.readouterr().out)
    hinge, kernel = result["models"]
    for model in (hinge, kernel):
        for key in ("name", "tyre_spin", "n_cars", "dof", "bodies", "sim_dt", "us_per_step", "real_time_factor",
                    "floor_us_per_step"):
            assert key in model
        assert model["dof"] == 38 and model["n_cars"] == 1 and model["sim_dt"] == 0.001
        assert model["real_time_factor"] == pytest.approx(model["sim_dt"] / (model["us_per_step"] * 1e-6))
    assert (hinge["tyre_spin"], hinge["bodies"], kernel["tyre_spin"], kernel["bodies"]) == ("mujoco", 23, "kernel", 3)
    for model in (hinge, kernel):
        assert len(model["samples_us"]) == len(model["floor_samples_us"]) == 2
        assert model["us_per_step"] == pytest.approx(float(np.median(model["samples_us"])))
        # ratios are the median of the per-repeat ratios (the repeats take turns)
        assert model["ratio_to_floor"] == pytest.approx(
            float(np.median(np.divide(model["samples_us"], model["floor_samples_us"]))))
    ratios = result["kernel_vs_mujoco"]["single_car"]
    assert ratios["step_ratio"] == pytest.approx(float(np.median(np.divide(kernel["samples_us"], hinge["samples_us"]))))


@pytest.mark.parametrize("name", ["bench-targets", "bench-floors"])
def test_bench_targets_runs_under_its_name_and_the_former_bench_floors(name, monkeypatch, capsys):
    """``bench-floors`` (renamed: "floor" read as the car's floor) still runs the same command, after a
    one-line notice on stderr; the new name prints none. ``--help`` lists only the new name."""
    from monorail_env import bench_floors

    calls = []
    monkeypatch.setattr(bench_floors, "main", lambda argv: calls.append(list(argv)) or 0)
    assert main([name, "--runs", "2"]) == 0
    assert calls == [["--runs", "2"]]
    err = capsys.readouterr().err
    if name == "bench-floors":
        assert err.count("\n") == 1 and "'bench-floors' is deprecated" in err and "monorail bench-targets" in err
    else:
        assert err == ""
    main(["--help"])
    listed = capsys.readouterr().out
    assert "bench-targets" in listed and "bench-floors" not in listed


def test_unknown_command_fails():
    assert main(["frobnicate"]) == 2


def test_version_prints_the_installed_distribution_version(capsys):
    from importlib.metadata import version

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"monorail-env {version('monorail-env')}"
