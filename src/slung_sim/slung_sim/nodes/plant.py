"""``slung_sim plant``: the drone + payload plant as a ROS 2 node (thesis §3.2, §6.2.1).

Publishes ``/clock`` (at ``clock_rate``, and at the last step),
``slung/state`` (truth), ``/tf`` (the true ``map → base_link`` and ``map → payload``, with every
state, as a simulator's ground-truth pose publisher does), ``slung/imu``, the drone's position
sensor — ``slung/mocap/pose`` in the lab, ``slung/gnss/fix`` (``sensor_msgs/NavSatFix`` in WGS-84
through ``datum``) with ``sensing: outdoor`` — and ``/diagnostics``; subscribes
``slung/motor_cmd``. Names are relative so that a namespace or a
remap moves them (``/slung/...`` in the root namespace).

When it steps is the scheduler's business (``scheduling``): lockstep (default) on the motor command
for the current step, or free-running at ``real_time_factor``. Parameters and the core simulation
they build are in ``slung_sim.core.config``.
"""

from __future__ import annotations

import math

from geometry_msgs.msg import PoseStamped
import numpy as np
from rclpy.task import Future
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, NavSatFix, NavSatStatus
from std_msgs.msg import Header

from slung_model.frames import BASE_FRAME, MAP_FRAME, vehicle_transforms
from slung_model.geodesy import Datum
from slung_msgs.msg import MotorCommand, SlungState
from slung_ros.diagnostics import Diagnostics
from slung_ros.executors import run_node
from slung_ros.guarded import GuardedNode
from slung_ros.parameters import declare_parameters
from slung_ros.qos import CLOCK_QOS, TF_QOS, stream_qos
from slung_ros.serialized import IMU_FIELDS, MOTOR_FIELDS, FixedLayout
from slung_ros.stamps import from_time_msg, to_time_msg
from slung_ros.tf import TransformPublisher

from ..core.config import PLANT_PARAMETERS, build_simulation
from ..core.gnss import GnssFix
from ..core.plant import PlantModelError
from ..core.simulation import StepOutputs
from .scheduling import FreeRunningScheduler, LockstepScheduler

#: NavSatStatus of each fix state: RTK (fixed or float) is a ground-based augmentation, as the
#: u-blox and Septentrio drivers report it; the covariance tells fixed from float.
NAVSAT_STATUS = {
    "fixed": NavSatStatus.STATUS_GBAS_FIX,
    "float": NavSatStatus.STATUS_GBAS_FIX,
    "single": NavSatStatus.STATUS_FIX,
}


