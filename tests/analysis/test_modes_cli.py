"""``monorail modes``: its files, and bad input named."""

from __future__ import annotations

import pandas as pd
import pytest

from monorail_env.analysis.modes_cli import main


def test_modes_writes_the_table_markdown_and_figure(tmp_path, capsys):
    out = tmp_path / "modes"
    assert main(["--n-cars", "1", "--speed-kmh", "40", "--fmax-hz", "10", "--out", str(out)]) == 0
    df = pd.read_csv(out / "modes.csv")
    assert {"frequency_hz", "damping_ratio", "kind", "name", "dominant"} <= set(df.columns)
    assert df.frequency_hz.between(0.1, 10.0).all() and df.frequency_hz.is_monotonic_increasing
    # the five car-body modes of a single car, each once
    expected = sorted(f"car0 {m}" for m in ("sway", "yaw", "bounce", "pitch", "roll"))
    assert sorted(df[df.kind == "car body"].name) == expected
    assert (out / "modes.png").stat().st_size > 1000
    assert "car0 bounce" in (out / "modes.md").read_text()


def test_modes_refuses_bad_input(tmp_path):
    with pytest.raises(SystemExit):
        main(["--fmax-hz", "0", "--out", str(tmp_path)])
    with pytest.raises(SystemExit):
        main(["--n-cars", "9", "--out", str(tmp_path)])
