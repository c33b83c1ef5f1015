"""The advantage-weighted actor (agents/advantage_weighted.py): its entry's checks, and that its loss
moves the actor towards the replayed actions a critic rates higher, to where the critic peaks."""

from __future__ import annotations

import numpy as np
import pytest

from monorail_env.agents.advantage_weighted import advantage_weighted_loss, advantage_weighted_options


def test_options_are_checked_by_name():
    assert advantage_weighted_options({"temperature": 1, "max_weight": 20.0}, "sac") == {
        "temperature": 1.0, "max_weight": 20.0}
    with pytest.raises(ValueError, match="with algo = 'tqc'"):
        advantage_weighted_options({"temperature": 1.0, "max_weight": 20.0}, "tqc")
    with pytest.raises(ValueError, match="expected a mapping"):
        advantage_weighted_options({"temperature": 1.0}, "sac")
    for key, bad in (("temperature", 0.0), ("temperature", float("nan")), ("max_weight", 0.5), ("max_weight", True)):
        spec = {"temperature": 1.0, "max_weight": 20.0, key: bad}
        with pytest.raises(ValueError, match=f"advantage_weighted.{key} = "):
            advantage_weighted_options(spec, "sac")


def test_the_loss_moves_the_actor_to_the_critics_peak_among_the_replayed_actions():
    """A critic Q(s, a) = -(a - 0.5)^2 (every state alike; its peak known in closed form) and replayed
    actions uniform on [-1, 1]: minimising the loss brings the actor's deterministic action from 0
    to within 0.15 of the peak, the distance falling along the way (with the weights' sign flipped
    the actor goes the other way and this fails)."""
    import torch
    from stable_baselines3 import SAC

    from monorail_env.agents.train import initialise_actor_at_zero

    model = SAC("MlpPolicy", "Pendulum-v1", seed=0, device="cpu", policy_kwargs={"net_arch": [16, 16]})
    initialise_actor_at_zero(model, {"log_std": -1.0})
    peak = 0.5

    def critic(obs, act):
        q = -((act - peak) ** 2).sum(dim=1, keepdim=True)
        return q, q + 1.0  # the smaller one is read

    model.critic = critic
    rng = np.random.default_rng(0)
    obs = torch.as_tensor(rng.normal(size=(512, 3)), dtype=torch.float32)
    actions = torch.as_tensor(rng.uniform(-1, 1, size=(512, 1)), dtype=torch.float32)
    optimiser = torch.optim.Adam(model.actor.parameters(), lr=3e-3)
    distance = []
    for _ in range(150):
        optimiser.zero_grad()
        loss, stats = advantage_weighted_loss(model, obs, actions, temperature=1.0, max_weight=20.0)
        loss.backward()
        optimiser.step()
        with torch.no_grad():
            distance.append(float((model.actor(obs, deterministic=True) - peak).abs().mean()))
    assert distance[-1] < 0.15 < distance[10] < distance[0] < 0.5
    assert stats["awac_weight_max"] <= 20.0 and 0.0 < stats["awac_advantage_positive"] < 1.0


def test_the_callback_holds_then_replaces_every_actor_step_and_gives_the_step_back(monkeypatch):
    """On a short SAC run: no actor step before the hold ends (the actor's weights unchanged), then
    every actor step goes through the advantage-weighted loss, and after training the optimiser has
    its own step again."""
    import torch
    from stable_baselines3 import SAC

    from monorail_env.agents import advantage_weighted

    calls = []
    original = advantage_weighted.advantage_weighted_loss

    def counted(*args, **kwargs):
        calls.append(1)
        return original(*args, **kwargs)

    monkeypatch.setattr(advantage_weighted, "advantage_weighted_loss", counted)
    model = SAC("MlpPolicy", "Pendulum-v1", seed=0, device="cpu", learning_starts=50, batch_size=32,
                policy_kwargs={"net_arch": [16, 16]})
    before = [p.detach().clone() for p in model.actor.parameters()]
    held = advantage_weighted.advantage_weighted_callback(1.0, 20.0, hold_until_timesteps=10_000)
    model.learn(total_timesteps=150, callback=held)
    assert not calls
    assert all(torch.equal(a, b) for a, b in zip(before, model.actor.parameters(), strict=True))
    assert "step" not in model.actor.optimizer.__dict__
    free = advantage_weighted.advantage_weighted_callback(1.0, 20.0)
    model.learn(total_timesteps=150, callback=free, reset_num_timesteps=False)
    assert len(calls) == 150  # one actor step per environment step after learning_starts (already past)
    assert not all(torch.equal(a, b) for a, b in zip(before, model.actor.parameters(), strict=True))
    assert "step" not in model.actor.optimizer.__dict__


def test_train_refuses_it_beside_another_change_of_the_actor_or_critic_loss():
    from monorail_env.agents.train import _advantage_weighted_spec

    spec = {"temperature": 1.0, "max_weight": 20.0}
    assert _advantage_weighted_spec("sac", {}, None) is None
    assert _advantage_weighted_spec("sac", {"advantage_weighted": spec}, {"hold_steps": 10}) == spec
    with pytest.raises(ValueError, match="not with clone_from.bc_alpha"):
        _advantage_weighted_spec("sac", {"advantage_weighted": spec}, {"bc_alpha": 2.5})
    with pytest.raises(ValueError, match="not with conservative_critic"):
        _advantage_weighted_spec("sac", {"advantage_weighted": spec, "conservative_critic": {"alpha": 5.0}}, None)
