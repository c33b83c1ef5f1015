"""experiments/cleanrl_ppo_per_car.py, the single-file PPO on the registered per-car VectorEnv: a
two-update run of its whole loop (two trains' cars as sub-envs, 0.1 s episodes) writes its learning
curve whole, one finite row per update with every car's episode counted, and its evaluation rides
passive on the same beams as ``monorail evaluate`` does."""

from __future__ import annotations

import sys

import numpy as np
import pandas as pd
import pytest
from experiment_script import load_script


def test_two_updates_run_the_loop_and_write_the_curve(tmp_path, monkeypatch):
    m = load_script("cleanrl_ppo_per_car")
    out = tmp_path / "curve.csv"
    # 0.1 s episodes: 10 control steps and the reset step, 11 x 8 cars = 88 samples per update
    monkeypatch.setattr(sys, "argv", ["cleanrl_ppo_per_car.py", "--total-timesteps", "176", "--episode-duration", "0.1",
                                      "--num-minibatches", "4", "--update-epochs", "2", "--out", str(out),
                                      "--eval-episodes", "1", "--eval-seed", "2000000", "--eval-duration", "0.3"])
    m.main()
    curve = pd.read_csv(out)
    assert list(curve.iteration) == [1, 2] and list(curve.global_step) == [88, 176]
    assert (curve.episodes == 8).all()  # one episode per car and update
    assert (curve.episodic_length_mean == 10).all()
    numeric = curve[["episodic_return_mean", "value_loss", "policy_loss", "approx_kl", "action_std"]].to_numpy()
    assert np.isfinite(numeric).all()
    assert curve.learning_rate.iloc[1] < curve.learning_rate.iloc[0]  # annealed
    # the evaluation: each car of one train, the policy and passive (action 0) on the same beam
    ev = pd.read_csv(tmp_path / "curve_eval.csv")
    expected = sorted((c, k) for c in ("cleanrl_ppo", "passive") for k in range(4))
    assert sorted(zip(ev.controller, ev.car, strict=True)) == expected
    assert np.isfinite(ev[["sperling_lateral", "sperling_vertical", "d2_max"]].to_numpy()).all()
    # passive's beam is the registry's MonorailTrain-v1 with this seed: its whole train, action 0 throughout
    import gymnasium as gym

    train = gym.make("monorail_env:MonorailTrain-v1", episode_duration=0.3)
    train.reset(seed=2_000_000)
    ended = False
    while not ended:
        _, _, terminated, truncated, info = train.step(np.zeros(train.action_space.shape, dtype=np.float32))
        ended = terminated or truncated
    train.close()
    passive = ev[ev.controller == "passive"].sort_values("car")
    for key in ("sperling_lateral", "sperling_vertical", "d2_max"):
        assert passive[key].to_numpy() == pytest.approx(info["episode_summary"][key], rel=1e-9)
    assert (tmp_path / "curve.pt").is_file()
    import torch

    saved = torch.load(tmp_path / "curve.pt")  # torch's default (weights_only) reads it
    assert saved["obs_mean"].shape == saved["obs_var"].shape and "actor_mean.0.weight" in saved["agent"]


@pytest.mark.parametrize("env_id", ["monorail_env:MonorailTrainPerCar-v1", "monorail_env:MonorailLinePerCar-v1"])
def test_the_evaluation_normalises_with_the_training_statistics_frozen_and_rides_the_mean_action(env_id):
    """``ride`` sees each observation as the training stack would normalise it with the statistics
    it is given (left unchanged), and a policy whose mean action is 0 rides exactly as passive, on
    both ids ``--env-id`` takes."""
    import argparse

    import gymnasium as gym
    import torch
    from gymnasium.wrappers.utils import RunningMeanStd

    m = load_script("cleanrl_ppo_per_car")
    assert env_id in m.ENV_IDS
    args = argparse.Namespace(env_id=env_id, eval_duration=0.05, num_threads=1)
    probe = gym.make_vec(env_id, num_envs=4, episode_duration=0.05)
    raw = [probe.reset(seed=2_000_000)[0]]
    for _ in range(4):
        raw.append(probe.step(np.zeros((4, 6), dtype=np.float32))[0])
    probe.close()
    rng = np.random.default_rng(0)
    rms = RunningMeanStd(shape=raw[0].shape[1:])
    rms.mean, rms.var, rms.count = rng.normal(size=rms.mean.shape), rng.uniform(0.5, 2.0, rms.var.shape), 7.0

    class ZeroMean:
        seen: list[np.ndarray] = []

        def actor_mean(self, x):
            self.seen.append(x.numpy().copy())
            return torch.zeros(x.shape[0], 6)

    agent = ZeroMean()
    rows = m.ride(args, agent, rms, 2_000_000)
    assert len(agent.seen) == 5 and rms.count == 7.0
    for seen, obs in zip(agent.seen, raw, strict=True):
        want = np.clip((obs - rms.mean) / np.sqrt(rms.var + 1e-8), -10, 10)
        np.testing.assert_allclose(seen, want, rtol=1e-5, atol=1e-5)
    passive = m.ride(args, None, rms, 2_000_000)
    assert [r["controller"] for r in rows] == ["cleanrl_ppo"] * 4
    for key in ("sperling_lateral", "sperling_vertical", "d2_max"):
        assert [r[key] for r in rows] == [r[key] for r in passive]
