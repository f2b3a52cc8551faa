"""A scenario's ``survey:`` section expanded into what its nodes fly, ROS-free.

A planned survey scenario holds the plan a person reads (``slung_control.core.survey_plan
.SurveySpec``'s fields: ``area`` as a list of ``[x, y]`` in map, ``spacing``, ``speed``,
``antenna_height``, ``heading``, ``lead_in``, ``turn_radius``, ``max_acceleration``, ``rate``,
``settle``); loading the scenario expands it, the same plan always into the same schedule:

- ``trajectory.waypoints`` and ``trajectory.survey_lines``: the planned setpoints and lines;
- the controller holds the antenna's height above the ground (``height_reference: ground``) with
  the D term on the error (it feeds the ramps' velocity forward), unless the scenario says else;
- where the scenario does not set them: the drone starts above the first lead-in with the
  payload hanging at the antenna height over the terrain, the run lasts the plan and 2 s more,
  and ``step_time`` is the plan's settling time.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from slung_control.core.survey_plan import SurveyPlan, SurveySpec, plan_survey
from slung_control.core.terrain import hanging_drop
from slung_model.parameters import default
from slung_model.terrain import terrain_from_parameters

SECTION = "survey"
#: What a ``survey:`` section may set: the planner's fields.
FIELDS = tuple(f.name for f in dataclasses.fields(SurveySpec))
#: Decimals of the expanded numbers (0.1 µm, 1 µs): a plan reads back as it was written.
DECIMALS = 6


class SurveySectionError(ValueError):
    """A ``survey:`` section the planner cannot expand; the message says why."""


def survey_spec(section: dict[str, Any]) -> SurveySpec:
    """Return the plan of a ``survey:`` section; ``SurveySectionError`` names what is wrong."""
    if not isinstance(section, dict):
        raise SurveySectionError(f"'{SECTION}' must map {', '.join(FIELDS)} to values")
    unknown = sorted(set(section) - set(FIELDS))
    if unknown:
        raise SurveySectionError(
            f"'{SECTION}' has no field {', '.join(unknown)} (fields: {', '.join(FIELDS)})"
        )
    if "area" not in section:
        raise SurveySectionError(f"'{SECTION}' needs an 'area': a list of [x, y] vertices in map")
    try:
        area = tuple((float(x), float(y)) for x, y in section["area"])
        numbers = {k: (None if v is None else float(v)) for k, v in section.items() if k != "area"}
        spec = SurveySpec(area=area, **numbers)
        spec.validate()
    except (TypeError, ValueError) as exc:
        raise SurveySectionError(f"'{SECTION}': {exc}") from exc
    return spec


def expand_survey(data: dict[str, Any]) -> dict[str, Any]:
    """Return scenario mapping ``data`` with its ``survey:`` section expanded (module docstring).

    A mapping without the section is returned as it is.
    """
    if SECTION not in data:
        return data
    spec = survey_spec(data[SECTION])
    plan = plan_survey(spec)
    nodes = data["nodes"]
    trajectory = nodes.setdefault("trajectory", {})
    trajectory["waypoints"] = [round(v, DECIMALS) for v in plan.waypoints.ravel().tolist()]
    trajectory["survey_lines"] = survey_lines(plan)
    controller = nodes.setdefault("controller", {})
    controller.setdefault("height_reference", "ground")
    controller.setdefault("derivative_on", "error")
    plant = nodes.setdefault("plant", {})
    plant.setdefault("initial_drone_position", start_position(plan, spec, plant))
    data.setdefault("duration", round(plan.duration + 2.0, 3))
    data.setdefault("step_time", spec.settle)
    return data


def survey_lines(plan: SurveyPlan) -> list[float]:
    """Return ``trajectory.survey_lines``: t_on t_off number x0 y0 x1 y1 for each line."""
    flat: list[float] = []
    for (t_on, t_off, number), (start, end) in zip(plan.lines.tolist(), plan.segments):
        flat += [round(t_on, DECIMALS), round(t_off, DECIMALS), number, *start, *end]
    return flat


def start_position(plan: SurveyPlan, spec: SurveySpec, plant: dict[str, Any]) -> list[float]:
    """Return the drone's start: above the plan's start, the payload hanging at the antenna height.

    ``plant`` is the scenario's plant section: its cable, box and terrain, else the defaults.
    """
    x, y = plan.start
    ground = float(terrain_from_parameters(plant).height_at(x, y))
    hang = hanging_drop(
        float(plant.get("cable_length", default("cable_length"))),
        plant.get("box_size", default("box_size")),
    )
    return [
        round(x, DECIMALS),
        round(y, DECIMALS),
        round(ground + spec.antenna_height + hang, DECIMALS),
    ]
