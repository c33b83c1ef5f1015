"""The training loop: a few thousand PPO steps, saved, reloaded, and run on the env."""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import monorail_env  # noqa: F401
from monorail_env.agents.train import (
    SB3Policy,
    _safe_eval,
    env_kwargs_for_vec_env,
    load_hyperparams,
    resolve_vec_env,
    tensorboard_log,
    train,
    training_env_kwargs,
)

#: The shipped per-car PPO (found by path from the repository root, as the docs say).
PRETRAINED_PPO = Path(__file__).resolve().parents[2] / "agents" / "pretrained" / "ppo_per_car_MonorailTrain-v1"


@pytest.mark.slow
def test_ppo_trains_saves_and_reloads(tmp_path):
    out = tmp_path / "ppo"
    info = train("ppo", "MonorailSingleCar-v0", out, timesteps=2048, seed=3, n_envs=1, eval_freq=1024,
                 eval_episodes=1, save_freq=1024, progress=False,
                 extra_env_kwargs={"episode_duration": 2.0})
    for name in ("model.zip", "vecnormalize.pkl", "env_kwargs.json", "train_info.json", "evaluations.npz"):
        assert (out / name).is_file(), name
    assert info["timesteps"] == 2048 and info["wall_time_s"] > 0
    assert info["training_info_level"] == "minimal"  # the learning envs; the record keeps the user's kwargs
    record = json.loads((out / "env_kwargs.json").read_text())
    policy = SB3Policy(out)
    env = gym.make(f"monorail_env:{record['env_id']}", **record["env_kwargs"], max_episode_steps=200)
    obs, _ = env.reset(seed=123)
    for _ in range(5):
        action, _ = policy.predict(obs)
        assert env.action_space.contains(action.astype(np.float32))
        obs, *_ = env.step(action)
    # reloading gives the same deterministic actions
    again = SB3Policy(out)
    np.testing.assert_allclose(again.predict(obs)[0], policy.predict(obs)[0])
    env.close()


def test_the_learning_envs_build_the_minimal_info_unless_the_run_reads_more():
    kwargs = {"episode_duration": 2.0}
    assert training_env_kwargs(kwargs, per_car=False, lagrangian=False) == {**kwargs, "info_level": "minimal"}
    assert kwargs == {"episode_duration": 2.0}  # the caller's dict (saved with the run) is left alone
    for per_car, lagrangian in ((True, False), ({"comfort_point_power": 4}, False), (False, True)):
        assert training_env_kwargs(kwargs, per_car, lagrangian) == kwargs  # these read the full info
    assert training_env_kwargs({"info_level": "full"}, False, False) == {"info_level": "full"}  # the user's word
    env = gym.make("monorail_env:MonorailSingleCar-v1", **training_env_kwargs(kwargs, False, False))
    env.reset(seed=0)
    _, _, _, _, info = env.step(env.action_space.sample())
    assert "realised_damper_force" not in info and "d2" not in info
    assert "reward_comfort_vertical" in info and "time_s" in info
    env.close()


def test_envs_in_processes_step_their_twin_in_turn_unless_told():
    kwargs = {"n_cars": 2}
    assert env_kwargs_for_vec_env(kwargs, "subproc") == {"n_cars": 2, "twin_thread": False}
    assert env_kwargs_for_vec_env({"twin_thread": True}, "subproc") == {"twin_thread": True}
    for vec_env in ("dummy", "threaded"):  # in one process the env (or the threaded stepper) decides
        assert env_kwargs_for_vec_env(kwargs, vec_env) == kwargs
    assert kwargs == {"n_cars": 2}


def test_auto_steps_two_envs_or_more_on_threads_where_there_are_two_cores():
    assert resolve_vec_env("auto", 4, cpu_count=2) == "threaded"
    assert resolve_vec_env("auto", 1, cpu_count=16) == "dummy"  # one env: nothing to overlap
    assert resolve_vec_env("auto", 4, cpu_count=1) == "dummy"  # one core: threads only take turns
    for name in ("dummy", "threaded", "subproc"):
        assert resolve_vec_env(name, 4, cpu_count=1) == name
    with pytest.raises(ValueError, match=r"vec_env = 'threads': allowed values are \['auto'"):
        resolve_vec_env("threads", 4)


