"""The conservative critic (agents/conservative.py): its options' errors, that its term moves the
critics' values towards the replayed actions and away from the others, and that the callback adds
it to every critic step of a SAC run and gives the optimiser back."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

from monorail_env.agents.conservative import conservative_critic_callback, conservative_gap, conservative_options


@pytest.mark.parametrize(("spec", "algo", "match"), [
    ({"alpha": 1.0, "actions": 10}, "tqc", r"conservative_critic with algo = 'tqc': for \['sac'\] only"),
    ({"alpha": 1.0}, "sac", "expected a mapping with the keys alpha"),
    ({"alpha": 0.0, "actions": 10}, "sac", r"conservative_critic.alpha = 0.0: must be a finite number > 0"),
    ({"alpha": float("nan"), "actions": 10}, "sac", r"conservative_critic.alpha = nan: must be a finite number > 0"),
    ({"alpha": 1.0, "actions": 0}, "sac", r"conservative_critic.actions = 0: must be an integer >= 1"),
    ({"alpha": 1.0, "actions": 2.5}, "sac", r"conservative_critic.actions = 2.5: must be an integer >= 1"),
])
def test_bad_options_are_named(spec, algo, match):
    with pytest.raises(ValueError, match=match):
        conservative_options(spec, algo)


def test_good_options_pass():
    assert conservative_options({"alpha": 2, "actions": 4}, "sac") == {"alpha": 2.0, "actions": 4}


def _sac(**kwargs):
    from stable_baselines3 import SAC

    return SAC("MlpPolicy", gym.make("Pendulum-v1"), seed=0, device="cpu", learning_starts=50, batch_size=64,
               policy_kwargs={"net_arch": [32, 32]}, **kwargs)


def test_the_term_raises_the_replayed_actions_values_against_the_others():
    """Replayed actions all near +0.8: minimising the term alone must open a gap between the critics'
    value there and their mean value at uniform actions, and lower the term itself."""
    torch.manual_seed(0)
    model = _sac()
    obs = torch.as_tensor(np.random.default_rng(0).normal(size=(256, 3)), dtype=torch.float32)
    data = torch.full((256, 1), 0.8) + 0.02 * torch.randn(256, 1)
    uniform = torch.empty(256, 1).uniform_(-1.0, 1.0)

    def advantage() -> float:
        with torch.no_grad():
            pairs = zip(model.critic(obs, data), model.critic(obs, uniform), strict=True)
            return float(np.mean([(qd - qu).mean() for qd, qu in pairs]))

    before_gap, before = float(conservative_gap(model, obs, data, 8).detach()), advantage()
    optimiser = torch.optim.Adam(model.critic.parameters(), lr=1e-2)
    for _ in range(200):
        optimiser.zero_grad()
        conservative_gap(model, obs, data, 8).backward()
        optimiser.step()
    assert advantage() > before + 1.0
    assert float(conservative_gap(model, obs, data, 8).detach()) < before_gap - 1.0


class _ConstantCritic:
    """Two critics that value every action at ``c`` (per state), and a policy with a fixed log density."""

    def __init__(self, c: torch.Tensor, log_prob: float, dim: int) -> None:
        self.c, self.dim = c, dim
        self.actor = self
        self._log_prob = log_prob

    def critic(self, obs: torch.Tensor, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        n = actions.shape[0] // self.c.shape[0]
        q = self.c.repeat_interleave(n).view(-1, 1)
        return q, q + 1.0

    def action_log_prob(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return torch.zeros(obs.shape[0], self.dim), torch.full((obs.shape[0],), self._log_prob)


def test_the_gap_of_a_critic_blind_to_actions_is_the_log_mean_inverse_density():
    """Q(s, a) = c(s) for every a: each critic's gap is log((2^d + 1 / pi) / 2), independent of c (the
    importance weights are 1 / density: 2^d for the uniform actions, 1 / pi for the policy's)."""
    dim, log_prob = 3, 0.7
    model = _ConstantCritic(torch.tensor([0.3, -2.0, 5.0]), log_prob, dim)
    gap = conservative_gap(model, torch.zeros(3, 4), torch.zeros(3, dim), n_actions=5)
    expected = np.log((2.0 ** dim + np.exp(-log_prob)) / 2.0)
    assert float(gap) == pytest.approx(expected, rel=1e-6)


def test_the_hook_is_on_the_critic_and_adds_its_gradient_before_the_step():
    """With the critic's gradients zeroed, its Adam step moves nothing unless the term's gradient is
    added first; the actor's optimiser is left alone; the critic's own step comes back at the end."""
    model = _sac()
    model.learn(total_timesteps=60)  # a replay buffer with data in it
    model.critic.optimizer.state.clear()  # Adam's moments at 0: a zero gradient moves nothing

    def zero_gradient_step() -> list[torch.Tensor]:
        before = [p.detach().clone() for p in model.critic.parameters()]
        for p in model.critic.parameters():
            p.grad = torch.zeros_like(p)
        model.critic.optimizer.step()
        return before

    before = zero_gradient_step()  # the control: without the hook nothing moves
    assert all(torch.equal(a, b) for a, b in zip(before, model.critic.parameters(), strict=True))
    callback = conservative_critic_callback(alpha=1.0, n_actions=4)
    callback.init_callback(model)
    callback.on_training_start(locals(), globals())
    assert "step" in model.critic.optimizer.__dict__ and "step" not in model.actor.optimizer.__dict__
    model.critic.optimizer.state.clear()
    before = zero_gradient_step()
    assert callback.steps == 1
    assert any(not torch.equal(a, b) for a, b in zip(before, model.critic.parameters(), strict=True))
    callback.on_training_end()
    assert "step" not in model.critic.optimizer.__dict__


def test_the_callback_adds_the_term_to_every_critic_step_and_gives_the_step_back():
    model = _sac(train_freq=1, gradient_steps=2)
    callback = conservative_critic_callback(alpha=1.0, n_actions=4)
    model.learn(total_timesteps=80, callback=callback)
    assert callback.steps == 2 * (80 - 50)  # two gradient steps per env step after learning_starts
    assert "step" not in model.critic.optimizer.__dict__  # the class's own step again


def test_train_refuses_a_bad_entry_before_any_env_is_made(tmp_path):
    import yaml

    from monorail_env.agents.train import train

    conf = tmp_path / "conf.yml"
    for algo, spec, message in (("sac", {"alpha": -1.0, "actions": 10}, "conservative_critic.alpha = -1.0"),
                                ("tqc", {"alpha": 1.0, "actions": 10}, "conservative_critic with algo = 'tqc'")):
        conf.write_text(yaml.safe_dump({"MonorailSingleCar-v0": {"n_timesteps": 10, "conservative_critic": spec}}))
        with pytest.raises(ValueError, match=message):
            train(algo, "MonorailSingleCar-v0", tmp_path / "refused", conf_file=str(conf), progress=False)
        assert not (tmp_path / "refused").exists()
