"""experiments/line_d2_sources.py: the route element and speed phase it places a maximum on, and its
tables, against hand computations."""

from __future__ import annotations

import pandas as pd
import pytest
from experiment_script import load_script

from monorail_env.track.route import load_line


def test_a_position_is_placed_on_its_curve_part_or_the_straight():
    m = load_script("line_d2_sources")
    route = load_line().reference
    c = route.curves[0]
    assert m.element_at(route, c.start_m - 1.0) == "straight"
    assert m.element_at(route, c.start_m + 0.5 * c.transition_m) == f"R{c.radius_m:g} entry"
    assert m.element_at(route, c.start_m + c.transition_m + 0.5 * c.arc_m) == f"R{c.radius_m:g} arc"
    assert m.element_at(route, c.end_m - 0.5 * c.transition_m) == f"R{c.radius_m:g} exit"
    assert m.element_at(route, c.end_m + 1.0) == "straight"


@pytest.mark.parametrize(("a", "phase"), [(0.3, "traction"), (0.0, "cruise"), (0.04, "cruise"), (-0.9, "braking")])
def test_the_speed_phase_follows_the_planned_acceleration(a, phase):
    assert load_script("line_d2_sources").phase_at(a) == phase


def test_the_tables_pair_each_car_and_group_the_law_by_element():
    m = load_script("line_d2_sources")
    rows = []
    for setting, bump in (("law", 0.02), ("law_lateral", -0.01)):
        for car, element in enumerate(("R300 arc", "R300 arc", "straight", "straight")):
            rows.append({"setting": setting, "load_case": "AW0", "car": car, "element": element, "phase": "cruise",
                         "d2_max": 0.5 + bump * (car < 2), "passive_d2_max": 0.5, "terminated": False,
                         "d_d2_max": bump * (car < 2)})
    per_setting, per_element = m.tables(pd.DataFrame(rows))
    law = per_setting.set_index("setting").loc["law"]
    assert law["d_d2_max"] == pytest.approx(0.01) and law["raised_by_0.01"] == 2 and law["cars_of_ended_episodes"] == 0
    arc = per_element.set_index("element").loc["R300 arc"]
    assert arc["cars"] == 2 and arc["d_d2_max"] == pytest.approx(0.02)
