"""``slung_control controller``: position PID + attitude PD cascade (thesis §6.1.2) or SMC.

``mode`` io | fo: the cascade with Table 6.1's gains as defaults; smc: the sliding-mode controller
of ``slung_control.core.smc`` (its status reports the equivalent part as p_term, the switching
part as d_term). Gains are one parameter each (``x_kp``, ..., ``x_lam``, ``attitude_boundary``), so
a gains YAML from ``slung tune`` loads with ``--ros-args --params-file``.

Subscribes ``slung/mocap/pose`` (PoseStamped, map), ``slung/imu`` (Imu, base_link), the schedule
``slung/plan`` (nav_msgs/Path, latched) and ``slung/setpoint`` (PoseStamped, map); a setpoint holds
from its header stamp on, and both topics fill one table. In lockstep a sample waits while no
setpoint holds, or while a plan is published and has not come yet. Each IMU sample
triggers one control step: the wrench goes out on ``slung/wrench_cmd`` stamped with the IMU stamp
(the lockstep key), the internals on ``slung/controller/status``. A sample of a stamp already
answered (the plant re-sends its outputs when no command came in time) gets the same command again
without a second step of the law (``repeated_imu``); an older one is dropped (``stale_imu``).

A pose older than ``pose_timeout`` (sim s) relative to the IMU sample, or no pose yet, puts the
controller in failsafe (level attitude, hover thrust, diagnostic WARN); it recovers with fresh
data.
An IMU silent for ``imu_timeout`` gives failsafe commands from a sim-time timer.
Non-finite or malformed messages are rejected and counted.

Mode lqi also subscribes ``slung/estimate`` (SlungEstimate) and ``slung/estimate/progress``
(EstimateProgress). Its step at t flies on the newest estimate stamped ≤ t − ``estimate_delay``;
in lockstep it waits, the IMU sample held, until the EKF's progress says that estimate (or that
none is coming for it) has been published and received, so every layout flies the same commands.
A stale or rejected estimate hands over to drone-only control (``ControllerStatus``' counters).

With ``sensing: outdoor`` there is no motion capture: every mode flies on the EKF's
``slung/odometry`` (nav_msgs/Odometry), its positions fed at their stamps into a drone-state
filter on the accelerometer (``DroneStateFilter``) that gives the position at each step; in
lockstep a step waits on the EKF's progress as the lqi's does.

With ``height_reference: ground`` (terrain following, ``slung_control.core.terrain``, any mode) a
setpoint's z is the antenna's height above the ground: it subscribes ``slung/ground``
(GroundEstimate) and the progress, and waits in lockstep for the ground readings as for the
estimates.
"""

from __future__ import annotations

import bisect
import math
import time

from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry, Path
import numpy as np
from sensor_msgs.msg import Imu

from slung_model.frames import BASE_FRAME, MAP_FRAME
from slung_model.rotations import rotation_matrix
from slung_msgs.msg import ControllerStatus, EstimateProgress, GroundEstimate, SlungEstimate
from slung_ros.diagnostics import Diagnostics
from slung_ros.executors import run_node
from slung_ros.guarded import GuardedNode
from slung_ros.parameters import declare_parameters
from slung_ros.qos import PLAN_QOS, SETPOINT_QOS, stream_qos
from slung_ros.serialized import IMU_FIELDS, WRENCH_FIELDS, FixedLayout
from slung_ros.stamps import from_time_msg, to_time_msg

from ..core.config import (
    MODE_PARAMETER,
    build_config,
    build_terrain_following,
    controller_parameters,
)
from ..core.controller import ControllerOutput, make_controller
from ..core.feedback import DroneStateFilter, PayloadEstimate
from ..core.terrain import GroundPlane


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


#: How often a controller waiting in lockstep asks the graph whether a plan is published [s]
PLAN_QUERY_S = 0.5


