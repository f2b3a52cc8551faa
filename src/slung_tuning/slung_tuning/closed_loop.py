"""The closed loop of the node graph without ROS: plant + sensors → controller → mixer → plant.

It follows the lockstep graph step for step: at sim time t_k the plant's IMU sample and the
motion-capture samples released at t_k reach the controller (poses first), the controller's
wrench goes through the mixer, and the plant advances one period with those throttles. The tuner,
the comparison and the tests use it; the nodes use the same core objects one message at a time.

It flies one vehicle on Python floats (the nodes' path); the tuner's swarm flies the same loop
compiled end to end (``batch_loop``), each column equal to this loop on its particle. The
loop adds no delay of its own: the motion capture's transport delay is the simulator's
(``SensorConfig.mocap_delay``, as in the graph; the 10 ms feedback delay of the flight tests,
thesis §6.1.1, was between the Vicon system and the flight controller, and the IMU is on board),
and ``Feedback`` holds the pose rules both loops apply.

Mode lqi (one vehicle) flies on payload estimates: here the payload's truth relative to the
drone at each motion-capture sample (``truth_estimate``: no estimation error modelled; the
controller takes the newest one stamped ≤ t − ``estimate_delay`` as in the graph), or whatever
``payload_estimates`` returns instead.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

import numpy as np

from slung_control.core.controller import ControllerConfig, ControllerOutput
from slung_control.core.feedback import PayloadEstimate
from slung_control.core.lqi import LqiController
from slung_control.core.mixer import Mixer
from slung_control.core.trajectory import StepTrajectory
from slung_model.rotations import euler_from_quaternion
from slung_sim.core.sensors import MocapSample
from slung_sim.core.simulation import StepOutputs, VehicleSimulation


class LoopObserver(Protocol):
    """Called once per control step, before the plant advances (state at t_k)."""

    def observe(
        self, loop: "ClosedLoop", command: ControllerOutput, throttle: np.ndarray
    ) -> None: ...


@dataclass
class LoopRecord:
    """Time series of one closed-loop run (rows: steps), every ``every`` steps."""

    every: int = 10
    time: list[float] = field(default_factory=list)
    drone: list[np.ndarray] = field(default_factory=list)
    payload: list[np.ndarray] = field(default_factory=list)
    setpoint: list[tuple[float, float, float]] = field(default_factory=list)
    attitude_error: list[tuple[float, float, float]] = field(default_factory=list)
    attitude: list[tuple[float, float, float]] = field(default_factory=list)
    swing: list[float] = field(default_factory=list)
    throttle: list[np.ndarray] = field(default_factory=list)
    torque: list[tuple[float, float, float]] = field(default_factory=list)
    saturated: list[bool] = field(default_factory=list)

    def observe(self, loop: "ClosedLoop", command: ControllerOutput, throttle: np.ndarray) -> None:
        """Append the state and command of this step (every ``every``-th step)."""
        p = loop.sim.plant
        if p.step_count % self.every:
            return
        wp = loop.trajectory.at(p.time)
        self.time.append(p.time)
        self.drone.append(p.drone_position.copy())
        self.payload.append(p.payload_position.copy())
        self.setpoint.append((wp.x, wp.y, wp.z))
        self.attitude_error.append(command.attitude_error)
        self.attitude.append(euler_from_quaternion(*p.quaternion))
        self.swing.append(p.swing_angle)
        self.throttle.append(throttle)
        self.torque.append(command.torque)
        self.saturated.append(command.saturated)

    def arrays(self) -> dict[str, np.ndarray]:
        """Every series as a numpy array."""
        return {k: np.asarray(v) for k, v in self.__dict__.items() if isinstance(v, list)}


def truth_estimate(loop: "ClosedLoop", stamp_ns: int, count: int) -> PayloadEstimate:
    """Return the payload's true offset and rate relative to the drone as an accepted estimate."""
    p = loop.sim.plant
    offset = p.payload_position - p.drone_position
    rate = p.payload_velocity - p.drone_velocity
    return PayloadEstimate(
        stamp_ns, (offset[0], offset[1]), (rate[0], rate[1]), count, 0, not p.slack
    )


