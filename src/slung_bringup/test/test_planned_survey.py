"""A planned survey scenario: the plan is stored, its setpoints are expanded where it is loaded.

The facts checked: the scenario files hold no setpoints; one plan gives one schedule, however
often and in whatever process it is expanded; the schedule is the planner's for the section's
fields (an override of a field re-plans); the drone starts where the payload hangs at the
antenna height over the terrain; a section the planner cannot take is refused by name.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from slung_bringup.core.planned_survey import expand_survey
from slung_bringup.core.scenario import (
    ScenarioError,
    find_scenario,
    load_scenario,
    scenario_from_dict,
)
from slung_control.core.survey_plan import SurveySpec, plan_survey
from slung_model.terrain import terrain_from_parameters


@pytest.mark.parametrize("name", ["gpr_survey", "gpr_terrain"])
def test_a_planned_scenario_holds_the_plan_and_no_setpoints(name):
    text = find_scenario(name).read_text()
    assert "survey:" in text and "waypoints" not in text and "survey_lines" not in text
    assert len(text) < 2000  # a page a person reads, not thousands of numbers
    waypoints = load_scenario(name).node_parameters("trajectory")["waypoints"]
    assert len(waypoints) > 4000  # the loaded scenario flies the expanded schedule


def _schedule_in_a_new_process(name: str) -> str:
    code = (
        "from slung_bringup.core.scenario import load_scenario\n"
        f"p = load_scenario({name!r}).node_parameters('trajectory')\n"
        "print(repr((p['waypoints'], p['survey_lines'])))\n"
    )
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    ).stdout


def test_the_same_plan_always_flies_the_same_setpoints():
    here = load_scenario("gpr_terrain").node_parameters("trajectory")
    again = load_scenario("gpr_terrain").node_parameters("trajectory")
    assert (
        here["waypoints"] == again["waypoints"] and here["survey_lines"] == again["survey_lines"]
    )
    assert _schedule_in_a_new_process("gpr_terrain").strip() == repr(
        (here["waypoints"], here["survey_lines"])
    )


def test_the_schedule_is_the_planners_and_an_override_replans():
    scenario = load_scenario("gpr_survey", ["survey.spacing=0.75", "survey.speed=0.8"])
    area = ((0.0, -0.5), (6.0, -0.5), (6.0, 2.5), (0.0, 2.5))  # gpr_survey's
    plan = plan_survey(SurveySpec(area=area, spacing=0.75, speed=0.8, antenna_height=0.5))
    waypoints = np.reshape(scenario.node_parameters("trajectory")["waypoints"], (-1, 4))
    np.testing.assert_allclose(waypoints, plan.waypoints, atol=5e-7)  # rounded to 1e-6
    lines = np.reshape(scenario.node_parameters("trajectory")["survey_lines"], (-1, 7))
    assert len(lines) == 4  # 3 m across at 0.75 m: four lines where 1 m gave three
    assert np.allclose(np.diff(lines[:, 4]), 0.75)  # the lines' y, spacing apart
    assert scenario.duration == pytest.approx(plan.duration + 2.0, abs=1e-3)


def test_the_drone_starts_with_the_payload_hanging_at_the_antenna_height():
    scenario = load_scenario("gpr_terrain")
    plant = scenario.node_parameters("plant")
    x, y, z = plant["initial_drone_position"]
    ground = terrain_from_parameters(plant).height_at(x, y)
    box_height = 0.15  # the default box: 0.2 x 0.2 x 0.15 m, hanging 1 m below its cable
    assert z - 1.0 - box_height / 2 - ground == pytest.approx(0.5, abs=1e-6)
    assert (x, y) == (-1.0, 0.5)  # a lead-in of 1 m before the first line, at y = spacing / 2


@pytest.mark.parametrize(
    "section, message",
    [
        ({"area": [[0, 0], [1, 0], [1, 1]], "spacng": 1.0}, "no field spacng"),
        ({"spacing": 1.0}, "needs an 'area'"),
        ({"area": [[0, 0], [1, 0]]}, "at least 3 vertices"),
        ({"area": [[0, 0], [1, 0], [1, 1]], "speed": -1.0}, "'speed' must be > 0"),
    ],
)
def test_a_section_the_planner_cannot_take_is_refused_by_name(section, message):
    with pytest.raises(ScenarioError, match=message):
        scenario_from_dict({"nodes": {"trajectory": {}}, "survey": section}, [])


def test_a_scenario_without_a_plan_is_left_as_it_is():
    data = {"nodes": {"trajectory": {"waypoints": [0, 0, 0, 1]}}}
    assert expand_survey(data) is data and data["nodes"]["trajectory"] == {
        "waypoints": [0, 0, 0, 1]
    }
