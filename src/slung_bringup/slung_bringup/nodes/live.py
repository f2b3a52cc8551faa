"""``slung_bringup live``: a run served live over the Foxglove WebSocket protocol (foxglove-sdk).

Subscribes ``slung/state``, ``slung/setpoint``, ``slung/estimate`` and ``slung/lidar/points``
and serves, on ``host``:``port`` (Foxglove's default 127.0.0.1:8765):

- ``/tf`` (foxglove.FrameTransforms): ``map → base_link``, ``map → payload`` and the static
  ``base_link → lidar_link`` (the same transforms the bags carry, ``core.scene``);
- ``/scene`` (foxglove.SceneUpdate): payload box, cable, setpoint, estimate with its 1σ ellipsoid;
- ``/points`` (foxglove.PointCloud, frame ``lidar_link``): the VLP-16 scans, as recorded;
- ``/metrics`` (JSON): sim time, cable tension, swing, payload and estimate error, for plots.

Everything goes out at most ``rate`` times a wall second (scans at most ``cloud_rate``), so a
viewer costs the run little. In Foxglove: "Open connection", ``ws://127.0.0.1:8765``.
"""

from __future__ import annotations

import threading
import time

import foxglove
from foxglove import messages as fm
from foxglove.channels import FrameTransformsChannel, PointCloudChannel, SceneUpdateChannel
from geometry_msgs.msg import PoseStamped
import numpy as np
from sensor_msgs.msg import PointCloud2

from slung_bringup.core.scene import (
    SUBSURFACE_PARAMETER,
    Marker,
    SceneState,
    scene_terrain,
    static_transforms,
    subsurface_markers,
)
from slung_model.frames import LIDAR_FRAME, MAP_FRAME, Transform
from slung_model.parameters import ParamSpec, physical
from slung_model.terrain import TERRAIN_PARAMETERS
from slung_msgs.msg import SlungEstimate, SlungState
from slung_ros.executors import run_node
from slung_ros.guarded import GuardedNode
from slung_ros.parameters import declare_parameters
from slung_ros.qos import SETPOINT_QOS, stream_qos
from slung_ros.stamps import from_time_msg

LIVE_PARAMETERS = (
    ParamSpec("host", "127.0.0.1", "address the WebSocket server listens on"),
    ParamSpec("port", 8765, "its port (0: any free one, logged)", 0, 65535),
    ParamSpec(
        "rate", 20.0, "most updates a wall second of transforms, scene, metrics", 0.1, 200.0
    ),
    ParamSpec("cloud_rate", 5.0, "most LiDAR scans a wall second", 0.1, 100.0),
    ParamSpec(
        "wait_for_viewer",
        False,
        "take slung/state only once a Foxglove client subscribes: a plant that waits for its "
        "subscribers (wait_for_subscribers) holds its first step until a viewer is there",
    ),
    *physical("box_size", "cable_length", *TERRAIN_PARAMETERS),
    SUBSURFACE_PARAMETER,
)

_FIELD_TYPES = {7: fm.PackedElementFieldNumericType.Float32}


def _pose(position, rotation) -> fm.Pose:
    w, x, y, z = rotation
    return fm.Pose(
        position=fm.Vector3(x=position[0], y=position[1], z=position[2]),
        orientation=fm.Quaternion(x=x, y=y, z=z, w=w),
    )


def _timestamp(stamp_ns: int) -> fm.Timestamp:
    return fm.Timestamp(stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000)


def frame_transforms(transforms: list[Transform]) -> fm.FrameTransforms:
    """Return ``transforms`` as Foxglove's FrameTransforms."""
    return fm.FrameTransforms(
        transforms=[
            fm.FrameTransform(
                timestamp=_timestamp(t.stamp_ns),
                parent_frame_id=t.parent,
                child_frame_id=t.child,
                translation=fm.Vector3(x=t.translation[0], y=t.translation[1], z=t.translation[2]),
                rotation=fm.Quaternion(
                    x=t.rotation[1], y=t.rotation[2], z=t.rotation[3], w=t.rotation[0]
                ),
            )
            for t in transforms
        ]
    )


def scene_update(markers: list[Marker], stamp_ns: int) -> fm.SceneUpdate:
    """Return ``markers`` (in map) as one Foxglove SceneEntity per marker."""
    entities = []
    for m in markers:
        color = fm.Color(r=m.color[0], g=m.color[1], b=m.color[2], a=m.color[3])
        size = fm.Vector3(x=m.scale[0], y=m.scale[1], z=m.scale[2])
        shape = {}
        if m.kind == "cube":
            shape["cubes"] = [
                fm.CubePrimitive(pose=_pose(m.position, m.rotation), size=size, color=color)
            ]
        elif m.kind == "sphere":
            shape["spheres"] = [
                fm.SpherePrimitive(pose=_pose(m.position, m.rotation), size=size, color=color)
            ]
        elif m.kind == "cylinder":
            shape["cylinders"] = [
                fm.CylinderPrimitive(
                    pose=_pose(m.position, m.rotation),
                    size=size,
                    bottom_scale=1.0,
                    top_scale=1.0,
                    color=color,
                )
            ]
        else:
            shape["lines"] = [
                fm.LinePrimitive(
                    type=fm.LinePrimitiveLineType.LineList,
                    thickness=m.scale[0],
                    points=[fm.Point3(x=p[0], y=p[1], z=p[2]) for p in m.points],
                    color=color,
                )
            ]
        entities.append(
            fm.SceneEntity(timestamp=_timestamp(stamp_ns), frame_id=MAP_FRAME, id=m.name, **shape)
        )
    return fm.SceneUpdate(entities=entities)


