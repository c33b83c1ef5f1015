"""The passive twin: the same train with passive dampers on the same beam, stepped beside the
controlled one, the reference of the comfort reward (``comfort_baseline="passive_twin"``) and of
the D2 excess term.

``MonorailTrainEnv`` builds it (``build_twin``), resets it onto the train's beam (``reset_twin``),
steps it with the train, through a two-thread ``envs.threads.PhysicsPool`` where that pays
(``twin_on_thread``; a vector env's pool steps every train and twin), and reads its D2 (``TwinSafety``).
Its weighted mean squares come from the simulator itself (``TrainSimulator.take_weighted_acceleration_mean_square``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..config import ScenarioConfig
from ..physics.simulator import TrainSimulator
from .step_statistics import bogie_safety

#: ``twin_thread=None`` steps the passive twin on a thread of its own from this many cars on: a
#: single car's ten physics steps cost about what the thread's hand-off does (33-42 us on the
#: reference VM), and stepping it so gained 1.02-1.05x where four cars gained 1.38-1.49x
#: (``experiments/twin_thread_timing.py``).
TWIN_THREAD_MIN_CARS = 2


def build_twin(new_simulator: Callable[[ScenarioConfig, Any, bool], TrainSimulator], scenario: ScenarioConfig,
               vehicle: Any) -> TrainSimulator:
    """The twin of the train ``new_simulator`` (the env's hook, ``visual`` False: the renderer draws
    the twin from the train's model) builds for ``scenario`` and ``vehicle``; every damper passive,
    a simulator's default."""
    return new_simulator(scenario, vehicle, False)


def reset_twin(twin: TrainSimulator, train: TrainSimulator, seed: int, speed_reference: Any) -> None:
    """Settle ``twin`` on ``train``'s beam after ``train.reset(seed=seed)``: the same profiles, not
    synthesised again, and the same seed, which gives its tyres the same run-out phases."""
    twin.reset(seed=seed, profiles=train.profiles, speed_reference=speed_reference)


def twin_on_thread(setting: bool | None, cores: int, n_cars: int) -> bool:
    """Whether a step runs the twin's physics on its own thread: ``setting`` (the env's
    ``twin_thread``), or where None, with two cores or more and TWIN_THREAD_MIN_CARS cars or more."""
    if setting is None:
        return cores >= 2 and n_cars >= TWIN_THREAD_MIN_CARS
    return setting


class TwinSafety:
    """The twin's overturning coefficients now, per bogie (bogie b = 2 car + [front, rear]) and per
    car (its larger bogie: ``info["baseline_d2"]``), and their episode maxima; its tyres have the
    train's rows (the same model)."""

    def __init__(self, n_cars: int) -> None:
        self.d1_b, self.d2_b = np.zeros(2 * n_cars), np.zeros(2 * n_cars)
        self.d1, self.d2 = np.zeros(n_cars), np.zeros(n_cars)
        self.d1_max, self.d2_max = np.zeros(n_cars), np.zeros(n_cars)

    def update(self, twin: TrainSimulator, run_l: np.ndarray, run_r: np.ndarray, stab_l: np.ndarray,
               stab_r: np.ndarray) -> float:
        """Read them from ``twin``'s tyre forces (``step_statistics.bogie_safety``, the train's
        rows ``run_l``... of its tyres); returns the largest bogie D2."""
        b = bogie_safety(twin.tyre_radial_force_N, run_l, run_r, stab_l, stab_r, self.d1_b, self.d2_b, self.d1,
                         self.d2, self.d1_max, self.d2_max)
        return float(self.d2_b[b])


__all__ = ["TWIN_THREAD_MIN_CARS", "TwinSafety", "build_twin", "reset_twin", "twin_on_thread"]