def test_training_on_threads_learns_what_training_in_turn_does(tmp_path):
    """``monorail train``'s default steps its envs on threads where it can: the same learning, bit for
    bit, as DummyVecEnv (the same rollouts, so the same updates)."""
    import yaml
    from stable_baselines3 import PPO

    conf = tmp_path / "ppo.yml"
    conf.write_text(yaml.safe_dump({"MonorailSingleCar-v1": {
        "env_kwargs": {"episode_duration": 0.5}, "n_envs": 2, "policy": "MlpPolicy", "n_steps": 32,
        "batch_size": 32, "n_epochs": 2}}))
    params = {}
    for vec_env in ("dummy", "threaded"):
        out = tmp_path / vec_env
        info = train("ppo", "MonorailSingleCar-v1", out, conf_file=str(conf), timesteps=192, seed=1, eval_freq=10**6,
                     eval_episodes=1, save_freq=10**6, progress=False, vec_env=vec_env)
        assert info["vec_env"] == vec_env
        params[vec_env] = PPO.load(out / "model.zip", device="cpu").policy.state_dict()
    assert list(params["dummy"]) == list(params["threaded"])
    for key, value in params["dummy"].items():
        np.testing.assert_array_equal(value.numpy(), params["threaded"][key].numpy(), err_msg=key)
    assert not np.array_equal(params["dummy"]["action_net.weight"].numpy(), 0.0)


def test_zoo_entries_load_and_strings_are_evaluated_safely():
    hp = load_hyperparams("ppo", "MonorailTrain-v0")
    assert hp["policy_kwargs"]["net_arch"]["pi"] == [128, 128]
    assert load_hyperparams("sac", "MonorailTrain-v0")["n_envs"] == 1
    with pytest.raises(ValueError, match="only literals"):
        _safe_eval("__import__('os').system('true')")
    with pytest.raises(ValueError, match="no entry"):
        load_hyperparams("ppo", "CartPole-v1")


def test_tensorboard_logs_only_where_tensorboard_is_installed(tmp_path, monkeypatch, caplog):
    assert tensorboard_log(tmp_path / "tb") == str(tmp_path / "tb")  # the dev install has it
    monkeypatch.setitem(sys.modules, "tensorboard", None)  # as without the tensorboard extra
    with caplog.at_level(logging.WARNING, logger="monorail_env"):
        assert tensorboard_log(tmp_path / "tb") is None
    assert any("monorail-env[tensorboard]" in r.getMessage() for r in caplog.records)


def test_the_shipped_per_car_ppo_needs_its_env_kwargs_and_says_so():
    from monorail_env.envs.settings import without_passive_twin

    policy = SB3Policy(PRETRAINED_PPO)
    with pytest.raises(ValueError, match="make the env with the policy's env_kwargs"):
        policy.bind(gym.make("monorail_env:MonorailTrain-v1"))  # without the stabilizing-imbalance channels
    env = gym.make("monorail_env:MonorailTrain-v1", episode_duration=0.05, **without_passive_twin(policy.env_kwargs))
    policy.bind(env)
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs)
    assert action.shape == env.action_space.shape and np.all(np.abs(action) <= 1.0)


