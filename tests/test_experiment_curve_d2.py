"""experiments/curve_d2.py's pairing and report, on a hand-made frame (the episodes are run_episode's)."""

from __future__ import annotations

import pandas as pd
import pytest
from experiment_script import load_script


def _module():
    return load_script("curve_d2")


def _frame(m) -> pd.DataFrame:
    """Two cars per episode; the episode D2 maximum is the larger car's."""
    rows = []
    for load, base in (("AW0", 0.40), ("AW3", 0.70)):
        rows += [dict(load_case=load, beam=m.SMOOTH, controller="passive", seed=1, car=c, d2_max=base - 0.01 * c)
                 for c in range(2)]
        rows += [dict(load_case=load, beam=m.SMOOTH, controller="law", seed=1, car=c, d2_max=base + 0.002 - 0.01 * c)
                 for c in range(2)]
        for seed, extra in ((1, 0.05), (2, 0.07)):
            rows += [dict(load_case=load, beam=m.ROUTE_CLASS, controller="passive", seed=seed, car=c,
                          d2_max=base + extra - 0.02 * c) for c in range(2)]
            rows += [dict(load_case=load, beam=m.ROUTE_CLASS, controller="law", seed=seed, car=c,
                          d2_max=base + extra + (0.004 if seed == 1 else -0.010) - 0.02 * c) for c in range(2)]
    return pd.DataFrame(rows)


def test_summarise_pairs_each_seed_with_passive_and_takes_the_car_maximum():
    m = _module()
    table = m.summarise(_frame(m)).set_index(["load_case", "beam", "controller"])
    assert table.loc[("AW0", m.SMOOTH, "passive"), "d2_max"] == pytest.approx(0.40)
    assert table.loc[("AW0", m.SMOOTH, "law"), "d2_change"] == pytest.approx(0.002)
    # class A: the mean of the two seeds' paired changes (+0.004, -0.010), and of their maxima
    assert table.loc[("AW3", m.ROUTE_CLASS, "law"), "d2_change"] == pytest.approx(-0.003)
    assert table.loc[("AW3", m.ROUTE_CLASS, "passive"), "d2_max"] == pytest.approx(0.76)
    assert table.loc[("AW3", m.ROUTE_CLASS, "passive"), "d2_change"] == pytest.approx(0.0)


def test_report_says_what_the_beam_adds():
    m = _module()
    text = m.report(m.summarise(_frame(m)), "python experiments/curve_d2.py --seeds 2")
    assert "| AW0 | law | 0.402 | +0.0020 | 0.457 | -0.0030 |" in text
    assert "AW3: passive's D2 maximum is 0.700 on the smooth beam and 0.760 on class A: the beam adds +0.060" in text


def test_refuses_no_seeds():
    with pytest.raises(SystemExit):
        _module().main(["--seeds", "0", "--out", "unused"])


def test_refuses_an_unknown_controller_before_any_episode():
    with pytest.raises(SystemExit):
        _module().main(["--controllers", "passive,no_such_law", "--out", "unused"])
