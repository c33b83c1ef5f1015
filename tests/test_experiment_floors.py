"""experiments/operating_range_floors.py: issue 27's "worse than passive" rule on a hand-made table."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
from experiment_script import load_script


def _module():
    return load_script("operating_range_floors")


def _rows(controller: str, lateral: float, vertical: float, d2: list[float], speed: float = 80.0) -> list[dict]:
    """Two seeds x two cars; car 1 carries the episode's D2 maximum (car 0 stays at 0.1)."""
    return [{"controller": controller, "grid_env_id": "MonorailTrain-v0", "speed_kmh": speed, "track_class": "B",
             "load_case": "AW0", "seed": seed, "car": car, "sperling_lateral": lateral, "sperling_vertical": vertical,
             "d2_max": d2[seed] if car == 1 else 0.1} for seed in (0, 1) for car in (0, 1)]


def test_the_floor_counts_an_index_above_half_a_percent_or_a_d2_rise_above_a_hundredth(tmp_path):
    m = _module()
    rows = (_rows("passive", 2.0, 3.0, [0.40, 0.50]) + _rows("better", 1.9, 2.9, [0.40, 0.51])
            + _rows("lateral_up", 2.02, 2.9, [0.40, 0.50]) + _rows("d2_up", 1.9, 2.9, [0.42, 0.51])
            + _rows("line_better", 1.9, 2.9, [0.3, 0.3], speed=float("nan")) + _rows("passive", 2.0, 3.0, [0.3, 0.3],
                                                                                    speed=float("nan")))
    path = tmp_path / "evaluation.csv"
    pd.DataFrame(rows).to_csv(path, index=False)
    out = m.floors(m.load([path])).set_index("controller")
    assert out.loc["better", "d_lateral_pct"] == pytest.approx(-5.0)
    assert out.loc["better", "d_d2_max"] == pytest.approx(0.005)  # (0 + 0.01) / 2: not above 0.01
    assert not out.loc["better", "worse_than_passive"]
    assert out.loc["lateral_up", "d_lateral_pct"] == pytest.approx(1.0) and out.loc["lateral_up", "worse_than_passive"]
    assert out.loc["d2_up", "d_d2_max"] == pytest.approx(0.015) and out.loc["d2_up", "worse_than_passive"]
    assert out.loc["line_better", "speed_kmh"] == -1.0 and not out.loc["line_better", "worse_than_passive"]
    md = m.markdown(out.reset_index(), "cmd")
    assert "| lateral_up " in md and "profile" in md


def test_csvs_whose_passive_rows_differ_are_refused(tmp_path):
    m = _module()
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    pd.DataFrame(_rows("passive", 2.0, 3.0, [0.4, 0.5]) + _rows("x", 1.9, 2.9, [0.4, 0.5])).to_csv(a, index=False)
    pd.DataFrame(_rows("passive", 2.1, 3.0, [0.4, 0.5]) + _rows("y", 1.9, 2.9, [0.4, 0.5])).to_csv(b, index=False)
    with pytest.raises(ValueError, match="passive rows differ"):
        m.load([a, b])


def test_two_held_out_sets_pool_over_the_controllers_they_share(tmp_path):
    """Set 1 (seeds 0, 1) and set 2 (seeds 10, 11) both ran "x"; only set 2 ran "y". Pooled over "x",
    the change is the mean over all four seeds of x against the mean of passive's, not the mean of the
    two sets' changes."""
    m = _module()

    def shifted(rows: list[dict], by: int) -> list[dict]:
        return [r | {"seed": r["seed"] + by} for r in rows]

    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    pd.DataFrame(_rows("passive", 2.0, 3.0, [0.4, 0.5]) + _rows("x", 1.8, 3.0, [0.4, 0.5])).to_csv(a, index=False)
    pd.DataFrame(shifted(_rows("passive", 3.0, 3.0, [0.4, 0.5]) + _rows("x", 2.94, 3.0, [0.4, 0.5])
                         + _rows("y", 1.0, 1.0, [0.4, 0.5]), 10)).to_csv(b, index=False)
    out = m.floors(m.load([a, b], ["x"])).set_index("controller")
    assert list(out.index) == ["x"]
    assert out.loc["x", "seeds"] == 4
    assert out.loc["x", "d_lateral_pct"] == pytest.approx(100 * ((1.8 + 2.94) / 2 / 2.5 - 1))  # -5.2, not (-10 - 2) / 2
    with pytest.raises(ValueError, match="not in"):
        m.load([a, b], ["y"])  # only set 2 ran it: pooling it would mix three seeds' sets with six


def test_one_name_for_two_policies_is_refused(tmp_path):
    """Two CSVs of the same seeds whose "x" rides differently (e.g. a default that changed between
    them) are not pooled silently; the same "x" in both is counted once."""
    m = _module()
    a, b, c = tmp_path / "a.csv", tmp_path / "b.csv", tmp_path / "c.csv"
    pd.DataFrame(_rows("passive", 2.0, 3.0, [0.4, 0.5]) + _rows("x", 1.9, 2.9, [0.4, 0.5])).to_csv(a, index=False)
    pd.DataFrame(_rows("passive", 2.0, 3.0, [0.4, 0.5]) + _rows("x", 1.7, 2.9, [0.4, 0.5])).to_csv(b, index=False)
    pd.DataFrame(_rows("passive", 2.0, 3.0, [0.4, 0.5]) + _rows("x", 1.9, 2.9, [0.4, 0.5])).to_csv(c, index=False)
    with pytest.raises(ValueError, match=r"\['x'\] ride differently"):
        m.load([a, b])
    out = m.floors(m.load([a, c])).set_index("controller")
    assert out.loc["x", "seeds"] == 2 and out.loc["x", "d_lateral_pct"] == pytest.approx(-5.0)


