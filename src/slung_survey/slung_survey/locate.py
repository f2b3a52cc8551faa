"""``slung survey locate RADAR BAG``: the buried pipes, found with three georeferences.

The radargrams are loaded with ImpDAR (``load_ramac``); on each line the pipes' reflections are
picked and fitted (``core.locate``) three times on the same data, with the traces placed by
slung's payload estimate, by the drone's position with the cable hanging straight (what a
drone-GPR integration that geotags with the autopilot's position does) and by the planned line.
Each pipe is reported in ``map`` and WGS-84 with its σ and, when the bag's scenario buried it,
against the truth; each line's radargram is drawn with the picks, the fitted hyperbola and
where each georeference puts the pipe beside where it lies.
"""

from __future__ import annotations

from dataclasses import dataclass
import json
import pathlib
import sys

import numpy as np

from slung_analysis.core.series import RunSeries, load_series
from slung_control.core.trajectory import SurveyLine
from slung_model.geodesy import Datum
from slung_model.subsurface import Subsurface
from slung_survey.core.locate import LineTraces, PipeFit, locate_pipes, reflection_time
from slung_survey.core.radar_files import RadarFileError, radar_files
from slung_survey.core.radargram import survey_subsurface
from slung_survey.core.traces import POSITION_SOURCES, survey_lines
from slung_survey.georef import radar_table, utc_of


@dataclass(frozen=True)
class Located:
    """One pipe on one line by one georeference, with its truth when known."""

    line: str
    source: str
    fit: PipeFit
    xy: np.ndarray  # map [m]
    latitude: float
    longitude: float
    pipe: int | None  # the buried pipe it is nearest (the scenario's numbering from 1)
    horizontal_error: float | None  # from the true pipe's axis [m]
    depth_error: float | None  # located − true depth of the crown (the pipe's top) [m]


def load_radar(rad: pathlib.Path) -> tuple[np.ndarray, float, float]:
    """Return a RAMAC file's traces (samples × traces), sample interval and antenna offset."""
    from impdar.lib.load.load_ramac import load_ramac

    data = load_ramac(str(rad))
    header = dict(
        row.split(":", 1) for row in rad.read_text(errors="replace").splitlines() if ":" in row
    )
    return data.data.astype(float), float(data.dt), float(header.get("ANTENNA SEPARATION", 0.0))


def line_of(name: str, lines: list[SurveyLine]) -> SurveyLine:
    """Return the survey line a radar file ``LINEnn`` was recorded on."""
    for line in lines:
        if name == f"LINE{line.number + 1:02d}":
            return line
    raise ValueError(f"{name}: the bag flew no such line ({len(lines)} lines)")


def unit(line: SurveyLine) -> np.ndarray:
    d = np.subtract(line.end, line.start)
    return d / np.linalg.norm(d)


def true_crossings(subsurface: Subsurface, line: SurveyLine, terrain) -> list[dict]:
    """Return where each buried pipe crosses the line: along, map x-y, depth under the ground."""
    found = []
    for number, pipe in enumerate(subsurface.pipes, start=1):
        s = pipe.crossing(np.asarray(line.start), unit(line))
        if s is None or not (-1.0 <= s <= line.length + 1.0):
            continue
        xy = np.asarray(line.start) + s * unit(line)
        axis = float(terrain.height_at(pipe.x, pipe.y)) - pipe.depth
        found.append(
            {
                "pipe": number,
                "along": s,
                "xy": xy,
                "axis": axis,
                "depth": float(terrain.height_at(*xy)) - axis,
                "crown": float(terrain.height_at(*xy)) - axis - pipe.radius,
                "radius": pipe.radius,
                "direction": pipe.direction,
            }
        )
    return found


def place(
    fit: PipeFit, traces_xy: np.ndarray, line: SurveyLine, truths: list[dict]
) -> tuple[np.ndarray, int | None, float | None, float | None]:
    """Return the located pipe's map x-y, the true pipe nearest, its two errors (None: no truth).

    The x-y lies on the line's track at the fitted distance, across it where the traces that
    saw the apex flew; the horizontal error is its distance from the true pipe's axis.
    """
    u = unit(line)
    normal = np.array([-u[1], u[0]])
    index = fit.picks[:, 0].astype(int)
    cross = float(np.mean((traces_xy[index] - line.start) @ normal))
    xy = np.asarray(line.start) + fit.along * u + cross * normal
    if not truths:
        return xy, None, None, None
    nearest = min(truths, key=lambda t: abs(t["along"] - fit.along))
    d = nearest["direction"]
    offset = xy - nearest["xy"]
    horizontal = abs(offset[0] * d[1] - offset[1] * d[0])
    return xy, nearest["pipe"], float(horizontal), float(fit.crown - nearest["crown"])


def locate_line(rad, series, line, source, utc_start, permittivity, datum, truths):
    """Return the pipes one georeference finds on one radar file, and its traces."""
    data, dt, offset = load_radar(rad)
    table, _ = radar_table(rad, series, source, utc_start)
    along = line.along_track(table.position[:, 0], table.position[:, 1])
    antenna = table.position[:, 2]
    traces = LineTraces(data, dt, along, antenna, antenna - table.height, offset)
    found = []
    for fit in locate_pipes(traces, permittivity):
        xy, pipe, horizontal, depth = place(fit, table.position[:, :2], line, truths)
        lat, lon, _ = datum.to_geodetic([xy[0]], [xy[1]], [fit.axis])
        found.append(
            Located(
                rad.stem, source, fit, xy, float(lat[0]), float(lon[0]), pipe, horizontal, depth
            )
        )
    return found, traces


