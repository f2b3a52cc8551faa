"""Setpoint schedules for scenarios, ROS-free: piecewise-constant steps in sim time."""

from __future__ import annotations

import bisect
from dataclasses import dataclass
import math

import numpy as np


@dataclass(frozen=True)
class Waypoint:
    """Setpoint (x, y, z) in map [m] and yaw [rad] that holds from ``time`` [s] on."""

    time: float
    x: float
    y: float
    z: float
    yaw: float = 0.0


class StepTrajectory:
    """The setpoint that holds at time t: the last waypoint whose time is ≤ t."""

    def __init__(self, waypoints: list[Waypoint]):
        if not waypoints:
            raise ValueError("parameter 'waypoints' needs at least one waypoint")
        ordered = sorted(waypoints, key=lambda w: w.time)
        for w in ordered:
            if not all(math.isfinite(v) for v in (w.time, w.x, w.y, w.z, w.yaw)):
                raise ValueError(f"parameter 'waypoints' has a non-finite entry {w}")
        if ordered[0].time > 0.0:
            ordered.insert(
                0, Waypoint(0.0, ordered[0].x, ordered[0].y, ordered[0].z, ordered[0].yaw)
            )
        self.waypoints = ordered
        self._times = [w.time for w in ordered]

    def at(self, t: float) -> Waypoint:
        """Setpoint at sim time ``t`` [s]."""
        return self.waypoints[self.index_at(t)]

    def index_at(self, t: float) -> int:
        """Index of the waypoint that holds at sim time ``t`` [s]."""
        return max(0, bisect.bisect_right(self._times, t) - 1)

    def shortest_gap(self) -> float | None:
        """Return the shortest time between two waypoints [s] (None for a single one)."""
        gaps = [b - a for a, b in zip(self._times, self._times[1:]) if b > a]
        return min(gaps) if gaps else None

    @classmethod
    def from_flat(cls, flat: list[float]) -> "StepTrajectory":
        """From [t0, x0, y0, z0, t1, x1, y1, z1, ...] (the node parameter's layout)."""
        if len(flat) % 4 or not flat:
            raise ValueError(
                f"parameter 'waypoints' must hold groups of 4 numbers (t x y z), got {len(flat)}"
            )
        return cls([Waypoint(*flat[i : i + 4]) for i in range(0, len(flat), 4)])


LINE_FIELDS = 7  # t_on t_off number x0 y0 x1 y1


@dataclass(frozen=True)
class SurveyLine:
    """One survey line: flown from ``t_on`` to ``t_off`` [s], from (x0, y0) to (x1, y1) [m]."""

    t_on: float
    t_off: float
    number: int
    start: tuple[float, float]
    end: tuple[float, float]

    @property
    def length(self) -> float:
        """Return the line's length [m]."""
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])

    def cross_track(self, x, y):
        """Return the signed distance of (x, y) from the line (left of its direction +) [m]."""
        dx, dy = self.end[0] - self.start[0], self.end[1] - self.start[1]
        return ((x - self.start[0]) * -dy + (y - self.start[1]) * dx) / self.length

    def along_track(self, x, y):
        """Return how far (x, y) lies along the line from its start (projected) [m]."""
        dx, dy = self.end[0] - self.start[0], self.end[1] - self.start[1]
        return ((x - self.start[0]) * dx + (y - self.start[1]) * dy) / self.length


def survey_lines_from_flat(flat: list[float]) -> list[SurveyLine]:
    """Return the lines of ``survey_lines`` (groups of 7; number −1 is no line)."""
    if len(flat) % LINE_FIELDS:
        raise ValueError(
            f"parameter 'survey_lines' must hold groups of {LINE_FIELDS} numbers "
            f"(t_on t_off number x0 y0 x1 y1), got {len(flat)}"
        )
    lines = []
    for i in range(0, len(flat), LINE_FIELDS):
        t_on, t_off, number, x0, y0, x1, y1 = (float(v) for v in flat[i : i + LINE_FIELDS])
        if number < 0:
            continue
        if not (t_off >= t_on and math.hypot(x1 - x0, y1 - y0) > 0.0):
            raise ValueError(
                f"parameter 'survey_lines': line {number:g} needs t_off >= t_on and two ends"
            )
        lines.append(SurveyLine(t_on, t_off, int(number), (x0, y0), (x1, y1)))
    return lines


def line_at(lines: list[SurveyLine], t: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Return the number of the line the antenna is on at each time (−1: none).

    On line k: from its first setpoint on it until the next line's (the antenna lags the
    setpoints), with the antenna between the line's ends along it and nearer to it than half
    the spacing to the other lines (1 m without any).
    """
    numbers = np.full(len(t), -1)
    for k, line in enumerate(lines):
        until = lines[k + 1].t_on if k + 1 < len(lines) else np.inf
        others = [abs(line.cross_track(*o.start)) for o in lines if o is not line]
        reach = 0.5 * min(others) if others else 1.0
        along = line.along_track(xy[:, 0], xy[:, 1])
        near = np.abs(line.cross_track(xy[:, 0], xy[:, 1])) < reach
        inside = (along >= 0.0) & (along <= line.length)
        numbers[(t >= line.t_on) & (t < until) & inside & near] = line.number
    return numbers
