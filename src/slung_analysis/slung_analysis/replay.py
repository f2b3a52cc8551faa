"""``slung replay BAG``: the recorded sensor topics through the estimator core, offline (no DDS).

The bag's IMU, motor commands, drone poses and payload detections are fed, in log-time order, to
the same ``EstimatorFrontEnd`` the ``ekf`` node uses. Its parameters come from the run's
configuration recorded in the bag (``core.configuration``), then ``--set ekf.<name>=value`` on
top; a bag recorded elsewhere, without that record, gets the node's defaults and a warning.
``remap`` renames topics as they are read (a mocap's pose topic → ``/slung/mocap/pose``); a bag
with point clouds but no detections (a real VLP-16 driver's ``/velodyne_points`` remapped to
``/slung/lidar/points``) is tracked first by the tracker core with the recorded (or default)
tracker parameters. A new bag holds every original topic except the old estimates and
configuration, plus the new estimates, relative positions (and detections) and configuration;
its summary compares them with the recorded truth. A bag that cannot be read whole is read as far
as it goes, with a warning.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import pathlib
import sys
import time
from typing import Any

from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import String

from slung_analysis.core.series import bag_metadata
from slung_bringup.core.bagio import BagWriter, QosSpec, bag_topics, read_raw, typestore
from slung_bringup.core.configuration import bag_configuration, configuration_yaml, differences
from slung_bringup.core.scene import (
    MARKERS_TOPIC,
    TF_TOPIC,
    SceneWriter,
    scene_model,
    source_kind,
)
from slung_bringup.core.topics import (
    CUSTOM_DATA_KEY,
    GRAPH_TOPICS,
    PARAMETERS_TOPIC,
    PARAMETERS_TYPE,
)
from slung_estimation.core.config import EKF_PARAMETERS, ekf_table, front_end
from slung_estimation.core.front_end import EstimatorFrontEnd
from slung_estimation.messages import (
    estimate_message,
    ground_message,
    ground_observation,
    relative_point,
)
from slung_lidar.core.config import TRACKER_PARAMETERS, build_tracker
from slung_lidar.messages import detect, detection_message
from slung_model.parameters import resolve_parameters

SENSOR_TYPES = (
    "sensor_msgs/msg/Imu",
    "slung_msgs/msg/MotorCommand",
    "geometry_msgs/msg/PoseStamped",
    "slung_msgs/msg/PayloadDetection",
)
DETECTION_TOPIC = "/slung/payload/detection"
GROUND_TOPIC = "/slung/ground"
CLOUD_TOPIC = "/slung/lidar/points"
REPLACED = (
    "/slung/estimate",
    "/slung/payload/relative",
    GROUND_TOPIC,
    PARAMETERS_TOPIC,
    MARKERS_TOPIC,
)


@dataclass
class ReplayPlan:
    """How a bag is replayed: the parameters taken and where they came from."""

    ekf: dict[str, Any]
    tracker: dict[str, Any] | None  # set when the bag's clouds are tracked anew
    configuration: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def parse_remap(texts: list[str]) -> dict[str, str]:
    """Return ``{FROM: TO}`` of ``FROM:=TO`` texts (ROS's remapping syntax); ValueError if bad."""
    remap = {}
    for text in texts:
        source, sep, target = text.partition(":=")
        if not sep or not source or not target:
            raise ValueError(f"remap '{text}' must read FROM:=TO")
        remap["/" + source.lstrip("/")] = "/" + target.lstrip("/")
    return remap


def plan_replay(
    bag: pathlib.Path,
    overrides: dict[str, Any],
    remap: dict[str, str],
    tracker_overrides: dict[str, Any] | None = None,
) -> ReplayPlan:
    """Return the parameters a replay of ``bag`` uses: the recorded ones, overrides on top."""
    tracker_overrides = tracker_overrides or {}
    recorded = bag_configuration(bag)
    notes = []
    if recorded is None:
        recorded = {"nodes": {}}
        notes.append(
            f"warning: {bag} carries no run configuration: the ekf (and tracker) defaults are "
            f"used ({', '.join(f'{s.name}={s.default}' for s in EKF_PARAMETERS)})"
        )
    nodes = recorded.setdefault("nodes", {})
    ekf, taken = ekf_values(nodes.get("ekf", {}), overrides)
    if taken:
        notes.append(f"ekf parameters from the bag: {_listed(taken)}")
    if overrides:
        notes.append(f"ekf parameters from --set: {_listed(overrides)}")
    topics = {remap.get(t, t): msgtype for t, msgtype in bag_topics(bag).items()}
    tracker = None
    if DETECTION_TOPIC not in topics and topics.get(CLOUD_TOPIC) == "sensor_msgs/msg/PointCloud2":
        tracker = resolve_parameters(
            TRACKER_PARAMETERS, {**nodes.get("tracker", {}), **tracker_overrides}, "tracker"
        )
        notes.append(f"no detections in the bag: tracking {CLOUD_TOPIC} anew")
    nodes["ekf"] = ekf
    if tracker is not None:
        nodes["tracker"] = tracker
    return ReplayPlan(ekf, tracker, recorded, notes)


def ekf_values(
    recorded: dict[str, Any], overrides: dict[str, Any]
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Return (the replay's ekf values, what it took from the bag) for ``overrides`` on top.

    The bag keeps every resolved value; what its run set on top of its preset's defaults is
    taken, so that ``--set ekf.preset=...`` changes the rest and explicit values stay.
    """
    recorded_preset = str(recorded.get("preset", "thesis"))
    preset = str(overrides.get("preset", recorded_preset))
    taken = differences(recorded, ekf_table(recorded_preset))
    taken.pop("preset", None)
    values = resolve_parameters(ekf_table(preset), {**taken, "preset": preset, **overrides}, "ekf")
    return values, taken


def _listed(values: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in sorted(values.items()))


def replay(
    bag: pathlib.Path,
    out_bag: pathlib.Path,
    overrides: dict[str, Any],
    remap: dict[str, str] | None = None,
    tracker_overrides: dict[str, Any] | None = None,
) -> dict[str, int]:
    """Run the estimator over ``bag`` and write ``out_bag``; returns message counts.

    ``overrides`` are ekf parameters, ``tracker_overrides`` the tracker's (when clouds are
    tracked anew).
    """
    began = time.monotonic()
    remap = remap or {}
    plan = plan_replay(bag, dict(overrides), remap, tracker_overrides)
    for note in plan.notes:
        print(f"slung replay: {note}", file=sys.stderr)
    store = typestore()
    front = front_end(plan.ekf)
    tracker = build_tracker(plan.tracker) if plan.tracker is not None else None
    writer = BagWriter(out_bag)
    known = {t.name.lstrip("/"): t.qos for t in GRAPH_TOPICS}
    counts = {"in": 0, "estimates": 0, "detections": 0}
    try:
        text = configuration_yaml(plan.configuration)
        writer.add_topic(PARAMETERS_TOPIC, PARAMETERS_TYPE, QosSpec(True, True, 1))
        writer.write(PARAMETERS_TOPIC, 0, serialize_message(String(data=text)))
        writer.set_custom_data(CUSTOM_DATA_KEY, text)
        recorded_tf = any(remap.get(t, t) == TF_TOPIC for t in bag_topics(bag))
        scene = scene_writer(writer, plan.configuration, plan.ekf, transforms=not recorded_tf)
        writer.add_topic("/slung/estimate", "slung_msgs/msg/SlungEstimate")
        writer.add_topic("/slung/payload/relative", "geometry_msgs/msg/PointStamped")
        writer.add_topic(GROUND_TOPIC, "slung_msgs/msg/GroundEstimate")
        if tracker is not None:
            writer.add_topic(DETECTION_TOPIC, "slung_msgs/msg/PayloadDetection")
        for topic, msgtype, log_ns, raw in read_raw(bag):
            topic = remap.get(topic, topic)
            counts["in"] += 1
            if topic in REPLACED:
                continue
            if topic not in writer.counts:
                writer.add_topic(topic, msgtype, known.get(topic.lstrip("/"), QosSpec(depth=200)))
            writer.write(topic, log_ns, raw)
            kind = source_kind(topic)
            if kind in ("state", "setpoint"):
                scene.take(kind, log_ns, store.deserialize_cdr(raw, msgtype))
            if tracker is not None and topic == CLOUD_TOPIC:
                stamp, detection, _ = detect(tracker, deserialize_message(raw, PointCloud2))
                message = detection_message(stamp, detection)
                writer.write(DETECTION_TOPIC, log_ns, serialize_message(message))
                counts["detections"] += 1
                estimates = feed(front, "slung_msgs/msg/PayloadDetection", message)
                counts["estimates"] += write_estimates(writer, front, estimates, scene)
            elif is_estimator_input(topic, msgtype):
                estimates = feed(front, msgtype, store.deserialize_cdr(raw, msgtype))
                counts["estimates"] += write_estimates(writer, front, estimates, scene)
        counts["estimates"] += write_estimates(writer, front, front.flush(), scene)
        for key, value in replay_identity(bag, time.monotonic() - began).items():
            writer.set_custom_data(key, value)
    finally:
        writer.close()
    return counts


#: What a replayed bag keeps of the run it replays (its metadata.yaml's custom_data).
IDENTITY_KEYS = ("scenario", "controller", "seed", "graph")


def replay_identity(source: pathlib.Path, wall_time_s: float) -> dict[str, str]:
    """Return the replayed bag's identity: the source run's, the source bag, the replay's time."""
    recorded = bag_metadata(source)
    identity = {k: recorded[k] for k in IDENTITY_KEYS if k in recorded}
    return identity | {"replayed_from": str(source), "wall_time_s": f"{wall_time_s:.3f}"}


def is_estimator_input(topic: str, msgtype: str) -> bool:
    """Whether the ekf node takes this topic: IMU, motor commands, the mocap pose, detections."""
    return msgtype in SENSOR_TYPES and (
        msgtype != "geometry_msgs/msg/PoseStamped" or topic.endswith("mocap/pose")
    )


def feed(front: EstimatorFrontEnd, msgtype: str, m) -> list:
    """One decoded message into the front end, as the ekf node's callbacks do."""
    stamp = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
    if msgtype == "sensor_msgs/msg/Imu":
        q, f = m.orientation, m.linear_acceleration
        return front.on_imu(stamp, (q.w, q.x, q.y, q.z), (f.x, f.y, f.z))
    elif msgtype == "slung_msgs/msg/MotorCommand":
        return front.on_motor(stamp, m.throttle)
    elif msgtype == "geometry_msgs/msg/PoseStamped":
        p = m.pose.position
        return front.on_pose(stamp, (p.x, p.y, p.z))
    elif msgtype == "slung_msgs/msg/PayloadDetection":
        c = m.centroid
        start = getattr(m, "scan_start", None)  # bags recorded before the field: None
        scan = start.sec * 1_000_000_000 + start.nanosec if start is not None else None
        return front.on_detection(
            stamp, bool(m.valid), (c.x, c.y, c.z), scan, ground_observation(m)
        )
    return []


def scene_writer(
    writer: BagWriter, configuration: dict, ekf: dict, transforms: bool = True
) -> SceneWriter:
    """Return the scene of the replayed bag: the plant's box, the replayed EKF's cable.

    ``transforms``: compute ``/tf`` too (the bag has none; a recorded one is copied instead).
    """
    return SceneWriter.from_values(
        writer, scene_model(configuration), ekf["cable_length"], transforms=transforms
    )


def write_estimates(
    writer: BagWriter, front: EstimatorFrontEnd, estimates, scene: SceneWriter | None = None
) -> int:
    """Serialize estimates exactly as the node publishes them (and show them in ``scene``)."""
    for e in estimates:
        msg = estimate_message(e, front.counter_source)
        writer.write("/slung/estimate", e.stamp_ns, serialize_message(msg))
        if scene is not None:
            scene.take("estimate", e.stamp_ns, msg)
        writer.write("/slung/payload/relative", e.stamp_ns, serialize_message(relative_point(msg)))
    for reading in front.take_ground_readings():
        writer.write(GROUND_TOPIC, reading.stamp_ns, serialize_message(ground_message(reading)))
    return len(estimates)