def summary(found: list[Located]) -> dict:
    """Return the findings as JSON-ready rows and each source's worst errors."""
    rows = [
        {
            "line": f.line,
            "georeference": f.source,
            "x_m": float(f.xy[0]),
            "y_m": float(f.xy[1]),
            "latitude_deg": f.latitude,
            "longitude_deg": f.longitude,
            "crown_depth_m": f.fit.crown,
            "axis_depth_m": f.fit.depth,
            "radius_m": f.fit.radius,
            "sigma_along_m": f.fit.sigma[0],
            "sigma_axis_m": f.fit.sigma[1],
            "sigma_radius_m": f.fit.sigma[2],
            "picks": len(f.fit.picks),
            "residual_rms_ns": f.fit.residual_rms * 1e9,
            "pipe": f.pipe,
            "horizontal_error_m": f.horizontal_error,
            "depth_error_m": f.depth_error,
        }
        for f in found
    ]
    worst = {}
    for source in POSITION_SOURCES:
        mine = [f for f in found if f.source == source and f.horizontal_error is not None]
        if mine:
            worst[source] = {
                "pipes_found": len(mine),
                "horizontal_error_max_m": max(f.horizontal_error for f in mine),
                "depth_error_max_m": max(abs(f.depth_error) for f in mine),
                "horizontal_error_median_m": float(np.median([f.horizontal_error for f in mine])),
            }
    return {"pipes": rows, "worst": worst}


def draw_line(path, traces: LineTraces, found: list[Located], truths, permittivity) -> None:
    """Draw one line's radargram (time against distance along the line) with its findings."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    clean = traces.data - traces.data.mean(axis=1, keepdims=True)
    scale = np.percentile(np.abs(clean), 99.5) or 1.0
    fig, ax = plt.subplots(figsize=(8, 4.5))
    extent = [traces.along[0], traces.along[-1], clean.shape[0] * traces.dt * 1e9, 0]
    ax.imshow(clean, aspect="auto", cmap="gray", vmin=-scale, vmax=scale, extent=extent)
    colours = {"payload": "tab:green", "drone": "tab:orange", "plan": "tab:purple"}
    n = np.sqrt(permittivity)
    for f in found:
        picks = f.fit.picks
        index = picks[:, 0].astype(int)
        if f.source == "payload":
            ax.plot(traces.along[index], picks[:, 1] * 1e9, ".", ms=3, color="tab:cyan")
            sub = traces.subset(index)
            t0 = picks[:, 1] - reflection_time(
                sub, n, 0.0, [f.fit.along, f.fit.axis, f.fit.radius]
            )
            model = reflection_time(
                sub, n, float(np.median(t0)), [f.fit.along, f.fit.axis, f.fit.radius]
            )
            ax.plot(traces.along[index], model * 1e9, "-", lw=1, color="tab:red")
        ax.axvline(f.fit.along, color=colours[f.source], lw=1, ls="--", label=f.source)
    for t in truths:
        ax.axvline(t["along"], color="white", lw=1, label="truth")
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    ax.legend(unique.values(), unique.keys(), loc="lower right", fontsize=8)
    ax.set_xlabel("along the line [m] (payload estimate)")
    ax.set_ylabel("two-way time [ns]")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def cmd_survey_locate(args) -> int:
    """Locate the pipes in the radargrams; 0, or 2 with the reason."""
    out = pathlib.Path(args.out)
    try:
        utc_start = utc_of(args.utc_start)
        series: RunSeries = load_series(args.bag)
        subsurface = survey_subsurface(series)
        permittivity = args.permittivity or subsurface.layers[0].permittivity
        datum = Datum(*series.plant_parameter("datum"))
        lines = survey_lines(series)
        terrain = series.terrain()
        found, figures = [], []
        out.mkdir(parents=True, exist_ok=True)
        for rad in radar_files(args.radar):
            line = line_of(rad.stem, lines)
            truths = true_crossings(subsurface, line, terrain) if len(series.t) else []
            mine = []
            for source in POSITION_SOURCES:
                located, traces = locate_line(
                    rad, series, line, source, utc_start, permittivity, datum, truths
                )
                mine += located
                if source == "payload":
                    payload_traces = traces
            figure = out / f"{rad.stem}_radargram.png"
            draw_line(figure, payload_traces, mine, truths, permittivity)
            figures.append(figure)
            found += mine
    except (ValueError, OSError, RadarFileError) as exc:
        print(f"slung survey locate: {exc}", file=sys.stderr)
        return 2
    result = summary(found)
    (out / "locate.json").write_text(json.dumps(result, indent=2) + "\n")
    print(
        f"slung survey locate: {len(found)} findings -> {out / 'locate.json'}, "
        + ", ".join(str(f) for f in figures)
    )
    for row in result["pipes"]:
        error = (
            f"; off by {row['horizontal_error_m'] * 100:.1f} cm across, "
            f"{row['depth_error_m'] * 100:+.1f} cm in crown depth"
            if row["horizontal_error_m"] is not None
            else ""
        )
        print(
            f"  {row['line']} {row['georeference']:8s} pipe at x {row['x_m']:.3f} y "
            f"{row['y_m']:.3f} m, crown {row['crown_depth_m']:.3f} m deep (axis "
            f"{row['axis_depth_m']:.3f} ± {row['sigma_axis_m']:.3f} m, radius "
            f"{row['radius_m']:.3f} ± {row['sigma_radius_m']:.3f} m){error}"
        )
    return 0
