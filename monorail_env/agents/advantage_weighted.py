"""An advantage-weighted actor for SAC: the actor fits the replayed actions its critic rates above
the actor's own, instead of climbing the critic's gradient (AWAC, Nair et al. 2020; CRR, Wang et
al. 2020).

Why: every SAC and TQC run here, from scratch or from a demonstration, sent its actor to actions
its critic had not learned from, where the critic rated them above the realised return, and the ride
fell (docs/control_operating_range.md, "What the critic says when the clone is freed"). SAC's actor
loss differentiates the critic at the actor's own action, wherever that is; this one only weighs
actions in the replay buffer, so the actor moves towards actions that were tried and rated higher,
and never further than the behaviour policy's spread takes it.

The hyperparameter file's entry::

    advantage_weighted: {temperature: 1.0, max_weight: 20.0}

Each actor step of SAC is replaced (its gradient dropped before the optimiser steps) by the
gradient of

    - mean_i [ w_i log pi(a_i | s_i) ],   w_i = min(exp(A_i / (temperature * std(A))), max_weight),
    A_i = Q(s_i, a_i) - Q(s_i, mu(s_i))

on a fresh replay batch: ``a_i`` the replayed action, ``mu`` the actor's deterministic action, Q the
smaller of SAC's twin critics, the advantages scaled by their spread over the batch (so that the
temperature does not depend on the reward's units; AWR normalises alike). The critic and its target
train as in SAC. SAC's entropy coefficient still trains and still scales the entropy bonus in the
critic's target, but it no longer reaches the actor: SAC's actor loss was its only path there. The
actor's spread is fitted by the weighted likelihood alone, so ``target_entropy`` does not set it (on
the line task the spread before the tanh widened from 0.25 to a median 0.83 by 100 k steps while the
coefficient fell to 1e-4; docs/control_operating_range.md). rlkit's AWAC keeps an entropy term in
the actor's loss; this one does not.
"""

from __future__ import annotations

import math
from typing import Any, cast

from .clone import hook_optimiser_step

#: The keys of an ``advantage_weighted`` entry and what each must be.
ADVANTAGE_WEIGHTED_KEYS = {"temperature": "a finite number > 0 (the advantage's scale, in its batch spreads)",
                           "max_weight": "a finite number >= 1 (the largest weight of one sample; AWR: 20)"}
#: The algorithms whose actor it replaces: a squashed Gaussian actor with SB3's ``get_action_dist_params``.
ADVANTAGE_WEIGHTED_ALGOS = ("sac",)
#: Replayed actions are clipped to +-(1 - this) before the tanh's inverse (a log-probability at +-1 is -inf).
ACTION_EDGE = 1e-6
#: The advantages' spread is floored here (a batch whose advantages are all 0 weighs every sample 1).
MIN_ADVANTAGE_SPREAD = 1e-8


def advantage_weighted_options(spec: Any, algo: str) -> dict[str, float]:
    """The checked ``advantage_weighted`` entry, or a clear error naming the key and its value."""
    if algo not in ADVANTAGE_WEIGHTED_ALGOS:
        raise ValueError(f"advantage_weighted with algo = {algo!r}: for {list(ADVANTAGE_WEIGHTED_ALGOS)} only")
    if not isinstance(spec, dict) or set(spec) != set(ADVANTAGE_WEIGHTED_KEYS):
        raise ValueError(f"advantage_weighted = {spec!r}: expected a mapping with the keys "
                         f"{ADVANTAGE_WEIGHTED_KEYS}")
    out = {}
    for key, low in (("temperature", 0.0), ("max_weight", 1.0)):
        value = spec[key]
        ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
        if not ok or value < low or (key == "temperature" and value == low):
            raise ValueError(f"advantage_weighted.{key} = {value!r}: must be {ADVANTAGE_WEIGHTED_KEYS[key]}")
        out[key] = float(value)
    return out


def advantage_weighted_loss(model: Any, observations: Any, actions: Any, temperature: float,
                            max_weight: float) -> tuple[Any, dict[str, float]]:
    """The advantage-weighted log-likelihood loss of SAC ``model``'s actor on a batch (observations
    as the actor reads them, actions on the policy's [-1, 1] scale), and its statistics."""
    import torch

    actor = model.actor
    with torch.no_grad():
        q_data = torch.min(torch.cat(model.critic(observations, actions), dim=1), dim=1).values
        q_mean = torch.min(torch.cat(model.critic(observations, actor(observations, deterministic=True)), dim=1),
                           dim=1).values
        advantage = q_data - q_mean
        spread = advantage.std().clamp_min(MIN_ADVANTAGE_SPREAD)
        weight = torch.exp(advantage / (temperature * spread)).clamp(max=max_weight)
    mean, log_std, kwargs = actor.get_action_dist_params(observations)
    dist = actor.action_dist.proba_distribution(mean, log_std, **kwargs)
    log_prob = dist.log_prob(actions.clamp(-1.0 + ACTION_EDGE, 1.0 - ACTION_EDGE))
    loss = -(weight * log_prob).mean()
    stats = {"awac_loss": float(loss.detach()), "awac_weight_max": float(weight.max()),
             "awac_advantage_positive": float((advantage > 0).float().mean())}
    return loss, stats


def advantage_weighted_callback(temperature: float, max_weight: float, hold_until_timesteps: int = 0) -> Any:
    """An SB3 callback that replaces each SAC actor step by the advantage-weighted one (module docstring).
    It hooks the actor's optimiser (``clone.hook_optimiser_step``): SAC's own gradient is dropped, the
    loss above is differentiated on a fresh replay batch, then the optimiser steps. Until SB3 has
    counted ``hold_until_timesteps`` (a ``clone_from`` hold, in sub-env steps) the actor's steps are
    skipped, as ``clone.actor_hold_callback`` skips them: one hook does both, so none has to be
    undone in order."""
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    class AdvantageWeightedActor(BaseCallback):
        def _on_training_start(self) -> None:
            self._undo = hook_optimiser_step(cast(Any, self.model).actor.optimizer, self._replace_gradient)

        def _replace_gradient(self) -> bool:
            model = cast(Any, self.model)
            if model.num_timesteps < hold_until_timesteps:
                return False
            model.actor.optimizer.zero_grad()
            batch = model.replay_buffer.sample(model.batch_size, env=model._vec_normalize_env)
            loss, stats = advantage_weighted_loss(model, batch.observations, batch.actions, temperature, max_weight)
            if not torch.isfinite(loss):
                raise RuntimeError(f"advantage_weighted: a non-finite actor loss ({float(loss.detach())}) at "
                                   f"{model.num_timesteps} steps")
            loss.backward()
            for key, value in stats.items():
                self.logger.record(f"train/{key}", value)
            return True

        def _on_training_end(self) -> None:
            self._undo()

        def _on_step(self) -> bool:
            return True

    return AdvantageWeightedActor()


__all__ = ["ACTION_EDGE", "ADVANTAGE_WEIGHTED_ALGOS", "ADVANTAGE_WEIGHTED_KEYS", "advantage_weighted_callback",
           "advantage_weighted_loss", "advantage_weighted_options"]