def test_init_from_takes_the_runs_weights_and_observation_statistics(tmp_path):
    """``init_from`` (fine-tuning): a fresh model takes the named run's policy weights exactly and its
    VecNormalize observation statistics; the reward statistics start afresh; a folder without a
    model, or a model of other spaces, is refused by name."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    from monorail_env.agents.train import _initialise_from

    def venv(env_id: str = "Pendulum-v1"):
        return VecNormalize(make_vec_env(env_id, n_envs=1, seed=0))

    source_env = venv()
    source = PPO("MlpPolicy", source_env, seed=1, n_steps=64, batch_size=64, device="cpu")
    source_env.obs_rms.mean[:] = [0.3, -0.2, 1.5]
    source_env.ret_rms.var = np.array(7.0)
    run = tmp_path / "run"
    run.mkdir()
    source.save(run / "model.zip")
    source_env.save(str(run / "vecnormalize.pkl"))
    target_env = venv()
    target = PPO("MlpPolicy", target_env, seed=2, n_steps=64, batch_size=64, device="cpu")
    assert any((a != b).any() for a, b in zip(source.policy.state_dict().values(),
                                                target.policy.state_dict().values(), strict=True))
    _initialise_from(target, target_env, str(run))
    for a, b in zip(source.policy.state_dict().values(), target.policy.state_dict().values(), strict=True):
        np.testing.assert_array_equal(a.numpy(), b.numpy())
    np.testing.assert_array_equal(target_env.obs_rms.mean, [0.3, -0.2, 1.5])
    assert float(target_env.ret_rms.var) == 1.0
    with pytest.raises(ValueError, match="init_from = 'nowhere': no run folder"):
        _initialise_from(target, target_env, "nowhere")
    other_env = venv("MountainCarContinuous-v0")
    other = PPO("MlpPolicy", other_env, n_steps=64, batch_size=64, device="cpu")
    with pytest.raises(ValueError, match="does not fit"):
        _initialise_from(other, other_env, str(run))


def test_actor_init_starts_sac_at_action_zero_with_the_set_spread():
    """``actor_init`` (SAC): the untrained actor's deterministic action is 0 for any observation (on
    the v1 ids the passive damper) and its log std is the set value; bad values and an algorithm
    without SAC's layers are refused by name."""
    import torch
    from stable_baselines3 import PPO, SAC

    from monorail_env.agents.train import initialise_actor_at_zero

    model = SAC("MlpPolicy", "Pendulum-v1", seed=0, device="cpu")
    obs = np.random.default_rng(0).normal(size=(16, 3)).astype(np.float32)
    assert np.abs(model.predict(obs, deterministic=True)[0]).max() > 1e-3  # SB3's random start
    initialise_actor_at_zero(model, {"log_std": -2.0})
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], 0.0)
    with torch.no_grad():
        _, log_std, _ = model.actor.get_action_dist_params(torch.as_tensor(obs))
    np.testing.assert_allclose(log_std.numpy(), -2.0)
    with pytest.raises(ValueError, match="actor_init.log_std = 5.0"):
        initialise_actor_at_zero(model, {"log_std": 5.0})
    with pytest.raises(ValueError, match="expected a mapping"):
        initialise_actor_at_zero(model, -2.0)
    with pytest.raises(ValueError, match="only SAC"):
        initialise_actor_at_zero(PPO("MlpPolicy", "Pendulum-v1", device="cpu"), {"log_std": -2.0})
    with pytest.raises(ValueError, match="non-gSDE"):  # its mean is a Sequential too, but it is no TD3
        initialise_actor_at_zero(SAC("MlpPolicy", "Pendulum-v1", device="cpu", use_sde=True), {"log_std": -2.0})



@pytest.mark.parametrize("algo", ["tqc", "crossq"])
def test_actor_init_starts_tqc_and_crossq_at_action_zero(algo):
    """TQC's and CrossQ's (non-gSDE) actors have SAC's mean and log-std layers: ``actor_init`` starts
    both at action 0 with the set spread."""
    import sb3_contrib
    import torch

    from monorail_env.agents.train import initialise_actor_at_zero

    kwargs = {"n_quantiles": 5} if algo == "tqc" else {"net_arch": [16, 16]}
    model = (sb3_contrib.TQC if algo == "tqc" else sb3_contrib.CrossQ)("MlpPolicy", "Pendulum-v1", seed=0,
                                                                       device="cpu", policy_kwargs=kwargs)
    obs = np.random.default_rng(1).normal(size=(8, 3)).astype(np.float32)
    assert np.abs(model.predict(obs, deterministic=True)[0]).max() > 1e-3
    initialise_actor_at_zero(model, {"log_std": -2.0})
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], 0.0)
    model.actor.set_training_mode(False)
    with torch.no_grad():
        _, log_std, _ = model.actor.get_action_dist_params(torch.as_tensor(obs))
    np.testing.assert_allclose(log_std.numpy(), -2.0)


def test_actor_init_starts_td3_and_its_target_at_action_zero():
    """TD3's deterministic actor: ``actor_init: {}`` zeroes the layer before its tanh, in the actor and
    its target (the critic's targets read the target actor), so every observation gets action 0; a
    SAC-style spread is refused, since TD3's spread is its exploration noise."""
    from stable_baselines3 import TD3

    from monorail_env.agents.train import initialise_actor_at_zero

    model = TD3("MlpPolicy", "Pendulum-v1", seed=0, device="cpu", policy_kwargs={"net_arch": [16, 16]})
    obs = np.random.default_rng(2).normal(size=(8, 3)).astype(np.float32)
    assert np.abs(model.predict(obs, deterministic=True)[0]).max() > 1e-3
    with pytest.raises(ValueError, match="takes the empty mapping"):
        initialise_actor_at_zero(model, {"log_std": -2.0})
    initialise_actor_at_zero(model, {})
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], 0.0)
    import torch

    with torch.no_grad():
        np.testing.assert_array_equal(model.actor_target(torch.as_tensor(obs)).numpy(), 0.0)


