"""``slung_lidar tracker``: the k-means payload tracker of thesis §4.1.2 on each VLP-16 scan.

Subscribes ``slung/lidar/points`` and publishes ``slung/payload/detection`` (PayloadDetection,
frame base_link, stamped at the mean firing time of the payload returns). A malformed cloud,
NaN points, too few payload points, a payload in the blind zone or out of the beam fan give
``valid=false`` with a status and a counter, never a crash and never a made-up centroid.
"""
from __future__ import annotations

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2
from slung_msgs.msg import PayloadDetection

from slung_sim.nodes.common import (Diagnostics, physical, ParameterRangeError, ParamSpec, declare_parameters,
                                    from_time_msg, run_node, stream_qos, to_time_msg)

from ..core import cloud
from ..core.tracker import STATUS_MALFORMED, STATUS_OK, Detection, PayloadTracker, TrackerConfig

TRACKER_PARAMETERS = (
    *physical("cable_length"),
    ParamSpec("box_size", [0.2, 0.2, 0.15], "payload box size x, y, z [m]", 0.01, 5.0, 3),
    ParamSpec("min_points", 10, "fewest payload returns for a valid detection", 3, 100000),
    ParamSpec("clusters", 2, "k of k-means (>= 2)", 2, 10),
    ParamSpec("ground_margin", 0.1, "with a mounting offset: returns beyond L + offset + half diagonal + this are ground [m]", 0.0, 10.0),
    ParamSpec("cable_margin", 0.05, "returns nearer than the top face less this are cable [m]", 0.0, 10.0),
    ParamSpec("surface_bias_correction", True, "move the centroid of the seen top face back to the box centre"),
    ParamSpec("mount_offset", [0.0, 0.0, 0.0], "lidar origin in base_link [m]", -1.0, 1.0, 3),
    ParamSpec("min_range", 0.5, "the sensor's blind zone [m]", 0.0, 10.0),
    ParamSpec("range_noise", 0.015, "the sensor's range noise 1 sigma [m]", 0.0, 1.0),
    ParamSpec("rpm", 600.0, "the sensor's head speed [rpm]", 300.0, 1200.0),
    ParamSpec("seed", 2, "seed of k-means' initialization", 0, 2**31 - 1),
    ParamSpec("lockstep", True, "reliable, deep queues (lockstep) instead of sensor-data QoS"),
)


class TrackerNode(Node):
    """PointCloud2 → ``PayloadTracker`` → PayloadDetection."""

    NODE_NAME = "tracker"

    def __init__(self, **node_kwargs):
        super().__init__(self.NODE_NAME, **node_kwargs)
        p = declare_parameters(self, TRACKER_PARAMETERS)
        config = TrackerConfig(p["cable_length"], tuple(p["box_size"]), p["min_points"], p["clusters"],
                               p["ground_margin"], p["cable_margin"], p["surface_bias_correction"],
                               tuple(p["mount_offset"]), p["min_range"], p["range_noise"], p["rpm"], p["seed"])
        try:
            self.tracker = PayloadTracker(config)
        except ValueError as exc:
            raise ParameterRangeError(str(exc)) from exc
        self.counters = {"frames": 0, "valid": 0, "invalid": 0, "malformed": 0, "non_finite_points": 0}
        self._pub = self.create_publisher(PayloadDetection, "slung/payload/detection", stream_qos(True))
        self._diag = Diagnostics(self)
        self.create_subscription(PointCloud2, "slung/lidar/points", self._on_cloud, stream_qos(p["lockstep"]))
        self.get_logger().info(f"tracker ready: L={config.cable_length} m, k={config.clusters}")

    def _on_cloud(self, msg: PointCloud2) -> None:
        stamp_ns = from_time_msg(msg.header.stamp)
        fields = [cloud.FieldSpec(f.name, f.offset, f.datatype, f.count) for f in msg.fields]
        try:
            points = cloud.unpack(bytes(msg.data), fields, msg.point_step, msg.width, msg.height, msg.is_bigendian)
            detection = self.tracker.process(points)
        except cloud.CloudFormatError as exc:
            self.counters["malformed"] += 1
            detection = Detection(False, STATUS_MALFORMED, str(exc))
        self.counters["frames"] += 1
        self.counters["valid" if detection.valid else "invalid"] += 1
        self.counters["non_finite_points"] += detection.dropped_non_finite
        if not detection.valid:
            self.get_logger().warn(f"no detection at t={stamp_ns * 1e-9:.2f} s: {detection.detail}",
                                   throttle_duration_sec=2.0)
        self._publish(stamp_ns, detection)

    def _publish(self, scan_ns: int, d: Detection) -> None:
        out = PayloadDetection(valid=d.valid, status=d.status, detail=d.detail, num_points=d.num_points,
                               num_clusters=d.num_clusters)
        out.header.stamp = to_time_msg(scan_ns + int(round(d.time_offset * 1e9)))
        out.header.frame_id = "base_link"
        if d.valid:
            out.centroid.x, out.centroid.y, out.centroid.z = (float(v) for v in d.centroid)
            out.covariance = d.covariance.ravel().tolist()
        self._pub.publish(out)
        if self.counters["frames"] % 10 == 1:
            level = Diagnostics.OK if d.status == STATUS_OK else Diagnostics.WARN
            self._diag.publish(scan_ns, level, d.detail or "tracking", self.counters)


def main(args=None) -> int:
    """``ros2 run slung_lidar tracker``."""
    return run_node(TrackerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
