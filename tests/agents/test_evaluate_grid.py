"""``monorail evaluate`` over every registered id: the grid presets and axes, which id each controller
runs a scenario on, the default policies, the training-conditions warning, torch's thread count
per episode, and the Dask engine with the resumable cache."""

from __future__ import annotations

import math
import warnings

import pandas as pd
import pytest
import yaml

from monorail_env.agents import evaluate as ev
from monorail_env.agents.evaluate import Scenario, build_grid, run_env_id, run_episode
from monorail_env.agents.train import (
    DEFAULTS_FILE,
    PRETRAINED_DIR,
    OutOfTrainingConditionsWarning,
    SB3Policy,
    policy_folder,
    training_conditions,
)
from monorail_env.resume import JobCache

STRAIGHT = [(v, c, load) for v in (20.0, 50.0, 80.0) for c in "ABC" for load in ("AW0", "AW3")]


def test_the_operating_range_grid_is_the_straight_range_and_the_curve_at_its_own_speed():
    grid = build_grid("operating-range")
    straight = [(s.speed_kmh, s.track_class, s.load_case) for s in grid if s.env_id == "MonorailTrain-v0"]
    assert straight == STRAIGHT
    # MonorailCurve-v0 registers speed_kmh 36 and no class (the env's default, A)
    assert [s for s in grid if s.env_id == "MonorailCurve-v0"] == [
        Scenario("MonorailCurve-v0", 36.0, "A", "AW0"), Scenario("MonorailCurve-v0", 36.0, "A", "AW3")]
    # and the reference line at AW0 and AW3 (tests/agents/test_evaluate_line.py)
    assert {s.env_id for s in grid} == {"MonorailTrain-v0", "MonorailCurve-v0", "MonorailLine-v1"}
    assert build_grid("quick") == [Scenario("MonorailTrain-v0", 80.0, "B", "AW0")]
    assert {s.env_id for s in build_grid("full")} == {"MonorailTrain-v0", "MonorailSingleCar-v0"}


def test_envs_add_an_id_with_its_own_axes_and_the_axis_flags_replace_them():
    assert build_grid(envs=["MonorailCurve-v1"]) == [
        Scenario("MonorailCurve-v1", 36.0, "A", "AW0"), Scenario("MonorailCurve-v1", 36.0, "A", "AW3")]
    assert build_grid(envs=["MonorailCurve-v1"], speeds=[25.0], classes=["B"], loads=["AW3"]) == [
        Scenario("MonorailCurve-v1", 25.0, "B", "AW3")]
    # a v1 id of a family the grid has takes that block's axes (quick: 80 km/h, B, AW0)
    assert build_grid("quick", envs=["MonorailTrain-v1"]) == [Scenario("MonorailTrain-v1", 80.0, "B", "AW0")]
    fast = build_grid(envs=["MonorailTrain-fast-v1"], classes=["A"])
    assert [(s.speed_kmh, s.load_case) for s in fast] == [(v, x) for v in (20.0, 50.0, 80.0) for x in ("AW0", "AW3")]
    with pytest.raises(ValueError, match=r"env id 'Nope-v0': not a registered single-env id"):
        build_grid(envs=["Nope-v0"])
    with pytest.raises(ValueError, match=r"speeds: 90.0 km/h: each must be a number in 0..80"):
        build_grid(speeds=[90.0])
    with pytest.raises(ValueError, match=r"classes: 'F'"):
        build_grid(classes=["F"])
    with pytest.raises(ValueError, match=r"grid = 'line'"):
        build_grid("line")


def test_a_route_rides_its_whole_route_by_default():
    assert ev.own_duration_s("MonorailTrain-v0", 80.0) == 20.0
    assert ev.own_duration_s("MonorailTrain-fast-v1", 80.0) == 10.0
    assert ev.own_duration_s("MonorailCurve-v1", 36.0) == 35.0
    assert ev.own_duration_s("MonorailCurve-v1", 18.0) == 70.0  # the same 350 m at half the speed


def test_each_controller_runs_the_id_that_fits_it():
    curve = Scenario("MonorailCurve-v0", 36.0, "A", "AW0")
    single = Scenario("MonorailSingleCar-v0", 50.0, "B", "AW0")
    assert run_env_id("passive", curve) == ("MonorailCurve-v0", "")
    assert run_env_id("modal_skyhook@true", Scenario("MonorailTrain-v1", 80.0, "B", "AW0"))[0] == "MonorailTrain-v1"
    env_id, why = run_env_id("lqr_oracle", curve)
    assert env_id is None and "straight" in why
    # the shipped PPO is v1 and per car: the scenario's family in v1, any train length
    assert run_env_id("ppo:default", curve) == ("MonorailCurve-v1", "")
    assert run_env_id("ppo:default", single) == ("MonorailSingleCar-v1", "")
    # a four-car v0 policy does not fit the single car
    v0 = "ppo:agents/pretrained/ppo_MonorailTrain-v0"
    assert run_env_id(v0, Scenario("MonorailTrain-fast-v1", 80.0, "B", "AW0")) == ("MonorailTrain-fast-v0", "")
    env_id, why = run_env_id(v0, single)
    assert env_id is None and "trained on 4 car(s)" in why
    with pytest.raises(ValueError, match="holds a ppo policy; write ppo:"):
        run_env_id("sac:agents/pretrained/ppo_MonorailTrain-v0", curve)
    with pytest.raises(ValueError, match="ppo:default or sac:default"):
        run_env_id("lqr", curve)


