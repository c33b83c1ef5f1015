"""experiments/line_learning_curves.py: which saved steps it rides, the checkpoint folders it writes,
and that every curve point is the policy saved at that step (checked against the same policies run
as references from their own folders)."""

from __future__ import annotations

import itertools
import json
import shutil

import pandas as pd
import pytest
from experiment_script import load_script

from monorail_env.agents.train import PRETRAINED_DIR

#: Two shipped policies with the same observation and action: the 0.7.0 line PPO and its fine-tune.
FIRST, SECOND = "ppo_per_car_MonorailLine-v1", "ppo_per_car_relative_MonorailLine-v1"


def test_the_chosen_steps_are_evenly_spaced_and_keep_the_last():
    m = load_script("line_learning_curves")
    steps = [25_000 * k for k in range(1, 13)]
    assert m.chosen_steps(steps, 20) == steps
    assert m.chosen_steps(steps, 1) == [300_000]
    picked = m.chosen_steps(steps, 6)
    assert picked[-1] == 300_000 and picked[0] == 25_000 and len(picked) == 6 and picked == sorted(picked)
    with pytest.raises(ValueError, match="--points = 0"):
        m.chosen_steps(steps, 0)


def _records_only(tmp_path, name="bare"):
    """A run folder with a run's records and the given saved steps' files (none: no policy at all)."""
    run = tmp_path / name
    run.mkdir()
    for record in ("env_kwargs.json", "train_info.json"):
        shutil.copy(PRETRAINED_DIR / FIRST / record, run / record)
    return run


def test_a_group_names_run_folders_and_anything_else_is_refused(tmp_path):
    m = load_script("line_learning_curves")
    run = PRETRAINED_DIR / FIRST
    assert m.parse_group(f"PPO={run}") == ("PPO", [run])
    with pytest.raises(ValueError, match="write NAME=run_folder"):
        m.parse_group(str(run))
    with pytest.raises(ValueError, match="not a run folder of monorail train"):
        m.parse_group(f"PPO={tmp_path}")
    assert m.group_steps([("PPO", [run])], 8) == {run: [600_000]}
    with pytest.raises(ValueError, match="is named more than once"):
        m.group_steps([("A", [run]), ("B", [PRETRAINED_DIR / ".." / "pretrained" / FIRST])], 8)
    with pytest.raises(ValueError, match="has no saved policy"):
        m.group_steps([("PPO", [_records_only(tmp_path)])], 8)
    other = _records_only(tmp_path, "other")  # its one policy saved at 100 train steps, not 600 000
    (other / "checkpoints").mkdir()
    (other / "checkpoints" / "ppo_MonorailLine-v1_400_steps.zip").write_bytes(b"x")
    with pytest.raises(ValueError, match="ridden at different steps"):
        m.group_steps([("PPO", [run, other])], 8)
    with pytest.raises(ValueError, match=r"--loads = 'AW0,AW0': \['AW0'\] given more than once"):
        m._loads("AW0,AW0")


@pytest.mark.slow
def test_each_curve_point_is_the_policy_saved_at_that_step(tmp_path):
    """A run folder whose checkpoint is one policy and whose final model is another: the curve's two
    points must equal, episode for episode, those two policies run from their own folders."""
    m = load_script("line_learning_curves")
    first, second = PRETRAINED_DIR / FIRST, PRETRAINED_DIR / SECOND
    run = tmp_path / "run"
    shutil.copytree(first, run)
    assert json.loads((run / "train_info.json").read_text())["timesteps"] == 600_000
    (run / "checkpoints").mkdir()
    # 100 train steps x 4 cars: SB3's count in a per-car checkpoint's name
    shutil.copy(second / "model.zip", run / "checkpoints" / "ppo_MonorailLine-v1_400_steps.zip")
    shutil.copy(second / "vecnormalize.pkl", run / "checkpoints" / "ppo_MonorailLine-v1_vecnormalize_400_steps.pkl")
    out = tmp_path / "out"
    assert m.main(["--group", f"G={run}", "--reference", f"ppo:{first}", "--reference", f"ppo:{second}",
                   "--seeds", "1", "--loads", "AW0", "--workers", "2", "--cache", str(tmp_path / "cache"),
                   "--out", str(out)]) == 0
    curves = pd.read_csv(out / "curves.csv").set_index("steps")
    refs = pd.read_csv(out / "references.csv").set_index("controller")
    assert list(curves.index) == [100, 600_000]
    cols = ["d_lateral_pct", "d_vertical_pct", "d_d2_max"]
    assert curves.loc[100, cols].tolist() == refs.loc[f"ppo:{second}", cols].tolist()
    assert curves.loc[600_000, cols].tolist() == refs.loc[f"ppo:{first}", cols].tolist()
    assert curves.loc[100, "d_lateral_pct"] != curves.loc[600_000, "d_lateral_pct"]  # two different policies
    # the paired change, recomputed from the episodes written beside it
    ev = pd.read_csv(out / "evaluation.csv")
    mean = ev.groupby("controller")["sperling_lateral"].mean()
    ckpt = ev.controller[ev.steps == 100].iloc[0]  # evaluation.csv names each row's run and step
    assert ev.run[ev.steps == 100].iloc[0] == str(run)
    assert curves.loc[100, "d_lateral_pct"] == pytest.approx(100 * (mean[ckpt] / mean["passive"] - 1))
    assert {"curves.png", "curves.md", "references.csv"} <= {p.name for p in out.iterdir()}
    assert (curves.terminated_episodes == 0).all()
    # retrained: the checkpoint now holds the first policy; the same cache must not serve the old one
    shutil.copy(first / "model.zip", run / "checkpoints" / "ppo_MonorailLine-v1_400_steps.zip")
    shutil.copy(first / "vecnormalize.pkl", run / "checkpoints" / "ppo_MonorailLine-v1_vecnormalize_400_steps.pkl")
    assert m.main(["--group", f"G={run}", "--reference", f"ppo:{first}", "--seeds", "1", "--loads", "AW0",
                   "--workers", "1", "--cache", str(tmp_path / "cache"), "--out", str(out)]) == 0
    again = pd.read_csv(out / "curves.csv").set_index("steps")
    assert again.loc[100, cols].tolist() == refs.loc[f"ppo:{first}", cols].tolist()


