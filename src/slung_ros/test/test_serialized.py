"""FixedLayout against rclpy's own serialization (the peer: rosidl's C conversion and CDR)."""

from __future__ import annotations

from geometry_msgs.msg import WrenchStamped
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Imu

from slung_msgs.msg import MotorCommand
from slung_ros.serialized import IMU_FIELDS, MOTOR_FIELDS, WRENCH_FIELDS, FixedLayout


def imu_template(frame_id: str = "base_link") -> Imu:
    imu = Imu()
    imu.header.frame_id = frame_id
    imu.orientation_covariance = [1e-6 * k for k in range(9)]
    return imu


def test_encoded_bytes_are_what_rclpy_serializes_for_the_same_message():
    rng = np.random.default_rng(3)
    layout = FixedLayout(imu_template(), IMU_FIELDS)
    for _ in range(20):
        stamp = int(rng.integers(0, 10**12))
        values = rng.normal(size=10).tolist()
        message = imu_template()
        message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp, 10**9)
        o, w, a = message.orientation, message.angular_velocity, message.linear_acceleration
        o.w, o.x, o.y, o.z, w.x, w.y, w.z, a.x, a.y, a.z = values
        assert layout.encode(stamp, *values) == serialize_message(message)
        assert layout.read(serialize_message(message)) == [stamp, *values]


def test_arrays_and_bools_round_trip_through_rclpy():
    command = MotorCommand()
    command.header.frame_id = "base_link"
    layout = FixedLayout(command, MOTOR_FIELDS)
    data = layout.encode(5_000_000_123, [0.1, 0.2, 0.3, 0.4], True)
    back = deserialize_message(data, MotorCommand)
    assert back.header.stamp.sec == 5 and back.header.stamp.nanosec == 123
    assert list(back.throttle) == [0.1, 0.2, 0.3, 0.4] and back.saturated is True
    # across processes DDS pads the 61 bytes to 64: still the fast path, the same fields
    padded = data + bytes(3)
    assert deserialize_message(padded, MotorCommand).saturated is True
    assert layout.read(padded) == [5_000_000_123, [0.1, 0.2, 0.3, 0.4], True]
    assert layout.slow_reads == 0


def test_another_frame_id_is_read_through_rclpy_and_garbage_is_refused():
    layout = FixedLayout(WrenchStamped(), WRENCH_FIELDS)
    other = WrenchStamped()
    other.header.frame_id = "a_much_longer_frame_name"
    other.header.stamp.sec = 2
    other.wrench.force.z, other.wrench.torque.y = 9.5, -0.25
    assert layout.read(serialize_message(other)) == [2_000_000_000, 9.5, 0.0, -0.25, 0.0]
    assert layout.slow_reads == 1
    with pytest.raises(ValueError):
        layout.read(b"\x00\x01\x00\x00\x07")
