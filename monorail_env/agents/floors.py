"""Issue 27's floor, declared once: when a controller counts as worse than passive in a scenario,
and the per-scenario table of paired changes it is read from (``experiments/operating_range_floors.py``
and ``experiments/robustness.py`` build their tables with it)."""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd

#: A controller is worse than passive where either car-mean Sperling index is more than this above
#: passive's (per cent) ...
MAX_INDEX_RISE_PCT = 0.5
#: ... or where the mean paired change of the episode D2 maximum is above this.
MAX_D2_RISE = 0.01


def paired_change(episodes: pd.DataFrame, keys: Sequence[str], sort: bool = True) -> pd.DataFrame:
    """Per ``keys`` and controller, from one row per episode (columns ``seed``, ``lateral``,
    ``vertical``, ``d2`` and passive's ``lateral_passive``, ``vertical_passive``, ``d2_passive`` on
    the same beam): the seeds' means, the change of the mean indices against passive's (%), the mean
    paired change of the D2 maximum, and the floor's verdict ``worse_than_passive``."""
    out = episodes.assign(d_d2=episodes["d2"] - episodes["d2_passive"]).groupby(
        [*keys, "controller"], sort=sort).agg(
        seeds=("seed", "count"), lateral=("lateral", "mean"), lateral_passive=("lateral_passive", "mean"),
        vertical=("vertical", "mean"), vertical_passive=("vertical_passive", "mean"),
        d2_max=("d2", "mean"), d2_max_passive=("d2_passive", "mean"), d_d2_max=("d_d2", "mean")).reset_index()
    out["d_lateral_pct"] = 100 * (out.lateral / out.lateral_passive - 1)
    out["d_vertical_pct"] = 100 * (out.vertical / out.vertical_passive - 1)
    out["worse_than_passive"] = ((out.d_lateral_pct > MAX_INDEX_RISE_PCT) | (out.d_vertical_pct > MAX_INDEX_RISE_PCT)
                                 | (out.d_d2_max > MAX_D2_RISE))
    return out


#: A ``monorail evaluate`` scenario's columns (a line's ``speed_kmh`` is NaN: its profile sets the speed).
EVALUATION_KEYS = ["grid_env_id", "speed_kmh", "track_class", "load_case"]
#: The ``speed_kmh`` a line's rows are grouped by (NaN as a group key would drop them).
LINE_SPEED_KEY = -1.0


def with_line_speed_key(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with a line's NaN ``speed_kmh`` as LINE_SPEED_KEY, so that grouping and merging keep its rows."""
    return df.assign(speed_kmh=df["speed_kmh"].fillna(LINE_SPEED_KEY))


def evaluation_floors(df: pd.DataFrame) -> pd.DataFrame:
    """``paired_change`` per scenario and controller from ``monorail evaluate``'s rows (one per car
    and episode, passive's among them): each episode's car-mean Sperling indices and its D2 maximum
    over the cars, paired with passive's on the same seed. A line's NaN speed becomes -1, so its
    rows are kept (a group key of NaN would drop them)."""
    df = with_line_speed_key(df)
    keys = EVALUATION_KEYS
    episode = df.groupby([*keys, "controller", "seed"]).agg(
        lateral=("sperling_lateral", "mean"), vertical=("sperling_vertical", "mean"),
        d2=("d2_max", "max")).reset_index()
    return paired_with_passive(episode, keys)


def paired_with_passive(episodes: pd.DataFrame, keys: Sequence[str], sort: bool = True) -> pd.DataFrame:
    """``paired_change`` from one row per episode (columns ``controller``, ``seed``, ``keys``,
    ``lateral``, ``vertical``, ``d2``), passive's episodes among them: every other controller's
    episode joined with passive's on the same scenario and seed."""
    keys = list(keys)
    passive = episodes[episodes.controller == "passive"].drop(columns="controller")[[*keys, "seed", "lateral",
                                                                                      "vertical", "d2"]]
    paired = episodes[episodes.controller != "passive"].merge(passive, on=[*keys, "seed"], suffixes=("", "_passive"))
    return paired_change(paired, keys, sort=sort)


__all__ = ["EVALUATION_KEYS", "MAX_D2_RISE", "MAX_INDEX_RISE_PCT", "evaluation_floors", "paired_change",
           "paired_with_passive"]
