"""PPO for continuous actions in one file, in the style of CleanRL's ``ppo_continuous_action.py``,
on ``gym.make_vec("monorail_env:MonorailTrainPerCar-v1", num_envs=...)``: every sub-env is one car,
so the one policy is shared by all cars (parameter sharing). The script knows nothing of monorail_env
beyond the id and two of its kwargs (``episode_duration``, ``num_threads``).

CleanRL's settings (gamma 0.99, GAE lambda 0.95, lr 3e-4 annealed, 10 epochs of 32 minibatches,
clip 0.2, value clipping, vf_coef 0.5, max grad norm 0.5, 64-64 tanh actor and critic, the state-
independent log std starting at 0), its wrappers in their ``gymnasium.wrappers.vector`` form
(ClipAction, NormalizeObservation, observations clipped to +-10, NormalizeReward, rewards clipped to
+-10, RecordEpisodeStatistics), and one change of its loop: a Gymnasium 1.x vector env resets a
sub-env on the step after its episode ended (``NEXT_STEP``), and that step's sample (the last
observation, an ignored action, reward 0) is left out of the loss. The rollout is one episode per
sub-env and its reset step: ``num_steps`` = episode_duration / 10 ms control steps + 1 (257 at
2.56 s), 8 cars (2 trains) x 257 = 2056 samples per update, about CleanRL's batch of 2048.

Writes a learning-curve CSV (one row per update, rewritten whole after each update): the mean
episodic return of the episodes that ended in that update, all cars counted. The return is each
car's comfort against its train's passive twin on the same beam (0: as comfortable as the passive
suspension, positive: better), so the first updates' randomly exploring policy starts below 0.

After training it rides ``--eval-episodes`` trains (one per seed from ``--eval-seed``, ``--eval-duration``
s each) with the policy's mean action and with action 0 (the passive damper) on the same beams, and
writes each car's Sperling indices and D2 maximum to ``<out>_eval.csv`` (and the policy to ``<out>.pt``).

Runs recorded in experiments/results/ (2-core VM shared with other jobs):

    python experiments/cleanrl_ppo_per_car.py --seed 0 --total-timesteps 1200000 \
        --out experiments/results/cleanrl_ppo_per_car_1200k_s0.csv

seed 0, 583 updates (1 198 648 car-steps: the 300 k train steps of the project's per-car recipe),
2 056 s of training beside two or three other runs (2 143 s with the evaluation; 2026-12-25). On the
held-out seeds 2 000 000-07 at 80 km/h, class B, AW0 (20 s): lateral Sperling 2.451 against
passive's 2.601 (-5.8 %), vertical 3.102 against 3.301 (-6.0 %); the largest D2 0.503 (passive
0.446). docs/learning.md, "Through the registry", compares it with the recipe.

    nice -n 19 python experiments/cleanrl_ppo_per_car.py --seed 0 --total-timesteps 150000 \
        --out experiments/results/cleanrl_ppo_per_car_s0.csv

the first, short run (before the evaluation existed): 72 updates (148,032 car-steps), 468 s wall
(2026-12-23, load average 7-11). Mean episodic return of a car's 2.56 s episode: -1206 in updates
1-2, +589 over updates 63-72.
"""

from __future__ import annotations

import argparse
import copy
import csv
import os
import random
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
import torch.nn as nn
from torch.distributions.normal import Normal

