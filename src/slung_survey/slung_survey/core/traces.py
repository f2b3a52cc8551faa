"""A survey bag's radar traces: where the antenna was at each, how sure, how high, ROS-free.

The antenna is the payload box's bottom centre: the EKF's payload position (the drone's
estimate plus the payload − drone offset) less half the box's height, with the payload's own
covariance (``payload_relative_covariance(absolute=True)``). A GPR unit triggers traces at a
rate or every so many metres along its track: ``trace_times`` gives those instants, on the
survey's lines (``trajectory.survey_lines``) only unless asked for all. At each the antenna's
position and σ are interpolated linearly between the estimates, its height above the ground
between the EKF's ground readings (``slung/ground``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slung_analysis.core.series import RunSeries
from slung_control.core.trajectory import SurveyLine, line_at, survey_lines_from_flat
from slung_estimation.core.measurements import payload_relative_covariance


@dataclass(frozen=True)
class AntennaTrack:
    """The antenna's estimated positions in map, their σ, at the estimates' stamps."""

    t: np.ndarray  # (N,) s
    position: np.ndarray  # (N, 3) m
    sigma: np.ndarray  # (N, 3) m

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return the position and σ interpolated at times ``t``."""
        columns = [np.interp(t, self.t, self.position[:, i]) for i in range(3)]
        sigmas = [np.interp(t, self.t, self.sigma[:, i]) for i in range(3)]
        return np.column_stack(columns), np.column_stack(sigmas)


@dataclass(frozen=True)
class TraceTable:
    """One row per trace."""

    trace: np.ndarray  # (n,) 1, 2, ...
    time: np.ndarray  # (n,) sim time [s]
    line: np.ndarray  # (n,) the survey line's number, −1 between lines
    position: np.ndarray  # (n, 3) map [m]
    sigma: np.ndarray  # (n, 3) [m]
    height: np.ndarray  # (n,) antenna above the ground [m] (NaN: no ground reading)
    height_sigma: np.ndarray  # (n,) [m]
    # (n,) NMEA GGA fix quality of the GNSS fix in effect (4 RTK fixed, 5 float, 1 single, 0
    # none; 8, "simulation", in a lab bag without fixes)
    quality: np.ndarray

    def __len__(self) -> int:
        return len(self.trace)


def antenna_track(series: RunSeries) -> AntennaTrack:
    """Return the antenna's track from the bag's estimates."""
    e = series.estimates
    if not len(e):
        raise ValueError("the bag has no EKF estimates (slung/estimate): no antenna track")
    box = float(series.plant_parameter("box_size")[2])
    length = float(series.plant_parameter("cable_length"))
    t, unique = np.unique(e.t, return_index=True)
    position = np.column_stack(
        [e.x[unique, 3], e.x[unique, 4], e.x[unique, 2] + e.relative[unique, 2] - 0.5 * box]
    )
    sigma = np.array(
        [
            np.sqrt(np.diag(payload_relative_covariance(x, P, length, absolute=True)[1]))
            for x, P in zip(e.x[unique], e.P[unique])
        ]
    )
    return AntennaTrack(t, position, sigma)


def survey_lines(series: RunSeries) -> list[SurveyLine]:
    """Return the lines the run's trajectory flew (none for a run not planned as a survey)."""
    trajectory = series.configuration.get("nodes", {}).get("trajectory", {})
    return survey_lines_from_flat(trajectory.get("survey_lines", []))


def distance_marks(t: np.ndarray, xy: np.ndarray, distance: float) -> np.ndarray:
    """Return the instants the path ``xy`` (at times ``t``) has run each ``distance`` metres."""
    travelled = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    marks = np.arange(0.0, travelled[-1] + 1e-12, distance)
    return np.interp(marks, travelled, t)


def trace_times(
    track: AntennaTrack,
    lines: list[SurveyLine],
    rate: float | None = None,
    distance: float | None = None,
    everywhere: bool = False,
) -> np.ndarray:
    """Return the instants a GPR unit triggers: every 1/``rate`` s or ``distance`` m of track.

    From the first line's start (the whole track with ``everywhere`` or no lines); then only
    the traces with the antenna on a line (``line_at``) unless ``everywhere``.
    """
    if (rate is None) == (distance is None):
        raise ValueError("give the trace trigger once: a rate or a distance")
    start, end = track.t[0], track.t[-1]
    if lines and not everywhere:
        start = max(start, min(line.t_on for line in lines))
    if rate is not None:
        if not rate > 0.0:
            raise ValueError(f"trace rate must be > 0, got {rate}")
        times = np.arange(start, end + 1e-9, 1.0 / rate)
    else:
        if not distance > 0.0:
            raise ValueError(f"trace distance must be > 0, got {distance}")
        inside = (track.t >= start) & (track.t <= end)
        times = distance_marks(track.t[inside], track.position[inside, :2], distance)
    if lines and not everywhere:
        times = times[line_at(lines, times, track.at(times)[0]) >= 0]
    return times


def trace_table(
    series: RunSeries,
    rate: float | None = None,
    distance: float | None = None,
    everywhere: bool = False,
) -> TraceTable:
    """Return the bag's traces on a trigger of slung's own (module docstring)."""
    track = antenna_track(series)
    times = trace_times(track, survey_lines(series), rate, distance, everywhere)
    return table_at(series, times, np.arange(1, len(times) + 1), track)


