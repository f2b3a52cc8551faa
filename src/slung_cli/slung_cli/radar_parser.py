"""The radar's commands: ``slung survey radargram``, ``georef`` and ``locate`` (argparse only)."""

from __future__ import annotations

import argparse
import os

#: The UTC instant of sim time 0 in a simulated survey's bag. A real flight's bag is stamped in
#: UTC already: give ``--utc-start 1970-01-01T00:00:00``.
SIM_EPOCH = "2026-06-01T12:00:00"


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected a number, got '{text}'") from exc
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected a whole number, got '{text}'") from exc
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be ≥ 1, got {text}")
    return value


def radar_commands(survey_sub, existing_bag, command) -> None:
    """Add the radar's three commands to ``slung survey``."""
    _radargram(survey_sub, existing_bag, command)
    _georef(survey_sub, existing_bag, command)
    _locate(survey_sub, existing_bag, command)


def _radargram(survey_sub, existing_bag, command) -> None:
    radargram = survey_sub.add_parser(
        "radargram",
        help="simulate the GPR's traces along the flown path with gprMax (one radar file a line)",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    radargram.add_argument("bag", type=existing_bag, help="a survey's bag, or its run's folder")
    radargram.add_argument("--out", required=True, help="directory for the radar files")
    trigger = radargram.add_mutually_exclusive_group()
    trigger.add_argument(
        "--trace-rate", type=_positive, help="the radar's traces a second (default 20)"
    )
    trigger.add_argument("--trace-distance", type=_positive, help="a trace every this many m")
    radargram.add_argument("--frequency", type=_positive, default=400.0, help="antenna [MHz]")
    radargram.add_argument(
        "--antenna-offset", type=_positive, default=0.1, help="transmitter-receiver [m]"
    )
    radargram.add_argument(
        "--half-width", type=_positive, default=1.1, help="model reach either side [m]"
    )
    radargram.add_argument("--cell", type=_positive, help="FDTD cell [m] (default: the rule's)")
    radargram.add_argument("--window", type=_positive, help="time window [ns] (default: rule's)")
    radargram.add_argument("--line", type=_count, action="append", help="only this line (1, 2…)")
    radargram.add_argument(
        "--workers", type=_count, default=os.cpu_count() or 1, help="Dask workers (local)"
    )
    radargram.add_argument(
        "--scheduler", help="a Dask scheduler's address (tcp://host:8786) instead of a local one"
    )
    radargram.add_argument("--chunk", type=_count, default=16, help="traces a gprMax process")
    radargram.add_argument("--gprmax", help="how to start gprMax (default: python -m gprMax)")
    radargram.add_argument("--utc-start", default=SIM_EPOCH, help="UTC of sim time 0 (ISO 8601)")
    radargram.add_argument("--quiet", action="store_true", help="no progress bar")
    radargram.set_defaults(func=command("cmd_survey_radargram", "radar"))


def _radar_and_bag(parser, existing_bag, written: str) -> None:
    """Add what georef and locate both take: the radar files, the bag, --out, --utc-start."""
    parser.add_argument("radar", help="a radar file (.rad/.rd3) or a folder of them")
    parser.add_argument("bag", type=existing_bag, help="the flight's bag, or its run's folder")
    parser.add_argument("--out", required=True, help=f"directory for {written}")
    parser.add_argument("--utc-start", default=SIM_EPOCH, help="UTC of sim time 0 (ISO 8601)")


def _georef(survey_sub, existing_bag, command) -> None:
    georef = survey_sub.add_parser(
        "georef",
        help="positions for a radar file's own traces, from the bag's payload estimate",
    )
    _radar_and_bag(georef, existing_bag, "the trace files")
    georef.add_argument(
        "--datum", help="LAT,LON,H of map's origin (default: the bag's scenario's datum)"
    )
    georef.add_argument(
        "--position",
        choices=("payload", "drone", "plan"),
        default="payload",
        help="payload: the EKF's payload estimate; drone: the drone's with the cable hanging "
        "straight down (common practice); plan: the planned line (default: payload)",
    )
    georef.set_defaults(func=command("cmd_survey_georef", "georef"))


def _locate(survey_sub, existing_bag, command) -> None:
    locate = survey_sub.add_parser(
        "locate",
        help="find the buried pipes in the radargrams, with slung's and two other georeferences",
    )
    _radar_and_bag(locate, existing_bag, "the findings and figures")
    locate.add_argument(
        "--permittivity", type=_positive, help="the soil's εr (default: the scenario's)"
    )
    locate.set_defaults(func=command("cmd_survey_locate", "locate"))
