"""``slung_lidar tracker``: the k-means payload tracker of thesis §4.1.2 on each VLP-16 scan.

Subscribes ``slung/lidar/points`` and publishes ``slung/payload/detection`` (PayloadDetection,
frame base_link, stamped at the mean firing time of the payload returns). A malformed cloud,
NaN points, too few payload points, a payload in the blind zone or out of the beam fan give
``valid=false`` with a status and a counter, never a crash and never a made-up centroid.
"""

from __future__ import annotations

from rclpy.node import Node
from sensor_msgs.msg import PointCloud2

from slung_model.frames import BASE_FRAME
from slung_msgs.msg import PayloadDetection
from slung_ros.diagnostics import Diagnostics
from slung_ros.executors import run_node
from slung_ros.parameters import declare_parameters
from slung_ros.qos import stream_qos
from slung_ros.stamps import from_time_msg, to_time_msg

from ..core import cloud
from ..core.config import TRACKER_PARAMETERS, build_tracker
from ..core.tracker import STATUS_MALFORMED, STATUS_OK, Detection


class TrackerNode(Node):
    """PointCloud2 → ``PayloadTracker`` → PayloadDetection."""

    NODE_NAME = "tracker"

    def __init__(self, **node_kwargs):
        super().__init__(self.NODE_NAME, **node_kwargs)
        p = declare_parameters(self, TRACKER_PARAMETERS)
        self.tracker = build_tracker(p)
        self.counters = {
            "frames": 0,
            "valid": 0,
            "invalid": 0,
            "malformed": 0,
            "non_finite_points": 0,
        }
        self._pub = self.create_publisher(
            PayloadDetection, "slung/payload/detection", stream_qos(True)
        )
        self._diag = Diagnostics(self)
        self.create_subscription(
            PointCloud2, "slung/lidar/points", self._on_cloud, stream_qos(p["lockstep"])
        )
        self.get_logger().info(f"tracker ready: L={p['cable_length']} m, k={p['clusters']}")

    def _on_cloud(self, msg: PointCloud2) -> None:
        stamp_ns = from_time_msg(msg.header.stamp)
        fields = [cloud.FieldSpec(f.name, f.offset, f.datatype, f.count) for f in msg.fields]
        try:
            points = cloud.unpack(
                bytes(msg.data), fields, msg.point_step, msg.width, msg.height, msg.is_bigendian
            )
            detection = self.tracker.process(points)
        except cloud.CloudFormatError as exc:
            self.counters["malformed"] += 1
            detection = Detection(False, STATUS_MALFORMED, str(exc))
        self.counters["frames"] += 1
        self.counters["valid" if detection.valid else "invalid"] += 1
        self.counters["non_finite_points"] += detection.dropped_non_finite
        if not detection.valid:
            self.get_logger().warn(
                f"no detection at t={stamp_ns * 1e-9:.2f} s: {detection.detail}",
                throttle_duration_sec=2.0,
            )
        self._publish(stamp_ns, detection)

    def _publish(self, scan_ns: int, d: Detection) -> None:
        out = PayloadDetection(
            valid=d.valid,
            status=d.status,
            detail=d.detail,
            num_points=d.num_points,
            num_clusters=d.num_clusters,
        )
        out.header.stamp = to_time_msg(scan_ns + int(round(d.time_offset * 1e9)))
        out.header.frame_id = BASE_FRAME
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
