"""Early stopping by the validation curve: the best saved step is copied, with its own statistics."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from monorail_env.agents.train import select_checkpoint


def _run(tmp_path, per_car: bool):
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    prefix = "ppo_MonorailTrain-v1"
    cars = 4 if per_car else 1
    rows = []
    for steps, lateral in ((0, 2.6), (50_000, 2.45), (100_000, 2.40), (150_000, 2.43)):
        rows += [{"timesteps": steps, "episode": e, "sperling_lateral": lateral + 0.01 * e} for e in range(3)]
        if 0 < steps < 150_000:
            (run / "checkpoints" / f"{prefix}_{steps * cars}_steps.zip").write_text(f"model {steps}")
            (run / "checkpoints" / f"{prefix}_vecnormalize_{steps * cars}_steps.pkl").write_text(f"norm {steps}")
    pd.DataFrame(rows).to_csv(run / "learning_curve.csv", index=False)
    (run / "model.zip").write_text("model final")
    (run / "vecnormalize.pkl").write_text("norm final")
    (run / "train_info.json").write_text(json.dumps({"algo": "ppo", "env_id": "MonorailTrain-v1"}))
    (run / "env_kwargs.json").write_text(json.dumps({"env_id": "MonorailTrain-v1", "env_kwargs": {},
                                                     "per_car": per_car}))
    return run


@pytest.mark.parametrize("per_car", [True, False])
def test_the_best_validation_step_is_copied_with_its_statistics(tmp_path, per_car):
    run = _run(tmp_path, per_car)
    chosen = select_checkpoint(run, tmp_path / "out")
    assert chosen["steps"] == 100_000 and chosen["final_steps"] == 150_000
    assert (tmp_path / "out" / "model.zip").read_text() == "model 100000"
    assert (tmp_path / "out" / "vecnormalize.pkl").read_text() == "norm 100000"
    assert set(chosen["candidates"]) == {50_000, 100_000, 150_000}
    assert json.loads((tmp_path / "out" / "selected_checkpoint.json").read_text())["steps"] == 100_000


def test_the_final_model_wins_when_it_is_best_and_a_bad_metric_is_refused(tmp_path):
    run = _run(tmp_path, True)
    curve = pd.read_csv(run / "learning_curve.csv")
    curve.loc[curve.timesteps == 150_000, "sperling_lateral"] = 2.30
    curve.to_csv(run / "learning_curve.csv", index=False)
    assert select_checkpoint(run, tmp_path / "out")["steps"] == 150_000
    assert (tmp_path / "out" / "model.zip").read_text() == "model final"
    with pytest.raises(ValueError, match="metric"):
        select_checkpoint(run, tmp_path / "x", metric="comfort")


def test_a_d2_ceiling_leaves_out_the_steps_above_it(tmp_path):
    run = _run(tmp_path, True)
    curve = pd.read_csv(run / "learning_curve.csv")
    # the best lateral step (100 k) raised D2 on one validation episode; 50 k did not
    curve["d2_max"] = 0.40
    curve.loc[(curve.timesteps == 100_000) & (curve.episode == 2), "d2_max"] = 0.47
    curve.loc[curve.timesteps == 150_000, "d2_max"] = 0.46
    curve.to_csv(run / "learning_curve.csv", index=False)
    assert select_checkpoint(run, tmp_path / "free")["steps"] == 100_000
    chosen = select_checkpoint(run, tmp_path / "out", max_d2=0.45)
    assert chosen["steps"] == 50_000 and chosen["d2_max"] == pytest.approx(0.40)
    assert set(chosen["candidates"]) == {50_000}
    assert (tmp_path / "out" / "model.zip").read_text() == "model 50000"
    with pytest.raises(ValueError, match="max_d2 = 0.3: no saved step"):
        select_checkpoint(run, tmp_path / "none", max_d2=0.3)
    with pytest.raises(ValueError, match="max_d2"):
        select_checkpoint(run, tmp_path / "bad", max_d2=float("nan"))


@pytest.mark.parametrize("per_car", [True, False])
def test_a_runs_saved_policies_are_listed_by_train_steps(tmp_path, per_car):
    """Checkpoints count SB3 steps (cars x train steps for one agent per car); the final model sits at
    train_info's timesteps, a checkpoint at the same step taking its place."""
    from monorail_env.agents.train import run_checkpoints

    run = _run(tmp_path, per_car)
    info = json.loads((run / "train_info.json").read_text())
    (run / "train_info.json").write_text(json.dumps({**info, "timesteps": 150_000}))
    saved = run_checkpoints(run)
    assert list(saved) == [50_000, 100_000, 150_000]
    assert saved[50_000][0].read_text() == "model 50000" and saved[50_000][1].read_text() == "norm 50000"
    assert saved[150_000] == (run / "model.zip", run / "vecnormalize.pkl")
    assert list(run_checkpoints(run, final_steps=175_000)) == [50_000, 100_000, 175_000]
    (run / "model.zip").unlink()
    assert list(run_checkpoints(run)) == [50_000, 100_000]


def test_at_the_final_step_the_checkpoint_is_listed_and_a_run_with_no_saved_policy_is_refused(tmp_path):
    """The checkpoint saved at the last step is what the last validation rode (model.zip may hold one
    more update), so it is the one listed, and copied; with no saved policy at any evaluated step
    select_checkpoint says so by name."""
    from monorail_env.agents.train import run_checkpoints

    run = _run(tmp_path, per_car=True)
    (run / "checkpoints" / "ppo_MonorailTrain-v1_600000_steps.zip").write_text("model 150000")
    (run / "checkpoints" / "ppo_MonorailTrain-v1_vecnormalize_600000_steps.pkl").write_text("norm 150000")
    assert run_checkpoints(run, final_steps=150_000)[150_000][0].read_text() == "model 150000"
    for path in [run / "model.zip", *(run / "checkpoints").iterdir()]:
        path.unlink()
    with pytest.raises(ValueError, match=r"no saved policy \(model.zip or a checkpoint\) at a step"):
        select_checkpoint(run, tmp_path / "none")


def test_a_checkpoint_run_folder_is_named_by_its_files_so_a_retrained_run_is_copied_afresh(tmp_path):
    from monorail_env.agents.train import checkpoint_run_folder

    run = _run(tmp_path, per_car=True)
    model, norm = run / "m.zip", run / "n.pkl"
    model.write_bytes(b"first")
    into = tmp_path / "folders"
    first = checkpoint_run_folder(run, "run_100", model, norm, into)
    assert checkpoint_run_folder(run, "run_100", model, norm, into) == first  # kept: a rerun reuses it
    assert (first / "model.zip").read_bytes() == b"first" and not (first / "vecnormalize.pkl").exists()
    assert (first / "train_info.json").read_text() == (run / "train_info.json").read_text()
    model.write_bytes(b"retrained")
    second = checkpoint_run_folder(run, "run_100", model, norm, into)
    assert second != first and (second / "model.zip").read_bytes() == b"retrained"
    assert not list(into.glob(".ckpt.*"))  # no staging folder left behind
