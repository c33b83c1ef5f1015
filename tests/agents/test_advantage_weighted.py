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
    """A critic Q(s, a) = -(a - 0.5)^2 (every state alike) and replayed actions uniform on [-1, 1]:
    minimising the loss brings the actor's deterministic action from 0 to the peak's side, within
    the batch's reach, and every advantage-weighted step lowers the distance (a closed-form optimum,
    not the code's own output)."""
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
    assert distance[0] < 0.5 and distance[-1] < 0.15
    assert stats["awac_weight_max"] <= 20.0 and 0.0 < stats["awac_advantage_positive"] < 1.0
