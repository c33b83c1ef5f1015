"""A Lagrange multiplier on the D2 constraint: the weight of the env's D2-above-passive penalty,
adapted during training instead of fixed by hand.

A fixed penalty weight trades comfort against D2 at one exchange rate; whether the trained policy
then keeps the stabilizing tyres' D2 at passive's is luck (docs/learning.md: weights from 3 to 100
all raised the D2 maximum on some beams). Constrained RL (Altman 1999; Ray, Achiam & Amodei 2019,
"Benchmarking Safe Exploration", PPO-Lagrangian) treats the weight as a multiplier that rises while
the constraint is violated and falls once it holds:

    lambda <- clip(lambda + lr * (g - threshold), 0, max_weight)     after every rollout,

with ``g`` the rollout's relative excess of the D2 p-norm over the passive twin's,
``sum(D2^p) / sum(D2_twin^p) - 1`` over every car and step of the rollout (p the env's
``d2_excess_power``; the twin's D2 is the reference, so ``g`` does not depend on the beams' roughness,
and 0 means "no higher than passive"). The multiplier is the env's ``d2_excess_weight``, set on
every training env; the evaluation env keeps its own (its reward is not used for selection).

Configured in a hyperparameter entry as ``lagrangian: {lr: ..., threshold: 0.0, max_weight: ...}``;
the starting value is the entry's ``env_kwargs.d2_excess_weight``.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from ..config.validation import invalid, number

#: Keys of a ``lagrangian`` hyperparameter entry.
LAGRANGIAN_KEYS = ("lr", "threshold", "max_weight")


def lagrangian_options(spec: Any) -> dict[str, float]:
    """A ``lagrangian`` entry checked: ``lr`` (weight per unit of relative excess, > 0), ``threshold``
    (the allowed relative excess, default 0), ``max_weight`` (the multiplier's cap, > 0)."""
    if not isinstance(spec, dict):
        raise invalid("lagrangian", spec, f"a mapping with keys {list(LAGRANGIAN_KEYS)}")
    unknown = sorted(set(spec) - set(LAGRANGIAN_KEYS))
    if unknown:
        raise invalid(f"lagrangian[{unknown[0]!r}]", spec[unknown[0]], f"one of the keys {list(LAGRANGIAN_KEYS)}")
    if "lr" not in spec or "max_weight" not in spec:
        raise invalid("lagrangian", spec, "both 'lr' and 'max_weight'")
    return {"lr": number("lagrangian.lr", spec["lr"], 0.0, None, lo_open=True),
            "threshold": number("lagrangian.threshold", spec.get("threshold", 0.0), -1.0, None),
            "max_weight": number("lagrangian.max_weight", spec["max_weight"], 0.0, None, lo_open=True)}


def relative_excess(d2: np.ndarray, d2_twin: np.ndarray, power: float) -> float:
    """``sum(d2^p) / sum(d2_twin^p) - 1``: how much larger the p-norm^p of the controlled D2 history
    is than the passive twin's (NaN where the twin's is 0: a smooth beam has nothing to compare)."""
    twin = float(np.sum(np.power(d2_twin, power)))
    return float(np.sum(np.power(d2, power))) / twin - 1.0 if twin > 0.0 else math.nan


class D2Lagrangian(BaseCallback):
    """The multiplier update of the module docstring. ``record`` (a CSV path, rewritten whole after
    every update) keeps its history, timesteps in train steps (``agents_per_step`` car sub-envs per
    train), so a resumed run continues from its last multiplier."""

    def __init__(self, initial_weight: float, lr: float, max_weight: float, threshold: float = 0.0,
                 record: str | os.PathLike[str] | None = None, agents_per_step: int = 1):
        super().__init__(verbose=0)
        self.weight = number("d2_excess_weight", initial_weight, 0.0, None)
        self.lr, self.max_weight, self.threshold = lr, max_weight, threshold
        self.record = Path(record) if record is not None else None
        self.agents_per_step = agents_per_step
        self._rows: list[dict[str, float]] = []
        if self.record is not None and self.record.is_file():  # a resumed run
            import pandas as pd

            old = pd.read_csv(self.record)
            self._rows = old.to_dict("records")
            if self._rows:
                self.weight = float(self._rows[-1]["d2_excess_weight"])
        self._d2: list[float] = []
        self._twin: list[float] = []

    def _on_training_start(self) -> None:
        if self.training_env.get_attr("comfort_baseline")[0] != "passive_twin":
            raise ValueError("lagrangian: needs comfort_baseline='passive_twin' (the twin's D2 is the reference)")
        level = self.training_env.get_attr("info_level")[0]
        if level != "full":
            raise ValueError(f"lagrangian: needs info_level='full' (it reads info['d2'] and info['baseline_d2']), "
                             f"got info_level = {level!r}")
        self.power = float(self.training_env.get_attr("d2_excess_power")[0])
        self.training_env.set_attr("d2_excess_weight", self.weight)

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            if "baseline_d2" in info:
                self._d2.append(np.max(info["d2"]))
                self._twin.append(np.max(info["baseline_d2"]))
        return True

    def _on_rollout_end(self) -> None:
        g = relative_excess(np.asarray(self._d2), np.asarray(self._twin), self.power)
        self._d2, self._twin = [], []
        if not math.isfinite(g):
            return
        self.weight = min(max(self.weight + self.lr * (g - self.threshold), 0.0), self.max_weight)
        self.training_env.set_attr("d2_excess_weight", self.weight)
        self.logger.record("constraint/d2_relative_excess", g)
        self.logger.record("constraint/d2_excess_weight", self.weight)
        self._rows.append({"timesteps": self.num_timesteps // self.agents_per_step, "d2_relative_excess": g,
                           "d2_excess_weight": self.weight})
        if self.record is not None:
            import pandas as pd

            tmp = self.record.with_name(f".{self.record.name}.tmp")
            pd.DataFrame(self._rows).to_csv(tmp, index=False)
            os.replace(tmp, self.record)

    def summary(self) -> dict[str, Any]:
        """The final multiplier and the last rollout's relative excess (for train_info.json)."""
        return {"final_d2_excess_weight": self.weight,
                "last_d2_relative_excess": self._rows[-1]["d2_relative_excess"] if self._rows else None}


__all__ = ["LAGRANGIAN_KEYS", "D2Lagrangian", "lagrangian_options", "relative_excess"]
