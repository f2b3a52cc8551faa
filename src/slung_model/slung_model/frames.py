"""The frames of the system (REP-103/105) and the fixed transforms between them, ROS-free.

``map`` is the world frame, ENU (x east, y north, z up). ``base_link`` is the drone's body frame,
FLU (x forward, y left, z up), at the drone's centre of mass where the cable is attached.
``lidar_link`` is the VLP-16's own frame (its spin axis is its z). The sensor is mounted at the
drone origin with its spin axis along the drone's x axis (thesis §4.1.1: the beams fan along x and
sweep the y-z plane), so a payload below is seen while its x offset stays within the ±15° fan.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

MAP_FRAME = "map"
BASE_FRAME = "base_link"
LIDAR_FRAME = "lidar_link"

#: Rotation lidar_link → base_link: the lidar's z (spin axis) is the body x axis, its x points
#: down (−z of the body), its y is the body y.
R_BASE_LIDAR = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])

#: Elevation between neighbouring VLP-16 rings [deg]: 16 rings at −15°, −13°, …, +15°.
RING_SPACING_DEG = 2.0
#: Where the lidar origin sits in base_link [m] unless a node is told otherwise.
LIDAR_MOUNT_OFFSET = (0.0, 0.0, 0.0)
#: The payload's frame in tf: its box centre, axes parallel to map's (a point mass has no
#: orientation of its own).
PAYLOAD_FRAME = "payload"
#: The unit quaternion (w, x, y, z) of ``R_BASE_LIDAR``: +90° about the body y axis.
Q_BASE_LIDAR = (math.sqrt(0.5), 0.0, math.sqrt(0.5), 0.0)


@dataclass(frozen=True)
class Transform:
    """``child`` in ``parent``: translation [m] and rotation (w, x, y, z), at ``stamp_ns``."""

    parent: str
    child: str
    stamp_ns: int
    translation: tuple[float, float, float]
    rotation: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)


def lidar_mount_transform(offset=LIDAR_MOUNT_OFFSET) -> Transform:
    """Return ``base_link → lidar_link``, the VLP-16 mount (static: stamp 0)."""
    return Transform(BASE_FRAME, LIDAR_FRAME, 0, tuple(float(v) for v in offset), Q_BASE_LIDAR)


def vehicle_transforms(
    stamp_ns: int, drone_position, drone_quaternion, payload_position
) -> list[Transform]:
    """Return ``map → base_link`` (the drone's pose) and ``map → payload`` at ``stamp_ns``."""
    return [
        Transform(
            MAP_FRAME,
            BASE_FRAME,
            stamp_ns,
            tuple(float(v) for v in drone_position),
            tuple(float(v) for v in drone_quaternion),
        ),
        Transform(MAP_FRAME, PAYLOAD_FRAME, stamp_ns, tuple(float(v) for v in payload_position)),
    ]
