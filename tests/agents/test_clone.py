"""The demonstration start (agents/clone.py): an off-policy actor cloned from a teacher, held while
its critic learns, and the ``clone_from`` entry's checks."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import yaml

import monorail_env  # noqa: F401
from monorail_env.agents.clone import actor_hold_callback, clone_options, fit_actor

GOOD = {"run": "somewhere", "steps": 10, "epochs": 2, "log_std": -2.0, "hold_steps": 0}


@pytest.mark.parametrize(("change", "message"), [
    ({"steps": 0}, "clone_from.steps = 0"),
    ({"epochs": 1.5}, "clone_from.epochs = 1.5"),
    ({"hold_steps": -1}, "clone_from.hold_steps = -1"),
    ({"log_std": 3.0}, "clone_from.log_std = 3.0"),
    ({"log_std": float("nan")}, "clone_from.log_std = nan"),
    ({"bc_alpha": 0.0}, "clone_from.bc_alpha = 0.0"),
    ({"bc_alpha": "big"}, "clone_from.bc_alpha = 'big'"),
    ({"run": 5}, "clone_from.run = 5"),
])
def test_clone_options_name_the_bad_key_and_what_is_allowed(change, message):
    assert clone_options(dict(GOOD)) == GOOD
    with pytest.raises(ValueError, match=message):
        clone_options({**GOOD, **change})
    assert clone_options({**GOOD, "bc_alpha": 2.5})["bc_alpha"] == 2.5
    for wrong in ({k: v for k, v in GOOD.items() if k != "hold_steps"}, {**GOOD, "alpha": 1.0}):
        with pytest.raises(ValueError, match="expected a mapping with the keys"):
            clone_options(wrong)


def test_fit_actor_reproduces_a_state_dependent_teacher_on_unseen_observations():
    """The cloned actor's deterministic action follows a nonlinear teacher (independent of SB3: a
    tanh of a fixed linear map) on observations it was not fitted on, far closer than the best
    constant action does; its log std is then the set value for every observation."""
    import torch
    from stable_baselines3 import SAC

    rng = np.random.default_rng(0)
    weights = rng.normal(size=(3, 1))
    def teacher(obs):
        return 1.8 * np.tanh(obs @ weights)  # Pendulum's torque lies in [-2, 2]
    train_obs = rng.normal(size=(4000, 3)).astype(np.float32)
    test_obs = rng.normal(size=(500, 3)).astype(np.float32)
    model = SAC("MlpPolicy", "Pendulum-v1", seed=0, device="cpu")
    error = fit_actor(model, train_obs, teacher(train_obs), epochs=30, log_std=-3.0)
    predicted = model.predict(test_obs, deterministic=True)[0]
    truth = teacher(test_obs)
    assert error < 0.01
    assert np.mean((predicted - truth) ** 2) < 0.05 * np.var(truth)
    with torch.no_grad():
        _, log_std, _ = model.actor.get_action_dist_params(torch.as_tensor(test_obs))
    np.testing.assert_allclose(log_std.numpy(), -3.0)
    with pytest.raises(ValueError, match="4000 observations against 3 actions"):
        fit_actor(model, train_obs, teacher(train_obs)[:3], epochs=1, log_std=-3.0)


@pytest.mark.parametrize("hold", [True, False])
def test_the_held_actor_waits_while_the_critic_learns(hold):
    """With the hold longer than the run the actor's weights end as they started while the critic's
    change; without it both change (the callback, not SAC's warm-up, is what holds the actor)."""
    import torch
    from stable_baselines3 import SAC

    model = SAC("MlpPolicy", "Pendulum-v1", seed=0, device="cpu", learning_starts=50, batch_size=32)
    actor0 = [p.detach().clone() for p in model.actor.parameters()]
    critic0 = [p.detach().clone() for p in model.critic.parameters()]
    model.learn(200, callback=actor_hold_callback(10_000 if hold else 0))
    def moved(before, module):
        return any(not torch.equal(a, b) for a, b in zip(before, module.parameters(), strict=True))
    assert moved(critic0, model.critic)
    assert moved(actor0, model.actor) is not hold
    # the optimiser's own step is given back when training ends
    assert "step" not in model.actor.optimizer.__dict__


@pytest.mark.parametrize("algo", ["sac", "tqc"])
def test_the_behaviour_cloning_term_keeps_the_actor_near_its_teacher(algo):
    """With ``bc_alpha`` the free actor's updates carry the TD3+BC-form term: after the same SAC (or
    TQC: its critics return quantiles) updates its actions stay nearer the teacher's than without
    the term (same seeds, same critic start)."""
    import sb3_contrib
    from stable_baselines3 import SAC

    cls, own = (SAC, {}) if algo == "sac" else (sb3_contrib.TQC, {"policy_kwargs": {"n_quantiles": 5}})
    obs = np.random.default_rng(2).uniform(-1, 1, size=(1000, 3)).astype(np.float32)
    teacher = SAC("MlpPolicy", "Pendulum-v1", seed=5, device="cpu")
    taught = teacher.predict(obs, deterministic=True)[0]
    distances = {}
    for alpha in (None, 0.01):
        model = cls("MlpPolicy", "Pendulum-v1", seed=0, device="cpu", learning_starts=50, batch_size=64,
                    learning_rate=3e-3, **own)
        fit_actor(model, obs, taught, epochs=20, log_std=-2.0)
        model.learn(150, callback=actor_hold_callback(0, teacher, alpha))
        distances[alpha] = float(np.mean((model.predict(obs, deterministic=True)[0] - taught) ** 2))
    assert distances[0.01] < 0.5 * distances[None]
    assert "step" not in model.actor.optimizer.__dict__


def test_the_hold_ends_at_its_step_count():
    """The actor's weights stay as they were until SB3's step ``until`` and move after it (the hold
    counts SB3's timesteps from 0, learning_starts included, not the critic's updates)."""
    import torch
    from stable_baselines3 import SAC
    from stable_baselines3.common.callbacks import BaseCallback

    until = 120
    snapshots = {}

    class Snapshot(BaseCallback):
        def _on_step(self):
            if self.model.num_timesteps in (until - 1, until + 40):
                snapshots[self.model.num_timesteps] = [p.detach().clone() for p in self.model.actor.parameters()]
            return True

    model = SAC("MlpPolicy", "Pendulum-v1", seed=0, device="cpu", learning_starts=50, batch_size=32)
    start = [p.detach().clone() for p in model.actor.parameters()]
    model.learn(until + 41, callback=[actor_hold_callback(until), Snapshot()])
    assert all(torch.equal(a, b) for a, b in zip(start, snapshots[until - 1], strict=True))
    assert any(not torch.equal(a, b) for a, b in zip(start, snapshots[until + 40], strict=True))


def test_a_teacher_that_does_not_fit_is_refused_by_name(tmp_path):
    """``start_from_demonstration`` refuses a teacher whose action bounds differ (same shapes), one
    without normalised observations, and ``_load_teacher`` a folder without its records."""
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from monorail_env.agents.clone import start_from_demonstration
    from monorail_env.agents.train import _load_teacher

    env = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]))
    stats = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), training=False)
    student = SAC("MlpPolicy", env, seed=0, device="cpu")
    spec = {**GOOD, "run": "teacher"}
    rescaled = DummyVecEnv([lambda: gym.wrappers.RescaleAction(gym.make("Pendulum-v1"), -1.0, 1.0)])
    with pytest.raises(ValueError, match="clone_from.run = 'teacher': its spaces"):
        start_from_demonstration(student, env, PPO("MlpPolicy", rescaled, device="cpu"), stats, spec)
    raw = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), norm_obs=False)
    for missing in (raw, None):
        with pytest.raises(ValueError, match="must both normalise observations"):
            start_from_demonstration(student, env, PPO("MlpPolicy", env, device="cpu"), missing, spec)
    folder = tmp_path / "bare"
    folder.mkdir()
    PPO("MlpPolicy", env, device="cpu").save(folder / "model.zip")
    with pytest.raises(ValueError, match="has no train_info.json"):
        _load_teacher(str(folder), "Pendulum-v1")
    (folder / "env_kwargs.json").write_text(json.dumps({"env_id": "Pendulum-v1"}))
    (folder / "train_info.json").write_text(json.dumps({}))
    with pytest.raises(ValueError, match="names algo None"):
        _load_teacher(str(folder), "Pendulum-v1")


