"""``slung replay BAG``: the recorded sensor topics through the estimator core, offline (no DDS).

The bag's IMU, motor commands, drone poses and payload detections are fed, in log-time order, to
the same ``EstimatorFrontEnd`` the ``ekf`` node uses, with the node's parameters (defaults, then
``--set ekf.<name>=value``). A new bag holds every original topic except the old estimates, plus
the new ``slung/estimate`` and ``slung/payload/relative``; its summary compares them with the
recorded truth. A bag that cannot be read whole is read as far as it goes, with a warning.
"""

from __future__ import annotations

import pathlib
from typing import Any

from geometry_msgs.msg import PointStamped
from rclpy.serialization import serialize_message

from slung_estimation.core.config import EKF_PARAMETERS, front_end
from slung_estimation.core.estimator import EstimatorFrontEnd
from slung_estimation.messages import estimate_message
from slung_model.parameters import resolve_parameters

from .core.bagio import BagWriter, QosSpec, read_raw, typestore
from .core.topics import GRAPH_TOPICS

SENSOR_TYPES = (
    "sensor_msgs/msg/Imu",
    "slung_msgs/msg/MotorCommand",
    "geometry_msgs/msg/PoseStamped",
    "slung_msgs/msg/PayloadDetection",
)
REPLACED = ("/slung/estimate", "/slung/payload/relative")


def ekf_parameters(overrides: dict[str, Any]) -> dict[str, Any]:
    """Return the ekf node's parameter values: defaults, then checked ``overrides``."""
    return resolve_parameters(EKF_PARAMETERS, overrides, "ekf")


def replay(bag: pathlib.Path, out_bag: pathlib.Path, overrides: dict[str, Any]) -> dict[str, int]:
    """Run the estimator over ``bag`` and write ``out_bag``; returns message counts."""
    store = typestore()
    front = front_end(ekf_parameters(dict(overrides)))
    writer = BagWriter(out_bag)
    known = {t.name.lstrip("/"): t.qos for t in GRAPH_TOPICS}
    counts = {"in": 0, "estimates": 0}
    try:
        writer.add_topic("/slung/estimate", "slung_msgs/msg/SlungEstimate")
        writer.add_topic("/slung/payload/relative", "geometry_msgs/msg/PointStamped")
        for topic, msgtype, log_ns, raw in read_raw(bag):
            counts["in"] += 1
            if topic in REPLACED:
                continue
            if topic not in writer.counts:
                writer.add_topic(topic, msgtype, known.get(topic.lstrip("/"), QosSpec(depth=200)))
            writer.write(topic, log_ns, raw)
            if msgtype in SENSOR_TYPES and (
                msgtype != "geometry_msgs/msg/PoseStamped" or topic.endswith("mocap/pose")
            ):
                estimates = feed(front, msgtype, store.deserialize_cdr(raw, msgtype))
                counts["estimates"] += write_estimates(writer, front, estimates)
        counts["estimates"] += write_estimates(writer, front, front.flush())
    finally:
        writer.close()
    return counts


def feed(front: EstimatorFrontEnd, msgtype: str, m) -> list:
    """One decoded message into the front end, as the ekf node's callbacks do."""
    stamp = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
    if msgtype == "sensor_msgs/msg/Imu":
        q = m.orientation
        front.on_imu(stamp, (q.w, q.x, q.y, q.z))
    elif msgtype == "slung_msgs/msg/MotorCommand":
        front.on_motor(stamp, m.throttle)
    elif msgtype == "geometry_msgs/msg/PoseStamped":
        p = m.pose.position
        return front.on_pose(stamp, (p.x, p.y, p.z))
    elif msgtype == "slung_msgs/msg/PayloadDetection":
        c = m.centroid
        return front.on_detection(stamp, bool(m.valid), (c.x, c.y, c.z))
    return []


def write_estimates(writer: BagWriter, front: EstimatorFrontEnd, estimates) -> int:
    """Serialize estimates exactly as the node publishes them."""
    for e in estimates:
        msg = estimate_message(e, front.counter_source)
        writer.write("/slung/estimate", e.stamp_ns, serialize_message(msg))
        point = PointStamped()
        point.header = msg.header
        point.point.x, point.point.y, point.point.z = (
            msg.payload_relative.x,
            msg.payload_relative.y,
            msg.payload_relative.z,
        )
        writer.write("/slung/payload/relative", e.stamp_ns, serialize_message(point))
    return len(estimates)