class _Viewers(foxglove.ServerListener):
    """Sets ``event`` when a Foxglove client subscribes to a channel (from the server's thread)."""

    def __init__(self, event: threading.Event):
        self.event = event

    def on_subscribe(self, client, channel) -> None:
        self.event.set()


class LiveViewNode(GuardedNode):
    """Graph topics → foxglove-sdk channels on a WebSocket server."""

    NODE_NAME = "live"

    def __init__(self, **node_kwargs):
        super().__init__(self.NODE_NAME, **node_kwargs)
        p = declare_parameters(self, LIVE_PARAMETERS)
        self.scene = SceneState(
            p["box_size"], p["cable_length"], scene_terrain(p), subsurface_markers(p)
        )
        self._viewer = threading.Event()
        self.server = foxglove.start_server(
            name="slung", host=p["host"], port=p["port"], server_listener=_Viewers(self._viewer)
        )
        self._tf = FrameTransformsChannel("/tf")
        self._scene = SceneUpdateChannel("/scene")
        self._points = PointCloudChannel("/points")
        self._metrics = foxglove.Channel("/metrics", message_encoding="json")
        self._period = 1.0 / p["rate"]
        self._cloud_period = 1.0 / p["cloud_rate"]
        self._next = self._next_cloud = 0.0
        self._static = frame_transforms(static_transforms())
        self._truth: SlungState | None = None
        self._error = float("nan")
        self.counters = {"updates": 0, "scans": 0}
        if p["wait_for_viewer"]:
            self._waiting = self.create_timer(0.1, self._take_state_once_viewed)
        else:
            self._take_state()
        self.create_subscription(
            PoseStamped, "slung/setpoint", self.scene.on_setpoint, SETPOINT_QOS
        )
        self.create_subscription(
            SlungEstimate, "slung/estimate", self._on_estimate, stream_qos(True)
        )
        self.create_subscription(
            PointCloud2, "slung/lidar/points", self._on_cloud, stream_qos(True)
        )
        self.get_logger().info(
            f"live view ready: ws://{p['host']}:{self.server.port} (open it in Foxglove)"
        )

    def _take_state(self) -> None:
        self.create_subscription(SlungState, "slung/state", self._on_state, stream_qos(True))

    def _take_state_once_viewed(self) -> None:
        """Subscribe slung/state once a viewer subscribed to a channel (``wait_for_viewer``)."""
        if self._viewer.is_set() and self._waiting is not None:
            self.destroy_timer(self._waiting)
            self._waiting = None
            self.get_logger().info("a viewer is connected: the flight starts")
            self._take_state()

    def _on_estimate(self, msg: SlungEstimate) -> None:
        self.scene.on_estimate(msg)
        if self._truth is not None:
            truth = self._truth.payload_position
            self._error = float(np.hypot(msg.state[3] - truth.x, msg.state[4] - truth.y))

    def _on_state(self, msg: SlungState) -> None:
        self._truth = msg
        now = time.monotonic()
        if now < self._next:
            return
        self._next = now + self._period
        stamp = from_time_msg(msg.header.stamp)
        self._tf.log(frame_transforms(self.scene.on_state(msg)), log_time=stamp)
        self._tf.log(self._static, log_time=stamp)
        self._scene.log(scene_update(self.scene.markers(), stamp), log_time=stamp)
        self._metrics.log(
            {
                "sim_time_s": stamp * 1e-9,
                "cable_tension_n": msg.cable_tension,
                "swing_deg": float(np.degrees(msg.swing_angle)),
                "cable_slack": bool(msg.cable_slack),
                "payload_z_m": msg.payload_position.z,
                "estimate_horizontal_error_m": self._error,
            },
            log_time=stamp,
        )
        self.counters["updates"] += 1

    def _on_cloud(self, msg: PointCloud2) -> None:
        now = time.monotonic()
        if now < self._next_cloud:
            return
        self._next_cloud = now + self._cloud_period
        fields = [
            fm.PackedElementField(name=f.name, offset=f.offset, type=_FIELD_TYPES[f.datatype])
            for f in msg.fields
            if f.datatype in _FIELD_TYPES
        ]
        stamp = from_time_msg(msg.header.stamp)
        cloud = fm.PointCloud(
            timestamp=_timestamp(stamp),
            frame_id=LIDAR_FRAME,
            pose=_pose((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)),
            point_stride=msg.point_step,
            fields=fields,
            data=bytes(msg.data),
        )
        self._points.log(cloud, log_time=stamp)
        self.counters["scans"] += 1

    def destroy_node(self) -> None:
        """Stop the server, then go."""
        self.server.stop()
        super().destroy_node()


def main(args=None) -> int:
    """``ros2 run slung_bringup live``."""
    return run_node(LiveViewNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
