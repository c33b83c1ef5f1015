"""agents/vtrace.py: V-trace's targets against two independent calculations (SB3's GAE returns,
on-policy; the paper's n-step sum, off-policy), and the learner's update, save and reload."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import torch as th

from monorail_env.agents.vtrace import VTracePPO, vtrace_targets


def _rollout(rng: np.random.Generator, n_steps: int = 12, n_envs: int = 3):
    values = rng.normal(size=(n_steps, n_envs))
    rewards = rng.normal(size=(n_steps, n_envs))
    starts = (rng.random((n_steps, n_envs)) < 0.2).astype(np.float64)
    starts[0] = 1.0
    last_values = rng.normal(size=n_envs)
    last_dones = np.array([True, False, False])
    return values, last_values, rewards, starts, last_dones


def test_on_policy_targets_are_sb3s_gae_returns():
    """With pi = mu (log rho = 0) and c_bar >= 1, V-trace's target is the lambda-return: SB3's own
    RolloutBuffer.compute_returns_and_advantage gives it for the same rewards, values and starts."""
    from gymnasium import spaces
    from stable_baselines3.common.buffers import RolloutBuffer

    rng = np.random.default_rng(0)
    values, last_values, rewards, starts, last_dones = _rollout(rng)
    n_steps, n_envs = values.shape
    buf = RolloutBuffer(n_steps, spaces.Box(-1, 1, (2,)), spaces.Box(-1, 1, (1,)), gamma=0.97, gae_lambda=0.9,
                        n_envs=n_envs)
    for t in range(n_steps):
        buf.add(np.zeros((n_envs, 2)), np.zeros((n_envs, 1)), rewards[t], starts[t], th.as_tensor(values[t]),
                th.zeros(n_envs))
    buf.compute_returns_and_advantage(th.as_tensor(last_values), last_dones)
    targets, advantages, rhos = vtrace_targets(values, last_values, rewards, starts, last_dones,
                                               np.zeros_like(values), 0.97, 0.9, 1.0, 1.0)
    np.testing.assert_allclose(targets, buf.returns, rtol=1e-5, atol=1e-5)
    np.testing.assert_array_equal(rhos, 1.0)
    # the policy-gradient advantage r + gamma v_{s+1} - V(x_s), by hand at one step inside an episode
    t, e = next((t, e) for t in range(n_steps - 1) for e in range(n_envs) if starts[t + 1, e] == 0)
    assert advantages[t, e] == pytest.approx(rewards[t, e] + 0.97 * targets[t + 1, e] - values[t, e])


def _direct_vtrace(values, last_values, rewards, starts, last_dones, log_rhos, gamma, lam, rho_bar, c_bar):
    """Espeholt et al. (2018), eq. (1), summed term by term: v_s = V(x_s) + sum_t gamma^(t-s)
    (prod_{i<t} c_i) rho_t delta_t, over t up to the episode's end or the rollout's."""
    n_steps, n_envs = values.shape
    ratio = np.exp(log_rhos)
    out = np.zeros_like(values)
    for e in range(n_envs):
        for s in range(n_steps):
            total, trace = values[s, e], 1.0
            for t in range(s, n_steps):
                ends = last_dones[e] if t == n_steps - 1 else starts[t + 1, e] == 1
                v_next = 0.0 if ends else (last_values[e] if t == n_steps - 1 else values[t + 1, e])
                delta = rewards[t, e] + gamma * v_next - values[t, e]
                total += gamma ** (t - s) * trace * min(rho_bar, ratio[t, e]) * delta
                if ends:
                    break
                trace *= lam * min(c_bar, ratio[t, e])
            out[s, e] = total
    return out


@pytest.mark.parametrize(("rho_bar", "c_bar"), [(1.0, 1.0), (2.0, 0.5)])
def test_off_policy_targets_match_the_papers_sum(rho_bar, c_bar):
    """Off policy (log rho spread 0.7, so both truncations bite), the backward recursion equals the
    definition's sum of importance-weighted TD errors."""
    rng = np.random.default_rng(1)
    values, last_values, rewards, starts, last_dones = _rollout(rng)
    log_rhos = rng.normal(scale=0.7, size=values.shape)
    targets, _, rhos = vtrace_targets(values, last_values, rewards, starts, last_dones, log_rhos, 0.95, 0.8,
                                      rho_bar, c_bar)
    direct = _direct_vtrace(values, last_values, rewards, starts, last_dones, log_rhos, 0.95, 0.8, rho_bar, c_bar)
    np.testing.assert_allclose(targets, direct, rtol=1e-10, atol=1e-10)
    assert rhos.max() == pytest.approx(min(rho_bar, np.exp(log_rhos).max()))


