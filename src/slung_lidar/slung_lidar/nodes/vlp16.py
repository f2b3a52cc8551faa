"""``slung_lidar vlp16``: simulated Velodyne VLP-16 under the drone (thesis §4.1.1).

Subscribes ``slung/state`` (truth), ray-casts each revolution as the states cover its firing
columns (``core.revolution``: each column at its own time, poses interpolated) and publishes
``slung/lidar/points`` (PointCloud2 in the velodyne driver layout, frame ``lidar_link``, stamped
with the scan's start; ``time`` per point from that start; none fired inside a ``blackout``
window). Latches its mount, ``base_link → lidar_link``, on ``/tf_static`` (on the vehicle a
``static_transform_publisher`` does that).
Scans follow sim time only, so a lockstep run gives the same clouds on any machine.
"""

from __future__ import annotations

import numpy as np
from sensor_msgs.msg import PointCloud2, PointField

from slung_model.frames import LIDAR_FRAME, lidar_mount_transform
from slung_model.parameters import ParameterRangeError
from slung_msgs.msg import SlungState
from slung_ros.diagnostics import Diagnostics
from slung_ros.executors import QuietClock, run_node
from slung_ros.guarded import GuardedNode
from slung_ros.held import HeldPublisher
from slung_ros.parameters import declare_parameters
from slung_ros.qos import stream_qos
from slung_ros.stamps import from_time_msg, to_time_msg
from slung_ros.tf import publish_static

from ..core import cloud
from ..core.config import VLP16_PARAMETERS, build_sensor
from ..core.revolution import RevolutionCaster
from ..core.vlp16 import Scan, blackout_windows, scan_pattern, without_blackout


class Vlp16Node(GuardedNode):
    """State buffer → one cast per revolution → PointCloud2."""

    NODE_NAME = "vlp16"

    def __init__(self, **node_kwargs):
        super().__init__(self.NODE_NAME, **node_kwargs)
        p = declare_parameters(self, VLP16_PARAMETERS)
        self.sensor, self.scene = build_sensor(p)
        try:
            self.blackout = blackout_windows(p["blackout"])
        except ValueError as exc:
            raise ParameterRangeError(str(exc)) from exc
        self.pattern = scan_pattern(self.sensor.rpm)
        self.caster = RevolutionCaster(
            self.pattern,
            self.sensor,
            self.scene,
            np.random.default_rng(p["seed"]),
            int(round(self.sensor.period * 1e9)),
        )
        self.counters = {"scans": 0, "points": 0, "rejected_states": 0}
        self._fields = [
            PointField(name=n, offset=o, datatype=d, count=1) for n, o, d in cloud.FIELDS
        ]
        self._pub = self.create_publisher(
            PointCloud2, "slung/lidar/points", stream_qos(p["lockstep"])
        )
        # the first ones wait for the run's readers (lockstep): a bag has every message
        readers = p["wait_for_subscribers"] if p["lockstep"] else 0
        self._out = HeldPublisher(self, self._pub, readers)
        self._static_tf = publish_static(self, [lidar_mount_transform(p["mount_offset"])])
        self._diag = Diagnostics(self)
        self.quiet = QuietClock()  # the runner drains the VLP-16 until nothing comes
        self.create_subscription(SlungState, "slung/state", self._on_state, stream_qos(True))
        self.get_logger().info(
            f"vlp16 ready: {self.sensor.rpm:.0f} rpm, {len(self.pattern.column_time)} columns, "
            f"blind zone {self.sensor.min_range} m"
        )

    def _on_state(self, msg: SlungState) -> None:
        self.quiet.tick()
        d, q, pl = msg.drone_position, msg.drone_orientation, msg.payload_position
        row = (
            from_time_msg(msg.header.stamp),
            d.x,
            d.y,
            d.z,
            q.w,
            q.x,
            q.y,
            q.z,
            pl.x,
            pl.y,
            pl.z,
        )
        if not np.all(np.isfinite(row[1:])):
            self.counters["rejected_states"] += 1
            return
        for start_ns, scan in self.caster.add(row):
            self._publish(start_ns, without_blackout(scan, start_ns * 1e-9, self.blackout))

    def _publish(self, start_ns: int, scan: Scan) -> None:
        """Send one revolution as a PointCloud2 stamped with its start."""
        data = cloud.pack(scan.points, scan.intensity, scan.ring, scan.time)
        msg = PointCloud2(
            height=1,
            width=len(scan.points),
            fields=self._fields,
            is_bigendian=False,
            point_step=cloud.POINT_DTYPE.itemsize,
            row_step=len(data),
            data=data,
            is_dense=True,
        )
        msg.header.stamp = to_time_msg(start_ns)
        msg.header.frame_id = LIDAR_FRAME
        self._out.publish(msg)
        self.counters["scans"] += 1
        self.counters["points"] = len(scan.points)
        if self.counters["scans"] % 10 == 1:
            self._diag.publish(
                start_ns, Diagnostics.OK, f"{len(scan.points)} points per scan", self.counters
            )


def main(args=None) -> int:
    """``ros2 run slung_lidar vlp16``."""
    return run_node(Vlp16Node, args)


if __name__ == "__main__":
    raise SystemExit(main())
