"""``slung survey plan`` and ``slung survey export``: a GPR survey from the area to the traces.

``plan`` turns an area (a rectangle or polygon in map, or in WGS-84 with a datum) into a
scenario YAML that ``slung run`` flies as it is: the base scenario's nodes (by default
``gpr_terrain``: its terrain, the outdoor EKF, terrain following), the planned lawnmower
(``core.survey_plan``) as the trajectory, its lines in ``trajectory.survey_lines``, the drone
starting above the first lead-in with the payload hanging at the antenna height.

``export`` writes a survey bag's trace table (``core.traces``) in the formats GPR software reads
(``core.trace_formats``).
"""

from __future__ import annotations

import json
import pathlib
import sys

import yaml

from slung_analysis.core.series import load_series
from slung_bringup.core.planned_survey import SECTION
from slung_bringup.core.scenario import (
    SHARED_QUANTITIES,
    ScenarioError,
    find_scenario,
    scenario_from_dict,
    with_overrides,
)
from slung_control.core.survey_plan import SurveySpec, plan_survey, survey_lines
from slung_model.geodesy import Datum
from slung_survey.core.formats import FORMATS, georeference, write_traces
from slung_survey.core.traces import trace_accuracy, trace_table

#: The plan's fields ``slung survey plan`` takes as options (the rest of ``SurveySpec``'s).
PLAN_OPTIONS = (
    "spacing",
    "speed",
    "antenna_height",
    "lead_in",
    "turn_radius",
    "max_acceleration",
    "heading",
    "rate",
    "settle",
)


def parse_numbers(text: str, count: int, layout: str, example: str) -> tuple[float, ...]:
    """Return the ``count`` numbers of ``"a,b,..."``; ``ValueError`` showing ``example``."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != count:
        raise ValueError(f"needs {layout} ({count} numbers), e.g. {example}; got '{text}'")
    return values


def parse_points(text: str) -> tuple[tuple[float, float], ...]:
    """Return the points of ``"a,b a,b ..."``; ``ValueError`` on anything else."""
    try:
        points = tuple(tuple(float(v) for v in p.split(",")) for p in text.split())
    except ValueError as exc:
        raise ValueError(f"points must read 'a,b a,b ...', got '{text}'") from exc
    if any(len(p) != 2 for p in points):
        raise ValueError(f"points must read 'a,b a,b ...', got '{text}'")
    return points


def area_of(rect: str | None, area: str | None, geodetic: str | None, datum: str | None):
    """Return the area's polygon in map from exactly one of the three ways to give it."""
    given = [v for v in (rect, area, geodetic) if v]
    if len(given) != 1:
        raise ValueError("give the area once: --rect, --area or --area-geodetic")
    if rect:
        x0, y0, x1, y1 = parse_numbers(rect, 4, "X0,Y0,X1,Y1", "0,0,6,2")
        return ((x0, y0), (x1, y0), (x1, y1), (x0, y1))
    if area:
        return parse_points(area)
    if not datum:
        raise ValueError("--area-geodetic needs --datum LAT,LON,ALT (map's origin)")
    d = Datum.parse(datum)
    lat_lon = parse_points(geodetic)
    east, north, _ = d.to_map(
        [p[0] for p in lat_lon], [p[1] for p in lat_lon], [d.height] * len(lat_lon)
    )
    return tuple(zip(east.tolist(), north.tolist()))


#: What a planned scenario derives from its plan (``planned_survey.expand_survey``): left out of
#: the base it copies, so that the plan, not the base's old schedule, decides them.
DERIVED = {
    "top": ("duration", "step_time", SECTION),
    "plant": ("initial_drone_position",),
    "trajectory": ("waypoints", "survey_lines"),
}