@pytest.mark.parametrize(("key", "value"), [("replay_rollouts", 0), ("replay_rollouts", 1.5), ("rho_bar", 0.0),
                                            ("c_bar", float("nan"))])
def test_bad_settings_are_refused_by_name(key, value):
    with pytest.raises(ValueError, match=key):
        VTracePPO("MlpPolicy", "Pendulum-v1", **{key: value})


def test_update_replays_earlier_rollouts_and_learns_a_bandit():
    """A one-step task (reward -(a - 0.5)^2): the replay holds at most replay_rollouts rollouts,
    their behaviour log-probs come from earlier policies (|log rho| > 0 once the policy moved), and
    the mean action moves from 0 towards the optimum 0.5."""

    class Bandit(gym.Env):
        observation_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

        def reset(self, *, seed=None, options=None):
            super().reset(seed=seed)
            return np.zeros(1, np.float32), {}

        def step(self, action):
            return np.zeros(1, np.float32), float(-(action[0] - 0.5) ** 2), True, False, {}

    model = VTracePPO("MlpPolicy", Bandit(), n_steps=64, batch_size=64, n_epochs=4, learning_rate=3e-3,
                      replay_rollouts=3, seed=0, device="cpu", policy_kwargs={"net_arch": [8]})
    seen: list[float] = []
    original = model._replay_batch

    def spy():
        batch = original()
        seen.append(float(th.mean(th.abs(th.log(th.clamp(batch["rho"], min=1e-12))))))
        return batch

    model._replay_batch = spy
    model.learn(64 * 20)
    assert len(model._replay) == 3
    assert max(seen[3:]) > 0.0  # rho < 1 somewhere: the older rollouts were another policy's
    mean = float(model.predict(np.zeros(1, np.float32), deterministic=True)[0][0])
    assert 0.3 < mean < 0.7


def test_train_saves_and_reloads_through_sb3policy(tmp_path):
    """``monorail train --algo vtrace`` writes a run that SB3Policy reloads as VTracePPO, its
    deterministic actions repeating; the replay is not pickled into model.zip."""
    import zipfile

    import yaml

    from monorail_env.agents.train import SB3Policy, train

    conf = tmp_path / "vtrace.yml"
    conf.write_text(yaml.safe_dump({"MonorailSingleCar-v0": {
        "n_envs": 1, "n_timesteps": 256, "policy": "MlpPolicy", "n_steps": 64, "batch_size": 32, "n_epochs": 2,
        "replay_rollouts": 2, "policy_kwargs": "dict(net_arch=[16, 16])"}}))
    out = tmp_path / "vtrace"
    info = train("vtrace", "MonorailSingleCar-v0", out, seed=1, conf_file=str(conf), eval_freq=128,
                 eval_episodes=1, save_freq=128, progress=False, extra_env_kwargs={"episode_duration": 1.0})
    assert info["algo"] == "vtrace" and info["timesteps"] == 256
    with zipfile.ZipFile(out / "model.zip") as z:
        assert "_replay" not in json.loads(z.read("data"))
    policy = SB3Policy(out)
    assert isinstance(policy.model, VTracePPO) and policy.model.replay_rollouts == 2
    record = json.loads((out / "env_kwargs.json").read_text())
    env = gym.make(f"monorail_env:{record['env_id']}", **record["env_kwargs"])
    obs, _ = env.reset(seed=5)
    np.testing.assert_array_equal(policy.predict(obs)[0], SB3Policy(out).predict(obs)[0])


def test_packaged_line_recipe_is_the_reported_runs():
    """``monorail train --algo vtrace --env MonorailLine-v1`` with no --conf-file trains the recipe
    whose runs the docs report (experiments/learning_ablation/vtrace_line.yml)."""
    from pathlib import Path

    from monorail_env.agents.train import load_hyperparams

    repo = Path(__file__).resolve().parents[2]
    packaged = load_hyperparams("vtrace", "MonorailLine-v1")
    reported = load_hyperparams("vtrace", "MonorailLine-v1",
                                str(repo / "experiments" / "learning_ablation" / "vtrace_line.yml"))
    assert packaged == reported
