"""``slung_estimation ekf``: the drone + payload EKF of thesis §4.2 / §4.3.2 as a node.

Subscribes ``slung/mocap/pose`` (drone position), ``slung/imu`` (attitude, to turn throttles into
world forces and detections into world-aligned offsets), ``slung/motor_cmd`` (throttles → u of
eq. 4.29) and ``slung/payload/detection`` (LiDAR centroid in base_link). Publishes
``slung/estimate`` (SlungEstimate) and ``slung/payload/relative`` (PointStamped, payload − drone,
world-aligned axes, frame ``map``) at each processed measurement, and ``/diagnostics``.
Measurements are applied at their own stamps, in stamp order, after ``lag`` (see the core).
"""
from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PointStamped, PoseStamped
from rclpy.node import Node
from sensor_msgs.msg import Imu
from slung_msgs.msg import MotorCommand, PayloadDetection, SlungEstimate

from slung_sim.core.dynamics import SlungParams
from slung_sim.nodes.common import (DEEP_QOS, physical, Diagnostics, ParameterRangeError, ParamSpec, declare_parameters, from_time_msg,
                                    run_node, stream_qos, to_time_msg)

from ..core.estimator import Estimate, EstimatorConfig, EstimatorFrontEnd, PendulumConfig, payload_relative

EKF_PARAMETERS = (
    *physical("drone_mass", "payload_mass", "cable_length", "damping", "gravity", "kf"),
    ParamSpec("input_noise", [4.9e-3, 4.9e-3, 4.9e-3, 1.44e-2, 1.44e-2],
              "W: variance of the force inputs Fdx Fdy Fdz Fpx Fpy [N^2] (thesis eq. 4.34)", 0.0, 1e3, 5),
    ParamSpec("pose_noise", [1e-6, 1e-6, 1e-6], "R of the drone position [m^2] (eq. 4.32)", 1e-12, 1.0, 3),
    ParamSpec("payload_noise", [8e-5, 9e-6], "R of the payload x, y relative position [m^2] (eq. 4.32)", 1e-12, 1.0, 2),
    ParamSpec("lag", 0.15, "measurements wait this long for older ones [s]", 0.0, 5.0),
    ParamSpec("max_step", 0.005, "longest prediction step [s]", 1e-4, 0.1),
    ParamSpec("gate_probability", 0.9999, "chi-square gate of the innovations", 0.5, 1.0),
    ParamSpec("lockstep", True, "reliable, deep queues (lockstep) instead of sensor-data QoS"),
    ParamSpec("model", "slung", "slung: 10-state drone + payload (eq. 4.28); pendulum: 4-state rig (eq. 4.17)"),
)


