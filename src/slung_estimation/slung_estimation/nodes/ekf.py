"""``slung_estimation ekf``: the drone + payload EKF of thesis §4.2 / §4.3.2 as a node.

Subscribes ``slung/mocap/pose`` (drone position; with ``sensing: outdoor`` ``slung/gnss/fix``,
``sensor_msgs/NavSatFix`` through ``datum`` into ``map``, refused when it is no measurement — see
``core.gnss`` — and counted), ``slung/imu`` (attitude, to turn throttles into world forces and
detections into world-aligned offsets; with ``accel_noise`` its accelerometer is a measurement
too), ``slung/motor_cmd`` (throttles → u of eq. 4.29) and ``slung/payload/detection`` (LiDAR
centroid in base_link). Publishes ``slung/estimate`` (SlungEstimate), ``slung/payload/relative``
(PointStamped, payload − drone, world-aligned axes, frame ``map``) and ``slung/odometry``
(``nav_msgs/Odometry``, the drone in ``map``: what the controllers fly on outdoors) after each
processed pose and detection, ``slung/ground`` (GroundEstimate: the ground the detection carried,
in map, with the estimate at it, or after it when the payload was not found),
``slung/estimate/progress`` (EstimateProgress: processed through which stamp, after how many
estimates and grounds; the lqi and terrain-following controllers wait on it in lockstep) and
``/diagnostics``. Measurements are applied at their own stamps, in stamp order, after ``lag`` (see
the core); at the end of a run (SIGINT, or the runner's wind-down) the ones still queued are
applied and published too.
"""

from __future__ import annotations

from geometry_msgs.msg import PointStamped, PoseStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, NavSatFix

from slung_model.frames import BASE_FRAME, MAP_FRAME
from slung_model.geodesy import Datum
from slung_msgs.msg import (
    EstimateProgress,
    GroundEstimate,
    MotorCommand,
    PayloadDetection,
    SlungEstimate,
)
from slung_ros.diagnostics import Diagnostics
from slung_ros.executors import QuietClock, run_node
from slung_ros.guarded import GuardedNode
from slung_ros.parameters import declare_parameters
from slung_ros.qos import DEEP_QOS, stream_qos
from slung_ros.serialized import IMU_FIELDS, MOTOR_FIELDS, FixedLayout
from slung_ros.stamps import from_time_msg, to_time_msg

from ..core.config import PRESET_PARAMETER, ekf_parameters, front_end
from ..core.gnss import REFUSALS, GnssGate, GnssRefusal
from ..messages import (
    estimate_message,
    ground_message,
    ground_observation,
    odometry_message,
    relative_point,
)


