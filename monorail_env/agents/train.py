"""``monorail train --algo ppo|sac|td3|tqc|crossq --env <id>``: train an SB3 agent on a monorail environment.

Hyperparameters come from ``agents/hyperparams/<algo>.yml`` keyed by env id, in the
rl-baselines3-zoo format (so ``python -m rl_zoo3.train --gym-packages monorail_env ...`` reads the
same file). The run folder gets: ``model.zip`` (``PPO.load``/``SAC.load``), ``vecnormalize.pkl``
(observation statistics, when normalised), ``env_kwargs.json`` (the env it was trained on),
``train_info.json`` (command, seed, wall time, versions), ``evaluations.npz`` and ``best_model.zip``
from the evaluation callback on held-out seeds, ``checkpoints/`` and TensorBoard logs in ``tb/`` (with
TensorBoard installed, the ``tensorboard`` extra); with a ``lagrangian`` entry, ``lagrangian.csv``
(the D2 penalty's multiplier after every rollout, agents/constrained.py). The envs it learns on
build the reward terms and the episode's end of a step's ``info`` only (``TRAINING_INFO_LEVEL``),
unless the run reads more; the evaluation envs build all of it.
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import json
import logging
import math
import os
import platform
import re
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import yaml

from ..resources import packaged_hyperparams

if TYPE_CHECKING:  # stable-baselines3 and torch are imported where used: `import monorail_env` stays light
    from stable_baselines3 import SAC
    from stable_baselines3.common.vec_env import VecEnv

    from ..envs.per_car import CarSlices

ALGOS = ("ppo", "sac", "tqc", "crossq", "td3", "vtrace")
#: The off-policy ones with an SB3 replay buffer, saved beside each checkpoint; ``actor_init`` applies
#: (``vtrace`` replays whole rollouts in memory instead, not saved: agents/vtrace.py).
OFF_POLICY_ALGOS = ("sac", "tqc", "crossq", "td3")
#: The off-policy ones with a deterministic actor, which explore by ``noise_type`` / ``noise_std``.
DETERMINISTIC_ALGOS = ("td3",)
#: rl-baselines3-zoo's exploration-noise kinds (its ``noise_type`` key) and SB3's classes for them.
NOISE_TYPES = {"normal": "NormalActionNoise", "ornstein-uhlenbeck": "OrnsteinUhlenbeckActionNoise"}
#: Seeds of the evaluation episodes start here: never used for training (held out).
EVAL_SEED_OFFSET = 1_000_000
#: Keys of a zoo hyperparameter entry that are not arguments of the algorithm's constructor.
NON_ALGO_KEYS = ("n_envs", "n_timesteps", "policy", "normalize", "env_kwargs", "frame_stack", "env_wrapper", "per_car",
                 "callback", "vec_env_wrapper", "monitor_kwargs", "normalize_kwargs", "lagrangian", "init_from",
                 "actor_init", "clone_from", "conservative_critic", "noise_type", "noise_std", "advantage_weighted")


def hyperparams_dir() -> Path:
    return packaged_hyperparams()


def _safe_eval(text: str) -> Any:
    """Evaluate a zoo ``policy_kwargs``/``normalize`` string: literals and ``dict(...)``/``nn.X`` only."""
    import torch.nn as nn

    tree = ast.parse(text, mode="eval")
    allowed_calls = {"dict"}

    def ev(node: ast.AST | None) -> Any:  # None: a ``**x`` key in a dict display, refused below
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in allowed_calls:
            if node.args:
                raise ValueError(f"policy_kwargs: positional arguments are not allowed in {text!r}")
            return {kw.arg: ev(kw.value) for kw in node.keywords}
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "nn":
            return getattr(nn, node.attr)
        if isinstance(node, ast.Dict):
            return {ev(k): ev(v) for k, v in zip(node.keys, node.values, strict=True)}
        if isinstance(node, ast.List):
            return [ev(e) for e in node.elts]
        if isinstance(node, ast.Tuple):
            return tuple(ev(e) for e in node.elts)
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return -ev(node.operand)
        raise ValueError(f"{text!r}: only literals, dict(...) and nn.<Layer> are allowed")

    return ev(tree.body)


#: Hyperparameters that may be a schedule, written as rl-zoo3 does: ``lin_<initial value>``.
SCHEDULE_KEYS = ("learning_rate", "clip_range")


@dataclass(frozen=True)
class LinearSchedule:
    """rl-zoo3's ``lin_<x>``: x at the start of training, falling linearly to 0 at the end (SB3 calls
    it with the progress remaining, 1 -> 0)."""

    initial: float

    def __call__(self, progress_remaining: float) -> float:
        return progress_remaining * self.initial

    def __str__(self) -> str:
        return f"lin_{self.initial:g}"


def _schedule(key: str, value: Any) -> Any:
    if not (isinstance(value, str) and value.startswith("lin_")):
        return value
    try:
        initial = float(value[4:])
    except ValueError:
        initial = float("nan")
    if not (initial > 0 and initial < float("inf")):
        raise ValueError(f"{key} = {value!r}: a schedule is written lin_<initial value>, e.g. lin_3e-4")
    return LinearSchedule(initial)


def load_hyperparams(algo: str, env_id: str, conf_file: str | None = None) -> dict[str, Any]:
    """The zoo entry for ``env_id`` (YAML anchors resolved), with its strings evaluated."""
    if algo not in ALGOS:
        raise ValueError(f"algo = {algo!r}: allowed values are {list(ALGOS)}")
    path = Path(conf_file) if conf_file else hyperparams_dir() / f"{algo}.yml"
    if not path.is_file():
        raise ValueError(f"hyperparameter file {str(path)!r} does not exist")
    data = yaml.safe_load(path.read_text()) or {}
    if env_id not in data:
        raise ValueError(f"env = {env_id!r}: {path} has no entry for it; entries: {sorted(data)}")
    hp = dict(data[env_id])
    for key in ("policy_kwargs", "normalize"):
        if isinstance(hp.get(key), str):
            hp[key] = _safe_eval(hp[key])
    for key in SCHEDULE_KEYS:
        if key in hp:
            hp[key] = _schedule(key, hp[key])
    return hp


def wrapper_spec(spec: Any) -> tuple[type, dict[str, Any]] | None:
    """A zoo ``env_wrapper`` entry ("module.Class" or {"module.Class": {kwargs}}) as (class, kwargs)."""
    import importlib

    if spec is None:
        return None
    kwargs: dict[str, Any]
    if isinstance(spec, str):
        path, kwargs = spec, {}
    elif isinstance(spec, dict) and len(spec) == 1:
        path, kwargs = next(iter(spec.items()))
        kwargs = dict(kwargs or {})
    else:
        raise ValueError(f"env_wrapper = {spec!r}: expected 'module.Class' or {{'module.Class': {{kwargs}}}}")
    module, _, name = path.rpartition(".")
    if not module.startswith("monorail_env."):
        raise ValueError(f"env_wrapper = {path!r}: only wrappers from monorail_env are loaded")
    return getattr(importlib.import_module(module), name), kwargs


#: The ``info_level`` of the envs ``monorail train`` learns on, where the run reads nothing of a
#: step's ``info`` but the episode's end (SB3's Monitor and the summaries): "minimal" skips building
#: the per-damper and per-car arrays (docs/scaling.md §3). The evaluation envs keep "full".
TRAINING_INFO_LEVEL = "minimal"


def training_env_kwargs(env_kwargs: dict[str, Any], per_car: Any, lagrangian: bool) -> dict[str, Any]:
    """The kwargs of the envs a run learns on: ``env_kwargs`` with ``info_level`` TRAINING_INFO_LEVEL,
    unless ``env_kwargs`` sets it, or the run reads the full info (the per-car view, the
    ``lagrangian`` multiplier, which need "full")."""
    if "info_level" in env_kwargs or per_car or lagrangian:
        return dict(env_kwargs)
    return {**env_kwargs, "info_level": TRAINING_INFO_LEVEL}


def _default_info_level() -> str:
    """The env's own ``info_level`` default (``envs.settings.EnvSettings``), where a run sets none."""
    from ..envs.settings import EnvSettings

    return EnvSettings().info_level


