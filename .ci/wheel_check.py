"""CI: the package installed from a wheel (not editable, no source tree on the path) makes every id.

Run from an empty directory by .ci/run with the wheel venv's python:
    python wheel_check.py
Fails (non-zero exit) if any registered id cannot be made, reset and stepped (the vector-only per-car
ids through ``gym.make_vec``), or if the package was imported from a source checkout instead of
site-packages.
"""

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import monorail_env
from monorail_env.envs import ENV_IDS, PER_CAR_ENV_SPECS, PER_CAR_LINE_ENV_SPECS

location = Path(monorail_env.__file__).resolve()
if "site-packages" not in location.parts:
    sys.exit(f"monorail_env was imported from {location}, not from an installed wheel")
print(f"monorail_env {monorail_env.__version__} from {location.parent}")
for env_id in ENV_IDS:
    env = gym.make(f"monorail_env:{env_id}")
    obs, _ = env.reset(seed=0)
    obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
    if not (np.isfinite(obs).all() and np.isfinite(reward)):
        sys.exit(f"{env_id}: non-finite step")
    env.close()
    print(f"{env_id}: one step, reward {reward:.4f}")
for env_id in (*PER_CAR_ENV_SPECS, *PER_CAR_LINE_ENV_SPECS):  # vector-only: the cars of one train
    venv = gym.make_vec(f"monorail_env:{env_id}", num_envs=4)
    obs, _ = venv.reset(seed=0)
    obs, reward, terminated, truncated, _ = venv.step(venv.action_space.sample())
    if not (np.isfinite(obs).all() and np.isfinite(reward).all()):
        sys.exit(f"{env_id}: non-finite step")
    venv.close()
    print(f"{env_id}: one step of {venv.num_envs} cars, rewards {np.round(reward, 4).tolist()}")
from monorail_env.agents.classical import load_gains  # noqa: E402
from monorail_env.agents.train import load_hyperparams  # noqa: E402

load_gains()
load_hyperparams("ppo", "MonorailTrain-v0")
print("wheel check passed")
