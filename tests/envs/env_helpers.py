"""Helpers shared by the environment tests (a uniquely named module: conftest names clash)."""

from __future__ import annotations

import functools
import os

import gymnasium as gym
import numpy as np

import monorail_env  # noqa: F401 - registers the ids

#: Every registered id: v0 and v1 of each scenario.
ALL_IDS = ("MonorailTrain-v0", "MonorailSingleCar-v0", "MonorailCurve-v0", "MonorailTrain-fast-v0",
           "MonorailTrain-v1", "MonorailSingleCar-v1", "MonorailCurve-v1", "MonorailTrain-fast-v1")


def make(env_id: str = "MonorailSingleCar-v0", **kwargs) -> gym.Env:
    """The bare env of ``env_id`` (no wrappers), so tests see its own truncation and errors."""
    return gym.make(f"monorail_env:{env_id}", **kwargs).unwrapped


def rollout(env: gym.Env, actions: np.ndarray, seed: int | None = 0) -> list[tuple]:
    """(obs, reward, terminated, truncated, info) of each step from reset(seed)."""
    obs, info = env.reset(seed=seed)
    out = [(obs, 0.0, False, False, info)]
    for a in actions:
        out.append(env.step(a))
    return out


@functools.cache
def gl_status() -> tuple[bool, str]:
    """Whether MuJoCo can render here, and why not."""
    import mujoco

    xml = ('<mujoco><visual><global offwidth="64" offheight="48"/></visual>'
           '<worldbody><geom size="1"/></worldbody></mujoco>')
    try:
        model = mujoco.MjModel.from_xml_string(xml)
        renderer = mujoco.Renderer(model, 48, 64)
        renderer.close()
    except Exception as exc:  # noqa: BLE001 - any backend failure means: no GL here
        return False, (f"no OpenGL backend for MuJoCo (MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}): {exc}; "
                       "install libegl1 (egl) or libosmesa6 (osmesa)")
    return True, ""
