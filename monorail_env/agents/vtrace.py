"""An off-policy actor-critic with a value baseline: PPO's update on a replay of recent rollouts,
each corrected by V-trace (Espeholt et al. 2018, IMPALA).

Why this learner: on this task a SAC critic does not rank one 10 ms step's actions as the return
does (docs/control_operating_range.md, "Critics fitted afresh on the run's own data"), and every
freed actor that climbed such a critic rode worse. A policy gradient with a state-value baseline
needs no such ranking: it weighs each action by a multi-step return minus V(s), averaged over many
samples, which is why PPO learns here. V-trace makes that estimate off-policy: the return of an
action taken by an older (behaviour) policy mu is corrected to the current policy pi by truncated
importance weights rho = min(rho_bar, pi/mu) and traces c = lambda min(c_bar, pi/mu).

``VTracePPO`` keeps the last ``replay_rollouts`` rollouts (the newest included, so 1 is on-policy
PPO with V-trace targets) and at each update, for every stored step with the current ("proximal")
policy pi_prox and value V held fixed for the update (as PPO holds its targets):

- targets, backwards within each rollout (its last value bootstrapped, episode starts cutting it):
  v_s = V(x_s) + rho_s delta_s + gamma c_s (v_{s+1} - V(x_{s+1})),
  delta_s = r_s + gamma V(x_{s+1}) - V(x_s);
- the advantage of a_s: r_s + gamma v_{s+1} - V(x_s), weighed by rho_s (the paper's policy gradient);
- PPO's clipped surrogate on r = pi_theta / pi_prox, weighed by rho_s: the decoupled objective of
  Hilton, Cobbe & Schulman (2022), whose clip keeps each update proximal while the weight corrects
  for data of an older policy. ``target_kl`` stops an update on the KL to pi_prox.

A time-out is handled as SB3's PPO does it (the value of the truncated observation is added to the
step's reward at collection), so an episode start always cuts the trace. Observations and rewards
are stored as collected, normalised by the VecNormalize statistics of their time, as PPO's buffer
stores them; the replay is not saved with a checkpoint, so a resumed run starts it empty.

Known simplifications, measured as small here but not corrected: the time-out value SB3 adds to a
reward is the behaviour policy's critic's, kept as collected (episodes of 2 500 steps against
256-step rollouts make such steps rare); and ``approx_kl``, which ``target_kl`` reads, is averaged
over the replayed samples, not weighted to the proximal policy's own.
"""

from __future__ import annotations

import numbers
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.utils import explained_variance
from torch.nn import functional as F  # noqa: N812

#: Added to the advantages' standard deviation before dividing, as SB3's PPO does.
ADVANTAGE_STD_EPS = 1e-8
#: An update stops once a minibatch's approximate KL passes this multiple of ``target_kl`` (SB3's PPO).
KL_STOP_FACTOR = 1.5
#: A weight counts as truncated when it exceeds rho_bar by more than this fraction: the newest
#: rollout's log-probabilities, recomputed in other batch shapes, differ from the stored ones by float32
#: rounding (|log rho| ~ 1e-7), which must not count.
TRUNCATION_TOLERANCE = 1e-4


@dataclass(frozen=True)
class StoredRollout:
    """One rollout as collected, shape (n_steps, n_envs, ...): what V-trace needs of it later."""

    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    episode_starts: np.ndarray
    behaviour_log_probs: np.ndarray
    last_observations: np.ndarray
    last_dones: np.ndarray