def test_action_noise_from_the_zoo_keys_for_td3_only():
    """``noise_type`` / ``noise_std`` give TD3 SB3's noise with that spread on every action; they are
    refused for a stochastic actor, a TD3 without them, an unknown kind and a spread outside (0, 1]."""
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    from monorail_env.agents.train import action_noise, algorithm_kwargs

    noise = action_noise("td3", {"noise_type": "normal", "noise_std": 0.2}, 6)
    assert isinstance(noise, NormalActionNoise)
    np.testing.assert_array_equal(noise._sigma, np.full(6, 0.2))
    samples = np.array([noise() for _ in range(4000)])
    np.testing.assert_allclose(samples.std(axis=0), 0.2, rtol=0.06)
    assert isinstance(action_noise("td3", {"noise_type": "ornstein-uhlenbeck", "noise_std": 0.1}, 2),
                      OrnsteinUhlenbeckActionNoise)
    kwargs = algorithm_kwargs("td3", {"noise_type": "normal", "noise_std": 0.2, "gamma": 0.9, "n_envs": 4}, 6)
    assert set(kwargs) == {"gamma", "action_noise"}
    assert action_noise("sac", {"gamma": 0.9}, 6) is None
    with pytest.raises(ValueError, match="noise_type / noise_std with algo = 'sac'"):
        action_noise("sac", {"noise_std": 0.2}, 6)
    with pytest.raises(ValueError, match="noise_type = None"):
        action_noise("td3", {}, 6)
    with pytest.raises(ValueError, match="noise_type = 'pink'"):
        action_noise("td3", {"noise_type": "pink", "noise_std": 0.2}, 6)
    for bad in (0.0, 1.5, float("nan"), "0.2", True):
        with pytest.raises(ValueError, match="noise_std = "):
            action_noise("td3", {"noise_type": "normal", "noise_std": bad}, 6)


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["tqc", "crossq", "td3"])
def test_off_policy_trains_saves_its_buffer_and_reloads(tmp_path, algo):
    """``--algo tqc`` and ``--algo crossq`` (sb3-contrib) and ``--algo td3`` (started at action 0,
    exploring by its noise): a short run writes the replay buffer beside each checkpoint, and
    ``SB3Policy`` reloads it as that algorithm whose deterministic actions repeat."""
    import sb3_contrib
    import yaml
    from stable_baselines3 import TD3

    own = {"tqc": {"top_quantiles_to_drop_per_net": 2, "policy_kwargs": "dict(net_arch=[16, 16], n_quantiles=5)",
                   "actor_init": {"log_std": -2.0}},
           "crossq": {"policy_delay": 2, "policy_kwargs": "dict(net_arch=[16, 16])", "actor_init": {"log_std": -2.0}},
           "td3": {"policy_kwargs": "dict(net_arch=[16, 16])", "actor_init": {}, "noise_type": "normal",
                   "noise_std": 0.2}}[algo]
    conf = tmp_path / f"{algo}.yml"
    conf.write_text(yaml.safe_dump({"MonorailSingleCar-v0": {
        "n_envs": 1, "n_timesteps": 256, "policy": "MlpPolicy", "learning_starts": 64, "batch_size": 32,
        "buffer_size": 1000, **own}}))
    out = tmp_path / algo
    info = train(algo, "MonorailSingleCar-v0", out, seed=1, conf_file=str(conf), eval_freq=128, eval_episodes=1,
                 save_freq=128, progress=False, extra_env_kwargs={"episode_duration": 1.0})
    assert info["algo"] == algo and info["timesteps"] == 256
    assert list((out / "checkpoints").glob("*replay_buffer*"))
    policy = SB3Policy(out)
    assert isinstance(policy.model, {"tqc": sb3_contrib.TQC, "crossq": sb3_contrib.CrossQ, "td3": TD3}[algo])
    record = json.loads((out / "env_kwargs.json").read_text())
    env = gym.make(f"monorail_env:{record['env_id']}", **record["env_kwargs"])
    obs, _ = env.reset(seed=123)
    action = policy.predict(obs)[0]
    assert env.action_space.contains(action.astype(np.float32))
    np.testing.assert_array_equal(action, SB3Policy(out).predict(obs)[0])
