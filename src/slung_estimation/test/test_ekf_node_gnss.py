"""The EKF node outdoors, in-process: bad GNSS fixes are counted and refused, never a crash.

A NaN fix, one out of the WGS-84 ranges, a covariance that is not positive definite, a fix from
the far side of the earth and a no-fix each go to their counter (what ``/diagnostics`` carries);
the good fixes after them still reach the filter, which publishes the drone's odometry.
"""

from __future__ import annotations

import math

from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.parameter import Parameter
from sensor_msgs.msg import Imu, NavSatFix, NavSatStatus

from slung_estimation.nodes.ekf import EkfNode
from slung_model.geodesy import Datum
from slung_model.parameters import default
from slung_ros.qos import DEEP_QOS, LOCKSTEP_QOS
from slung_ros.stamps import to_time_msg
from slung_ros.testing import RosHarness

MS = 1_000_000


@pytest.fixture
def ros():
    harness = RosHarness()
    yield harness
    harness.close()


def fix(stamp_ns: int, latitude: float, longitude: float, altitude: float, **fields) -> NavSatFix:
    msg = NavSatFix()
    msg.header.stamp = to_time_msg(stamp_ns)
    msg.latitude, msg.longitude, msg.altitude = latitude, longitude, altitude
    msg.status.status = fields.get("status", NavSatStatus.STATUS_GBAS_FIX)
    msg.position_covariance = fields.get("covariance", [1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 4e-4])
    msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
    return msg


def test_bad_fixes_are_counted_and_refused_and_good_ones_fly_on(ros):
    params = {"sensing": "outdoor", "lag": 0.0, "detection_timeout": 0.0}
    node = ros.add(
        EkfNode(
            context=ros.context,
            parameter_overrides=[Parameter(k, value=v) for k, v in params.items()],
        )
    )
    odometry: list[Odometry] = []
    ros.probe.create_subscription(Odometry, "/slung/odometry", odometry.append, LOCKSTEP_QOS)
    fixes = ros.probe.create_publisher(NavSatFix, "/slung/gnss/fix", DEEP_QOS)
    imus = ros.probe.create_publisher(Imu, "/slung/imu", DEEP_QOS)
    assert ros.wait_for_match(fixes) and ros.wait_for_match(imus)
    latitude, longitude, height = (
        float(v) for v in Datum(*default("datum")).to_geodetic(0, 0, 1.3)
    )
    bad = [
        fix(50 * MS, math.nan, longitude, height),
        fix(60 * MS, 123.0, longitude, height),
        fix(70 * MS, latitude, longitude, height, covariance=[-1.0] + [0.0] * 8),
        fix(80 * MS, -latitude, longitude - 180.0, height),  # the antipode
        fix(90 * MS, latitude, longitude, height, status=NavSatStatus.STATUS_NO_FIX),
    ]
    for msg in bad:
        fixes.publish(msg)
    for k in range(1, 400):
        sample = Imu()
        sample.header.stamp = to_time_msg(k * MS)
        sample.orientation.w = 1.0
        imus.publish(sample)
        if k % 100 == 0:
            fixes.publish(fix(k * MS, latitude, longitude, height))
    assert ros.spin_until(lambda: node.counters["gnss_fixes"] == len(bad) + 3), node.counters
    assert ros.spin_until(lambda: len(odometry) >= 2)
    c = node.counters
    assert (c["gnss_not_finite"], c["gnss_bad_covariance"], c["gnss_far"]) == (2, 1, 1)
    assert c["gnss_no_fix"] == 1
    last = odometry[-1].pose.pose.position
    np.testing.assert_allclose([last.x, last.y, last.z], [0.0, 0.0, 1.3], atol=0.05)