def env_kwargs_for_vec_env(env_kwargs: dict[str, Any], vec_env: str) -> dict[str, Any]:
    """``env_kwargs`` for envs stepped by ``vec_env``: in processes ("subproc", one per env) each env
    steps its passive twin in turn (``twin_thread=False``: the processes already take the cores),
    unless ``env_kwargs`` says otherwise; unchanged for the in-process vec envs."""
    if vec_env == "subproc" and "twin_thread" not in env_kwargs:
        return {**env_kwargs, "twin_thread": False}
    return dict(env_kwargs)


#: SB3 vec envs ``monorail train`` can step its envs with: "auto" (see ``resolve_vec_env``), in
#: turn (DummyVecEnv), on threads (ThreadedVecEnv, envs/vector_sb3.py: the same numbers bit for
#: bit), or in processes (SubprocVecEnv).
VEC_ENVS = ("auto", "dummy", "threaded", "subproc")


def resolve_vec_env(vec_env: str, n_envs: int, cpu_count: int | None = None) -> str:
    """The vec env that ``vec_env`` stands for with ``n_envs`` envs on ``cpu_count`` cores (default:
    this machine's): "auto" is "threaded" with two envs or more on two cores or more, else "dummy"
    (the threaded one gives DummyVecEnv's numbers bit for bit, faster wherever a second core can
    step the physics: docs/scaling.md §4); the others stand for themselves."""
    if vec_env not in VEC_ENVS:
        raise ValueError(f"vec_env = {vec_env!r}: allowed values are {list(VEC_ENVS)}")
    if vec_env != "auto":
        return vec_env
    cores = os.cpu_count() if cpu_count is None else cpu_count
    return "threaded" if n_envs >= 2 and (cores or 1) >= 2 else "dummy"


def per_car_options(per_car: bool | dict[str, Any]) -> dict[str, Any]:
    """``PerCarVecEnv``'s keyword arguments from a ``per_car`` entry: its mapping, with a ``residual``
    entry (``{law, residual_scale, ...}``: each car's agent corrects that law) as the ``action_base``."""
    options = dict(per_car) if isinstance(per_car, dict) else {}
    if "residual" in options:
        from .residual import per_car_law_residual

        options["action_base"] = per_car_law_residual(options.pop("residual"))
    return options


def make_envs(env_id: str, n_envs: int, seed: int, env_kwargs: dict[str, Any], subproc: bool = False,
              env_wrapper: Any = None, per_car: bool | dict[str, Any] = False, vec_env: str = "auto"):
    """A VecEnv of ``n_envs`` envs (``vec_env``: one of ``VEC_ENVS``; ``subproc=True`` is "subproc");
    with ``per_car`` one of their cars per sub-env (``PerCarVecEnv``, whose trains step on threads)."""
    vec_env = resolve_vec_env(vec_env, n_envs)
    subproc = subproc or vec_env == "subproc"
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    import monorail_env  # noqa: F401  (registers the ids)

    if per_car:
        import gymnasium as gym

        from ..envs.per_car import PerCarVecEnv

        if env_wrapper or subproc:
            raise ValueError("per_car runs every train in one process and takes no env_wrapper")
        options = per_car_options(per_car)  # e.g. {comfort_point_power: 4}
        venv = PerCarVecEnv([lambda: gym.make(f"monorail_env:{env_id}", **env_kwargs) for _ in range(n_envs)],
                            **options)
        venv.seed(seed)
        return venv

    from ..envs.vector_sb3 import ThreadedVecEnv

    kwargs = {"start_method": "spawn"} if subproc else None
    cls = SubprocVecEnv if subproc else ThreadedVecEnv if vec_env == "threaded" else DummyVecEnv
    wrapper = wrapper_spec(env_wrapper)
    env_kwargs = env_kwargs_for_vec_env(env_kwargs, "subproc" if subproc else vec_env)
    return make_vec_env(f"monorail_env:{env_id}", n_envs=n_envs, seed=seed, env_kwargs=env_kwargs,
                        vec_env_cls=cls, vec_env_kwargs=kwargs,
                        wrapper_class=wrapper[0] if wrapper else None,
                        wrapper_kwargs=wrapper[1] if wrapper else None)


