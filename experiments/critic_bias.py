"""What an off-policy critic believes against what its policy gets: Q at the visited state and action
beside the realised soft return, per saved checkpoint of a SAC or TQC run.

    python experiments/critic_bias.py --run "SAC, clone freed=runs/line/sac_clone_s0" \
        --run "TQC, clone freed=runs/line/tqc_clone_s0" \
        --teacher agents/pretrained/ppo_per_car_composite_MonorailLine-v1 \
        --out docs/control_operating_range/critic_bias

For every checkpoint (``checkpoints/<algo>_<env>_<n>_steps.zip`` with its VecNormalize) the policy
drives the run's own first validation windows (seed + 1 000 000, the beams of its ``learning_curve.csv``, in order)
acting as it trains, by sampling. At each car step it records the critic's value of the state and
the sampled action as the actor reads it (SAC: the smaller twin; TQC: the mean of every quantile),
the reward and the action's log-probability. The realised soft return is what SAC's and TQC's
critics are trained to predict:

    G_t = r_t + sum_{k>=1} gamma^k (r_{t+k} - alpha log pi(a_{t+k} | s_{t+k}))

summed backwards over the episode. Steps within ``TAIL_HORIZONS`` / (1 - gamma) of a time-limit end
are left out (the sum is cut there; gamma^250 = 0.006 at gamma 0.98); an episode that terminates
(a stabilizing tyre lifts off) is summed to its end, where the return truly stops.

With ``--teacher`` (the run its actor was cloned from) it also records the critic's preference for
the actor's own deterministic action over the teacher's at the same state, ``Q(s, mu(s)) - Q(s,
a_teacher)``: what the critic tells the actor it gains by leaving its demonstration, and how far the
actor's action has moved from the teacher's (the RMS difference on the policy's [-1, 1] scale, beside
the spread of the actions the critic learned from).

Writes ``critic_bias.csv`` (one row per run and checkpoint), ``critic_bias.md`` and
``critic_bias.png`` (staged, moved in whole).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from tqdm import tqdm

from monorail_env.agents.train import EVAL_SEED_OFFSET, _algorithm, load_policy, make_envs, saved_checkpoints
from monorail_env.plotting import pyplot
from monorail_env.resume import staged_outputs

#: The torch seed of the actions sampled on each checkpoint's rollout.
ACTION_SEED = 0
#: Horizons of the discount (1 / (1 - gamma) steps each) cut from the end of a time-limited episode.
TAIL_HORIZONS = 5


def soft_returns(rewards: np.ndarray, log_pi: np.ndarray, alpha: float, gamma: float) -> np.ndarray:
    """``G_t = r_t + gamma (G_{t+1} - alpha log_pi_{t+1})`` backwards from zero after the last step;
    ``rewards`` and ``log_pi`` are (steps, agents)."""
    rewards, log_pi = np.asarray(rewards, dtype=float), np.asarray(log_pi, dtype=float)
    if rewards.shape != log_pi.shape or rewards.ndim != 2:
        raise ValueError(f"rewards {rewards.shape} and log_pi {log_pi.shape}: must be the same (steps, agents)")
    if not 0.0 <= gamma < 1.0:
        raise ValueError(f"gamma = {gamma!r}: must be in [0, 1)")
    out = np.empty_like(rewards)
    after = np.zeros(rewards.shape[1])  # G_{t+1} - alpha log_pi_{t+1}; zero past the end
    for t in range(len(rewards) - 1, -1, -1):
        out[t] = rewards[t] + gamma * after
        after = out[t] - alpha * log_pi[t]
    return out


def usable_steps(steps: int, terminated: bool, gamma: float) -> int:
    """How many leading steps of an episode of ``steps`` have a soft return not cut by its end."""
    return steps if terminated else max(0, steps - int(np.ceil(TAIL_HORIZONS / (1.0 - gamma))))


def checkpoints(run: Path, info: dict[str, Any]) -> list[tuple[int, Path, Path]]:
    """(SB3 step, model, VecNormalize) of every saved checkpoint of ``run`` (``info`` its
    train_info.json) that has its statistics, in step order."""
    found = [c for c in saved_checkpoints(run / "checkpoints", f"{info['algo']}_{info['env_id']}") if c[2].is_file()]
    if not found:
        raise FileNotFoundError(f"{run}: no checkpoints/<algo>_<env>_<n>_steps.zip with its vecnormalize")
    return sorted(found)


def entropy_coefficient(model: Any) -> float:
    """SAC's and TQC's alpha: learned (``ent_coef='auto...'``: the exponent of ``log_ent_coef``) or fixed."""
    import torch

    if model.log_ent_coef is not None:
        return float(torch.exp(model.log_ent_coef.detach()).item())
    return float(model.ent_coef_tensor.item())


def read_run(run: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """``run``'s train_info.json and env_kwargs.json, or a clear error naming the folder if it is not
    a finished ``monorail train`` SAC/TQC run with checkpoints."""
    for name in ("train_info.json", "env_kwargs.json"):
        if not (run / name).is_file():
            raise FileNotFoundError(f"--run {run}: no {name} (a finished `monorail train --algo sac|tqc` run folder)")
    info = json.loads((run / "train_info.json").read_text())
    if info.get("algo") not in ("sac", "tqc"):
        raise ValueError(f"--run {run}: algo {info.get('algo')!r}; this reads SAC's or TQC's critic only")
    checkpoints(run, info)
    return info, json.loads((run / "env_kwargs.json").read_text())


def _critic_value(model: Any, obs: Any, actions: Any) -> Any:
    """The value the actor climbs: SAC's smaller twin, TQC's mean over critics and quantiles."""
    import torch

    values = model.critic(obs, actions)
    if isinstance(values, tuple):  # SAC: one (n, 1) tensor per twin
        return torch.min(torch.cat(values, dim=1), dim=1).values
    return values.mean(dim=(1, 2))  # TQC: (n, critics, quantiles)


def measure(info: dict[str, Any], record: dict[str, Any], step: int, model_path: Path, norm_path: Path,
            episodes: int, teacher: tuple[Any, Any] | None) -> dict[str, Any]:
    """One checkpoint's critic bias on ``episodes`` validation episodes of its run (``info`` and
    ``record``: the run's train_info.json and env_kwargs.json, ``read_run``)."""
    import torch
    from stable_baselines3.common.vec_env import VecNormalize

    gamma = float(info["hyperparams"].get("gamma", 0.99))
    model = _algorithm(info["algo"]).load(model_path, device="cpu")
    venv = make_envs(record["env_id"], 1, int(info["seed"]) + EVAL_SEED_OFFSET, record["env_kwargs"],
                     per_car=record.get("per_car", False))
    env = VecNormalize.load(str(norm_path), venv)
    env.training, env.norm_reward = False, False
    alpha = entropy_coefficient(model)
    agents = venv.num_envs  # SB3 counts a step of every car; the curve counts train steps
    q_all, g_all, prefer, moved = [], [], [], []
    torch.manual_seed(ACTION_SEED)  # the sampled actions: every checkpoint's the same draw, run to run
    try:
        env.seed(int(info["seed"]) + EVAL_SEED_OFFSET)
        obs = env.reset()  # once: the vec env resets itself at each episode's end, so the windows
        for _ in range(episodes):  # read are the validation curve's first ones, in its order
            q_ep, r_ep, logp_ep, prefer_ep, moved_ep = [], [], [], [], []
            while True:
                with torch.no_grad():
                    x = torch.as_tensor(obs, dtype=torch.float32)
                    sampled, log_pi = model.actor.action_log_prob(x)
                    q_ep.append(_critic_value(model, x, sampled).numpy())
                    logp_ep.append(log_pi.numpy())
                    if teacher is not None:
                        mean_action = model.actor(x, deterministic=True)
                        raw = env.get_original_obs()
                        taught, _ = teacher[0].predict(teacher[1].normalize_obs(raw), deterministic=True)
                        taught = torch.as_tensor(model.policy.scale_action(
                            np.clip(taught, model.action_space.low, model.action_space.high)), dtype=torch.float32)
                        prefer_ep.append((_critic_value(model, x, mean_action)
                                          - _critic_value(model, x, taught)).numpy())
                        moved_ep.append((mean_action - taught).numpy())
                action = model.policy.unscale_action(sampled.numpy())
                obs, reward, done, infos = env.step(action)
                r_ep.append(np.asarray(reward, dtype=float))
                if done.all():
                    terminated = not any(i.get("TimeLimit.truncated", False) for i in infos)
                    break
            returns = soft_returns(np.array(r_ep), np.array(logp_ep), alpha, gamma)
            keep = usable_steps(len(r_ep), terminated, gamma)
            q_all.append(np.array(q_ep)[:keep].ravel())
            g_all.append(returns[:keep].ravel())
            if teacher is not None:  # over the same steps as the values
                prefer.append(np.array(prefer_ep)[:keep].ravel())
                moved.append(np.array(moved_ep)[:keep].ravel())
    finally:
        env.close()
    q, g = np.concatenate(q_all), np.concatenate(g_all)
    if not (np.isfinite(q).all() and np.isfinite(g).all()):
        raise FloatingPointError(f"{model_path}: a non-finite critic value or return")
    row = {"agents": agents, "sb3_step": step, "alpha": alpha, "gamma": gamma, "samples": q.size,
           "q_mean": float(q.mean()),
           "soft_return_mean": float(g.mean()), "bias_mean": float((q - g).mean()),
           "bias_over_return": float((q - g).mean() / max(abs(g.mean()), 1e-9)),
           "correlation": float(np.corrcoef(q, g)[0, 1])}
    if prefer:
        p = np.concatenate(prefer)
        row.update(prefer_own_over_teacher_mean=float(p.mean()), prefer_own_share=float((p > 0).mean()),
                   own_minus_teacher_rms=float(np.sqrt(np.mean(np.concatenate(moved) ** 2))))
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", action="append", required=True, help="NAME=run_folder (split at the last =)")
    parser.add_argument("--teacher", help="the run the actors were cloned from (adds the preference columns)")
    parser.add_argument("--episodes", type=int, default=2, help="validation episodes per checkpoint (>= 1)")
    parser.add_argument("--out", default="docs/control_operating_range/critic_bias")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes = {args.episodes}: must be >= 1")
    teacher = None
    if args.teacher:
        if not (Path(args.teacher) / "model.zip").is_file():
            parser.error(f"--teacher = {args.teacher!r}: not a run folder with model.zip")
        model, norm, _ = load_policy(args.teacher)
        if norm is None:
            parser.error(f"--teacher = {args.teacher!r}: has no vecnormalize.pkl")
        teacher = (model, norm)
    jobs = []
    for spec in args.run:  # every run read and checked before the first is measured
        if "=" not in spec:
            parser.error(f"--run = {spec!r}: expected NAME=run_folder")
        name, folder = spec.rsplit("=", 1)
        try:
            info, record = read_run(Path(folder))
        except (FileNotFoundError, ValueError) as error:
            parser.error(str(error))
        for step, model_path, norm_path in checkpoints(Path(folder), info):
            jobs.append((name, info, record, step, model_path, norm_path))
    import torch

    torch.set_num_threads(1)  # a policy step costs 41 ms on torch's default threads here, 0.6 ms on one
    rows = []
    for name, info, record, step, model_path, norm_path in tqdm(jobs, desc="checkpoints", disable=args.no_progress):
        row = measure(info, record, step, model_path, norm_path, args.episodes, teacher)
        rows.append({"run": name, "timesteps": step // row.pop("agents"), **row})
    table = pd.DataFrame(rows)
    plt = pyplot()
    fig, axes = plt.subplots(1, 4 if teacher else 2, figsize=(18 if teacher else 10, 4))
    for name, g in table.groupby("run", sort=False):
        (line,) = axes[0].plot(g["timesteps"], g["q_mean"], marker="o", label=f"{name}: critic")
        axes[0].plot(g["timesteps"], g["soft_return_mean"], marker="x", ls="--", color=line.get_color(),
                     label=f"{name}: realised")
        axes[1].plot(g["timesteps"], g["bias_mean"], marker="o", label=name)
        if teacher:
            axes[2].plot(g["timesteps"], g["prefer_own_over_teacher_mean"], marker="o", label=name)
            axes[3].plot(g["timesteps"], g["own_minus_teacher_rms"], marker="o", label=name)
    titles = ["critic value and realised soft return", "critic - realised (overestimation > 0)",
              "critic: Q(own mean action) - Q(teacher's action)",
              "own mean action - teacher's (RMS, [-1, 1] scale)"]
    for ax, title in zip(axes, titles, strict=False):
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("train steps")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    with staged_outputs(Path(args.out)) as stage:
        table.to_csv(stage / "critic_bias.csv", index=False)
        (stage / "critic_bias.md").write_text(table.to_markdown(index=False, floatfmt=".4g") + "\n")
        fig.savefig(stage / "critic_bias.png", dpi=110)
    print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