def test_a_rename_pools_one_controller_under_two_names(tmp_path, capsys):
    m = _module()
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    rows_a = _rows("passive", 2.0, 3.0, [0.4, 0.5]) + _rows("ppo:folder", 1.9, 2.9, [0.4, 0.5])
    pd.DataFrame(rows_a).to_csv(a, index=False)
    rows_b = [{**r, "seed": r["seed"] + 10} for r in _rows("passive", 2.0, 3.0, [0.4, 0.5])
              + _rows("ppo:default", 1.8, 2.9, [0.4, 0.5])]
    pd.DataFrame(rows_b).to_csv(b, index=False)
    out = m.floors(m.load([a, b], ["ppo:default"], {"ppo:folder": "ppo:default"})).set_index("controller")
    assert out.loc["ppo:default", "seeds"] == 4
    assert out.loc["ppo:default", "d_lateral_pct"] == pytest.approx(-7.5)  # (1.85 - 2.0) / 2.0
    both = tmp_path / "both.csv"
    pd.DataFrame(_rows("passive", 2.0, 3.0, [0.4, 0.5]) + _rows("ppo:folder", 1.9, 2.9, [0.4, 0.5])
                 + _rows("ppo:default", 1.8, 2.9, [0.4, 0.5])).to_csv(both, index=False)
    with pytest.raises(SystemExit):
        m.main([str(both), "--rename", "ppo:folder=ppo:default", "--out", str(tmp_path / "out")])
    assert "would name ['ppo:default', 'ppo:folder'] alike" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        m.main([str(a), "--rename", "ppo:folder", "--out", str(tmp_path / "out")])
    assert "expected OLD=NEW" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        m.main([str(a), "--rename", "ppo:typo=ppo:default", "--out", str(tmp_path / "out")])
    assert "no CSV has a controller 'ppo:typo'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        m.main([str(a), "--rename", "ppo:folder=x", "--rename", "ppo:folder=y", "--out", str(tmp_path / "out")])
    assert "renamed twice" in capsys.readouterr().err
    c = tmp_path / "c.csv"
    pd.DataFrame(_rows("passive", 2.0, 3.0, [0.4, 0.5]) + _rows("p", 1.9, 2.9, [0.4, 0.5])
                 + _rows("q", 1.8, 2.9, [0.4, 0.5])).to_csv(c, index=False)
    swapped = m.load([c], None, {"p": "q", "q": "p"}).groupby("controller").sperling_lateral.mean()
    assert swapped["p"] == pytest.approx(1.8) and swapped["q"] == pytest.approx(1.9)  # at once, not chained


def test_a_rename_in_one_csv_leaves_the_others(tmp_path, capsys):
    """``--rename-in CSV OLD=NEW``: ``ppo:default`` is one folder in one run and another in the next;
    only that CSV's rows are read under the new name, and a name that CSV lacks is refused."""
    m = _module()
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    pd.DataFrame(_rows("passive", 2.0, 3.0, [0.4, 0.5]) + _rows("ppo:default", 1.9, 2.9, [0.4, 0.5])
                 + _rows("ppo:new", 1.7, 2.9, [0.4, 0.5])).to_csv(a, index=False)  # ppo:default was the old one
    pd.DataFrame([{**r, "seed": r["seed"] + 10} for r in _rows("passive", 2.0, 3.0, [0.4, 0.5])
                  + _rows("ppo:default", 1.8, 2.9, [0.4, 0.5])]).to_csv(b, index=False)  # here the new one
    out = m.floors(m.load([a, b], ["ppo:new"], None, {b: {"ppo:default": "ppo:new"}})).set_index("controller")
    assert out.loc["ppo:new", "seeds"] == 4
    assert out.loc["ppo:new", "d_lateral_pct"] == pytest.approx(-12.5)  # (1.75 - 2.0) / 2.0
    assert m.main([str(a), str(b), "--rename-in", str(b), "ppo:default=ppo:new", "--controllers", "ppo:new",
                   "--out", str(tmp_path / "out")]) == 0
    relative = b.relative_to(Path.cwd()) if b.is_relative_to(Path.cwd()) else b
    assert m.main([str(a), str(b.resolve()), "--rename-in", str(relative), "ppo:default=ppo:new", "--controllers",
                   "ppo:new", "--out", str(tmp_path / "out2")]) == 0  # one file, however its path is written
    with pytest.raises(SystemExit):
        m.main([str(a), str(b), "--rename-in", str(b), "ppo:new=x", "--out", str(tmp_path / "out")])
    assert "that CSV has no controller 'ppo:new'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        m.main([str(a), "--rename-in", str(b), "ppo:default=x", "--out", str(tmp_path / "out")])
    assert "not one of the CSVs given" in capsys.readouterr().err