def held_out_eval_callback(eval_env: Any, curve_path: Path, eval_seed: int, agents_per_episode: int = 1,
                           **kwargs: Any):
    """SB3's EvalCallback on the same held-out beams at every evaluation (the eval env is reseeded
    first), which also appends each episode's Sperling indices and D2 maximum (means over the cars)
    to ``curve_path`` (CSV): the learning curve in the field's units. It evaluates once before
    training too, so the curve starts where the untrained policy starts. With per-car agents
    (``agents_per_episode`` cars) an episode's return is the mean of its cars' returns."""
    from stable_baselines3.common.callbacks import EvalCallback
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import sync_envs_normalization

    class HeldOutEvalCallback(EvalCallback):
        def _on_training_start(self) -> None:
            self._summaries: list[dict[str, Any]] = []
            if self.num_timesteps > 0:  # a resumed run: its curve so far is on disk already
                return
            if self.model.get_vec_normalize_env() is not None:
                sync_envs_normalization(self.training_env, self.eval_env)
            self.eval_env.seed(eval_seed)
            rewards, _ = evaluate_policy(self.model, self.eval_env, n_eval_episodes=self.n_eval_episodes,
                                         deterministic=self.deterministic, return_episode_rewards=True,
                                         callback=self._log_success_callback)
            self._write(cast(list[float], rewards))  # a list, with return_episode_rewards=True

        def _on_step(self) -> bool:
            due = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
            if due:
                self.eval_env.seed(eval_seed)
                self._summaries = []
            keep_going = super()._on_step()
            if due:
                self._write(self.evaluations_results[-1])
            return keep_going

        def _log_success_callback(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
            super()._log_success_callback(locals_, globals_)
            if locals_["done"] and "episode_summary" in locals_["info"]:
                self._summaries.append(locals_["info"]["episode_summary"])

        def _write(self, rewards: list[float]) -> None:
            import pandas as pd

            rewards = np.asarray(rewards, dtype=float).reshape(-1, agents_per_episode).mean(axis=1)
            rows = [{"timesteps": self.num_timesteps // agents_per_episode, "episode": i, "return": float(r),
                     "sperling_lateral": float(np.mean(sm["sperling_lateral"])),
                     "sperling_vertical": float(np.mean(sm["sperling_vertical"])),
                     "d2_max": float(np.max(sm["d2_max"]))}
                    for i, (r, sm) in enumerate(zip(rewards, self._summaries, strict=False))]
            self._summaries = []
            # the whole curve rewritten and moved into place: a kill never leaves half a line
            old = pd.read_csv(curve_path) if curve_path.is_file() else None
            new = pd.DataFrame(rows)
            if old is not None:
                new = pd.concat([old[old.timesteps < new.timesteps.min()], new], ignore_index=True)
            tmp = curve_path.with_name(f".{curve_path.name}.tmp")
            new.to_csv(tmp, index=False)
            os.replace(tmp, curve_path)

    return HeldOutEvalCallback(eval_env, **kwargs)


def tensorboard_log(folder: Path) -> str | None:
    """SB3's ``tensorboard_log`` for a run: ``folder`` when TensorBoard (the ``tensorboard`` extra) is
    installed, else None (SB3 refuses a log folder without it), with one log note."""
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        logging.getLogger("monorail_env").warning(
            "tensorboard is not installed: no TensorBoard logs (pip install 'monorail-env[tensorboard]')")
        return None
    return str(folder)


def saved_checkpoints(folder: Path, prefix: str) -> list[tuple[int, Path, Path]]:
    """CheckpointCallback's ``<prefix>_<steps>_steps.zip`` in ``folder``, each with the path its
    VecNormalize would have (``<prefix>_vecnormalize_<steps>_steps.pkl``, which may be absent), as
    (SB3 steps, model, statistics) in step order."""
    found = []
    for path in folder.glob(f"{prefix}_*_steps.zip"):
        m = re.fullmatch(rf"{re.escape(prefix)}_(\d+)_steps\.zip", path.name)
        if m:
            found.append((int(m[1]), path, path.with_name(f"{prefix}_vecnormalize_{m[1]}_steps.pkl")))
    return sorted(found)


def latest_checkpoint(folder: Path, prefix: str) -> tuple[Path, int] | None:
    """The newest ``<prefix>_<steps>_steps.zip`` of CheckpointCallback in ``folder``, with its steps."""
    found = saved_checkpoints(folder, prefix)
    return (found[-1][1], found[-1][0]) if found else None


def run_checkpoints(run: str | os.PathLike[str], final_steps: int | None = None) -> dict[int, tuple[Path, Path]]:
    """Every saved policy of a ``train`` run folder by its train steps (the count of ``--timesteps``
    and of ``learning_curve.csv``): its checkpoints and the final ``model.zip`` (at ``final_steps``,
    by default the run's ``train_info.json`` timesteps), each as (model, VecNormalize statistics; the
    latter may be absent). Checkpoints count SB3 timesteps, for one agent per car cars x train steps.
    Where a checkpoint was saved at the final step it is the one listed there: it holds the weights
    the run's validation evaluated at that step, where ``model.zip`` may hold one more update (SB3
    finishes the rollout it is in, e.g. 300 032 train steps for 300 000)."""
    run = Path(run)
    info = json.loads((run / "train_info.json").read_text())
    record = json.loads((run / "env_kwargs.json").read_text())
    default_cars = 1 if info["env_id"].startswith("MonorailSingleCar") else 4
    n_cars = int(record.get("env_kwargs", {}).get("n_cars", default_cars)) if record.get("per_car") else 1
    saved = {}
    if (run / "model.zip").is_file():
        saved[int(info["timesteps"]) if final_steps is None else int(final_steps)] = (
            run / "model.zip", run / "vecnormalize.pkl")
    for sb3_steps, path, norm in saved_checkpoints(run / "checkpoints", f"{info['algo']}_{info['env_id']}"):
        saved[sb3_steps // n_cars] = (path, norm)  # at the final step, the checkpoint replaces model.zip
    return dict(sorted(saved.items()))


#: Files of a run folder that a policy needs (``load_policy``), besides its model and statistics.
RUN_RECORD_FILES = ("env_kwargs.json", "train_info.json")


def checkpoint_run_folder(run: str | os.PathLike[str], label: str, model: str | os.PathLike[str],
                          norm: str | os.PathLike[str], into: str | os.PathLike[str]) -> Path:
    """A run folder (what ``<algo>:<folder>`` reads) holding one saved policy of ``run`` (``model``,
    its statistics ``norm`` where present, and the run's records), as ``into/<label>_<digest>``, the
    digest of the run's path and of every file it holds: kept if present, so a rerun reuses it; a
    retrained run, whose files differ, and a copy of a run elsewhere each get a folder of their own."""
    run, model, norm, into = Path(run), Path(model), Path(norm), Path(into)
    sources = {"model.zip": model, **({"vecnormalize.pkl": norm} if norm.is_file() else {}),
               **{name: run / name for name in RUN_RECORD_FILES}}
    digest = hashlib.sha256(str(run.resolve()).encode())  # two copies of one run are two runs
    for name, path in sources.items():
        digest.update(b"\0" + name.encode() + b"\0" + path.read_bytes())
    folder = into / f"{label}_{digest.hexdigest()[:12]}"
    if not (folder / "model.zip").is_file():
        into.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=".ckpt.", dir=into))
        try:
            for name, path in sources.items():
                shutil.copy(path, stage / name)
            shutil.rmtree(folder, ignore_errors=True)
            stage.rename(folder)
        finally:
            shutil.rmtree(stage, ignore_errors=True)
    return folder


def select_checkpoint(run: str | os.PathLike[str], out: str | os.PathLike[str],
                      metric: str = "sperling_lateral", max_d2: float | None = None) -> dict[str, Any]:
    """Early stopping by the run's own validation curve: copy to ``out`` (a run folder ``load_policy``
    reads) the saved policy whose held-out validation ``metric`` (a ``learning_curve.csv`` column,
    lower is better, mean over the evaluation's episodes) was best among the steps a checkpoint
    exists for (the final model included). With ``max_d2``, only steps whose largest validation
    ``d2_max`` is at most that value are candidates (a controller must not trade overturning margin
    for comfort; e.g. passive's value on the same beams, ``held_out_reference``). The evaluation
    seeds of ``monorail evaluate`` are never read: the validation beams are the run's own
    (seed + EVAL_SEED_OFFSET)."""
    import pandas as pd

    run, out = Path(run), Path(out)
    curve = pd.read_csv(run / "learning_curve.csv")
    if metric not in curve.columns:
        raise ValueError(f"metric = {metric!r}: not a learning_curve.csv column; columns are {list(curve.columns)}")
    per_step = curve.groupby("timesteps")[metric].mean()
    final = int(per_step.index.max())
    d2_per_step = _d2_per_step(curve, max_d2)
    saved = {steps: files for steps, files in run_checkpoints(run, final).items() if steps in per_step.index}
    if not saved:
        raise ValueError(f"run = {str(run)!r}: no saved policy (model.zip or a checkpoint) at a step its "
                         f"learning_curve.csv evaluated ({sorted(int(k) for k in per_step.index)})")
    if max_d2 is not None:
        saved = {k: v for k, v in saved.items() if d2_per_step[k] <= max_d2}
        if not saved:
            raise ValueError(f"max_d2 = {max_d2!r}: no saved step of {run} keeps its validation D2 max at or "
                             f"below it (the lowest is {d2_per_step.min():.4f})")
    best = min(saved, key=lambda k: (per_step[k], -k))
    model, norm = saved[best]
    staged = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent if out.parent.exists() else None))
    try:
        shutil.copy(model, staged / "model.zip")
        if norm.is_file():
            shutil.copy(norm, staged / "vecnormalize.pkl")
        for name in RUN_RECORD_FILES:
            shutil.copy(run / name, staged / name)
        curve.to_csv(staged / "learning_curve.csv", index=False)
        chosen = {"run": str(run), "metric": metric, "steps": int(best), "value": float(per_step[best]),
                  "final_steps": final, "final_value": float(per_step[final]),
                  "candidates": {int(k): float(per_step[k]) for k in sorted(saved)}}
        if max_d2 is not None:
            chosen |= {"max_d2": float(max_d2), "d2_max": float(d2_per_step[best]),
                       "candidates_d2_max": {int(k): float(d2_per_step[k]) for k in sorted(saved)}}
        (staged / "selected_checkpoint.json").write_text(json.dumps(chosen, indent=2))
        out.mkdir(parents=True, exist_ok=True)
        for path in staged.iterdir():
            os.replace(path, out / path.name)
    finally:
        shutil.rmtree(staged, ignore_errors=True)
    return chosen


