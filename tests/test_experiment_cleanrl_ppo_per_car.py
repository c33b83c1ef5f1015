"""experiments/cleanrl_ppo_per_car.py, the single-file PPO on the registered per-car VectorEnv: a
two-update run of its whole loop (two trains' cars as sub-envs, 0.1 s episodes) writes its learning
curve whole, one finite row per update with every car's episode counted."""

from __future__ import annotations

import sys

import numpy as np
import pandas as pd
from experiment_script import load_script


def test_two_updates_run_the_loop_and_write_the_curve(tmp_path, monkeypatch):
    m = load_script("cleanrl_ppo_per_car")
    out = tmp_path / "curve.csv"
    # 0.1 s episodes: 10 control steps and the reset step, 11 x 8 cars = 88 samples per update
    monkeypatch.setattr(sys, "argv", ["cleanrl_ppo_per_car.py", "--total-timesteps", "176", "--episode-duration", "0.1",
                                      "--num-minibatches", "4", "--update-epochs", "2", "--out", str(out)])
    m.main()
    curve = pd.read_csv(out)
    assert list(curve.iteration) == [1, 2] and list(curve.global_step) == [88, 176]
    assert (curve.episodes == 8).all()  # one episode per car and update
    assert (curve.episodic_length_mean == 10).all()
    numeric = curve[["episodic_return_mean", "value_loss", "policy_loss", "approx_kl", "action_std"]].to_numpy()
    assert np.isfinite(numeric).all()
    assert curve.learning_rate.iloc[1] < curve.learning_rate.iloc[0]  # annealed
