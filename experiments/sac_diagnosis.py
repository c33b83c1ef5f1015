"""Why SAC drifts: its entropy coefficient, its critic and its held-out ride against training steps.

    python experiments/sac_diagnosis.py --run "target entropy -dim(A) (SB3 default)=runs/line/sac_s0" \
        --run "target entropy -3 dim(A)=runs/line/sac_lowent_s0" --out docs/learning/sac_diagnosis

For each ``monorail train --algo sac`` run folder: the TensorBoard scalars SB3 logs (``train/ent_coef``,
``train/critic_loss``, ``train/actor_loss``) and the run's held-out validation curve
(``learning_curve.csv``: return, Sperling, D2 on the run's own validation windows). The critic's
value estimate is read off the actor loss, ``actor_loss = E[alpha log pi - Q]``, as
``Q_est = -actor_loss + alpha * log_pi`` with ``log_pi`` at the entropy target (SB3's automatic
entropy tuning holds it there); the realised value of the deterministic policy is the validation
return per step over ``1 - gamma`` (the discounted sum of a steady reward). A critic far above the
realised value is overestimating; an ``ent_coef`` that keeps growing is the tuner pushing the policy's
entropy up to a target the task does not want. With ``norm_reward`` the critic works in normalised
reward units, so its estimate and the realised value are not comparable (the other columns are).
Writes ``diagnosis.csv``, ``diagnosis.md`` and ``diagnosis.png`` (staged, moved in whole).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

from monorail_env.plotting import pyplot
from monorail_env.resume import staged_outputs

SCALARS = ("train/ent_coef", "train/critic_loss", "train/actor_loss")
#: Control steps of a 25 s line window at 10 ms (a window a station stop ends is shorter: the realised
#: value is then a little low).
EPISODE_STEPS = 2500


def _scalars(run: Path) -> pd.DataFrame:
    """SB3's TensorBoard scalars of a run, one row per logged step (SB3 counts car-steps per car agent)."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    frames = []
    for events in sorted((run / "tb").glob("*")):
        acc = EventAccumulator(str(events))
        acc.Reload()
        tags = [t for t in SCALARS if t in acc.Tags()["scalars"]]
        for tag in tags:
            frames.append(pd.DataFrame({"sb3_step": [e.step for e in acc.Scalars(tag)],
                                        "tag": tag.split("/")[1], "value": [e.value for e in acc.Scalars(tag)]}))
    if not frames:
        raise FileNotFoundError(f"{run}: no TensorBoard scalars under tb/ (train with monorail train)")
    wide = pd.concat(frames).pivot_table(index="sb3_step", columns="tag", values="value").reset_index()
    return wide


def _curve(run: Path) -> pd.DataFrame:
    path = run / "learning_curve.csv"
    if not path.is_file():
        path = run / ".train_state" / "learning_curve.csv"  # a run still training
    return pd.read_csv(path).groupby("timesteps").mean(numeric_only=True).reset_index()


def diagnose(name: str, run: Path, per_car_default: bool = True) -> pd.DataFrame:
    """Per validation step of the run: the scalars logged nearest before it and the held-out ride (a
    run still training has no env_kwargs.json yet: ``per_car_default`` says whether it is per car)."""
    record = json.loads((run / "env_kwargs.json").read_text()) if (run / "env_kwargs.json").is_file() else {
        "per_car": per_car_default}
    hp_path = run / "train_info.json"
    hp = json.loads(hp_path.read_text()).get("hyperparams", {}) if hp_path.is_file() else {}
    gamma = float(hp.get("gamma", 0.98))
    cars = 4 if record.get("per_car") else 1
    scalars = _scalars(run)
    scalars["timesteps"] = scalars["sb3_step"] // cars
    curve = _curve(run)
    merged = pd.merge_asof(curve.sort_values("timesteps"), scalars.sort_values("timesteps"), on="timesteps")
    n_actions = 6 if record.get("per_car") else 24
    target_log_pi = float(n_actions)  # -(target entropy) = dim(A) under SB3's default target
    merged["q_estimate"] = -merged["actor_loss"] + merged["ent_coef"] * target_log_pi
    steps_per_episode = EPISODE_STEPS
    merged["realised_value"] = merged["return"] / steps_per_episode / (1.0 - gamma)
    merged.insert(0, "run", name)
    return merged


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", action="append", required=True, help="NAME=run_folder (split at the last =)")
    parser.add_argument("--out", default="docs/learning/sac_diagnosis")
    args = parser.parse_args(argv)
    table = pd.concat([diagnose(spec.rsplit("=", 1)[0], Path(spec.rsplit("=", 1)[1])) for spec in args.run])
    cols = ["run", "timesteps", "ent_coef", "critic_loss", "q_estimate", "realised_value", "sperling_lateral",
            "sperling_vertical", "d2_max"]
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for name, g in table.groupby("run", sort=False):
        axes[0, 0].plot(g["timesteps"], g["ent_coef"], marker="o", label=name)
        axes[0, 1].plot(g["timesteps"], g["critic_loss"], marker="o", label=name)
        axes[1, 0].plot(g["timesteps"], g["q_estimate"] - g["realised_value"], marker="o", label=name)
        axes[1, 1].plot(g["timesteps"], g["sperling_lateral"], marker="o", label=name)
    for ax, title in zip(axes.flat, ("entropy coefficient alpha", "critic loss (TD, squared)",
                                     "critic estimate - realised value", "held-out lateral Sperling"), strict=True):
        ax.set_title(title)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("train steps")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    with staged_outputs(Path(args.out)) as stage:
        table[cols].to_csv(stage / "diagnosis.csv", index=False)
        (stage / "diagnosis.md").write_text(table[cols].to_markdown(index=False, floatfmt=".4g") + "\n")
        fig.savefig(stage / "diagnosis.png", dpi=110)
    print(table[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    return 0 if np.isfinite(table["ent_coef"]).all() else 1


if __name__ == "__main__":
    raise SystemExit(main())
