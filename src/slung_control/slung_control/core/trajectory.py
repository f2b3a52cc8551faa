"""Setpoint schedules for scenarios, ROS-free: piecewise-constant steps in sim time."""

from __future__ import annotations

import bisect
from dataclasses import dataclass
import math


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
        return self.waypoints[max(0, bisect.bisect_right(self._times, t) - 1)]

    @classmethod
    def from_flat(cls, flat: list[float]) -> "StepTrajectory":
        """From [t0, x0, y0, z0, t1, x1, y1, z1, ...] (the node parameter's layout)."""
        if len(flat) % 4 or not flat:
            raise ValueError(
                f"parameter 'waypoints' must hold groups of 4 numbers (t x y z), got {len(flat)}"
            )
        return cls([Waypoint(*flat[i : i + 4]) for i in range(0, len(flat), 4)])
