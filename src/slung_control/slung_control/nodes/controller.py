"""``slung_control controller``: position PID + attitude PD cascade (thesis §6.1.2), IO or FO, or SMC.

``mode`` io | fo: the cascade with Table 6.1's gains as defaults; smc: the sliding-mode controller
of ``slung_control.core.smc`` (its status reports the equivalent part as p_term, the switching
part as d_term). Gains are one parameter each (``x_kp``, ..., ``x_lam``, ``attitude_boundary``), so
a gains YAML from ``slung tune`` loads with ``--ros-args --params-file``.

Subscribes ``slung/mocap/pose`` (PoseStamped, map), ``slung/imu`` (Imu, base_link) and
``slung/setpoint`` (PoseStamped, map; a setpoint holds from its header stamp on). Each IMU sample
triggers one control step: the wrench goes out on ``slung/wrench_cmd`` stamped with the IMU stamp
(the lockstep key), the internals on ``slung/controller/status``.

A pose older than ``pose_timeout`` (sim s) relative to the IMU sample, or no pose yet, puts the
controller in failsafe (level attitude, hover thrust, diagnostic WARN); it recovers with fresh data.
An IMU silent for ``imu_timeout`` gives failsafe commands from a sim-time timer.
Non-finite or malformed messages are rejected and counted.
"""
from __future__ import annotations

import bisect
import math

from geometry_msgs.msg import PoseStamped, WrenchStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu
from slung_msgs.msg import ControllerStatus

from slung_sim.nodes.common import (Diagnostics, physical, ParameterRangeError, ParamSpec, declare_parameters,
                                    from_time_msg, run_node, stream_qos, to_time_msg)

from ..core.controller import MODES, ControllerConfig, ControllerOutput, make_controller
from ..core.fractional import APPROXIMATIONS, OperatorSpec
from ..core.gains import DEFAULT_GAINS, from_flat

#: Setpoints: reliable, latched, deep enough to hold a whole scenario schedule.
SETPOINT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)

CONTROLLER_PARAMETERS = (
    ParamSpec("approximation", "oustaloup", f"fractional operator approximation: {', '.join(APPROXIMATIONS)}"),
    ParamSpec("approximation_order", 5, "N of Oustaloup (2N+1 pairs) / degree of CFE and Matsuda", 1, 20),
    ParamSpec("band_low", 1e-3, "lower band edge of the fractional approximation [rad/s]", 1e-6, 1e2),
    ParamSpec("band_high", 1e3, "upper band edge of the fractional approximation [rad/s]", 1.0, 1e5),
    ParamSpec("discretization", "tustin", "discretization of the operators: tustin | matched"),
    ParamSpec("derivative_filter_tc", 0.01, "T_v of the filtered derivative s/(T_v s+1), thesis eq. 6.7 [s]", 1e-4, 1.0),
    ParamSpec("derivative_on", "measurement", "D term on the measurement (no kick) or on the error (eqs. 6.14-6.16)"),
    ParamSpec("integral_band", 0.05, "x and y integrate only while |position error| < band [m]; 0 = always (z always integrates)", 0.0, 100.0),
    ParamSpec("hover_feedforward", True, "add (M+m) g to the thrust command"),
    *physical("drone_mass", "payload_mass", "gravity", "kf", "l_roll", "l_pitch", "inertia_x", "inertia_y", "inertia_z"),
    ParamSpec("max_tilt", 0.35, "SMC: limit of the roll and pitch references [rad]", 0.01, 1.5),
    ParamSpec("force_limit_xy", 10.0, "limit of the x and y position forces [N]", 0.01, 1000.0),
    ParamSpec("torque_limit", 1.0, "limit of each torque command [N m]", 0.001, 100.0),
    ParamSpec("control_rate", 1000.0, "control rate the operators are discretized for [Hz]", 10.0, 10000.0),
    ParamSpec("pose_timeout", 0.1, "failsafe when the pose is older than this [sim s]", 0.001, 60.0),
    ParamSpec("imu_timeout", 0.1, "failsafe when no IMU sample came for this long [sim s]", 0.001, 60.0),
    ParamSpec("lockstep", True, "wait for a setpoint before the first command (deterministic start)"),
    ParamSpec("status_rate", 100.0, "rate of slung/controller/status [Hz] (1000 = every control step)", 1.0, 10000.0),
)


def gain_parameters(mode: str) -> list[ParamSpec]:
    """One ranged parameter per gain, defaulting to Table 6.1 (io, fo) or our SMC start (smc)."""
    specs = []
    source = "thesis Table 6.1" if mode in ("io", "fo") else "slung's hand-set SMC start"
    for name, value in DEFAULT_GAINS[mode].to_flat().items():
        kind = name.rsplit("_", 1)[1]
        high = 2.0 if kind in ("xi", "zeta") else 100.0 if kind == "boundary" else 1e4
        specs.append(ParamSpec(name, value, f"gain {name} ({source}, {mode.upper()} default)", 0.0, high))
    return specs