def test_default_policies_are_the_folders_the_declaration_names():
    declared = yaml.safe_load(DEFAULTS_FILE.read_text())
    for algo in ("ppo", "sac"):
        folder = policy_folder(algo, "default")
        assert folder == PRETRAINED_DIR / declared[algo]
        assert (folder / "model.zip").is_file() and (folder / "env_kwargs.json").is_file()
        assert ev._policy_record(f"{algo}:default")[2]["algo"] == algo


def test_training_conditions_from_the_run_record():
    record = {"env_id": "MonorailTrain-v1", "env_kwargs": {"speed_kmh": 50}}
    assert training_conditions(record) == {
        "env_id": "MonorailTrain-v1", "speed_kmh": [50.0], "track_class": ["B"], "load_case": ["AW0"],
        "track": ["straight_3km"], "n_cars": [4], "ctrl_dt": [0.01]}
    recorded = {"training_conditions": {"env_id": "X", "speed_kmh": [20.0, 80.0]}}
    assert training_conditions(record, recorded) == recorded["training_conditions"]


class _Env:
    """Just what ``check_conditions`` reads: ``unwrapped.config``."""

    def __init__(self, **config):
        self.unwrapped = self
        self.config = {"speed_kmh": 80.0, "track_class": "B", "load_case": "AW0", "track": "straight_3km",
                       "n_cars": 4, "ctrl_dt": 0.01, **config}


def test_a_policy_warns_once_naming_what_differs_from_its_training():
    policy = SB3Policy(PRETRAINED_DIR / "ppo_per_car_MonorailTrain-v1")  # trained at one operating point
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert policy.check_conditions(_Env()) == {}  # its own conditions: silent
    with pytest.warns(OutOfTrainingConditionsWarning) as caught:
        differing = policy.check_conditions(_Env(speed_kmh=36.0, load_case="AW3"))
    assert differing == {"speed_kmh": 36.0, "load_case": "AW3"}
    assert len(caught) == 1
    assert str(caught[0].message) == ("policy trained on MonorailTrain-v1 runs outside its training conditions: "
                                      "speed_kmh 36 (trained on 80); load_case AW3 (trained on AW0)")
    assert issubclass(OutOfTrainingConditionsWarning, UserWarning)


def test_the_python_entry_point_runs_a_curve_and_a_v1_id_with_passive_and_a_law():
    for sc in (Scenario("MonorailCurve-v1", 36.0, "A", "AW0"), Scenario("MonorailTrain-v1", 50.0, "C", "AW3")):
        for controller in ("passive", "modal_skyhook"):
            rows = run_episode(controller, sc, 2_000_000, 2.0)["rows"]
            assert len(rows) == 4
            for r in rows:
                assert (r["env_id"], r["grid_env_id"], r["controller"]) == (sc.env_id, sc.env_id, controller)
                assert not r["terminated"]
                assert all(math.isfinite(r[k]) and r[k] > 0 for k in ("sperling_lateral", "sperling_vertical",
                                                                        "d2_max"))


def test_ppo_default_on_a_v0_curve_runs_the_v1_curve_warns_and_uses_one_torch_thread(monkeypatch):
    import torch

    threads = []
    predict = SB3Policy.predict

    def counting(self, obs, *args, **kwargs):
        threads.append(torch.get_num_threads())
        return predict(self, obs, *args, **kwargs)

    monkeypatch.setattr(SB3Policy, "predict", counting)
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        with pytest.warns(OutOfTrainingConditionsWarning, match=r"speed_kmh 36 .*track curve_r100"):
            rows = run_episode("ppo:default", Scenario("MonorailCurve-v0", 36.0, "A", "AW0"), 2_000_000, 2.0)["rows"]
        assert torch.get_num_threads() == 2  # restored after the episode
    finally:
        torch.set_num_threads(before)
    assert threads and set(threads) == {1}
    assert {(r["env_id"], r["grid_env_id"]) for r in rows} == {("MonorailCurve-v1", "MonorailCurve-v0")}
    assert all(math.isfinite(r["sperling_lateral"]) and math.isfinite(r["d2_max"]) for r in rows)


def test_a_worker_job_runs_a_policy_on_one_torch_thread_and_leaves_the_grid_warning_to_evaluate(monkeypatch):
    import torch

    seen = []

    def fake(controller, scenario, seed, duration_s, record_psd, gains, env_kwargs=None):
        seen.append(torch.get_num_threads())
        warnings.warn("outside", OutOfTrainingConditionsWarning, stacklevel=2)
        return {"rows": []}

    monkeypatch.setattr(ev, "_run_episode", fake)
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            ev._job(("ppo:default", Scenario("MonorailTrain-v0", 80.0, "B", "AW0"), 0, 1.0, False))
            ev._job(("passive", Scenario("MonorailTrain-v0", 80.0, "B", "AW0"), 0, 1.0, False))
    finally:
        torch.set_num_threads(before)
    assert seen == [1, 2]  # the policy's episode on one thread; a fixed controller's leaves torch alone


