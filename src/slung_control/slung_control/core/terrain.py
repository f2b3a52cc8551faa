"""Terrain following: the antenna held at the setpoint's height above the sensed ground, ROS-free.

With ``height_reference: ground`` a setpoint's z is the antenna's (the payload box's bottom)
height above the ground, not a height in map. At step t the controller takes the newest ground
reading stamped ≤ t − ``estimate_delay`` (the EKF's ``slung/ground``: the ground's height under
the payload and its local slope) and flies the drone at

    z_d = h(x_d + r) + z_s + √(L² − |r|²) + b / 2

h the reading's local plane, evaluated where the payload hangs now: the drone's measured
(x_d, y_d) plus r, the payload's horizontal offset from the drone at the reading (the reading's
point is the payload's estimated x, y; the drone's position then is the controller's own, from
its history of the positions it flew on). The plane carries the slope on from the last scan;
the setpoint may lie ahead by the tracking lag. z_s is the setpoint's z, L the cable, b the
box's height: √(L² − |r|²) is how far below the drone a swung payload hangs on its taut cable.
In wind the payload hangs downwind at an angle (10-15° in 4 m/s): flown as if it hung straight,
the antenna rode L (1 − cos θ) high, 2-4 cm at L = 1.2 m, and over the ground upwind of it.
Before the first reading it holds the height it started at; a reading older than
``ground_timeout`` is still flown on (the plane, extrapolated) and counted stale.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, replace
import math


def hanging_drop(cable_length: float, box_size) -> float:
    """Return how far the drone is above the antenna with the payload hanging straight [m]."""
    return cable_length + 0.5 * box_size[2]


def swung_drop(hang: float, cable_length: float, offset) -> float:
    """Return ``hang`` less the rise of a payload ``offset`` (x, y) off the vertical [m].

    The taut cable's vertical extent is √(L² − |r|²); an offset beyond L (a bad reading) is
    taken as L, the cable horizontal.
    """
    r2 = min(offset[0] * offset[0] + offset[1] * offset[1], cable_length * cable_length)
    return hang - cable_length + math.sqrt(cable_length * cable_length - r2)


@dataclass(frozen=True)
class GroundPlane:
    """One ground reading as the controller keeps it: where, how high, which slope."""

    stamp_ns: int
    x: float
    y: float
    height: float
    slope: tuple[float, float]
    offset: tuple[float, float] = (0.0, 0.0)  # the payload − the drone, horizontal, then [m]

    def height_at(self, x: float, y: float) -> float:
        """Return the local plane's height at (x, y) [m]."""
        return self.height + self.slope[0] * (x - self.x) + self.slope[1] * (y - self.y)


class TerrainFollowing:
    """The drone's height setpoint from the antenna's height above the newest usable ground."""

    def __init__(
        self, hang: float, cable_length: float, delay: float, timeout: float, keep: int = 64
    ):
        self.hang = hang  # drone above the antenna, hanging straight [m]
        self.cable_length = cable_length
        self._delay_ns = int(round(delay * 1e9))
        self._timeout_ns = int(round(timeout * 1e9))
        self._keep = keep
        self._stamps: list[int] = []
        self._planes: list[GroundPlane] = []
        self._flown_stamps: list[int] = []  # the drone's (x, y) at each step: the offsets' base
        self._flown: list[tuple[float, float]] = []
        self.counters = {"ground_readings": 0, "steps_without_ground": 0, "stale_ground_steps": 0}

    def on_ground(self, plane: GroundPlane) -> None:
        """Keep a reading (in stamp order; the oldest are forgotten).

        Its point is the payload's estimated (x, y); the payload's offset from the drone is
        taken against the drone's position the newest step at or before the reading flew on
        (none: hanging straight).
        """
        at = bisect.bisect_right(self._flown_stamps, plane.stamp_ns) - 1
        if at >= 0:
            drone_x, drone_y = self._flown[at]
            plane = replace(plane, offset=(plane.x - drone_x, plane.y - drone_y))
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
        self._remember(stamp_ns, drone_xy)
        x, y, antenna = setpoint
        index = bisect.bisect_right(self._stamps, stamp_ns - self._delay_ns) - 1
        if index < 0:
            self.counters["steps_without_ground"] += 1
            return x, y, hold_z
        plane = self._planes[index]
        if stamp_ns - plane.stamp_ns > self._timeout_ns:
            self.counters["stale_ground_steps"] += 1
        under_x, under_y = drone_xy[0] + plane.offset[0], drone_xy[1] + plane.offset[1]
        drop = swung_drop(self.hang, self.cable_length, plane.offset)
        return x, y, plane.height_at(under_x, under_y) + antenna + drop

    def _remember(self, stamp_ns: int, drone_xy) -> None:
        """Keep the drone's (x, y) of this step for ``delay`` and a second (for the offsets)."""
        if self._flown_stamps and stamp_ns <= self._flown_stamps[-1]:
            return  # a step answered again
        self._flown_stamps.append(stamp_ns)
        self._flown.append((float(drone_xy[0]), float(drone_xy[1])))
        horizon = stamp_ns - self._delay_ns - FLOWN_MEMORY_NS
        if self._flown_stamps[0] < horizon - FLOWN_MEMORY_NS:  # trim now and then, not each step
            cut = bisect.bisect_left(self._flown_stamps, horizon)
            del self._flown_stamps[:cut], self._flown[:cut]


#: How long beyond ``estimate_delay`` the drone's positions are kept for a reading's offset [ns].
FLOWN_MEMORY_NS = 1_000_000_000