ENV_ID = "monorail_env:MonorailTrainPerCar-v1"
#: The per-car vector ids it runs on (``--env-id``): the straight train's and the line task's.
ENV_IDS = (ENV_ID, "monorail_env:MonorailLinePerCar-v1")
CTRL_DT_S = 0.01  # the id's control step, to turn episode_duration into a rollout length


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--env-id", default=ENV_ID, choices=ENV_IDS, help="the per-car vector id to learn on")
    p.add_argument("--total-timesteps", type=int, default=300_000, help="car-steps (num_envs per vector step)")
    p.add_argument("--num-envs", type=int, default=8, help="cars: n_cars (4) x trains")
    p.add_argument("--episode-duration", type=float, default=2.56, help="s; the rollout is one episode")
    p.add_argument("--num-threads", type=int, default=1, help="threads stepping the trains")
    p.add_argument("--learning-rate", type=float, default=3e-4)
    p.add_argument("--anneal-lr", type=int, default=1)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--gae-lambda", type=float, default=0.95)
    p.add_argument("--num-minibatches", type=int, default=32)
    p.add_argument("--update-epochs", type=int, default=10)
    p.add_argument("--clip-coef", type=float, default=0.2)
    p.add_argument("--ent-coef", type=float, default=0.0)
    p.add_argument("--vf-coef", type=float, default=0.5)
    p.add_argument("--max-grad-norm", type=float, default=0.5)
    p.add_argument("--out", type=Path, default=Path("experiments/results/cleanrl_ppo_per_car.csv"))
    p.add_argument("--eval-episodes", type=int, default=8,
                   help="trains ridden after training by the policy's mean action and by passive (action 0)")
    p.add_argument("--eval-seed", type=int, default=2_000_000, help="the first evaluation train's seed")
    p.add_argument("--eval-duration", type=float, default=20.0, help="s, each evaluation episode")
    args = p.parse_args()
    if args.eval_episodes < 0:
        p.error(f"--eval-episodes {args.eval_episodes}: must be >= 0 (0: no evaluation)")
    if not (np.isfinite(args.eval_duration) and args.eval_duration > 0):
        p.error(f"--eval-duration {args.eval_duration}: must be a finite number of seconds > 0")
    if args.eval_seed < 0:
        p.error(f"--eval-seed {args.eval_seed}: must be >= 0")
    args.num_steps = int(round(args.episode_duration / CTRL_DT_S)) + 1  # an episode and its reset step
    args.batch_size = args.num_envs * args.num_steps
    args.minibatch_size = args.batch_size // args.num_minibatches
    args.num_iterations = args.total_timesteps // args.batch_size
    if args.num_iterations < 1:
        p.error(f"--total-timesteps {args.total_timesteps}: less than one batch ({args.batch_size})")
    return args


def make_env(args: argparse.Namespace) -> gym.vector.VectorEnv:
    envs = gym.make_vec(args.env_id, num_envs=args.num_envs, episode_duration=args.episode_duration,
                        num_threads=args.num_threads)
    envs = gym.wrappers.vector.RecordEpisodeStatistics(envs)
    envs = gym.wrappers.vector.ClipAction(envs)
    envs = gym.wrappers.vector.NormalizeObservation(envs)
    envs = gym.wrappers.vector.TransformObservation(envs, lambda obs: np.clip(obs, -10, 10))
    envs = gym.wrappers.vector.NormalizeReward(envs, gamma=args.gamma)
    envs = gym.wrappers.vector.TransformReward(envs, lambda r: np.clip(r, -10, 10))
    return envs


EVAL_FIELDS = ["controller", "seed", "car", "sperling_lateral", "sperling_vertical", "d2_max"]


def frozen_normalizer(envs: gym.vector.VectorEnv) -> gym.wrappers.vector.NormalizeObservation:
    """The training stack's observation normaliser (its running statistics)."""
    env = envs
    while not isinstance(env, gym.wrappers.vector.NormalizeObservation):
        env = env.env
    return env


