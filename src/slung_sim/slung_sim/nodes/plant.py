"""``slung_sim plant``: the drone + payload plant as a ROS 2 node (DESIGN.md §4-§6 "Plant").

Publishes ``/clock`` every step, ``slung/state`` (truth), ``slung/mocap/pose``, ``slung/imu`` and
``/diagnostics``; subscribes ``slung/motor_cmd``. Names are relative so that a namespace or a
remap moves them (``/slung/...`` in the root namespace).

Lockstep (default): the plant advances one control period only when the motor command stamped
with its current time arrives. If none arrives within ``command_timeout`` (wall seconds) after the
first command has been seen, it advances with the last command held and counts a missed step.
Before the first command it re-publishes its current outputs at that period, so late subscribers
are served. Free-running: the plant steps on a wall timer at ``real_time_factor``.
"""
from __future__ import annotations

import math
import time

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.task import Future
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from slung_msgs.msg import MotorCommand, SlungState

from ..core.dynamics import SlungParams, initial_state
from ..core.plant import PlantConfig, PlantModelError
from ..core.simulation import SensorConfig, StepOutputs, VehicleSimulation
from ..core.wind import WindConfig

#: The gust stream's seed is the node's seed plus this (independent of the sensor streams).
WIND_SEED_OFFSET = 7919
from ..core.vehicle import QDroneActuation
from .common import (CLOCK_QOS, physical, Diagnostics, ParameterRangeError, ParamSpec, declare_parameters,
                     from_time_msg, run_node, stream_qos, to_time_msg)

PLANT_PARAMETERS = (
    *physical("drone_mass", "payload_mass", "cable_length", "damping", "gravity", "kf", "kt", "l_roll", "l_pitch"),
    *physical("inertia_x", "inertia_y", "inertia_z"),
    ParamSpec("fixed_drone", False, "pendulum rig: the drone is held fixed, only the payload swings"),
    ParamSpec("control_rate", 1000.0, "control / plant step rate [Hz]", 10.0, 10000.0),
    ParamSpec("substeps", 1, "RK4 steps per control period", 1, 100),
    ParamSpec("lockstep", True, "advance only on the motor command for the current step"),
    ParamSpec("command_timeout", 2.0, "lockstep: wall seconds to wait for a command before holding the last", 0.001, 600.0),
    ParamSpec("real_time_factor", 1.0, "free-running: sim seconds per wall second", 0.01, 1000.0),
    ParamSpec("duration", 0.0, "stop advancing at this sim time [s]; 0 runs forever", 0.0, 1e7),
    ParamSpec("state_rate", 100.0, "rate of slung/state [Hz] (a divisor of control_rate)", 1.0, 10000.0),
    ParamSpec("mocap_rate", 100.0, "motion capture rate [Hz]", 1.0, 1000.0),
    ParamSpec("mocap_delay", 0.01, "motion capture transport delay [s]", 0.0, 1.0),
    ParamSpec("mocap_position_noise", 0.001, "motion capture position noise 1 sigma [m]", 0.0, 1.0),
    ParamSpec("mocap_orientation_noise", 0.001, "motion capture orientation noise 1 sigma [rad]", 0.0, 1.0),
    ParamSpec("imu_orientation_noise", 0.002, "IMU attitude noise 1 sigma [rad]", 0.0, 1.0),
    ParamSpec("imu_gyro_noise", 0.005, "IMU rate noise 1 sigma [rad/s]", 0.0, 10.0),
    ParamSpec("imu_accel_noise", 0.05, "IMU accelerometer noise 1 sigma [m/s^2]", 0.0, 100.0),
    ParamSpec("seed", 0, "seed of every noise stream of the plant", 0, 2**31 - 1),
    ParamSpec("initial_drone_position", [0.0, 0.0, 1.1], "initial drone position in map [m]", -1e4, 1e4, 3),
    ParamSpec("initial_payload_offset", [0.0, 0.0], "initial payload x, y relative to the drone [m]", -20.0, 20.0, 2),
    ParamSpec("initial_payload_velocity", [0.0, 0.0], "initial payload x, y velocity relative to the drone [m/s]", -100.0, 100.0, 2),
    ParamSpec("initial_attitude", [0.0, 0.0, 0.0], "initial roll, pitch, yaw (ZYX) [rad]", -math.pi, math.pi, 3),
    ParamSpec("payload_force", [0.0, 0.0, 0.0], "constant direct force on the payload in map [N]", -1e3, 1e3, 3),
    ParamSpec("drone_force", [0.0, 0.0, 0.0], "constant external force on the drone in map [N]", -1e3, 1e3, 3),
    ParamSpec("wind_mean", [0.0, 0.0, 0.0], "mean wind in map [m/s]", -50.0, 50.0, 3),
    ParamSpec("wind_sigma_horizontal", 0.0, "Dryden turbulence sigma in x, y [m/s]", 0.0, 20.0),
    ParamSpec("wind_sigma_vertical", 0.0, "Dryden turbulence sigma in z [m/s]", 0.0, 20.0),
    ParamSpec("wind_length_scale", 5.0, "Dryden scale length L [m]", 0.1, 1000.0),
    ParamSpec("wind_airspeed", 2.0, "Dryden frozen-turbulence reference speed V [m/s]", 0.1, 100.0),
    ParamSpec("wind_drone_drag", 0.0, "linear drag of the drone on the relative air velocity [N s/m] (0: no wind)", 0.0, 100.0),
    ParamSpec("wind_payload_drag", 0.0, "linear drag of the payload on the relative air velocity [N s/m]", 0.0, 100.0),
)


