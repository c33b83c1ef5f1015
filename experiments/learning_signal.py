"""How much learning signal the env gives: returns by controller, their spread, and one action's effect.

    python experiments/learning_signal.py --out docs/learning/signal      # about 5 min on 2 cores

On MonorailTrain (80 km/h, class B, AW0, 20 s) over irregularity seeds the project uses nowhere else
(3 000 000 + i), every controller runs the same beams:

* passive (hydraulic dampers), MR off (force mode, action 0), random actions in force mode, the
  tuned modal skyhook (force mode), and the damping mode's action 0 (the passive law realised by
  the MR dampers) and random actions in damping mode;
* per episode: the return split into its terms (vertical comfort, lateral comfort, D2), and the
  mean Sperling index of the four cars per direction;
* the share of the return the lateral dampers can move: damping mode on the lateral dampers
  only, held at -1 (MR off) and at +1 (full), against action 0;
* one action's effect: from the damping mode's action 0, the lateral dampers' action is set to +1
  (or -1) for a single control step at several times; the change in the rest of the episode's
  return is set against the per-step reward's standard deviation and the seed-to-seed spread.

Writes ``returns.csv``, ``one_action.csv`` and ``summary.md`` (staged, then moved in whole).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from monorail_env.names import parse_damper_name
from monorail_env.resume import staged_outputs

SEED_BASE = 3_000_000
SCENARIO = {"speed_kmh": 80.0, "track_class": "B", "load_case": "AW0", "episode_duration": 20.0}
TERMS = ("reward_comfort_vertical", "reward_comfort_lateral", "reward_d2")
PERTURB_STEPS = (300, 700, 1100, 1500)


def _env(**kwargs):
    import gymnasium as gym

    import monorail_env  # noqa: F401

    return gym.make("monorail_env:MonorailTrain-v0", max_episode_steps=-1, **{**SCENARIO, **kwargs})


def _rollout(env, policy, seed: int) -> dict:
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    sums = dict.fromkeys(TERMS, 0.0)
    rewards = []
    t = 0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs, t, rng))
        for k in TERMS:
            sums[k] += info[k]
        rewards.append(reward)
        t += 1
        if terminated or truncated:
            break
    s = info["episode_summary"]
    return {**sums, "return": float(np.sum(rewards)), "reward_step_std": float(np.std(rewards)),
            "rewards": np.array(rewards), "W_vertical": float(np.mean(s["sperling_vertical"])),
            "W_lateral": float(np.mean(s["sperling_lateral"])), "d2_max": float(np.max(s["d2_max"]))}


def _controller_episode(name: str, seed: int) -> dict:
    from monorail_env.agents.classical import REQUIRED_ENV_KWARGS, ClassicalPolicy

    zero = None
    if name == "passive":
        env = _env(action_mode="passive")
    elif name in ("mr_off", "random_force"):
        env = _env(action_mode="force")
    elif name == "modal_skyhook":
        env = _env(**REQUIRED_ENV_KWARGS)
        law = ClassicalPolicy(env, "modal_skyhook")
    elif name in ("damping_zero", "random_damping"):
        env = _env(action_mode="damping")
    elif name in ("lateral_damping_off", "lateral_damping_full"):
        env = _env(action_mode="damping", controlled_dampers="lateral")
    else:
        raise ValueError(name)
    n = env.action_space.shape[0]
    zero = np.zeros(n, np.float32)
    if name.startswith("random"):
        def policy(obs, t, rng):
            return rng.uniform(-1.0, 1.0, n).astype(np.float32)
    elif name == "modal_skyhook":
        def policy(obs, t, rng):
            return law.predict(obs)[0]
    elif name == "lateral_damping_off":
        def policy(obs, t, rng):
            return zero - 1.0
    elif name == "lateral_damping_full":
        def policy(obs, t, rng):
            return zero + 1.0
    else:
        def policy(obs, t, rng):
            return zero
    res = _rollout(env, policy, seed)
    env.close()
    res.pop("rewards")
    return {"controller": name, "seed": seed, **res}


def _one_action(seed: int) -> list[dict]:
    """Return change from one control step of +1 / -1 on the lateral dampers, from damping action 0."""
    env = _env(action_mode="damping")
    dampers = [parse_damper_name(n) for n in env.unwrapped.action_names]
    lateral = np.array([d is not None and d.kind == "lateral" for d in dampers])
    base = _rollout(env, lambda obs, t, rng: np.zeros(lateral.size, np.float32), seed)
    rows = []
    for t0 in PERTURB_STEPS:
        for value in (1.0, -1.0):
            def policy(obs, t, rng, t0=t0, value=value):
                a = np.zeros(lateral.size, np.float32)
                if t == t0:
                    a[lateral] = value
                return a
            run = _rollout(env, policy, seed)
            rows.append({"seed": seed, "step": t0, "lateral_action": value,
                         "return_change": float(run["rewards"][t0:].sum() - base["rewards"][t0:].sum()),
                         "next_step_reward_change": float(run["rewards"][t0] - base["rewards"][t0]),
                         "reward_step_std": base["reward_step_std"]})
    env.close()
    return rows


CONTROLLERS = ("passive", "mr_off", "random_force", "modal_skyhook", "damping_zero", "random_damping",
               "lateral_damping_off", "lateral_damping_full")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="runs/learning_signal")
    parser.add_argument("--seeds", type=int, default=6)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    seeds = [SEED_BASE + i for i in range(args.seeds)]
    rows, perturb = [], []
    with ProcessPoolExecutor(max_workers=args.workers, mp_context=mp.get_context("spawn")) as pool:
        futures = {pool.submit(_controller_episode, c, s): "ep" for c in CONTROLLERS for s in seeds}
        futures.update({pool.submit(_one_action, s): "one" for s in seeds[:3]})
        for fut in tqdm(as_completed(futures), total=len(futures), desc="learning signal", unit="run"):
            (rows.append if futures[fut] == "ep" else perturb.extend)(fut.result())
    returns = pd.DataFrame(rows).sort_values(["controller", "seed"])
    one = pd.DataFrame(perturb).sort_values(["seed", "step", "lateral_action"])
    wall = time.perf_counter() - t0

    cols = ["return", *TERMS, "W_vertical", "W_lateral", "d2_max"]
    table = returns.groupby("controller")[cols].agg(["mean", "std"])
    passive = returns[returns.controller == "passive"].set_index("seed")
    lines = ["# Learning signal of MonorailTrain-v0 (and the damping action mode)", "",
             f"`python experiments/learning_signal.py --out {args.out} --seeds {args.seeds}`; "
             f"{wall:.0f} s on {os.cpu_count()} cores; 80 km/h, class B, AW0, 20 s, seeds {seeds[0]}..{seeds[-1]}.",
             "", "## Returns and Sperling by controller (mean and std over seeds)", "",
             "| controller | return | vertical comfort | lateral comfort | D2 | W vertical | W lateral "
             "| ΔW lat vs passive (paired, %) | D2 max |", "|---|---|---|---|---|---|---|---|---|"]
    for c in CONTROLLERS:
        r = table.loc[c]
        mine = returns[returns.controller == c].set_index("seed")
        dlat = 100 * (mine.W_lateral / passive.W_lateral - 1)
        lines.append(f"| {c} | {r[('return', 'mean')]:.0f} ± {r[('return', 'std')]:.0f} | "
                     f"{r[(TERMS[0], 'mean')]:.0f} | {r[(TERMS[1], 'mean')]:.0f} | {r[(TERMS[2], 'mean')]:.1f} | "
                     f"{r[('W_vertical', 'mean')]:.3f} | "
                     f"{r[('W_lateral', 'mean')]:.3f} ± {r[('W_lateral', 'std')]:.3f} | "
                     f"{dlat.mean():+.1f} ({dlat.min():+.1f} … {dlat.max():+.1f}) | {r[('d2_max', 'mean')]:.3f} |")
    lines += ["", "## One action's effect (damping mode, from action 0; lateral dampers only, one step)", "",
              "| statistic | value |", "|---|---|",
              f"| per-step reward std within an episode | {one.reward_step_std.mean():.2f} |",
              f"| return std over seeds (passive) | {passive['return'].std():.0f} |",
              f"| mean abs return change from one step at +1 | "
              f"{one[one.lateral_action > 0].return_change.abs().mean():.2f} |",
              f"| mean abs return change from one step at -1 | "
              f"{one[one.lateral_action < 0].return_change.abs().mean():.2f} |",
              f"| mean abs change of the next step's reward | {one.next_step_reward_change.abs().mean():.3f} |", ""]
    with staged_outputs(args.out) as stage:
        returns.to_csv(stage / "returns.csv", index=False)
        one.to_csv(stage / "one_action.csv", index=False)
        (stage / "summary.md").write_text("\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
