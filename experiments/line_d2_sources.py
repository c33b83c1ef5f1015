"""Where on the reference line the law raises the D2 maximum, and with which dampers: windows swept
along the line, each car's episode D2 maximum against the passive twin's on the same beam, placed on
the route element (straight, a curve's transition or arc, by radius) where it occurs.

    python experiments/line_d2_sources.py --seed-base 4100000 --spacing-m 200 \
        --out docs/control_operating_range/line_d2_sources          # 160 episodes, 5 min on 2 cores

Settings (each ``action_mode="passive_offset"``, a passive twin stepped alongside, so the passive D2
history is the same beam's, read from ``info["baseline_d2"]`` at every step):

- ``law``: ``modal_skyhook@offset`` (the shipped gains, controllers.yaml);
- ``law_lateral`` / ``law_vertical``: the law on those dampers only, the others passive (action 0);
- ``law_no_curve_roll``: the law without its relative roll term near curves (``curve_relative_roll_Nspm`` 0).

Window ``i`` starts at the admissible start nearest to ``spacing_m * i`` past the line's first (a
start met twice is run once), on class B (the line's own class, as ``monorail evaluate`` runs it),
with irregularity seed ``seed_base + i``; each window at AW0 and AW3. Both maxima are taken over the
controlled episode's steps: where it ends early (``terminated``: a stabilizing tyre lifted), the
twin's maximum is that of the same stretch, not of the whole window. The ``passive_s_m`` and
``passive_element`` of a row place the twin's maximum at the controlled train's position at that
step (the two trains are millimetres apart). Writes ``line_d2_sources.csv`` (one row per episode and
car: both maxima, when, where, the element and the speed phase there), ``line_d2_sources.md`` (the
paired change per setting and load, then per route element of the law's maximum) and
``line_d2_sources.png``, staged and moved in whole.
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import gymnasium as gym
import numpy as np
import pandas as pd
from tqdm.auto import tqdm

import monorail_env  # noqa: F401
from monorail_env.agents import fixed
from monorail_env.agents.classical import CURVE_ROLL_GAIN, ClassicalPolicy, load_gains
from monorail_env.agents.evaluate import LINE_CLASSES, own_duration_s
from monorail_env.names import parse_damper_name
from monorail_env.resume import staged_outputs
from monorail_env.track.route import Route

ENV_ID = "MonorailLine-v1"
LAW = "modal_skyhook"
LOADS = ("AW0", "AW3")
LINE_CLASS = LINE_CLASSES[0]
SETTINGS = ("law", "law_lateral", "law_vertical", "law_no_curve_roll")
#: Planned acceleration beyond this (m/s^2) is traction or braking; inside it, cruising.
CRUISE_TOLERANCE_MPS2 = 0.05


def element_at(route: Route, s_m: float) -> str:
    """The route element at arc length ``s_m``: ``straight`` or ``R<radius> entry|arc|exit``."""
    for c in route.curves:
        if c.start_m <= s_m < c.end_m:
            x = s_m - c.start_m
            part = "entry" if x < c.transition_m else "arc" if x < c.transition_m + c.arc_m else "exit"
            return f"R{c.radius_m:g} {part}"
    return "straight"


def phase_at(planned_acceleration_mps2: float) -> str:
    if planned_acceleration_mps2 > CRUISE_TOLERANCE_MPS2:
        return "traction"
    if planned_acceleration_mps2 < -CRUISE_TOLERANCE_MPS2:
        return "braking"
    return "cruise"


def _gains(setting: str) -> dict[str, dict[str, float]]:
    gains = {group: dict(values) for group, values in load_gains()[LAW].items()}
    if setting == "law_no_curve_roll":
        gains["vertical"][CURVE_ROLL_GAIN] = 0.0
    return gains


def _episode(job: tuple[str, str, float, int]) -> list[dict[str, Any]]:
    setting, load, start_m, seed = job
    env = gym.make(f"monorail_env:{ENV_ID}", max_episode_steps=-1, route="reference", window_start_m=start_m,
                   load_cases=[load], track_classes=[LINE_CLASS], episode_duration=own_duration_s(ENV_ID, float("nan")),
                   comfort_baseline="passive_twin", **fixed.env_kwargs_for(f"{LAW}@offset"))
    try:
        obs, _ = env.reset(seed=seed)
        u = env.unwrapped
        policy = ClassicalPolicy(env, LAW, gains=_gains(setting), velocities="estimated")
        policy.reset()
        kinds = np.array([parse_damper_name(n).kind for n in u.action_names])
        keep = {"law_lateral": kinds == "lateral", "law_vertical": kinds == "vertical"}.get(setting)
        d2, twin, times, positions = [], [], [], []
        while True:
            action = policy.predict(obs)[0]
            if keep is not None:
                action = np.where(keep, action, 0.0).astype(np.float32)
            obs, _, terminated, truncated, info = env.step(action)
            d2.append(info["d2"])
            twin.append(info["baseline_d2"])
            times.append(info["time_s"])
            positions.append(np.array(u.simulator.car_position_m, dtype=float))
            if terminated or truncated:
                break
        route, profile = u.route, u.speed_profile
    finally:
        env.close()
    d2_a, twin_a, pos = np.array(d2), np.array(twin), np.array(positions)
    if not (np.isfinite(d2_a).all() and np.isfinite(twin_a).all()):
        raise RuntimeError(f"{setting} {load} window {start_m} m seed {seed}: non-finite D2")
    accel = profile.acceleration_mps2()  # constant on each interval between the profile's nodes

    def phase_of(head_m: float) -> str:
        interval = int(np.clip(np.searchsorted(profile.s_m, head_m, side="right") - 1, 0, len(accel) - 1))
        return phase_at(float(accel[interval]))

    rows = []
    for car in range(d2_a.shape[1]):
        row: dict[str, Any] = {"setting": setting, "load_case": load, "window_start_m": start_m, "seed": seed,
                               "car": car, "steps": len(times), "terminated": terminated}
        for prefix, x in (("", d2_a[:, car]), ("passive_", twin_a[:, car])):
            k = int(np.argmax(x))
            s = float(pos[k, car])
            head = float(pos[k, 0])
            row |= {f"{prefix}d2_max": float(x[k]), f"{prefix}t_s": float(times[k]), f"{prefix}s_m": s,
                    f"{prefix}element": element_at(route, s),
                    f"{prefix}phase": phase_of(head)}
        row["d_d2_max"] = row["d2_max"] - row["passive_d2_max"]
        rows.append(row)
    return rows


def tables(df: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(per setting and load: the mean paired change of the car's D2 maximum, its spread and how many
    cars it raised; per load, the law's, by the element and phase of the law's maximum)."""
    g = df.groupby(["setting", "load_case"], sort=False)
    raised = g.d_d2_max.apply(lambda s: int((s > 0.01).sum()))
    per_setting = pd.DataFrame({"cars": g.size(), "d_d2_max": g.d_d2_max.mean(), "sd": g.d_d2_max.std(),
                                "raised_by_0.01": raised, "passive_d2_max": g.passive_d2_max.mean(),
                                "cars_of_ended_episodes": g.terminated.sum()}).reset_index()
    law = df[df.setting == "law"]
    h = law.groupby(["load_case", "element", "phase"])
    per_element = pd.DataFrame({"cars": h.size(), "d_d2_max": h.d_d2_max.mean(), "largest": h.d_d2_max.max(),
                                "law_d2_max": h.d2_max.mean(), "passive_d2_max": h.passive_d2_max.mean()}
                               ).reset_index().sort_values(["load_case", "d_d2_max"], ascending=[True, False])
    return per_setting, per_element


