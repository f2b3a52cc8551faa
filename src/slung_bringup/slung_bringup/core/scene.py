"""The 3-D scene of a run: frame transforms and markers from its state and estimate streams.

ROS-free. ``SceneState`` turns what the graph publishes (truth ``SlungState``, the setpoint, the
EKF's ``SlungEstimate``) into markers for the payload box, the cable, the setpoint, the
estimated payload with its 1σ ellipsoid, the uneven ground and the buried pipes, and into the
transforms the graph publishes live on
``/tf`` (the plant: ``map → base_link``, ``map → payload``) and ``/tf_static`` (the VLP-16 mount
``base_link → lidar_link``, REP-105). ``SceneWriter`` puts the markers into a bag as
``visualization_msgs/msg/MarkerArray`` on ``/slung/scene/markers`` and, for a bag recorded
without tf, the transforms as ``tf2_msgs/msg/TFMessage``, with their real type definitions
(rosbags' Jazzy store); the live view turns the same values into Foxglove's schemas. Messages
may be rclpy's or rosbags' (same field names).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import json
import math

import numpy as np

from slung_bringup.core.bagio import BagWriter, QosSpec, typestore
from slung_estimation.core.measurements import payload_relative_covariance
from slung_model.frames import (
    MAP_FRAME,
    Transform,
    lidar_mount_transform,
    vehicle_transforms,
)
from slung_model.parameters import ParamSpec, default
from slung_model.subsurface import Pipe, subsurface_from_dict
from slung_model.terrain import TERRAIN_PARAMETERS, Terrain, terrain_from_parameters

TF_TOPIC, TF_STATIC_TOPIC = "/tf", "/tf_static"
MARKERS_TOPIC = "/slung/scene/markers"
TF_TYPE = "tf2_msgs/msg/TFMessage"
MARKERS_TYPE = "visualization_msgs/msg/MarkerArray"
#: The recorder's and the live view's pipes to draw (the configuration's ``subsurface``).
SUBSURFACE_PARAMETER = ParamSpec(
    "subsurface", "", "the buried pipes drawn: the scenario's subsurface section as JSON ('' none)"
)
#: What the scene is computed from: topic names relative to the graph's namespace.
SOURCES = {"slung/state": "state", "slung/setpoint": "setpoint", "slung/estimate": "estimate"}


def source_kind(topic: str) -> str | None:
    """Return state | setpoint | estimate for a topic the scene reads (any namespace), or None."""
    for name, kind in SOURCES.items():
        if topic.lstrip("/") == name or topic.endswith("/" + name):
            return kind
    return None


@dataclass(frozen=True)
class Marker:
    """A shape in ``map``: cube | sphere | cylinder (along its z) | lines; pose, size, RGBA."""

    name: str
    kind: str
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    color: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    points: tuple[tuple[float, float, float], ...] = field(default_factory=tuple)
    # markers of another namespace persist until replaced (the terrain, sent when it changes)
    namespace: str = "slung"


def _xyz(v) -> tuple[float, float, float]:
    return (float(v.x), float(v.y), float(v.z))


def _stamp_ns(msg) -> int:
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


def quaternion_of_matrix(R: np.ndarray) -> tuple[float, float, float, float]:
    """Return the unit quaternion (w, x, y, z) of the rotation matrix ``R`` (Shepperd's method)."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return (float(w), float(x), float(y), float(z))


def static_transforms() -> list[Transform]:
    """Return the fixed transforms: the VLP-16 at the drone origin (``R_BASE_LIDAR``)."""
    return [lidar_mount_transform()]


def state_transforms(state) -> list[Transform]:
    """Return ``map → base_link`` and ``map → payload`` of one ``SlungState`` (as the plant)."""
    q = state.drone_orientation
    return vehicle_transforms(
        _stamp_ns(state),
        _xyz(state.drone_position),
        (q.w, q.x, q.y, q.z),
        _xyz(state.payload_position),
    )


def ellipsoid(mean: np.ndarray, covariance: np.ndarray) -> tuple[tuple, tuple]:
    """Return the (rotation, diameters) of the 1σ ellipsoid of ``covariance`` (3 × 3)."""
    variances, axes = np.linalg.eigh(0.5 * (covariance + covariance.T))
    if np.linalg.det(axes) < 0:
        axes[:, 0] = -axes[:, 0]
    return quaternion_of_matrix(axes), tuple(float(2.0 * np.sqrt(max(v, 0.0))) for v in variances)


def estimate_marker(estimate, cable_length: float) -> Marker:
    """Return the estimated payload (map) as its 1σ ellipsoid (thesis eq. 4.28 state)."""
    x = np.asarray(estimate.state, dtype=float)
    P = np.asarray(estimate.covariance, dtype=float).reshape(10, 10)
    relative, cov = payload_relative_covariance(x, P, cable_length, absolute=True)
    rotation, diameters = ellipsoid(relative, cov)
    position = tuple(float(v) for v in (x[0:3] + relative))
    return Marker("estimate", "sphere", position, rotation, diameters, (0.2, 0.5, 1.0, 0.5))


def state_markers(state, box_size) -> list[Marker]:
    """Return the payload box and the cable (red while slack) of one ``SlungState``."""
    drone, payload = _xyz(state.drone_position), _xyz(state.payload_position)
    cable_color = (1.0, 0.2, 0.2, 1.0) if state.cable_slack else (0.8, 0.8, 0.8, 1.0)
    return [
        Marker(
            "payload",
            "cube",
            payload,
            scale=tuple(float(b) for b in box_size),
            color=(0.6, 0.4, 0.2, 1.0),
        ),
        Marker(
            "cable", "lines", scale=(0.01, 0.01, 0.01), color=cable_color, points=(drone, payload)
        ),
    ]


def setpoint_marker(setpoint) -> Marker:
    """Return the position setpoint as a small green sphere."""
    return Marker(
        "setpoint",
        "sphere",
        _xyz(setpoint.pose.position),
        scale=(0.06,) * 3,
        color=(0.1, 0.9, 0.2, 0.8),
    )


#: The terrain's wire grid: this far around the drone, lines this far apart [m]
TERRAIN_REACH, TERRAIN_STEP = 3.0, 0.5


def terrain_marker(terrain: Terrain, centre) -> Marker:
    """Return the ground around ``centre`` (x, y) as a wire grid lying on the height field."""
    lines = np.arange(-TERRAIN_REACH, TERRAIN_REACH + 1e-9, TERRAIN_STEP)
    along = np.arange(-TERRAIN_REACH, TERRAIN_REACH + 1e-9, TERRAIN_STEP / 4)
    segments: list[tuple[float, float, float]] = []
    for offset in lines:
        across = np.full(len(along), offset)
        for xs, ys in ((along, across), (across, along)):
            x, y = centre[0] + xs, centre[1] + ys
            points = list(zip(x.tolist(), y.tolist(), terrain.height_at(x, y).tolist()))
            segments += [p for pair in zip(points[:-1], points[1:]) for p in pair]
    return Marker(
        "terrain",
        "lines",
        scale=(0.01, 0.01, 0.01),
        color=(0.45, 0.55, 0.35, 0.8),
        points=tuple(segments),
        namespace="terrain",
    )


#: A pipe is drawn this long, centred where the scenario places it [m]
PIPE_DRAWN_LENGTH = 8.0
PIPE_COLORS = {"metal": (0.75, 0.75, 0.8, 0.9), "pvc_water": (0.3, 0.6, 0.95, 0.9)}


def pipe_markers(pipes: tuple[Pipe, ...], terrain: Terrain) -> list[Marker]:
    """Return each pipe as a cylinder along its heading, its axis ``depth`` below the ground."""
    out = []
    for i, pipe in enumerate(pipes, start=1):
        ground = float(terrain.height_at(np.array([pipe.x]), np.array([pipe.y]))[0])
        yaw = math.radians(pipe.heading)  # the cylinder's z axis turned onto the pipe's axis
        axis_to_x = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
        heading = np.array(
            [[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0], [0, 0, 1]]
        )
        out.append(
            Marker(
                f"pipe{i}",
                "cylinder",
                (pipe.x, pipe.y, ground - pipe.depth),
                quaternion_of_matrix(heading @ axis_to_x),
                (2.0 * pipe.radius, 2.0 * pipe.radius, PIPE_DRAWN_LENGTH),
                PIPE_COLORS[pipe.material],
                namespace="subsurface",
            )
        )
    return out


def scene_model(configuration: dict) -> dict:
    """Return the values the scene is drawn with: the plant's box and ground, the EKF's L, pipes.

    The pipes travel as ``SUBSURFACE_PARAMETER`` (JSON), as ROS parameters can carry them.
    """
    nodes = configuration.get("nodes", {})
    plant = nodes.get("plant", {})
    model = nodes.get("ekf", plant)  # the estimate's ellipsoid: the EKF's cable length
    subsurface = configuration.get("subsurface")
    return {
        **{k: plant[k] for k in ("box_size", *TERRAIN_PARAMETERS) if k in plant},
        **{k: model[k] for k in ("cable_length",) if k in model},
        **({SUBSURFACE_PARAMETER.name: json.dumps(subsurface)} if subsurface else {}),
    }


def subsurface_markers(values: dict) -> list[Marker]:
    """Return the buried pipes of scene values under their ground (none when not given)."""
    text = values.get(SUBSURFACE_PARAMETER.name, "")
    if not text:
        return []
    return pipe_markers(
        subsurface_from_dict(json.loads(text)).pipes, terrain_from_parameters(values)
    )


def scene_terrain(values: dict) -> Terrain | None:
    """Return the uneven ground of scene values (None: flat, or not given)."""
    terrain = terrain_from_parameters(values)
    return None if terrain.flat else terrain


class SceneState:
    """The latest state, setpoint and estimate of a run; its markers are built when asked for.

    Over uneven ground the terrain's grid around the drone comes too, when the drone has moved
    to another cell of it (it persists in its own namespace); the ``buried`` pipes
    (``subsurface_markers``) come once, with the first state's markers (in theirs).
    """

    def __init__(
        self,
        box_size,
        cable_length: float,
        terrain: Terrain | None = None,
        buried: list[Marker] = (),
    ):
        self.box_size = tuple(box_size)  # x, y, z [m]
        self.cable_length = cable_length
        self.terrain = terrain
        self._buried = list(buried)  # sent once
        self._state = self._setpoint = self._estimate = None
        self._terrain_centre: tuple[float, float] | None = None

    def on_state(self, state) -> list[Transform]:
        """Take a state; return its transforms."""
        self._state = state
        return state_transforms(state)

    def on_setpoint(self, setpoint) -> None:
        """Take a setpoint (the marker shows the newest one received)."""
        self._setpoint = setpoint

    def on_estimate(self, estimate) -> None:
        """Take an estimate."""
        self._estimate = estimate

    def markers(self) -> list[Marker]:
        """Return the markers of what came last: box and cable, setpoint, estimate."""
        out = [] if self._state is None else state_markers(self._state, self.box_size)
        if self._setpoint is not None:
            out.append(setpoint_marker(self._setpoint))
        if self._estimate is not None:
            out.append(estimate_marker(self._estimate, self.cable_length))
        if self.terrain is not None and self._state is not None:
            p = self._state.drone_position
            centre = tuple(round(float(c) / TERRAIN_STEP) * TERRAIN_STEP for c in (p.x, p.y))
            if centre != self._terrain_centre:
                self._terrain_centre = centre
                out.append(terrain_marker(self.terrain, centre))
        if self._state is not None:
            out, self._buried = out + self._buried, []
        return out


# ROS messages (rosbags dataclasses, serialized to CDR) -------------------------------------
def _time(stamp_ns: int):
    T = typestore().types["builtin_interfaces/msg/Time"]
    return T(sec=int(stamp_ns // 1_000_000_000), nanosec=int(stamp_ns % 1_000_000_000))


def _header(stamp_ns: int, frame: str):
    return typestore().types["std_msgs/msg/Header"](stamp=_time(stamp_ns), frame_id=frame)


def _vector(types, name: str, values):
    return types[f"geometry_msgs/msg/{name}"](*[float(v) for v in values])


def tf_message_cdr(transforms: list[Transform]) -> bytes:
    """Return the CDR of a ``tf2_msgs/msg/TFMessage`` holding ``transforms``."""
    store = typestore()
    t = store.types
    stamped = [
        t["geometry_msgs/msg/TransformStamped"](
            header=_header(tr.stamp_ns, tr.parent),
            child_frame_id=tr.child,
            transform=t["geometry_msgs/msg/Transform"](
                translation=_vector(t, "Vector3", tr.translation),
                rotation=t["geometry_msgs/msg/Quaternion"](
                    x=tr.rotation[1], y=tr.rotation[2], z=tr.rotation[3], w=tr.rotation[0]
                ),
            ),
        )
        for tr in transforms
    ]
    return bytes(store.serialize_cdr(t[TF_TYPE](transforms=stamped), TF_TYPE))


_MARKER_KIND = {"cube": 1, "sphere": 2, "cylinder": 3, "lines": 5}  # Marker.CUBE, …, LINE_LIST


def marker_array_cdr(markers: list[Marker], stamp_ns: int) -> bytes:
    """Return the CDR of a ``visualization_msgs/msg/MarkerArray`` of ``markers`` (in map)."""
    store = typestore()
    t = store.types
    empty = np.zeros(0, dtype=np.uint8)
    out = []
    ids: dict[str, int] = {}
    for m in markers:
        ids[m.namespace] = ids.get(m.namespace, -1) + 1
        out.append(
            t["visualization_msgs/msg/Marker"](
                header=_header(stamp_ns, MAP_FRAME),
                ns=m.namespace,
                id=ids[m.namespace],
                type=_MARKER_KIND[m.kind],
                action=0,
                pose=t["geometry_msgs/msg/Pose"](
                    position=_vector(t, "Point", m.position),
                    orientation=t["geometry_msgs/msg/Quaternion"](
                        x=m.rotation[1], y=m.rotation[2], z=m.rotation[3], w=m.rotation[0]
                    ),
                ),
                scale=_vector(t, "Vector3", m.scale),
                color=t["std_msgs/msg/ColorRGBA"](*[float(c) for c in m.color]),
                lifetime=t["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
                frame_locked=False,
                points=[_vector(t, "Point", p) for p in m.points],
                colors=[],
                texture_resource="",
                texture=t["sensor_msgs/msg/CompressedImage"](
                    header=_header(0, ""), format="", data=empty
                ),
                uv_coordinates=[],
                text=m.name,
                mesh_resource="",
                mesh_file=t["visualization_msgs/msg/MeshFile"](filename="", data=empty),
                mesh_use_embedded_materials=False,
            )
        )
    array = t[MARKERS_TYPE](markers=out)
    return bytes(store.serialize_cdr(array, MARKERS_TYPE))


class SceneWriter:
    """Writes a run's scene into a bag as it reads the state, setpoint and estimate streams.

    The markers every ``marker_period_s`` of sim time; with ``transforms`` (a bag whose graph
    published no tf: recorded before the plant did, or elsewhere) also ``/tf_static`` once
    (latched) and ``/tf`` at every state. The recorder, the replay and the reindex use it, so
    every bag they write has its scene.
    """

    def __init__(
        self,
        writer: BagWriter,
        box_size: float,
        cable_length: float,
        marker_period_s: float = 0.05,
        transforms: bool = True,
        terrain: Terrain | None = None,
        buried: list[Marker] = (),
    ):
        self.writer = writer
        self.scene = SceneState(box_size, cable_length, terrain, buried)
        self._period_ns = int(marker_period_s * 1e9)
        self._next_markers_ns = 0
        self.transforms = transforms
        if transforms:
            writer.add_topic(TF_STATIC_TOPIC, TF_TYPE, QosSpec(True, True, 1))
            writer.add_topic(TF_TOPIC, TF_TYPE, QosSpec(depth=100))
            writer.write(TF_STATIC_TOPIC, 0, tf_message_cdr(static_transforms()))
        writer.add_topic(MARKERS_TOPIC, MARKERS_TYPE, QosSpec(depth=10))

    @classmethod
    def from_values(
        cls,
        writer: BagWriter,
        values: dict,
        cable_length: float | None = None,
        transforms: bool = True,
    ) -> SceneWriter:
        """Return the scene of scene ``values`` (``scene_model``'s; a default for what lacks).

        ``cable_length``: the estimate's, when it is not the values' (a replay's EKF).
        """
        return cls(
            writer,
            values.get("box_size", default("box_size")),
            values.get("cable_length", default("cable_length"))
            if cable_length is None
            else cable_length,
            transforms=transforms,
            terrain=scene_terrain(values),
            buried=subsurface_markers(values),
        )

    def take(self, kind: str | None, log_ns: int, msg) -> None:
        """Take a decoded message of ``kind`` (``source_kind``; None is ignored)."""
        if kind == "state":
            transforms = self.scene.on_state(msg)
            if self.transforms:
                self.writer.write(TF_TOPIC, log_ns, tf_message_cdr(transforms))
            stamp = _stamp_ns(msg)
            if stamp >= self._next_markers_ns:
                self._next_markers_ns = stamp + self._period_ns
                markers = self.scene.markers()
                self.writer.write(MARKERS_TOPIC, log_ns, marker_array_cdr(markers, stamp))
        elif kind == "setpoint":
            self.scene.on_setpoint(msg)
        elif kind == "estimate":
            self.scene.on_estimate(msg)
