"""The ground in map from a tilted drone's base_link fit, against the plane it was taken from.

Facts checked: a plane z = h₀ + g·(x, y) seen from a drone rolled and pitched by 8° and 5°
comes back as the same plane, its height under the payload and the antenna's height above it
those of the geometry; the drone's height uncertainty moves the ground's σ, not the antenna's.
"""

from __future__ import annotations

import numpy as np
import pytest

from slung_estimation.core.ground import GroundObservation, ground_reading
from slung_model.rotations import quaternion_from_rpy, rotation_matrix

SLOPE = np.array([0.1, -0.04])
H0 = 0.3
BOX = 0.15


def plane(x, y):
    return H0 + SLOPE[0] * x + SLOPE[1] * y


def observed(drone, rotation, foot_xy):
    """Return the base_link ground observation a perfect fit of the plane gives at ``foot_xy``."""
    point = np.array([foot_xy[0], foot_xy[1], plane(*foot_xy)])
    n = np.array([-SLOPE[0], -SLOPE[1], 1.0])
    n /= np.linalg.norm(n)
    return GroundObservation(rotation.T @ (point - drone), rotation.T @ n, 0.002, 500)


def reading(drone_z_var=0.0):
    rotation = rotation_matrix(quaternion_from_rpy(np.radians(8.0), np.radians(5.0), 0.3))
    drone = np.array([2.0, 1.0, 2.0])
    relative = np.array([0.05, -0.03, -np.sqrt(1.0 - 0.05**2 - 0.03**2)])
    payload = drone + relative
    covariance = np.diag([1e-4, 1e-4, 1e-6])
    return (
        ground_reading(
            7,
            drone,
            drone_z_var,
            payload[:2],
            covariance[:2, :2],
            relative,
            covariance,
            rotation,
            observed(drone, rotation, payload[:2] + [0.2, -0.1]),
            BOX,
        ),
        payload,
    )


def test_the_plane_comes_back_in_map_with_its_height_under_the_payload():
    r, payload = reading()
    assert r.point == pytest.approx([payload[0], payload[1], plane(*payload[:2])], abs=1e-12)
    assert r.slope == pytest.approx(tuple(SLOPE), abs=1e-12)
    assert r.antenna_height == pytest.approx(payload[2] - BOX / 2 - plane(*payload[:2]), abs=1e-12)
    assert r.height_at(3.0, 0.0) == pytest.approx(plane(3.0, 0.0), abs=1e-12)


def test_the_drones_height_uncertainty_widens_the_ground_not_the_antenna_height():
    sure, _ = reading(0.0)
    unsure, _ = reading(0.01**2)
    assert unsure.height_sigma**2 == pytest.approx(sure.height_sigma**2 + 1e-4, rel=1e-9)
    assert unsure.antenna_height_sigma == sure.antenna_height_sigma
    slope_term = SLOPE @ np.diag([1e-4, 1e-4]) @ SLOPE
    assert sure.antenna_height_sigma**2 == pytest.approx(0.002**2 + 1e-6 + slope_term, rel=1e-9)


def test_the_front_end_composes_each_scans_ground_found_or_not_with_its_estimate():
    """A valid detection's ground takes the estimate at its stamp, a lost one's the next."""
    from slung_estimation.core.front_end import EstimatorFrontEnd
    from slung_estimation.core.settings import EstimatorConfig
    from slung_model.dynamics import SlungParams
    from slung_model.parameters import default

    params = SlungParams()
    hover = (params.drone_mass + params.payload_mass) * params.gravity / (4 * EstimatorConfig.kf)
    front = EstimatorFrontEnd(EstimatorConfig())
    level = GroundObservation(np.array([0.0, 0.0, -1.8]), np.array([0.0, 0.0, 1.0]), 0.002, 400)
    estimates = []
    for k in range(1500):
        t = k * 1_000_000
        estimates += front.on_imu(t, (1.0, 0.0, 0.0, 0.0))
        estimates += front.on_motor(t, np.full(4, hover))
        if k % 10 == 0:
            estimates += front.on_pose(t, (0.0, 0.0, 2.0))
        if k % 100 == 55:  # scans at 55, 155, ... ms; the one at 555 ms lost the payload
            valid = k != 555
            estimates += front.on_detection(t, valid, (0.0, 0.0, -1.0), t - 50_000_000, level)
    estimates += front.flush()
    readings = front.take_ground_readings()
    assert [r.stamp_ns // 1_000_000 for r in readings] == list(range(55, 1500, 100))
    assert all(r.point[2] == pytest.approx(0.2, abs=1e-3) for r in readings)  # 2.0 − 1.8 m
    lost = readings[5]  # at 555 ms: composed with the pose estimate after it
    stamps = [e.stamp_ns for e in estimates]
    assert 555_000_000 not in stamps  # no estimate at the lost scan: the next one composed it
    box = default("box_size")[2]
    assert lost.antenna_height == pytest.approx(
        2.0 - params.cable_length - box / 2 - 0.2, abs=1e-3
    )
    assert front.counters["ground_readings"] == 15 and front.counters["ground_unmatched"] == 0