def test_each_point_carries_its_own_rows_through_the_sort(tmp_path, monkeypatch):
    """With the episodes faked (no physics): two runs, their points sorted into the CSV, each with its
    own change against passive and its own count of episodes that ended early."""
    m = load_script("line_learning_curves")
    runs = []
    for name in ("b_run", "a_run"):  # listed against their sorted order
        run = _records_only(tmp_path, name)
        (run / "checkpoints").mkdir()
        for sb3_steps in (400, 800):
            (run / "checkpoints" / f"ppo_MonorailLine-v1_{sb3_steps}_steps.zip").write_bytes(name.encode())
        runs.append(run)

    def fake(controllers, scenarios, seeds, workers, cache):
        rows = []
        for k, ctrl in enumerate(controllers):
            for sc, seed, car in itertools.product(scenarios, seeds, range(4)):
                rows.append({"controller": ctrl, "grid_env_id": sc.env_id, "speed_kmh": float("nan"),
                             "track_class": "B", "load_case": sc.load_case, "seed": seed, "car": car,
                             "sperling_lateral": 2.0 + 0.01 * k, "sperling_vertical": 3.0, "d2_max": 0.5,
                             "n_cars": 4,
                             "terminated": "a_run_200_" in ctrl and sc.load_case == "AW3" and seed == seeds[0]})
        return pd.DataFrame(rows)

    monkeypatch.setattr(m, "_episodes", fake)
    out = tmp_path / "out"
    assert m.main(["--group", f"G={runs[0]},{runs[1]}", "--seeds", "2", "--loads", "AW0,AW3",
                   "--cache", str(tmp_path / "cache"), "--out", str(out)]) == 0
    curves = pd.read_csv(out / "curves.csv")
    assert [(r.rsplit("/", 1)[-1], load, s) for r, load, s in zip(curves.run, curves.load_case, curves.steps,
                                                                   strict=True)] == [
        (run, load, s) for run in ("a_run", "b_run") for load in ("AW0", "AW3") for s in (100, 200)]
    assert list(curves.terminated_episodes) == [0, 0, 0, 1, 0, 0, 0, 0]  # a_run, AW3, 200 k
    # controllers were passive, the law, then b_run's 100 / 200, then a_run's: index k -> 2 + 0.01 k
    want = {("b_run", 100): 2.02, ("b_run", 200): 2.03, ("a_run", 100): 2.04, ("a_run", 200): 2.05}
    for r, s, d in zip(curves.run, curves.steps, curves.d_lateral_pct, strict=True):
        assert d == pytest.approx(100 * (want[(r.rsplit("/", 1)[-1], s)] / 2.0 - 1))


def test_an_episode_missing_a_car_is_refused():
    m = load_script("line_learning_curves")
    rows = [{"controller": c, "load_case": "AW0", "seed": 1, "car": k, "n_cars": 4, "sperling_lateral": 2.0,
             "sperling_vertical": 3.0, "d2_max": 0.5, "terminated": False} for c in ("passive", "x") for k in range(4)]
    df = pd.DataFrame(rows[:-1])
    with pytest.raises(RuntimeError, match=r"without one row per car \(4\)"):
        m.check_episodes(df, ["passive", "x"], ["AW0"], [1])
    m.check_episodes(pd.DataFrame(rows), ["passive", "x"], ["AW0"], [1])
    missing = r"no episode on MonorailLine-v1 for \[\('passive', 'AW3'\), \('x', 'AW3'\)\]"
    with pytest.raises(RuntimeError, match=missing):
        m.check_episodes(pd.DataFrame(rows), ["passive", "x"], ["AW0", "AW3"], [1])