def test_the_grid_labels_each_row_with_the_id_it_ran_and_skips_what_does_not_apply(tmp_path, capsys):
    scenarios = build_grid(envs=["MonorailCurve-v0"], loads=["AW0"])
    with pytest.warns(OutOfTrainingConditionsWarning) as caught:
        df, traces = ev.evaluate(["passive", "ppo:default", "lqr_oracle"], scenarios, [2_000_000], 2.0, 1,
                                 progress=False)
    assert len([w for w in caught if issubclass(w.category, OutOfTrainingConditionsWarning)]) == 1
    assert "skipped: lqr_oracle on MonorailCurve-v0" in capsys.readouterr().out
    labels = df.groupby("controller")[["env_id", "grid_env_id"]].first().to_dict("index")
    assert labels == {"passive": {"env_id": "MonorailCurve-v0", "grid_env_id": "MonorailCurve-v0"},
                      "ppo:default": {"env_id": "MonorailCurve-v1", "grid_env_id": "MonorailCurve-v0"}}
    assert set(traces) == {"passive", "ppo:default"}
    md = ev.overview_markdown(df)
    ppo_row = next(line for line in md.splitlines() if "| ppo:default |" in line)
    assert ppo_row.startswith("| MonorailCurve-v1 | 36 | A | AW0 |") and " % |" in ppo_row  # compared with passive
    assert "ppo:default (MonorailCurve-v1)" in ev.summary_markdown(df)


def test_the_cli_refuses_bad_axes_and_controllers(tmp_path, capsys):
    for argv, message in ((["--speeds", "90"], "--speeds: speeds: 90.0 km/h"),
                          (["--speeds", "fast"], "--speeds = 'fast': expected numbers"),
                          (["--classes", "F"], "--classes: classes: 'F'"),
                          (["--loads", "AW9"], "--loads: loads: 'AW9'"),
                          (["--envs", "Nope-v0"], "--envs: env id 'Nope-v0'"),
                          (["--quick", "--grid", "full"], "--quick is --grid quick"),
                          (["--controllers", "passive,ppo:" + str(tmp_path)], "is not a run folder"),
                          (["--address", "tcp://x:1"], "--address needs --engine dask")):
        with pytest.raises(SystemExit) as exc:
            ev.main([*argv, "--out", str(tmp_path / "ev"), "--no-progress"])
        assert exc.value.code == 2
        assert message in capsys.readouterr().err, argv


@pytest.mark.slow
def test_dask_engine_runs_the_grid_and_a_rerun_resumes_from_the_cache(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    sc = [Scenario("MonorailSingleCar-v0", 60.0, "A", "AW0")]
    cache = JobCache(tmp_path / "cache")
    df, _ = ev.evaluate(["passive"], sc, [2_000_001], 1.0, 1, progress=False, cache=cache, engine="dask")
    assert len(df) == 1 and len(cache) == 2  # the episode and its PSD twin
    here = pd.DataFrame([{**r, "grid_env_id": sc[0].env_id}
                         for r in run_episode("passive", sc[0], 2_000_001, 1.0)["rows"]])
    pd.testing.assert_frame_equal(df, here)  # the same numbers as in this process

    def no_run(job):
        raise AssertionError(f"{job} ran again: it was in the cache")

    monkeypatch.setattr(ev, "_job", no_run)
    again, _ = ev.evaluate(["passive"], sc, [2_000_001], 1.0, 1, progress=False, cache=cache)
    pd.testing.assert_frame_equal(again, df)


def test_without_psd_no_trace_episode_runs(monkeypatch):
    """``psd=False``: exactly the grid's episodes (one per controller, scenario and seed), no traces."""
    calls = []

    def fake(controller, scenario, seed, duration_s, record_psd, gains, env_kwargs=None):
        calls.append((controller, seed, record_psd))
        return {"rows": [], "trace": None, "dt": 0.0}

    monkeypatch.setattr(ev, "_run_episode", fake)
    scenarios = [Scenario("MonorailTrain-v0", 80.0, "B", "AW0")]
    df, traces = ev.evaluate(["passive", "modal_skyhook"], scenarios, [1, 2], 1.0, 1, progress=False, psd=False)
    assert traces == {} and sorted(calls) == [("modal_skyhook", 1, False), ("modal_skyhook", 2, False),
                                              ("passive", 1, False), ("passive", 2, False)]
    calls.clear()
    _, traces = ev.evaluate(["passive"], scenarios, [1, 2], 1.0, 1, progress=False)
    assert set(traces) == {"passive"} and ("passive", 1, True) in calls and len(calls) == 3
