"""Writes the regression reference of tests/envs/test_regression.py: observation and reward
trajectories of two ids for fixed seeds and actions.

    git worktree add /tmp/v020 a42d8e4     # 0.2.0 (0.3.0: 92174bd, trajectory_0.3.0.npz; 0.5.7:
                                           # the commit adding trajectory_0.5.7.npz, the working tree)
    (cd /tmp && PYTHONPATH=/tmp/v020 python /path/to/this/file tests/data/trajectory_0.2.0.npz)

With a second argument "mujoco" it runs the current code with the 0.2.0 tyre formulation
(``tyre_spin="mujoco"``), which is what the test compares. Since 0.5.7 the file also names the
CPU that numba compiled the force kernel for (``host_cpu``, LLVM's name): fast-math code is
generated per instruction set, so the last bits may differ on another CPU kind, and the test is
bit for bit only on the same one.
"""

import sys

import gymnasium as gym
import llvmlite.binding as llvm
import numpy as np

import monorail_env  # noqa: F401

#: (id, env steps) recorded; the seeds and the action stream are fixed below.
CASES = (("MonorailTrain-v1", 40), ("MonorailSingleCar-v0", 40))
RESET_SEED, ACTION_SEED = 7, 3


def record(extra: dict) -> dict[str, np.ndarray]:
    out = {}
    for env_id, n in CASES:
        env = gym.make(f"monorail_env:{env_id}", **extra)
        obs, _ = env.reset(seed=RESET_SEED)
        rng = np.random.default_rng(ACTION_SEED)
        rows, rewards = [obs], []
        for _ in range(n):
            obs, reward, *_ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
            rows.append(obs)
            rewards.append(reward)
        out[f"{env_id}_obs"] = np.array(rows)
        out[f"{env_id}_reward"] = np.array(rewards)
    return out


if __name__ == "__main__":
    extra = {"tyre_spin": "mujoco"} if len(sys.argv) > 2 and sys.argv[2] == "mujoco" else {}
    np.savez_compressed(sys.argv[1], host_cpu=np.array(llvm.get_host_cpu_name()), **record(extra))
