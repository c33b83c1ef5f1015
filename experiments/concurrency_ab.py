"""Two source trees' vector-env and PPO throughput, alternating, each measurement in a fresh process.

    python experiments/concurrency_ab.py --baseline /work/base-0dcf2cd --candidate . [--rounds 3]

Why: issue 28 §7 keeps one concurrency mechanism only if it holds at least 90 % of the former
vector-env and PPO throughput "measured in one alternating run". A shared 2-vCPU VM drifts by
20-40 % within minutes, so the two trees take turns: every round runs each measurement for both
trees back to back, the order swapped every round (A B, then B A, ...), and the ratios are taken
from the medians over the rounds.

Each measurement is a new ``python`` (``--python``, default this one: the shared venv's) with
``PYTHONPATH=<tree>``, so that tree's ``monorail_env`` is the one imported (checked: the child
refuses to run on another). Before the rounds each tree runs one warm-up child (the first reset
compiles the numba kernels into their cache; the timed children then load them). Measured, each
timing only its loop (not the imports, the build or the first reset):

* ``vec2`` / ``vec4``: ``gym.make_vec("monorail_env:MonorailTrain-v1", num_envs=N)`` with the id's
  defaults, ``--vector-steps`` vector steps of uniform random actions (a fixed seed, the same for
  both trees) after 20 untimed ones; env steps/s = N * steps / wall.
* ``one``: one ``gym.make("monorail_env:MonorailTrain-v1")`` with the id's defaults (its passive
  twin on a second thread: ``twin_thread``), ``--vector-steps`` steps of the same actions after 20
  untimed ones; env steps/s.
* ``ppo``: SB3 PPO on the per-car recipe (``agents/hyperparams/ppo_per_car.yml``, MonorailTrain-v1:
  4 trains x 4 cars as ``PerCarVecEnv`` sub-envs, VecNormalize, one torch thread), built with
  ``monorail_env.agents.train``'s own ``load_hyperparams``, ``training_env_kwargs`` and
  ``make_envs`` as ``monorail train`` builds it; one untimed update, then ``--ppo-updates`` updates
  (rollouts and gradient steps) timed; train env steps/s = car-steps / cars per train / wall.
  ``--ppo-n-steps`` shortens the rollouts for a smoke run only (the recipe's 256 otherwise).

Prints a table (each round's figure, the medians and candidate / baseline) and writes every
measurement to ``--out`` (CSV, written whole: a temporary file renamed into place).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ENV_ID = "MonorailTrain-v1"
KINDS = ("one", "vec2", "vec4", "ppo")
#: The vector measurements' envs per kind.
NUM_ENVS = {"vec2": 2, "vec4": 4}
#: Untimed vector steps before the timed ones (the first steps after a reset touch fresh memory).
WARM_VECTOR_STEPS = 20
ACTION_SEED = 12345


# ----------------------------------------------------------------------------- the child's side
def _check_tree(tree: str) -> None:
    """Refuse to measure a ``monorail_env`` other than ``tree``'s (a PYTHONPATH that did not win)."""
    import monorail_env

    where = Path(monorail_env.__file__).resolve()
    if Path(tree).resolve() not in where.parents:
        raise SystemExit(f"concurrency_ab child: imported {where}, not the tree {tree}")


def _timed_steps(action_shape: tuple[int, ...], steps: int, step: Any) -> float:
    """Seconds for ``steps`` calls of ``step`` with uniform random actions (``ACTION_SEED``, the same
    for both trees), after ``WARM_VECTOR_STEPS`` untimed ones."""
    import numpy as np

    rng = np.random.default_rng(ACTION_SEED)
    actions = rng.uniform(-1.0, 1.0, (WARM_VECTOR_STEPS + steps, *action_shape)).astype(np.float32)
    for a in actions[:WARM_VECTOR_STEPS]:
        step(a)
    t0 = time.perf_counter()
    for a in actions[WARM_VECTOR_STEPS:]:
        step(a)
    return time.perf_counter() - t0


