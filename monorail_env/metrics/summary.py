"""One-call summary of a recorded run as a tidy table (one row per car/position/direction/index).

Input: the recorded-run DataFrame of the physics engine (or a user's CSV with the same column
names; unknown columns are ignored):

* ``time_s`` (required, uniform sampling; fs = 1 / median(diff(time_s)));
* floor accelerations ``car{c}_{front|centre|rear}_acc_{vertical|lateral|longitudinal}_mps2``
  (car-body frame, gravity-compensated, m/s²);
* tyre radial forces ``car{c}_{front|rear}_bogie_{running|guide|stabilizing}_{label}_radial_N``.

Rows reported, per car and floor point, for the vertical and lateral directions: ``sperling``
(spectral form, mean over windows), ``sperling_max`` (worst window), ``sperling_filter`` (filter
form, mean over windows), ``iso2631_rms`` (Wk vertical / Wd lateral, m/s²), ``vdv`` (m/s^1.75),
``mtvv`` (m/s²). Per car and floor point with all three directions: ``en12299_nmv`` (simplified
floor method). Per bogie and per car: ``d1_max`` and ``d2_max`` with ``limit_exceeded`` (> 0.8).
Angular accelerations and guide-tyre forces are not summarised.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from monorail_env.metrics._checks import check_positive
from monorail_env.metrics.en12299 import EN12299_BLOCK_S, mean_comfort_nmv
from monorail_env.metrics.iso2631 import (
    ISO2631_WEIGHTING_FOR_DIRECTION,
    MTVV_INTEGRATION_TIME_S,
    iso2631_indices,
)
from monorail_env.metrics.safety import OVERTURNING_LIMIT, overturning_series
from monorail_env.metrics.sperling import (
    SPERLING_F_MAX_DEFAULT_HZ,
    SPERLING_OVERLAP_DEFAULT,
    SPERLING_WINDOW_DEFAULT_S,
    sperling_index,
)
from monorail_env.names import FLOOR_POINTS, parse_floor_acceleration_column, parse_overturning_column

POINT_ORDER = FLOOR_POINTS
SUMMARY_DIRECTIONS = ("vertical", "lateral")
SUMMARY_COLUMNS = ("car", "position", "direction", "index", "value", "grade", "unit", "limit_exceeded")

TIME_UNIFORMITY_TOLERANCE = 0.01
"""Largest allowed relative deviation of a time step from the median step: 1 % (allows the
round-off of time stamps written to CSV with a few decimals, rejects dropped samples)."""


def sample_rate_from_time(time_s: Any) -> float:
    """fs = 1 / median(diff(time_s)) after checking the time base is finite, increasing and uniform."""
    t = np.asarray(time_s, dtype=np.float64)
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"time_s must be a 1-D column with at least 2 samples, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        idx = int(np.flatnonzero(~np.isfinite(t))[0])
        raise ValueError(
            f"time_s contains non-finite data (value {t[idx]!r} at row {idx}); finite times are needed"
        )
    dt = np.diff(t)
    if np.any(dt <= 0.0):
        idx = int(np.flatnonzero(dt <= 0.0)[0])
        raise ValueError(
            f"time_s is not strictly increasing (row {idx + 1}: {t[idx + 1]!r} s after {t[idx]!r} s); "
            "an increasing uniform time base is needed"
        )
    step = float(np.median(dt))
    worst = float(np.max(np.abs(dt - step)) / step)
    if worst > TIME_UNIFORMITY_TOLERANCE:
        idx = int(np.argmax(np.abs(dt - step)))
        raise ValueError(
            f"time_s is not uniformly sampled: step {dt[idx]!r} s at row {idx + 1} deviates "
            f"{100.0 * worst:.3g} % from the median step {step!r} s; uniform sampling within "
            f"{100.0 * TIME_UNIFORMITY_TOLERANCE:g} % is needed"
        )
    return 1.0 / step


def _column(df: pd.DataFrame, name: str) -> np.ndarray:
    values = pd.to_numeric(df[name], errors="coerce").to_numpy(dtype=np.float64)
    bad = ~np.isfinite(values)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"column {name!r} contains NaN or non-numeric data (value {df[name].iloc[row]!r} at row {row}); "
            "complete numeric data is needed"
        )
    return values


def _row(
    car: int,
    position: str,
    direction: str,
    index: str,
    value: float,
    unit: str,
    grade: str = "",
    limit_exceeded: bool | None = None,
) -> dict[str, Any]:
    return {
        "car": car,
        "position": position,
        "direction": direction,
        "index": index,
        "value": float(value),
        "grade": grade,
        "unit": unit,
        "limit_exceeded": limit_exceeded,
    }


def summarize_run(
    df: pd.DataFrame,
    *,
    window_s: float = SPERLING_WINDOW_DEFAULT_S,
    overlap: float = SPERLING_OVERLAP_DEFAULT,
    sperling_f_max_hz: float = SPERLING_F_MAX_DEFAULT_HZ,
    mtvv_tau_s: float = MTVV_INTEGRATION_TIME_S,
    en12299_block_s: float = EN12299_BLOCK_S,
) -> pd.DataFrame:
    """Tidy table of ride-comfort and running-safety indices of a recorded run.

    Columns: car, position (front/centre/rear floor point, front_bogie/rear_bogie, or car),
    direction (vertical/lateral, empty for N_MV and D), index, value, grade (empty where the
    index has no grade), unit, limit_exceeded (D rows only, else None). Settings are stored in
    ``result.attrs``. The ISO 2631-1/EN 12299 weightings need fs >= 200 Hz, the Sperling band
    fs >= 2 · sperling_f_max_hz; a lower rate raises ValueError.
    """
    if not isinstance(df, pd.DataFrame):
        raise ValueError(f"df must be a pandas.DataFrame, got {type(df).__name__}")
    if "time_s" not in df.columns:
        raise ValueError("df has no 'time_s' column; a uniform time base in s is required")
    check_positive(window_s, "window_s", "s")
    fs = sample_rate_from_time(_column(df, "time_s"))

    channels: dict[tuple[int, str], dict[str, str]] = {}
    for col in df.columns:
        ch = parse_floor_acceleration_column(str(col))  # names.floor_acceleration_column
        if ch is not None:
            channels.setdefault((ch.car, ch.point), {})[ch.direction] = str(col)

    rows: list[dict[str, Any]] = []
    for car, point in sorted(channels, key=lambda k: (k[0], POINT_ORDER.index(k[1]))):
        cols = channels[(car, point)]
        data = {d: _column(df, c) for d, c in cols.items()}
        for direction in SUMMARY_DIRECTIONS:
            if direction not in data:
                continue
            a = data[direction]
            spec = sperling_index(
                a,
                fs,
                direction,
                method="spectral",
                window_s=window_s,
                overlap=overlap,
                f_max_hz=sperling_f_max_hz,
            )
            filt = sperling_index(
                a,
                fs,
                direction,
                method="filter",
                window_s=window_s,
                overlap=overlap,
                f_max_hz=sperling_f_max_hz,
            )
            iso = iso2631_indices(a, fs, ISO2631_WEIGHTING_FOR_DIRECTION[direction], tau_s=mtvv_tau_s)
            rows += [
                _row(car, point, direction, "sperling", spec.mean, "-", spec.grade),
                _row(car, point, direction, "sperling_max", spec.max, "-", spec.grade_max),
                _row(car, point, direction, "sperling_filter", filt.mean, "-", filt.grade),
                _row(car, point, direction, "iso2631_rms", iso.rms_mps2, "m/s^2"),
                _row(car, point, direction, "vdv", iso.vdv_mps175, "m/s^1.75"),
                _row(car, point, direction, "mtvv", iso.mtvv_mps2, "m/s^2"),
            ]
        if all(d in data for d in ("longitudinal", "lateral", "vertical")):
            nmv = mean_comfort_nmv(
                data["longitudinal"], data["lateral"], data["vertical"], fs, block_s=en12299_block_s
            )
            rows.append(_row(car, point, "", "en12299_nmv", nmv.n_mv, "-", nmv.grade))

    d_series = overturning_series(df)
    for name in d_series.columns:
        parsed = parse_overturning_column(name)
        if parsed is None:
            continue
        car, bogie, coef = parsed
        peak = float(d_series[name].max())
        exceeded = bool(peak > OVERTURNING_LIMIT)
        grade = f"exceeds {OVERTURNING_LIMIT:g}" if exceeded else "ok"
        position = f"{bogie}_bogie" if bogie else "car"
        rows.append(_row(car, position, "", f"{coef}_max", peak, "-", grade, exceeded))

    result = pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))
    if result.empty:
        names = [str(c) for c in df.columns]
        shown = ", ".join(names[:8]) + (f", ... ({len(names)} columns)" if len(names) > 8 else "")
        raise ValueError(
            "no recognised signal columns: looked for floor accelerations named like "
            "car0_front_acc_vertical_mps2 (car<N>_<front|centre|rear>_acc_<vertical|lateral|longitudinal>_mps2) "
            "and tyre radial forces like car0_front_bogie_running_fl_radial_N or "
            f"car0_front_bogie_stabilizing_l_radial_N (for D1/D2); the run has: {shown}"
        )
        order = {"front": 0, "centre": 1, "rear": 2, "front_bogie": 3, "rear_bogie": 4, "car": 5}
        result = result.sort_values(
            by=["car", "position"], key=lambda s: s.map(order) if s.name == "position" else s, kind="stable"
        ).reset_index(drop=True)
    result["limit_exceeded"] = result["limit_exceeded"].astype("object")
    result.attrs.update(
        {
            "fs_hz": fs,
            "duration_s": len(df) / fs,
            "sperling_window_s": float(window_s),
            "sperling_overlap": float(overlap),
            "sperling_band_hz": (0.5, float(sperling_f_max_hz)),
            "mtvv_tau_s": float(mtvv_tau_s),
            "en12299_block_s": float(en12299_block_s),
            "overturning_limit": OVERTURNING_LIMIT,
        }
    )
    return result


def _format_value(value: Any) -> str:
    if isinstance(value, float):
        if math.isnan(value):
            return ""
        return f"{value:.4g}"
    if value is None:
        return ""
    return str(value)


def summary_to_markdown(summary: pd.DataFrame, title: str = "Run summary") -> str:
    """Render a ``summarize_run`` table as GitHub Markdown, settings first."""
    lines = [f"# {title}", ""]
    attrs = summary.attrs
    if attrs:
        band = attrs.get("sperling_band_hz")
        band_txt = f"{band[0]:g}–{band[1]:g} Hz" if band else "?"
        lines += [
            f"- sample rate: {attrs.get('fs_hz', float('nan')):.6g} Hz, "
            f"duration {attrs.get('duration_s', 0.0):.4g} s",
            f"- Sperling (GB 5599-85): {attrs.get('sperling_window_s', 0.0):g} s windows, "
            f"overlap {100.0 * attrs.get('sperling_overlap', 0.0):g} %, lines {band_txt}; "
            "grades excellent < 2.5 <= good < 2.75 <= acceptable <= 3.0 < fail",
            f"- ISO 2631-1: Wk vertical, Wd lateral, MTVV over {attrs.get('mtvv_tau_s', 1.0):g} s",
            f"- EN 12299 N_MV: simplified floor method, {attrs.get('en12299_block_s', 5.0):g} s blocks, "
            "95th percentile",
            f"- overturning D1/D2: limit {attrs.get('overturning_limit', OVERTURNING_LIMIT):g}",
            "",
        ]
    header = list(summary.columns)
    lines.append("| " + " | ".join(header) + " |")
    lines.append("|" + "|".join("---" for _ in header) + "|")
    for record in summary.itertuples(index=False):
        lines.append("| " + " | ".join(_format_value(v) for v in record) + " |")
    return "\n".join(lines) + "\n"
