"""``monorail bench-train``: the learners take turns, one update each per round, and the ratio is
the median of the rounds' ratios."""

from __future__ import annotations

import json
import statistics

import pytest

from monorail_env.agents import bench_train as bt
from monorail_env.agents.train import TRAINING_INFO_LEVEL


def test_learners_take_turns_and_the_ratio_is_the_rounds_median(monkeypatch):
    order = []
    make = bt._learner

    levels = {}

    def recording(env_id, vec_env, n_envs, n_steps, seed, **monorail_kwargs):
        model, venv = make(env_id, vec_env, n_envs, n_steps, seed, **monorail_kwargs)
        if env_id != bt.REFERENCE_ID:
            levels[vec_env] = venv.env_method("get_wrapper_attr", "info_level")
        learn = model.learn
        model.learn = lambda steps, **kw: (order.append((env_id, vec_env, steps)), learn(steps, **kw))[1]
        return model, venv

    monkeypatch.setattr(bt, "_learner", recording)
    result = bt.bench_train("MonorailSingleCar-v1", n_envs=1, timesteps=3 * 64, n_steps=64)
    specs = [("MonorailSingleCar-v1", "threaded"), ("MonorailSingleCar-v1", "dummy"), ("HalfCheetah-v5", "dummy")]
    assert order == [(*s, 64) for s in specs] * 4  # one untimed update each, then three rounds in turn
    assert result["rounds"] == 3 and len(result["round_ratios"]) == 3
    # the monorail envs learn with monorail train's info level (HalfCheetah takes no such kwarg)
    assert result["info_level"] == TRAINING_INFO_LEVEL == "minimal"
    assert levels == {"threaded": ["minimal"], "dummy": ["minimal"]}
    runs = result["runs"]
    best = next(r for r in runs[:2] if r["vec_env"] == result["best"])
    assert best["steps_per_s"] == max(r["steps_per_s"] for r in runs[:2])
    want = [ref / mine for mine, ref in zip(best["round_wall_s"], runs[2]["round_wall_s"], strict=True)]
    assert result["ratio_to_reference"] == pytest.approx(statistics.median(want))
    for r in runs:
        assert r["timesteps"] == 192 and r["steps_per_s"] == pytest.approx(192 / sum(r["round_wall_s"]))


def test_too_few_timesteps_for_one_update_are_refused():
    with pytest.raises(ValueError, match="timesteps = 50: at least one update"):
        bt.bench_train("MonorailSingleCar-v1", n_envs=1, timesteps=50, n_steps=64)


def test_an_unknown_info_level_is_refused_before_any_learner_is_built(monkeypatch):
    monkeypatch.setattr(bt, "_learner", lambda *a, **k: pytest.fail("built a learner"))
    with pytest.raises(ValueError, match=r"info_level = 'none': allowed values are \['full', 'minimal'\]"):
        bt.bench_train("MonorailSingleCar-v1", n_envs=1, timesteps=64, n_steps=64, info_level="none")


def test_cli_json(capsys, monkeypatch):
    monkeypatch.setattr(bt, "bench_train", lambda env_id, n_envs, timesteps, info_level: {
        "runs": [{"id": env_id, "vec_env": v, "steps_per_s": 1.0, "wall_s": 1.0} for v in ("threaded", "dummy")]
        + [{"id": bt.REFERENCE_ID, "vec_env": "dummy", "steps_per_s": 2.0, "wall_s": 1.0}],
        "best": "threaded", "info_level": info_level or "minimal", "rounds": 1, "round_ratios": [0.5],
        "ratio_to_reference": 0.5})
    assert bt.main(["--id", "MonorailSingleCar-v1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["ratio_to_reference"] == 0.5 and "hardware" in out
    assert bt.main(["--id", "MonorailSingleCar-v1"]) == 0
    text = capsys.readouterr().out
    assert "0.50 x HalfCheetah-v5's rate (median of 1 rounds in turn: 0.50)" in text
    assert "info_level 'minimal'" in text
    assert bt.main(["--id", "MonorailSingleCar-v1", "--info-level", "full"]) == 0
    assert "info_level 'full'" in capsys.readouterr().out