def _child_vector(num_envs: int, steps: int) -> dict[str, Any]:
    import gymnasium as gym

    venv = gym.make_vec(f"monorail_env:{ENV_ID}", num_envs=num_envs)
    venv.reset(seed=0)
    wall = _timed_steps(venv.action_space.shape, steps, venv.step)  # the vector env resets its envs itself
    threads = getattr(venv.unwrapped, "num_threads", None)
    venv.close()
    return {"steps_per_s": num_envs * steps / wall, "wall_s": wall, "env_steps": num_envs * steps,
            "threads": threads}


def _child_one(steps: int) -> dict[str, Any]:
    import gymnasium as gym

    env = gym.make(f"monorail_env:{ENV_ID}")
    env.reset(seed=0)

    def step(action: Any) -> None:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()

    wall = _timed_steps(env.action_space.shape, steps, step)
    env.close()
    return {"steps_per_s": steps / wall, "wall_s": wall, "env_steps": steps, "threads": None}


def _child_ppo(updates: int, n_steps: int | None) -> dict[str, Any]:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from monorail_env.agents import train as tr

    hp = tr.load_hyperparams("ppo", ENV_ID, str(tr.hyperparams_dir() / "ppo_per_car.yml"))
    per_car = hp.get("per_car", False)
    env_kwargs = tr.training_env_kwargs(dict(hp.get("env_kwargs", {})), per_car, bool(hp.get("lagrangian")))
    n_trains = int(hp.get("n_envs", 1))
    torch.set_num_threads(1)
    env = tr.make_envs(ENV_ID, n_trains, 0, env_kwargs, per_car=per_car)
    cars_per_train = env.num_envs // n_trains
    normalize = hp.get("normalize", False)
    if normalize:
        env = VecNormalize(env, **(normalize if isinstance(normalize, dict) else {}))
    algo_kwargs = {k: v for k, v in hp.items() if k not in tr.NON_ALGO_KEYS}
    if n_steps is not None:  # a smoke run's shorter rollouts (the recipe's batch then spans fewer of them)
        algo_kwargs["n_steps"] = n_steps
    model = PPO(hp.get("policy", "MlpPolicy"), env, seed=0, device="cpu", verbose=0, **algo_kwargs)
    per_update = model.n_steps * env.num_envs  # car-steps
    model.learn(per_update)  # untimed: the first update
    t0 = time.perf_counter()
    model.learn(per_update * updates, reset_num_timesteps=False)
    wall = time.perf_counter() - t0
    env.close()
    train_steps = per_update * updates // cars_per_train
    return {"steps_per_s": train_steps / wall, "wall_s": wall, "env_steps": train_steps, "threads": None}


def _child_warm() -> dict[str, Any]:
    import gymnasium as gym
    import numpy as np

    t0 = time.perf_counter()
    venv = gym.make_vec(f"monorail_env:{ENV_ID}", num_envs=1)
    venv.reset(seed=0)
    for _ in range(3):
        venv.step(np.zeros(venv.action_space.shape, dtype=np.float32))
    venv.close()
    return {"steps_per_s": float("nan"), "wall_s": time.perf_counter() - t0, "env_steps": 3, "threads": None}


def child(kind: str, tree: str, vector_steps: int, ppo_updates: int, ppo_n_steps: int | None) -> int:
    _check_tree(tree)
    if kind == "warm":
        result = _child_warm()
    elif kind == "one":
        result = _child_one(vector_steps)
    elif kind in NUM_ENVS:
        result = _child_vector(NUM_ENVS[kind], vector_steps)
    else:
        result = _child_ppo(ppo_updates, ppo_n_steps)
    print("RESULT " + json.dumps(result))
    return 0


# ---------------------------------------------------------------------------- the parent's side
def _run_child(python: str, tree: Path, kind: str, args: argparse.Namespace) -> dict[str, Any]:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    cmd = [python, str(Path(__file__).resolve()), "--child", kind, "--tree", str(tree),
           "--vector-steps", str(args.vector_steps), "--ppo-updates", str(args.ppo_updates)]
    if args.ppo_n_steps is not None:
        cmd += ["--ppo-n-steps", str(args.ppo_n_steps)]
    done = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True, check=False)
    lines = [line for line in done.stdout.splitlines() if line.startswith("RESULT ")]
    if done.returncode != 0 or not lines:
        raise SystemExit(f"{kind} on {tree} failed (exit {done.returncode}):\n{done.stdout[-2000:]}\n"
                         f"{done.stderr[-4000:]}")
    return json.loads(lines[-1][len("RESULT "):])