def _d2_per_step(curve: Any, max_d2: float | None) -> Any:
    """The largest validation D2 per evaluated step, when a D2 ceiling is asked for."""
    if max_d2 is None:
        return None
    if not (isinstance(max_d2, (int, float)) and math.isfinite(max_d2) and 0.0 < max_d2):
        raise ValueError(f"max_d2 = {max_d2!r}: must be a finite positive number (the largest D2 allowed)")
    if "d2_max" not in curve.columns:
        raise ValueError(f"max_d2 = {max_d2!r}: the run's learning_curve.csv has no d2_max column")
    return curve.groupby("timesteps")["d2_max"].max()


def held_out_reference(controller: str, seed: int, episodes: int, env_id: str = "MonorailTrain-v1",
                       env_kwargs: dict[str, Any] | None = None) -> dict[str, float]:
    """A fixed controller (``agents.fixed``: passive, a classical law, the LQR oracle) on the held-out
    beams of a ``train`` run with this seed (reseeded as its evaluation callback reseeds them):
    mean lateral and vertical Sperling and the largest D2, for lines beside a learning curve."""
    import gymnasium as gym

    import monorail_env  # noqa: F401

    from ..envs.settings import without_passive_twin
    from . import fixed

    kwargs = {**without_passive_twin(env_kwargs or {}), **fixed.env_kwargs_for(controller)}
    env = gym.make(f"monorail_env:{env_id}", **kwargs)
    law = fixed.make_policy(controller, env)
    lat, vert, d2 = [], [], []
    for e in range(episodes):
        sm = fixed.ride_episode(env, law, seed + EVAL_SEED_OFFSET if e == 0 else None)["episode_summary"]
        lat.append(np.mean(sm["sperling_lateral"]))
        vert.append(np.mean(sm["sperling_vertical"]))
        d2.append(np.max(sm["d2_max"]))
    env.close()
    return {"sperling_lateral": float(np.mean(lat)), "sperling_vertical": float(np.mean(vert)),
            "d2_max": float(np.max(d2))}