def build_config(p: dict) -> ControllerConfig:
    """The core controller configuration from parameter values."""
    spec = OperatorSpec(method=p["approximation"], wl=p["band_low"], wh=p["band_high"],
                        order=p["approximation_order"], dt=1.0 / p["control_rate"],
                        derivative_tc=p["derivative_filter_tc"], discretization=p["discretization"])
    if p["approximation"] not in APPROXIMATIONS:
        raise ParameterRangeError(f"parameter 'approximation' must be one of {APPROXIMATIONS}, got '{p['approximation']}'")
    if not p["band_low"] < p["band_high"]:
        raise ParameterRangeError("parameter 'band_low' must be below 'band_high'")
    gains = from_flat(DEFAULT_GAINS[p["mode"]], p)
    config = ControllerConfig(mode=p["mode"], gains=gains, operator=spec,
                              total_mass=p["drone_mass"] + p["payload_mass"], gravity=p["gravity"],
                              hover_feedforward=p["hover_feedforward"], l_roll=p["l_roll"], l_pitch=p["l_pitch"],
                              force_limit_xy=p["force_limit_xy"], thrust_max=4.0 * p["kf"],
                              torque_limit=p["torque_limit"], derivative_on=p["derivative_on"],
                              integral_band=p["integral_band"],
                              inertia=(p["inertia_x"], p["inertia_y"], p["inertia_z"]), max_tilt=p["max_tilt"])
    try:
        config.validate()
        make_controller(config)
    except ValueError as exc:
        raise ParameterRangeError(str(exc)) from exc
    return config


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