def _tree(parser: argparse.ArgumentParser, name: str, value: str) -> Path:
    path = Path(value).resolve()
    if not (path / "monorail_env" / "__init__.py").is_file():
        parser.error(f"{name} {value!r}: not a source tree (no monorail_env/__init__.py in it)")
    return path


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    """All rows or nothing: a temporary file in the same folder, renamed into place."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", help="the baseline source tree (a checkout: it holds monorail_env/)")
    parser.add_argument("--candidate", help="the candidate source tree")
    parser.add_argument("--rounds", type=int, default=3, help="rounds; each runs every kind on both trees")
    parser.add_argument("--kinds", nargs="+", choices=KINDS, default=list(KINDS))
    parser.add_argument("--vector-steps", type=int, default=2000, help="timed vector steps per vec measurement")
    parser.add_argument("--ppo-updates", type=int, default=3, help="timed PPO updates (4096 car-steps each)")
    parser.add_argument("--ppo-n-steps", type=int, default=None,
                        help="rollout steps per sub-env and update (default: the recipe's 256; less for a smoke run)")
    parser.add_argument("--python", default=sys.executable, help="the interpreter of every measurement")
    parser.add_argument("--out", default="experiments/results/concurrency_ab.csv", help="CSV of every measurement")
    parser.add_argument("--child", choices=(*KINDS, "warm"), help=argparse.SUPPRESS)
    parser.add_argument("--tree", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        return child(args.child, args.tree, args.vector_steps, args.ppo_updates, args.ppo_n_steps)
    if args.baseline is None or args.candidate is None:
        parser.error("--baseline and --candidate are both required")
    for name, value in (("--rounds", args.rounds), ("--vector-steps", args.vector_steps),
                        ("--ppo-updates", args.ppo_updates), ("--ppo-n-steps", args.ppo_n_steps or 1)):
        if value < 1:
            parser.error(f"{name} {value}: must be >= 1")
    trees = {"baseline": _tree(parser, "--baseline", args.baseline),
             "candidate": _tree(parser, "--candidate", args.candidate)}
    for label, tree in trees.items():
        warm = _run_child(args.python, tree, "warm", args)
        print(f"warm-up {label} ({tree}): {warm['wall_s']:.1f} s", flush=True)
    rows: list[dict[str, Any]] = []
    t_start = time.perf_counter()
    for r in range(args.rounds):
        order = ["baseline", "candidate"] if r % 2 == 0 else ["candidate", "baseline"]
        for kind in args.kinds:
            for label in order:
                res = _run_child(args.python, trees[label], kind, args)
                rows.append({"round": r + 1, "kind": kind, "tree": label, "path": str(trees[label]),
                             "steps_per_s": round(res["steps_per_s"], 2), "wall_s": round(res["wall_s"], 3),
                             "env_steps": res["env_steps"], "threads": res["threads"]})
                print(f"round {r + 1} {kind:>5} {label:>9}: {res['steps_per_s']:8.1f} env steps/s "
                      f"({res['wall_s']:.1f} s)", flush=True)
    _write_csv(Path(args.out), rows)
    print(f"\n{args.rounds} rounds in {time.perf_counter() - t_start:.0f} s; env steps/s (vec: summed over the "
          f"envs; ppo: train steps, rollouts and updates); {ENV_ID}")
    head = "  ".join(f"r{r + 1:<8}" for r in range(args.rounds))
    print(f"{'kind':<6}{'tree':<11}{head}  {'median':>9}  {'cand/base':>9}")
    for kind in args.kinds:
        medians = {}
        for label in ("baseline", "candidate"):
            values = [row["steps_per_s"] for row in rows if row["kind"] == kind and row["tree"] == label]
            medians[label] = statistics.median(values)
            cells = "  ".join(f"{v:<9.1f}" for v in values)
            ratio = f"{medians['candidate'] / medians['baseline']:>9.3f}" if label == "candidate" else ""
            print(f"{kind:<6}{label:<11}{cells}  {medians[label]:>9.1f}  {ratio}")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
