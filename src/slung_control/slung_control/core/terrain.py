"""Terrain following: the antenna held at the setpoint's height above the sensed ground, ROS-free.

With ``height_reference: ground`` a setpoint's z is the antenna's (the payload box's bottom)
height above the ground, not a height in map. At step t the controller takes the newest ground
reading stamped ≤ t − ``estimate_delay`` (the EKF's ``slung/ground``: the ground's height under
the payload and its local slope) and flies the drone at

    z_d = h(x_d, y_d) + z_s + L + b / 2

h the reading's local plane at the drone's measured (x_d, y_d) (where the payload hangs, the
plane carrying the slope on from the last scan; the setpoint may lie ahead by the tracking
lag), z_s the setpoint's z, L the cable, b the box's height: the payload hanging straight
below. Before the first reading it holds the height it started at; a reading older
than ``ground_timeout`` is still flown on (the plane, extrapolated) and counted stale.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass


def hanging_drop(cable_length: float, box_size) -> float:
    """Return how far the drone is above the antenna with the payload hanging straight [m]."""
    return cable_length + 0.5 * box_size[2]


@dataclass(frozen=True)
class GroundPlane:
    """One ground reading as the controller keeps it: where, how high, which slope."""

    stamp_ns: int
    x: float
    y: float
    height: float
    slope: tuple[float, float]

    def height_at(self, x: float, y: float) -> float:
        """Return the local plane's height at (x, y) [m]."""
        return self.height + self.slope[0] * (x - self.x) + self.slope[1] * (y - self.y)


class TerrainFollowing:
    """The drone's height setpoint from the antenna's height above the newest usable ground."""

    def __init__(self, hang: float, delay: float, timeout: float, keep: int = 64):
        self.hang = hang  # drone above the antenna, hanging straight [m]
        self._delay_ns = int(round(delay * 1e9))
        self._timeout_ns = int(round(timeout * 1e9))
        self._keep = keep
        self._stamps: list[int] = []
        self._planes: list[GroundPlane] = []
        self.counters = {"ground_readings": 0, "steps_without_ground": 0, "stale_ground_steps": 0}

    def on_ground(self, plane: GroundPlane) -> None:
        """Keep a reading (in stamp order; the oldest are forgotten)."""
        index = bisect.bisect_right(self._stamps, plane.stamp_ns)
        self._stamps.insert(index, plane.stamp_ns)
        self._planes.insert(index, plane)
        if len(self._stamps) > 2 * self._keep:
            del self._stamps[: self._keep], self._planes[: self._keep]
        self.counters["ground_readings"] += 1

    def setpoint(
        self, stamp_ns: int, setpoint: tuple[float, float, float], drone_xy, hold_z: float
    ) -> tuple[float, float, float]:
        """Return the drone's setpoint in map for an antenna setpoint at step ``stamp_ns``."""
        x, y, antenna = setpoint
        index = bisect.bisect_right(self._stamps, stamp_ns - self._delay_ns) - 1
        if index < 0:
            self.counters["steps_without_ground"] += 1
            return x, y, hold_z
        plane = self._planes[index]
        if stamp_ns - plane.stamp_ns > self._timeout_ns:
            self.counters["stale_ground_steps"] += 1
        return x, y, plane.height_at(drone_xy[0], drone_xy[1]) + antenna + self.hang
