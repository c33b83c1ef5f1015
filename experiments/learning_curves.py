"""Learning curves in the field's units: held-out Sperling and D2 against env steps, over training seeds.

    python experiments/learning_curves.py \
        --group "PPO, one agent per car=runs/final/ppo_per_car_s0,runs/final/ppo_per_car_s1,runs/final/ppo_per_car_s2" \
        --group "PPO, one agent per train=runs/ablation/ppo_v1_offset_s0" --out docs/learning/curves

Each run folder's ``learning_curve.csv`` (written by ``monorail train``) holds, at every
evaluation, the episodes on that run's held-out beams. Passive and the tuned modal skyhook are run
here on the same beams (``monorail_env.agents.train.held_out_reference``), so each curve is paired
with them seed by seed: the plot shows Δ vs passive in %, the mean over a group's seeds and the
band between its best and worst seed, with the modal skyhook as a dashed line and the full-state
clipped-optimal LQR oracle (``agents/oracle.py``: an upper reference, not deployable) dotted.

Writes ``curves.csv`` (one row per group, seed and evaluation), ``curves.md`` (the last evaluation
of each group) and ``curves.png``; staged, then moved in whole.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd

from monorail_env.agents.train import held_out_reference
from monorail_env.plotting import pyplot
from monorail_env.resume import staged_outputs

LAW = "modal_skyhook"
ORACLE = "lqr_oracle"
#: The fixed controllers each curve is paired with, and how their lines are drawn.
REFERENCES = {LAW: ("modal skyhook (tuned law)", "--"), ORACLE: ("LQR oracle (exact state)", ":")}
#: A run's env kwargs that choose its validation beams and windows (passive and the law ride the same).
BEAM_KWARGS = ("controlled_dampers", "track_classes", "load_cases", "route", "route_seed", "line", "n_cars",
               "gradients")


def references(env_id: str) -> tuple[str, ...]:
    """The fixed controllers beside a curve: the law, and the oracle where it can be linearised (not a line)."""
    from monorail_env.agents.evaluate import is_line

    return tuple(c for c in REFERENCES if not (c == ORACLE and is_line(env_id)))


def _curve(folder: Path) -> tuple[pd.DataFrame, int, dict]:
    path = folder / "learning_curve.csv"
    if not path.is_file():
        staged = sorted(folder.glob(".train.*/learning_curve.csv"))
        if not staged:
            raise FileNotFoundError(f"{folder}: no learning_curve.csv")
        path = staged[-1]
    info = json.loads((folder / "train_info.json").read_text()) if (folder / "train_info.json").is_file() else {}
    record = json.loads((folder / "env_kwargs.json").read_text()) if (folder / "env_kwargs.json").is_file() else {}
    seed = int(info.get("seed", folder.name.rsplit("_s", 1)[-1]))
    return pd.read_csv(path), seed, record


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--group", action="append", required=True, help="NAME=run_folder[,run_folder...]")
    parser.add_argument("--out", default="docs/learning/curves")
    args = parser.parse_args(argv)
    rows, refs, env_ids = [], {}, set()
    for spec in args.group:
        name, _, folders = spec.partition("=")
        for folder in (Path(f) for f in folders.split(",") if f):
            curve, seed, record = _curve(folder)
            n_ep = int(curve.groupby("timesteps").size().iloc[0])
            env_id = record.get("env_id", "MonorailTrain-v1")
            env_ids.add(env_id)
            # what sets the beams and windows the run was validated on (not its observations or reward)
            env_kwargs = {k: v for k, v in record.get("env_kwargs", {}).items() if k in BEAM_KWARGS}
            for ctrl in ("passive", *references(env_id)):
                key = (ctrl, env_id, seed, n_ep, json.dumps(env_kwargs, sort_keys=True))
                if key not in refs:
                    refs[key] = held_out_reference(ctrl, seed, n_ep, env_id=env_id, env_kwargs=env_kwargs)
            ref_of = {ctrl: refs[(ctrl, env_id, seed, n_ep, json.dumps(env_kwargs, sort_keys=True))]
                      for ctrl in ("passive", *references(env_id))}
            ref = ref_of["passive"]
            paired = {}
            for ctrl in references(env_id):
                other = ref_of[ctrl]
                paired[f"{ctrl}_d_lateral_pct"] = 100 * (other["sperling_lateral"] / ref["sperling_lateral"] - 1)
                paired[f"{ctrl}_d_vertical_pct"] = 100 * (other["sperling_vertical"] / ref["sperling_vertical"] - 1)
            g = curve.groupby("timesteps").agg(sperling_lateral=("sperling_lateral", "mean"),
                                               sperling_vertical=("sperling_vertical", "mean"),
                                               d2_max=("d2_max", "max"))
            for steps, r in g.iterrows():
                rows.append({"group": name, "run": folder.name, "seed": seed, "timesteps": int(steps),
                             "d_lateral_pct": 100 * (r.sperling_lateral / ref["sperling_lateral"] - 1),
                             "d_vertical_pct": 100 * (r.sperling_vertical / ref["sperling_vertical"] - 1),
                             "d2_max": r.d2_max, "passive_d2_max": ref["d2_max"], "d_d2_max": r.d2_max - ref["d2_max"],
                             **paired})
    df = pd.DataFrame(rows)
    last = df.loc[df.groupby(["group", "run"]).timesteps.idxmax()]
    summary = last.groupby("group").agg(seeds=("seed", "count"), steps=("timesteps", "max"),
                                        d_lateral_pct=("d_lateral_pct", "mean"),
                                        d_lateral_worst_seed=("d_lateral_pct", "max"),
                                        d_vertical_pct=("d_vertical_pct", "mean"),
                                        d2_max=("d2_max", "max"), passive_d2_max=("passive_d2_max", "max"),
                                        **{f"{c}_d_{d}_pct": (f"{c}_d_{d}_pct", "mean") for c in REFERENCES
                                           for d in ("lateral", "vertical")
                                           if f"{c}_d_{d}_pct" in last.columns}).reset_index()

    plt = pyplot()  # None without matplotlib (the plot extra): no figure
    if plt is not None:
        fig, axs = plt.subplots(1, 3, figsize=(15, 4.2), sharex=True)
        for i, (name, g) in enumerate(df.groupby("group", sort=False)):
            colour = f"C{i}"
            for ax, col in zip(axs, ("d_lateral_pct", "d_vertical_pct", "d_d2_max"), strict=True):
                stats = g.groupby("timesteps")[col].agg(["mean", "min", "max"])
                ax.plot(stats.index, stats["mean"], color=colour, label=f"{name} ({g.seed.nunique()} seeds)")
                ax.fill_between(stats.index, stats["min"], stats["max"], color=colour, alpha=0.2)
        for ax, direction in ((axs[0], "lateral"), (axs[1], "vertical")):
            ax.axhline(0.0, color="k", lw=0.8, label="passive")
            for ctrl, (label, style) in REFERENCES.items():
                if f"{ctrl}_d_{direction}_pct" not in df.columns:
                    continue
                ax.axhline(df[f"{ctrl}_d_{direction}_pct"].mean(), color="k", ls=style, lw=1.0, label=label)
            ax.set_ylabel(f"Δ {direction} W vs passive (%)")
        axs[2].axhline(0.0, color="k", lw=0.8, label="passive")
        axs[2].set_ylabel("D2 max − passive's D2 max (same beams)")
        for ax in axs:
            ax.set_xlabel("env steps (train steps), thousands")
            ax.xaxis.set_major_formatter(lambda x, _pos: f"{x / 1000:g}")  # 150000 -> 150: labels that do not collide
            ax.grid(alpha=0.3)
        axs[0].legend(fontsize=8)
        where = ("80 km/h, class B, AW0" if env_ids == {"MonorailTrain-v1"} else
                 "windows of generated routes" if all(i.startswith("MonorailLine") for i in env_ids) else "")
        fig.suptitle(f"{', '.join(sorted(env_ids))}, {where}: the runs' validation beams, paired with passive")
        fig.tight_layout()
    out = Path(args.out)
    with staged_outputs(out) as stage:
        if plt is not None:
            fig.savefig(stage / "curves.png", dpi=120)
            plt.close(fig)
        df.to_csv(stage / "curves.csv", index=False)
        cmd = "python experiments/learning_curves.py " + " ".join(f'--group "{g}"' for g in args.group)
        head = f"# Learning curves: the last evaluation of each group\n\n`{cmd} --out {args.out}`\n\n"
        (stage / "curves.md").write_text(head + summary.to_markdown(index=False, floatfmt=".2f") + "\n")
    print((out / "curves.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
