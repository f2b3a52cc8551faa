"""The argument parser of ``slung``: every command, its options and their defaults."""

from __future__ import annotations

import argparse
import dataclasses
import re

from slung_cli.analysis import cmd_replay, cmd_report
from slung_cli.bag import cmd_bag_info, cmd_bag_play, cmd_bag_recover, cmd_bag_reindex
from slung_cli.experiments import (
    cmd_approx,
    cmd_compare,
    cmd_robustness,
    cmd_study_plants,
    cmd_sweep,
    cmd_tune,
    cmd_tune_ekf,
)
from slung_cli.radar_parser import SIM_EPOCH, radar_commands
from slung_cli.run import cmd_run
from slung_control.core.survey_plan import SurveySpec


def _cluster_options(parser: argparse.ArgumentParser) -> None:
    """``--workers`` / ``--scheduler``: where the study's Dask tasks run."""
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        help="worker processes of the embedded Dask LocalCluster (default: one per core)",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:PORT",
        help="run on this Dask cluster (dask scheduler + dask worker) instead of a local one",
    )


def _animation_flag(parser: argparse.ArgumentParser) -> None:
    """Add ``--no-animation`` and ``--no-figures``: what a run's finish may skip."""
    parser.add_argument(
        "--no-animation",
        dest="animation",
        action="store_false",
        help="skip animation.gif (quicker for short runs)",
    )
    parser.add_argument(
        "--no-figures",
        dest="figures",
        action="store_false",
        help="skip the figures and the animation: summary.json and report.md only (quickest)",
    )


class DefaultsShown(argparse.HelpFormatter):
    """Help that shows each option's default, unless its text already speaks of it.

    A flag (``--force``, ``--no-animation``) has no default to show: its name says what it does.
    """

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        flag = action.nargs == 0  # store_true / store_false / store_const
        quiet = flag or action.default in (None, argparse.SUPPRESS) or not action.option_strings
        if quiet or "default" in text or "%(default)" in text:
            return text
        return f"{text} (default: %(default)s)"


#: What argparse takes for a negative number, not an option: its own -1 and -.5, and lists of
#: numbers (a datum or a point in the southern or western hemisphere: -33.87,151.21,58).
NEGATIVE_NUMBERS = re.compile(r"^-\d+$|^-\d*\.\d+$|^-\d*\.?\d+(,-?\d*\.?\d+)+$")


