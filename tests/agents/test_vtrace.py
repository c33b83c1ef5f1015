"""agents/vtrace.py: V-trace's targets against two independent calculations (SB3's GAE returns,
on-policy; the paper's n-step sum, off-policy), and the learner's update, save and reload."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th

from monorail_env.agents.vtrace import VTracePPO, vtrace_targets

REPO = Path(__file__).resolve().parents[2]
ABLATION = REPO / "experiments" / "learning_ablation"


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
                                               np.zeros_like(values), gamma=0.97, lam=0.9, rho_bar=1.0, c_bar=1.0)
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
    targets, advantages, rhos = vtrace_targets(values, last_values, rewards, starts, last_dones, log_rhos,
                                               gamma=0.95, lam=0.8, rho_bar=rho_bar, c_bar=c_bar)
    direct = _direct_vtrace(values, last_values, rewards, starts, last_dones, log_rhos, 0.95, 0.8, rho_bar, c_bar)
    np.testing.assert_allclose(targets, direct, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(rhos, np.minimum(rho_bar, np.exp(log_rhos)), rtol=1e-12)
    # the policy-gradient advantage at every step, the rollout's last and each episode's last included:
    # r_s + gamma v_{s+1} - V(x_s), with v_{s+1} the next target, last_values after the rollout, 0 at an end
    n_steps, n_envs = values.shape
    for s in range(n_steps):
        for e in range(n_envs):
            ends = last_dones[e] if s == n_steps - 1 else starts[s + 1, e] == 1
            v_next = 0.0 if ends else (last_values[e] if s == n_steps - 1 else direct[s + 1, e])
            assert advantages[s, e] == pytest.approx(rewards[s, e] + 0.95 * v_next - values[s, e], abs=1e-10)


@pytest.mark.parametrize(("key", "value"), [("replay_rollouts", 0), ("replay_rollouts", 1.5), ("rho_bar", 0.0),
                                            ("c_bar", float("nan")), ("rho_bar", True), ("c_bar", "1"),
                                            ("clip_range_vf", 0.2)])
def test_bad_settings_are_refused_by_name(key, value):
    with pytest.raises(ValueError, match=key):
        VTracePPO("MlpPolicy", "Pendulum-v1", **{key: value})


def test_a_discrete_action_space_is_refused_by_name():
    with pytest.raises(ValueError, match="action_space"):
        VTracePPO("MlpPolicy", "CartPole-v1")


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
    checked: list[tuple[float, float, float]] = []
    original = model._replay_batch

    def spy():
        """rho must be pi_prox / mu: the policy at the update's start against each stored rollout's
        behaviour log-probs, computed here independently of _replay_batch."""
        log_rhos = []
        for ro in model._replay:
            n = ro.rewards.size
            with th.no_grad():
                _, log_prob, _ = model.policy.evaluate_actions(th.as_tensor(ro.observations.reshape(n, -1)),
                                                               th.as_tensor(ro.actions.reshape(n, -1)))
            log_rhos.append(log_prob.numpy() - ro.behaviour_log_probs.reshape(n))
        batch = original()
        np.testing.assert_allclose(batch["rho"].numpy(), np.minimum(1.0, np.exp(np.concatenate(log_rhos))),
                                   rtol=1e-6)
        older = np.concatenate(log_rhos[:-1]) if len(log_rhos) > 1 else np.zeros(1)
        checked.append((float(np.max(np.abs(log_rhos[-1]))), float(np.mean(np.abs(older))),
                        float(np.mean(np.exp(older) > 1.0))))
        return batch

    model._replay_batch = spy
    model.learn(64 * 20)
    assert len(model._replay) == 3 and len(checked) == 20
    # the newest rollout was collected by the update's own starting policy: |log rho| is rounding only
    assert max(newest for newest, _, _ in checked) < 1e-5
    # the older ones by earlier policies, and rho_bar = 1 truncates a share of their weights
    assert min(older for _, older, _ in checked[2:]) > 1e-2
    assert min(above for _, _, above in checked[2:]) > 0.05
    mean = float(model.predict(np.zeros(1, np.float32), deterministic=True)[0][0])
    assert 0.3 < mean < 0.7


def test_a_reloaded_model_trains_again(tmp_path):
    """model.zip holds no replay: a loaded VTracePPO starts an empty one of its saved length and learns."""
    model = VTracePPO("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=64, n_epochs=1, replay_rollouts=3,
                      seed=0, device="cpu", policy_kwargs={"net_arch": [8]})
    model.learn(64)
    model.save(tmp_path / "model.zip")
    loaded = VTracePPO.load(tmp_path / "model.zip", env=gym.make("Pendulum-v1"), device="cpu")
    assert loaded._replay.maxlen == 3 and len(loaded._replay) == 0
    loaded.learn(64 * 2, reset_num_timesteps=False)
    assert len(loaded._replay) == 2 and loaded.num_timesteps == 64 * 3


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
    from monorail_env.agents.train import load_hyperparams

    packaged = load_hyperparams("vtrace", "MonorailLine-v1")
    reported = load_hyperparams("vtrace", "MonorailLine-v1", str(ABLATION / "vtrace_line.yml"))
    assert packaged == reported


def test_composite_recipe_trains_in_ppo_defaults_own_loop():
    """experiments/learning_ablation/vtrace_line_composite.yml starts from ppo:default's folder and
    trains in its loop: its per_car (law, gains, roll term, gate) and env_kwargs are that folder's
    env_kwargs.json, key for key, and its learner is vtrace_line.yml's. vtrace_line_chain.yml is the
    same recipe from another start."""
    from monorail_env.agents.train import load_hyperparams, policy_folder

    composite = load_hyperparams("vtrace", "MonorailLine-v1", str(ABLATION / "vtrace_line_composite.yml"))
    chain = load_hyperparams("vtrace", "MonorailLine-v1", str(ABLATION / "vtrace_line_chain.yml"))
    assert chain["init_from"] == "runs/curves/vtrace300_s0"
    assert {k: v for k, v in chain.items() if k != "init_from"} == {
        k: v for k, v in composite.items() if k != "init_from"}
    start = REPO / composite["init_from"]
    assert start.resolve() == policy_folder("ppo", "default").resolve()
    record = json.loads((start / "env_kwargs.json").read_text())
    assert composite["per_car"] == record["per_car"]
    assert composite["env_kwargs"] == record["env_kwargs"]
    learner = load_hyperparams("vtrace", "MonorailLine-v1", str(ABLATION / "vtrace_line.yml"))
    for key in ("per_car", "env_kwargs", "init_from", "n_timesteps"):
        learner.pop(key, None)
        composite.pop(key, None)
    assert composite == learner