def _teacher_run(folder, seed=0):
    """A finished PPO run folder on the single car (model, observation statistics, records) whose
    action depends strongly on the observation (its action layer scaled up from SB3's small init)."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    kwargs = {"episode_duration": 1.0}
    env = VecNormalize(DummyVecEnv([lambda: gym.make("monorail_env:MonorailSingleCar-v0", **kwargs)]),
                       norm_reward=False)
    env.seed(seed)
    obs = env.reset()
    for _ in range(200):  # real observation statistics
        obs, *_ = env.step(np.zeros((1, *env.action_space.shape), dtype=np.float32))
    model = PPO("MlpPolicy", env, seed=seed, device="cpu", n_steps=64, batch_size=64)
    with torch.no_grad():
        model.policy.action_net.weight.mul_(100.0)
    folder.mkdir()
    model.save(folder / "model.zip")
    env.save(str(folder / "vecnormalize.pkl"))
    (folder / "train_info.json").write_text(json.dumps({"algo": "ppo"}))
    (folder / "env_kwargs.json").write_text(json.dumps({"env_id": "MonorailSingleCar-v0", "env_kwargs": kwargs,
                                                        "env_wrapper": None, "per_car": False}))
    return folder


@pytest.mark.slow
def test_train_with_clone_from_starts_sac_at_the_teacher(tmp_path):
    """``clone_from`` in a hyperparameter file: the SAC run's saved policy (its actor held for the
    whole short run) acts as the teacher does on a fresh episode, far closer than passive (action
    0) does; train_info records the clone; a run without normalisation, or PPO, is refused by name."""
    from monorail_env.agents.train import SB3Policy, train

    teacher_folder = _teacher_run(tmp_path / "teacher")
    entry = {"n_envs": 1, "n_timesteps": 300, "policy": "MlpPolicy", "learning_starts": 64, "batch_size": 32,
             "buffer_size": 2000, "normalize": "{'norm_obs': True, 'norm_reward': False}",
             "env_kwargs": {"episode_duration": 1.0},
             "clone_from": {"run": str(teacher_folder), "steps": 1000, "epochs": 40, "log_std": -2.0,
                            "hold_steps": 100_000}}
    conf = tmp_path / "sac.yml"
    conf.write_text(yaml.safe_dump({"MonorailSingleCar-v0": entry}))
    out = tmp_path / "sac"
    info = train("sac", "MonorailSingleCar-v0", out, seed=2, conf_file=str(conf), eval_freq=10_000,
                 eval_episodes=1, save_freq=10_000, progress=False)
    assert info["clone_samples"] == 1000 and info["clone_from"] == str(teacher_folder)
    student, teacher = SB3Policy(out), SB3Policy(teacher_folder)
    env = gym.make("monorail_env:MonorailSingleCar-v0", episode_duration=1.0)
    obs, _ = env.reset(seed=99)
    taught, learned, observed = [], [], []
    for _ in range(40):
        action = teacher.predict(obs)[0]
        observed.append(obs)
        taught.append(action)
        learned.append(student.predict(obs)[0])
        obs, *_ = env.step(action)
    taught, learned = np.asarray(taught), np.asarray(learned)
    assert np.mean(taught ** 2) > 0.05  # the teacher does act
    assert np.mean((learned - taught) ** 2) < 0.15 * np.mean(taught ** 2)

    # the same start with the TD3+BC-form term from the first free step: the term's VecNormalize path
    # (the student's statistics for the actor, the teacher's frozen ones for the teacher) keeps it close
    conf.write_text(yaml.safe_dump({"MonorailSingleCar-v0": {
        **entry, "clone_from": {**entry["clone_from"], "hold_steps": 0, "bc_alpha": 0.01}}}))
    train("sac", "MonorailSingleCar-v0", tmp_path / "held", seed=2, conf_file=str(conf), eval_freq=10_000,
          eval_episodes=1, save_freq=10_000, progress=False)
    held = SB3Policy(tmp_path / "held")
    near = np.asarray([held.predict(o)[0] for o in observed])
    assert np.mean((near - taught) ** 2) < 0.15 * np.mean(taught ** 2)

    for change, message in (({"normalize": False}, "needs `normalize`"),
                            ({"actor_init": {"log_std": -2.0}}, "not with actor_init"),
                            ({"init_from": str(teacher_folder)}, "not with actor_init or init_from"),
                            ({"clone_from": {**entry["clone_from"], "run": str(tmp_path / "nowhere")}},
                             "clone_from.run = .*no finished run folder")):
        conf.write_text(yaml.safe_dump({"MonorailSingleCar-v0": {**entry, **change}}))
        with pytest.raises(ValueError, match=message):
            train("sac", "MonorailSingleCar-v0", tmp_path / "refused", conf_file=str(conf), progress=False)
    conf.write_text(yaml.safe_dump({"MonorailSingleCar-v0": entry}))
    with pytest.raises(ValueError, match="clone_from with algo = 'ppo'"):
        train("ppo", "MonorailSingleCar-v0", tmp_path / "refused", conf_file=str(conf), progress=False)
    with pytest.raises(ValueError, match="clone_from with algo = 'crossq'"):
        train("crossq", "MonorailSingleCar-v0", tmp_path / "refused", conf_file=str(conf), progress=False)
    conf.write_text(yaml.safe_dump({"MonorailSingleCar-v1": entry}))
    with pytest.raises(ValueError, match="trained on 'MonorailSingleCar-v0', this run is on 'MonorailSingleCar-v1'"):
        train("sac", "MonorailSingleCar-v1", tmp_path / "refused", conf_file=str(conf), progress=False)
