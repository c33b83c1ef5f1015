"""monorail bench-targets (bench_floors.py): each figure is the ratio of its stage's own results, judged against its
floor on the right side; the report is written whole; a bad id is refused by name. The stages are
replaced by fixed results here (their timings are the benchmarks', not the tests')."""

from __future__ import annotations

import json

import pytest

from monorail_env import bench, bench_floors
from monorail_env.agents import bench_train
from monorail_env.envs import bench as env_bench


def test_a_floor_is_met_on_its_own_side_of_the_bound_and_at_it():
    upper = bench_floors.Floor("a", "a / b", "<=", 0.5)
    lower = bench_floors.Floor("c", "c / d", ">=", 1.7)
    assert upper.met(0.5) and upper.met(0.3) and not upper.met(0.51)
    assert lower.met(1.7) and lower.met(2.0) and not lower.met(1.69)
    assert [f.key for f in bench_floors.FLOORS] == ["step_vs_hinged", "step_vs_skeleton", "env_vs_reference",
                                                    "vector_speedup", "ppo_vs_reference"]


def _model(spin: str, samples: list[float], floor: list[float]) -> dict:
    return {"n_cars": 4, "tyre_spin": spin, "samples_us": samples, "floor_samples_us": floor,
            "ratio_to_floor": sorted(s / f for s, f in zip(samples, floor, strict=True))[len(samples) // 2]}


@pytest.fixture
def fixed_stages(monkeypatch):
    """Stages that return made-up results: 40/90 us steps, 1000 against 4000 env steps/s, a 1.5x
    vector env under a 1.8x ceiling, PPO at 0.55x."""
    models = [_model("mujoco", [90.0, 100.0, 80.0], [60.0, 60.0, 60.0]),
              _model("kernel", [40.0, 45.0, 44.0], [16.0, 15.0, 20.0])]
    monkeypatch.setattr(bench, "bench_models", lambda specs, steps, repeats: models)
    monkeypatch.setattr(env_bench, "bench_envs", lambda ids, steps, rounds: [
        {"id": ids[0], "env_steps_per_s": 1000.0}, {"id": ids[1], "env_steps_per_s": 4000.0}])
    monkeypatch.setattr(env_bench, "bench_vector", lambda env_id, n, steps, rounds, num_threads: {
        "speedup": 1.5, "physics_ceiling": 1.8} if (n, num_threads) == (4, 2) else {})
    monkeypatch.setattr(bench_train, "bench_train", lambda env_id, n_envs, timesteps: {"ratio_to_reference": 0.55})


def test_measure_takes_each_figure_from_its_stage(fixed_stages):
    stages = []
    result = bench_floors.measure(quick=True, progress=stages.append)
    assert len(stages) == 4
    got = {f["key"]: (f["value"], f["met"]) for f in result["floors"]}
    assert got["step_vs_hinged"][0] == pytest.approx(0.45)  # median of 40/90, 45/100, 44/80
    assert got["step_vs_hinged"][1]
    assert got["step_vs_skeleton"][0] == pytest.approx(2.5)  # median of 2.5, 3.0, 2.2
    assert got["env_vs_reference"] == (pytest.approx(0.25), True)  # at the bound: met
    assert got["vector_speedup"] == (1.5, False)
    assert got["ppo_vs_reference"] == (0.55, True)
    assert result["vector_physics_ceiling"] == 1.8


def test_main_writes_the_report_whole_and_prints_it(fixed_stages, tmp_path, capsys):
    out = tmp_path / "floors"
    assert bench_floors.main(["--quick", "--runs", "2", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    report = (out / "floors.md").read_text()
    assert report in printed
    assert "| threaded vector env, 4 trains on 2 threads / one env | 1.500 | 1.500 | >= 1.7 | 0 of 2 |" in report
    assert "| env steps/s / HalfCheetah-v5's (one env, one process) | 0.250 | 0.250 | >= 0.25 | 2 of 2 |" in report
    assert "1.80 / 1.80 x one train alone" in report
    saved = json.loads((out / "floors.json").read_text())
    assert len(saved["runs"]) == 2
    assert [f["met"] for f in saved["runs"][1]["floors"]] == [True, True, True, False, True]
    assert [f["met_runs"] for f in saved["summary"]] == [2, 2, 2, 0, 2]
    assert sorted(p.name for p in out.iterdir()) == ["floors.json", "floors.md"]  # no temporary left


def test_the_summary_counts_each_run_on_its_own():
    table = ([0.49, 2.2, 0.26, 1.72, 0.61], [0.52, 2.7, 0.247, 1.62, 0.55], [0.63, 2.6, 0.30, 1.23, 0.51])
    runs = [{"floors": [{"value": v} for v in values]} for values in table]
    got = {f["key"]: (f["median"], f["met_runs"]) for f in bench_floors.summary(runs)}
    assert got == {"step_vs_hinged": (0.52, 1), "step_vs_skeleton": (2.6, 3), "env_vs_reference": (0.26, 2),
                   "vector_speedup": (1.62, 1), "ppo_vs_reference": (0.55, 3)}


def test_a_bad_id_or_run_count_is_refused_by_name(capsys):
    with pytest.raises(SystemExit):
        bench_floors.main(["--id", "HalfCheetah-v5"])
    assert "--id 'HalfCheetah-v5': allowed values are" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        bench_floors.main(["--runs", "0"])
    assert "--runs 0: must be >= 1" in capsys.readouterr().err


def test_kernel_vs_hinged_needs_both_formulations():
    models = [_model("kernel", [40.0], [16.0])]
    with pytest.raises(ValueError, match="n_cars = 4: bench_models' results hold no kernel and mujoco pair"):
        bench.kernel_vs_hinged(models, 4)