class Feedback:
    """What the controller sees at each step: the loop's pose rules, in one place.

    The newest motion-capture pose released so far, and whether a step flies the law
    (``ControllerConfig.flies``: the controller node's pose timeout). ``ClosedLoop`` and the
    compiled batch loop's schedule (``loop_schedule.loop_schedule``) both apply it.
    """

    def __init__(self, config: ControllerConfig):
        self.config = config
        self.pose: MocapSample | None = None

    def see(self, out: StepOutputs) -> None:
        """Take this step's sensor data: its newest released pose becomes the one held."""
        if out.mocap:
            self.pose = out.mocap[-1]

    def flies(self, time_ns: int) -> bool:
        """Say whether the step at ``time_ns`` flies the law (else it fails safe)."""
        pose_stamp = self.pose.stamp_ns if self.pose is not None else None
        return self.config.flies(time_ns, pose_stamp)


class ClosedLoop:
    """One vehicle flown by a controller through the mixer, in lockstep."""

    def __init__(
        self,
        sim: VehicleSimulation,
        controller: Any,
        mixer: Mixer,
        trajectory: StepTrajectory,
        payload_estimates: Callable[["ClosedLoop", int, int], PayloadEstimate] = truth_estimate,
    ):
        self.sim, self.controller, self.mixer, self.trajectory = sim, controller, mixer, trajectory
        self.feedback = Feedback(controller.config)
        self.payload_estimates = payload_estimates
        self._estimates = 0

    @property
    def pose(self):
        """The newest motion-capture pose the controller has seen (None before the first)."""
        return self.feedback.pose

    def control(self, out: StepOutputs) -> tuple[ControllerOutput, np.ndarray]:
        """Run controller + mixer on one step's sensor data; return the output and throttles."""
        self.feedback.see(out)
        imu = out.imu
        wp = self.trajectory.at(out.time_ns * 1e-9)
        if isinstance(self.controller, LqiController):
            cmd = self._payload_control(out, (wp.x, wp.y, wp.z))
        elif not self.feedback.flies(out.time_ns):
            cmd = self.controller.failsafe(imu.orientation.tolist(), imu.angular_velocity.tolist())
        else:
            cmd = self.controller.step(
                (wp.x, wp.y, wp.z),
                self.pose.position.tolist(),
                imu.orientation.tolist(),
                imu.angular_velocity.tolist(),
            )
        return cmd, self.mixer.mix(cmd.wrench).throttle

    def _payload_control(self, out: StepOutputs, setpoint) -> ControllerOutput:
        """Mode lqi: poses and a payload estimate at each mocap sample, then the step."""
        law, imu = self.controller, out.imu
        if out.mocap:  # the truth now, as the EKF's estimate after this pose would be stamped
            self._estimates += 1
            law.on_estimate(self.payload_estimates(self, out.time_ns, self._estimates))
        for pose in out.mocap:
            law.on_pose(pose.stamp_ns, pose.position.tolist())
        cmd = None
        quaternion, force = imu.orientation.tolist(), imu.linear_acceleration.tolist()
        if self.feedback.flies(out.time_ns):
            cmd = law.step(out.time_ns, setpoint, quaternion, imu.angular_velocity.tolist(), force)
        else:
            law.propagate(out.time_ns, quaternion, force)  # the node's rule on a failsafe step
        return cmd if cmd is not None else law.failsafe(imu.orientation, imu.angular_velocity)

    def run(
        self, duration: float, observers: list[LoopObserver] | None = None
    ) -> list[LoopObserver]:
        """Fly for ``duration`` sim seconds, calling every observer at each step; returns them."""
        observers = observers if observers is not None else [LoopRecord()]
        out = self.sim.outputs
        steps = int(round(duration / self.sim.plant.config.dt))
        for _ in range(steps):
            cmd, throttle = self.control(out)
            for observer in observers:
                observer.observe(self, cmd, throttle)
            out = self.sim.step(throttle)
        return observers
