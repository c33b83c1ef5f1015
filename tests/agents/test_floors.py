"""agents.floors: issue 27's verdict from paired episodes, against changes worked out by hand."""

from __future__ import annotations

import pandas as pd
import pytest

from monorail_env.agents.floors import paired_change


def test_the_verdict_and_the_changes_follow_from_the_paired_episodes():
    # scenario s1: +0.4 % lateral, -1 % vertical, mean dD2 +0.005 -> not worse;
    # s2: +0.6 % lateral -> worse; s3: indices equal, mean dD2 +0.015 -> worse
    rows = []
    for scenario, lat, vert, d2 in (("s1", 1.004, 0.99, 0.505), ("s2", 1.006, 1.0, 0.5), ("s3", 1.0, 1.0, 0.515)):
        for seed, shift in ((0, -0.1), (1, 0.1)):  # two beams, passive's level moving with them
            rows.append({"scenario": scenario, "controller": "law", "seed": seed, "lateral": lat * (2 + shift),
                         "vertical": vert * (3 + shift), "d2": d2 + shift, "lateral_passive": 2 + shift,
                         "vertical_passive": 3 + shift, "d2_passive": 0.5 + shift})
    out = paired_change(pd.DataFrame(rows), ["scenario"]).set_index("scenario")
    assert out["seeds"].tolist() == [2, 2, 2]
    assert out.loc["s1", "d_lateral_pct"] == pytest.approx(0.4)
    assert out.loc["s1", "d_vertical_pct"] == pytest.approx(-1.0)
    assert out.loc["s1", "d_d2_max"] == pytest.approx(0.005)
    assert out["worse_than_passive"].tolist() == [False, True, True]


def test_evaluation_floors_pairs_episodes_and_keeps_a_lines_rows():
    """``evaluation_floors`` from per-car evaluate rows: the car mean per episode, the D2 maximum over
    the cars, paired with passive on the same seed; a line's scenario (NaN speed) is kept."""
    from monorail_env.agents.floors import evaluation_floors

    rows = []
    for env_id, speed in (("MonorailTrain-v0", 80.0), ("MonorailLine-v1", float("nan"))):
        for controller, scale, d2 in (("passive", 1.0, (0.40, 0.50)), ("law", 0.9, (0.45, 0.48))):
            for car in (0, 1):
                rows.append({"grid_env_id": env_id, "speed_kmh": speed, "track_class": "B", "load_case": "AW0",
                             "controller": controller, "seed": 7, "car": car,
                             "sperling_lateral": scale * (2.0 + car), "sperling_vertical": 3.0 + car,
                             "d2_max": d2[car]})
    out = evaluation_floors(pd.DataFrame(rows)).set_index("grid_env_id")
    assert sorted(out.index) == ["MonorailLine-v1", "MonorailTrain-v0"]
    assert out.loc["MonorailLine-v1", "speed_kmh"] == -1.0
    for env_id in out.index:
        assert out.loc[env_id, "d_lateral_pct"] == pytest.approx(-10.0)  # car mean 2.25 against 2.5
        assert out.loc[env_id, "d_vertical_pct"] == pytest.approx(0.0)
        assert out.loc[env_id, "d_d2_max"] == pytest.approx(0.48 - 0.50)  # the maxima over the cars
