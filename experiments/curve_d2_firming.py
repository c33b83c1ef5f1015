"""Which damper motion moves the R100 route's D2 maximum: the dampers firmed (all, the vertical
ones, the lateral ones) or softened, and the body's roll relative to its bogie damped, each held
over the whole route, against passive on the same beams.

    python experiments/curve_d2_firming.py --seed-base 4100000 --seeds 3 \
        --out docs/control_operating_range/curve_d2_firming          # 84 episodes, 1.5 min on 2 cores

The study behind the law's relative roll damping near curves (``classical.CURVE_ROLL_GAIN``,
docs/control_operating_range.md, "Relative roll damping on curves"). Two kinds of setting:

- ``firm_<dampers>@<a>``: ``action_mode="damping"`` with the constant action ``a`` on those dampers
  (0 elsewhere): the force is ``force_ratio(a)`` times the passive damper's, -1 the MR damper off,
  +0.5 about 2.8 times, +1 eight times (capped by the MR damper's full-current force);
- ``relative_roll@<c>``: ``action_mode="passive_offset"``: the passive dampers plus, on each vertical
  damper, ``-c (v - v_pair) / 2`` (N; v its extension rate, v_pair its partner's across the bogie).

``MonorailCurve-v1`` at its 36 km/h on class A, AW0 and AW3. Writes ``curve_d2_firming.csv`` (one row
per episode) and ``curve_d2_firming.md`` (``agents/floors.paired_change`` per load and setting),
staged and moved in whole.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor

import gymnasium as gym
import numpy as np
import pandas as pd
from tqdm.auto import tqdm

import monorail_env  # noqa: F401
from monorail_env.agents.classical import relative_roll_velocity, vertical_partners
from monorail_env.agents.evaluate import own_duration_s
from monorail_env.agents.floors import paired_with_passive
from monorail_env.envs.settings import without_passive_twin
from monorail_env.names import parse_damper_name
from monorail_env.resume import staged_outputs

ENV_ID = "MonorailCurve-v1"
SPEED_KMH, TRACK_CLASS, LOADS = 36.0, "A", ("AW0", "AW3")
#: (kind, dampers, value): the settings of the study; ("passive", "", 0) is the reference.
SETTINGS: tuple[tuple[str, str, float], ...] = (
    ("passive", "", 0.0),
    *((f"firm_{group}", group, a) for group in ("all", "vertical", "lateral") for a in (-1.0, 0.5, 1.0)),
    *(("relative_roll", "vertical", c) for c in (1.2e4, 3.6e4, 8.4e4, 2.0e5)),
)


def label(kind: str, value: float) -> str:
    return "passive" if kind == "passive" else f"{kind}@{value:g}"


def command(kind: str, group: str, value: float, names: list[str], pair: np.ndarray,
            scale: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """A setting's action as a function of the controlled dampers' extension rates (m/s): a constant
    for the firming settings (built once), the relative roll force over the force scale otherwise."""
    if kind.startswith("firm_"):
        chosen = np.array([group == "all" or parse_damper_name(n).kind == group for n in names])
        constant = np.where(chosen, value, 0.0).astype(np.float32)
        return lambda v_rel: constant
    if kind == "relative_roll":
        return lambda v_rel: np.clip(-value * relative_roll_velocity(v_rel, pair) / scale, -1.0, 1.0).astype(
            np.float32)
    zero = np.zeros(len(names), np.float32)
    return lambda v_rel: zero


def _episode(job: tuple[str, str, float, str, int]) -> dict:
    kind, group, value, load, seed = job
    mode = "passive_offset" if kind in ("passive", "relative_roll") else "damping"
    env = gym.make(f"monorail_env:{ENV_ID}", max_episode_steps=-1, **without_passive_twin({
        "speed_kmh": SPEED_KMH, "track_class": TRACK_CLASS, "load_case": load,
        "episode_duration": own_duration_s(ENV_ID, SPEED_KMH), "action_mode": mode, "observe_damper_state": True}))
    try:
        obs, _ = env.reset(seed=seed)
        u = env.unwrapped
        names = list(u.action_names)
        act = command(kind, group, value, names, vertical_partners(names), np.asarray(u.force_scale_N, dtype=float))
        velocity = u.observation_structure["damper_velocity"]
        while True:
            obs, _, terminated, truncated, info = env.step(act(np.asarray(obs[velocity], dtype=float)))
            if terminated or truncated:
                break
    finally:
        env.close()
    summary = info["episode_summary"]
    return {"controller": label(kind, value), "load_case": load, "seed": seed,
            "lateral": float(np.mean(summary["sperling_lateral"])),
            "vertical": float(np.mean(summary["sperling_vertical"])), "d2": float(np.max(summary["d2_max"]))}


def table(df: pd.DataFrame) -> pd.DataFrame:
    """Per load and setting: ``paired_change`` against passive on the same seeds."""
    return paired_with_passive(df, ["load_case"], sort=False)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed-base", type=int, default=4100000)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", required=True)
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    if args.seeds < 1 or args.workers < 1:
        parser.error(f"--seeds = {args.seeds}, --workers = {args.workers}: each must be at least 1")
    jobs = [(*s, load, seed) for load in LOADS for seed in range(args.seed_base, args.seed_base + args.seeds)
            for s in SETTINGS]
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        df = pd.DataFrame(tqdm(pool.map(_episode, jobs), total=len(jobs), desc="episodes", disable=args.no_progress))
    out = table(df)
    command = "python experiments/curve_d2_firming.py " + " ".join(sys.argv[1:] if argv is None else argv)
    cols = ["load_case", "controller", "d_d2_max", "d_lateral_pct", "d_vertical_pct"]
    page = "\n".join(["# The R100 route's D2 maximum against damper settings held over the route", "",
                      f"`{command}`", "", "Per load and setting, against passive on the same beams: the mean "
                      "paired change of the episode's D2 maximum over cars and the change of the seed-mean "
                      "car-mean Sperling indices (%).", "",
                      out[cols].to_markdown(index=False, floatfmt=".4f"), ""])
    with staged_outputs(args.out) as stage:
        df.to_csv(stage / "curve_d2_firming.csv", index=False)
        (stage / "curve_d2_firming.md").write_text(page)
    print(page)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
