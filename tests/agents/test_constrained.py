"""The D2 Lagrange multiplier: its update against the formula, its record, and a short training run."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
import yaml

from monorail_env.agents.constrained import D2Lagrangian, lagrangian_options, relative_excess
from monorail_env.agents.train import train


class _Envs:
    """What the callback touches of SB3's training VecEnv: get_attr and set_attr."""

    def __init__(self, power: float):
        self.attrs = {"comfort_baseline": "passive_twin", "d2_excess_power": power, "d2_excess_weight": None,
                      "info_level": "full"}

    def get_attr(self, name):
        return [self.attrs[name]]

    def set_attr(self, name, value):
        self.attrs[name] = value


def _model(envs: _Envs) -> SimpleNamespace:
    """What the callback touches of the model: its training env and its logger."""
    return SimpleNamespace(get_env=lambda: envs, logger=SimpleNamespace(record=lambda *a, **k: None))


def _callback(power: float, record=None, **kw) -> tuple[D2Lagrangian, _Envs]:
    cb = D2Lagrangian(**{"initial_weight": 100.0, "lr": 50.0, "max_weight": 1000.0, **kw}, record=record)
    envs = _Envs(power)
    cb.model = _model(envs)
    cb._on_training_start()
    return cb, envs


def _rollout(cb: D2Lagrangian, d2: np.ndarray, twin: np.ndarray, steps: int) -> None:
    for a, b in zip(d2, twin, strict=True):
        cb.locals = {"infos": [{"d2": np.array([a, a / 2]), "baseline_d2": np.array([b, b / 2])}]}
        cb._on_step()
    cb.num_timesteps = steps
    cb._on_rollout_end()


def test_the_multiplier_follows_the_projected_gradient_step(tmp_path):
    rng = np.random.default_rng(0)
    cb, envs = _callback(8.0, record=tmp_path / "lagrangian.csv")
    assert envs.attrs["d2_excess_weight"] == 100.0  # the start is set on the training envs
    weight = 100.0
    for k, scale in enumerate((1.1, 1.05, 0.8, 0.5, 0.5, 0.5, 0.5), start=1):
        twin = rng.uniform(0.05, 0.4, 50)
        d2 = twin * scale
        g = np.sum(d2**8) / np.sum(twin**8) - 1.0  # each car's worst bogie, every step: the first entry
        assert relative_excess(d2, twin, 8.0) == pytest.approx(g, rel=1e-12)
        _rollout(cb, d2, twin, 100 * k)
        weight = min(max(weight + 50.0 * g, 0.0), 1000.0)
        assert cb.weight == pytest.approx(weight, rel=1e-12)
        assert envs.attrs["d2_excess_weight"] == cb.weight
    assert weight == 0.0  # projected onto lambda >= 0 once the constraint holds with margin
    rows = pd.read_csv(tmp_path / "lagrangian.csv")
    assert rows.timesteps.tolist() == [100 * k for k in range(1, 8)]
    assert rows.d2_excess_weight.iloc[-1] == cb.weight
    # a resumed run continues from the recorded multiplier, not from the configured start
    again, envs2 = _callback(8.0, record=tmp_path / "lagrangian.csv")
    assert again.weight == 0.0 and envs2.attrs["d2_excess_weight"] == 0.0
    # the cap, and a threshold that allows some excess
    capped, _ = _callback(1.0, lr=1e6)
    _rollout(capped, np.full(5, 0.3), np.full(5, 0.2), 10)
    assert capped.weight == 1000.0
    lenient, _ = _callback(1.0, threshold=0.6)
    _rollout(lenient, np.full(5, 0.3), np.full(5, 0.2), 10)  # g = 0.5 < 0.6: the weight falls
    assert lenient.weight == pytest.approx(100.0 + 50.0 * (0.5 - 0.6))


def test_bad_options_and_envs_without_a_twin_are_refused():
    assert lagrangian_options({"lr": 10, "max_weight": 100}) == {"lr": 10.0, "threshold": 0.0, "max_weight": 100.0}
    with pytest.raises(ValueError, match=r"lagrangian\['rate'\] = 1: must be one of the keys"):
        lagrangian_options({"lr": 1, "max_weight": 1, "rate": 1})
    with pytest.raises(ValueError, match="lagrangian.lr = -1: must be"):
        lagrangian_options({"lr": -1, "max_weight": 1})
    with pytest.raises(ValueError, match="lagrangian = .*: must be both 'lr' and 'max_weight'"):
        lagrangian_options({"lr": 1})
    with pytest.raises(ValueError, match="lagrangian = 3: must be a mapping"):
        lagrangian_options(3)
    cb = D2Lagrangian(1.0, lr=1.0, max_weight=10.0)
    envs = _Envs(1.0)
    envs.attrs["comfort_baseline"] = "none"
    cb.model = _model(envs)
    with pytest.raises(ValueError, match="lagrangian: needs comfort_baseline='passive_twin'"):
        cb._on_training_start()
    envs.attrs["comfort_baseline"] = "passive_twin"
    envs.attrs["info_level"] = "minimal"  # its infos would lack d2: the multiplier would never move
    with pytest.raises(ValueError, match="lagrangian: needs info_level='full'.*got info_level = 'minimal'"):
        cb._on_training_start()


@pytest.mark.slow
def test_a_per_car_run_with_a_lagrangian_records_its_multiplier(tmp_path):
    conf = tmp_path / "ppo.yml"
    conf.write_text(yaml.safe_dump({"MonorailTrain-v1": {
        "per_car": {"comfort_point_power": 8.0},
        "env_kwargs": {"d2_excess_weight": 50.0, "d2_excess_power": 8.0, "episode_duration": 1.0},
        "n_envs": 1, "policy": "MlpPolicy", "n_steps": 32, "batch_size": 64, "n_epochs": 1,
        "lagrangian": {"lr": 100.0, "max_weight": 1e4}}}))
    out = tmp_path / "run"
    info = train("ppo", "MonorailTrain-v1", out, conf_file=str(conf), timesteps=96, seed=0, eval_freq=10**6,
                 eval_episodes=1, save_freq=10**6, progress=False)
    rows = pd.read_csv(out / "lagrangian.csv")
    assert rows.timesteps.tolist() == [32, 64, 96]  # one update per rollout, in train steps
    weight, weights = 50.0, []
    for g in rows.d2_relative_excess:
        weight = min(max(weight + 100.0 * g, 0.0), 1e4)
        weights.append(weight)
    np.testing.assert_allclose(rows.d2_excess_weight, weights, rtol=1e-12)
    assert info["final_d2_excess_weight"] == rows.d2_excess_weight.iloc[-1]
    assert json.loads((out / "train_info.json").read_text())["final_d2_excess_weight"] == info[
        "final_d2_excess_weight"]