class PlantNode(GuardedNode):
    """Wraps ``VehicleSimulation``: converts motor commands in, sensor data and truth out."""

    NODE_NAME = "plant"

    def __init__(self, **node_kwargs):
        super().__init__(self.NODE_NAME, **node_kwargs)
        self.p = declare_parameters(self, PLANT_PARAMETERS)
        self.sim = build_simulation(self.p)
        rate = self.p["control_rate"]
        self._state_every = max(1, int(round(rate / self.p["state_rate"])))
        self._clock_every = max(1, int(round(rate / self.p["clock_rate"])))
        self._diag_every = max(1, int(round(rate)))
        self._end_ns = int(round(self.p["duration"] * 1e9))
        self._lockstep = self.p["lockstep"]
        qos = stream_qos(self._lockstep)
        self._clock_pub = self.create_publisher(Clock, "/clock", CLOCK_QOS)
        self._state_pub = self.create_publisher(SlungState, "slung/state", stream_qos(True))
        # the drone's position sensor: the motion capture (lab) or the GNSS receiver (outdoor)
        if self.sim.gnss is None:
            self._position_pub = self.create_publisher(PoseStamped, "slung/mocap/pose", qos)
        else:
            self._position_pub = self.create_publisher(NavSatFix, "slung/gnss/fix", qos)
            self._datum = Datum(*self.p["datum"])
        self._imu_pub = self.create_publisher(Imu, "slung/imu", qos)
        self._tf = TransformPublisher(self, stream_qos(True) if self._lockstep else TF_QOS)
        self._diag = Diagnostics(self)
        self.create_subscription(
            MotorCommand, "slung/motor_cmd", self._on_motor_command, stream_qos(True), raw=True
        )
        self._throttle = np.zeros(4)
        self._counters = {
            "steps": 0,
            "stale_commands": 0,
            "rejected_commands": 0,
            "cable_slack_steps": 0,
            "model_errors": 0,
        }
        self._stop: tuple[str, str] | None = None  # (reason, detail) once the plant has ended
        self.done = Future()  # completed when the plant reaches its duration or stops on an error
        self.exit_when_done = not self.p["keep_alive"]  # run_node: the process ends with it
        self.wall_timers = not self._lockstep  # free-running steps on a 1 ms wall timer
        self._make_messages()
        if self._lockstep:
            self._scheduler = LockstepScheduler(
                self,
                self.p["command_timeout"],
                self._advance,
                self._finished,
                lambda: self._publish_outputs(self.sim.outputs),
                ready=lambda: (
                    self._state_pub.get_subscription_count() >= self.p["wait_for_subscribers"]
                    and min(
                        self._position_pub.get_subscription_count(),
                        self._imu_pub.get_subscription_count(),
                    )
                    >= self.p["wait_for_pose_subscribers"]
                ),
                may_advance=self._within_lead if self.p["max_lead"] > 0 else None,
            )
            if self.p["max_lead"] > 0:
                self._recorded_ns = 0
                self._recorder_seen = False
                self.create_subscription(
                    Header, "slung/recorder/progress", self._on_progress, stream_qos(True)
                )
                self.create_timer(0.5, self._check_recorder)
        else:
            self._scheduler = FreeRunningScheduler(
                self,
                rate,
                self.p["real_time_factor"],
                self._advance,
                self._finished,
                lambda: self.sim.plant.time_ns,
            )
            self._publish_outputs(self.sim.outputs)  # lockstep: the scheduler, once ready
        self.get_logger().info(
            f"plant ready: {'lockstep' if self._lockstep else 'free-running'}, {rate:.0f} Hz, "
            f"L={self.p['cable_length']} m, "
            f"{'fixed drone (pendulum rig)' if self.p['fixed_drone'] else 'free flight'}"
        )

    @property
    def counters(self) -> dict[str, int]:
        """Steps, missed lockstep steps, rejected and stale commands, slack steps, overruns."""
        return dict(
            self._counters,
            missed_steps=getattr(self._scheduler, "missed", 0),
            overruns=getattr(self._scheduler, "overruns", 0),
        )

    # Inputs ------------------------------------------------------------------------------
    def _within_lead(self) -> bool:
        """Whether the next step stays within ``max_lead`` of what the recorder has recorded."""
        return self.sim.plant.time_ns - self._recorded_ns < self.p["max_lead"] * 1e9

    def _check_recorder(self) -> None:
        """Give up when the recorder this plant paces itself on is gone (no progress publisher).

        Waiting for a dead recorder would hold the run for ever; the run ends as failed.
        """
        if self._finished():
            return
        publishers = self.count_publishers(self.resolve_topic_name("slung/recorder/progress"))
        if publishers:
            self._recorder_seen = True
        elif self._recorder_seen:
            self.get_logger().error("the recorder is gone: stopping (nothing would record)")
            self._end("failed", "the recorder it paces itself on is gone")

    def _on_progress(self, msg: Header) -> None:
        self._recorded_ns = max(self._recorded_ns, from_time_msg(msg.stamp))
        self._scheduler.on_progress()

    def _on_motor_command(self, data: bytes) -> None:
        try:
            stamp_ns, throttle, _ = self._motor_layout.read(data)
        except ValueError as exc:
            self._reject_command(f"rejected a malformed motor command: {exc}")
            return
        if len(throttle) != 4 or not all(math.isfinite(v) for v in throttle):
            self._reject_command(f"rejected motor command with non-finite throttle {throttle}")
            return
        if stamp_ns < self.sim.plant.time_ns:
            self._counters["stale_commands"] += 1
            return
        self._throttle = np.array(throttle)
        self._scheduler.on_command()

    def _reject_command(self, message: str) -> None:
        self._counters["rejected_commands"] += 1
        self.get_logger().warn(message, throttle_duration_sec=1.0)

    # Stepping ----------------------------------------------------------------------------
    @property
    def finished(self) -> bool:
        """True once the plant reached ``duration`` or stopped on a model error."""
        return self._finished()

    def _finished(self) -> bool:
        return self._stop is not None or (
            self._end_ns > 0 and self.sim.plant.time_ns >= self._end_ns
        )

    def _advance(self) -> None:
        if self._finished():
            return
        try:
            outputs = self.sim.step(self._throttle)
        except PlantModelError as exc:
            self._counters["model_errors"] += 1
            self.get_logger().error(f"plant stopped: {exc}")
            self._end(exc.reason, str(exc))
            return
        self._counters["steps"] += 1
        self._counters["cable_slack_steps"] = int(self.sim.plant.slack_count)
        if self.sim.plant.slack:
            self.get_logger().info(
                f"cable slack at t={self.sim.plant.time:.3f} s: both bodies fly free",
                throttle_duration_sec=1.0,
            )
        self._publish_outputs(outputs)
        if self._finished():
            self.get_logger().info(f"reached duration {self.p['duration']} s of sim time")
            self._end("completed", f"reached duration {self.p['duration']} s")

    def stop(self, reason: str = "interrupted", detail: str = "") -> None:
        """Stop stepping now (the runner's interruption); ``done`` completes with ``reason``."""
        if not self.done.done():
            detail = f"{detail} at t={self.sim.plant.time:.3f} s".strip()
            self.get_logger().info(f"plant stopped ({reason}): {detail}")
            self._end(reason, detail)

    def destroy_node(self) -> None:
        """Report how the run ended (a signal, if nothing else ended it), then go."""
        if self.context.ok():
            self.stop("interrupted", "by a signal")
        super().destroy_node()

    def _end(self, reason: str, detail: str) -> None:
        """No more stepping: diagnostics out, the scheduler stopped, ``done`` completed."""
        self._stop = (reason, detail)
        self._publish_diagnostics()
        self._scheduler.stop()
        self.done.set_result(reason)

    # Outputs -----------------------------------------------------------------------------
    def _publish_outputs(self, out: StepOutputs) -> None:
        # Messages are built once and refilled: rclpy serializes at publish(), so reuse is safe
        # and saves most of the per-step cost of constructing nested message objects.
        stamp = to_time_msg(out.time_ns)
        step = self.sim.plant.step_count
        if step % self._clock_every == 0 or self._finished():
            self._clock_msg.clock = stamp
            self._clock_pub.publish(self._clock_msg)
        if step % self._state_every == 0:
            self._state_pub.publish(self._state_message(stamp))
            plant = self.sim.plant
            self._tf.send(
                vehicle_transforms(
                    out.time_ns, plant.drone_position, plant.quaternion, plant.payload_position
                )
            )
        for sample in out.mocap:
            pose = self._pose_msg
            pose.header.stamp = to_time_msg(sample.stamp_ns)
            pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (
                sample.position.tolist()
            )
            o = pose.pose.orientation
            o.w, o.x, o.y, o.z = sample.orientation.tolist()
            self._position_pub.publish(pose)
        for fix in out.gnss:
            self._position_pub.publish(self._fix_message(fix))
        imu = out.imu
        self._imu_pub.publish(
            self._imu_layout.encode(
                out.time_ns,
                *imu.orientation.tolist(),
                *imu.angular_velocity.tolist(),
                *imu.linear_acceleration.tolist(),
            )
        )
        if step % self._diag_every == 0:
            self._publish_diagnostics()

    def _fix_message(self, fix: GnssFix) -> NavSatFix:
        """Return a fix as a receiver's driver gives it: WGS-84, ENU covariance, RTK as GBAS."""
        msg = NavSatFix()
        msg.header.stamp = to_time_msg(fix.stamp_ns)
        msg.header.frame_id = BASE_FRAME  # the antenna at the body's origin
        latitude, longitude, height = self._datum.to_geodetic(*fix.position.tolist())
        msg.latitude, msg.longitude, msg.altitude = (
            float(latitude),
            float(longitude),
            float(height),
        )
        msg.status.status = NAVSAT_STATUS[fix.state]
        msg.status.service = NavSatStatus.SERVICE_GPS | NavSatStatus.SERVICE_GALILEO
        msg.position_covariance = fix.covariance.ravel().tolist()
        msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
        return msg

    def _make_messages(self) -> None:
        """Build the reusable outgoing messages, with their constant fields filled in."""
        s = self.sim.sensors
        self._clock_msg = Clock()
        self._pose_msg = PoseStamped()
        self._pose_msg.header.frame_id = MAP_FRAME
        imu = Imu()
        imu.header.frame_id = BASE_FRAME
        imu.orientation_covariance = _diagonal(s.imu_orientation_noise**2)
        imu.angular_velocity_covariance = _diagonal(s.imu_gyro_noise**2)
        imu.linear_acceleration_covariance = _diagonal(s.imu_accel_noise**2)
        self._imu_layout = FixedLayout(imu, IMU_FIELDS)  # published as bytes: no conversion
        command = MotorCommand()
        command.header.frame_id = BASE_FRAME
        self._motor_layout = FixedLayout(command, MOTOR_FIELDS)
        self._state_msg = SlungState()
        self._state_msg.header.frame_id = MAP_FRAME

    def _state_message(self, stamp) -> SlungState:
        plant = self.sim.plant
        msg = self._state_msg
        msg.header.stamp = stamp
        _fill(msg.drone_position, plant.drone_position)
        _fill(msg.drone_velocity, plant.drone_velocity)
        q = msg.drone_orientation
        q.w, q.x, q.y, q.z = plant.quaternion.tolist()
        _fill(msg.drone_angular_velocity, plant.angular_velocity)
        _fill(msg.drone_acceleration, plant.drone_acceleration)
        _fill(msg.payload_position, plant.payload_position)
        _fill(msg.payload_velocity, plant.payload_velocity)
        msg.cable_tension = float(plant.tension)
        msg.swing_angle = float(plant.swing_angle)
        msg.cable_slack = bool(plant.slack)
        msg.cable_slack_count = int(plant.slack_count)
        msg.throttle = plant.throttle.tolist()
        return msg

    def _publish_diagnostics(self) -> None:
        c = self.counters
        reason, detail = self._stop or ("running", "")
        if reason in ("model_error", "crashed", "failed"):
            level, text = Diagnostics.ERROR, f"plant stopped ({reason}): {detail}"
        elif c["missed_steps"] or c["cable_slack_steps"] or c["rejected_commands"]:
            level, text = (
                Diagnostics.WARN,
                (
                    f"missed_steps={c['missed_steps']} cable_slack_steps="
                    f"{c['cable_slack_steps']} rejected_commands={c['rejected_commands']}"
                ),
            )
        else:
            level, text = Diagnostics.OK, "stepping"
        values = dict(
            c,
            sim_time_s=f"{self.sim.plant.time:.3f}",
            cable_tension_n=f"{float(self.sim.plant.tension):.4f}",
            mode="lockstep" if self._lockstep else "free-running",
            stop_reason=reason,
            stop_detail=detail,
        )
        self._diag.publish(self.sim.plant.time_ns, level, text, values)


def _fill(target, values: np.ndarray) -> None:
    target.x, target.y, target.z = values.tolist()


def _diagonal(variance: float) -> list[float]:
    return [variance, 0.0, 0.0, 0.0, variance, 0.0, 0.0, 0.0, variance]


def main(args=None) -> int:
    """``ros2 run slung_sim plant``."""
    return run_node(PlantNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
