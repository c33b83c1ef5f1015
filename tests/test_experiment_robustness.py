"""experiments/robustness.py on a tiny setting: the pairing, the drawn vehicles, the noise, the outputs."""

from __future__ import annotations

import dataclasses
import json
from typing import Any

import numpy as np
import pandas as pd
import pytest
from experiment_script import load_script

from monorail_env.agents.evaluate import Scenario
from monorail_env.analysis.sensitivity_ranges import PARAMETERS
from monorail_env.config import load_vehicle


def _module():
    return load_script("robustness")


def _leaves(obj: Any, prefix: str = "") -> dict[str, Any]:
    """Every scalar of a nested config as "a.b.c" (list entries "a.b[i]")."""
    if dataclasses.is_dataclass(obj):
        obj = dataclasses.asdict(obj)
    if isinstance(obj, dict):
        return {k: v for key, val in obj.items() for k, v in _leaves(val, f"{prefix}{key}.").items()}
    if isinstance(obj, list | tuple):
        return {k: v for i, val in enumerate(obj) for k, v in _leaves(val, f"{prefix[:-1]}[{i}].").items()}
    return {prefix[:-1]: obj}


@pytest.fixture(scope="module")
def m():
    return _module()


def test_drawn_vehicles_differ_from_the_default_in_exactly_the_chosen_parameters_within_their_ranges(m):
    default = _leaves(load_vehicle())
    ranges = {p.path: p for p in PARAMETERS}
    conds = [c for c in m.conditions(draws=3, draw_seed=5, calibrated=(), noise={}) if c.kind == "draw"]
    assert len(conds) == 3
    seen = []
    for cond in conds:
        drawn = _leaves(load_vehicle(overrides=cond.env_kwargs["vehicle_overrides"]))
        changed = {k for k in default if drawn[k] != default[k]}
        assert changed == set(m.INFLUENTIAL)
        for path in m.INFLUENTIAL:
            p = ranges[path]
            assert not p.factor and p.low <= drawn[path] <= p.high, (path, drawn[path])
        seen.append(tuple(drawn[p] for p in m.INFLUENTIAL))
    assert len(set(seen)) == 3  # three different vehicles
    # the same seed draws the same vehicles; another seed others
    again = [c.kwargs_json for c in m.conditions(draws=3, draw_seed=5, calibrated=(), noise={}) if c.kind == "draw"]
    other = [c.kwargs_json for c in m.conditions(draws=3, draw_seed=6, calibrated=(), noise={}) if c.kind == "draw"]
    assert again == [c.kwargs_json for c in conds] and other != again


def test_a_log_sampled_range_spreads_its_draws_over_its_decades(m):
    """The joints' 1e3-1e6 N m/rad are drawn log-uniformly as the study samples them: about half the
    draws fall below the geometric mean 3.2e4 (a linear draw would put 3 % there)."""
    values = m.draw_values(400, 1, ("coupler.joint_rotational_stiffness_Nmprad",))[:, 0]
    assert values.min() >= 1e3 and values.max() <= 1e6
    assert 0.4 < np.mean(values < np.sqrt(1e3 * 1e6)) < 0.6


def test_an_unknown_parameter_is_refused_with_its_name(m):
    with pytest.raises(ValueError, match="'tyres.running.nonsense'"):
        m.draw_values(1, 0, ("tyres.running.nonsense",))


@pytest.fixture(scope="module")
def tiny(m, tmp_path_factory):
    """Passive and the law, one 0.5 s episode each on the default vehicle, one drawn vehicle and one
    noise level, written out."""
    conds = m.conditions(draws=1, draw_seed=0, calibrated=(), noise={"noise high": (0.1, 0.05)})
    scenarios = [Scenario("MonorailTrain-v1", 80.0, "B", "AW0")]
    job_list = m.jobs(["passive", "modal_skyhook"], scenarios, [m.SEED_BASE], conds, duration_s=0.5)
    df = m.run_study(job_list, workers=1, progress=False)
    out = tmp_path_factory.mktemp("robustness") / "out"
    table = m.write_outputs(df, conds, out, "test", 1.0, [m.SEED_BASE])
    return conds, job_list, df, table, out


def test_passive_is_paired_with_itself_to_exactly_zero_and_every_controller_rides_the_same_id(m, tiny):
    _, _, df, table, _ = tiny
    pairs = m.paired(df)
    p = pairs[pairs.controller == "passive"]
    assert len(p) == 3 and (p[["d_lateral_pct", "d_vertical_pct", "d_d2_max"]] == 0.0).all().all()
    assert set(df.env_id) == {"MonorailTrain-v1"}
    law = table[table.controller == "modal_skyhook"].set_index("condition")
    assert law.loc["default", "shift_lateral_pts"] == 0.0
    # the verdict is issue 27's rule on the columns beside it
    rule = (law.d_lateral_pct > 0.5) | (law.d_vertical_pct > 0.5) | (law.d_d2_max > 0.01)
    assert (law.worse_than_passive == rule).all()


def test_the_drawn_vehicle_reaches_the_simulator_and_noise_reaches_the_law_only(m, tiny):
    _, _, df, _, _ = tiny
    ep = df.groupby(["condition", "controller"]).sperling_lateral.mean()
    assert ep["draw 1", "passive"] != ep["default", "passive"]  # another vehicle, another ride
    assert ep["noise high", "passive"] == ep["default", "passive"]  # passive reads no sensor
    assert m.passive_noise_check(df) is True
    assert ep["noise high", "modal_skyhook"] != ep["default", "modal_skyhook"]  # the law reads the noisy gyro path


