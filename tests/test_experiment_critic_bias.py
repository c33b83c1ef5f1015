"""experiments/critic_bias.py's soft return, its cut at a time-limit end, its checkpoint list and its
reading of the two critics, against closed forms and a brute-force double sum."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from experiment_script import load_script


def _module():
    return load_script("critic_bias")


def test_a_steady_reward_gives_the_geometric_sum_and_the_entropy_bonus_starts_one_step_later():
    m = _module()
    steps, gamma, reward, alpha, log_pi = 40, 0.9, 2.0, 0.3, -1.5
    g = m.soft_returns(np.full((steps, 1), reward), np.full((steps, 1), log_pi), alpha, gamma)[:, 0]
    left = steps - np.arange(steps)  # steps from t to the end, t included
    bonus = -alpha * log_pi * gamma * (1 - gamma ** (left - 1)) / (1 - gamma)
    closed = reward * (1 - gamma ** left) / (1 - gamma) + bonus
    np.testing.assert_allclose(g, closed, rtol=1e-12)


def test_the_backward_sum_equals_the_definition_summed_forwards():
    m = _module()
    rng = np.random.default_rng(3)
    rewards, log_pi = rng.normal(size=(25, 3)), rng.normal(size=(25, 3))
    alpha, gamma = 0.05, 0.97
    g = m.soft_returns(rewards, log_pi, alpha, gamma)
    for t in (0, 7, 24):
        k = np.arange(len(rewards) - t)[:, None]
        brute = rewards[t] + (gamma ** k[1:] * (rewards[t + 1:] - alpha * log_pi[t + 1:])).sum(axis=0)
        np.testing.assert_allclose(g[t], brute, rtol=1e-12)


def test_a_time_limit_end_cuts_five_horizons_and_a_termination_cuts_nothing():
    m = _module()
    assert m.usable_steps(2500, terminated=False, gamma=0.98) == 2250
    assert m.usable_steps(2500, terminated=True, gamma=0.98) == 2500
    assert m.usable_steps(100, terminated=False, gamma=0.98) == 0


def test_soft_returns_refuses_bad_shapes_and_discounts():
    m = _module()
    with pytest.raises(ValueError, match="same"):
        m.soft_returns(np.zeros((3, 2)), np.zeros((3, 1)), 0.1, 0.9)
    with pytest.raises(ValueError, match="gamma = 1.0"):
        m.soft_returns(np.zeros((3, 2)), np.zeros((3, 2)), 0.1, 1.0)


def test_checkpoints_pairs_each_model_with_its_statistics_in_step_order(tmp_path):
    m = _module()
    ck = tmp_path / "run" / "checkpoints"
    ck.mkdir(parents=True)
    for n in (200, 50, 100):
        (ck / f"sac_MonorailLine-v1_{n}_steps.zip").touch()
    for n in (50, 200):  # 100 has no statistics: not a checkpoint that can be read
        (ck / f"sac_MonorailLine-v1_vecnormalize_{n}_steps.pkl").touch()
    (ck / "sac_MonorailLine-v1_replay_buffer_200_steps.zip").touch()
    info = {"algo": "sac", "env_id": "MonorailLine-v1"}
    assert [(step, model.name) for step, model, _ in m.checkpoints(tmp_path / "run", info)] == [
        (50, "sac_MonorailLine-v1_50_steps.zip"), (200, "sac_MonorailLine-v1_200_steps.zip")]
    with pytest.raises(FileNotFoundError, match="no checkpoints"):
        m.checkpoints(tmp_path / "empty", info)


def test_the_critic_value_is_sacs_smaller_twin_and_tqcs_mean_quantile():
    m = _module()

    class Twin:
        critic = staticmethod(lambda obs, act: (torch.tensor([[1.0], [5.0]]), torch.tensor([[2.0], [3.0]])))

    class Quantiles:
        critic = staticmethod(lambda obs, act: torch.arange(12.0).reshape(2, 2, 3))

    assert m._critic_value(Twin, None, None).tolist() == [1.0, 3.0]
    assert m._critic_value(Quantiles, None, None).tolist() == [2.5, 8.5]


@pytest.mark.parametrize("algo", ["sac", "tqc"])
def test_real_critics_give_one_value_per_sample_and_alpha_is_read_learned_or_fixed(algo):
    """SB3's and sb3-contrib's own models (not stand-ins): the value is the smaller twin / the mean
    quantile of the real critic's output, and alpha is the learned one's exponent or the fixed one."""
    import gymnasium as gym
    import sb3_contrib
    import stable_baselines3 as sb3

    m = _module()
    cls = sb3.SAC if algo == "sac" else sb3_contrib.TQC
    env = gym.make("Pendulum-v1")
    learned = cls("MlpPolicy", env, ent_coef="auto_0.01", policy_kwargs={"net_arch": [8]}, device="cpu", seed=0)
    fixed = cls("MlpPolicy", env, ent_coef=0.25, policy_kwargs={"net_arch": [8]}, device="cpu", seed=0)
    assert m.entropy_coefficient(learned) == pytest.approx(0.01)
    assert m.entropy_coefficient(fixed) == pytest.approx(0.25)
    obs = torch.zeros((5, 3))
    actions = torch.linspace(-1, 1, 5).reshape(5, 1)
    with torch.no_grad():
        value = m._critic_value(learned, obs, actions)
        raw = learned.critic(obs, actions)
    assert value.shape == (5,)
    expected = torch.min(torch.cat(raw, dim=1), dim=1).values if algo == "sac" else raw.mean(dim=(1, 2))
    torch.testing.assert_close(value, expected)


def test_read_run_names_the_folder_and_what_it_lacks(tmp_path):
    m = _module()
    with pytest.raises(FileNotFoundError, match="no train_info.json"):
        m.read_run(tmp_path)
    (tmp_path / "train_info.json").write_text('{"algo": "ppo"}')
    (tmp_path / "env_kwargs.json").write_text("{}")
    with pytest.raises(ValueError, match="algo 'ppo'"):
        m.read_run(tmp_path)
    (tmp_path / "train_info.json").write_text('{"algo": "sac", "env_id": "MonorailLine-v1"}')
    with pytest.raises(FileNotFoundError, match="no checkpoints"):
        m.read_run(tmp_path)


def test_a_run_without_a_name_is_refused_by_name(tmp_path, capsys):
    m = _module()
    with pytest.raises(SystemExit):
        m.main(["--run", str(tmp_path), "--out", str(tmp_path / "out")])
    assert "expected NAME=run_folder" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
