"""``slung survey radargram``, ``georef`` and ``locate``: the radar's traces from bag to pipe.

``radargram`` simulates what the GPR recorded along the flown path (``core.radargram``; gprMax
as its own program on Dask, ``core.radar_run``) into one radar file a line, MALÅ's and GSSI's
(``core.radar_files``). ``georef`` gives those traces their positions from the bag's payload
estimate (``georef``), in the formats GPR software reads. ``locate`` finds the buried pipes
in the radargrams with each georeference (``core.locate``).
"""

from __future__ import annotations

import pathlib
import shutil
import sys
import time

import numpy as np

from slung_analysis.core.series import load_series
from slung_survey.core.radar_files import RadarFileError, RadarLine, write_radar_line
from slung_survey.core.radar_model import RadarSettings, needs_underresolved
from slung_survey.core.radar_run import (
    GPRMAX_COMMAND,
    chunk_path,
    gprmax_available,
    solve_chunks,
)
from slung_survey.core.radargram import (
    RadarTrigger,
    line_inputs,
    line_plans,
    survey_subsurface,
    trace_stamps,
)
from slung_survey.georef import utc_of

WORK = ".radargram"  # the output folder's resumable work (chunks), removed once complete
DEFAULT_TRACE_RATE = 20.0  # the radar's traces a second when no trigger is given


def line_name(number: int) -> str:
    """Return a line's radar file name (MALÅ's own naming: one file a profile)."""
    return f"LINE{number + 1:02d}"


def _settings(args) -> RadarSettings:
    return RadarSettings(
        frequency=args.frequency * 1e6,
        offset=args.antenna_offset,
        half_width=args.half_width,
        cell=args.cell,
        window=args.window * 1e-9 if args.window else None,
    )


def cmd_survey_radargram(args) -> int:
    """Simulate the bag's radargrams; 0, 1 when traces failed (rerun to finish), 2 refused."""
    out = pathlib.Path(args.out)
    try:
        given = args.trace_rate is not None or args.trace_distance is not None
        rate = args.trace_rate if given else DEFAULT_TRACE_RATE
        trigger = RadarTrigger(rate, args.trace_distance)
        settings = _settings(args)
        utc_start = utc_of(args.utc_start)
        series = load_series(args.bag)
        plans = line_plans(series, trigger)
        if args.line is not None:
            plans = [p for p in plans if p.line.number + 1 in args.line]
            if not plans:
                raise ValueError(f"the bag has no line {args.line} (lines are numbered from 1)")
        command = tuple(args.gprmax.split()) if args.gprmax else GPRMAX_COMMAND
        missing = gprmax_available(command)
        if missing:
            raise ValueError(missing)
        subsurface = survey_subsurface(series)
        if needs_underresolved(subsurface):
            command += ("--allow-underresolved",)
        work = out / WORK
        chunks, inputs = [], {}
        for plan in plans:
            folder = work / line_name(plan.line.number)
            folder.mkdir(parents=True, exist_ok=True)
            inputs[plan.line.number] = line_inputs(plan, series, settings, args.chunk)
            for i, (text, count, first) in enumerate(inputs[plan.line.number]):
                if not chunk_path(folder, i).exists():
                    chunks.append((folder, i, text, count, first))
    except (ValueError, OSError, RadarFileError) as exc:
        print(f"slung survey radargram: {exc}", file=sys.stderr)
        return 2
    total = sum(len(p.time) for p in plans)
    done = sum(len(v) for v in inputs.values()) - len(chunks)
    print(
        f"slung survey radargram: {len(plans)} lines, {total} traces at "
        f"{settings.frequency / 1e6:.0f} MHz; {len(chunks)} chunks to solve"
        + (f" ({done} already done)" if done else "")
        + f" on {args.workers} Dask workers"
    )
    start = time.perf_counter()
    results, failures = _solve(chunks, args, command)
    wall = time.perf_counter() - start
    written = []
    for plan in plans:
        name = line_name(plan.line.number)
        parts = chunk_parts(work / name, len(inputs[plan.line.number]))
        if parts is not None:
            line = radar_line(parts, plan, trigger, settings, utc_start, subsurface)
            written += write_radar_line(line, out, name)
    for message in failures:
        print(f"slung survey radargram: {message}", file=sys.stderr)
    solved = sum(r.solving for r in results)
    if results:
        models = sum(c[3] for c in chunks)
        print(
            f"  {models} traces solved in {wall:.1f} s wall ({models / wall:.2f} traces/s); "
            f"gprMax's own solving {solved:.1f} s of worker time"
        )
    if failures:
        print(
            f"slung survey radargram: {len(failures)} chunks failed; the lines they belong to "
            "are not written. Run the same command again to solve the rest.",
            file=sys.stderr,
        )
        return 1
    shutil.rmtree(work, ignore_errors=True)
    print("  -> " + ", ".join(str(p) for p in written if p.suffix == ".rd3"))
    return 0


def _solve(chunks, args, command):
    if not chunks:
        return [], []
    from tqdm import tqdm

    with tqdm(total=len(chunks), unit="chunk", file=sys.stderr, disable=args.quiet) as bar:
        return solve_chunks(chunks, args.workers, args.scheduler, command, bar.update)


def chunk_parts(folder: pathlib.Path, count: int) -> list | None:
    """Return a line's solved chunks in order, or None while one is missing."""
    paths = [chunk_path(folder, i) for i in range(count)]
    if not all(p.exists() for p in paths):
        return None
    return [np.load(p) for p in paths]


def radar_line(parts, plan, trigger, settings, utc_start, subsurface) -> RadarLine:
    """Return the line's radar file from its solved chunks."""
    data = np.concatenate([part["data"] for part in parts], axis=1)
    return RadarLine(
        data=data.astype(float),
        dt=float(parts[0]["dt"]),
        trace=np.arange(1, data.shape[1] + 1),
        utc=trace_stamps(plan.time, utc_start),
        frequency=settings.frequency,
        offset=settings.offset,
        trace_interval=trigger.interval,
        by_distance=trigger.distance is not None,
        permittivity=subsurface.layers[0].permittivity,
    )
