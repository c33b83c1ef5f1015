"""A conservative critic for SAC (CQL, Kumar et al. 2020): a term in every critic step that lowers
the critics' values at actions away from the replayed ones and raises them at the replayed ones.

Why: freed from its demonstration, the SAC composite's cloned actor leaves the band of actions its
critic learned from, to actions the critic over-rates (``experiments/critic_bias.py``: the critic
sits above the realised value within two checkpoints of every freed run), and its ride gets worse.
CQL's term, ``alpha (log sum_a' exp Q(s, a') - Q(s, a_data))`` averaged over a replay batch and the
critics, is what offline-to-online RL adds against exactly that over-estimation. The sum over a'
is estimated as in CQL(H): ``actions`` uniform actions on [-1, 1]^d and ``actions`` actions of the
current policy per state, each weighted by its sampling density (importance sampling). SB3's critic
loss is half the sum of the critics' squared errors; the term adds alpha times the critics' mean gap,
so against each critic's squared error alpha is CQL's alpha for SAC's two critics. A narrow
policy's density is far above the uniform's (six dimensions at log-std -2: about e^11 near its
mean), so its actions weigh in the sum only where the critic values them that much above random
ones; elsewhere the term lowers the values at random actions, CQL with a uniform proposal.

The ``conservative_critic`` entry of a hyperparameter file (SAC only)::

    conservative_critic: {alpha: 1.0, actions: 10}
"""

from __future__ import annotations

import math
from typing import Any, cast

#: The keys of a ``conservative_critic`` entry and what each must be.
CONSERVATIVE_KEYS = {"alpha": "a finite number > 0 (CQL's alpha)",
                     "actions": "an integer >= 1 (sampled actions per state, of each kind)"}
#: The algorithms it applies to: a critic that returns one value per critic (TQC's quantile
#: critics would need the term over their quantiles).
CONSERVATIVE_ALGOS = ("sac",)


def conservative_options(spec: Any, algo: str) -> dict[str, Any]:
    """The checked ``conservative_critic`` entry, or a clear error naming the key, its value and what is allowed."""
    if algo not in CONSERVATIVE_ALGOS:
        raise ValueError(f"conservative_critic with algo = {algo!r}: for {list(CONSERVATIVE_ALGOS)} only")
    if not isinstance(spec, dict) or set(spec) != set(CONSERVATIVE_KEYS):
        raise ValueError(f"conservative_critic = {spec!r}: expected a mapping with the keys "
                         + ", ".join(f"{k} ({v})" for k, v in CONSERVATIVE_KEYS.items()))
    alpha, actions = spec["alpha"], spec["actions"]
    if isinstance(alpha, bool) or not isinstance(alpha, (int, float)) or not (math.isfinite(alpha) and alpha > 0):
        raise ValueError(f"conservative_critic.alpha = {alpha!r}: must be {CONSERVATIVE_KEYS['alpha']}")
    if isinstance(actions, bool) or not isinstance(actions, int) or actions < 1:
        raise ValueError(f"conservative_critic.actions = {actions!r}: must be {CONSERVATIVE_KEYS['actions']}")
    return {"alpha": float(alpha), "actions": actions}


def conservative_gap(model: Any, observations: Any, actions: Any, n_actions: int) -> Any:
    """CQL(H)'s term before its alpha, as a torch scalar with the critics' gradient: over the batch
    and the critics, the mean of ``log mean_a' exp(Q(s, a') - log density(a'))`` (``n_actions``
    uniform and ``n_actions`` policy actions a' per state) less the mean of Q(s, a_data).
    ``observations`` as the critic reads them (normalised), ``actions`` in the policy's [-1, 1]."""
    import torch

    batch, dim = actions.shape
    repeated = observations.repeat_interleave(n_actions, dim=0)
    uniform = torch.empty(batch * n_actions, dim, device=actions.device).uniform_(-1.0, 1.0)
    with torch.no_grad():
        policy_actions, log_prob = model.actor.action_log_prob(repeated)
    uniform_log_density = -dim * math.log(2.0)
    gaps = []
    for q_data, q_uniform, q_policy in zip(model.critic(observations, actions), model.critic(repeated, uniform),
                                           model.critic(repeated, policy_actions), strict=True):
        weighted = torch.cat([q_uniform.view(batch, n_actions) - uniform_log_density,
                              q_policy.view(batch, n_actions) - log_prob.view(batch, n_actions)], dim=1)
        logsumexp = torch.logsumexp(weighted, dim=1) - math.log(2 * n_actions)
        gaps.append(logsumexp.mean() - q_data.mean())
    return torch.stack(gaps).mean()


def conservative_critic_callback(alpha: float, n_actions: int) -> Any:
    """An SB3 callback on SAC's critic optimiser: before each of its steps it adds the gradient of
    ``alpha * conservative_gap`` on a fresh replay batch (normalised as SAC's own batch is) to the
    gradient SB3 has just computed. The optimiser's own step is given back when training ends."""
    from stable_baselines3.common.callbacks import BaseCallback

    from .clone import hook_optimiser_step

    class ConservativeCritic(BaseCallback):
        steps = 0  # critic steps that got the term

        def _on_training_start(self) -> None:
            self._undo = hook_optimiser_step(cast(Any, self.model).critic.optimizer, self._add_gradient)

        def _add_gradient(self) -> bool:
            model = cast(Any, self.model)
            data = model.replay_buffer.sample(model.batch_size, env=model._vec_normalize_env)
            gap = conservative_gap(model, data.observations, data.actions, n_actions)
            (alpha * gap).backward()
            self.steps += 1
            self.logger.record("train/cql_gap", float(gap.detach()))
            return True

        def _on_training_end(self) -> None:
            self._undo()

        def _on_step(self) -> bool:
            return True

    return ConservativeCritic()