class Parser(argparse.ArgumentParser):
    """``slung``'s parsers: every subcommand's help shows the defaults (``DefaultsShown``).

    A value such as ``--datum -33.87,151.21,58`` is a value, not an unknown option
    (``NEGATIVE_NUMBERS``): argparse alone reads only single numbers so.
    """

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", DefaultsShown)
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBERS


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``slung``."""
    from slung_estimation.core.config import PRESET_PARAMETER, PRESETS

    presets_help = f"ekf.preset: {PRESET_PARAMETER.description}"
    parser = Parser(prog="slung", description="slung: drone + slung-payload ROS 2 workspace CLI")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser(
        "run", help="run a scenario in lockstep, record a bag, write summary and report"
    )
    run.add_argument("scenario", help="scenario name (thesis_step, ...) or a YAML path")
    run.add_argument("--out", help="output directory (default bags/<scenario>-<controller>)")
    run.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override: <node>.<parameter>=v, a shared quantity (cable_length=...), seed=N, "
        f"duration=S; {presets_help}",
    )
    group = run.add_mutually_exclusive_group()
    group.add_argument(
        "--composed",
        dest="layout",
        action="store_const",
        const="composed",
        help="all nodes in one process, one executor (default without sensing nodes)",
    )
    group.add_argument(
        "--split",
        dest="layout",
        action="store_const",
        const="split",
        help="the lockstep loop in one process, sensing, estimation and recording in another "
        "(default with sensing nodes)",
    )
    group.add_argument(
        "--isolated",
        dest="layout",
        action="store_const",
        const="isolated",
        help="one process per node, resolved like ros2 run",
    )
    run.add_argument(
        "--domain-id",
        type=int,
        default=None,
        help="ROS_DOMAIN_ID for the run (default: from the pid)",
    )
    run.add_argument(
        "--force", action="store_true", help="replace a run already in --out (default: refuse)"
    )
    _animation_flag(run)
    run.add_argument(
        "--live",
        action="store_true",
        help="serve the run over the Foxglove WebSocket protocol (open it in Foxglove)",
    )
    run.add_argument(
        "--live-wait",
        action="store_true",
        help="with --live: hold the flight's first step until a viewer subscribes",
    )
    run.add_argument("--live-host", default="127.0.0.1", help="address of the live view")
    run.add_argument("--live-port", type=int, default=8765, help="port of the live view")
    run.set_defaults(func=cmd_run)
    report = sub.add_parser(
        "report", help="rebuild summary.json, report.md and figures from a bag"
    )
    report.add_argument("bag", type=existing_bag, help="a bag, or a run's folder")
    report.add_argument("--out", help="output directory (default: the bag's parent)")
    report.add_argument(
        "--force", action="store_true", help="replace a summary.json or report.md already there"
    )
    report.add_argument(
        "--step-time",
        type=float,
        default=None,
        help="time of the x/y step [s] (default: the recorded scenario's)",
    )
    _animation_flag(report)
    report.set_defaults(func=cmd_report)
    rep = sub.add_parser(
        "replay", help="replay a bag's sensors through the estimator core (offline)"
    )
    rep.add_argument("bag", type=existing_bag, help="a bag, or a run's folder")
    rep.add_argument("--out", help="output directory (default: <bag's parent>/replay)")
    rep.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="ekf.NAME=VALUE",
        help=f"estimator parameter on top of the recorded ones; {presets_help}",
    )
    rep.add_argument(
        "--step-time",
        type=float,
        default=None,
        help="time of the x/y step [s] (default: the recorded scenario's)",
    )
    rep.add_argument(
        "--remap",
        action="append",
        default=[],
        metavar="FROM:=TO",
        help="rename a topic of the bag (e.g. /velodyne_points:=/slung/lidar/points)",
    )
    rep.add_argument("--force", action="store_true", help="replace a run already in --out")
    _animation_flag(rep)
    rep.set_defaults(func=cmd_replay)
    sweep = sub.add_parser(
        "sweep", help="cable-length study: qdrone_tracking for several L, error against L"
    )
    sweep.add_argument(
        "--lengths",
        type=float,
        nargs="+",
        default=[0.6, 0.8, 1.0, 1.5, 2.0, 2.5, 3.0],
        help="cable lengths to fly [m]",
    )
    sweep.add_argument("--duration", type=float, default=40.0, help="sim seconds per run")
    sweep.add_argument("--out", default="bags/sweep", help="output directory")
    sweep.add_argument(
        "--domain-id", type=int, default=None, help="first ROS domain (one per run)"
    )
    _cluster_options(sweep)
    sweep.set_defaults(func=cmd_sweep)
    study = sub.add_parser("study", help="studies over many tunings")
    study_sub = study.add_subparsers(dest="study_command", required=True)
    plants = study_sub.add_parser(
        "plants", help="IO against FO, each tuned, on every plant of a grid (resumable)"
    )
    plants.add_argument(
        "--grid",
        default="reduced",
        help="grid name (reduced, full) or a grid YAML with 'axes' or 'plants'",
    )
    plants.add_argument("--scenario", default="thesis_step", help="scenario the plants fly")
    plants.add_argument(
        "--iterations", type=int, default=300, help="safety cap on PSO iterations per tuning"
    )
    plants.add_argument(
        "--swarm", type=int, default=None, help="swarm size (default min(100, 10 * variables))"
    )
    plants.add_argument("--seed", type=int, default=0, help="first seed")
    plants.add_argument("--seeds", type=int, default=3, help="tunings per controller and plant")
    plants.add_argument("--out", default="bags/study-plants", help="output directory")
    plants.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="scenario override"
    )
    _cluster_options(plants)
    plants.set_defaults(func=cmd_study_plants, domain_id=None)
    bag = sub.add_parser("bag", help="bag tools")
    bag_sub = bag.add_subparsers(dest="bag_command", required=True)
    reindex = bag_sub.add_parser(
        "reindex", help="rebuild a bag whose recorder was killed (as ros2 bag reindex)"
    )
    reindex.add_argument("bag", type=existing_bag, help="a bag, or a run's folder")
    reindex.set_defaults(func=cmd_bag_reindex)
    recover_p = bag_sub.add_parser(
        "recover",
        help="move the run a hard kill left beside DIR into DIR (reindexed, marked interrupted)",
    )
    recover_p.add_argument("dir", help="the --out directory of the killed run")
    recover_p.add_argument("--force", action="store_true", help="replace a run already in DIR")
    _animation_flag(recover_p)
    recover_p.set_defaults(func=cmd_bag_recover)
    info = bag_sub.add_parser("info", help="topics, types and counts of a bag")
    info.add_argument("bag", type=existing_bag, help="a bag, or a run's folder")
    info.set_defaults(func=cmd_bag_info)
    play = bag_sub.add_parser(
        "play", help="publish a bag on its topics with /clock (feeds e.g. the ekf node)"
    )
    play.add_argument("bag", type=existing_bag, help="a bag, or a run's folder")
    play.add_argument("--rate", type=float, default=1.0, help="speed relative to the recording")
    play.add_argument(
        "--exclude", action="append", default=[], metavar="TOPIC", help="topic not to publish"
    )
    play.set_defaults(func=cmd_bag_play)
    tune = sub.add_parser(
        "tune", help="PSO tuning of a controller (thesis 6.2.2); writes a gains YAML"
    )
    tune.add_argument(
        "--controller", choices=("io", "fo", "smc", "lqi"), default="io", help="law to tune"
    )
    tune.add_argument("--scenario", default="thesis_step", help="scenario to tune on")
    tune.add_argument(
        "--swarm", type=int, default=None, help="swarm size (default min(100, 10 * variables))"
    )
    tune.add_argument(
        "--iterations",
        type=int,
        default=30,
        help="iteration cap (the thesis's stall rule may stop earlier)",
    )
    tune.add_argument("--seed", type=int, default=0)
    tune.add_argument("--out", help="gains YAML (default bags/tune/<controller>/gains.yaml)")
    tune.add_argument(
        "--checkpoint", help="checkpoint file, resumed if present (default next to --out)"
    )
    _cluster_options(tune)
    tune.add_argument(
        "--bounds", help="bounds YAML (default: slung_tuning's config/tuning_bounds.yaml)"
    )
    tune.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="scenario override"
    )
    tune.set_defaults(func=cmd_tune)
    compare = sub.add_parser(
        "compare",
        help="tune IO, FO, SMC alike, fly them and the payload rows, write compare.md",
    )
    compare.add_argument("--scenario", default="thesis_step", help="scenario to tune and fly")
    compare.add_argument(
        "--controllers",
        nargs="+",
        choices=("io", "fo", "smc"),
        default=["io", "fo", "smc"],
        help="laws to compare",
    )
    compare.add_argument(
        "--iterations",
        type=int,
        default=300,
        help="safety cap on PSO iterations per tuning (the stall rule stops them)",
    )
    compare.add_argument(
        "--swarm", type=int, default=None, help="swarm size (default min(100, 10 * variables))"
    )
    compare.add_argument("--seed", type=int, default=0, help="first seed")
    compare.add_argument(
        "--seeds", type=int, default=3, help="tunings per controller: seeds --seed, --seed+1, ..."
    )
    compare.add_argument(
        "--domain-id", type=int, default=None, help="first ROS domain of the graph runs"
    )
    _cluster_options(compare)
    compare.add_argument("--out", default="bags/compare", help="output directory")
    compare.add_argument(
        "--no-graph",
        action="store_true",
        help="skip every slung run flight (the tuned gains' and the graph rows')",
    )
    compare.add_argument(
        "--rows",
        nargs="*",
        choices=("lqi", "io+zvd"),
        default=["lqi", "io+zvd"],
        help="rows flown through the graph with the EKF for every seed (none: --rows)",
    )
    compare.add_argument(
        "--tunings",
        default=None,
        metavar="COMPARE_JSON",
        help="fly the tuned gains of an earlier compare.json instead of tuning again",
    )
    compare.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="scenario override"
    )
    compare.set_defaults(func=cmd_compare)
    robust = sub.add_parser(
        "robustness", help="the EKF over mass, damping and wind errors: thesis filter and ours"
    )
    robust.add_argument("--duration", type=float, default=10.0, help="sim seconds per run")
    robust.add_argument("--out", default="bags/robustness", help="output directory")
    robust.add_argument(
        "--seed", type=int, default=None, help="seed of every run (default: the scenario's)"
    )
    robust.add_argument(
        "--domain-id", type=int, default=None, help="first ROS domain (one per run)"
    )
    robust.add_argument(
        "--presets",
        nargs="+",
        default=list(PRESETS),
        choices=list(PRESETS),
        help="the EKF presets to fly on every case (default: all)",
    )
    _cluster_options(robust)
    robust.set_defaults(func=cmd_robustness)
    tune_ekf = sub.add_parser(
        "tune-ekf",
        help="fit the EKF's noise to recorded runs: R measured, W by NEES consistency",
    )
    tune_ekf.add_argument(
        "bags", nargs="+", type=existing_bag, help="training bags (runs with truth)"
    )
    tune_ekf.add_argument(
        "--test",
        action="append",
        default=[],
        type=existing_bag,
        metavar="BAG",
        help="held-out bag to report on",
    )
    tune_ekf.add_argument(
        "--out", default="bags/tune-ekf/ekf_noise.yaml", help="ekf parameters file to write"
    )
    tune_ekf.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="ekf.NAME=VALUE",
        help="the filter to fit (e.g. ekf.model=disturbance); kept in the parameters file",
    )
    tune_ekf.add_argument(
        "--ring-quantization",
        action="store_true",
        help="also fit the VLP-16 ring quantization of the detections (ekf.ring_error) and "
        "measure their R on what it leaves",
    )
    tune_ekf.add_argument(
        "--accelerometer",
        action="store_true",
        help="also measure the accelerometer's R (ekf.accel_noise) and fit the filter with it",
    )
    tune_ekf.set_defaults(func=cmd_tune_ekf)
    _survey_commands(sub)
    approx = sub.add_parser(
        "approx", help="Bode comparison of the fractional approximations (figs. 5.4/5.5)"
    )
    approx.add_argument("--out", default="bags/approx", help="output directory")
    approx.add_argument("--alpha", type=float, default=0.5, help="order of s^alpha")
    approx.set_defaults(func=cmd_approx)
    return parser


#: ``slung survey plan``'s options of the plan: field of ``SurveySpec`` → what it is.
PLAN_HELP = {
    "spacing": "between the lines [m]",
    "speed": "on the lines [m/s]",
    "antenna_height": "of the payload's bottom above the ground [m]",
    "lead_in": "straight before and after a line [m]",
    "turn_radius": "of the turns' quarter circles [m]",
    "max_acceleration": "along and across the path [m/s^2]",
    "heading": "the lines' direction from map x, counter-clockwise [deg]",
    "rate": "setpoints a second",
    "settle": "held at the start before the first move [s]",
}
SURVEY_DEFAULTS = {f.name: f.default for f in dataclasses.fields(SurveySpec)}


def _checked(check):
    """Return an argparse ``type`` keeping the option's text once ``check(text)`` accepts it.

    A ``ValueError`` of ``check`` becomes argparse's own error: exit 2, the option named.
    """

    def keep(text: str) -> str:
        try:
            check(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from exc
        return text

    return keep


def _rect(text: str) -> None:
    from slung_survey.survey import parse_numbers

    parse_numbers(text, 4, "X0,Y0,X1,Y1", "0,0,6,2")


def _points(text: str) -> None:
    from slung_survey.survey import parse_points

    parse_points(text)


def _datum(text: str) -> None:
    from slung_model.geodesy import Datum

    Datum.parse(text)


def existing_bag(text: str) -> str:
    """Return the bag ``text`` names (a run's folder: its ``bag/``); argparse's error if none."""
    from slung_bringup.core.bagio import NoSuchBag, find_bag

    try:
        return str(find_bag(text))
    except NoSuchBag as exc:
        raise argparse.ArgumentTypeError(str(exc)) from exc


def _survey_commands(sub) -> None:
    """``slung survey plan``, ``export``, and the radar's ``radargram``, ``georef``, ``locate``."""
    survey = sub.add_parser("survey", help="plan a GPR survey, export its traces")
    survey_sub = survey.add_subparsers(dest="survey_command", required=True)
    plan = survey_sub.add_parser(
        "plan", help="write the scenario of a lawnmower over an area (slung run flies it)"
    )
    plan.add_argument(
        "--rect", type=_checked(_rect), help="X0,Y0,X1,Y1: a rectangle in map [m], e.g. 0,0,6,2"
    )
    plan.add_argument(
        "--area", type=_checked(_points), help="'x,y x,y x,y ...': a polygon in map [m]"
    )
    plan.add_argument(
        "--area-geodetic",
        type=_checked(_points),
        help="'lat,lon lat,lon ...': a polygon in WGS-84 (needs --datum)",
    )
    plan.add_argument(
        "--datum",
        type=_checked(_datum),
        help="LAT,LON,ALT of map's origin (WGS-84, deg and m), e.g. 46.5197,6.5657,422.3",
    )
    for name, meaning in PLAN_HELP.items():  # a default lives once: in SurveySpec
        given = SURVEY_DEFAULTS[name]
        shown = "spacing / 2" if name == "turn_radius" else f"{given:g}"
        plan.add_argument(
            f"--{name.replace('_', '-')}", type=float, help=f"{meaning} (default: {shown})"
        )
    plan.add_argument("--base", default="gpr_terrain", help="scenario whose nodes fly it")
    plan.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override in the base (plant.ground_slope=[0,0], cable_length=1.5, ...)",
    )
    plan.add_argument("--out", required=True, help="the scenario YAML to write")
    plan.set_defaults(func=_survey("cmd_survey_plan"))
    export = survey_sub.add_parser("export", help="a survey bag's traces for GPR software")
    export.add_argument("bag", type=existing_bag, help="a survey's bag, or its run's folder")
    export.add_argument("--out", required=True, help="directory for the trace files")
    export.add_argument(
        "--datum",
        type=_checked(_datum),
        help="LAT,LON,ALT of map's origin, e.g. 46.5197,6.5657,422.3 (needed but for csv)",
    )
    export.add_argument(
        "--format",
        action="append",
        choices=("csv", "dzg", "cor", "impdar"),
        help="csv | dzg (GSSI) | cor (MALA) | impdar (kinematic csv); repeatable (default: all "
        "with --datum, else csv)",
    )
    trigger = export.add_mutually_exclusive_group()
    trigger.add_argument("--trace-rate", type=float, help="traces per second (default 20)")
    trigger.add_argument("--trace-distance", type=float, help="a trace every this many m")
    export.add_argument("--utc-start", default=SIM_EPOCH, help="UTC of sim time 0 (ISO 8601)")
    export.add_argument(
        "--all", action="store_true", help="traces in the turns too (line -1), not the lines only"
    )
    export.set_defaults(func=_survey("cmd_survey_export"))
    radar_commands(survey_sub, existing_bag, _survey)


def _survey(name: str, module: str = "survey"):
    def run(args: argparse.Namespace) -> int:
        import importlib

        return getattr(importlib.import_module(f"slung_survey.{module}"), name)(args)

    return run
