"""The EKF's outputs as messages and the ground a detection carries, for the node and the replay.

``slung_msgs/SlungEstimate``, ``GroundEstimate``, the drone's ``nav_msgs/Odometry``; the ground
fields of ``PayloadDetection``.
"""

from __future__ import annotations

from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
import numpy as np

from slung_model.frames import BASE_FRAME, MAP_FRAME
from slung_model.rotations import rotation_matrix
from slung_msgs.msg import GroundEstimate, SlungEstimate
from slung_ros.stamps import to_time_msg

from .core.estimator import Estimate
from .core.ground import GroundObservation, GroundReading
from .core.measurements import payload_relative


def estimate_message(e: Estimate, est) -> SlungEstimate:
    """SlungEstimate of one processed estimate (its counters as they stood after its update)."""
    msg = SlungEstimate()
    msg.header.stamp = to_time_msg(e.stamp_ns)
    msg.header.frame_id = MAP_FRAME
    msg.state = e.x[:10].tolist()  # the 10 states of eq. 4.28 (an augmented filter has more)
    msg.covariance = e.P[:10, :10].ravel().tolist()
    rel, rel_cov = payload_relative(e, est.config.params.cable_length)
    c = {"pose_accepted": 0, "pose_rejected": 0, **(e.counters or est.counters)}
    msg.payload_relative.x, msg.payload_relative.y, msg.payload_relative.z = rel.tolist()
    msg.payload_relative_covariance = rel_cov.ravel().tolist()
    msg.nis = float(e.nis)
    msg.pose_updates_accepted, msg.pose_updates_rejected = c["pose_accepted"], c["pose_rejected"]
    msg.payload_updates_accepted, msg.payload_updates_rejected = (
        c["payload_accepted"],
        c["payload_rejected"],
    )
    msg.late_measurements, msg.resets = c["late"], c["resets"]
    msg.cable_model = e.cable
    msg.model_errors = c.get("model_errors", 0)
    msg.has_disturbance = len(e.x) >= 15  # the augmented filter's forces
    msg.disturbance = e.x[10:15].tolist() if msg.has_disturbance else [0.0] * 5
    return msg


def odometry_message(e: Estimate, quaternion) -> Odometry:
    """Return the drone's state of an estimate as ``nav_msgs/Odometry`` (map → base_link).

    Position and its covariance from the filter; the orientation is the IMU's attitude at the
    stamp (``quaternion`` w, x, y, z; None: identity), its covariance not carried (zeros); the
    twist in ``base_link`` as REP-105 has it: the velocity rotated into the body, its covariance
    likewise.
    """
    msg = Odometry()
    msg.header.stamp = to_time_msg(e.stamp_ns)
    msg.header.frame_id = MAP_FRAME
    msg.child_frame_id = BASE_FRAME
    q = [1.0, 0.0, 0.0, 0.0] if quaternion is None else [float(v) for v in quaternion]
    p = msg.pose.pose
    p.position.x, p.position.y, p.position.z = e.x[0:3].tolist()
    p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z = q
    pose_cov = np.zeros((6, 6))
    pose_cov[:3, :3] = e.P[0:3, 0:3]
    msg.pose.covariance = pose_cov.ravel().tolist()
    into_body = rotation_matrix(q).T
    v = msg.twist.twist.linear
    v.x, v.y, v.z = (into_body @ e.x[5:8]).tolist()
    twist_cov = np.zeros((6, 6))
    twist_cov[:3, :3] = into_body @ e.P[5:8, 5:8] @ into_body.T
    msg.twist.covariance = twist_cov.ravel().tolist()
    return msg


def relative_point(msg: SlungEstimate) -> PointStamped:
    """Return an estimate's payload − drone offset as ``slung/payload/relative`` carries it."""
    point = PointStamped()
    point.header = msg.header
    r = msg.payload_relative
    point.point.x, point.point.y, point.point.z = r.x, r.y, r.z
    return point


def ground_observation(detection) -> GroundObservation | None:
    """Return the ground a PayloadDetection carries (rclpy's or a bag's), None if it has none.

    Bags recorded before the ground fields carry none.
    """
    if not getattr(detection, "ground_valid", False):
        return None
    p, n = detection.ground_point, detection.ground_normal
    return GroundObservation(
        np.array([p.x, p.y, p.z]),
        np.array([n.x, n.y, n.z]),
        float(detection.ground_sigma),
        int(detection.ground_points),
    )


def ground_message(reading: GroundReading) -> GroundEstimate:
    """Return the GroundEstimate of one ground reading (frame map)."""
    msg = GroundEstimate(
        height_sigma=reading.height_sigma,
        antenna_height=reading.antenna_height,
        antenna_height_sigma=reading.antenna_height_sigma,
        points=reading.points,
    )
    msg.header.stamp = to_time_msg(reading.stamp_ns)
    msg.header.frame_id = MAP_FRAME
    msg.point.x, msg.point.y, msg.point.z = (float(v) for v in reading.point)
    msg.normal.x, msg.normal.y, msg.normal.z = (float(v) for v in reading.normal)
    return msg