def ride(args: argparse.Namespace, agent: Agent | None, obs_rms, seed: int) -> list[dict]:
    """One train (n_cars sub-envs) for one episode: the agent's mean action on observations
    normalised with the training statistics (frozen), or action 0 (the passive damper) for None;
    each car's Sperling indices and D2 maximum from the episode's end."""
    envs = gym.make_vec(args.env_id, num_envs=4, episode_duration=args.eval_duration, num_threads=args.num_threads)
    envs = gym.wrappers.vector.ClipAction(envs)
    norm = gym.wrappers.vector.NormalizeObservation(envs)
    norm.obs_rms, norm.update_running_mean = copy.deepcopy(obs_rms), False
    envs = gym.wrappers.vector.TransformObservation(norm, lambda obs: np.clip(obs, -10, 10))
    obs, _ = envs.reset(seed=seed)
    rows, done = [], np.zeros(envs.num_envs, dtype=bool)
    while not done.all():
        if agent is None:
            action = np.zeros((envs.num_envs, *envs.single_action_space.shape), dtype=np.float32)
        else:
            with torch.no_grad():
                action = agent.actor_mean(torch.Tensor(obs)).numpy()
        obs, _, terminations, truncations, infos = envs.step(action)
        ended = np.logical_or(terminations, truncations) & ~done
        for c in np.nonzero(ended)[0]:
            mask = infos.get("_episode_summary")
            if mask is None or not mask[c]:
                raise RuntimeError(f"car sub-env {c}: its episode ended without an episode summary")
            summary = infos["episode_summary"]
            rows.append({"controller": "passive" if agent is None else "cleanrl_ppo", "seed": seed,
                         "car": int(infos["car"][c]), **{k: float(summary[k][c]) for k in EVAL_FIELDS[3:]}})
        done |= ended
    envs.close()
    return rows


def layer_init(layer: nn.Linear, std: float = np.sqrt(2), bias_const: float = 0.0) -> nn.Linear:
    torch.nn.init.orthogonal_(layer.weight, std)
    torch.nn.init.constant_(layer.bias, bias_const)
    return layer


class Agent(nn.Module):
    def __init__(self, n_obs: int, n_act: int):
        super().__init__()
        self.critic = nn.Sequential(layer_init(nn.Linear(n_obs, 64)), nn.Tanh(), layer_init(nn.Linear(64, 64)),
                                    nn.Tanh(), layer_init(nn.Linear(64, 1), std=1.0))
        self.actor_mean = nn.Sequential(layer_init(nn.Linear(n_obs, 64)), nn.Tanh(), layer_init(nn.Linear(64, 64)),
                                        nn.Tanh(), layer_init(nn.Linear(64, n_act), std=0.01))
        self.actor_logstd = nn.Parameter(torch.zeros(1, n_act))

    def get_value(self, x: torch.Tensor) -> torch.Tensor:
        return self.critic(x)

    def get_action_and_value(self, x: torch.Tensor, action: torch.Tensor | None = None):
        mean = self.actor_mean(x)
        probs = Normal(mean, torch.exp(self.actor_logstd.expand_as(mean)))
        if action is None:
            action = probs.sample()
        return action, probs.log_prob(action).sum(1), probs.entropy().sum(1), self.critic(x)


FIELDS = ["iteration", "global_step", "wall_time_s", "episodes", "episodic_return_mean", "episodic_return_std",
          "episodic_length_mean", "action_std", "learning_rate", "value_loss", "policy_loss", "approx_kl", "clipfrac"]


