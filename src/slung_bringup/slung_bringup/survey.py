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

from .core.geodesy import Datum
from .core.scenario import ScenarioError, find_scenario, scenario_from_dict, with_overrides
from .core.survey_plan import SurveyPlan, SurveySpec, plan_survey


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
        x0, y0, x1, y1 = (float(v) for v in rect.split(","))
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


def survey_scenario(
    plan: SurveyPlan, spec: SurveySpec, base: str, name: str, overrides: list[str] = ()
) -> dict:
    """Return the scenario mapping that flies ``plan`` with ``base``'s nodes (and overrides)."""
    from slung_control.core.terrain import hanging_drop
    from slung_model.terrain import terrain_from_parameters

    from .core.configuration import resolve_node

    data = with_overrides(yaml.safe_load(find_scenario(base).read_text()) or {}, list(overrides))
    nodes = data["nodes"]
    plant = resolve_node(scenario_from_dict(data, []), "plant")
    x, y = plan.start
    hang = hanging_drop(plant["cable_length"], plant["box_size"])
    ground = float(terrain_from_parameters(plant).height_at(x, y))
    nodes.setdefault("plant", {})["initial_drone_position"] = [
        round(x, 6),
        round(y, 6),
        round(ground + spec.antenna_height + hang, 6),
    ]
    controller = nodes.setdefault("controller", {})
    controller["height_reference"] = "ground"
    controller.setdefault("derivative_on", "error")  # feeds the ramps' velocity forward
    lines = []
    for (t_on, t_off, number), (start, end) in zip(plan.lines.tolist(), plan.segments):
        lines += [round(t_on, 6), round(t_off, 6), number, *start, *end]
    nodes["trajectory"] = dict(
        nodes.get("trajectory") or {},
        waypoints=[round(v, 6) for v in plan.waypoints.ravel().tolist()],
        survey_lines=lines,
    )
    data.update(
        name=name,
        description=(
            f"GPR survey: {len(plan.segments)} lines {spec.spacing} m apart at {spec.speed} m/s, "
            f"antenna {spec.antenna_height} m above the ground (slung survey plan)"
        ),
        duration=round(plan.duration + 2.0, 3),
        step_time=spec.settle,
    )
    scenario_from_dict(data, [])  # refused here what slung run would refuse
    return data


def cmd_survey_plan(args) -> int:
    """Write the scenario of the planned survey; 0, or 2 with the reason."""
    try:
        spec = SurveySpec(
            area=area_of(args.rect, args.area, args.area_geodetic, args.datum),
            spacing=args.spacing,
            speed=args.speed,
            antenna_height=args.antenna_height,
            lead_in=args.lead_in,
            turn_radius=args.turn_radius,
            max_acceleration=args.max_acceleration,
            heading=args.heading,
        )
        plan = plan_survey(spec)
        out = pathlib.Path(args.out)
        data = survey_scenario(plan, spec, args.base, out.stem, args.set)
    except (ValueError, ScenarioError) as exc:
        print(f"slung survey plan: {exc}", file=sys.stderr)
        return 2
    out.parent.mkdir(parents=True, exist_ok=True)
    header = (
        "# A GPR survey planned by slung survey plan (docs/survey.md): the base scenario's nodes\n"
        "# with the planned lawnmower; a setpoint's z is the antenna's height above the ground.\n"
        "# Setpoints are 20 ms apart; the D term acts on the error, which feeds their velocity\n"
        "# forward (the lines are ramps: on the measurement it would lag them).\n"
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

    from .core.series import load_series
    from .core.trace_formats import FORMATS, georeference, write_traces
    from .core.traces import trace_accuracy, trace_table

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
