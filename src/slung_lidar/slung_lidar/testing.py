"""Scene builders shared by the LiDAR tests and the benchmark (not used by the nodes)."""

from __future__ import annotations

import numpy as np

from slung_lidar.core import cloud, vlp16

PATTERN = vlp16.scan_pattern(600.0)


def static_trajectory(drone, payload, columns=None, rotation=None):
    c = len(PATTERN.column_time) if columns is None else columns
    r = np.eye(3) if rotation is None else rotation
    return vlp16.ScanTrajectory(
        np.tile(np.asarray(drone, float), (c, 1)),
        np.tile(r, (c, 1, 1)),
        np.tile(np.asarray(payload, float), (c, 1)),
    )


def hanging(drone_z=2.5, length=1.0, offset=(0.0, 0.0)):
    drone = np.array([0.0, 0.0, drone_z])
    h = np.sqrt(length**2 - offset[0] ** 2 - offset[1] ** 2)
    return drone, drone + np.array([offset[0], offset[1], -h])


def as_cloud(scan: vlp16.Scan) -> np.ndarray:
    data = cloud.pack(scan.points, scan.intensity, scan.ring, scan.time)
    return cloud.unpack(data, [cloud.FieldSpec(*f) for f in cloud.FIELDS], 22, len(scan.points), 1)
