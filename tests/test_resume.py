"""Long jobs survive a kill: rerun, they take what was finished and give the uninterrupted result."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from monorail_env.agents import evaluate as ev
from monorail_env.agents import tune
from monorail_env.reproduction.cli import run_plan
from monorail_env.reproduction.plan import ReproductionPlan
from monorail_env.resume import JobCache

REPO = Path(__file__).resolve().parents[1]


def test_job_cache_keeps_whole_entries_and_refuses_other_keys(tmp_path):
    cache = JobCache(tmp_path / "c")
    assert cache.get(("a", 1)) is None
    cache.put(("a", 1), {"x": [1, 2]})
    assert cache.get(("a", 1)) == {"x": [1, 2]} and len(cache) == 1
    assert cache.get(("a", 2)) is None
    (tmp_path / "c" / JobCache._name(("b", 1))).write_bytes(b"truncated")  # a torn file is not served
    assert cache.get(("b", 1)) is None
    cache.clear()
    assert len(cache) == 0


def _run_until_cached(cmd: list[str], cache_dir: Path, n: int, timeout_s: float = 240.0) -> None:
    """Start ``cmd``, SIGKILL it once ``cache_dir`` holds n finished jobs."""
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    t0 = time.monotonic()
    try:
        while time.monotonic() - t0 < timeout_s:
            if len(list(cache_dir.glob("*.pkl"))) >= n:
                break
            if proc.poll() is not None:
                pytest.fail(f"{cmd} ended before it could be killed (exit {proc.returncode})")
            time.sleep(0.2)
        else:
            pytest.fail(f"{cmd}: no {n} finished jobs within {timeout_s} s")
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


@pytest.mark.slow
def test_evaluate_killed_and_rerun_equals_an_uninterrupted_run(tmp_path):
    args = ["--quick", "--seeds", "2", "--duration-s", "1", "--controllers", "passive,skyhook", "--workers", "1",
            "--no-progress"]
    cmd = [sys.executable, "-m", "monorail_env.cli", "evaluate", *args]
    killed = tmp_path / "killed"
    _run_until_cached([*cmd, "--out", str(killed)], killed / ".evaluate_cache", 2)
    assert not (killed / "evaluation.csv").exists()  # nothing half-written
    subprocess.run([*cmd, "--out", str(killed)], cwd=REPO, check=True, capture_output=True)
    clean = tmp_path / "clean"
    subprocess.run([*cmd, "--out", str(clean)], cwd=REPO, check=True, capture_output=True)
    pd.testing.assert_frame_equal(pd.read_csv(killed / "evaluation.csv"), pd.read_csv(clean / "evaluation.csv"))
    assert not (killed / ".evaluate_cache").exists()


@pytest.mark.slow
def test_train_killed_and_rerun_resumes_from_its_checkpoint(tmp_path):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "monorail_env.cli", "train", "--algo", "ppo", "--env", "MonorailSingleCar-v1",
           "--timesteps", "6144", "--eval-freq", "2048", "--eval-episodes", "1", "--save-freq", "2048",
           "--out", str(out), "--no-progress"]
    _run_until_cached(cmd, out / "checkpoints", 1)  # the checkpoint zip (and its VecNormalize .pkl)
    assert not (out / "model.zip").exists()
    done = subprocess.run(cmd, cwd=REPO, check=True, capture_output=True, text=True)
    assert "resuming from ppo_MonorailSingleCar-v1_" in done.stdout
    import json

    info = json.loads((out / "train_info.json").read_text())
    assert info["timesteps"] == 6144 and info["resumed_from"].startswith("ppo_MonorailSingleCar-v1_")
    curve = pd.read_csv(out / "learning_curve.csv")
    assert curve.timesteps.tolist() == [0, 2048, 4096, 6144]  # one curve across the kill
    assert not list(out.glob(".train*"))


class _Stop(Exception):
    pass


def test_reproduction_plan_interrupted_and_resumed_gives_the_same_results(tmp_path, monkeypatch):
    plan = ReproductionPlan(speeds_kmh=(60.0,), seeds=(0, 1), duration_s=5.0, curve_seeds=(), sensitivity=False)
    clean = run_plan(plan, workers=1, progress=False)
    cache = JobCache(tmp_path / "cache")
    import monorail_env.reproduction.cli as rcli

    real, calls = rcli.run_job, []

    def stop_on_third(job):
        calls.append(job)
        if len(calls) == 3:
            raise _Stop
        return real(job)

    monkeypatch.setattr(rcli, "run_job", stop_on_third)
    with pytest.raises(_Stop):
        run_plan(plan, workers=1, progress=False, cache=cache)
    assert len(cache) == 2
    monkeypatch.setattr(rcli, "run_job", real)
    resumed = run_plan(plan, workers=1, progress=False, cache=cache)
    assert repr(resumed) == repr(clean)


def test_tune_interrupted_and_resumed_scores_the_same(tmp_path, monkeypatch):
    scenario = ev.Scenario("MonorailSingleCar-v0", 60.0, "A", "AW0")
    clean = tune.score_gains("skyhook", scenario, [7, 8], 1.0)
    monkeypatch.setattr(tune, "CACHE", JobCache(tmp_path / "cache"))
    real, calls = tune.run_episode, []

    def stop_on_second(*a, **k):
        calls.append(a)
        if len(calls) == 2:
            raise _Stop
        return real(*a, **k)

    monkeypatch.setattr(tune, "run_episode", stop_on_second)
    with pytest.raises(_Stop):
        tune.score_gains("skyhook", scenario, [7, 8], 1.0)
    monkeypatch.setattr(tune, "run_episode", real)
    assert len(tune.CACHE) == 1
    assert tune.score_gains("skyhook", scenario, [7, 8], 1.0) == clean


def test_staged_outputs_are_moved_in_whole_or_not_at_all(tmp_path):
    from monorail_env.resume import staged_outputs

    out = tmp_path / "out"
    with pytest.raises(_Stop), staged_outputs(out) as stage:
        (stage / "a.csv").write_text("new")
        raise _Stop
    assert not out.exists() and list(tmp_path.iterdir()) == []
    with staged_outputs(out) as stage:
        (stage / "a.csv").write_text("new")
        (stage / "b.md").write_text("new")
    assert sorted(p.name for p in out.iterdir()) == ["a.csv", "b.md"] and len(list(tmp_path.iterdir())) == 1


@pytest.mark.slow
def test_reproduce_killed_and_rerun_equals_an_uninterrupted_run(tmp_path):
    # the main vehicle only (--calibrated none): the calibrated one runs the same plan again (into its
    # own calibrated_* folder) and doubles the three runs' cost; tests/reproduction covers it
    cmd = [sys.executable, "-m", "monorail_env.cli", "reproduce", "--quick", "--calibrated", "none", "--workers", "1",
           "--no-progress"]
    killed = tmp_path / "killed"
    _run_until_cached([*cmd, "--out", str(killed)], killed / ".reproduce_cache", 4)
    assert not (killed / "report.md").exists()
    subprocess.run([*cmd, "--out", str(killed)], cwd=REPO, check=True, capture_output=True)
    clean = tmp_path / "clean"
    subprocess.run([*cmd, "--out", str(clean)], cwd=REPO, check=True, capture_output=True)
    for name in ("sperling.csv", "overturning.csv", "claims.csv"):
        pd.testing.assert_frame_equal(pd.read_csv(killed / name), pd.read_csv(clean / name))
    assert not (killed / ".reproduce_cache").exists()


@pytest.mark.slow
def test_tune_killed_and_rerun_equals_an_uninterrupted_run(tmp_path, monkeypatch):
    import shutil

    from monorail_env.agents.classical import gains_file

    gains = tmp_path / "controllers.yaml"
    shutil.copy(gains_file(), gains)
    env = {**os.environ, "MONORAIL_GAINS_FILE": str(gains)}
    cmd = [sys.executable, "-m", "monorail_env.cli", "tune", "--law", "add", "--env", "MonorailSingleCar-v0",
           "--speed-kmh", "60", "--track-class", "A", "--seeds", "1", "--duration-s", "2", "--factors", "1.0,2.0",
           "--no-progress"]
    killed = tmp_path / "killed"
    monkeypatch.setenv("MONORAIL_GAINS_FILE", str(gains))
    _run_until_cached([*cmd, "--out", str(killed)], killed / ".tune_cache_add", 2)
    assert not (killed / "candidates_add.csv").exists()
    subprocess.run([*cmd, "--out", str(killed)], cwd=REPO, check=True, capture_output=True, env=env)
    clean = tmp_path / "clean"
    subprocess.run([*cmd, "--out", str(clean)], cwd=REPO, check=True, capture_output=True, env=env)
    pd.testing.assert_frame_equal(pd.read_csv(killed / "candidates_add.csv"), pd.read_csv(clean / "candidates_add.csv"))
