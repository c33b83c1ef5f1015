"""Running-safety (overturning) coefficients of a straddle monorail bogie and car.

Definitions (the paper's, as copied into ``monorail_env/reproduction/paper_claims.yaml``; the
sign conventions of docs/parameters.md):

* running-wheel coefficient  D1 = (P2 − P1) / (P2 + P1), P = summed radial (vertical) force of
  the running tyres on one side of a bogie;
* stabilizing-wheel coefficient  D2 = (F2 − F1) / (F2 + F1), F = radial force of the
  stabilizing tyre on one side;

with index 2 the load-increase side, i.e. whichever side is larger at that instant, so
D = |left − right| / (left + right) ∈ [0, 1].

Conventions chosen here (documented because the paper does not give them):

* a tyre cannot pull, so negative forces (tension, numerical noise of a contact model) count as 0;
* if both sides carry no load (sum <= 0) the bogie has left the beam: D = 1.0, never NaN;
* a lifted wheel on one side (F1 = 0, F2 > 0) gives D = 1 by the formula itself;
* the car value at each instant is the larger of its two bogies; the run value is the maximum
  over time; the 0.8 limit (GB 5599-85 D <= 0.8, adopted by the paper for D1 and D2) is exceeded
  when D > 0.8.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from ..names import BOGIES, overturning_column, parse_tyre_force_column

OVERTURNING_LIMIT = 0.8
"""Limit of D1 and D2: 0.8 (GB 5599-85 overturning coefficient; paper stipulates D2 < 0.8)."""

LIFTED_OFF_COEFFICIENT = 1.0
"""D when both sides carry no load: the bogie has left the beam (convention of this module)."""

RUNNING_LEFT_LABELS = ("fl", "rl")  # front-left, rear-left running tyres of a bogie
RUNNING_RIGHT_LABELS = ("fr", "rr")  # front-right, rear-right
STABILIZING_LEFT_LABELS = ("l",)
STABILIZING_RIGHT_LABELS = ("r",)


def _as_force(values: ArrayLike, name: str) -> NDArray[np.float64]:
    arr = np.asarray(values, dtype=np.float64)
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = int(np.flatnonzero(bad.ravel())[0])
        raise ValueError(
            f"{name} contains non-finite data (value {arr.ravel()[idx]!r} at flat index {idx}); "
            "finite forces in N are needed"
        )
    return arr


def overturning_coefficient(force_a: ArrayLike, force_b: ArrayLike) -> NDArray[np.float64]:
    """D = |a − b| / (a + b) of two side forces (N), vectorised; D = 1.0 where a + b <= 0.

    Negative forces are treated as 0 (a tyre cannot carry tension).
    """
    a = _as_force(force_a, "force_a")
    b = _as_force(force_b, "force_b")
    if a.shape != b.shape:
        raise ValueError(
            f"mismatched lengths: force_a has shape {a.shape}, force_b has shape {b.shape}; "
            "equal shapes are needed"
        )
    a = np.clip(a, 0.0, None)
    b = np.clip(b, 0.0, None)
    total = a + b
    safe_total = np.where(total > 0.0, total, 1.0)
    return np.where(total > 0.0, np.abs(a - b) / safe_total, LIFTED_OFF_COEFFICIENT)


def _bogie_columns(df: pd.DataFrame) -> dict[tuple[int, str, str], dict[str, str]]:
    """Map (car, bogie, kind) -> {label: column} for the tyre radial-force columns present
    (``names.tyre_force_column``, e.g. ``car0_front_bogie_running_fl_radial_N``)."""
    found: dict[tuple[int, str, str], dict[str, str]] = {}
    for col in df.columns:
        parsed = parse_tyre_force_column(str(col))
        if parsed is None or parsed.component != "radial":
            continue
        t = parsed.tyre
        found.setdefault((t.car, t.bogie, t.kind), {})[t.label] = str(col)
    return found


def _side_sum(
    df: pd.DataFrame, labels: dict[str, str], side: tuple[str, ...], key: str
) -> NDArray[np.float64]:
    missing = [lab for lab in side if lab not in labels]
    if missing:
        present = sorted(labels)
        raise ValueError(
            f"{key}: tyre-force columns for labels {missing} are missing (present: {present}); "
            f"all of {side} are needed to sum one side"
        )
    total = np.zeros(len(df), dtype=np.float64)
    for lab in side:
        total += np.clip(_as_force(df[labels[lab]].to_numpy(), labels[lab]), 0.0, None)
    return total


def overturning_series(df: pd.DataFrame) -> pd.DataFrame:
    """Time series of D1 and D2 per bogie and per car from a recorded run.

    Columns: ``car{c}_{front|rear}_bogie_d1`` / ``_d2`` and ``car{c}_d1`` / ``car{c}_d2`` (car value =
    larger of its two bogies). Index: ``time_s`` when present. A bogie without running (or
    stabilizing) tyre columns gets no D1 (or D2) column; a partial set raises ValueError.
    """
    groups = _bogie_columns(df)
    out: dict[str, NDArray[np.float64]] = {}
    cars = sorted({car for car, _, _ in groups})
    for car in cars:
        for kind, coef, left, right in (
            ("running", "d1", RUNNING_LEFT_LABELS, RUNNING_RIGHT_LABELS),
            ("stabilizing", "d2", STABILIZING_LEFT_LABELS, STABILIZING_RIGHT_LABELS),
        ):
            per_bogie = []
            for bogie in BOGIES:
                labels = groups.get((car, bogie, kind))
                if labels is None:
                    continue
                key = f"car{car} {bogie} bogie {kind} tyres"
                d = overturning_coefficient(
                    _side_sum(df, labels, left, key), _side_sum(df, labels, right, key)
                )
                out[overturning_column(car, coef, bogie)] = d
                per_bogie.append(d)
            if per_bogie:
                out[overturning_column(car, coef)] = np.maximum.reduce(per_bogie)
    index = pd.Index(df["time_s"].to_numpy(), name="time_s") if "time_s" in df.columns else df.index
    return pd.DataFrame(out, index=index)