class EkfNode(Node):
    """Messages → ``EstimatorFrontEnd`` (the same object ``slung replay`` drives) → SlungEstimate."""

    NODE_NAME = "ekf"

    def __init__(self, **node_kwargs):
        super().__init__(self.NODE_NAME, **node_kwargs)
        p = declare_parameters(self, EKF_PARAMETERS)
        self.front = front_end(p)
        self.counters = {"estimates": 0}
        qos = DEEP_QOS if p["lockstep"] else stream_qos(False)
        self._pub = self.create_publisher(SlungEstimate, "slung/estimate", stream_qos(True))
        self._rel_pub = self.create_publisher(PointStamped, "slung/payload/relative", stream_qos(True))
        self._diag = Diagnostics(self)
        self._next_diag_ns = 0
        self.create_subscription(Imu, "slung/imu", self._on_imu, qos)
        self.create_subscription(PoseStamped, "slung/mocap/pose", self._on_pose, qos)
        self.create_subscription(MotorCommand, "slung/motor_cmd", self._on_motor, DEEP_QOS)
        self.create_subscription(PayloadDetection, "slung/payload/detection", self._on_detection, DEEP_QOS)
        self.get_logger().info(f"ekf ready: 10-state model, L={p['cable_length']} m, lag {p['lag']} s")

    def _on_imu(self, msg: Imu) -> None:
        q = msg.orientation
        self.front.on_imu(from_time_msg(msg.header.stamp), (q.w, q.x, q.y, q.z))

    def _on_motor(self, msg: MotorCommand) -> None:
        self.front.on_motor(from_time_msg(msg.header.stamp), np.asarray(msg.throttle))

    def _on_pose(self, msg: PoseStamped) -> None:
        p = msg.pose.position
        self._publish(self.front.on_pose(from_time_msg(msg.header.stamp), (p.x, p.y, p.z)))

    def _on_detection(self, msg: PayloadDetection) -> None:
        c = msg.centroid
        self._publish(self.front.on_detection(from_time_msg(msg.header.stamp), msg.valid, (c.x, c.y, c.z)))

    def _publish(self, estimates) -> None:
        est = self.front.counter_source
        for e in estimates:
            msg = estimate_message(e, est)
            self._pub.publish(msg)
            point = PointStamped()
            point.header = msg.header
            point.point.x, point.point.y, point.point.z = msg.payload_relative.x, msg.payload_relative.y, msg.payload_relative.z
            self._rel_pub.publish(point)
            self.counters["estimates"] += 1
            if e.stamp_ns >= self._next_diag_ns:
                self._next_diag_ns = e.stamp_ns + 1_000_000_000
                c = est.counters
                bad = c["resets"] or c["late"] or c.get("pose_rejected", 0) or c["payload_rejected"]
                self._diag.publish(e.stamp_ns, Diagnostics.WARN if bad else Diagnostics.OK,
                                   f"nis {e.nis:.2f}", dict(c, **self.front.counters, **self.counters))


def front_end(p: dict) -> EstimatorFrontEnd:
    """The estimator front end the parameters ask for (also used by ``slung replay``)."""
    if p["model"] not in ("slung", "pendulum"):
        raise ParameterRangeError(f"parameter 'model' must be 'slung' or 'pendulum', got '{p['model']}'")
    config = estimator_config(p)
    pendulum = PendulumConfig(config.params, gate_probability=p["gate_probability"]) if p["model"] == "pendulum" else None
    return EstimatorFrontEnd(config, pendulum=pendulum)


def estimator_config(p: dict) -> EstimatorConfig:
    """The core configuration from the node's parameter values (also used by ``slung replay``)."""
    params = SlungParams(drone_mass=p["drone_mass"], payload_mass=p["payload_mass"],
                         cable_length=p["cable_length"], damping=p["damping"], gravity=p["gravity"])
    return EstimatorConfig(params, p["kf"], tuple(p["input_noise"]), tuple(p["pose_noise"]),
                           tuple(p["payload_noise"]), p["max_step"], p["lag"], p["gate_probability"])


def estimate_message(e: Estimate, est) -> SlungEstimate:
    """SlungEstimate of one processed estimate."""
    msg = SlungEstimate()
    msg.header.stamp = to_time_msg(e.stamp_ns)
    msg.header.frame_id = "map"
    msg.state = e.x.tolist()
    msg.covariance = e.P.ravel().tolist()
    rel, rel_cov = payload_relative(e, est.config.params.cable_length)
    c = {"pose_accepted": 0, "pose_rejected": 0, **est.counters}
    msg.payload_relative.x, msg.payload_relative.y, msg.payload_relative.z = rel.tolist()
    msg.payload_relative_covariance = rel_cov.ravel().tolist()
    msg.nis = float(e.nis)
    msg.pose_updates_accepted, msg.pose_updates_rejected = c["pose_accepted"], c["pose_rejected"]
    msg.payload_updates_accepted, msg.payload_updates_rejected = c["payload_accepted"], c["payload_rejected"]
    msg.late_measurements, msg.resets = c["late"], c["resets"]
    return msg


def main(args=None) -> int:
    """``ros2 run slung_estimation ekf``."""
    return run_node(EkfNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