def plot(df: pd.DataFrame, path: Any) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(LOADS), 1, figsize=(10, 6), sharex=True)
    for ax, load in zip(axes, LOADS, strict=True):
        for setting, marker in zip(SETTINGS, "o^vs", strict=True):
            d = df[(df.setting == setting) & (df.load_case == load)]
            ax.scatter(d.s_m, d.d_d2_max, s=14, marker=marker, label=setting, alpha=0.7)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_ylabel(f"{load}: D2 max − passive's")
    axes[0].legend(fontsize=8, ncol=4)
    axes[-1].set_xlabel("where the car's D2 maximum occurs (m along the reference line)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def window_starts(spacing_m: float) -> list[float]:
    """Window starts every ``spacing_m`` over the line's admissible range (one env reset reads it)."""
    env = gym.make(f"monorail_env:{ENV_ID}", route="reference", comfort_baseline="none")
    try:
        env.reset(seed=0)
        candidates = env.unwrapped.window_candidates_m()
    finally:
        env.close()
    lo, hi = float(candidates[0]), float(candidates[-1])
    return [float(candidates[np.argmin(np.abs(candidates - s))]) for s in np.arange(lo, hi, spacing_m)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed-base", type=int, default=4100000)
    parser.add_argument("--spacing-m", type=float, default=200.0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", required=True)
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    if not args.spacing_m > 0 or args.workers < 1:
        parser.error(f"--spacing-m = {args.spacing_m}, --workers = {args.workers}: spacing > 0, workers >= 1")
    starts = sorted(set(window_starts(args.spacing_m)))
    jobs = [(setting, load, start, args.seed_base + i) for i, start in enumerate(starts) for load in LOADS
            for setting in SETTINGS]
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        rows = [r for rows in tqdm(pool.map(_episode, jobs), total=len(jobs), desc="episodes",
                                   disable=args.no_progress) for r in rows]
    df = pd.DataFrame(rows)
    per_setting, per_element = tables(df)
    command = "python experiments/line_d2_sources.py " + " ".join(sys.argv[1:] if argv is None else argv)
    page = "\n".join([
        "# Where on the reference line the law raises the D2 maximum", "", f"`{command}`", "",
        f"{len(starts)} windows ({starts[0]:.0f} – {starts[-1]:.0f} m), class {LINE_CLASS}; per car, the episode "
        "D2 maximum against the passive twin's on the same beam.", "",
        "## Per setting and load", "", per_setting.to_markdown(index=False, floatfmt=".4f"), "",
        "## The law, by where its maximum occurs (route element, planned speed phase)", "",
        per_element.to_markdown(index=False, floatfmt=".4f"), ""])
    with staged_outputs(args.out) as stage:
        df.to_csv(stage / "line_d2_sources.csv", index=False)
        (stage / "line_d2_sources.md").write_text(page)
        plot(df, stage / "line_d2_sources.png")
    print(page)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
