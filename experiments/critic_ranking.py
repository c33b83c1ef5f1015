"""Does an off-policy critic rank two actions as the simulator does? Paired branches from one state.

    python experiments/critic_ranking.py --run "SAC, wide, 100 k=runs/curves/sac_wide150_s0@100000" \
        --out docs/control_operating_range/critic_ranking

An actor-critic's actor moves wherever its critic says an action is better than another. This
measures, at states the policy itself visits, whether the critic's difference between two actions
is the return's. The simulator is deterministic, so a state can be reached twice by replaying its
window from the start with the same actions; there one car's action is set to the actor's mean plus
or minus ``--delta`` along a random direction (the other cars keep theirs) for one control step,
and the deterministic policy drives on for ``--horizon`` steps. The car's discounted return of each
branch (its per-car training reward, gamma the run's) gives the true difference
``dG = G(mu + d) - G(mu - d)``, with nothing random in it but the choice of state; the critic's is
``dQ = Q(s, mu + d) - Q(s, mu - d)`` (the smaller of SAC's twin critics, as its actor reads them).
SAC's critic values the stochastic policy's soft return, the branches drive on with the mean: a
critic that is right about its own target still differs from dG by that, but not in sign at random.
A pair where either branch ends (a lift-off, the window's end) before its horizon is left out and
counted (``dropped`` in the summary).

Reported per run: the correlation of dQ with dG over the states, how often their signs agree, the
spread of each, and the share of dG the first step's reward already holds. A critic an actor can
climb has the signs right well above half the time.

For runs of ``MonorailLine-v1`` whose cars act on every damper (``per_car`` without ``residual``
or ``comfort_relative``). Development seeds 4 100 000 + i (never held-out ones). Writes
``ranking.csv`` (one row per run and state), ``ranking.md`` and ``branches.npz`` (each state's
normalised observation and its two actions, in the CSV's order, with dG, the point, the ``--run``
spec and the settings: ``experiments/critic_fit.py`` scores other critics on them); staged, moved in
whole. A branch sums ``--horizon`` + 1 rewards, the branch step's and the horizon's.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from monorail_env.agents.train import _algorithm
from monorail_env.envs.per_car import CarSlices, car_rewards
from monorail_env.resume import staged_outputs

SEED_BASE = 4_100_000
#: Cars of the line's trains: SB3 counts each car's step, so a checkpoint's name counts 4 per train step.
N_CARS = 4
#: ``per_car`` options that change the learner's reward or actions away from ``car_rewards`` on every damper.
UNSUPPORTED_PER_CAR = ("residual", "comfort_relative", "termination_relative")
#: The seed of the branch points' cars and directions.
CHOICE_SEED = 0


def load_run(spec: str) -> dict[str, Any]:
    """``label=folder@steps`` (train steps of a saved checkpoint) as the model, its VecNormalize and settings."""
    import pickle

    label, _, rest = spec.partition("=")
    folder, _, steps = rest.partition("@")
    run = Path(folder)
    info = json.loads((run / "train_info.json").read_text())
    record = json.loads((run / "env_kwargs.json").read_text())
    per_car = record.get("per_car")
    if info["algo"] != "sac":
        raise ValueError(f"--run {spec!r}: a {info['algo']} run; the measurement reads SAC's actor and twin critics")
    if record["env_id"] != "MonorailLine-v1" or not isinstance(per_car, dict) or set(UNSUPPORTED_PER_CAR) & {
            k for k, v in per_car.items() if v}:
        raise ValueError(f"--run {spec!r}: needs a per-car MonorailLine-v1 run on every damper (per_car a mapping "
                         f"without {list(UNSUPPORTED_PER_CAR)})")
    n = int(steps) * N_CARS  # a train step of each car counts once in SB3 (monorail train's checkpoints)
    stem = run / "checkpoints" / f"{info['algo']}_MonorailLine-v1"
    model = _algorithm(info["algo"]).load(f"{stem}_{n}_steps.zip", device="cpu")
    with open(f"{stem}_vecnormalize_{n}_steps.pkl", "rb") as fh:
        norm = pickle.load(fh)
    return {"label": label, "spec": spec, "model": model, "norm": norm, "env_kwargs": record["env_kwargs"],
            "point_power": float(per_car.get("comfort_point_power", 1.0)), "gamma": float(model.gamma),
            "replay_buffer": Path(f"{stem}_replay_buffer_{n}_steps.pkl")}


def branch(run: dict[str, Any], seed: int, t: int, car: int, offset: np.ndarray | None, horizon: int
           ) -> tuple[float, float, np.ndarray | None, np.ndarray | None]:
    """Replay window ``seed`` under the deterministic policy to step ``t``; there give car ``car`` the
    actor's mean plus ``offset`` (clipped to [-1, 1]; None: the mean itself) for one step, then the
    policy for ``horizon`` steps. Returns the car's discounted return from ``t``, its reward at
    ``t``, the cars' normalised observations at ``t`` and the action car ``car`` was given there
    (both None where the window ended before ``t``); a return of NaN where the window ended before
    ``t + horizon``."""
    import torch

    env = gym.make("monorail_env:MonorailLine-v1", max_episode_steps=-1, **run["env_kwargs"])
    try:
        u = env.unwrapped
        sl = CarSlices(u)
        obs, _ = env.reset(seed=seed)
        g, first, discount = 0.0, float("nan"), 1.0
        at_t: tuple[np.ndarray | None, np.ndarray | None] = (None, None)
        for k in range(t + horizon + 1):
            o = run["norm"].normalize_obs(sl.split_obs(obs)).astype(np.float32)
            with torch.no_grad():
                act = run["model"].actor(torch.as_tensor(o), deterministic=True).numpy()
            if k == t:
                if offset is not None:
                    act[car] = np.clip(act[car] + offset, -1.0, 1.0)
                at_t = (o, act[car].copy())
            obs, _, terminated, truncated, info = env.step(sl.join_actions(act))
            if k >= t:
                r = float(car_rewards(u, info, run["point_power"])[car])
                first = r if k == t else first
                g += discount * r
                discount *= run["gamma"]
            if terminated or truncated:
                return (float("nan") if k < t + horizon else g), first, *at_t
        return g, first, *at_t
    finally:
        env.close()


def smaller_twin_q(model: Any, obs: Any, act: Any) -> Any:
    """SAC's value of each (observation, action) row as its actor reads it: the smaller twin (torch tensors)."""
    import torch

    return torch.min(torch.cat(model.critic(obs, act), dim=1), dim=1).values


