"""The observation: its blocks and their names, the vector read from the train, and sensor noise.

``observation_blocks`` names every channel of the optional blocks a ``MonorailTrainEnv`` is set to
observe (the class docstring's Observation Space), ``lay_out`` places them in the vector and
``block_starts`` tells the compiled ``step_statistics.fill_observation`` where each block begins.
``observe`` reads the vector at a reset (a step's comes from ``step_statistics.end_of_step``, the
same blocks in the same compiled code) and ``SensorNoise`` adds the accelerometers' noise and bias.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .. import names
from ..config.validation import number
from ..physics.simulator import TrainSimulator
from ..sensors.accelerometers import ANGULAR, POINTS
from .step_statistics import OBSERVATION_BLOCKS, fill_observation

#: One observation block: its name (``observation_structure``'s key) and its channels' names.
Block = tuple[str, list[str]]


def observation_blocks(n_cars: int, action_names: Sequence[str], bogie_names: Sequence[str], *,
                       damper_state: bool = False, previous_action: bool = False, speed: bool = False,
                       velocity_estimate: bool = False, angular_velocity: bool = False,
                       stabilizing_imbalance: bool = False) -> list[Block]:
    """The blocks in their order: the floor and angular accelerations always, then those the flags
    (the env's ``observe_*`` settings) turn on; ``action_names`` are the controlled dampers'."""
    floor = [(c, p, d) for c in range(n_cars) for p in POINTS for d in ("vertical", "lateral")]
    blocks: list[Block] = [
        ("floor_acceleration", [names.floor_acceleration_column(c, p, d) for c, p, d in floor]),
        ("angular_acceleration", [names.angular_acceleration_column(c, a) for c in range(n_cars) for a in ANGULAR]),
    ]
    if damper_state:
        blocks.append(("damper_velocity", [names.damper_signal(n, "velocity_mps") for n in action_names]))
        blocks.append(("damper_stroke", [names.damper_signal(n, "stroke_m") for n in action_names]))
    if previous_action:
        blocks.append(("previous_action", [names.damper_signal(n, "previous_action")
                                                  for n in action_names]))
    if speed:
        blocks.append(("speed", ["speed_mps"]))
    if velocity_estimate:
        blocks.append(("floor_velocity_estimate", [names.floor_velocity_name(c, p, d) for c, p, d in floor]))
    if angular_velocity:
        blocks.append(("angular_velocity", [names.angular_velocity_name(c, a) for c in range(n_cars)
                                            for a in ANGULAR]))
    if stabilizing_imbalance:
        blocks.append(("stabilizing_imbalance", [names.bogie_signal(b, "stabilizing_imbalance")
                                                        for b in bogie_names]))
    return blocks


def lay_out(blocks: Sequence[Block]) -> tuple[list[str], dict[str, slice]]:
    """Every channel's name in vector order, and each block's slice of the vector."""
    names: list[str] = []
    structure: dict[str, slice] = {}
    for name, labels in blocks:
        start = len(names)
        names += labels
        structure[name] = slice(start, len(names))
    return names, structure


def block_starts(structure: dict[str, slice]) -> np.ndarray:
    """``fill_observation``'s ``starts``: where each of ``OBSERVATION_BLOCKS`` begins (-1: absent).
    A block the compiled code has no place for is refused (a subclass adds its own blocks after
    these, and fills them itself)."""
    unplaced = sorted(set(structure) - set(OBSERVATION_BLOCKS))
    if unplaced:
        raise RuntimeError(f"observation blocks {unplaced} have no place in step_statistics.OBSERVATION_BLOCKS")
    return np.array([structure[b].start if b in structure else -1 for b in OBSERVATION_BLOCKS], dtype=np.int64)


def observe(sim: TrainSimulator, obs: np.ndarray, starts: np.ndarray, ctrl_idx: np.ndarray, action: np.ndarray,
            stab_l: np.ndarray, stab_r: np.ndarray, speed: slice | None) -> None:
    """Write the observation now into ``obs`` (before any sensor noise): every block in one
    compiled call, then the mean speed at ``speed`` where it is observed (numpy's mean; below 8 cars
    numpy adds in turn, as ``end_of_step`` does, so a reset's and a step's speeds agree bit for bit)."""
    lin, ang = sim.measure_accelerations()
    fill_observation(obs, starts, lin, ang, sim.damper_velocity_mps, sim.damper_stroke_m, ctrl_idx, action,
                     sim.weighted_acc_accum, sim.data.qvel, sim.car_body_dofs, sim.tyre_radial_force_N, stab_l, stab_r)
    if speed is not None:
        obs[speed] = sim.car_speed_mps.mean()


def noise_pair(name: str, value: Any) -> tuple[float, float]:
    """A sensor noise setting checked: a float (both kinds of channel) or (linear m/s^2, angular
    rad/s^2), each >= 0."""
    if isinstance(value, Sequence) and not isinstance(value, str):
        if len(value) != 2:
            raise ValueError(f"{name} = {value!r}: expected one number or two (linear m/s^2, angular rad/s^2)")
        return number(f"{name}[0]", value[0], lo=0.0), number(f"{name}[1]", value[1], lo=0.0)
    v = number(name, value, lo=0.0)
    return v, v


class SensorNoise:
    """The accelerometers' white noise (``sensor_noise_std``) and constant per-episode bias
    (``sensor_bias_std``) on the acceleration channels, the first ``n_channels`` of the vector:
    floor (m/s^2) then angular (rad/s^2). Both are drawn from the env's ``np_random``, so they
    follow ``reset(seed=...)``."""

    def __init__(self, n_cars: int, noise_std: tuple[float, float], bias_std: tuple[float, float]) -> None:
        n_floor = n_cars * len(POINTS) * 2
        self.n_channels = n_floor + n_cars * len(ANGULAR)
        self.noise_std = np.empty(self.n_channels)
        self.noise_std[:n_floor], self.noise_std[n_floor:] = noise_std
        self.bias_std = np.empty(self.n_channels)
        self.bias_std[:n_floor], self.bias_std[n_floor:] = bias_std
        self.bias = np.zeros(self.n_channels)
        self._noisy = bool(self.noise_std.any())
        self._biased = bool(self.bias_std.any())

    def new_episode(self, rng: np.random.Generator) -> None:
        """Draw the episode's bias (no draw where there is none, so a noiseless env's stream is untouched)."""
        self.bias = self.bias_std * rng.standard_normal(self.n_channels) if self._biased else self.bias * 0.0

    def add(self, obs: np.ndarray, rng: np.random.Generator) -> bool:
        """Add the bias and a draw of the noise to ``obs``; whether there was any."""
        n = self.n_channels
        if self._noisy:
            obs[:n] += self.bias + self.noise_std * rng.standard_normal(n)
        elif self._biased:
            obs[:n] += self.bias
        else:
            return False
        return True


__all__ = ["Block", "SensorNoise", "block_starts", "lay_out", "noise_pair", "observation_blocks", "observe"]