#: Where a georeference puts the antenna: the payload estimate (slung's), the drone's estimate
#: with the cable hanging straight down, or the planned line.
POSITION_SOURCES = ("payload", "drone", "plan")


def drone_hang_track(series: RunSeries) -> AntennaTrack:
    """Return the antenna under the drone's estimate at the cable's length, hanging straight.

    What a GPR integration that geotags traces with the autopilot's position assumes.
    """
    e = series.estimates
    if not len(e):
        raise ValueError("the bag has no EKF estimates (slung/estimate): no drone track")
    # the payload box's centre hangs a cable's length under the drone, the antenna half a box
    # lower
    hang = float(series.plant_parameter("cable_length")) + 0.5 * float(
        series.plant_parameter("box_size")[2]
    )
    t, unique = np.unique(e.t, return_index=True)
    position = e.x[unique, :3] - np.array([0.0, 0.0, hang])
    sigma = np.sqrt(np.stack([e.P[unique, i, i] for i in range(3)], axis=1))
    return AntennaTrack(t, position, sigma)


def planned_track(series: RunSeries) -> AntennaTrack:
    """Return the antenna on the plan: the setpoints' x-y, their height above the sensed ground.

    σ is zero: a plan says nothing of how well it was flown.
    """
    if not series.setpoints or not len(series.grounds):
        raise ValueError("the bag holds no setpoints or ground readings: no planned track")
    t = np.array([s[0] for s in series.setpoints])
    planned = np.array([s[1] for s in series.setpoints])
    g = series.grounds
    ground = np.interp(t, g[:, 0], g[:, 3])
    position = np.column_stack([planned[:, 0], planned[:, 1], ground + planned[:, 2]])
    return AntennaTrack(t, position, np.zeros_like(position))


def track_of(series: RunSeries, source: str) -> AntennaTrack:
    """Return the antenna's track by ``source`` (one of ``POSITION_SOURCES``)."""
    builders = {"payload": antenna_track, "drone": drone_hang_track, "plan": planned_track}
    if source not in builders:
        raise ValueError(f"position source must be one of {', '.join(POSITION_SOURCES)}")
    return builders[source](series)


def table_at(
    series: RunSeries, times: np.ndarray, numbers: np.ndarray, track: AntennaTrack
) -> TraceTable:
    """Return the traces ``numbers`` taken at ``times``: position and σ from ``track``.

    Their height above the ground is the antenna's position less the EKF's sensed ground
    (``slung/ground``) under it; NaN in a bag without ground readings.
    """
    position, sigma = track.at(times)
    g = series.grounds
    if len(g):
        height = position[:, 2] - np.interp(times, g[:, 0], g[:, 3])
        height_sigma = np.interp(times, g[:, 0], g[:, 6])
    else:
        height = height_sigma = np.full(len(times), np.nan)
    return TraceTable(
        np.asarray(numbers),
        times,
        line_at(survey_lines(series), times, position),
        position,
        sigma,
        height,
        height_sigma,
        series.fix_quality_at(times),
    )


#: χ²(2) at 95 %: an honest x-y σ puts 95 % of the traces' NEES under it
CHI2_2_95 = 5.991


def trace_accuracy(table: TraceTable, series: RunSeries) -> dict:
    """Return the traces against the simulator's truth (a simulated survey's bag has it).

    Position error (exported − true antenna position): horizontal and vertical RMS; the share
    of the traces whose x-y NEES lies inside its 95 % bound; the true antenna's cross-track
    distance from its line (RMS, largest); the sensed height above the ground against the true.
    """
    truth = np.column_stack(
        [np.interp(table.time, series.t, series.payload[:, i]) for i in range(3)]
    )
    truth[:, 2] -= 0.5 * float(series.plant_parameter("box_size")[2])
    error = table.position - truth
    nees = (error[:, 0] / table.sigma[:, 0]) ** 2 + (error[:, 1] / table.sigma[:, 1]) ** 2
    cross = np.full(len(table), np.nan)
    for line in survey_lines(series):
        on = table.line == line.number
        cross[on] = line.cross_track(truth[on, 0], truth[on, 1])
    on_line = np.isfinite(cross)
    true_height = np.interp(table.time, series.t, series.antenna_height())
    height_error = table.height - true_height
    return {
        "traces": int(len(table)),
        "horizontal_rms_m": float(np.sqrt(np.mean(error[:, 0] ** 2 + error[:, 1] ** 2))),
        "vertical_rms_m": float(np.sqrt(np.mean(error[:, 2] ** 2))),
        "xy_nees_inside_95_pct": float(100.0 * np.mean(nees < CHI2_2_95)),
        "cross_track_rms_m": float(np.sqrt(np.mean(cross[on_line] ** 2)))
        if on_line.any()
        else None,
        "cross_track_max_m": float(np.max(np.abs(cross[on_line]))) if on_line.any() else None,
        "height_above_ground_rms_error_m": float(np.sqrt(np.nanmean(height_error**2))),
        "true_height_above_ground_min_m": float(np.min(true_height)),
    }