def vtrace_targets(values: np.ndarray, last_values: np.ndarray, rewards: np.ndarray, episode_starts: np.ndarray,
                   last_dones: np.ndarray, log_rhos: np.ndarray, *, gamma: float, lam: float, rho_bar: float,
                   c_bar: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """V-trace targets v_s, the policy-gradient advantages r_s + gamma v_{s+1} - V(x_s) and the
    truncated weights rho_s of one rollout, arrays of shape (n_steps, n_envs).

    ``episode_starts[t]`` marks x_t as the first observation of an episode (SB3's convention), so the
    trace from step t-1 stops there; ``last_dones`` does so for the step after the rollout, whose
    value ``last_values`` bootstraps it. ``log_rhos`` = log pi(a|x) - log mu(a|x)."""
    n_steps = values.shape[0]
    ratios = np.exp(log_rhos)
    rhos = np.minimum(rho_bar, ratios)
    cs = lam * np.minimum(c_bar, ratios)
    targets = np.zeros_like(values)
    next_target, next_value = last_values, last_values
    next_non_terminal = 1.0 - last_dones.astype(values.dtype)
    for t in reversed(range(n_steps)):
        if t < n_steps - 1:
            next_non_terminal = 1.0 - episode_starts[t + 1]
            next_target, next_value = targets[t + 1], values[t + 1]
        delta = rewards[t] + gamma * next_non_terminal * next_value - values[t]
        targets[t] = values[t] + rhos[t] * delta + gamma * next_non_terminal * cs[t] * (next_target - next_value)
    next_targets = np.concatenate([targets[1:], last_values[None]], axis=0)
    next_non_terminals = np.concatenate([1.0 - episode_starts[1:], 1.0 - last_dones[None].astype(values.dtype)])
    advantages = rewards + gamma * next_non_terminals * next_targets - values
    return targets, advantages, rhos


class VTracePPO(PPO):
    """SB3's PPO learning from its last ``replay_rollouts`` rollouts with V-trace corrections
    (module docstring). ``rho_bar`` and ``c_bar`` truncate the importance weights of the targets
    and the policy gradient (IMPALA's 1 and 1); ``gae_lambda`` is V-trace's lambda; ``n_epochs``
    passes over all stored steps per update."""

    def __init__(self, *args: Any, replay_rollouts: int = 4, rho_bar: float = 1.0, c_bar: float = 1.0,
                 **kwargs: Any) -> None:
        if isinstance(replay_rollouts, bool) or not isinstance(replay_rollouts, int) or replay_rollouts < 1:
            raise ValueError(f"replay_rollouts = {replay_rollouts!r}: must be an integer >= 1 (1 is on-policy)")
        for name, value in (("rho_bar", rho_bar), ("c_bar", c_bar)):
            if isinstance(value, bool) or not isinstance(value, numbers.Real) or not np.isfinite(value) or value <= 0:
                raise ValueError(f"{name} = {value!r}: must be a finite number > 0 (IMPALA's is 1)")
        self.replay_rollouts = replay_rollouts
        self.rho_bar = float(rho_bar)
        self.c_bar = float(c_bar)
        super().__init__(*args, **kwargs)

    def _setup_model(self) -> None:
        super()._setup_model()
        if not isinstance(self.action_space, spaces.Box):
            raise ValueError(f"action_space = {self.action_space}: VTracePPO needs a Box (continuous) action space")
        if not isinstance(self.observation_space, spaces.Box):
            raise ValueError(f"observation_space = {self.observation_space}: VTracePPO needs a Box observation space")
        if self.clip_range_vf is not None:
            raise ValueError(f"clip_range_vf = {self.clip_range_vf!r}: VTracePPO does not clip its value loss; "
                             "leave it None")
        self._replay: deque[StoredRollout] = deque(maxlen=self.replay_rollouts)

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_replay"]

    def _remember_rollout(self) -> None:
        """Copy the rollout just collected (and the observation after it) into the replay."""
        buf = self.rollout_buffer
        if self._last_obs is None or self._last_episode_starts is None:
            raise RuntimeError("VTracePPO.train before a rollout was collected: no observation after it")
        self._replay.append(StoredRollout(
            observations=buf.observations.copy(), actions=buf.actions.copy(), rewards=buf.rewards.copy(),
            episode_starts=buf.episode_starts.copy(), behaviour_log_probs=buf.log_probs.copy(),
            last_observations=np.asarray(self._last_obs).copy(),
            last_dones=np.asarray(self._last_episode_starts, dtype=np.float32).copy()))

    def _evaluate(self, observations: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Values and log-probabilities of the current policy, shape (n_steps, n_envs)."""
        n_steps, n_envs = observations.shape[:2]
        obs = th.as_tensor(observations.reshape(n_steps * n_envs, *observations.shape[2:]), device=self.device)
        act = th.as_tensor(actions.reshape(n_steps * n_envs, -1), device=self.device)
        with th.no_grad():
            values, log_prob, _ = self.policy.evaluate_actions(obs, act)
        return (values.flatten().cpu().numpy().reshape(n_steps, n_envs),
                log_prob.cpu().numpy().reshape(n_steps, n_envs))

    def _replay_batch(self) -> dict[str, th.Tensor]:
        """Every stored step, flattened: observations, actions, proximal log-probs, V-trace targets,
        advantages and truncated weights; logs how far the replay is from the current policy."""
        parts: dict[str, list[np.ndarray]] = {k: [] for k in ("obs", "act", "logp", "value", "target", "adv", "rho")}
        log_rhos_all: list[np.ndarray] = []
        for ro in self._replay:
            values, log_prob = self._evaluate(ro.observations, ro.actions)
            with th.no_grad():
                last = self.policy.predict_values(th.as_tensor(ro.last_observations, device=self.device))
            log_rhos = log_prob - ro.behaviour_log_probs
            targets, adv, rhos = vtrace_targets(values, last.flatten().cpu().numpy(), ro.rewards, ro.episode_starts,
                                                ro.last_dones, log_rhos, gamma=self.gamma, lam=self.gae_lambda,
                                                rho_bar=self.rho_bar, c_bar=self.c_bar)
            n = values.size
            parts["obs"].append(ro.observations.reshape(n, *ro.observations.shape[2:]))
            parts["act"].append(ro.actions.reshape(n, -1))
            for key, arr in (("logp", log_prob), ("value", values), ("target", targets), ("adv", adv), ("rho", rhos)):
                parts[key].append(arr.reshape(n))
            log_rhos_all.append(log_rhos.reshape(n))
        log_rhos_flat = np.concatenate(log_rhos_all)
        self.logger.record("vtrace/replayed_rollouts", len(self._replay))
        self.logger.record("vtrace/mean_abs_log_rho", float(np.mean(np.abs(log_rhos_flat))))
        truncated = np.exp(log_rhos_flat) > self.rho_bar * (1.0 + TRUNCATION_TOLERANCE)
        self.logger.record("vtrace/truncated_fraction", float(np.mean(truncated)))
        # the newest rollout is the proximal policy's own: its |log rho| is rounding only
        self.logger.record("vtrace/newest_max_abs_log_rho", float(np.max(np.abs(log_rhos_all[-1]))))
        return {k: th.as_tensor(np.concatenate(v), device=self.device) for k, v in parts.items()}

    def train(self) -> None:
        """One update on the replay (module docstring); PPO's logging keys where they mean the same."""
        self._remember_rollout()
        data = self._replay_batch()  # pi_prox, V and the targets in evaluation mode, held for the update
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        clip_range = self.clip_range(self._current_progress_remaining)  # type: ignore[operator]
        n = len(data["adv"])
        pg_losses, value_losses, entropy_losses, kls, clip_fractions = [], [], [], [], []
        loss = th.zeros(())
        continue_training = True
        for _ in range(self.n_epochs):
            # numpy's global generator, which SB3's set_random_seed seeds, as its RolloutBuffer.get draws
            order = th.as_tensor(np.random.permutation(n), device=self.device)  # noqa: NPY002
            for start in range(0, n, self.batch_size):
                idx = order[start:start + self.batch_size]
                values, log_prob, entropy = self.policy.evaluate_actions(data["obs"][idx], data["act"][idx])
                adv = data["adv"][idx]
                if self.normalize_advantage and len(adv) > 1:
                    adv = (adv - adv.mean()) / (adv.std() + ADVANTAGE_STD_EPS)
                log_ratio = log_prob - data["logp"][idx]
                ratio = th.exp(log_ratio)
                surrogate = th.min(adv * ratio, adv * th.clamp(ratio, 1 - clip_range, 1 + clip_range))
                policy_loss = -(data["rho"][idx] * surrogate).mean()
                value_loss = F.mse_loss(values.flatten(), data["target"][idx])
                entropy_loss = -th.mean(-log_prob) if entropy is None else -th.mean(entropy)
                loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss
                with th.no_grad():
                    kl = float(th.mean((ratio - 1) - log_ratio))
                pg_losses.append(policy_loss.item())
                value_losses.append(value_loss.item())
                entropy_losses.append(entropy_loss.item())
                kls.append(kl)
                clip_fractions.append(float(th.mean((th.abs(ratio - 1) > clip_range).float())))
                if self.target_kl is not None and kl > KL_STOP_FACTOR * self.target_kl:
                    continue_training = False
                    break
                self.policy.optimizer.zero_grad()
                loss.backward()
                th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
                self.policy.optimizer.step()
            self._n_updates += 1
            if not continue_training:
                break
        self.logger.record("train/entropy_loss", float(np.mean(entropy_losses)))
        self.logger.record("train/policy_gradient_loss", float(np.mean(pg_losses)))
        self.logger.record("train/value_loss", float(np.mean(value_losses)))
        self.logger.record("train/approx_kl", float(np.mean(kls)))
        self.logger.record("train/clip_fraction", float(np.mean(clip_fractions)))
        self.logger.record("train/loss", loss.item())
        self.logger.record("train/explained_variance",
                           float(explained_variance(data["value"].cpu().numpy(), data["target"].cpu().numpy())))
        self.logger.record("train/clip_range", clip_range)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", th.exp(self.policy.log_std).mean().item())


__all__ = ["StoredRollout", "VTracePPO", "vtrace_targets"]
