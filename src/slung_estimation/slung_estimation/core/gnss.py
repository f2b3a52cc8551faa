"""A GNSS fix (``sensor_msgs/NavSatFix``'s fields) → a drone position in ``map``, or why not.

ROS-free. ``map`` is ENU at the scenario's datum, as robot_localization's ``navsat_transform_node``
makes it (``slung_model.geodesy``); the fix's covariance is ENU too (NavSatFix's convention) and
becomes the position measurement's R. Before the EKF's own innovation gate (which refuses a jump
the drone could not have made), a fix is refused here when it cannot be a measurement at all:
no fix, a value that is not finite or out of the WGS-84 ranges, a covariance unknown or not
positive definite, a position farther from the datum than ``max_range`` (a receiver's fix from
the far side of the earth, a wrong datum).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from slung_model.geodesy import Datum

#: NavSatStatus.STATUS_NO_FIX and NavSatFix.COVARIANCE_TYPE_UNKNOWN (sensor_msgs).
STATUS_NO_FIX = -1
COVARIANCE_TYPE_UNKNOWN = 0

#: Why a fix was refused: the counters' names, one per reason.
REFUSALS = ("gnss_no_fix", "gnss_not_finite", "gnss_bad_covariance", "gnss_far")


@dataclass(frozen=True)
class GnssPosition:
    """A fix in map: stamp [ns], position [m] and its covariance (3, 3) [m²]."""

    stamp_ns: int
    position: np.ndarray
    covariance: np.ndarray


@dataclass(frozen=True)
class GnssRefusal:
    """A fix that is no measurement: which of ``REFUSALS``, and a line saying why."""

    reason: str
    detail: str


class GnssGate:
    """Fixes → positions in map at ``datum``; farther than ``max_range`` [m] is refused."""

    def __init__(self, datum: Datum, max_range: float):
        self.datum = datum
        self.max_range = max_range

    def position(
        self,
        stamp_ns: int,
        latitude: float,
        longitude: float,
        altitude: float,
        status: int,
        covariance,
        covariance_type: int,
    ) -> GnssPosition | GnssRefusal:
        """Return the fix as a position in map, or the ``GnssRefusal`` that says why not."""
        if status <= STATUS_NO_FIX:
            return GnssRefusal("gnss_no_fix", "the receiver has no fix")
        if not all(math.isfinite(v) for v in (latitude, longitude, altitude)):
            return GnssRefusal("gnss_not_finite", "latitude, longitude or altitude not finite")
        if not (abs(latitude) <= 90.0 and abs(longitude) <= 180.0):
            return GnssRefusal(
                "gnss_not_finite", f"latitude {latitude} or longitude {longitude} out of range"
            )
        refused = _covariance_refusal(covariance, covariance_type)
        if isinstance(refused, GnssRefusal):
            return refused
        east, north, up = self.datum.to_map(latitude, longitude, altitude)
        position = np.array([float(east), float(north), float(up)])
        distance = float(np.linalg.norm(position))
        if not distance <= self.max_range:
            return GnssRefusal(
                "gnss_far",
                f"the fix lies {distance:.0f} m from the datum "
                f"(gnss_max_range {self.max_range} m)",
            )
        return GnssPosition(stamp_ns, position, refused)


def _covariance_refusal(covariance, covariance_type: int) -> np.ndarray | GnssRefusal:
    """Return the fix's covariance (3, 3), or the refusal of one that is no covariance."""
    if covariance_type == COVARIANCE_TYPE_UNKNOWN:
        return GnssRefusal("gnss_bad_covariance", "the fix's covariance is unknown")
    matrix = np.asarray(covariance, dtype=float).reshape(3, 3)
    if not np.all(np.isfinite(matrix)):
        return GnssRefusal("gnss_bad_covariance", "the fix's covariance is not finite")
    matrix = 0.5 * (matrix + matrix.T)
    if np.linalg.eigvalsh(matrix)[0] <= 0.0:
        return GnssRefusal("gnss_bad_covariance", "the fix's covariance is not positive definite")
    return matrix