def survey_scenario(
    spec: SurveySpec, given: dict, base: str, name: str, overrides: list[str] = ()
) -> dict:
    """Return the scenario mapping that flies the plan with ``base``'s nodes (and overrides).

    It holds the plan's fields the user ``given`` (area and the options set), never setpoints;
    a shared quantity set in ``overrides`` goes to the plant alone, from where every node takes
    it when the scenario is loaded.
    """
    data = yaml.safe_load(find_scenario(base).read_text()) or {}
    for key in DERIVED["top"]:
        data.pop(key, None)
    for node in ("plant", "trajectory"):
        section = (data.get("nodes") or {}).get(node) or {}
        for key in DERIVED[node]:
            section.pop(key, None)
    own = [
        f"plant.{o}" if o.split("=", 1)[0].strip() in SHARED_QUANTITIES else o for o in overrides
    ]
    data = with_overrides(data, own)
    lines = len(survey_lines(spec))
    data.update(
        name=name,
        description=(
            f"GPR survey: {lines} lines {spec.spacing} m apart at {spec.speed} m/s, "
            f"antenna {spec.antenna_height} m above the ground (slung survey plan)"
        ),
    )
    data[SECTION] = {"area": [list(p) for p in spec.area], **given}
    scenario_from_dict(data, [])  # refused here what slung run would refuse
    return data


def cmd_survey_plan(args) -> int:
    """Write the scenario of the planned survey; 0, or 2 with the reason."""
    given = {f: getattr(args, f) for f in PLAN_OPTIONS if getattr(args, f, None) is not None}
    try:
        spec = SurveySpec(
            area=area_of(args.rect, args.area, args.area_geodetic, args.datum), **given
        )
        plan = plan_survey(spec)
        out = pathlib.Path(args.out)
        data = survey_scenario(spec, given, args.base, out.stem, args.set)
    except (ValueError, ScenarioError) as exc:
        print(f"slung survey plan: {exc}", file=sys.stderr)
        return 2
    out.parent.mkdir(parents=True, exist_ok=True)
    header = (
        "# A GPR survey planned by slung survey plan (docs/survey.md): the base scenario's nodes\n"
        "# and the plan (survey:), which slung run expands into the lawnmower's setpoints; a\n"
        "# setpoint's z is the antenna's height above the ground.\n"
    )
    if getattr(args, "argv", None):
        header += f"# Planned by: slung {' '.join(args.argv)}\n"
    out.write_text(
        header + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)
    )
    note = "" if plan.lead_in == spec.lead_in else f", lead-in lengthened to {plan.lead_in:.2f} m"
    print(f"slung survey plan: {len(plan.segments)} lines, {plan.duration:.1f} s{note} -> {out}")
    return 0


def cmd_survey_export(args) -> int:
    """Write a survey bag's trace table in the formats asked; 0, or 2 with the reason."""
    import datetime

    try:
        datum = Datum.parse(args.datum) if args.datum else None
        formats = args.format or (list(FORMATS) if datum else ["csv"])
        start = datetime.datetime.fromisoformat(args.utc_start)
        if start.tzinfo is None:
            start = start.replace(tzinfo=datetime.timezone.utc)
        rate = args.trace_rate if args.trace_rate or args.trace_distance else 20.0
        series = load_series(args.bag)
        table = trace_table(series, rate, args.trace_distance, args.all)
        if not len(table):
            raise ValueError("no traces: the bag has no survey lines flown (try --all)")
        geo = georeference(table, datum, start) if datum else None
        written = write_traces(table, formats, pathlib.Path(args.out), "traces", geo)
        accuracy = trace_accuracy(table, series)  # a simulated survey: against its truth
        path = pathlib.Path(args.out) / "accuracy.json"
        path.write_text(json.dumps(accuracy, indent=2) + "\n")
        written.append(path)
    except (ValueError, OSError) as exc:
        print(f"slung survey export: {exc}", file=sys.stderr)
        return 2
    lines = sorted({int(n) for n in table.line if n >= 0})
    print(
        f"slung survey export: {len(table)} traces on {len(lines)} lines -> "
        + ", ".join(str(p) for p in written)
    )
    print(
        "  against the simulator's truth: horizontal RMS "
        f"{accuracy['horizontal_rms_m'] * 100:.2f} cm, vertical "
        f"{accuracy['vertical_rms_m'] * 100:.2f} cm, x-y NEES inside 95 %: "
        f"{accuracy['xy_nees_inside_95_pct']:.1f} % of the traces, height above ground RMS "
        f"{accuracy['height_above_ground_rms_error_m'] * 100:.2f} cm"
    )
    return 0
