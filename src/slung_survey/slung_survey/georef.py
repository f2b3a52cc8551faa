"""``slung survey georef RADAR BAG``: positions for a radar file's own traces.

Each trace's number and time come from the radar (its ``.traces.csv``); its position is the
bag's payload estimate at that time (``--position``: or the drone's with the cable hanging
straight, or the plan), with its σ and the antenna's height above the sensed ground. Only the
sensor and estimate topics are needed; ``accuracy.json`` is written only when the bag holds the
simulator's truth. The radar's own files are linked beside their positions (``.rd3``/``.rad``
with the ``.cor``, ``.DZT`` with the ``.DZG``), so that the folder is what GPR software opens.
"""

from __future__ import annotations

import datetime
import json
import os
import pathlib
import shutil
import sys

import numpy as np

from slung_analysis.core.series import RunSeries, load_series
from slung_model.geodesy import Datum
from slung_survey.core.formats import FORMATS, georeference, write_traces
from slung_survey.core.radar_files import RadarFileError, radar_files, read_trace_table
from slung_survey.core.traces import TraceTable, table_at, trace_accuracy, track_of


def utc_of(text: str) -> datetime.datetime:
    """Return the UTC instant of an ISO time (UTC when it names no zone)."""
    start = datetime.datetime.fromisoformat(text)
    return start if start.tzinfo else start.replace(tzinfo=datetime.timezone.utc)


def bag_times(stamps: list[datetime.datetime], utc_start: datetime.datetime) -> np.ndarray:
    """Return the bag's times [s] of UTC ``stamps`` (the bag's t = 0 at ``utc_start``)."""
    return np.array([(s - utc_start).total_seconds() for s in stamps])


def check_covered(name: str, times: np.ndarray, series: RunSeries) -> None:
    """Refuse traces the bag's estimates do not cover (another flight, a wrong epoch)."""
    e = series.estimates
    if not len(e):
        raise ValueError("the bag has no EKF estimates (slung/estimate): nothing to place by")
    first, last = float(e.t[0]), float(e.t[-1])
    outside = (times < first) | (times > last)
    if outside.any():
        raise ValueError(
            f"{name}: {int(outside.sum())} of its {len(times)} traces lie outside the bag's "
            f"estimates (t {first:.2f}–{last:.2f} s; the traces' t {times.min():.2f}–"
            f"{times.max():.2f} s): not this flight's radar file, or a wrong --utc-start"
        )


def radar_table(
    rad: pathlib.Path, series: RunSeries, source: str, utc_start: datetime.datetime
) -> tuple[TraceTable, list[datetime.datetime]]:
    """Return a radar file's traces placed by ``source``, and their UTC stamps."""
    numbers, stamps = read_trace_table(rad)
    times = bag_times(stamps, utc_start)
    check_covered(rad.stem, times, series)
    return table_at(series, times, numbers, track_of(series, source)), stamps


RADAR_DATA = (".rd3", ".rad", ".DZT")  # a radar file's own parts, placed beside its positions


def place_beside(rad: pathlib.Path, out: pathlib.Path) -> list[pathlib.Path]:
    """Link (or copy, across file systems) the radar file's data into ``out``; return them."""
    if out.resolve() == rad.parent.resolve():
        return []
    placed = []
    for source in (rad.with_suffix(s) for s in RADAR_DATA):
        if not source.exists():
            continue
        target = out / source.name
        target.unlink(missing_ok=True)
        try:
            os.link(source, target)
        except OSError:
            shutil.copy2(source, target)
        placed.append(target)
    return placed


def cmd_survey_georef(args) -> int:
    """Write the positions of the radar's traces; 0, or 2 with the reason."""
    out = pathlib.Path(args.out)
    try:
        utc_start = utc_of(args.utc_start)
        series = load_series(args.bag)
        datum = Datum.parse(args.datum) if args.datum else Datum(*series.plant_parameter("datum"))
        written, accuracy = [], {}
        for rad in radar_files(args.radar):
            table, stamps = radar_table(rad, series, args.position, utc_start)
            geo = georeference(table, datum, utc_start, stamps)
            written += write_traces(table, list(FORMATS), out, rad.stem, geo)
            written += place_beside(rad, out)
            if len(series.t):
                accuracy[rad.stem] = trace_accuracy(table, series)
        if accuracy:
            path = out / "accuracy.json"
            path.write_text(json.dumps(accuracy, indent=2) + "\n")
            written.append(path)
    except (ValueError, OSError, RadarFileError) as exc:
        print(f"slung survey georef: {exc}", file=sys.stderr)
        return 2
    print(f"slung survey georef ({args.position}): " + ", ".join(str(p) for p in written))
    for name, a in accuracy.items():
        print(
            f"  {name} against the simulator's truth: horizontal RMS "
            f"{a['horizontal_rms_m'] * 100:.2f} cm, vertical {a['vertical_rms_m'] * 100:.2f} cm"
        )
    return 0