def train(algo: str, env_id: str, out: Path, *, timesteps: int | None = None, seed: int = 0,
          conf_file: str | None = None, n_envs: int | None = None, eval_freq: int = 10_000,
          eval_episodes: int = 3, save_freq: int = 50_000, subproc: bool = False, progress: bool = True,
          vec_env: str = "auto",
          extra_env_kwargs: dict[str, Any] | None = None) -> dict[str, Any]:
    """Train and save; returns the train_info record."""
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    hp = load_hyperparams(algo, env_id, conf_file)
    conservative = _conservative_callbacks(algo, hp)  # checked before any env or teacher is loaded
    clone = _clone_spec(algo, hp)
    awac = _advantage_weighted_spec(algo, hp, clone)
    teacher = _load_teacher(clone["run"], env_id) if clone is not None else None
    env_kwargs = {**hp.get("env_kwargs", {}), **(extra_env_kwargs or {})}
    n = int(n_envs or hp.get("n_envs", 1))
    total = int(timesteps if timesteps is not None else float(hp.get("n_timesteps", 1e5)))
    if total < 1:
        raise ValueError(f"timesteps = {total}: must be >= 1")
    set_random_seed(seed)
    torch.set_num_threads(1)
    env_wrapper = hp.get("env_wrapper")
    per_car = hp.get("per_car", False)  # true, or a mapping of PerCarVecEnv options
    learn_kwargs = training_env_kwargs(env_kwargs, per_car, bool(hp.get("lagrangian")))
    vec_env = "subproc" if subproc else resolve_vec_env(vec_env, n)
    env = make_envs(env_id, n, seed, learn_kwargs, subproc, env_wrapper, per_car, vec_env=vec_env)
    eval_env = make_envs(env_id, 1, seed + EVAL_SEED_OFFSET, env_kwargs, env_wrapper=env_wrapper, per_car=per_car)
    # per car: every car is a sub-env, so SB3 counts car-steps; budgets and the curve count train steps
    agents_per_episode = eval_env.num_envs if per_car else 1
    eval_episodes *= agents_per_episode
    normalize = hp.get("normalize", False)
    if normalize:
        norm_kwargs = normalize if isinstance(normalize, dict) else {}
        env = VecNormalize(env, **norm_kwargs)
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False,
                                **{k: v for k, v in norm_kwargs.items() if k != "norm_reward"})
    algo_kwargs = algorithm_kwargs(algo, hp, int(np.prod(env.action_space.shape)))
    cls = _algorithm(algo)
    out.mkdir(parents=True, exist_ok=True)
    for stale in out.glob(".train.*"):  # staging folders of a run that was killed
        shutil.rmtree(stale, ignore_errors=True)
    ckpt_dir, state = out / "checkpoints", out / ".train_state"
    prefix = f"{algo}_{env_id}"
    resume_from = latest_checkpoint(ckpt_dir, prefix) if not (out / "model.zip").exists() else None
    if resume_from is None:  # a fresh run: nothing of an earlier one may mix into it
        shutil.rmtree(ckpt_dir, ignore_errors=True)
        shutil.rmtree(state, ignore_errors=True)
    state.mkdir(exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=".train.", dir=out))
    wall_before = 0.0
    clone_record: dict[str, Any] = {}
    tb_log = tensorboard_log(out / "tb")
    if resume_from is not None:
        steps_done = resume_from[1]
        model = cls.load(resume_from[0], env=env, device="cpu", tensorboard_log=tb_log)
        if normalize:
            saved = VecNormalize.load(str(ckpt_dir / f"{prefix}_vecnormalize_{steps_done}_steps.pkl"), env.venv)
            env.obs_rms, env.ret_rms = saved.obs_rms, saved.ret_rms
        buffer = ckpt_dir / f"{prefix}_replay_buffer_{steps_done}_steps.pkl"
        if algo in OFF_POLICY_ALGOS and buffer.is_file():
            cast("SAC", model).load_replay_buffer(buffer)
        if (state / "wall_time_s").is_file():
            wall_before = float((state / "wall_time_s").read_text())
        if (state / "clone.json").is_file():
            clone_record = json.loads((state / "clone.json").read_text())
        print(f"resuming from {resume_from[0].name} ({steps_done // agents_per_episode} of {total} steps)")
    else:
        model = cls(hp.get("policy", "MlpPolicy"), env, seed=seed, device="cpu", verbose=0,
                    tensorboard_log=tb_log, **algo_kwargs)
        clone_record = _initialise(model, env if normalize else None, hp, clone, teacher, seed)
        (state / "clone.json").write_text(json.dumps(clone_record))  # a resumed run's train_info keeps it

    class WallClock(CheckpointCallback):
        """Checkpoints (model, VecNormalize, SAC's replay buffer) plus the wall time spent so far."""

        def _on_step(self) -> bool:
            keep_going = super()._on_step()
            if self.n_calls % self.save_freq == 0:
                tmp = state / ".wall_time_s.tmp"
                tmp.write_text(f"{wall_before + time.perf_counter() - t0:.3f}")
                os.replace(tmp, state / "wall_time_s")
            return keep_going

    callbacks = [
        held_out_eval_callback(eval_env, state / "learning_curve.csv", seed + EVAL_SEED_OFFSET, agents_per_episode,
                               n_eval_episodes=eval_episodes, eval_freq=max(1, eval_freq // n),
                               best_model_save_path=str(stage), log_path=str(stage), deterministic=True, verbose=0),
        WallClock(save_freq=max(1, save_freq // n), save_path=str(ckpt_dir), name_prefix=prefix,
                  save_vecnormalize=bool(normalize), save_replay_buffer=algo in OFF_POLICY_ALGOS),
    ]
    lagrangian = _lagrangian(hp, env_kwargs, state / "lagrangian.csv", agents_per_episode)
    callbacks += lagrangian
    callbacks += _actor_callbacks(clone, teacher, awac, agents_per_episode)
    callbacks += conservative
    t0 = time.perf_counter()
    try:
        remaining = total * agents_per_episode - (model.num_timesteps if resume_from is not None else 0)
        model.learn(total_timesteps=max(remaining, 0), callback=CallbackList(callbacks), progress_bar=progress,
                    tb_log_name=prefix, reset_num_timesteps=resume_from is None)
        wall = wall_before + time.perf_counter() - t0
        _copy_records(state, stage)
        model.save(stage / "model.zip")
        if normalize:
            env.save(str(stage / "vecnormalize.pkl"))
        (stage / "env_kwargs.json").write_text(json.dumps(
            {"env_id": env_id, "env_kwargs": env_kwargs, "env_wrapper": env_wrapper, "per_car": per_car}, indent=2))
        info = {
            "algo": algo, "env_id": env_id, "timesteps": total, "seed": seed, "n_envs": n,
            "vec_env": "per_car" if per_car else vec_env,
            "wall_time_s": wall, "steps_per_s": total / wall, "command": " ".join(sys.argv),
            "training_info_level": learn_kwargs.get("info_level", _default_info_level()),
            "resumed_from": resume_from[0].name if resume_from is not None else None,
            "training_conditions": training_conditions({"env_id": env_id, "env_kwargs": env_kwargs}),
            **_summaries(lagrangian),
            **clone_record,
            "hyperparams": {k: (str(v) if not isinstance(v, int | float | str | bool | type(None)) else v)
                            for k, v in hp.items()},
            "machine": {"cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(),
                        "python": platform.python_version(), "torch": torch.__version__, "sb3": sb3.__version__},
        }
        (stage / "train_info.json").write_text(json.dumps(info, indent=2))
        for p in stage.iterdir():
            os.replace(p, out / p.name)
        shutil.rmtree(state, ignore_errors=True)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
        env.close()
        eval_env.close()
    return info


def init_run_folder(init_from: str | os.PathLike[str]) -> Path:
    """The run folder an ``init_from`` entry names (as given, or under the repository), or a clear error."""
    for base in (Path.cwd(), PRETRAINED_DIR.parents[1]):
        folder = base / init_from
        if (folder / "model.zip").is_file():
            return folder
    raise ValueError(f"init_from = {str(init_from)!r}: no run folder with a model.zip there (a finished run, e.g. "
                     "agents/pretrained/ppo_per_car_MonorailLine-v1)")


def initialise_actor_at_zero(model: Any, actor_init: Any) -> None:
    """SAC's actor started at action 0 (on the v1 ids: the passive damper): its mean layer's weights
    and bias zero, and its log-std layer's weights zero with the bias ``actor_init["log_std"]``, so
    the untrained policy is passive with a state-independent spread (SB3 starts it at a random
    mean: on the line +7 % lateral before any learning, docs/control_operating_range.md). TQC's and
    CrossQ's alike; TD3's deterministic actor and its target with ``actor_init: {}``
    (``_zero_deterministic_actor``)."""
    import torch

    actor = getattr(model, "actor", None)
    if hasattr(model, "actor_target"):  # TD3: a deterministic mean, tanh-squashed, and its target copy
        _zero_deterministic_actor(model, actor_init)
        return
    if not (isinstance(actor_init, dict) and set(actor_init) == {"log_std"}):
        raise ValueError(f"actor_init = {actor_init!r}: expected a mapping {{log_std: <float>}} (the initial "
                         "log standard deviation of the zero-mean actor)")
    log_std = float(actor_init["log_std"])
    mean = getattr(actor, "mu", None)
    spread = getattr(actor, "log_std", None)
    if not isinstance(mean, torch.nn.Linear) or not isinstance(spread, torch.nn.Linear):
        raise ValueError(f"actor_init = {actor_init!r}: only SAC's, TQC's and CrossQ's (non-gSDE) actor has a mean "
                         "and a log-std layer")
    if not (np.isfinite(log_std) and -20.0 <= log_std <= 2.0):
        raise ValueError(f"actor_init.log_std = {log_std!r}: must lie in SAC's clip range [-20, 2]")
    with torch.no_grad():
        mean.weight.zero_()
        mean.bias.zero_()
        spread.weight.zero_()
        spread.bias.fill_(log_std)


def _zero_deterministic_actor(model: Any, actor_init: Any) -> None:
    """TD3's actor (and its target) started at action 0: the last layer before the tanh zero. Its
    spread is the exploration noise's (``noise_std``), so ``actor_init`` is the empty mapping ``{}``."""
    import torch

    if actor_init != {}:
        raise ValueError(f"actor_init = {actor_init!r}: a deterministic actor (TD3) takes the empty mapping {{}} "
                         "(its mean started at zero; its spread is noise_std)")
    last = [m for m in model.actor.mu if isinstance(m, torch.nn.Linear)][-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.zero_()
    model.actor_target.load_state_dict(model.actor.state_dict())


def algorithm_kwargs(algo: str, hp: dict[str, Any], n_actions: int) -> dict[str, Any]:
    """The algorithm constructor's arguments of a zoo entry: every key but ``NON_ALGO_KEYS``, and the
    ``action_noise`` its ``noise_type`` / ``noise_std`` give (``action_noise``)."""
    kwargs = {k: v for k, v in hp.items() if k not in NON_ALGO_KEYS}
    noise = action_noise(algo, hp, n_actions)
    if noise is not None:
        kwargs["action_noise"] = noise
    return kwargs


def action_noise(algo: str, hp: dict[str, Any], n_actions: int) -> Any:
    """The exploration noise of a deterministic actor from the zoo keys ``noise_type`` (``NOISE_TYPES``)
    and ``noise_std`` (on the policy's [-1, 1] action scale, each action alike), as SB3's
    ``action_noise``; None for a stochastic actor (SAC, TQC, CrossQ), which explores by its own spread
    and whose entry may not have the keys. TD3 without them is refused (its actor would never
    explore). For ``ornstein-uhlenbeck`` ``noise_std`` is SB3's ``sigma``, as rl-baselines3-zoo passes
    it: the process's stationary spread is about sigma / sqrt(2 theta), 1.8 sigma at SB3's theta 0.15
    (measured on SB3's class: 1.86), with a correlation time of 1 / (theta dt) steps."""
    kind, std = hp.get("noise_type"), hp.get("noise_std")
    if algo not in DETERMINISTIC_ALGOS:
        if kind is not None or std is not None:
            raise ValueError(f"noise_type / noise_std with algo = {algo!r}: exploration noise is for the "
                             f"deterministic actors {list(DETERMINISTIC_ALGOS)} only")
        return None
    if kind not in NOISE_TYPES:
        raise ValueError(f"noise_type = {kind!r}: allowed values are {list(NOISE_TYPES)} ({algo} explores only "
                         "by this noise)")
    if isinstance(std, bool) or not isinstance(std, int | float) or not (np.isfinite(std) and 0.0 < std <= 1.0):
        raise ValueError(f"noise_std = {std!r}: must be a number in (0, 1] (the noise's standard deviation on "
                         "the [-1, 1] action scale)")
    from stable_baselines3.common import noise

    cls = getattr(noise, NOISE_TYPES[kind])
    return cls(mean=np.zeros(n_actions), sigma=float(std) * np.ones(n_actions))


def _initialise(model: Any, env: Any, hp: dict[str, Any], clone: dict[str, Any] | None,
                teacher: tuple[Any, Any] | None, seed: int) -> dict[str, Any]:
    """A fresh model's start (``init_from``, ``actor_init`` or ``clone_from``: ``teacher``, the model
    and frozen VecNormalize ``_load_teacher`` gives); the clone's record for train_info (empty without one).
    ``env``: the training VecNormalize, or None without one."""
    if hp.get("init_from"):
        _initialise_from(model, env, hp["init_from"])
    if hp.get("actor_init") is not None:
        initialise_actor_at_zero(model, hp["actor_init"])
    if clone is None or teacher is None:
        return {}
    from .clone import start_from_demonstration

    return start_from_demonstration(model, env, teacher[0], teacher[1], clone, seed)


def _load_teacher(run: str, env_id: str) -> tuple[Any, Any]:
    """(the SB3 model, its frozen VecNormalize or None) of the finished run ``clone_from.run`` names,
    trained on ``env_id`` (read by ``load_policy``); or a clear error naming ``clone_from.run``."""
    try:
        folder = init_run_folder(run)
    except ValueError:
        raise ValueError(f"clone_from.run = {run!r}: no finished run folder (with a model.zip) there, as given or "
                         "under the repository") from None
    info_path, record_path = folder / "train_info.json", folder / "env_kwargs.json"
    if not (info_path.is_file() and record_path.is_file()):
        raise ValueError(f"clone_from.run = {run!r}: the folder has no train_info.json / env_kwargs.json (the "
                         "algorithm and env it was trained with)")
    trained_on = json.loads(record_path.read_text()).get("env_id")
    if trained_on != env_id:
        raise ValueError(f"clone_from.run = {run!r}: trained on {trained_on!r}, this run is on {env_id!r}")
    algo = json.loads(info_path.read_text()).get("algo")
    if algo not in ALGOS:
        raise ValueError(f"clone_from.run = {run!r}: its train_info.json names algo {algo!r}, not one of {list(ALGOS)}")
    model, norm, _ = load_policy(folder)
    return model, norm


def _conservative_callbacks(algo: str, hp: dict[str, Any]) -> list[Any]:
    """The conservative critic's callback (agents/conservative.py) of a ``conservative_critic`` entry,
    checked; none without one."""
    if hp.get("conservative_critic") is None:
        return []
    from .conservative import conservative_critic_callback, conservative_options

    spec = conservative_options(hp["conservative_critic"], algo)
    return [conservative_critic_callback(spec["alpha"], spec["actions"])]


def _actor_callbacks(clone: dict[str, Any] | None, teacher: tuple[Any, Any] | None, awac: dict[str, float] | None,
                     agents_per_step: int) -> list[Any]:
    """The callbacks on the off-policy actor's optimiser: the advantage-weighted actor (which holds the
    actor through a clone's hold itself: one hook on the optimiser), or a clone's hold (and TD3+BC-form
    term), or none."""
    hold = clone["hold_steps"] * agents_per_step if clone is not None else 0
    if awac is not None:
        from .advantage_weighted import advantage_weighted_callback

        return [advantage_weighted_callback(awac["temperature"], awac["max_weight"], hold)]
    if clone is not None and teacher is not None:
        from .clone import actor_hold_callback

        return [actor_hold_callback(hold, teacher[0], clone.get("bc_alpha"), teacher[1])]
    return []


def _advantage_weighted_spec(algo: str, hp: dict[str, Any], clone: dict[str, Any] | None) -> dict[str, float] | None:
    """The checked ``advantage_weighted`` entry (agents/advantage_weighted.py), or None without one. Not
    with a TD3+BC-form term (``clone_from.bc_alpha``): both set the actor's loss."""
    if hp.get("advantage_weighted") is None:
        return None
    from .advantage_weighted import advantage_weighted_options

    spec = advantage_weighted_options(hp["advantage_weighted"], algo)
    if clone is not None and clone.get("bc_alpha") is not None:
        raise ValueError("advantage_weighted: not with clone_from.bc_alpha (each sets the actor's loss)")
    if hp.get("conservative_critic") is not None:
        raise ValueError("advantage_weighted: not with conservative_critic (one change to SAC at a time)")
    return spec


def _clone_spec(algo: str, hp: dict[str, Any]) -> dict[str, Any] | None:
    """The checked ``clone_from`` entry (agents/clone.py), or None where the entry has none."""
    if hp.get("clone_from") is None:
        return None
    from .clone import CLONE_ALGOS, clone_options

    if algo not in CLONE_ALGOS:
        raise ValueError(f"clone_from with algo = {algo!r}: a demonstration start is for {list(CLONE_ALGOS)}")
    if hp.get("actor_init") is not None or hp.get("init_from"):
        raise ValueError("clone_from: not with actor_init or init_from (each sets the actor's start)")
    if not hp.get("normalize"):
        raise ValueError("clone_from: needs `normalize` (the actor reads the teacher's normalised observations)")
    return clone_options(hp["clone_from"])


def _initialise_from(model: Any, env: Any, init_from: str) -> None:
    """Fine-tuning: the policy's and value function's weights from the run ``init_from`` (same
    algorithm and spaces), and its observation statistics where both normalise; the reward's
    statistics start afresh (the reward may be another). The optimiser's state starts afresh."""
    from stable_baselines3.common.vec_env import VecNormalize

    folder = init_run_folder(init_from)
    try:
        model.set_parameters(str(folder / "model.zip"), exact_match=True, device="cpu")
    except (RuntimeError, ValueError, KeyError) as exc:
        raise ValueError(f"init_from = {init_from!r}: its model does not fit this run's policy ({exc})") from exc
    stats = folder / "vecnormalize.pkl"
    if env is not None and stats.is_file():
        saved = VecNormalize.load(str(stats), env.venv)
        theirs: Any = getattr(saved.obs_rms, "mean", None)  # a RunningMeanStd (a dict of them for dict spaces)
        ours: Any = getattr(env.obs_rms, "mean", None)
        theirs, ours = np.shape(theirs), np.shape(ours)
        if theirs != ours:
            raise ValueError(f"init_from = {init_from!r}: its observations have shape {theirs}, this run's {ours}")
        env.obs_rms = saved.obs_rms


def _lagrangian(hp: dict[str, Any], env_kwargs: dict[str, Any], record: Path, agents_per_step: int) -> list[Any]:
    """[the D2 penalty's weight as a Lagrange multiplier] (agents/constrained.py) where the entry has
    ``lagrangian``, starting at its ``env_kwargs.d2_excess_weight``; else []."""
    if "lagrangian" not in hp:
        return []
    from .constrained import D2Lagrangian, lagrangian_options

    return [D2Lagrangian(float(env_kwargs.get("d2_excess_weight", 0.0)), **lagrangian_options(hp["lagrangian"]),
                         record=record, agents_per_step=agents_per_step)]


def _summaries(callbacks: list[Any]) -> dict[str, Any]:
    """The train_info entries of the callbacks that report one (the Lagrangian's final multiplier)."""
    return {k: v for cb in callbacks for k, v in cb.summary().items()}


def _copy_records(state: Path, stage: Path) -> None:
    """The run's records kept beside its checkpoints (learning curve, multiplier) into the output."""
    for record in ("learning_curve.csv", "lagrangian.csv"):
        if (state / record).is_file():
            shutil.copy2(state / record, stage / record)


def _algorithm(algo: str) -> Any:
    """The class that trains ``algo``: SB3's PPO, SAC or TD3 (Fujimoto et al. 2018: a deterministic actor,
    clipped double critics, delayed actor updates and a smoothed target), or sb3-contrib's TQC (truncated quantile
    critics, Kuznetsov et al. 2020: SAC whose critics' top quantiles are dropped against the
    overestimation that made SAC drift here) or CrossQ (Bhatt et al. 2024: SAC without target
    networks, its critics batch-renormalised; the ``contrib`` extra), or ``vtrace``: an off-policy policy
    gradient with a value baseline (PPO's update on a replay of its last rollouts, each corrected by
    V-trace; Espeholt et al. 2018)."""
    import stable_baselines3 as sb3

    if algo in ("tqc", "crossq"):
        try:
            import sb3_contrib
        except ImportError as exc:  # pragma: no cover - exercised only without the extra
            raise ValueError(f"algo = {algo!r} needs sb3-contrib: pip install 'monorail-env[contrib]'") from exc
        return sb3_contrib.TQC if algo == "tqc" else sb3_contrib.CrossQ
    if algo == "vtrace":  # PPO's update on a replay of recent rollouts, V-trace-corrected (agents/vtrace.py)
        from .vtrace import VTracePPO

        return VTracePPO
    classes: dict[str, Any] = {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}
    if algo not in classes:
        raise ValueError(f"algo = {algo!r}: allowed values are {list(ALGOS)}")
    return classes[algo]


class OutOfTrainingConditionsWarning(UserWarning):
    """A trained policy runs in conditions its training never saw (another speed, beam class, load,
    track, train length or control step): its numbers there are an extrapolation."""


#: The env settings that make the conditions a policy was trained in (``training_conditions``) and
#: that ``SB3Policy.bind`` compares with the env it is bound to.
CONDITION_KEYS = ("speed_kmh", "track_class", "load_case", "track", "n_cars", "ctrl_dt")


def conditions_of_kwargs(env_id: str, env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """The CONDITION_KEYS values of ``gym.make(env_id, **env_kwargs)``: the env's defaults, then the
    id's registered kwargs, then ``env_kwargs`` (what the env itself would be built with)."""
    from .. import envs
    from ..envs.settings import EnvSettings

    # the single-env ids, and the vector-only ones where the package has them (a per-car id's trains)
    specs = {**envs.ENV_SPECS, **getattr(envs, "PER_CAR_ENV_SPECS", {})}
    lines = {**getattr(envs, "LINE_ENV_SPECS", {}), **getattr(envs, "PER_CAR_LINE_ENV_SPECS", {})}
    if env_id not in specs and env_id not in lines:
        raise ValueError(f"env id {env_id!r}: not a registered id; known: {[*specs, *lines]}")
    if env_id in lines:
        return _line_conditions(lines[env_id], env_kwargs)
    merged = {**EnvSettings().kwargs(), **specs[env_id], **env_kwargs}
    return {key: _condition_value(key, merged[key]) for key in CONDITION_KEYS}


def _line_conditions(spec: dict[str, Any], env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """A line id's CONDITION_KEYS values (``envs/line.py``'s defaults, the id's kwargs, ``env_kwargs``):
    the speed is the line's profile ("line profile"), the track the line and its route, the class and
    the load the choices an episode draws from (joined by "/" where there are several)."""
    import inspect

    from ..envs.line import MonorailLineEnv
    from ..envs.settings import EnvSettings

    own = {k: p.default for k, p in inspect.signature(MonorailLineEnv.__init__).parameters.items()
           if p.default is not inspect.Parameter.empty}
    merged = {**EnvSettings().kwargs(), **own, **spec, **env_kwargs}
    route = "reference" if merged["route"] == "reference" else (
        "generated" if merged["route_seed"] is None else f"generated seed {merged['route_seed']}")
    if merged.get("gradients"):
        route += " graded"  # a line policy trained on level routes is told when it climbs
    return {"speed_kmh": "line profile", "track_class": "/".join(str(c) for c in merged["track_classes"]),
            "load_case": "/".join(merged["load_cases"]), "track": f"{Path(os.fspath(merged['line'])).stem} {route}",
            "n_cars": int(merged["n_cars"]), "ctrl_dt": float(merged["ctrl_dt"])}


def _condition_value(key: str, value: Any) -> Any:
    """A setting in the form the conditions compare it: numbers as floats (n_cars an int), paths as str."""
    if key == "n_cars":
        return int(value)
    if key in ("speed_kmh", "ctrl_dt"):
        return float(value)
    if key == "track":
        return os.fspath(value)
    return value


def training_conditions(record: dict[str, Any], info: dict[str, Any] | None = None) -> dict[str, Any]:
    """What a run was trained on: ``env_id`` and, per CONDITION_KEYS, the list of values its envs
    had. A run's ``train_info.json`` records them (``training_conditions``); for a run written before
    it did, they are derived from its ``env_kwargs.json`` as the training envs were built (every
    training env of a run has the same settings: ``train`` randomises none of them)."""
    if info and "training_conditions" in info:
        return info["training_conditions"]
    values = conditions_of_kwargs(record["env_id"], record.get("env_kwargs", {}))
    return {"env_id": record["env_id"], **{key: [value] for key, value in values.items()}}


def condition_differences(trained: dict[str, Any], now: dict[str, Any]) -> dict[str, Any]:
    """The settings of ``now`` (CONDITION_KEYS values) that ``trained`` (lists of values) lacks (a line's
    class and load are choices joined by "/": inside where each choice is among the trained ones)."""
    def inside(key: str, value: Any, values: list[Any]) -> bool:
        if value in values:
            return True
        if key not in ("track_class", "load_case"):
            return False
        seen = {part for v in values for part in str(v).split("/")}
        return set(str(value).split("/")) <= seen

    return {key: now[key] for key in CONDITION_KEYS
            if key in trained and key in now and not inside(key, now[key], trained[key])}


def describe_differences(trained: dict[str, Any], differing: dict[str, list[Any]]) -> str:
    """"speed_kmh 20, 50 (trained on 80); track curve_r100 (trained on straight_3km)"."""
    def show(values: list[Any]) -> str:
        return ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in values)

    return "; ".join(f"{key} {show(values)} (trained on {show(trained[key])})" for key, values in differing.items())


#: Where the repository keeps its shipped policies (a wheel install has none: they are not package data).
PRETRAINED_DIR = Path(__file__).resolve().parents[2] / "agents" / "pretrained"
#: The file naming the default policy of each algorithm (``ppo:default``, ``sac:default``).
DEFAULTS_FILE = PRETRAINED_DIR / "defaults.yaml"


def policy_folder(algo: str, name: str | os.PathLike[str]) -> Path:
    """The run folder of ``<algo>:<name>``: ``name`` itself (a folder or its ``model.zip``), or for
    ``default`` the folder ``agents/pretrained/defaults.yaml`` names for ``algo``."""
    if algo not in ALGOS:
        raise ValueError(f"algo = {algo!r}: allowed values are {list(ALGOS)}")
    if os.fspath(name) != "default":
        folder = Path(name)
        return folder.parent if folder.suffix == ".zip" else folder
    if not DEFAULTS_FILE.is_file():
        raise ValueError(f"{algo}:default: no {DEFAULTS_FILE} (the shipped policies live in the repository's "
                         "agents/pretrained/, not in an installed wheel); name a run folder instead")
    defaults = yaml.safe_load(DEFAULTS_FILE.read_text()) or {}
    if algo not in defaults:
        raise ValueError(f"{algo}:default: {DEFAULTS_FILE} names no default for {algo!r}; it has {sorted(defaults)}")
    return PRETRAINED_DIR / str(defaults[algo])


def load_policy(path: str | os.PathLike[str]):
    """(model, vecnormalize or None, env record) from a run folder written by ``train``."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    folder = Path(path)
    if folder.suffix == ".zip":
        folder = folder.parent
    record = json.loads((folder / "env_kwargs.json").read_text())
    info = json.loads((folder / "train_info.json").read_text()) if (folder / "train_info.json").is_file() else {}
    algo = info.get("algo", "ppo")
    model = _algorithm(algo).load(folder / "model.zip", device="cpu")
    norm = None
    if (folder / "vecnormalize.pkl").is_file():
        import gymnasium as gym

        import monorail_env  # noqa: F401

        wrapper = wrapper_spec(record.get("env_wrapper"))

        def make():
            env = gym.make(f"monorail_env:{record['env_id']}", **record["env_kwargs"])
            return wrapper[0](env, **wrapper[1]) if wrapper else env

        dummy: VecEnv
        if record.get("per_car"):
            from ..envs.per_car import PerCarVecEnv

            dummy = PerCarVecEnv([make])
        else:
            dummy = DummyVecEnv([make])
        norm = VecNormalize.load(str(folder / "vecnormalize.pkl"), dummy)
        norm.training = False
        norm.norm_reward = False
    return model, norm, record


class SB3Policy:
    """A trained SB3 model as a ``predict(obs)`` policy on a raw (unnormalised) env observation.

    A policy trained through an action wrapper (``env_wrapper``, e.g. the residual on skyhook) is
    ``bind``-ed to the env it runs on, and then returns the wrapped env's final action.
    """

    def __init__(self, path: str | os.PathLike[str]):
        self.model, self.norm, self.record = load_policy(path)
        self.env_kwargs = self.record["env_kwargs"]
        self.env_id = self.record["env_id"]
        folder = Path(path).parent if Path(path).suffix == ".zip" else Path(path)
        info_path = folder / "train_info.json"
        info = json.loads(info_path.read_text()) if info_path.is_file() else {}
        #: What it was trained on (``training_conditions``): ``bind`` warns outside them.
        self.training_conditions = training_conditions(self.record, info)
        self._wrapper: Any = None  # the env_wrapper's class, bound to an env (its combined_action)
        self._base: Any = None  # a per-car policy's law (per_car.residual), bound to an env
        self._slices: CarSlices | None = None

    def check_conditions(self, env: Any) -> dict[str, Any]:
        """The settings of ``env`` outside the training conditions (empty: inside), with one
        ``OutOfTrainingConditionsWarning`` naming them."""
        import warnings

        from ..envs.line import MonorailLineEnv

        u = env.unwrapped
        if isinstance(u, MonorailLineEnv):  # its settings as made and reset (EzPickle keeps them), not one window's
            now = _line_conditions({}, u._ezpickle_kwargs)
        else:
            cfg = u.config
            now = {key: _condition_value(key, cfg[key]) for key in CONDITION_KEYS}
        differing = condition_differences(self.training_conditions, now)
        if differing:
            trained = self.training_conditions
            what = describe_differences(trained, {k: [v] for k, v in differing.items()})
            warnings.warn(f"policy trained on {trained['env_id']} runs outside its training conditions: {what}",
                          OutOfTrainingConditionsWarning, stacklevel=3)
        return differing

    def bind(self, env: Any) -> None:
        """Fit the policy to ``env`` (its action wrapper, its per-car slices); refuses an env whose
        observation does not fit and warns where the env is outside the training conditions."""
        spec = wrapper_spec(self.record.get("env_wrapper"))
        self._wrapper = spec[0](env, **spec[1]) if spec else None
        if self.record.get("per_car"):
            from ..envs.per_car import CarSlices

            self._slices = CarSlices(env.unwrapped)
            action_base = per_car_options(self.record["per_car"]).get("action_base")
            self._base = action_base(env) if action_base is not None else None
        want = self.model.observation_space.shape
        got = (self._slices.n_obs,) if self._slices is not None else env.observation_space.shape
        if self._wrapper is None and got != want:
            raise ValueError(f"env: its observation gives the policy shape {got}, the policy was trained on {want}; "
                             f"make the env with the policy's env_kwargs ({self.env_kwargs})")
        self.check_conditions(env)

    def predict(self, obs: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        if self._slices is not None:  # a shared per-car policy: every car predicts from its own channels
            from ..envs.per_car import per_car_policy_action

            def car_actions(per_car_obs: np.ndarray) -> np.ndarray:
                x = self.norm.normalize_obs(per_car_obs) if self.norm is not None else per_car_obs
                return self.model.predict(x, deterministic=deterministic)[0]

            action = per_car_policy_action(car_actions, self._slices, np.asarray(obs, dtype=np.float32))
            if self._base is not None:  # the law's action plus the cars' residual
                action = self._base.combined_action(np.asarray(obs, dtype=float), action)
            return action, None
        x = self.norm.normalize_obs(obs) if self.norm is not None else obs
        action, _ = self.model.predict(x, deterministic=deterministic)
        if self._wrapper is not None:
            action = self._wrapper.combined_action(np.asarray(obs, dtype=float), np.asarray(action, dtype=float))
        return action, None

    def reset(self) -> None:
        if self._wrapper is not None:
            self._wrapper.combiner.reset()
        if self._base is not None:
            self._base.reset()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="monorail train", description=__doc__.splitlines()[0].replace("``", ""))
    parser.add_argument("--algo", choices=ALGOS, required=True)
    parser.add_argument("--env", default="MonorailTrain-v0", help="a registered id (without 'monorail_env:')")
    parser.add_argument("--timesteps", type=int, default=None, help="default: n_timesteps of the YAML entry")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--n-envs", type=int, default=None)
    parser.add_argument("--conf-file", default=None, help="zoo-format YAML (default agents/hyperparams/<algo>.yml)")
    parser.add_argument("--out", default=None, help="run folder (default runs/train/<algo>_<env>_<seed>)")
    parser.add_argument("--eval-freq", type=int, default=10_000, help="env steps between evaluations")
    parser.add_argument("--eval-episodes", type=int, default=3)
    parser.add_argument("--save-freq", type=int, default=50_000, help="env steps between checkpoints")
    parser.add_argument("--subproc", action="store_true", help="SubprocVecEnv (spawn): --vec-env subproc")
    parser.add_argument("--vec-env", choices=VEC_ENVS, default="auto",
                        help="step the envs in turn (dummy), on threads (threaded: the same numbers), in processes "
                             "(subproc), or auto: threaded with two envs or more on two cores or more, else dummy")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    out = Path(args.out or f"runs/train/{args.algo}_{args.env}_{args.seed}")
    try:
        info = train(args.algo, args.env, out, timesteps=args.timesteps, seed=args.seed, conf_file=args.conf_file,
                     n_envs=args.n_envs, eval_freq=args.eval_freq, eval_episodes=args.eval_episodes,
                     save_freq=args.save_freq, subproc=args.subproc, progress=not args.no_progress,
                     vec_env=args.vec_env)
    except ValueError as exc:
        parser.error(str(exc))
    print(f"trained {info['algo']} on {info['env_id']} for {info['timesteps']} steps in {info['wall_time_s']:.0f} s "
          f"({info['steps_per_s']:.0f} steps/s); saved to {out}")
    return 0
