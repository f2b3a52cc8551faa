"""vlp16 and tracker nodes in-process: states in, a driver-layout cloud and a detection out."""

from __future__ import annotations

import math

import pytest
from rclpy.parameter import Parameter
from sensor_msgs.msg import PointCloud2, PointField

from slung_lidar.nodes.tracker import TrackerNode
from slung_lidar.nodes.vlp16 import Vlp16Node
from slung_model.parameters import ParameterRangeError
from slung_msgs.msg import PayloadDetection, SlungState
from slung_ros.qos import LOCKSTEP_QOS
from slung_ros.stamps import to_time_msg
from slung_ros.testing import RosHarness


@pytest.fixture
def ros():
    harness = RosHarness()
    yield harness
    harness.close()


def state(t_ns: int, payload_y: float = 0.2) -> SlungState:
    msg = SlungState()
    msg.header.stamp = to_time_msg(t_ns)
    msg.drone_position.z = 2.0
    msg.drone_orientation.w = 1.0
    msg.payload_position.y = payload_y
    msg.payload_position.z = 2.0 - math.sqrt(1.0 - payload_y**2)
    return msg


def test_state_stream_gives_clouds_and_detections(ros):
    vlp = ros.add(Vlp16Node(context=ros.context))
    trk = ros.add(TrackerNode(context=ros.context))
    clouds, detections = [], []
    ros.probe.create_subscription(PointCloud2, "/slung/lidar/points", clouds.append, LOCKSTEP_QOS)
    ros.probe.create_subscription(
        PayloadDetection, "/slung/payload/detection", detections.append, LOCKSTEP_QOS
    )
    pub = ros.probe.create_publisher(SlungState, "/slung/state", LOCKSTEP_QOS)
    assert ros.wait_for_match(pub)
    for k in range(25):  # 0.24 s of 100 Hz states: two whole revolutions
        pub.publish(state(k * 10_000_000))
    assert ros.spin_until(lambda: len(detections) >= 2, 10.0)
    cloud = clouds[0]
    assert cloud.point_step == 22 and cloud.header.frame_id == "lidar_link" and cloud.height == 1
    assert [(f.name, f.offset, f.datatype) for f in cloud.fields] == [
        ("x", 0, PointField.FLOAT32),
        ("y", 4, PointField.FLOAT32),
        ("z", 8, PointField.FLOAT32),
        ("intensity", 12, PointField.FLOAT32),
        ("ring", 16, PointField.UINT16),
        ("time", 18, PointField.FLOAT32),
    ]
    d = detections[0]
    assert d.valid and d.header.frame_id == "base_link"
    assert [d.centroid.x, d.centroid.y, d.centroid.z] == pytest.approx(
        [0.0, 0.2, -math.sqrt(1 - 0.04)], abs=0.01
    )
    assert 0 < d.header.stamp.nanosec < 100_000_000  # stamped within the first sweep
    assert vlp.counters["scans"] >= 2 and trk.counters["valid"] >= 2


def test_malformed_cloud_gives_an_invalid_detection_not_a_crash(ros):
    trk = ros.add(TrackerNode(context=ros.context))
    detections = []
    ros.probe.create_subscription(
        PayloadDetection, "/slung/payload/detection", detections.append, LOCKSTEP_QOS
    )
    pub = ros.probe.create_publisher(PointCloud2, "/slung/lidar/points", LOCKSTEP_QOS)
    assert ros.wait_for_match(pub)
    bad = PointCloud2(
        height=1,
        width=3,
        point_step=12,
        row_step=36,
        data=bytes(30),
        fields=[
            PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
            for i, n in enumerate("xyz")
        ],
    )
    pub.publish(bad)
    no_z = PointCloud2(
        height=1,
        width=1,
        point_step=8,
        row_step=8,
        data=bytes(8),
        fields=[
            PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
            for i, n in enumerate("xy")
        ],
    )
    pub.publish(no_z)
    assert ros.spin_until(lambda: len(detections) == 2)
    assert all(
        not d.valid and d.status == PayloadDetection.STATUS_MALFORMED_CLOUD for d in detections
    )
    assert "no z" in detections[1].detail and trk.counters["malformed"] == 2


def test_nan_state_is_rejected_by_the_vlp16(ros):
    vlp = ros.add(Vlp16Node(context=ros.context))
    pub = ros.probe.create_publisher(SlungState, "/slung/state", LOCKSTEP_QOS)
    assert ros.wait_for_match(pub)
    bad = state(0)
    bad.payload_position.x = float("nan")
    pub.publish(bad)
    assert ros.spin_until(lambda: vlp.counters["rejected_states"] == 1)


def test_out_of_range_parameters_are_named(ros):
    with pytest.raises(ParameterRangeError, match="rpm"):
        Vlp16Node(context=ros.context, parameter_overrides=[Parameter("rpm", value=100.0)])
    with pytest.raises(ParameterRangeError, match="clusters"):
        TrackerNode(context=ros.context, parameter_overrides=[Parameter("clusters", value=1)])
