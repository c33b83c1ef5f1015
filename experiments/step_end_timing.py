"""An env step's end (sensors, reward, ``info``) as one compiled call (``step_statistics.end_of_step``,
0.5.5) against 0.5.4's sequence of compiled pieces and numpy sums (``step_end_054`` below), on
two copies of the same env in turn in one process, with HalfCheetah-v5 in the same rounds.

    python experiments/step_end_timing.py [--id MonorailTrain-v0] [--info-level full] [--steps 500] [--rounds 8]

Prints the median µs of a whole env step and of its end for each, each one's env steps/s against
HalfCheetah-v5's (the issue's env floor), and checks step by step that the two ends give the same
observations, rewards and ``info`` (docs/scaling.md §2).
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from typing import Any

import gymnasium as gym
import numpy as np

import monorail_env  # noqa: F401 - registers the ids
from monorail_env.envs import ENV_SPECS
from monorail_env.envs.monorail_train import (
    COMMAND_INFO_KEYS,
    REFERENCE_DAMPER_POWER_W,
    REFERENCE_WEIGHTED_MS,
    MonorailTrainEnv,
    all_finite,
    d2_excess,
    d2_penalty,
)
from monorail_env.physics.simulator import SimulationDiverged


def reward_054(env: MonorailTrainEnv, ms: np.ndarray, ms_base: np.ndarray | None, d2_worst: float,
               d2_twin_worst: float | None, power: np.ndarray, terminated: bool,
               steps_left: int) -> tuple[float, dict[str, float]]:
    """0.5.4's ``_get_rew``: the sums in numpy."""
    excess = ms if ms_base is None else ms - ms_base
    n_channels = excess.shape[0] * excess.shape[1]
    terms = {
        "reward_comfort_vertical": -env.comfort_weight_vertical * (float(excess[:, :, 0].sum()) / n_channels)
        / REFERENCE_WEIGHTED_MS,
        "reward_comfort_lateral": -env.comfort_weight_lateral * (float(excess[:, :, 1].sum()) / n_channels)
        / REFERENCE_WEIGHTED_MS,
        "reward_d2": -env.d2_weight * d2_penalty(d2_worst, env.d2_threshold)
        - (env.d2_excess_weight * float(d2_excess(d2_worst, d2_twin_worst, env.d2_excess_power))
           if d2_twin_worst is not None else 0.0),
        "reward_energy": -env.energy_weight * float(power.sum()) / (len(power) * REFERENCE_DAMPER_POWER_W),
        "reward_termination": -env.termination_penalty * steps_left if terminated else 0.0,
    }
    return math.fsum(terms.values()), terms


