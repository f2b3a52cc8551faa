"""``slung_lidar vlp16``: simulated Velodyne VLP-16 under the drone (thesis §4.1.1).

Subscribes ``slung/state`` (truth) and, once the states cover a whole revolution, ray-casts it
(``core.vlp16.cast``: each firing column at its own time, poses interpolated) and publishes
``slung/lidar/points`` (PointCloud2 in the velodyne driver layout, frame ``lidar_link``, stamped
with the scan's start; ``time`` per point from that start). Scans follow sim time only, so a
lockstep run gives the same clouds on any machine.
"""
from __future__ import annotations

from collections import deque

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2, PointField
from slung_msgs.msg import SlungState

from slung_sim.nodes.common import (Diagnostics, ParameterRangeError, ParamSpec, declare_parameters,
                                    from_time_msg, run_node, stream_qos, to_time_msg)

from ..core import cloud
from ..core.vlp16 import SceneConfig, Vlp16Config, cast, interpolate_trajectory, scan_pattern

VLP16_PARAMETERS = (
    ParamSpec("rpm", 600.0, "head speed [rpm]; 600 rpm = 10 Hz scans, 0.2° azimuth step", 300.0, 1200.0),
    ParamSpec("range_noise", 0.015, "range noise 1 sigma [m]", 0.0, 1.0),
    ParamSpec("min_range", 0.5, "blind zone: no return closer than this [m]", 0.0, 10.0),
    ParamSpec("max_range", 100.0, "maximum range [m]", 1.0, 200.0),
    ParamSpec("mount_offset", [0.0, 0.0, 0.0], "lidar origin in base_link [m]", -1.0, 1.0, 3),
    ParamSpec("box_size", [0.2, 0.2, 0.15], "payload box size x, y, z (z along the cable) [m]", 0.01, 5.0, 3),
    ParamSpec("cable_radius", 0.003, "cable radius [m]", 0.0, 0.1),
    ParamSpec("ground_z", 0.0, "height of the ground plane in map [m]", -100.0, 100.0),
    ParamSpec("seed", 1, "seed of the range noise", 0, 2**31 - 1),
    ParamSpec("lockstep", True, "reliable, deep queues (lockstep) instead of sensor-data QoS"),
)


class Vlp16Node(Node):
    """State buffer → one cast per revolution → PointCloud2."""

    NODE_NAME = "vlp16"

    def __init__(self, **node_kwargs):
        super().__init__(self.NODE_NAME, **node_kwargs)
        p = declare_parameters(self, VLP16_PARAMETERS)
        self.sensor = Vlp16Config(p["rpm"], p["range_noise"], p["min_range"], p["max_range"], tuple(p["mount_offset"]))
        self.scene = SceneConfig(tuple(p["box_size"]), p["cable_radius"], p["ground_z"])
        try:
            self.sensor.validate()
            self.scene.validate()
        except ValueError as exc:
            raise ParameterRangeError(str(exc)) from exc
        self.pattern = scan_pattern(self.sensor.rpm)
        self.rng = np.random.default_rng(p["seed"])
        self._period_ns = int(round(self.sensor.period * 1e9))
        self._next_start_ns: int | None = None
        self._states: deque = deque(maxlen=1000)
        self.counters = {"scans": 0, "points": 0, "rejected_states": 0}
        self._fields = [PointField(name=n, offset=o, datatype=d, count=1) for n, o, d in cloud.FIELDS]
        self._pub = self.create_publisher(PointCloud2, "slung/lidar/points", stream_qos(p["lockstep"]))
        self._diag = Diagnostics(self)
        self.create_subscription(SlungState, "slung/state", self._on_state, stream_qos(True))
        self.get_logger().info(f"vlp16 ready: {self.sensor.rpm:.0f} rpm, {len(self.pattern.column_time)} columns, "
                               f"blind zone {self.sensor.min_range} m")

    def _on_state(self, msg: SlungState) -> None:
        d, q, pl = msg.drone_position, msg.drone_orientation, msg.payload_position
        row = (from_time_msg(msg.header.stamp), d.x, d.y, d.z, q.w, q.x, q.y, q.z, pl.x, pl.y, pl.z)
        if not np.all(np.isfinite(row[1:])):
            self.counters["rejected_states"] += 1
            return
        if self._states and row[0] <= self._states[-1][0]:
            return
        self._states.append(row)
        if self._next_start_ns is None:
            self._next_start_ns = row[0]
        while self._states[-1][0] >= self._next_start_ns + self._period_ns:
            self._scan(self._next_start_ns)
            self._next_start_ns += self._period_ns

    def _scan(self, start_ns: int) -> None:
        states = np.array(self._states)
        t = (states[:, 0] - start_ns) * 1e-9
        traj = interpolate_trajectory(t, states[:, 1:4], states[:, 4:8], states[:, 8:11], self.pattern.column_time)
        scan = cast(self.pattern, traj, self.sensor, self.scene, self.rng)
        data = cloud.pack(scan.points, scan.intensity, scan.ring, scan.time)
        msg = PointCloud2(height=1, width=len(scan.points), fields=self._fields, is_bigendian=False,
                          point_step=cloud.POINT_DTYPE.itemsize, row_step=len(data), data=data, is_dense=True)
        msg.header.stamp = to_time_msg(start_ns)
        msg.header.frame_id = "lidar_link"
        self._pub.publish(msg)
        self.counters["scans"] += 1
        self.counters["points"] = len(scan.points)
        if self.counters["scans"] % 10 == 1:
            self._diag.publish(start_ns, Diagnostics.OK, f"{len(scan.points)} points per scan", self.counters)


def main(args=None) -> int:
    """``ros2 run slung_lidar vlp16``."""
    return run_node(Vlp16Node, args)


if __name__ == "__main__":
    raise SystemExit(main())