class EkfNode(GuardedNode):
    """Messages → ``EstimatorFrontEnd`` (what ``slung replay`` drives too) → SlungEstimate."""

    NODE_NAME = "ekf"

    def __init__(self, **node_kwargs):
        super().__init__(self.NODE_NAME, **node_kwargs)
        preset = declare_parameters(self, [PRESET_PARAMETER])["preset"]
        p = declare_parameters(self, ekf_parameters(preset))
        self.front = front_end(p)
        self.counters = {"estimates": 0, "grounds": 0, "malformed": 0}
        self._gnss = None
        if p["sensing"] == "outdoor":
            self._gnss = GnssGate(Datum(*p["datum"]), p["gnss_max_range"])
            self.counters.update({reason: 0 for reason in REFUSALS}, gnss_fixes=0)
        qos = DEEP_QOS if p["lockstep"] else stream_qos(False)
        self._pub = self.create_publisher(SlungEstimate, "slung/estimate", stream_qos(True))
        self._rel_pub = self.create_publisher(
            PointStamped, "slung/payload/relative", stream_qos(True)
        )
        self._odometry_pub = self.create_publisher(Odometry, "slung/odometry", stream_qos(True))
        self._ground_pub = self.create_publisher(GroundEstimate, "slung/ground", stream_qos(True))
        self._progress_pub = self.create_publisher(
            EstimateProgress, "slung/estimate/progress", stream_qos(True)
        )
        self._progress_ns: int | None = None  # the last progress published
        self._diag = Diagnostics(self)
        self._next_diag_ns = 0
        self._restarts_reported = 0
        self.quiet = QuietClock()  # the runner drains the EKF until nothing comes
        # the 1 kHz topics are read from their bytes (no conversion to Python messages)
        imu, command = Imu(), MotorCommand()
        imu.header.frame_id = command.header.frame_id = BASE_FRAME
        self._imu_layout = FixedLayout(imu, IMU_FIELDS)
        self._motor_layout = FixedLayout(command, MOTOR_FIELDS)
        self.create_subscription(Imu, "slung/imu", self._on_imu, qos, raw=True)
        self.create_subscription(
            MotorCommand, "slung/motor_cmd", self._on_motor, DEEP_QOS, raw=True
        )
        self.create_subscription(
            PayloadDetection, "slung/payload/detection", self._on_detection, DEEP_QOS
        )
        # the poses last: a lockstep plant starts once its pose readers have matched, and the
        # endpoints are announced in the order they are created, so the others are known by then
        if self._gnss is None:
            self.create_subscription(PoseStamped, "slung/mocap/pose", self._on_pose, qos)
        else:
            self.create_subscription(NavSatFix, "slung/gnss/fix", self._on_fix, qos)
        self.get_logger().info(
            f"ekf ready: preset {preset}, model {p['model']}, L={p['cable_length']} m, "
            f"lag {p['lag']} s, drone on {'GNSS' if self._gnss else 'motion capture'}"
        )

    def finish(self) -> None:
        """Publish the estimates of every measurement still queued (the end of a run)."""
        self._publish(self.front.flush())

    def _on_imu(self, data: bytes) -> None:
        self.quiet.tick()
        fields = self._read(self._imu_layout, data, "IMU sample")
        if fields is not None:
            self._publish_if_processed(self.front.on_imu(fields[0], fields[1:5], fields[8:11]))

    def _on_motor(self, data: bytes) -> None:
        self.quiet.tick()
        fields = self._read(self._motor_layout, data, "motor command")
        if fields is not None:
            self._publish_if_processed(self.front.on_motor(fields[0], fields[1]))

    def _read(self, layout: FixedLayout, data: bytes, what: str) -> list | None:
        """Return a message's fields, or count and log bytes that are no such message."""
        try:
            return layout.read(data)
        except ValueError as exc:
            self.counters["malformed"] += 1
            self.get_logger().warn(
                f"rejected a malformed {what}: {exc}", throttle_duration_sec=1.0
            )
            return None

    def _on_pose(self, msg: PoseStamped) -> None:
        self.quiet.tick()
        p = msg.pose.position
        self._publish(self.front.on_pose(from_time_msg(msg.header.stamp), (p.x, p.y, p.z)))

    def _on_fix(self, msg: NavSatFix) -> None:
        """Take a GNSS fix into map with its covariance, or refuse it (counted, logged)."""
        self.quiet.tick()
        self.counters["gnss_fixes"] += 1
        fix = self._gnss.position(
            from_time_msg(msg.header.stamp),
            msg.latitude,
            msg.longitude,
            msg.altitude,
            msg.status.status,
            msg.position_covariance,
            msg.position_covariance_type,
        )
        if isinstance(fix, GnssRefusal):
            self.counters[fix.reason] += 1
            self.get_logger().warn(f"refused a GNSS fix: {fix.detail}", throttle_duration_sec=1.0)
            return
        self._publish(self.front.on_pose(fix.stamp_ns, fix.position, fix.covariance))

    def _on_detection(self, msg: PayloadDetection) -> None:
        self.quiet.tick()
        c = msg.centroid
        self._publish(
            self.front.on_detection(
                from_time_msg(msg.header.stamp),
                msg.valid,
                (c.x, c.y, c.z),
                from_time_msg(msg.scan_start),
                ground_observation(msg),
            )
        )

    def _publish_if_processed(self, estimates) -> None:
        """``_publish`` after an input (2 kHz): only if it let the filter process something."""
        if estimates or self.front.progress_ns != self._progress_ns:
            self._publish(estimates)

    def _publish(self, estimates) -> None:
        est = self.front.counter_source
        for e in estimates:
            msg = estimate_message(e, est)
            self._pub.publish(msg)
            self._rel_pub.publish(relative_point(msg))
            self._odometry_pub.publish(odometry_message(e, self.front.attitude_at(e.stamp_ns)))
            self.counters["estimates"] += 1
            if e.stamp_ns >= self._next_diag_ns:
                self._next_diag_ns = e.stamp_ns + 1_000_000_000
                c = est.counters
                bad = (
                    c["resets"] or c["late"] or c.get("pose_rejected", 0) or c["payload_rejected"]
                )
                self._diag.publish(
                    e.stamp_ns,
                    Diagnostics.WARN if bad else Diagnostics.OK,
                    f"nis {e.nis:.2f}, cable {e.cable}",
                    dict(c, **self.front.counters, **self.counters, cable_model=e.cable),
                )
        for reading in self.front.take_ground_readings():
            self._ground_pub.publish(ground_message(reading))
            self.counters["grounds"] += 1
        if len(self.front.restarts) > self._restarts_reported:
            self._report_restart()
        self._publish_progress()

    def _publish_progress(self) -> None:
        """Say how far the estimates got, when that moved on (after a pose or a detection)."""
        progress = self.front.progress_ns
        if progress is None or (self._progress_ns is not None and progress <= self._progress_ns):
            return
        self._progress_ns = progress
        msg = EstimateProgress(
            estimates=self.counters["estimates"], grounds=self.counters["grounds"]
        )
        msg.header.stamp = to_time_msg(max(progress, 0))
        msg.header.frame_id = MAP_FRAME
        self._progress_pub.publish(msg)

    def _report_restart(self) -> None:
        """Say, once per restart, why the filter starts again from the next pose."""
        self._restarts_reported = len(self.front.restarts)
        why = self.front.restarts[-1]
        self.get_logger().error(f"filter restarted at the next pose: {why}")
        self._diag.report_error(f"filter restarted: {why}", {"restarts": self._restarts_reported})

    def on_callback_error(self, exc: Exception) -> None:
        """Start the filter again from the next valid pose and detection (a callback failed)."""
        self.front.restart(f"{type(exc).__name__}: {exc}")


def main(args=None) -> int:
    """``ros2 run slung_estimation ekf``."""
    return run_node(EkfNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