def quaternion_from_rpy(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """(w, x, y, z) of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def build_simulation(p: dict) -> VehicleSimulation:
    """The core simulation from the node's parameter values; ``ParameterRangeError`` if inconsistent."""
    params = SlungParams(drone_mass=p["drone_mass"], payload_mass=p["payload_mass"], cable_length=p["cable_length"],
                         damping=p["damping"], gravity=p["gravity"], inertia_x=p["inertia_x"],
                         inertia_y=p["inertia_y"], inertia_z=p["inertia_z"], fixed_drone=p["fixed_drone"])
    config = PlantConfig(params, QDroneActuation(p["kf"], p["kt"], p["l_roll"], p["l_pitch"]),
                         dt=1.0 / p["control_rate"], substeps=p["substeps"])
    offset = p["initial_payload_offset"]
    if math.hypot(*offset) >= 0.99 * p["cable_length"]:
        raise ParameterRangeError(f"parameter 'initial_payload_offset' = {offset} must be shorter than "
                                  f"'cable_length' = {p['cable_length']} m")
    state = initial_state(p["initial_drone_position"], offset,
                          payload_relative_velocity=p["initial_payload_velocity"],
                          quaternion=quaternion_from_rpy(*p["initial_attitude"]))
    sensors = SensorConfig(p["mocap_rate"], p["mocap_delay"], p["mocap_position_noise"], p["mocap_orientation_noise"],
                           p["imu_orientation_noise"], p["imu_gyro_noise"], p["imu_accel_noise"], p["seed"])
    wind = WindConfig(tuple(p["wind_mean"]), p["wind_sigma_horizontal"], p["wind_sigma_vertical"],
                      p["wind_length_scale"], p["wind_airspeed"], p["wind_drone_drag"], p["wind_payload_drag"],
                      seed=p["seed"] + WIND_SEED_OFFSET)
    try:
        return VehicleSimulation(config, state, sensors, p["payload_force"], p["drone_force"], wind)
    except ValueError as exc:
        raise ParameterRangeError(str(exc)) from exc


class PlantNode(Node):
    """Wraps ``VehicleSimulation``: converts motor commands in, sensor data and truth out."""

    NODE_NAME = "plant"

    def __init__(self, **node_kwargs):
        super().__init__(self.NODE_NAME, **node_kwargs)
        self.p = declare_parameters(self, PLANT_PARAMETERS)
        self.sim = build_simulation(self.p)
        rate = self.p["control_rate"]
        self._state_every = max(1, int(round(rate / self.p["state_rate"])))
        self._diag_every = max(1, int(round(rate)))
        self._end_ns = int(round(self.p["duration"] * 1e9))
        self._lockstep = self.p["lockstep"]
        qos = stream_qos(self._lockstep)
        self._clock_pub = self.create_publisher(Clock, "/clock", CLOCK_QOS)
        self._state_pub = self.create_publisher(SlungState, "slung/state", stream_qos(True))
        self._pose_pub = self.create_publisher(PoseStamped, "slung/mocap/pose", qos)
        self._imu_pub = self.create_publisher(Imu, "slung/imu", qos)
        self._diag = Diagnostics(self)
        self.create_subscription(MotorCommand, "slung/motor_cmd", self._on_motor_command, stream_qos(True))
        self._throttle = np.zeros(4)
        self.counters = {"steps": 0, "missed_steps": 0, "stale_commands": 0, "rejected_commands": 0,
                         "cable_slack_steps": 0, "model_errors": 0, "overruns": 0}
        self._seen_command = False
        self._failed = False
        self.done = Future()    # completed when the plant reaches its duration or stops on an error
        self._last_advance_wall = time.monotonic()
        self._make_messages()
        self._publish_outputs(self.sim.outputs)
        if self._lockstep:
            self._timer = self.create_timer(self.p["command_timeout"], self._on_lockstep_timeout)
        else:
            self._wall_start = time.monotonic()
            self._sim_at_wall_start = 0
            self._max_steps_per_tick = max(1, int(round(0.01 * rate)))
            self._timer = self.create_timer(0.001, self._on_free_running_tick)
        self.get_logger().info(
            f"plant ready: {'lockstep' if self._lockstep else 'free-running'}, {rate:.0f} Hz, "
            f"L={self.p['cable_length']} m, {'fixed drone (pendulum rig)' if self.p['fixed_drone'] else 'free flight'}")

    # Inputs ------------------------------------------------------------------------------
    def _on_motor_command(self, msg: MotorCommand) -> None:
        throttle = np.asarray(msg.throttle, dtype=float)
        if throttle.shape != (4,) or not np.all(np.isfinite(throttle)):
            self.counters["rejected_commands"] += 1
            self.get_logger().warn(f"rejected motor command with non-finite throttle {list(msg.throttle)}",
                                   throttle_duration_sec=1.0)
            return
        stamp = from_time_msg(msg.header.stamp)
        now = self.sim.plant.time_ns
        if stamp < now:
            self.counters["stale_commands"] += 1
            return
        self._throttle = throttle
        self._seen_command = True
        if self._lockstep:
            self._advance()

    def _on_lockstep_timeout(self) -> None:
        if time.monotonic() - self._last_advance_wall < self.p["command_timeout"]:
            return
        if not self._seen_command:
            self._publish_outputs(self.sim.outputs)   # start-up: serve subscribers that joined late
            self._last_advance_wall = time.monotonic()
            return
        if self._finished():
            return
        self.counters["missed_steps"] += 1
        self.get_logger().warn(f"no motor command for t={self.sim.plant.time:.3f} s within "
                               f"{self.p['command_timeout']} s: holding the last one "
                               f"(missed_steps={self.counters['missed_steps']})", throttle_duration_sec=1.0)
        self._advance()

    def _on_free_running_tick(self) -> None:
        """Catch up with wall time x real_time_factor, at most 10 ms of sim time per tick.

        When the machine cannot keep the requested factor, the schedule is re-based instead of
        piling up a backlog (which would starve every other callback); it is counted.
        """
        rtf = self.p["real_time_factor"]
        due_ns = self._sim_at_wall_start + (time.monotonic() - self._wall_start) * rtf * 1e9
        for _ in range(self._max_steps_per_tick):
            if self.sim.plant.time_ns + 1 > due_ns or self._finished():
                return
            self._advance()
        if self.sim.plant.time_ns + 1 <= due_ns:
            self.counters["overruns"] += 1
            self._wall_start = time.monotonic()
            self._sim_at_wall_start = self.sim.plant.time_ns

    # Stepping ----------------------------------------------------------------------------
    @property
    def finished(self) -> bool:
        """True once the plant reached ``duration`` or stopped on a model error."""
        return self._finished()

    def _finished(self) -> bool:
        return self._failed or (self._end_ns > 0 and self.sim.plant.time_ns >= self._end_ns)

    def _advance(self) -> None:
        if self._finished():
            return
        try:
            outputs = self.sim.step(self._throttle)
        except PlantModelError as exc:
            self._failed = True
            self.counters["model_errors"] += 1
            self.get_logger().error(f"plant stopped: {exc}")
            self._publish_diagnostics()
            self._stop()
            self.done.set_result("model_error")
            return
        self._last_advance_wall = time.monotonic()
        self.counters["steps"] += 1
        self.counters["cable_slack_steps"] = int(self.sim.plant.slack_count)
        if self.sim.plant.slack:
            self.get_logger().warn(f"cable slack at t={self.sim.plant.time:.3f} s "
                                   f"(tension {self.sim.plant.tension:.3f} N): rigid-cable model invalid",
                                   throttle_duration_sec=1.0)
        self._publish_outputs(outputs)
        if self._finished():
            self.get_logger().info(f"reached duration {self.p['duration']} s of sim time")
            self._publish_diagnostics()
            self._stop()
            self.done.set_result("duration")

    def _stop(self) -> None:
        """No more stepping: the free-running timer is cancelled (an executor can then go idle)."""
        if not self._lockstep:
            self._timer.cancel()

    # Outputs -----------------------------------------------------------------------------
    def _publish_outputs(self, out: StepOutputs) -> None:
        # Messages are built once and refilled: rclpy serializes at publish(), so reuse is safe
        # and saves most of the per-step cost of constructing nested message objects.
        stamp = to_time_msg(out.time_ns)
        self._clock_msg.clock = stamp
        self._clock_pub.publish(self._clock_msg)
        step = self.sim.plant.step_count
        if step % self._state_every == 0:
            self._state_pub.publish(self._state_message(stamp))
        for sample in out.mocap:
            pose = self._pose_msg
            pose.header.stamp = to_time_msg(sample.stamp_ns)
            pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = sample.position.tolist()
            o = pose.pose.orientation
            o.w, o.x, o.y, o.z = sample.orientation.tolist()
            self._pose_pub.publish(pose)
        imu = self._imu_msg
        imu.header.stamp = stamp
        o, w, a = imu.orientation, imu.angular_velocity, imu.linear_acceleration
        o.w, o.x, o.y, o.z = out.imu.orientation.tolist()
        w.x, w.y, w.z = out.imu.angular_velocity.tolist()
        a.x, a.y, a.z = out.imu.linear_acceleration.tolist()
        self._imu_pub.publish(imu)
        if step % self._diag_every == 0:
            self._publish_diagnostics()

    def _make_messages(self) -> None:
        """The reusable outgoing messages, with their constant fields filled in."""
        s = self.sim.sensors
        self._clock_msg = Clock()
        self._pose_msg = PoseStamped()
        self._pose_msg.header.frame_id = "map"
        imu = Imu()
        imu.header.frame_id = "base_link"
        imu.orientation_covariance = _diagonal(s.imu_orientation_noise ** 2)
        imu.angular_velocity_covariance = _diagonal(s.imu_gyro_noise ** 2)
        imu.linear_acceleration_covariance = _diagonal(s.imu_accel_noise ** 2)
        self._imu_msg = imu
        self._state_msg = SlungState()
        self._state_msg.header.frame_id = "map"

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
        if self._failed:
            level, text = Diagnostics.ERROR, "plant stopped: rigid-cable model left its domain"
        elif c["missed_steps"] or c["cable_slack_steps"] or c["rejected_commands"]:
            level, text = Diagnostics.WARN, (f"missed_steps={c['missed_steps']} cable_slack_steps="
                                             f"{c['cable_slack_steps']} rejected_commands={c['rejected_commands']}")
        else:
            level, text = Diagnostics.OK, "stepping"
        values = dict(c, sim_time_s=f"{self.sim.plant.time:.3f}", cable_tension_n=f"{float(self.sim.plant.tension):.4f}",
                      mode="lockstep" if self._lockstep else "free-running")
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
