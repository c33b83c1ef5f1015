"""What full activity buys over semi-activity: passive, the semi-active skyhook, the active skyhook, the
clipped (semi-active) LQR oracle and the active LQR oracle on the same beams (issue 29 §2).

    python experiments/active_table.py --out docs/active

MonorailTrain-v1's scenario (4 cars, 80 km/h, class B, AW0), episodes of ``--duration`` s on the beams
``--seeds`` (paired: every controller rides the same beams); the semi-active rows on MonorailTrain-v1's
MR dampers, the active rows on MonorailTrainActive-v1's force actuators. Per row: the Sperling indices
(mean of the four cars' worst floor point), their change against passive on the same beams, the D2
maximum, and the actuators' mean net electrical power per actuator (W). Writes ``active_table.csv`` and
``active_table.md`` (staged, moved in whole) and prints the Markdown.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pandas as pd

import monorail_env  # noqa: F401
from monorail_env.agents import fixed
from monorail_env.envs.settings import without_passive_twin
from monorail_env.resume import staged_outputs

#: (row label, controller, id): the semi-active controllers on the v1 id, the active ones on the active id.
ROWS = (
    ("passive", "passive", "MonorailTrain-v1"),
    ("skyhook, semi-active (MR)", "skyhook", "MonorailTrain-v1"),
    ("skyhook, active", "skyhook_active", "MonorailTrainActive-v1"),
    ("LQR oracle, clipped (MR)", fixed.ORACLE, "MonorailTrain-v1"),
    ("LQR oracle, active", fixed.ACTIVE_ORACLE, "MonorailTrainActive-v1"),
)
#: Evaluation beams, apart from the tuning seeds of the laws (2000100-) and the oracle (1000-1002).
SEEDS = (5290000, 5290001, 5290002)


def ride(controller: str, env_id: str, seeds: tuple[int, ...], duration_s: float) -> list[dict[str, Any]]:
    """One episode per seed: the episode summary's means and the actuators' mean electrical power."""
    kwargs = {**without_passive_twin(gym.spec(env_id).kwargs), **fixed.env_kwargs_for(controller),
              "episode_duration": duration_s}
    env = gym.make(env_id, **kwargs).unwrapped
    policy = fixed.make_policy(controller, env)
    out = []
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        if policy is not None and hasattr(policy, "reset"):
            policy.reset()
        zero = np.zeros(env.action_space.shape, np.float32)
        power, steps = 0.0, 0
        while True:
            obs, _, terminated, truncated, info = env.step(zero if policy is None else policy.predict(obs)[0])
            power += float(np.sum(info.get("actuator_electric_power", 0.0)))
            steps += 1
            if terminated or truncated:
                break
        s = info["episode_summary"]
        out.append({"seed": seed, "sperling_lateral": float(np.mean(s["sperling_lateral"])),
                    "sperling_vertical": float(np.mean(s["sperling_vertical"])), "d2_max": float(max(s["d2_max"])),
                    "power_per_actuator_W": power / steps / len(env.action_names), "terminated": terminated})
    env.close()
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/active")
    parser.add_argument("--seeds", default=",".join(map(str, SEEDS)), help="comma-separated beam seeds")
    parser.add_argument("--duration", type=float, default=20.0, help="episode length (s)")
    args = parser.parse_args(argv)
    seeds = tuple(int(s) for s in args.seeds.split(","))
    t0 = time.perf_counter()
    per_seed = []
    for label, controller, env_id in ROWS:
        for r in ride(controller, env_id, seeds, args.duration):
            per_seed.append({"controller": label, "name": controller, "env_id": env_id, **r})
    df = pd.DataFrame(per_seed)
    base = df[df["name"] == "passive"].set_index("seed")
    rows = []
    for label, controller, env_id in ROWS:
        d = df[df["name"] == controller].set_index("seed")
        rows.append({
            "controller": label, "name": controller, "env_id": env_id,
            "sperling_lateral": d["sperling_lateral"].mean(),
            "d_lateral_pct": 100 * (d["sperling_lateral"] / base["sperling_lateral"] - 1).mean(),
            "sperling_vertical": d["sperling_vertical"].mean(),
            "d_vertical_pct": 100 * (d["sperling_vertical"] / base["sperling_vertical"] - 1).mean(),
            "d2_max": d["d2_max"].max(), "power_per_actuator_W": d["power_per_actuator_W"].mean(),
            "terminated": int(d["terminated"].sum()),
        })
    table = pd.DataFrame(rows)
    wall = time.perf_counter() - t0
    out = Path(args.out)
    with staged_outputs(out) as stage:
        table.to_csv(stage / "active_table.csv", index=False)
        df.to_csv(stage / "active_table_per_seed.csv", index=False)
        head = (f"`python experiments/active_table.py --out {args.out} --seeds {args.seeds} --duration "
                f"{args.duration:g}` ({wall:.0f} s): 4 cars, 80 km/h, class B, AW0, {args.duration:g} s per "
                f"beam; Sperling indices the mean of the four cars' worst floor point; Δ against passive on "
                f"the same beams (mean of the per-beam changes); power: the actuators' net electrical power "
                f"per actuator (drawn less regenerated, W).\n\n")
        (stage / "active_table.md").write_text(head + table.drop(columns=["name"]).to_markdown(
            index=False, floatfmt=".3f") + "\n")
    print((out / "active_table.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