class ControllerNode(Node):
    """Converts pose/IMU/setpoint messages for ``CascadeController`` and publishes its commands."""

    NODE_NAME = "controller"

    def __init__(self, **node_kwargs):
        super().__init__(self.NODE_NAME, **node_kwargs)
        mode = declare_parameters(self, [ParamSpec("mode", "io", f"controller law: {', '.join(MODES)}")])["mode"]
        if mode not in MODES:
            raise ParameterRangeError(f"parameter 'mode' must be one of {MODES}, got '{mode}'")
        self.p = declare_parameters(self, list(CONTROLLER_PARAMETERS) + gain_parameters(mode))
        self.p["mode"] = mode
        self.config = build_config(self.p)
        self.controller = make_controller(self.config)
        self._setpoint_times: list[int] = []
        self._setpoints: list[tuple[float, float, float]] = []
        self._pose: tuple[int, list[float]] | None = None
        self._last_imu_ns: int | None = None
        self._last_imu: tuple[list[float], list[float]] | None = None
        self._in_failsafe = False
        self._status_every_ns = int(1e9 / self.p["status_rate"])
        self._next_status_ns = 0
        self._next_diag_ns = 0
        self.counters = {"commands": 0, "failsafe_commands": 0, "failsafe_entries": 0, "rejected_pose": 0,
                         "rejected_imu": 0, "rejected_setpoint": 0, "saturated_commands": 0, "waiting_for_setpoint": 0}
        lockstep = self.p["lockstep"]
        self._wrench_msg = WrenchStamped()
        self._wrench_msg.header.frame_id = "base_link"
        self._wrench_pub = self.create_publisher(WrenchStamped, "slung/wrench_cmd", stream_qos(True))
        self._status_pub = self.create_publisher(ControllerStatus, "slung/controller/status", stream_qos(True))
        self._diag = Diagnostics(self)
        # poses first: created first, so a pose and an IMU sample ready together are taken in that order
        self.create_subscription(PoseStamped, "slung/mocap/pose", self._on_pose, stream_qos(lockstep))
        self.create_subscription(PoseStamped, "slung/setpoint", self._on_setpoint, SETPOINT_QOS)
        self.create_subscription(Imu, "slung/imu", self._on_imu, stream_qos(lockstep))
        self.create_timer(self.p["imu_timeout"], self._on_watchdog)
        self.get_logger().info(f"controller ready: mode {mode}, {self.p['approximation']} N={self.p['approximation_order']}, "
                               f"hover feed-forward {'on' if self.p['hover_feedforward'] else 'off'}")

    # Inputs ------------------------------------------------------------------------------
    def _on_pose(self, msg: PoseStamped) -> None:
        p, q = msg.pose.position, msg.pose.orientation
        if not _finite(p.x, p.y, p.z, q.w, q.x, q.y, q.z):
            self.counters["rejected_pose"] += 1
            self.get_logger().warn("rejected non-finite pose", throttle_duration_sec=1.0)
            return
        stamp = from_time_msg(msg.header.stamp)
        if self._pose is None or stamp >= self._pose[0]:
            self._pose = (stamp, [p.x, p.y, p.z])

    def _on_setpoint(self, msg: PoseStamped) -> None:
        p = msg.pose.position
        if not _finite(p.x, p.y, p.z):
            self.counters["rejected_setpoint"] += 1
            self.get_logger().warn("rejected non-finite setpoint", throttle_duration_sec=1.0)
            return
        stamp = from_time_msg(msg.header.stamp)
        index = bisect.bisect_left(self._setpoint_times, stamp)
        if index < len(self._setpoint_times) and self._setpoint_times[index] == stamp:
            self._setpoints[index] = (p.x, p.y, p.z)          # a re-publication (heartbeat)
        else:
            self._setpoint_times.insert(index, stamp)
            self._setpoints.insert(index, (p.x, p.y, p.z))

    def _setpoint_at(self, stamp_ns: int) -> tuple[float, float, float] | None:
        index = bisect.bisect_right(self._setpoint_times, stamp_ns) - 1
        return self._setpoints[index] if index >= 0 else None

    def _on_imu(self, msg: Imu) -> None:
        q, w = msg.orientation, msg.angular_velocity
        if not _finite(q.w, q.x, q.y, q.z, w.x, w.y, w.z) or abs(q.w ** 2 + q.x ** 2 + q.y ** 2 + q.z ** 2 - 1.0) > 1e-3:
            self.counters["rejected_imu"] += 1
            self.get_logger().warn("rejected IMU sample: non-finite or non-unit orientation", throttle_duration_sec=1.0)
            return
        stamp = from_time_msg(msg.header.stamp)
        self._last_imu_ns = stamp
        quat, rates = [q.w, q.x, q.y, q.z], [w.x, w.y, w.z]
        self._last_imu = (quat, rates)
        setpoint = self._setpoint_at(stamp)
        if setpoint is None and self.p["lockstep"]:
            self.counters["waiting_for_setpoint"] += 1
            return
        pose_fresh = self._pose is not None and stamp - self._pose[0] <= self.p["pose_timeout"] * 1e9
        if pose_fresh and setpoint is not None:
            out = self.controller.step(setpoint, self._pose[1], quat, rates)
        else:
            out = self.controller.failsafe(quat, rates)
        self._publish(stamp, out)

    def _on_watchdog(self) -> None:
        now = self.get_clock().now().nanoseconds
        if self._last_imu_ns is not None and now - self._last_imu_ns > self.p["imu_timeout"] * 1e9:
            level = ([1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
            self._publish(now, self.controller.failsafe(*level), imu_stale=True)

    # Outputs -----------------------------------------------------------------------------
    def _publish(self, stamp_ns: int, out: ControllerOutput, imu_stale: bool = False) -> None:
        if out.failsafe and not self._in_failsafe:
            self.counters["failsafe_entries"] += 1
            self.get_logger().warn(f"failsafe at t={stamp_ns * 1e-9:.3f} s: "
                                   f"{'IMU' if imu_stale else 'pose'} stale or missing; level attitude, hover thrust")
        elif self._in_failsafe and not out.failsafe:
            self.get_logger().info(f"failsafe cleared at t={stamp_ns * 1e-9:.3f} s")
        self._in_failsafe = out.failsafe
        self.counters["commands"] += 1
        self.counters["failsafe_commands"] += int(out.failsafe)
        self.counters["saturated_commands"] += int(bool(out.saturated))
        stamp = to_time_msg(stamp_ns)
        wrench = self._wrench_msg          # reused: publish() serializes immediately
        wrench.header.stamp = stamp
        wrench.wrench.force.z = float(out.thrust)
        t = wrench.wrench.torque
        t.x, t.y, t.z = (float(v) for v in out.torque)
        self._wrench_pub.publish(wrench)
        if stamp_ns >= self._next_status_ns:
            self._next_status_ns = stamp_ns + self._status_every_ns
            self._status_pub.publish(self._status(stamp, out))
        if stamp_ns >= self._next_diag_ns:
            self._next_diag_ns = stamp_ns + 1_000_000_000
            c = self.counters
            level = Diagnostics.WARN if out.failsafe else Diagnostics.OK
            text = "failsafe: level attitude, hover thrust" if out.failsafe else f"mode {self.p['mode']}"
            self._diag.publish(stamp_ns, level, text, c)

    def _status(self, stamp, out: ControllerOutput) -> ControllerStatus:
        msg = ControllerStatus(mode=self.p["mode"], failsafe=bool(out.failsafe), thrust_command=float(out.thrust),
                               saturated=bool(out.saturated), anti_windup_active=bool(out.anti_windup))
        msg.header.stamp = stamp
        msg.header.frame_id = "map"
        for field, values in (("position_error", out.position_error), ("attitude_error", out.attitude_error),
                              ("force_command", out.force), ("torque_command", out.torque),
                              ("p_term", out.p_term), ("i_term", out.i_term), ("d_term", out.d_term)):
            v = getattr(msg, field)
            v.x, v.y, v.z = (float(x) for x in values)
        return msg


def main(args=None) -> int:
    """``ros2 run slung_control controller``."""
    return run_node(ControllerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
