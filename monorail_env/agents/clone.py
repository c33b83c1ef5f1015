"""A demonstration start for an off-policy learner (SAC, TQC): its actor behaviour-cloned from a
finished run (the teacher) on the teacher's own rollouts in the training env, then held while the
critic learns, then free, optionally with a TD3+BC-form term that keeps it near the teacher.

Why: started at zero the SAC composite's vertical half rode worse than its start at its 12.5 k and
25 k checkpoints; training seed 0 got below it from 37.5 k, seed 1 never (docs/control_operating_range.md). A
critic initialised at random gives the first actor steps a random direction, so the cloned actor
waits ``hold_steps`` while the critic learns from the clone's own data (the policy-evaluation
warm-up of offline-to-online RL). SB3 acts at random for its first ``learning_starts`` (counted in
sub-env steps, as SB3 counts) and trains nothing then: the critic's warm-up is the hold less those.

The teacher must have been trained on this run's env id with the same observation options (only
the env id and the spaces are checked; an option that changes what an observation means, with
the same shapes, is not seen).

The ``clone_from`` entry of a hyperparameter file::

    clone_from: {run: agents/pretrained/ppo_per_car_composite_MonorailLine-v1, steps: 2500,
                 epochs: 30, log_std: -2.0, hold_steps: 10000}

``steps`` are vector-env steps of the teacher's rollout (each gives one sample per sub-env),
``epochs`` passes of the fit over them, ``log_std`` the cloned actor's state-independent spread,
``hold_steps`` train steps (cars of a train count once, as ``n_timesteps`` does) before the
actor's optimiser takes its first step.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, cast

import numpy as np

#: The keys of a ``clone_from`` entry and what each must be.
CLONE_KEYS = {"run": "a finished run folder (model.zip, vecnormalize.pkl, train_info.json, env_kwargs.json)",
              "steps": "an integer >= 1",
              "epochs": "an integer >= 1", "log_std": "a float in SAC's clip range [-20, 2]",
              "hold_steps": "an integer >= 0"}
#: Optional: the alpha of a TD3+BC-form term (Fujimoto & Gu 2021) kept in the actor's loss.
OPTIONAL_CLONE_KEYS = {"bc_alpha": "a finite number > 0 (TD3+BC's alpha, 2.5 there)"}
#: The algorithms a clone can start: their actors have a mean and a log-std layer and no statistics
#: of their own (CrossQ's batch renormalisation keeps learning while its actor is held).
CLONE_ALGOS = ("sac", "tqc")
#: The fit: Adam at this rate on minibatches of this size (the actor is a small MLP; 30 passes
#: over 40 k samples bring its mean within a few hundredths of the teacher's action).
FIT_LEARNING_RATE = 1e-3
FIT_BATCH_SIZE = 256


def clone_options(spec: Any) -> dict[str, Any]:
    """The checked ``clone_from`` entry, or a clear error naming the key, its value and what is allowed."""
    if not isinstance(spec, dict) or not set(CLONE_KEYS) <= set(spec) <= set(CLONE_KEYS) | set(OPTIONAL_CLONE_KEYS):
        raise ValueError(f"clone_from = {spec!r}: expected a mapping with the keys "
                         + ", ".join(f"{k} ({v})" for k, v in CLONE_KEYS.items()) + " and optionally "
                         + ", ".join(f"{k} ({v})" for k, v in OPTIONAL_CLONE_KEYS.items()))
    if not isinstance(spec["run"], str) or not spec["run"]:
        raise ValueError(f"clone_from.run = {spec['run']!r}: must be {CLONE_KEYS['run']}, as a path")
    alpha = spec.get("bc_alpha")
    if alpha is not None and (isinstance(alpha, bool) or not isinstance(alpha, (int, float))
                              or not (math.isfinite(alpha) and alpha > 0)):
        raise ValueError(f"clone_from.bc_alpha = {alpha!r}: must be {OPTIONAL_CLONE_KEYS['bc_alpha']}")
    for key in ("steps", "epochs", "hold_steps"):
        value = spec[key]
        low = 0 if key == "hold_steps" else 1
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"clone_from.{key} = {value!r}: must be {CLONE_KEYS[key]}")
    log_std = spec["log_std"]
    if isinstance(log_std, bool) or not isinstance(log_std, (int, float)) or not (
            math.isfinite(log_std) and -20.0 <= log_std <= 2.0):
        raise ValueError(f"clone_from.log_std = {log_std!r}: must be {CLONE_KEYS['log_std']}")
    return {**spec, "log_std": float(log_std)}


def teacher_rollout(teacher: Any, env: Any, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """(observations, actions): the teacher's deterministic actions on the observations it meets
    driving ``env`` (a VecNormalize already holding the teacher's statistics, not updating them)
    for ``steps`` vector steps; actions as the teacher's ``predict`` gives them (in the action space)."""
    obs_seen, actions = [], []
    obs = env.reset()
    for _ in range(steps):
        action, _ = teacher.predict(obs, deterministic=True)
        obs_seen.append(np.asarray(obs, dtype=np.float32))
        actions.append(np.asarray(action, dtype=np.float32))
        obs, _, _, _ = env.step(action)
    return np.concatenate(obs_seen), np.concatenate(actions)


def fit_actor(model: Any, obs: np.ndarray, actions: np.ndarray, epochs: int, log_std: float,
              seed: int = 0) -> float:
    """Fit the off-policy actor's deterministic (squashed-mean) action to ``actions`` by mean squared
    error in the policy's [-1, 1] scale; then its log-std layer state-independent at ``log_std``.
    Returns the final mean squared error over all samples (the scale of the action space's [-1, 1])."""
    import torch

    actor = getattr(model, "actor", None)
    spread = getattr(actor, "log_std", None)
    if actor is None or not isinstance(spread, torch.nn.Linear):
        raise ValueError("clone_from: only SAC's and TQC's (non-gSDE) actor can be cloned into")
    if obs.shape[0] != actions.shape[0] or obs.shape[0] == 0:
        raise ValueError(f"clone_from: {obs.shape[0]} observations against {actions.shape[0]} actions")
    target = torch.as_tensor(model.policy.scale_action(np.clip(actions, model.action_space.low,
                                                               model.action_space.high)), dtype=torch.float32)
    inputs = torch.as_tensor(obs, dtype=torch.float32)
    optimiser = torch.optim.Adam(actor.parameters(), lr=FIT_LEARNING_RATE)
    generator = torch.Generator().manual_seed(seed)
    actor.set_training_mode(True)
    for _ in range(epochs):
        for batch in torch.randperm(len(inputs), generator=generator).split(FIT_BATCH_SIZE):
            loss = torch.nn.functional.mse_loss(actor(inputs[batch], deterministic=True), target[batch])
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
    actor.set_training_mode(False)
    with torch.no_grad():
        spread.weight.zero_()
        spread.bias.fill_(log_std)
        return float(torch.nn.functional.mse_loss(actor(inputs, deterministic=True), target))


def start_from_demonstration(model: Any, env: Any, teacher: Any, stats: Any, spec: dict[str, Any],
                             seed: int = 0) -> dict[str, Any]:
    """Clone ``teacher`` (an SB3 model; ``stats`` its frozen VecNormalize, or None without one) into
    ``model``'s actor on ``env`` (the training VecNormalize: it takes the teacher's observation
    statistics, so both read the same inputs, and goes on updating them as training runs) and
    return a record for train_info (the teacher, samples, the fit's error)."""
    from stable_baselines3.common.vec_env import VecNormalize

    where = f"clone_from.run = {spec['run']!r}"
    if not (isinstance(env, VecNormalize) and env.norm_obs and stats is not None and stats.norm_obs):
        raise ValueError(f"{where}: the teacher and this run must both normalise observations (a "
                         "vecnormalize.pkl with norm_obs there, and `normalize` with norm_obs here)")
    if teacher.observation_space.shape != model.observation_space.shape or teacher.action_space != model.action_space:
        raise ValueError(f"{where}: its spaces (observations {teacher.observation_space.shape}, actions "
                         f"{teacher.action_space}) are not this run's ({model.observation_space.shape}, "
                         f"{model.action_space})")
    env.obs_rms = stats.obs_rms.copy()
    was_training, env.training = env.training, False
    try:
        obs, actions = teacher_rollout(teacher, env, spec["steps"])
    finally:
        env.training = was_training
    error = fit_actor(model, obs, actions, spec["epochs"], spec["log_std"], seed)
    return {"clone_from": str(spec["run"]), "clone_samples": int(len(obs)), "clone_mse": error}


def actor_hold_callback(until_timesteps: int, teacher: Any = None, bc_alpha: float | None = None,
                        teacher_norm: Any = None) -> Any:
    """An SB3 callback on an off-policy learner's actor optimiser: it skips its steps until SB3 has
    counted ``until_timesteps`` (sub-env steps), so the critic (and the entropy coefficient) learn
    first. With ``teacher`` and ``bc_alpha``, every later actor step adds a TD3+BC-form term to the
    loss SB3 has just differentiated: the squared distance of the actor's deterministic action from
    the teacher's on a fresh replay batch (each normalised by its own statistics: the student's as
    they are now, the teacher's through its frozen VecNormalize ``teacher_norm``), weighted by the mean |Q| of the
    critics over alpha. TD3+BC pulls towards the logged action; here the pull is towards the
    teacher's action at the replayed state. The optimiser's own step is given back when training ends."""
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    weight = float(bc_alpha) if teacher is not None and bc_alpha is not None else None

    class HoldActor(BaseCallback):
        def _on_training_start(self) -> None:
            def before_step() -> bool:
                if self.model.num_timesteps < until_timesteps:
                    return False
                if weight is not None:
                    self._behaviour_cloning_gradient(weight)
                return True

            self._undo = hook_optimiser_step(cast(Any, self.model).actor.optimizer, before_step)

        def _behaviour_cloning_gradient(self, alpha: float) -> None:
            model = cast(Any, self.model)
            raw = model.replay_buffer.sample(model.batch_size, env=None).observations.cpu().numpy()
            student_norm = model._vec_normalize_env
            ours = student_norm.normalize_obs(raw) if student_norm is not None else raw
            theirs = teacher_norm.normalize_obs(raw) if teacher_norm is not None else raw
            target, _ = teacher.predict(theirs, deterministic=True)
            target = torch.as_tensor(model.policy.scale_action(target), dtype=torch.float32, device=model.device)
            obs = torch.as_tensor(ours, dtype=torch.float32, device=model.device)
            action = model.actor(obs, deterministic=True)
            with torch.no_grad():
                q = model.critic(obs, action)
                q_scale = torch.cat(q, dim=1).abs().mean() if isinstance(q, tuple) else q.abs().mean()
            bc = torch.nn.functional.mse_loss(action, target)
            (bc * q_scale / alpha).backward()
            self.logger.record("train/bc_loss", float(bc))

        def _on_training_end(self) -> None:
            self._undo()

        def _on_step(self) -> bool:
            return True

    return HoldActor()


def hook_optimiser_step(optimiser: Any, before_step: Callable[[], bool]) -> Callable[[], None]:
    """Make ``optimiser.step`` call ``before_step()`` first (it may add to the gradients) and skip the
    step where that returns False; returns the function that gives the optimiser its own step back.
    The training callbacks on SB3's actor and critic optimisers use it (SB3 has no hook there). Two
    hooks on one optimiser must be undone in the reverse order (none does that today)."""
    own = optimiser.__dict__.get("step")  # normally none: the class's step
    step = optimiser.step

    def hooked_step(*args: Any, **kwargs: Any) -> Any:
        return step(*args, **kwargs) if before_step() else None

    optimiser.step = hooked_step

    def undo() -> None:
        if own is None:
            del optimiser.step
        else:
            optimiser.step = own

    return undo