class ControllerNode(GuardedNode):
    """Converts pose/IMU/setpoint messages for ``CascadeController`` and publishes its commands."""

    NODE_NAME = "controller"

    def __init__(self, **node_kwargs):
        super().__init__(self.NODE_NAME, **node_kwargs)
        mode = declare_parameters(self, [MODE_PARAMETER])["mode"]
        self.p = declare_parameters(self, controller_parameters(mode))
        self.p["mode"] = mode
        self.config = build_config(self.p)
        self.controller = make_controller(self.config)
        self._setpoint_times: list[int] = []
        self._setpoints: list[tuple[float, float, float]] = []
        self._plan_received = False  # slung/plan came (lockstep waits for it while published)
        self._plan_published, self._plan_checked_at = False, -math.inf  # the graph's last answer
        self._pose: tuple[int, list[float]] | None = None
        self._last_imu_ns: int | None = None
        self._last_imu: tuple[list[float], list[float]] | None = None
        self._in_failsafe = False
        self._starting = False  # the failsafe is the start's, before the first pose
        self._status_every_ns = int(1e9 / self.p["status_rate"])
        self._next_status_ns = 0
        self._next_diag_ns = 0
        self.counters = {
            "commands": 0,
            "failsafe_commands": 0,
            "failsafe_entries": 0,
            "rejected_pose": 0,
            "rejected_imu": 0,
            "rejected_setpoint": 0,
            "saturated_commands": 0,
            "waiting_for_setpoint": 0,
            "repeated_imu": 0,
            "stale_imu": 0,
            "rejected_estimate": 0,
            "rejected_ground": 0,
            "waits_for_estimate": 0,
            "resent_while_waiting": 0,
        }
        self._payload = mode == "lqi"  # flies on the EKF's estimate
        # outdoors the drone's position is the EKF's, through this filter (the lqi has its own)
        self._outdoor = self.p["sensing"] == "outdoor"
        c = self.config
        self._drone = (
            DroneStateFilter(c.velocity_bandwidth, c.pose_wait, c.operator.dt)
            if self._outdoor
            else None
        )
        self._odometry_received = 0
        self._terrain = build_terrain_following(self.p)  # or flies heights in map
        self._estimates_received = self._grounds_received = 0
        # (stamp processed through, estimates, ground readings published by then)
        self._progress: tuple[int, int, int] | None = None
        self._held: tuple | None = None  # an IMU sample waiting for its estimate (lockstep)
        self._first_pose_ns: int | None = None
        self._hold_z: float | None = None
        self._stale_ground_reported = 0
        # the stamp of the IMU sample last answered and the command sent for it (bytes)
        self._answered: tuple[int, bytes] | None = None
        lockstep = self.p["lockstep"]
        wrench = WrenchStamped()
        wrench.header.frame_id = BASE_FRAME
        self._wrench_layout = FixedLayout(wrench, WRENCH_FIELDS)  # published as bytes
        self._wrench_pub = self.create_publisher(
            WrenchStamped, "slung/wrench_cmd", stream_qos(True)
        )
        self._status_pub = self.create_publisher(
            ControllerStatus, "slung/controller/status", stream_qos(True)
        )
        self._diag = Diagnostics(self)
        # poses first: created first, so a pose and an IMU sample ready together are taken in that
        # order
        if self._outdoor:
            self.create_subscription(
                Odometry, "slung/odometry", self._on_odometry, stream_qos(lockstep)
            )
        else:
            self.create_subscription(
                PoseStamped, "slung/mocap/pose", self._on_pose, stream_qos(lockstep)
            )
        self.create_subscription(Path, "slung/plan", self._on_plan, PLAN_QOS)
        self.create_subscription(PoseStamped, "slung/setpoint", self._on_setpoint, SETPOINT_QOS)
        template = Imu()
        template.header.frame_id = BASE_FRAME
        self._imu_layout = FixedLayout(template, IMU_FIELDS)  # read from bytes: no conversion
        self.create_subscription(Imu, "slung/imu", self._on_imu, stream_qos(lockstep), raw=True)
        if self._payload:
            self.create_subscription(
                SlungEstimate, "slung/estimate", self._on_estimate, stream_qos(lockstep)
            )
        if self._terrain is not None:
            self.create_subscription(
                GroundEstimate, "slung/ground", self._on_ground, stream_qos(lockstep)
            )
        if self._payload or self._terrain is not None or self._outdoor:
            progress = "slung/estimate/progress"
            self.create_subscription(
                EstimateProgress, progress, self._on_progress, stream_qos(lockstep)
            )
        self.create_timer(self.p["imu_timeout"], self._on_watchdog)
        self.get_logger().info(
            f"controller ready: mode {mode}, {self.p['approximation']} "
            f"N={self.p['approximation_order']}, "
            f"hover feed-forward {'on' if self.p['hover_feedforward'] else 'off'}"
        )

    # Inputs ------------------------------------------------------------------------------
    def _on_pose(self, msg: PoseStamped) -> None:
        p, q = msg.pose.position, msg.pose.orientation
        if not _finite(p.x, p.y, p.z, q.w, q.x, q.y, q.z):
            self.counters["rejected_pose"] += 1
            self.get_logger().warn("rejected non-finite pose", throttle_duration_sec=1.0)
            return
        stamp = from_time_msg(msg.header.stamp)
        self._note_first_pose(stamp, p.z)
        if self._pose is None or stamp >= self._pose[0]:
            newer = self._pose is None or stamp > self._pose[0]  # not the plant's re-send
            self._pose = (stamp, [p.x, p.y, p.z])
            if self._payload and newer:
                self.controller.on_pose(stamp, self._pose[1])

    def _note_first_pose(self, stamp: int, z: float) -> None:
        """Keep the first pose's stamp and height (held by terrain following till a ground)."""
        if self._first_pose_ns is None:
            self._first_pose_ns = stamp
            self._hold_z = z

    def _on_odometry(self, msg: Odometry) -> None:
        """Outdoors: the EKF's drone position, into the drone filter(s) at its stamp."""
        self._odometry_received += 1
        p = msg.pose.pose.position
        if not _finite(p.x, p.y, p.z):
            self.counters["rejected_pose"] += 1
            self.get_logger().warn("rejected a non-finite odometry", throttle_duration_sec=1.0)
        else:
            stamp = from_time_msg(msg.header.stamp)
            self._note_first_pose(stamp, p.z)
            self._drone.add_pose(stamp, [p.x, p.y, p.z])
            if self._payload:
                self.controller.on_pose(stamp, [p.x, p.y, p.z])
        self._release_held()

    def _track_drone(self, stamp: int, quat, specific_force) -> None:
        """Outdoors: advance the drone filter to this step; its state is the pose flown on.

        The pose counts as taken when its last correction entered the filter (``pose_wait``
        after its stamp): ``pose_timeout`` then applies as to a motion-capture pose.
        """
        acceleration = rotation_matrix(quat) @ specific_force
        acceleration[2] -= self.config.gravity
        self._drone.predict(stamp, self.config.operator.dt, acceleration)
        if self._drone.position is not None:
            entered = self._drone.corrected_ns + self._drone.wait_ns
            self._pose = (entered, self._drone.position.tolist())

    def _on_estimate(self, msg: SlungEstimate) -> None:
        self._estimates_received += 1
        rel, state = msg.payload_relative, msg.state
        rate = (state[8] - state[5], state[9] - state[6])
        disturbance = tuple(msg.disturbance) if getattr(msg, "has_disturbance", False) else ()
        if not _finite(rel.x, rel.y, *rate, *disturbance):
            self.counters["rejected_estimate"] += 1
            self.get_logger().warn("rejected a non-finite estimate", throttle_duration_sec=1.0)
        else:
            self.controller.on_estimate(
                PayloadEstimate(
                    from_time_msg(msg.header.stamp),
                    (rel.x, rel.y),
                    rate,
                    msg.payload_updates_accepted,
                    msg.payload_updates_rejected,
                    msg.cable_model in ("", "taut"),
                    disturbance,
                )
            )
        self._release_held()

    def _on_ground(self, msg: GroundEstimate) -> None:
        self._grounds_received += 1
        p, n = msg.point, msg.normal
        if not (_finite(p.x, p.y, p.z, n.x, n.y, n.z) and n.z > 0.0):
            self.counters["rejected_ground"] += 1
            self.get_logger().warn(
                "rejected a non-finite ground reading", throttle_duration_sec=1.0
            )
        else:
            slope = (-n.x / n.z, -n.y / n.z)
            stamp = from_time_msg(msg.header.stamp)
            self._terrain.on_ground(GroundPlane(stamp, p.x, p.y, p.z, slope))
        self._release_held()

    def _on_progress(self, msg: EstimateProgress) -> None:
        stamp = from_time_msg(msg.header.stamp)
        if self._progress is None or stamp > self._progress[0]:
            self._progress = (stamp, msg.estimates, msg.grounds)
        self._release_held()

    def _estimate_ready(self, stamp_ns: int) -> bool:
        """Whether every estimate stamped ≤ stamp − delay is here (lockstep: the EKF said so).

        The EKF starts at a pose and estimates after it: in the lab nothing is waited for up to
        the first motion-capture pose (nor without one: then the command is the failsafe's).
        Outdoors the first pose is the EKF's own, as late as it comes: every step from
        ``estimate_delay`` on waits (a flight that never gets a fix waits, and says so).
        """
        waits = self._payload or self._terrain is not None or self._outdoor
        if not (waits and self.p["lockstep"]):
            return True
        needed = stamp_ns - int(round(self.p["estimate_delay"] * 1e9))
        if self._outdoor:
            # the poses are the EKF's: the first comes when it comes, so waited for from the start
            if needed < 0:
                return True
        elif self._first_pose_ns is None or needed <= self._first_pose_ns:
            return True
        if self._progress is None or self._progress[0] < needed:
            return False
        return (
            (not self._payload or self._estimates_received >= self._progress[1])
            and (not self._outdoor or self._odometry_received >= self._progress[1])
            and (self._terrain is None or self._grounds_received >= self._progress[2])
        )

    def _still_waiting(self, stamp: int) -> None:
        """Say (at most once a second) that the step of ``stamp`` still waits for the EKF."""
        self.counters["resent_while_waiting"] += 1
        progress = "none" if self._progress is None else f"{self._progress[0] * 1e-9:.3f} s"
        self.get_logger().warn(
            f"the step at t={stamp * 1e-9:.3f} s waits for the EKF's estimates up to "
            f"t - estimate_delay (its progress: {progress}, {self._estimates_received} estimates "
            "received); is the ekf running, with lag below estimate_delay less a pose period?",
            throttle_duration_sec=1.0,
        )

    def _release_held(self) -> None:
        if self._held is not None and self._estimate_ready(self._held[0]):
            held, self._held = self._held, None
            self._command(*held)

    def _on_plan(self, msg: Path) -> None:
        """Take a whole schedule at once (its poses as ``slung/setpoint`` would bring them)."""
        table = dict(zip(self._setpoint_times, self._setpoints))
        for pose in msg.poses:
            entry = self._setpoint_entry(pose)
            if entry is not None:
                table[entry[0]] = entry[1]
        self._setpoint_times = sorted(table)
        self._setpoints = [table[t] for t in self._setpoint_times]
        self._plan_received = True

    def _on_setpoint(self, msg: PoseStamped) -> None:
        entry = self._setpoint_entry(msg)
        if entry is None:
            return
        stamp, point = entry
        index = bisect.bisect_left(self._setpoint_times, stamp)
        if index < len(self._setpoint_times) and self._setpoint_times[index] == stamp:
            self._setpoints[index] = point  # a re-publication (heartbeat, or also in the plan)
        else:
            self._setpoint_times.insert(index, stamp)
            self._setpoints.insert(index, point)

    def _setpoint_entry(self, msg: PoseStamped) -> tuple[int, tuple[float, float, float]] | None:
        """(stamp [ns], (x, y, z)) of a setpoint, or None (counted) when it is not finite."""
        p = msg.pose.position
        if not _finite(p.x, p.y, p.z):
            self.counters["rejected_setpoint"] += 1
            self.get_logger().warn("rejected non-finite setpoint", throttle_duration_sec=1.0)
            return None
        return from_time_msg(msg.header.stamp), (p.x, p.y, p.z)

    def _plan_coming(self) -> bool:
        """Whether a plan is published and not here yet (lockstep waits for the whole schedule).

        The graph is asked at most every ``PLAN_QUERY_S`` of wall time, not on every IMU sample:
        a controller fed by hand (no trajectory node) would otherwise ask it at 1 kHz.
        """
        if self._plan_received:
            return False
        now = time.monotonic()
        if now >= self._plan_checked_at + PLAN_QUERY_S:
            self._plan_checked_at = now
            self._plan_published = self.count_publishers("slung/plan") > 0
        return self._plan_published

    @property
    def setpoint_count(self) -> int:
        """How many setpoints the controller knows (from the plan and the setpoint topic)."""
        return len(self._setpoint_times)

    def setpoint_at(self, stamp_ns: int) -> tuple[float, float, float] | None:
        """Return the setpoint (x, y, z) holding at ``stamp_ns`` (None: none yet)."""
        index = bisect.bisect_right(self._setpoint_times, stamp_ns) - 1
        return self._setpoints[index] if index >= 0 else None

    def _on_imu(self, data: bytes) -> None:
        try:
            stamp, qw, qx, qy, qz, wx, wy, wz, ax, ay, az = self._imu_layout.read(data)
        except ValueError as exc:
            self._reject_imu(f"rejected a malformed IMU sample: {exc}")
            return
        if (
            not _finite(qw, qx, qy, qz, wx, wy, wz, ax, ay, az)
            or abs(qw * qw + qx * qx + qy * qy + qz * qz - 1.0) > 1e-3
        ):
            self._reject_imu("rejected IMU sample: non-finite or non-unit orientation")
            return
        if self._held is not None and stamp == self._held[0]:
            self._still_waiting(stamp)  # the plant's re-send of the sample held for its estimate
            return
        if self._answered is not None and stamp <= self._answered[0]:
            self._answer_again(stamp)
            return
        self._last_imu_ns = stamp
        quat, rates = [qw, qx, qy, qz], [wx, wy, wz]
        self._last_imu = (quat, rates)
        setpoint = self.setpoint_at(stamp)
        if self.p["lockstep"] and (setpoint is None or self._plan_coming()):
            self.counters["waiting_for_setpoint"] += 1
            return
        sample = (stamp, setpoint, quat, rates, (ax, ay, az))
        if not self._estimate_ready(stamp):
            self.counters["waits_for_estimate"] += 1
            self._held = sample
            return
        self._command(*sample)

    def _command(self, stamp, setpoint, quat, rates, specific_force) -> None:
        """Step the law on one IMU sample (or fail safe) and send the command."""
        if self._outdoor:
            self._track_drone(stamp, quat, np.asarray(specific_force, dtype=float))
        pose_fresh = self.config.flies(stamp, self._pose[0] if self._pose is not None else None)
        out = None
        if self._terrain is not None and setpoint is not None and self._pose is not None:
            setpoint = self._terrain.setpoint(stamp, setpoint, self._pose[1], self._hold_z)
        if pose_fresh and setpoint is not None:
            if self._payload:
                out = self.controller.step(stamp, setpoint, quat, rates, specific_force)
            else:
                out = self.controller.step(setpoint, self._pose[1], quat, rates)
        if out is None:
            if self._payload and not pose_fresh:
                self.controller.propagate(stamp, quat, specific_force)
            out = self.controller.failsafe(quat, rates)
        self._answered = (stamp, self._publish(stamp, out))

    def _answer_again(self, stamp: int) -> None:
        """Answer a sample of a stamp already answered with its command again; drop older ones.

        The plant re-publishes its outputs when no command came in time (start-up, a lost
        message); stepping the law again for the same instant would advance its integrators and
        fractional memories twice.
        """
        if stamp == self._answered[0]:
            self.counters["repeated_imu"] += 1
            self._wrench_pub.publish(self._answered[1])
        else:
            self.counters["stale_imu"] += 1
            self.get_logger().warn(
                f"dropped an IMU sample older than the last answered ({stamp * 1e-9:.3f} s)",
                throttle_duration_sec=1.0,
            )

    def _reject_imu(self, message: str) -> None:
        self.counters["rejected_imu"] += 1
        self.get_logger().warn(message, throttle_duration_sec=1.0)

    def _on_watchdog(self) -> None:
        now = self.get_clock().now().nanoseconds
        if self._last_imu_ns is not None and now - self._last_imu_ns > self.p["imu_timeout"] * 1e9:
            level = ([1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
            self._publish(now, self.controller.failsafe(*level), imu_stale=True)

    # Outputs -----------------------------------------------------------------------------
    def _publish(self, stamp_ns: int, out: ControllerOutput, imu_stale: bool = False) -> bytes:
        """Send ``out`` (wrench, status and diagnostics when due); return the wrench's bytes."""
        if out.failsafe and not self._in_failsafe:
            self.counters["failsafe_entries"] += 1
            self._starting = self._first_pose_ns is None and not imu_stale
            # before the first pose the failsafe is the normal start: said at debug level
            log = self.get_logger().debug if self._starting else self.get_logger().warn
            log(
                f"failsafe at t={stamp_ns * 1e-9:.3f} s: "
                f"{'IMU' if imu_stale else 'pose'} stale or missing; level attitude, hover thrust"
            )
        elif self._in_failsafe and not out.failsafe:
            log = self.get_logger().debug if self._starting else self.get_logger().info
            log(f"failsafe cleared at t={stamp_ns * 1e-9:.3f} s")
        self._in_failsafe = out.failsafe
        self.counters["commands"] += 1
        self.counters["failsafe_commands"] += int(out.failsafe)
        self.counters["saturated_commands"] += int(bool(out.saturated))
        tx, ty, tz = (float(v) for v in out.torque)
        wrench = self._wrench_layout.encode(stamp_ns, float(out.thrust), tx, ty, tz)
        self._wrench_pub.publish(wrench)
        if stamp_ns >= self._next_status_ns:
            self._next_status_ns = stamp_ns + self._status_every_ns
            self._status_pub.publish(self._status(to_time_msg(stamp_ns), out))
        if stamp_ns >= self._next_diag_ns:
            self._next_diag_ns = stamp_ns + 1_000_000_000
            c = self.counters
            level = Diagnostics.WARN if out.failsafe else Diagnostics.OK
            text = (
                "failsafe: level attitude, hover thrust"
                if out.failsafe
                else f"mode {self.p['mode']}"
            )
            if self._payload:  # how much it flies on the estimate, and the estimate's counts
                text += f", payload feedback {out.payload_weight:.2f}"
                c = dict(c, **{f"estimate_{k}": v for k, v in self.controller.counters.items()})
            if self._terrain is not None:  # terrain following: the ground it flew on
                c = dict(c, **self._terrain.counters)
                stale = self._terrain.counters["stale_ground_steps"]
                if stale > self._stale_ground_reported:  # stale within the last second
                    level, text = Diagnostics.WARN, text + ", flying on a stale ground reading"
                self._stale_ground_reported = stale
            self._diag.publish(stamp_ns, level, text, c)
        return wrench

    def _status(self, stamp, out: ControllerOutput) -> ControllerStatus:
        msg = ControllerStatus(
            mode=self.p["mode"],
            failsafe=bool(out.failsafe),
            thrust_command=float(out.thrust),
            saturated=bool(out.saturated),
            anti_windup_active=bool(out.anti_windup),
            payload_weight=float(out.payload_weight),
            estimate_age=float(out.estimate_age) if math.isfinite(out.estimate_age) else -1.0,
        )
        if self._payload:
            c = self.controller.counters
            msg.estimate_steps = c["estimate"]
            msg.estimate_stale_steps = c["stale"]
            msg.estimate_rejected_steps = c["rejected"]
            msg.handovers = c["handovers"]
        msg.header.stamp = stamp
        msg.header.frame_id = MAP_FRAME
        for field, values in (
            ("position_error", out.position_error),
            ("attitude_error", out.attitude_error),
            ("force_command", out.force),
            ("torque_command", out.torque),
            ("p_term", out.p_term),
            ("i_term", out.i_term),
            ("d_term", out.d_term),
        ):
            v = getattr(msg, field)
            v.x, v.y, v.z = (float(x) for x in values)
        return msg


def main(args=None) -> int:
    """``ros2 run slung_control controller``."""
    return run_node(ControllerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
