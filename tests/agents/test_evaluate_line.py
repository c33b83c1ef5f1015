"""``monorail evaluate`` on the line task: the reference route, the window start drawn from the seed
(the same window for every controller), the grid preset, which controllers apply, and the tables."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from monorail_env.agents import evaluate as ev
from monorail_env.agents.evaluate import LINE_SPEED_KMH, Scenario, build_grid, run_env_id, run_episode
from monorail_env.agents.train import condition_differences, conditions_of_kwargs

LINE = "MonorailLine-v1"
SEED = ev.EVAL_SEED_BASE


def _line(load: str = "AW0") -> Scenario:
    return Scenario(LINE, LINE_SPEED_KMH, "B", load)


def test_the_operating_range_grid_has_the_reference_line_at_aw0_and_aw3_class_b():
    grid = build_grid("operating-range")
    assert [s for s in grid if s.env_id == LINE] == [_line("AW0"), _line("AW3")]
    assert all(math.isnan(s.speed_kmh) for s in grid if s.env_id == LINE)
    # the speed axis is the line's profile: --speeds leaves a line alone; --classes and --loads apply
    assert build_grid(envs=[LINE], speeds=[50.0], classes=["A"], loads=["AW3"]) == [Scenario(LINE, LINE_SPEED_KMH,
                                                                                              "A", "AW3")]
    assert ev.own_duration_s(LINE, LINE_SPEED_KMH) == 25.0  # the registered window length


def test_which_controllers_apply_on_the_line():
    sc = _line()
    for controller in ("passive", "mr_off", "modal_skyhook", "skyhook@true", "ppo:default", "sac:default"):
        assert run_env_id(controller, sc) == (LINE, "")
    env_id, why = run_env_id("lqr_oracle", sc)
    assert env_id is None and "straight running" in why
    env_id, why = run_env_id("ppo:agents/pretrained/ppo_MonorailTrain-v0", sc)  # a v0 policy: no MonorailLine-v0
    assert env_id is None and "no MonorailLine-v0" in why
    # a policy of another family runs with the line's own observations off (its training observation)
    _, kwargs = ev._env_kwargs("ppo:agents/pretrained/ppo_per_car_MonorailTrain-v1", sc, 2.0)
    assert {k: kwargs[k] for k in ev.LINE_OBSERVATIONS_OFF} == ev.LINE_OBSERVATIONS_OFF
    # the default PPO was trained on the line: it runs it with its own observations (each car's preview)
    _, own = ev._env_kwargs("ppo:default", sc, 2.0)
    assert own["route_preview_at"] == "each_car" and all(own.get(k, True) for k in ev.LINE_OBSERVATIONS_OFF)
    assert (kwargs["route"], kwargs["load_cases"], kwargs["track_classes"]) == ("reference", ["AW0"], ["B"])
    assert not {"speed_kmh", "track", "track_class", "load_case"} & set(kwargs)


def test_a_policy_trained_on_the_line_runs_the_straight_and_curve_ids_with_its_observations(tmp_path):
    """A line policy runs a straight or curve scenario on the scenario's id (the same beams as every
    other controller there), made with the line's observations (``MonorailTrackPreviewEnv``) where it
    was trained with them, and without the line's own settings (route, window, load and class choices)."""
    for name, kwargs in (("all_on", {"route_preview_at": "each_car", "track_classes": ["A", "C"]}),
                         ("all_off", dict(ev.LINE_OBSERVATIONS_OFF))):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "env_kwargs.json").write_text(json.dumps({"env_id": LINE, "env_kwargs": kwargs}))
        straight = Scenario("MonorailTrain-v0", 80.0, "B", "AW0")
        assert run_env_id(f"ppo:{folder}", _line()) == (LINE, "")
        assert run_env_id(f"ppo:{folder}", straight) == ("MonorailTrain-v1", "")
        env_id, made = ev._env_kwargs(f"ppo:{folder}", straight, 2.0)
        assert env_id == "MonorailTrain-v1" and not set(ev.LINE_ONLY_KWARGS) & set(made)
        assert (made["speed_kmh"], made["track_class"], made["load_case"]) == (80.0, "B", "AW0")
        assert ev._line_policy_off_line(f"ppo:{folder}", env_id)
        assert not ev._line_policy_off_line(f"ppo:{folder}", LINE)
        if name == "all_on":
            assert made["route_preview_at"] == "each_car"


def test_a_line_policy_drawn_over_classes_and_loads_is_inside_its_training_on_one_of_them():
    trained = {"track_class": ["A/B"], "load_case": ["AW0/AW1/AW2/AW3"], "speed_kmh": ["line profile"]}
    assert condition_differences(trained, {"track_class": "B", "load_case": "AW3", "speed_kmh": "line profile"}) == {}
    assert condition_differences(trained, {"track_class": "C", "load_case": "AW3", "speed_kmh": 80.0}) == {
        "track_class": "C", "speed_kmh": 80.0}


