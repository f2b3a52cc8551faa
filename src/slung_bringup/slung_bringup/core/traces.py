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

from slung_control.core.trajectory import SurveyLine, survey_lines_from_flat
from slung_estimation.core.estimator import payload_relative_covariance

from .series import RunSeries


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


def line_at(lines: list[SurveyLine], t: np.ndarray) -> np.ndarray:
    """Return the number of the line flown at each time (−1: none)."""
    numbers = np.full(len(t), -1)
    for line in lines:
        numbers[(t >= line.t_on) & (t <= line.t_off)] = line.number
    return numbers


def trace_times(
    track: AntennaTrack,
    lines: list[SurveyLine],
    rate: float | None = None,
    distance: float | None = None,
    everywhere: bool = False,
) -> np.ndarray:
    """Return the instants a GPR unit triggers: every 1/``rate`` s or ``distance`` m of track.

    Within the lines' time (from the first on to the last off) or, with ``everywhere`` or no
    lines, the whole track; then only the traces on a line unless ``everywhere``.
    """
    if (rate is None) == (distance is None):
        raise ValueError("give the trace trigger once: a rate or a distance")
    start, end = track.t[0], track.t[-1]
    if lines and not everywhere:
        start, end = (
            max(start, min(line.t_on for line in lines)),
            min(end, max(line.t_off for line in lines)),
        )
    if rate is not None:
        if not rate > 0.0:
            raise ValueError(f"trace rate must be > 0, got {rate}")
        times = np.arange(start, end + 1e-9, 1.0 / rate)
    else:
        if not distance > 0.0:
            raise ValueError(f"trace distance must be > 0, got {distance}")
        inside = (track.t >= start) & (track.t <= end)
        t, xy = track.t[inside], track.position[inside, :2]
        travelled = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
        marks = np.arange(0.0, travelled[-1] + 1e-12, distance)
        times = np.interp(marks, travelled, t)
    if lines and not everywhere:
        times = times[line_at(lines, times) >= 0]
    return times


def trace_table(
    series: RunSeries,
    rate: float | None = None,
    distance: float | None = None,
    everywhere: bool = False,
) -> TraceTable:
    """Return the bag's traces (module docstring)."""
    track = antenna_track(series)
    lines = survey_lines(series)
    times = trace_times(track, lines, rate, distance, everywhere)
    position, sigma = track.at(times)
    g = series.grounds
    if len(g):
        height = np.interp(times, g[:, 0], g[:, 5])
        height_sigma = np.interp(times, g[:, 0], g[:, 6])
    else:
        height = height_sigma = np.full(len(times), np.nan)
    return TraceTable(
        np.arange(1, len(times) + 1),
        times,
        line_at(lines, times),
        position,
        sigma,
        height,
        height_sigma,
    )