def step_end_054(env: MonorailTrainEnv) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
    """0.5.4's ``_step_end``: the mean squares, the observation, the finiteness check and the
    safety statistics each a compiled call of its own, the reward's sums in numpy."""
    sim = env._require_sim()
    mode, command, error = env._pending_step()
    env._pending = None
    steps_left = env._max_steps - env._step_count
    ms_base = None
    try:
        if error is not None:
            raise error
        ms = sim.take_weighted_acceleration_ms()
        if env._twin is not None:
            ms_base = env._twin.take_weighted_acceleration_ms()
        obs = env._observe()
        if not all_finite(ms.reshape(-1), obs):
            raise SimulationDiverged(f"a sensor reading became non-finite at t = {sim.time_s:.4f} s")
    except SimulationDiverged as exc:
        return env._diverged_step(str(exc), steps_left)
    worst_bogie = env._update_safety()
    d2_twin_worst = env._update_twin_safety() if env._twin is not None else None
    env._ms_sum += ms
    env._ms_steps += 1
    power = sim.damper_power_W[env._ctrl_idx]
    ends = env._episode_end(worst_bogie)
    terminated = "termination_reason" in ends
    truncated = "truncation_reason" in ends
    reward, terms = reward_054(env, ms, ms_base, float(env._d2_b[worst_bogie]), d2_twin_worst, power, terminated,
                               steps_left)
    if env.info_level == "minimal":
        info = {**terms, **ends, "time_s": sim.time_s}
        if terminated or truncated:
            info["episode_summary"] = env._episode_summary()
            env._ended = ends.get("termination_reason") or ends.get("truncation_reason")
        return obs, reward, terminated, truncated, info
    info = {**terms, **ends, "time_s": sim.time_s, **env._motion(), "d1": env._d1.copy(), "d2": env._d2.copy(),
            "realised_damper_force": sim.damper_force_N[env._ctrl_idx], "damper_power": power,
            "weighted_acceleration_ms": ms}
    if ms_base is not None:
        info["baseline_weighted_acceleration_ms"] = ms_base
        info["baseline_d2"] = env._twin_d2.copy()
    if mode in COMMAND_INFO_KEYS and command is not None:
        info[COMMAND_INFO_KEYS[mode]] = command.copy()
    if terminated or truncated:
        info["episode_summary"] = env._episode_summary()
        env._ended = ends.get("termination_reason") or ends.get("truncation_reason")
    return obs, reward, terminated, truncated, info


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return bool(np.array_equal(a, b))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0].replace("``", ""))
    parser.add_argument("--id", default="MonorailTrain-v0")
    parser.add_argument("--info-level", choices=("full", "minimal"), default="full")
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--rounds", type=int, default=8)
    args = parser.parse_args(argv)
    kwargs = {**ENV_SPECS[args.id], "info_level": args.info_level}
    ends = {"0.5.5 end_of_step": MonorailTrainEnv._step_end, "0.5.4 pieces": step_end_054}
    envs = {name: MonorailTrainEnv(**kwargs) for name in ends}
    for env in envs.values():
        env.reset(seed=0)
    cheetah = gym.make("HalfCheetah-v5")
    cheetah.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (args.steps, *next(iter(envs.values())).action_space.shape)).astype(np.float32)
    cheetah_actions = rng.uniform(-1, 1, (args.steps, *cheetah.action_space.shape)).astype(np.float32)
    step_us: dict[str, list[float]] = {name: [] for name in [*ends, "HalfCheetah-v5"]}
    end_us: dict[str, list[float]] = {name: [] for name in ends}
    mismatches = 0
    for _ in range(args.rounds):
        outputs: dict[str, list[tuple]] = {}
        for name, end in ends.items():
            env, out, in_end = envs[name], [], 0.0
            t0 = time.perf_counter()
            for action in actions:
                env._step_begin(action)
                env._step_physics()
                t1 = time.perf_counter()
                result = end(env)
                in_end += time.perf_counter() - t1
                out.append(result)
                if result[2] or result[3]:
                    env.reset()
            step_us[name].append((time.perf_counter() - t0) / args.steps * 1e6)
            end_us[name].append(in_end / args.steps * 1e6)
            outputs[name] = out
        t0 = time.perf_counter()
        for action in cheetah_actions:
            _, _, terminated, truncated, _ = cheetah.step(action)
            if terminated or truncated:
                cheetah.reset()
        step_us["HalfCheetah-v5"].append((time.perf_counter() - t0) / args.steps * 1e6)
        new, old = outputs.values()
        for a, b in zip(new, old, strict=True):
            mismatches += not all(_same(x, y) for x, y in zip(a, b, strict=True))
    m = statistics.median
    for name in ends:
        ratio = m([c / s for c, s in zip(step_us["HalfCheetah-v5"], step_us[name], strict=True)])
        print(f"{args.id} ({args.info_level} info), {name}: env step {m(step_us[name]):.0f} us, its end "
              f"{m(end_us[name]):.1f} us; env steps/s {ratio:.3f} x HalfCheetah-v5's")
    names = list(ends)
    print(f"end {names[0]} / {names[1]}: {m([a / b for a, b in zip(*(end_us[n] for n in names), strict=True)]):.2f}; "
          f"whole step {m([a / b for a, b in zip(*(step_us[n] for n in names), strict=True)]):.3f}; "
          f"steps whose outputs differ: {mismatches} of {args.rounds * args.steps}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