def test_training_conditions_of_a_line_id():
    assert conditions_of_kwargs(LINE, {}) == {
        "speed_kmh": "line profile", "track_class": "A/B", "load_case": "AW0/AW1/AW2/AW3",
        "track": "chongqing_line3 generated", "n_cars": 4, "ctrl_dt": 0.01}
    assert conditions_of_kwargs(LINE, {"route": "reference", "track_classes": ["B"], "load_cases": ["AW3"]})[
        "track"] == "chongqing_line3 reference"
    # the graded line is another track: a policy trained on level routes is warned on it
    graded = conditions_of_kwargs(LINE, {"route": "reference", "gradients": True})
    assert graded["track"] == "chongqing_line3 reference graded"
    assert condition_differences({"track": ["chongqing_line3 reference"]}, graded) == {
        "track": "chongqing_line3 reference graded"}
    # the line's per-car id: the line's conditions (its kwargs differ only in each car's preview)
    assert conditions_of_kwargs("MonorailLinePerCar-v1", {}) == conditions_of_kwargs(LINE, {})


def test_passive_and_modal_skyhook_ride_the_same_window_for_the_same_seed():
    out = {c: run_episode(c, _line(), SEED, 2.0)["rows"] for c in ("passive", "modal_skyhook")}
    windows = {c: {r["window_start_m"] for r in rows} for c, rows in out.items()}
    assert windows["passive"] == windows["modal_skyhook"] and len(windows["passive"]) == 1
    for c, rows in out.items():
        assert len(rows) == 4
        for r in rows:
            assert (r["env_id"], r["grid_env_id"], r["controller"]) == (LINE, LINE, c)
            assert not r["terminated"]
            assert all(math.isfinite(r[k]) and r[k] > 0 for k in ("sperling_lateral", "sperling_vertical", "d2_max"))
    # the two controllers differ (the law acts), on the same window
    assert out["passive"][0]["sperling_lateral"] != out["modal_skyhook"][0]["sperling_lateral"]
    # another seed draws another window: the start is the seed's, not a fixed one
    other = run_episode("passive", _line(), SEED + 1, 0.5)["rows"][0]["window_start_m"]
    again = run_episode("passive", _line(), SEED + 1, 0.5)["rows"][0]["window_start_m"]
    assert other == again and other != windows["passive"].pop()


def test_the_tables_label_the_line_rows_by_its_id(tmp_path, capsys):
    assert ev.main(["--envs", LINE, "--loads", "AW0", "--controllers", "passive,mr_off,lqr_oracle", "--seeds", "1",
                    "--duration-s", "1.0", "--workers", "1", "--no-progress", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "skipped: lqr_oracle on MonorailLine-v1" in printed
    md = (tmp_path / "evaluation.md").read_text()
    rows = [line for line in md.splitlines() if line.startswith(f"| {LINE} |")]
    assert [row.split(" | ")[4] for row in rows] == ["mr_off", "passive"]
    assert all(row.split(" | ")[1] == "profile" for row in rows)
    assert rows[0].split(" | ")[7].endswith("%") and rows[0].split(" | ")[-1].strip(" |")  # paired with passive's
    assert "### MonorailLine-v1, the line's speed profile, class B, AW0" in md
    df = pd.read_csv(tmp_path / "evaluation.csv")
    assert set(df["env_id"]) == {LINE} and df["speed_kmh"].isna().all()
    assert df["window_start_m"].nunique() == 1 and np.isfinite(df["window_start_m"]).all()



@pytest.mark.slow
def test_a_policy_trained_on_the_line_runs_the_reference_line(tmp_path):
    from monorail_env.agents.train import main as train_main

    assert train_main(["--algo", "ppo", "--env", LINE, "--timesteps", "64", "--n-envs", "2", "--eval-episodes", "1",
                       "--no-progress", "--out", str(tmp_path / "run")]) == 0
    info = json.loads((tmp_path / "run" / "train_info.json").read_text())
    assert info["training_conditions"]["track"] == ["chongqing_line3 generated"]
    rows = run_episode(f"ppo:{tmp_path / 'run'}", _line("AW3"), SEED, 0.5)["rows"]
    assert {r["env_id"] for r in rows} == {LINE} and all(math.isfinite(r["sperling_lateral"]) for r in rows)
    # and the R100 route and a straight, on their own ids with the line's observations
    for scenario in (Scenario("MonorailCurve-v0", 36.0, "A", "AW0"), Scenario("MonorailTrain-v0", 50.0, "C", "AW3")):
        rows = run_episode(f"ppo:{tmp_path / 'run'}", scenario, SEED, 0.5)["rows"]
        assert {r["env_id"] for r in rows} == {scenario.env_id.replace("-v0", "-v1")}
        assert all(math.isfinite(r["sperling_lateral"]) for r in rows)


def test_a_policys_own_gradients_are_not_passed_on(monkeypatch):
    """A policy trained with ``gradients=True`` rides the scenario's beam: level on the line (as
    passive does, so the pair stays paired) and no ``gradients`` kwarg off it (the straight id has none)."""
    record = {"env_id": "MonorailLine-v1", "env_kwargs": {"gradients": True, "route_preview_at": "each_car"}}
    monkeypatch.setattr(ev, "_policy_record", lambda controller: (None, record, {}))
    _, line_kwargs = ev._env_kwargs("ppo:graded_run", _line(), 2.0)
    assert line_kwargs["gradients"] is False
    _, passive_kwargs = ev._env_kwargs("passive", _line(), 2.0)
    assert passive_kwargs["gradients"] is False
    _, straight = ev._env_kwargs("ppo:graded_run", Scenario("MonorailTrain-v1", 80.0, "B", "AW0"), 2.0)
    assert "gradients" not in straight
