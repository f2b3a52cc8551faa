"""A recorded run as typed time series: everything the summary, figures and report need. ROS-free.

Everything comes from the bag (header stamps, not receive times), so ``slung report BAG`` rebuilds
exactly what ``slung run`` wrote.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
import pathlib

import numpy as np
import yaml

from slung_bringup.core.bagio import bag_topics, read_bag
from slung_bringup.core.topics import PARAMETERS_TOPIC
from slung_model.parameters import default
from slung_model.receivers import gga_quality
from slung_model.rotations import euler_from_quaternion, rotation_matrices
from slung_model.terrain import Terrain, terrain_from_parameters

AXES = ("x", "y", "z")


@dataclass
class EstimateSeries:
    """The EKF's estimates in stamp order (``SlungEstimate``), one row per estimate."""

    t: np.ndarray  # (N,) stamp [s]
    x: np.ndarray  # (N, 10) state of thesis eq. 4.28
    P: np.ndarray  # (N, 10, 10) its covariance
    relative: np.ndarray  # (N, 3) payload − drone, world-aligned [m]
    relative_covariance: np.ndarray  # (N, 3, 3)
    cable_model: np.ndarray  # (N,) the model the filter ran: taut | slack | resting

    @classmethod
    def empty(cls) -> EstimateSeries:
        """Return a series without estimates (a run without the EKF)."""
        return cls(
            np.zeros(0),
            np.zeros((0, 10)),
            np.zeros((0, 10, 10)),
            np.zeros((0, 3)),
            np.zeros((0, 3, 3)),
            np.zeros(0, dtype=object),
        )

    def __len__(self) -> int:
        return len(self.t)

    def within(self, start: float, end: float) -> EstimateSeries:
        """Return the estimates stamped in [start, end]."""
        keep = (self.t >= start) & (self.t <= end)
        return EstimateSeries(
            self.t[keep],
            self.x[keep],
            self.P[keep],
            self.relative[keep],
            self.relative_covariance[keep],
            self.cable_model[keep],
        )


@dataclass
class RunSeries:
    """Time series extracted from a bag."""

    t: np.ndarray
    drone: np.ndarray
    payload: np.ndarray
    rpy: np.ndarray
    swing: np.ndarray
    tension: np.ndarray
    slack: np.ndarray
    quaternion: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    setpoints: list[tuple[float, np.ndarray]] = field(default_factory=list)
    diagnostics: dict[str, dict[str, str]] = field(default_factory=dict)
    metadata: dict[str, str] = field(default_factory=dict)
    # stamp, log time, valid, x, y, z of each PayloadDetection
    detections: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    # drone v (3), payload v (3)
    velocity: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    estimates: EstimateSeries = field(default_factory=EstimateSeries.empty)
    # stamp, τx, τy, τz of each wrench command
    torque: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    # the run's configuration (``configuration.resolve_run``), empty for a bag recorded elsewhere
    configuration: dict = field(default_factory=dict)
    # the EKF's ground readings (``slung/ground``): t, x, y, ground z, its σ, the antenna's
    # height above it and its σ
    grounds: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)))
    # the GNSS fixes (outdoors): stamp, NMEA GGA quality (``receivers.gga_quality``)
    fixes: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))

    def fix_quality_at(self, t: np.ndarray) -> np.ndarray:
        """Return GGA's fix quality at times ``t``: the newest fix's at or before each time.

        8 (NMEA's "simulation") in a bag without fixes (the lab); 6 ("estimated": the EKF's
        position carried without a fix) before the first fix and after a fix older than a second
        (an outage).
        """
        t = np.asarray(t, dtype=float)
        if not len(self.fixes):
            return np.full(len(t), 8, dtype=int)
        index = np.searchsorted(self.fixes[:, 0], t, side="right") - 1
        quality = self.fixes[np.maximum(index, 0), 1].astype(int)
        stale = (index < 0) | (t - self.fixes[np.maximum(index, 0), 0] > 1.0)
        return np.where(stale, ESTIMATED_QUALITY, quality)

    def terrain(self) -> Terrain:
        """Return the run's ground (the plant's height field; flat for a bag without one)."""
        return terrain_from_parameters(self.configuration.get("nodes", {}).get("plant", {}))

    def antenna_height(self) -> np.ndarray:
        """Return the true height of the payload box's bottom above the ground under it [m]."""
        bottom = self.payload[:, 2] - 0.5 * float(self.plant_parameter("box_size")[2])
        return bottom - self.terrain().height_at(self.payload[:, 0], self.payload[:, 1])

    def plant_parameter(self, name: str):
        """Return the plant's value of ``name`` in this run (the shared default if unrecorded)."""
        plant = self.configuration.get("nodes", {}).get("plant", {})
        return plant[name] if name in plant else default(name)

    def _lerp(self, t: np.ndarray, values: np.ndarray) -> np.ndarray:
        return np.stack(
            [np.interp(t, self.t, values[:, i]) for i in range(values.shape[1])], axis=1
        )

    def truth_state(self, t: np.ndarray) -> np.ndarray:
        """Return the EKF's state vector (eq. 4.28) of the truth at times ``t``."""
        d, p, v = (
            self._lerp(t, self.drone),
            self._lerp(t, self.payload),
            self._lerp(t, self.velocity),
        )
        return np.column_stack([d, p[:, :2], v[:, :3], v[:, 3:5]])

    def relative_truth(self, t: np.ndarray) -> np.ndarray:
        """Return the true payload − drone (world-aligned) at times ``t`` (interpolated)."""
        return self._lerp(t, self.payload - self.drone)

    def payload_in_base_link(self, t: np.ndarray) -> np.ndarray:
        """Return the true payload − drone in base_link at times ``t`` (interpolated)."""
        rel = self.relative_truth(t)
        q = self._lerp(t, self.quaternion)
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        return np.einsum("nji,nj->ni", rotation_matrices(q), rel)

    def setpoint_at(self, t: np.ndarray) -> np.ndarray:
        """Return the setpoint (x, y, z) holding at each time of ``t``."""
        times = np.array([s[0] for s in self.setpoints])
        values = np.array([s[1] for s in self.setpoints])
        index = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1)
        return values[index]


