"""The reward, declared once: its terms from what a step produces, for the whole train or per car.

``reward_terms`` is the one formula (the class docstring's Rewards section of ``MonorailTrainEnv``).
It works on scalars or on arrays with one entry per car, so the same lines give

* the train's terms (``train_reward``, the env's per-step call): the comfort mean squares averaged
  over every car's floor points, the worst bogie's D2 (and the passive twin's worst), the power of
  every controlled damper, from the sums the compiled ``step_statistics.end_of_step`` returns;
* each car's terms (``car_reward_terms``, read by the per-car views): the same comfort and energy
  averaged over the car's own floor points and dampers, the D2 of its own bogies (and its twin's),
  the shared termination term, from a step's ``info``.

Every car has the same number of floor points and of controlled dampers (the per-car views refuse
anything else), so the train's comfort and energy terms are the mean over cars of the cars' terms
(up to rounding: the train adds its channels in turn, ``tests/envs/test_reward.py`` holds
them within 1e-12); its D2 term is the worst bogie's of the whole train, not a mean.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Protocol

import numpy as np

from ..metrics.safety import OVERTURNING_LIMIT
from ..metrics.sperling import AMPLITUDE_SQUARED_PER_ONESIDED_PSD, MPS2_TO_CMPS2, SPERLING_FILTER_EXPONENT

#: Sperling index whose weighted mean square is one unit of comfort cost: 2.5, the GB 5599-85
#: passenger-car boundary between "excellent" and "good".
REFERENCE_SPERLING = 2.5
#: Weighted mean square (m^2/s^4) at which the filter-form Sperling index is REFERENCE_SPERLING:
#: the inverse of W = (2 (100 a_w,rms)^2)^(1/6.67) (``metrics.sperling_from_weighted_rms``).
REFERENCE_WEIGHTED_MEAN_SQUARE = REFERENCE_SPERLING ** (1.0 / SPERLING_FILTER_EXPONENT) / (
    AMPLITUDE_SQUARED_PER_ONESIDED_PSD * MPS2_TO_CMPS2**2
)
#: Dissipated power per controlled damper (W) that costs one unit of energy penalty.
REFERENCE_DAMPER_POWER_W = 100.0
#: Largest ``d2_excess_power`` (a bound that catches typos): at 32 the p-norm of a D2 history is
#: already its largest value within a factor n^(1/32) for n steps at that value (1.27 for 2000).
MAX_D2_EXCESS_POWER = 32.0
#: Reward terms, in the order they appear in ``info`` (their correctly rounded sum is the reward).
REWARD_TERMS = ("reward_comfort_vertical", "reward_comfort_lateral", "reward_d2", "reward_energy",
                "reward_termination")


class RewardWeights(Protocol):
    """The reward's settings: ``EnvSettings`` (what the env's step passes) or the env itself (its
    attributes read the settings; a training loop may change a weight between steps, as the
    ``lagrangian`` option does with ``d2_excess_weight``)."""

    @property
    def comfort_weight_vertical(self) -> float: ...
    @property
    def comfort_weight_lateral(self) -> float: ...
    @property
    def d2_weight(self) -> float: ...
    @property
    def d2_threshold(self) -> float: ...
    @property
    def d2_excess_weight(self) -> float: ...
    @property
    def d2_excess_power(self) -> float: ...
    @property
    def energy_weight(self) -> float: ...
    @property
    def actuator_power_weight(self) -> float: ...  # active mode only (issue 29 §2)


def d2_penalty(d2: Any, threshold: float) -> Any:
    """((D2 - threshold) / (0.8 - threshold))^2 above the threshold, else 0: smooth (C1), 1 at the
    0.8 limit, 4 at lift-off for threshold 0.6, so the agent feels D2 before it becomes unsafe.
    A float (the env's per-step call) or an array (per car)."""
    x = (d2 - threshold) / (OVERTURNING_LIMIT - threshold)
    if isinstance(x, np.ndarray):
        return np.where(x > 0.0, x * x, 0.0)
    return x * x if x > 0.0 else 0.0


def d2_cost(d2: float, threshold: float) -> float:
    """The per-step CMDP cost (``info["cost"]``): 1.0 where the worst bogie's D2 is above
    ``threshold``, else 0.0 (a NaN D2, a diverged step, is handled by the caller)."""
    return 1.0 if d2 > threshold else 0.0


def car_cost(d2_car: float, threshold: float) -> float:
    """One car's share of the CMDP cost, as the per-car views put it in each car's info: 1.0 where
    that car's D2 (its worse bogie's) is above ``threshold`` or not finite (a diverged step), else 0.0;
    the train's ``info["cost"]`` is the largest of them."""
    return 1.0 if not math.isfinite(d2_car) else d2_cost(d2_car, threshold)


def d2_excess(d2: Any, d2_twin: Any, power: float) -> Any:
    """The D2 cost above the passive twin's (``d2_excess_weight`` weighs it). ``power`` 1:
    ``max(0, D2 - D2_twin)``, only raising D2 over passive costs. ``power`` p > 1: the signed
    ``(0.8 / p) * ((D2 / 0.8)^p - (D2_twin / 0.8)^p)``, whose sum over an episode compares the
    p-norms of the two D2 histories, which tend to their maxima as p grows: the D2 maximum, the
    statistic a safety floor is judged on, with the peaks of every step counted rather than only the
    largest (slope 1 at the 0.8 limit, (D2 / 0.8)^(p - 1) below it). Scalars or arrays."""
    if power == 1.0:
        if type(d2) is float and type(d2_twin) is float:  # the env's per-step call: one subtraction, one max
            return max(0.0, d2 - d2_twin)
        return np.maximum(0.0, np.subtract(d2, d2_twin))
    # numpy's pow for p > 1 (its SIMD pow differs from Python's ** in the last bits)
    scale = OVERTURNING_LIMIT / power
    return scale * (np.power(np.divide(d2, OVERTURNING_LIMIT), power)
                    - np.power(np.divide(d2_twin, OVERTURNING_LIMIT), power))


def termination_term(termination_penalty: float, terminated: bool, steps_left: int) -> float:
    """``-termination_penalty * steps_left`` on a terminating step, else 0: ending early never pays.
    Shared by every car (``car_reward_terms`` reads it from ``info``)."""
    return -termination_penalty * steps_left if terminated else 0.0


def reward_terms(weights: RewardWeights, vertical_mean_square: Any, lateral_mean_square: Any, d2: Any,
                 d2_twin: Any, power_sum_W: Any, n_dampers: int, termination: Any) -> dict[str, Any]:
    """The reward terms, by name (``REWARD_TERMS``), of a train or of each car (floats or arrays).

    ``vertical_mean_square``/``lateral_mean_square`` (m^2/s^4): the mean over the floor points of
    the Sperling-weighted mean squares over the step, less the passive twin's where it has one;
    ``d2``: the worst bogie's D2 now; ``d2_twin``: the twin's, or None (no D2 excess term);
    ``power_sum_W``: the dissipated power of the ``n_dampers`` controlled dampers (W);
    ``termination``: ``termination_term``'s value."""
    reward_d2 = -weights.d2_weight * d2_penalty(d2, weights.d2_threshold)
    if d2_twin is not None:
        reward_d2 = reward_d2 - weights.d2_excess_weight * d2_excess(d2, d2_twin, weights.d2_excess_power)
    return {
        "reward_comfort_vertical": -weights.comfort_weight_vertical * vertical_mean_square
        / REFERENCE_WEIGHTED_MEAN_SQUARE,
        "reward_comfort_lateral": -weights.comfort_weight_lateral * lateral_mean_square
        / REFERENCE_WEIGHTED_MEAN_SQUARE,
        "reward_d2": reward_d2,
        "reward_energy": -weights.energy_weight * power_sum_W / (n_dampers * REFERENCE_DAMPER_POWER_W),
        "reward_termination": termination,
    }


def train_reward(weights: RewardWeights, vertical_sum: float, lateral_sum: float, n_channels: int,
                 d2_worst: float, d2_twin_worst: float | None, power_sum_W: float, n_dampers: int,
                 termination: float, actuator_power_W: float | None = None) -> tuple[float, dict[str, float]]:
    """The train's reward and its terms: ``vertical_sum``/``lateral_sum`` the sums over the
    ``n_channels`` floor points of every car of the weighted mean squares less the twin's (as
    ``end_of_step`` returns them), the worst bogie's D2 of the train (and of its twin, or None);
    ``actuator_power_W``: in active mode the actuators' net electrical power, the step's mean (W),
    which ``reward_energy`` also holds at ``actuator_power_weight`` (issue 29 §2; None elsewhere). The
    reward is the terms' correctly rounded sum (``math.fsum``)."""
    terms = reward_terms(weights, vertical_sum / n_channels, lateral_sum / n_channels, d2_worst, d2_twin_worst,
                         power_sum_W, n_dampers, termination)
    if d2_twin_worst is not None:
        terms["reward_d2"] = float(terms["reward_d2"])  # numpy's pow (d2_excess_power > 1) gives a numpy float
    if actuator_power_W is not None:  # issue 29 §2: the actuators' power, next to the dampers' energy
        terms["reward_energy"] -= weights.actuator_power_weight * actuator_power_W / (
            n_dampers * REFERENCE_DAMPER_POWER_W)
    return math.fsum(terms.values()), terms


def diverged_reward(termination: float) -> tuple[float, dict[str, float]]:
    """A diverged step's reward and terms: the termination term alone (nothing else was measured)."""
    terms = dict.fromkeys(REWARD_TERMS, 0.0)
    terms["reward_termination"] = termination
    return math.fsum(terms.values()), terms


def point_mean(mean_square: np.ndarray, power: float) -> np.ndarray:
    """Power mean over a car's floor points (axis 1): the mean at 1, towards the worst point above."""
    return (np.mean(mean_square**power, axis=1)) ** (1.0 / power)


def car_reward_terms(weights: RewardWeights, info: Mapping[str, Any], point_power: float = 1.0,
                     comfort_scale: np.ndarray | None = None) -> dict[str, Any]:
    """Each car's reward terms (arrays, head car first) from a step's full ``info``: its floor
    points' comfort, its bogies' D2 penalty (and excess over its passive twin's where
    ``d2_excess_weight`` > 0), its dampers' energy, and the shared ``reward_termination`` (the
    train's float, the same for every car).

    ``point_power`` > 1 weighs a car's floor points by a power mean of their weighted mean squares
    instead of their mean (the controlled train's less the twin's): the Sperling index of a car is
    its worst point's, and the mean lets a policy trade the worst point for the others. A diverged
    step (no mean squares in its ``info``) gives every car the termination term alone.
    ``comfort_scale`` (n_cars, 2: vertical, lateral), where given, multiplies the comfort terms
    (``RelativeComfort``: each car's comfort relative to its passive twin's)."""
    termination = info["reward_termination"]
    d2 = np.asarray(info["d2"], dtype=float)
    if "weighted_acceleration_ms" not in info:  # a diverged step: nothing was measured
        zeros = np.zeros(d2.shape[0])
        return {**dict.fromkeys(REWARD_TERMS[:-1], zeros), "reward_termination": termination}
    mean_square = info["weighted_acceleration_ms"]
    twin = info.get("baseline_weighted_acceleration_ms")
    if point_power == 1.0:
        excess = mean_square - twin if twin is not None else mean_square
        vertical, lateral = excess[:, :, 0].mean(axis=1), excess[:, :, 1].mean(axis=1)
    else:
        vertical, lateral = point_mean(mean_square[:, :, 0], point_power), point_mean(mean_square[:, :, 1], point_power)
        if twin is not None:
            vertical = vertical - point_mean(twin[:, :, 0], point_power)
            lateral = lateral - point_mean(twin[:, :, 1], point_power)
    d2_twin = np.asarray(info["baseline_d2"], dtype=float) if weights.d2_excess_weight > 0.0 else None
    power = np.asarray(info["damper_power"], dtype=float)  # the controlled dampers, car by car
    power = power.reshape(mean_square.shape[0], len(power) // mean_square.shape[0])
    if comfort_scale is not None:
        vertical, lateral = vertical * comfort_scale[:, 0], lateral * comfort_scale[:, 1]
    terms = reward_terms(weights, vertical, lateral, d2, d2_twin, power.sum(axis=1), power.shape[1], termination)
    if "actuator_electric_power" in info:  # issue 29 §2: each car's actuators, as train_reward's term
        actuator = np.asarray(info["actuator_electric_power"], dtype=float).reshape(power.shape)
        terms["reward_energy"] = terms["reward_energy"] - weights.actuator_power_weight * actuator.sum(axis=1) / (
            power.shape[1] * REFERENCE_DAMPER_POWER_W)
    return terms


#: ``RelativeComfort``'s smallest divisor, as a fraction of REFERENCE_WEIGHTED_MEAN_SQUARE: a twin
#: riding at Sperling 0.9 (below any beam the package draws at 20 km/h) still divides by no less.
RELATIVE_COMFORT_FLOOR = 1.0e-3


class RelativeComfort:
    """Each car's comfort term relative to its passive twin's ride over the episode so far.

    The comfort term is a difference of weighted mean squares, and those scale with the ride: at
    20 km/h on a class A beam the twin's are 30-100 times smaller than at 80 km/h on class B, so a
    controller 5 % worse than passive there costs the learner as little as 0.1 % at the design point.
    ``scale`` gives the factor ``REFERENCE_WEIGHTED_MEAN_SQUARE / m`` per car and axis, ``m`` the
    running mean over the episode of the twin's (point-power) mean square (at least
    ``RELATIVE_COMFORT_FLOOR`` of the reference), so that a step's comfort term is the excess over
    passive as a fraction of passive's own level: the per-cent change the floors are judged on.
    Causal (only the steps so far), one per train, reset with its episode."""

    def __init__(self, n_cars: int, point_power: float = 1.0):
        self.point_power = point_power
        self._sum = np.zeros((n_cars, 2))
        self._steps = 0

    def reset(self) -> None:
        self._sum[:] = 0.0
        self._steps = 0

    def scale(self, info: Mapping[str, Any]) -> np.ndarray | None:
        """The (n_cars, 2) factors after this step's ``info``; None on a diverged step or without a twin."""
        twin = info.get("baseline_weighted_acceleration_ms")
        if twin is None or "weighted_acceleration_ms" not in info:
            return None
        self._sum += point_mean(np.asarray(twin), self.point_power)  # (cars, points, axes) -> (cars, axes)
        self._steps += 1
        level = np.maximum(self._sum / self._steps, RELATIVE_COMFORT_FLOOR * REFERENCE_WEIGHTED_MEAN_SQUARE)
        return REFERENCE_WEIGHTED_MEAN_SQUARE / level


__all__ = ["MAX_D2_EXCESS_POWER", "RELATIVE_COMFORT_FLOOR", "REFERENCE_DAMPER_POWER_W", "REFERENCE_SPERLING",
           "REFERENCE_WEIGHTED_MEAN_SQUARE", "REWARD_TERMS", "RelativeComfort", "RewardWeights", "car_reward_terms",
           "d2_cost", "d2_excess", "d2_penalty", "diverged_reward", "point_mean", "reward_terms", "termination_term",
           "train_reward"]
