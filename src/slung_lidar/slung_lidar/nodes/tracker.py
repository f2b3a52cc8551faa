"""``slung_lidar tracker``: the k-means payload tracker of thesis §4.1.2 on each VLP-16 scan.

Subscribes ``slung/lidar/points`` and publishes ``slung/payload/detection`` (PayloadDetection,
frame base_link, stamped at the mean firing time of the payload returns). A malformed cloud,
NaN points, too few payload points, a payload in the blind zone or out of the beam fan give
``valid=false`` with a status and a counter, never a crash and never a made-up centroid.
Its diagnostics carry its own processing time per scan (wall clock, from the cloud's arrival to
the detection's publication): the tracker's latency on this computer.
"""

from __future__ import annotations

import time

from sensor_msgs.msg import PointCloud2

from slung_msgs.msg import PayloadDetection
from slung_ros.diagnostics import Diagnostics
from slung_ros.executors import QuietClock, run_node
from slung_ros.guarded import GuardedNode
from slung_ros.held import HeldPublisher
from slung_ros.parameters import declare_parameters
from slung_ros.qos import stream_qos

from ..core.config import TRACKER_PARAMETERS, build_tracker
from ..core.tracker import STATUS_OK
from ..messages import detect, detection_message


class TrackerNode(GuardedNode):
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
        # the first ones wait for the run's readers (lockstep): a bag has every message
        readers = p["wait_for_subscribers"] if p["lockstep"] else 0
        self._out = HeldPublisher(self, self._pub, readers)
        self._diag = Diagnostics(self)
        self._processing_s = {"total": 0.0, "max": 0.0}
        self.quiet = QuietClock()  # the runner drains the tracker until nothing comes
        self.create_subscription(
            PointCloud2, "slung/lidar/points", self._on_cloud, stream_qos(p["lockstep"])
        )
        self.get_logger().info(f"tracker ready: L={p['cable_length']} m, k={p['clusters']}")

    def _on_cloud(self, msg: PointCloud2) -> None:
        self.quiet.tick()
        start = time.perf_counter()
        stamp_ns, detection, malformed = detect(self.tracker, msg)
        self.counters["malformed"] += int(malformed)
        self.counters["frames"] += 1
        self.counters["valid" if detection.valid else "invalid"] += 1
        self.counters["non_finite_points"] += detection.dropped_non_finite
        if not detection.valid:
            self.get_logger().warn(
                f"no detection at t={stamp_ns * 1e-9:.2f} s: {detection.detail}",
                throttle_duration_sec=2.0,
            )
        self._out.publish(detection_message(stamp_ns, detection))
        took = time.perf_counter() - start
        self._processing_s["total"] += took
        self._processing_s["max"] = max(self._processing_s["max"], took)
        if self.counters["frames"] % 10 == 1:
            level = Diagnostics.OK if detection.status == STATUS_OK else Diagnostics.WARN
            self._diag.publish(stamp_ns, level, detection.detail or "tracking", self.values())

    def values(self) -> dict:
        """Return the counters and the processing time per scan [ms] (mean and largest so far)."""
        frames = max(self.counters["frames"], 1)
        return dict(
            self.counters,
            mean_processing_ms=f"{1e3 * self._processing_s['total'] / frames:.3f}",
            max_processing_ms=f"{1e3 * self._processing_s['max']:.3f}",
        )


def main(args=None) -> int:
    """``ros2 run slung_lidar tracker``."""
    return run_node(TrackerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
