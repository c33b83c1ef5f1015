"""summarize_run on a constructed recording, and the ``monorail metrics`` command."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from monorail_env.metrics import summarize_run
from monorail_env.metrics.cli import main

FS_HZ = 500.0
DURATION_S = 20.0
REQUIRED_COLUMNS = {"car", "position", "direction", "index", "value", "grade", "unit"}


def _run_frame(n_cars: int = 2) -> pd.DataFrame:
    t = np.arange(int(DURATION_S * FS_HZ)) / FS_HZ
    cols: dict[str, np.ndarray] = {"time_s": t}
    for car in range(n_cars):
        points = ("front", "centre", "rear") if car == 0 else ("centre",)
        for point in points:
            cols[f"car{car}_{point}_acc_vertical_mps2"] = 0.10 * np.sin(2 * np.pi * 2.0 * t)  # 10 cm/s², 2 Hz
            cols[f"car{car}_{point}_acc_lateral_mps2"] = 0.05 * np.sin(2 * np.pi * 1.0 * t)
            if car == 0:
                cols[f"car{car}_{point}_acc_longitudinal_mps2"] = 0.02 * np.sin(2 * np.pi * 0.8 * t)
        cols[f"car{car}_angacc_pitch_radps2"] = 0.01 * np.sin(2 * np.pi * 17.0 * t)
        for bogie, swing in (("front", 10e3), ("rear", 5e3)):
            load = swing * np.sin(2 * np.pi * 0.5 * t)
            for label, sign in (("fl", 1), ("rl", 1), ("fr", -1), ("rr", -1)):
                cols[f"car{car}_{bogie}_bogie_running_{label}_radial_N"] = 50e3 + sign * load
                cols[f"car{car}_{bogie}_bogie_guide_{label}_radial_N"] = 8e3 + 0 * t
                cols[f"car{car}_{bogie}_bogie_running_{label}_side_N"] = 0 * t
            stab = 6e3 * np.sin(2 * np.pi * 0.5 * t) if car == 1 else 0.5 * load
            cols[f"car{car}_{bogie}_bogie_stabilizing_l_radial_N"] = 6e3 + stab
            cols[f"car{car}_{bogie}_bogie_stabilizing_r_radial_N"] = 6e3 - stab
    cols["operator_note"] = np.zeros_like(t)  # unknown column, ignored
    return pd.DataFrame(cols)


def _value(table: pd.DataFrame, car: int, position: str, direction: str, index: str) -> pd.Series:
    sel = table[
        (table["car"] == car)
        & (table["position"] == position)
        & (table["direction"] == direction)
        & (table["index"] == index)
    ]
    assert len(sel) == 1, (car, position, direction, index)
    return sel.iloc[0]


def test_summary_table_values() -> None:
    table = summarize_run(_run_frame())
    assert REQUIRED_COLUMNS <= set(table.columns)
    # Sperling of a 10 cm/s² 2 Hz vertical tone: 0.896 · (1000 · 1.3 / 2)^0.1
    w = 0.896 * (1000 * 1.3 / 2) ** 0.1
    row = _value(table, 0, "centre", "vertical", "sperling")
    assert row["value"] == pytest.approx(w, rel=0.01)
    assert row["grade"] == "excellent" and row["unit"] == "-"
    assert _value(table, 1, "centre", "vertical", "sperling_max")["value"] == pytest.approx(w, rel=0.01)
    # lateral 5 cm/s² at 1 Hz: F = 0.8
    w_lat = 0.896 * (125 * 0.8 / 1) ** 0.1
    assert _value(table, 0, "front", "lateral", "sperling")["value"] == pytest.approx(w_lat, rel=0.01)
    assert _value(table, 0, "rear", "vertical", "sperling_filter")["value"] == pytest.approx(w, rel=0.02)
    # ISO 2631-1 Table 3: Wk(2 Hz) = 0.531, Wd(1 Hz) = 1.011
    iso = _value(table, 0, "centre", "vertical", "iso2631_rms")
    assert iso["value"] == pytest.approx(0.10 / math.sqrt(2) * 0.531, rel=0.01)
    assert iso["unit"] == "m/s^2" and iso["grade"] == ""
    assert _value(table, 0, "centre", "lateral", "iso2631_rms")["value"] == pytest.approx(
        0.05 / math.sqrt(2) * 1.011, rel=0.01
    )
    vdv = _value(table, 0, "centre", "vertical", "vdv")
    assert vdv["unit"] == "m/s^1.75"
    assert vdv["value"] == pytest.approx(0.10 * 0.531 * (3 * DURATION_S / 8) ** 0.25, rel=0.02)
    assert _value(table, 0, "centre", "vertical", "mtvv")["value"] >= iso["value"]
    # N_MV only where all three directions are recorded
    assert set(table.loc[table["index"] == "en12299_nmv", "car"]) == {0}
    assert len(table[table["index"] == "en12299_nmv"]) == 3


def test_summary_overturning_rows() -> None:
    table = summarize_run(_run_frame())
    # car0 front running: D1 = |ΔP| / ΣP = 4·10 kN / 200 kN = 0.2 at the load peak; rear 0.1
    d1 = _value(table, 0, "front_bogie", "", "d1_max")
    assert d1["value"] == pytest.approx(0.2, rel=1e-3)
    assert d1["limit_exceeded"] is False and d1["grade"] == "ok"
    assert _value(table, 0, "car", "", "d1_max")["value"] == pytest.approx(0.2, rel=1e-3)
    assert _value(table, 0, "rear_bogie", "", "d1_max")["value"] == pytest.approx(0.1, rel=1e-3)
    # car0 stabilizing: ±5 kN on 6 kN → D2 = 5/6; car1: ±6 kN → a lifted wheel, D2 = 1
    assert _value(table, 0, "front_bogie", "", "d2_max")["value"] == pytest.approx(5 / 6, rel=1e-3)
    d2 = _value(table, 1, "car", "", "d2_max")
    assert d2["value"] == pytest.approx(1.0, abs=1e-9)
    assert d2["limit_exceeded"] is True and d2["grade"] == "exceeds 0.8"


def test_single_car_run() -> None:
    table = summarize_run(_run_frame(n_cars=1))
    assert set(table["car"]) == {0}
    assert table.attrs["fs_hz"] == pytest.approx(FS_HZ)


def test_summary_bad_inputs() -> None:
    df = _run_frame(n_cars=1)
    with pytest.raises(ValueError, match="time_s"):
        summarize_run(df.drop(columns="time_s"))
    broken = df.copy()
    broken.loc[123, "car0_rear_acc_lateral_mps2"] = np.nan
    with pytest.raises(ValueError, match=r"'car0_rear_acc_lateral_mps2' contains NaN.*row 123"):
        summarize_run(broken)
    jittered = df.drop(index=range(500, 510)).reset_index(drop=True)  # 20 ms gap
    with pytest.raises(ValueError, match="not uniformly sampled"):
        summarize_run(jittered)
    slow = df.iloc[::5].reset_index(drop=True)  # 100 Hz < 200 Hz needed by Wk
    with pytest.raises(ValueError, match=r"fs_hz=100 Hz is too low"):
        summarize_run(slow)
    with pytest.raises(ValueError, match=r"record too short for the 30 s Sperling window"):
        summarize_run(df, window_s=30.0)


def test_cli_writes_csv_and_markdown(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    df = _run_frame()
    run_csv = tmp_path / "run.csv"
    df.to_csv(run_csv, index=False)
    out = tmp_path / "out"
    assert main([str(run_csv), "--out", str(out), "--window-s", "5"]) == 0
    printed = capsys.readouterr().out
    assert (out / "summary.md").read_text(encoding="utf-8") == printed
    assert "| car | position | direction | index | value | grade | unit |" in printed
    written = pd.read_csv(out / "summary.csv", keep_default_na=False)
    expected = summarize_run(df)
    assert list(written["index"]) == list(expected["index"])
    assert np.allclose(written["value"].astype(float), expected["value"], rtol=1e-9)
    assert sorted(p.name for p in out.iterdir()) == ["summary.csv", "summary.md"]  # no temp files left


def test_cli_reads_parquet(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("pyarrow")
    run_pq = tmp_path / "run.parquet"
    _run_frame(n_cars=1).to_parquet(run_pq)
    assert main([str(run_pq), "--out", str(tmp_path / "o")]) == 0
    assert "sperling" in capsys.readouterr().out


def test_cli_failure_leaves_previous_summary(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.csv").write_text("old", encoding="utf-8")
    bad = _run_frame(n_cars=1).drop(columns="time_s")
    run_csv = tmp_path / "bad.csv"
    bad.to_csv(run_csv, index=False)
    assert main([str(run_csv), "--out", str(out)]) == 1
    assert "time_s" in capsys.readouterr().err
    assert (out / "summary.csv").read_text(encoding="utf-8") == "old"
    assert not (out / "summary.md").exists()
    assert main([str(tmp_path / "run.txt"), "--out", str(out)]) == 1
    with pytest.raises(SystemExit) as exc:
        main([str(run_csv)])  # --out is required
    assert exc.value.code == 2


def _write_run(path):
    import numpy as np
    import pandas as pd

    t = np.arange(0.0, 12.0, 0.002)
    pd.DataFrame({"time_s": t, "car0_centre_acc_vertical_mps2": 0.1 * np.sin(2 * np.pi * 3.0 * t)}).to_csv(
        path, index=False)


def test_outputs_are_replaced_together_or_not_at_all(tmp_path, capsys):
    from monorail_env.metrics.cli import main

    run = tmp_path / "run.csv"
    _write_run(run)
    out = tmp_path / "o"
    (out / "summary.md").mkdir(parents=True)  # the second output cannot be replaced
    (out / "summary.csv").write_text("OLD\n")
    assert main([str(run), "--out", str(out)]) == 1
    assert (out / "summary.csv").read_text() == "OLD\n"
    assert "summary.md' is a directory; nothing was written" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["summary.csv", "summary.md"]  # no temp files left


def test_outputs_get_the_users_umask(tmp_path):
    import os
    import stat

    from monorail_env.metrics.cli import main

    run = tmp_path / "run.csv"
    _write_run(run)
    old = os.umask(0o027)
    try:
        assert main([str(run), "--out", str(tmp_path / "o")]) == 0
    finally:
        os.umask(old)
    for name in ("summary.csv", "summary.md"):
        assert stat.S_IMODE((tmp_path / "o" / name).stat().st_mode) == 0o640


def test_a_run_without_signal_columns_is_an_error(tmp_path, capsys):
    import pandas as pd

    from monorail_env.metrics.cli import main

    run = tmp_path / "other.csv"
    pd.DataFrame({"time_s": [0.0, 0.002, 0.004], "speed": [1.0, 1.0, 1.0]}).to_csv(run, index=False)
    assert main([str(run), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "no recognised signal columns" in err and "car0_front_acc_vertical_mps2" in err and "speed" in err
    assert not (tmp_path / "o" / "summary.csv").exists()
    folder = tmp_path / "x.csv"
    folder.mkdir()
    assert main([str(folder), "--out", str(tmp_path / "o")]) == 1
    assert "is a directory" in capsys.readouterr().err