def stamp_seconds(header) -> float:
    """Return a message header's stamp in seconds."""
    return header.stamp.sec + header.stamp.nanosec * 1e-9


def _vector(v) -> tuple[float, float, float]:
    return (v.x, v.y, v.z)


def _state_row(m) -> tuple[float, ...]:
    o = m.drone_orientation
    return (
        stamp_seconds(m.header),
        *_vector(m.drone_position),
        *_vector(m.payload_position),
        o.w,
        o.x,
        o.y,
        o.z,
        m.swing_angle,
        m.cable_tension,
        float(m.cable_slack),
        *_vector(m.drone_velocity),
        *_vector(m.payload_velocity),
    )


def estimate_series(rows: list) -> EstimateSeries:
    """Return the series of (t, x, P, relative, relative covariance, model) rows, by stamp."""
    if not rows:
        return EstimateSeries.empty()
    rows = sorted(rows, key=lambda e: e[0])
    return EstimateSeries(
        np.array([r[0] for r in rows]),
        np.array([r[1] for r in rows]),
        np.array([r[2] for r in rows]),
        np.array([r[3] for r in rows]),
        np.array([r[4] for r in rows]),
        np.array([r[5] for r in rows], dtype=object),
    )


#: The message types a run's series is made of (the others, IMU and motor commands, clouds,
#: markers, are not decoded at all).
SERIES_TYPES = (
    "geometry_msgs/msg/WrenchStamped",
    "slung_msgs/msg/SlungEstimate",
    "slung_msgs/msg/PayloadDetection",
    "slung_msgs/msg/SlungState",
    "slung_msgs/msg/GroundEstimate",
    "diagnostic_msgs/msg/DiagnosticArray",
    "sensor_msgs/msg/NavSatFix",
)


def series_topics(bag: str | pathlib.Path) -> list[str]:
    """Return the topics of ``bag`` that ``load_series`` reads (by type, whatever the names)."""
    return [
        topic
        for topic, msgtype in bag_topics(pathlib.Path(bag)).items()
        if msgtype in SERIES_TYPES or topic == PARAMETERS_TOPIC or topic.endswith("slung/setpoint")
    ]