def write_csv(path: Path, rows: list[dict]) -> None:
    """The whole curve, through a temporary file, so a reader never sees half of it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    with tmp.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


def main() -> None:  # noqa: C901 - CleanRL's loop, kept in one piece
    args = parse_args()
    random.seed(args.seed)
    rng = np.random.default_rng(args.seed)
    torch.manual_seed(args.seed)
    torch.backends.cudnn.deterministic = True
    torch.set_num_threads(1)
    device = torch.device("cpu")

    envs = make_env(args)
    n_obs, n_act = envs.single_observation_space.shape[0], envs.single_action_space.shape[0]
    agent = Agent(n_obs, n_act).to(device)
    optimizer = torch.optim.Adam(agent.parameters(), lr=args.learning_rate, eps=1e-5)

    shape = (args.num_steps, args.num_envs)
    obs = torch.zeros(shape + (n_obs,))
    actions = torch.zeros(shape + (n_act,))
    logprobs, rewards, dones, values = (torch.zeros(shape) for _ in range(4))

    global_step, start = 0, time.time()
    next_obs_np, _ = envs.reset(seed=args.seed)
    next_obs = torch.Tensor(next_obs_np)
    next_done = torch.zeros(args.num_envs)
    rows: list[dict] = []
    print(f"{args.env_id}: {args.num_envs} cars, obs {n_obs}, actions {n_act}; {args.num_iterations} updates of "
          f"{args.batch_size} samples ({args.num_steps} steps per car)", flush=True)

    for iteration in range(1, args.num_iterations + 1):
        if args.anneal_lr:
            optimizer.param_groups[0]["lr"] = (1.0 - (iteration - 1.0) / args.num_iterations) * args.learning_rate
        ep_returns: list[float] = []
        ep_lengths: list[int] = []
        for step in range(args.num_steps):
            global_step += args.num_envs
            obs[step] = next_obs
            dones[step] = next_done
            with torch.no_grad():
                action, logprob, _, value = agent.get_action_and_value(next_obs)
                values[step] = value.flatten()
            actions[step], logprobs[step] = action, logprob
            next_obs_np, reward, terminations, truncations, infos = envs.step(action.cpu().numpy())
            next_done = torch.Tensor(np.logical_or(terminations, truncations).astype(np.float32))
            rewards[step] = torch.as_tensor(reward, dtype=torch.float32).view(-1)
            next_obs = torch.Tensor(next_obs_np)
            if "episode" in infos:
                mask = infos["_episode"]
                ep_returns += infos["episode"]["r"][mask].tolist()
                ep_lengths += infos["episode"]["l"][mask].tolist()

        with torch.no_grad():  # GAE; an ended episode is not bootstrapped (CleanRL's treatment of truncation)
            next_value = agent.get_value(next_obs).reshape(1, -1)
            advantages = torch.zeros_like(rewards)
            lastgaelam = 0
            for t in reversed(range(args.num_steps)):
                if t == args.num_steps - 1:
                    nextnonterminal, nextvalues = 1.0 - next_done, next_value
                else:
                    nextnonterminal, nextvalues = 1.0 - dones[t + 1], values[t + 1]
                delta = rewards[t] + args.gamma * nextvalues * nextnonterminal - values[t]
                advantages[t] = lastgaelam = delta + args.gamma * args.gae_lambda * nextnonterminal * lastgaelam
            returns = advantages + values

        b_obs, b_logprobs = obs.reshape((-1, n_obs)), logprobs.reshape(-1)
        b_actions, b_advantages = actions.reshape((-1, n_act)), advantages.reshape(-1)
        b_returns, b_values = returns.reshape(-1), values.reshape(-1)
        # NEXT_STEP autoreset: a sample whose observation ended an episode was a reset step (action ignored)
        valid = np.nonzero(dones.reshape(-1).numpy() == 0.0)[0]
        clipfracs, v_loss, pg_loss, approx_kl = [], torch.tensor(0.0), torch.tensor(0.0), torch.tensor(0.0)
        for _ in range(args.update_epochs):
            rng.shuffle(valid)
            for begin in range(0, len(valid), args.minibatch_size):
                mb = valid[begin:begin + args.minibatch_size]
                _, newlogprob, entropy, newvalue = agent.get_action_and_value(b_obs[mb], b_actions[mb])
                logratio = newlogprob - b_logprobs[mb]
                ratio = logratio.exp()
                with torch.no_grad():
                    approx_kl = ((ratio - 1) - logratio).mean()
                    clipfracs.append(((ratio - 1.0).abs() > args.clip_coef).float().mean().item())
                mb_adv = b_advantages[mb]
                mb_adv = (mb_adv - mb_adv.mean()) / (mb_adv.std() + 1e-8)
                pg_loss = torch.max(-mb_adv * ratio,
                                    -mb_adv * torch.clamp(ratio, 1 - args.clip_coef, 1 + args.clip_coef)).mean()
                newvalue = newvalue.view(-1)
                v_unclipped = (newvalue - b_returns[mb]) ** 2
                v_clipped = b_values[mb] + torch.clamp(newvalue - b_values[mb], -args.clip_coef, args.clip_coef)
                v_loss = 0.5 * torch.max(v_unclipped, (v_clipped - b_returns[mb]) ** 2).mean()
                loss = pg_loss - args.ent_coef * entropy.mean() + v_loss * args.vf_coef
                optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), args.max_grad_norm)
                optimizer.step()

        row = {"iteration": iteration, "global_step": global_step, "wall_time_s": round(time.time() - start, 1),
               "episodes": len(ep_returns),
               "episodic_return_mean": float(np.mean(ep_returns)) if ep_returns else float("nan"),
               "episodic_return_std": float(np.std(ep_returns)) if ep_returns else float("nan"),
               "episodic_length_mean": float(np.mean(ep_lengths)) if ep_lengths else float("nan"),
               "action_std": float(agent.actor_logstd.detach().exp().mean()),
               "learning_rate": optimizer.param_groups[0]["lr"],
               "value_loss": v_loss.item(), "policy_loss": pg_loss.item(), "approx_kl": approx_kl.item(),
               "clipfrac": float(np.mean(clipfracs)) if clipfracs else float("nan")}
        rows.append(row)
        write_csv(args.out, rows)
        print(f"update {iteration}/{args.num_iterations} step {global_step} {row['wall_time_s']:.0f}s "
              f"episodes {row['episodes']} return {row['episodic_return_mean']:.3f} "
              f"std(action) {row['action_std']:.3f} kl {row['approx_kl']:.4f}", flush=True)

    obs_rms = copy.deepcopy(frozen_normalizer(envs).obs_rms)
    envs.close()
    first = [r["episodic_return_mean"] for r in rows[:10] if r["episodes"]]
    last = [r["episodic_return_mean"] for r in rows[-10:] if r["episodes"]]
    print(f"mean episodic return, first {len(first)} updates {np.mean(first):.3f}, last {len(last)} updates "
          f"{np.mean(last):.3f}; {time.time() - start:.0f} s; curve in {args.out}")
    # tensors and strings only: torch.load's default (weights_only) reads it back
    tmp = args.out.with_suffix(".pt.tmp")
    torch.save({"agent": agent.state_dict(), "obs_mean": torch.as_tensor(obs_rms.mean),
                "obs_var": torch.as_tensor(obs_rms.var), "args": {k: str(v) for k, v in vars(args).items()}}, tmp)
    os.replace(tmp, args.out.with_suffix(".pt"))
    if args.eval_episodes:
        evaluation = []
        for k in range(args.eval_episodes):
            evaluation += ride(args, agent, obs_rms, args.eval_seed + k) + ride(args, None, obs_rms, args.eval_seed + k)
        path = args.out.with_name(args.out.stem + "_eval.csv")
        tmp = path.with_suffix(".csv.tmp")
        with tmp.open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=EVAL_FIELDS)
            w.writeheader()
            w.writerows(evaluation)
        os.replace(tmp, path)
        mean = {c: {k: np.mean([r[k] for r in evaluation if r["controller"] == c]) for k in EVAL_FIELDS[3:]}
                for c in ("cleanrl_ppo", "passive")}
        print(f"{args.eval_episodes} trains of {args.eval_duration:g} s, seeds {args.eval_seed}...: Sperling "
              + ", ".join(f"{k.split('_')[1]} {mean['cleanrl_ppo'][k]:.3f} against passive's {mean['passive'][k]:.3f} "
                          f"({100 * (mean['cleanrl_ppo'][k] / mean['passive'][k] - 1):+.1f} %)"
                          for k in ("sperling_lateral", "sperling_vertical"))
              + f"; D2 max {mean['cleanrl_ppo']['d2_max']:.3f} ({mean['passive']['d2_max']:.3f}); rows in {path}")


if __name__ == "__main__":
    main()
