"""The evaluation harness: rows per controller/scenario/seed/car with the documented columns,
the Markdown table, the plots; the same seed gives passive the same numbers every time."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from monorail_env.agents.evaluate import Scenario, main, run_episode

COLUMNS = {"controller", "car", "speed_kmh", "track_class", "load_case", "seed", "sperling_vertical",
           "sperling_lateral", "d2_max", "iso2631_vertical_rms_mps2", "iso2631_lateral_rms_mps2",
           "mean_damper_power_W"}


def test_evaluate_writes_csv_markdown_and_plots(tmp_path, capsys):
    out = tmp_path / "ev"
    assert main(["--quick", "--controllers", "passive,skyhook", "--seeds", "1", "--duration-s", "3",
                 "--workers", "1", "--out", str(out), "--no-progress"]) == 0
    df = pd.read_csv(out / "evaluation.csv")
    assert COLUMNS <= set(df.columns)
    assert set(df["controller"]) == {"passive", "skyhook"}
    assert len(df) == 2 * 4  # two controllers, four cars
    assert df["sperling_lateral"].between(0.5, 5).all() and (df["mean_damper_power_W"] >= 0).all()
    md = (out / "evaluation.md").read_text()
    assert "| skyhook |" in md and "ΔW_lat vs passive" in md and "## Overview" in md
    assert (out / "sperling_vs_speed.png").stat().st_size > 0
    assert (out / "psd_passive_vs_active.png").stat().st_size > 0


def test_same_seed_same_result():
    sc = Scenario("MonorailSingleCar-v0", 60.0, "A", "AW0")
    a = run_episode("passive", sc, 7, 2.0)["rows"]
    b = run_episode("passive", sc, 7, 2.0)["rows"]
    assert a == b
    c = run_episode("passive", sc, 8, 2.0)["rows"]
    assert a[0]["sperling_lateral"] != c[0]["sperling_lateral"]


def test_every_law_runs_on_both_velocity_sources():
    import math

    from monorail_env.agents.laws import LAWS

    sc = Scenario("MonorailSingleCar-v0", 60.0, "B", "AW0")
    for law in LAWS:
        for controller in (law, f"{law}@true"):
            row = run_episode(controller, sc, 11, 1.0)["rows"][0]
            assert not row["terminated"], controller
            assert all(math.isfinite(row[k]) for k in ("sperling_vertical", "sperling_lateral", "d2_max")), controller


def test_the_oracle_is_an_evaluation_row_and_an_unknown_name_is_refused():
    import math

    sc = Scenario("MonorailSingleCar-v0", 60.0, "B", "AW0")
    row = run_episode("lqr_oracle", sc, 11, 1.0)["rows"][0]
    assert not row["terminated"] and math.isfinite(row["sperling_lateral"])
    with pytest.raises(ValueError, match="lqr_oracle"):
        run_episode("lqr", sc, 11, 1.0)


def test_overview_averages_cars_and_seeds_against_passive():
    from monorail_env.agents.evaluate import overview_markdown

    rows = []
    for ctrl, lat in (("passive", 2.0), ("law", 1.8)):
        for seed in (0, 1):
            for car in (0, 1):
                rows.append({"env_id": "E", "speed_kmh": 80.0, "track_class": "B", "load_case": "AW0",
                             "controller": ctrl, "seed": seed, "car": car, "sperling_lateral": lat + 0.1 * car,
                             "sperling_vertical": 3.0, "d2_max": 0.1 * (seed + car)})
    md = overview_markdown(pd.DataFrame(rows))
    law_row = next(line for line in md.splitlines() if "| law |" in line)
    assert "| 1.850 ± 0.000 | -9.8 % | 3.000 | +0.0 % | 0.200 |" in law_row  # 1.85 / 2.05 - 1
    # the episode maxima: seed 0 has 0.1 (car 1), seed 1 has 0.2; their mean, and the paired difference
    assert law_row.endswith("| 0.200 | 0.150 | +0.000 ± 0.000 |")
    for r in rows:  # the law lowers seed 0's maximum by 0.04 and seed 1's by 0.02
        if r["controller"] == "law":
            r["d2_max"] -= 0.04 if r["seed"] == 0 else 0.02
    law_row = next(line for line in overview_markdown(pd.DataFrame(rows)).splitlines() if "| law |" in line)
    half = 1.959964 * np.std([-0.04, -0.02], ddof=1) / np.sqrt(2)
    assert law_row.endswith(f"| 0.180 | 0.120 | -0.030 ± {half:.3f} |")


def test_every_trainable_algorithm_names_a_policy_controller():
    """Each ``monorail train --algo`` (crossq included) is a ``<algo>:<folder>`` controller of
    ``monorail evaluate``; a name without a folder or of no algorithm is not."""
    from monorail_env.agents.evaluate import _policy_kind
    from monorail_env.agents.train import ALGOS

    assert "crossq" in ALGOS
    for algo in ALGOS:
        assert _policy_kind(f"{algo}:runs/x") == algo
    assert _policy_kind("crossq") is None and _policy_kind("ddpg:runs/x") is None