#: NMEA GGA's fix quality 6, "estimated (dead reckoning)": a position with no fix behind it.
ESTIMATED_QUALITY = 6


def load_series(bag: str | pathlib.Path) -> RunSeries:
    """Read the state, setpoints, detections, estimates and last diagnostics from ``bag``."""
    rows, setpoints, diagnostics, detections, estimates, torques = [], {}, {}, [], [], []
    grounds, fixes = [], []
    configuration = {}
    for item in read_bag(bag, series_topics(bag)):
        m = item.msg
        if item.topic == PARAMETERS_TOPIC:
            configuration = yaml.safe_load(m.data) or {}
        elif item.msgtype == "geometry_msgs/msg/WrenchStamped":
            torques.append((stamp_seconds(m.header), *_vector(m.wrench.torque)))
        elif item.msgtype == "slung_msgs/msg/SlungEstimate":
            estimates.append(
                (
                    stamp_seconds(m.header),
                    np.array(m.state),
                    np.array(m.covariance).reshape(10, 10),
                    np.array(_vector(m.payload_relative)),
                    np.array(m.payload_relative_covariance).reshape(3, 3),
                    getattr(m, "cable_model", "") or "taut",  # bags from before the field
                )
            )
        elif item.msgtype == "slung_msgs/msg/PayloadDetection":
            detections.append(
                (
                    stamp_seconds(m.header),
                    item.log_time_ns * 1e-9,
                    float(m.valid),
                    *_vector(m.centroid),
                )
            )
        elif item.msgtype == "slung_msgs/msg/SlungState":
            rows.append(_state_row(m))
        elif item.msgtype == "slung_msgs/msg/GroundEstimate":
            grounds.append(
                (
                    stamp_seconds(m.header),
                    *_vector(m.point),
                    m.height_sigma,
                    m.antenna_height,
                    m.antenna_height_sigma,
                )
            )
        elif item.topic.endswith("slung/setpoint"):
            setpoints[stamp_seconds(m.header)] = np.array(_vector(m.pose.position))
        elif item.msgtype == "sensor_msgs/msg/NavSatFix":
            sigma = math.sqrt(max(m.position_covariance[0], m.position_covariance[4], 0.0))
            fixes.append((stamp_seconds(m.header), gga_quality(m.status.status, sigma)))
        elif item.msgtype == "diagnostic_msgs/msg/DiagnosticArray":
            for status in m.status:
                diagnostics[status.name.rsplit("/", 1)[-1]] = {
                    kv.key: kv.value for kv in status.values
                }
    if not rows:
        raise ValueError(f"{bag}: no slung_msgs/msg/SlungState messages: not a slung run")
    data = np.array(sorted(rows))
    _, unique = np.unique(data[:, 0], return_index=True)
    data = data[unique]
    return RunSeries(
        t=data[:, 0],
        drone=data[:, 1:4],
        payload=data[:, 4:7],
        rpy=np.stack(euler_from_quaternion(*data[:, 7:11].T), axis=1),
        swing=data[:, 11],
        tension=data[:, 12],
        slack=data[:, 13] > 0.5,
        quaternion=data[:, 7:11],
        setpoints=sorted(setpoints.items()),
        diagnostics=diagnostics,
        metadata=bag_metadata(bag),
        detections=np.array(sorted(detections)) if detections else np.zeros((0, 6)),
        velocity=data[:, 14:20],
        estimates=estimate_series(estimates),
        torque=np.array(sorted(torques)) if torques else np.zeros((0, 4)),
        configuration=configuration,
        grounds=np.array(sorted(grounds)) if grounds else np.zeros((0, 7)),
        fixes=np.array(sorted(fixes)) if fixes else np.zeros((0, 2)),
    )


def bag_metadata(bag: str | pathlib.Path) -> dict[str, str]:
    """Return the ``custom_data`` of the bag's metadata.yaml (empty if it has none)."""
    path = pathlib.Path(bag) / "metadata.yaml"
    if not path.exists():
        return {}
    info = yaml.safe_load(path.read_text()).get("rosbag2_bagfile_information", {})
    return dict(info.get("custom_data") or {})
