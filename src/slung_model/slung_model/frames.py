"""The frames of the system (REP-103/105) and the fixed transforms between them, ROS-free.

``map`` is the world frame, ENU (x east, y north, z up). ``base_link`` is the drone's body frame,
FLU (x forward, y left, z up), at the drone's centre of mass where the cable is attached.
``lidar_link`` is the VLP-16's own frame (its spin axis is its z). The sensor is mounted at the
drone origin with its spin axis along the drone's x axis (thesis §4.1.1: the beams fan along x and
sweep the y-z plane), so a payload below is seen while its x offset stays within the ±15° fan.
"""

from __future__ import annotations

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