def critic_difference(run: dict[str, Any], o: np.ndarray, car: int, a_plus: np.ndarray, a_minus: np.ndarray) -> float:
    import torch

    obs = torch.as_tensor(np.stack([o[car], o[car]]))
    act = torch.as_tensor(np.stack([a_plus, a_minus]).astype(np.float32))
    with torch.no_grad():
        q = smaller_twin_q(run["model"], obs, act).numpy()
    return float(q[0] - q[1])


def measure(run: dict[str, Any], windows: int, times: list[int], delta: float, horizon: int,
            dropped: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per branch point whose two branches both reach their horizon; the others go to ``dropped``."""
    rng = np.random.default_rng(CHOICE_SEED)
    rows = []
    jobs = [(SEED_BASE + w, t) for w in range(windows) for t in times]
    for seed, t in tqdm(jobs, desc=run["label"]):
        car = int(rng.integers(N_CARS))
        direction = rng.normal(size=run["model"].action_space.shape[0])
        direction /= np.linalg.norm(direction)
        # both branches reach the same state; each gives back that state and the action it applied
        g_plus, r_plus, o, a_plus = branch(run, seed, t, car, delta * direction, horizon)
        g_minus, r_minus, _, a_minus = branch(run, seed, t, car, -delta * direction, horizon)
        if o is None or a_plus is None or a_minus is None or not (np.isfinite(g_plus) and np.isfinite(g_minus)):
            dropped.append({"run": run["label"], "seed": seed, "t_step": t})
            continue
        rows.append({"run": run["label"], "seed": seed, "t_step": t, "car": car, "g_plus": g_plus, "g_minus": g_minus,
                     "d_return": g_plus - g_minus, "d_first_reward": r_plus - r_minus,
                     "d_critic": critic_difference(run, o, car, a_plus, a_minus),
                     "observation": o[car], "a_plus": a_plus, "a_minus": a_minus})
    return rows


#: The per-row arrays that go to ``branches.npz`` rather than the CSV (any critic can be scored on them).
BRANCH_ARRAYS = ("observation", "a_plus", "a_minus")


def branch_arrays(rows: list[dict[str, Any]], specs: dict[str, str], delta: float, horizon: int
                  ) -> dict[str, np.ndarray]:
    """The branch points' normalised observations and their two actions, in the CSV's row order, with the
    true return differences, where each point is (window seed, step, car), its run's ``--run`` spec and
    the settings: what ``experiments/critic_fit.py`` scores another critic on (and checks it against)."""
    out = {key: np.stack([r[key] for r in rows]).astype(np.float32) for key in BRANCH_ARRAYS}
    for key in ("d_return", "seed", "t_step", "car", "run"):
        out[key] = np.array([r[key] for r in rows])
    out["run_spec"] = np.array([specs[r["run"]] for r in rows])
    out["delta"], out["horizon"] = np.array(delta), np.array(horizon)
    return out


def summary(df: pd.DataFrame, dropped: pd.DataFrame | None = None) -> pd.DataFrame:
    out = []
    for label, g in df.groupby("run", sort=False):
        lost = 0 if dropped is None or dropped.empty else int((dropped.run == label).sum())
        out.append({"run": label, "states": len(g), "dropped": lost,
                    "corr(dQ, dG)": float(np.corrcoef(g.d_critic, g.d_return)[0, 1]),
                    "rank corr": float(g.d_critic.rank().corr(g.d_return.rank())),
                    "signs agree": float((np.sign(g.d_critic) == np.sign(g.d_return)).mean()),
                    "std dG": float(g.d_return.std()), "std dQ": float(g.d_critic.std()),
                    "first step's share of dG": float(np.median(np.abs(g.d_first_reward) / np.abs(g.d_return)))})
    return pd.DataFrame(out)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", action="append", required=True, help="label=run_folder@train_steps")
    parser.add_argument("--windows", type=int, default=4)
    parser.add_argument("--times", default="300,600,900,1200,1500", help="branch points, control steps of the env")
    parser.add_argument("--delta", type=float, default=0.3, help="the actions' offset from the mean, [-1, 1] scale")
    parser.add_argument("--horizon", type=int, default=250, help="steps after the branch (250: gamma 0.98^250 = 0.006)")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    if not 0.0 < args.delta <= 1.0:
        parser.error(f"--delta = {args.delta}: must be in (0, 1]")
    times = [int(x) for x in args.times.split(",")]
    started = time.perf_counter()
    rows: list[dict[str, Any]] = []
    dropped: list[dict[str, Any]] = []
    specs = {}
    for spec in args.run:
        run = load_run(spec)
        specs[run["label"]] = spec
        rows += measure(run, args.windows, times, args.delta, args.horizon, dropped)
    if not rows:
        raise SystemExit("no branch point was reached: every window ended before its branch")
    arrays = branch_arrays(rows, specs, args.delta, args.horizon)
    df = pd.DataFrame([{k: v for k, v in r.items() if k not in BRANCH_ARRAYS} for r in rows])
    table = summary(df, pd.DataFrame(dropped, columns=["run", "seed", "t_step"]))
    wall = time.perf_counter() - started
    with staged_outputs(args.out) as stage:
        df.to_csv(stage / "ranking.csv", index=False)
        np.savez_compressed(stage / "branches.npz", **arrays)
        (stage / "ranking.md").write_text(
            "# Does the critic rank two actions as the simulator does?\n\n"
            f"`python experiments/critic_ranking.py {' '.join('--run ' + repr(r) for r in args.run)} --windows "
            f"{args.windows} --times {args.times} --delta {args.delta} --horizon {args.horizon} --out {args.out}` "
            f"({wall:.0f} s). Paired branches (mean +- {args.delta} along a random direction, one car, one step) "
            f"on MonorailLine-v1 windows {SEED_BASE} + i.\n\n" + table.to_markdown(index=False, floatfmt=".3g") + "\n")
    print(table.to_string(index=False))


if __name__ == "__main__":
    main()