def test_the_outputs_are_written_whole(m, tiny):
    conds, job_list, df, _, out = tiny
    assert sorted(p.name for p in out.iterdir()) == ["paired.csv", "robustness.csv", "robustness.md",
                                                     "robustness.png"]
    back = pd.read_csv(out / "robustness.csv")
    assert len(back) == len(job_list) * 4 == len(df)  # every car of every episode
    assert set(back.condition) == {c.name for c in conds}
    assert back.groupby("condition").condition_kwargs.first()["noise high"] == json.dumps(
        {"sensor_noise_std": [0.1, 0.05]})
    assert len(pd.read_csv(out / "paired.csv")) == len(job_list)
    md = (out / "robustness.md").read_text()
    assert "| noise high | straight 80 km/h B AW0 | modal_skyhook |" in md and "**yes**." in md


def test_a_failing_write_leaves_nothing(m, tiny, tmp_path, monkeypatch):
    conds, _, df, _, _ = tiny

    def broken(*args, **kwargs):
        raise RuntimeError("figure failed")

    monkeypatch.setattr(m, "figure", broken)
    out = tmp_path / "out"
    with pytest.raises(RuntimeError, match="figure failed"):
        m.write_outputs(df, conds, out, "test", 1.0, [m.SEED_BASE])
    assert not out.exists() or not any(out.iterdir())
    assert not list(tmp_path.glob(".out.*"))  # no staging folder left behind


def test_load_sets_every_scenarios_load_case_and_a_bad_one_is_refused(m, monkeypatch, tmp_path):
    """``--load AW3``: the chosen scenarios go to the study at crush load, all else theirs; an unknown
    load case stops with the parser's error."""
    seen = {}

    class Stop(Exception):
        pass

    def fake_jobs(controllers, scenarios, *args, **kwargs):
        seen["scenarios"] = scenarios
        raise Stop

    monkeypatch.setattr(m, "jobs", fake_jobs)
    with pytest.raises(Stop):
        m.main(["--controllers", "passive", "--scenarios", "0,2", "--load", "AW3", "--out", str(tmp_path / "o")])
    assert seen["scenarios"] == [Scenario("MonorailTrain-v1", 80.0, "B", "AW3"),
                                 Scenario("MonorailCurve-v1", 36.0, "A", "AW3")]
    with pytest.raises(SystemExit):
        m.main(["--controllers", "passive", "--load", "AW9", "--out", str(tmp_path / "o")])


def test_the_graded_line_runs_on_the_line_alone_and_its_rows_are_kept(m, tmp_path):
    """``--gradients`` adds the graded reference line: it rides line scenarios only (a straight one
    gets none of its episodes), a study with no line scenario is refused, the line's NaN speed keeps
    its rows through the pairing, and the grades change passive's ride on the same window."""
    conds = m.conditions(draws=0, calibrated=(), noise={}, gradients=True)
    assert [c.name for c in conds] == ["default", "graded line"]
    line, straight = m.SCENARIOS[3], m.SCENARIOS[0]
    job_list = m.jobs(["passive", "modal_skyhook"], [straight, line], [m.SEED_BASE], conds, duration_s=1.0)
    assert sorted((j[4].name, j[1].env_id) for j in job_list) == sorted(
        [("default", "MonorailTrain-v1")] * 2 + [("default", "MonorailLine-v1")] * 2
        + [("graded line", "MonorailLine-v1")] * 2)
    with pytest.raises(ValueError, match="needs a line scenario"):
        m.jobs(["passive"], [straight], [m.SEED_BASE], conds)
    line_jobs = [j for j in job_list if j[1] == line]
    df = m.run_study(line_jobs, workers=1, progress=False)
    table = m.write_outputs(df, conds, tmp_path / "out", "test", 1.0, [m.SEED_BASE])
    assert len(m.paired(df)) == 4
    assert set(table.condition) == {"default", "graded line"} and (table.speed_kmh == -1.0).all()
    p = df[df.controller == "passive"].groupby("condition").sperling_vertical.mean()
    assert p["graded line"] != p["default"]
    law = table[(table.controller == "modal_skyhook")].set_index("condition")
    assert law.loc["graded line", "shift_vertical_pts"] == pytest.approx(
        law.loc["graded line", "d_vertical_pct"] - law.loc["default", "d_vertical_pct"])
    assert "| graded line | reference line B AW0 | modal_skyhook |" in (tmp_path / "out" / "robustness.md").read_text()


def test_the_graded_line_warns_a_level_trained_policy_and_needs_a_line_scenario(m, tmp_path, monkeypatch):
    """The study's one warning per policy names the graded track (the condition's kwargs are in it);
    ``--gradients`` without a line scenario stops with its own error."""
    seen = []

    def fake_warn(ctrl, runs):
        seen.extend(kwargs.get("gradients") for _, kwargs in runs)

    class Stop(Exception):
        pass

    def fake_study(*args, **kwargs):
        raise Stop

    monkeypatch.setattr(m.ev, "_warn_outside_training", fake_warn)
    monkeypatch.setattr(m, "run_study", fake_study)
    with pytest.raises(Stop):
        m.main(["--controllers", "passive,ppo:default", "--scenarios", "3", "--gradients", "--draws", "0",
                "--no-calibrated", "--no-noise", "--seeds", "1", "--out", str(tmp_path / "o")])
    assert True in seen and False in seen
    with pytest.raises(SystemExit):
        m.main(["--controllers", "passive", "--scenarios", "0", "--gradients", "--out", str(tmp_path / "o")])
