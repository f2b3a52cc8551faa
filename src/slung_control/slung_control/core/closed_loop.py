"""The closed loop of the node graph without ROS: plant + sensors → controller → mixer → plant.

It follows the lockstep graph step for step: at sim time t_k the plant's IMU sample and the
motion-capture samples released at t_k reach the controller (poses first), the controller's
wrench goes through the mixer, and the plant advances one period with those throttles. The tuner
and the tests use it; the nodes use the same core objects one message at a time.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from slung_sim.core.simulation import StepOutputs, VehicleSimulation

from .controller import CascadeController, ControllerOutput
from .mixer import Mixer
from .trajectory import StepTrajectory


@dataclass
class LoopRecord:
    """Time series of one closed-loop run (rows: steps)."""

    time: list[float] = field(default_factory=list)
    drone: list[np.ndarray] = field(default_factory=list)
    payload: list[np.ndarray] = field(default_factory=list)
    setpoint: list[tuple[float, float, float]] = field(default_factory=list)
    attitude_error: list[tuple[float, float, float]] = field(default_factory=list)
    swing: list[float] = field(default_factory=list)
    throttle: list[np.ndarray] = field(default_factory=list)
    saturated: list[bool] = field(default_factory=list)

    def arrays(self) -> dict[str, np.ndarray]:
        """Every series as a numpy array."""
        return {k: np.asarray(v) for k, v in self.__dict__.items()}


class ClosedLoop:
    """One vehicle flown by the cascade controller through the mixer, in lockstep."""

    def __init__(self, sim: VehicleSimulation, controller: CascadeController, mixer: Mixer,
                 trajectory: StepTrajectory):
        self.sim, self.controller, self.mixer, self.trajectory = sim, controller, mixer, trajectory
        self.pose = None

    def control(self, out: StepOutputs) -> tuple[ControllerOutput, np.ndarray]:
        """Controller + mixer for the sensor data of one step; returns the output and throttles."""
        if out.mocap:
            self.pose = out.mocap[-1]
        wp = self.trajectory.at(out.time_ns * 1e-9)
        if self.pose is None:
            cmd = self.controller.failsafe(out.imu.orientation, out.imu.angular_velocity)
        else:
            cmd = self.controller.step((wp.x, wp.y, wp.z), self.pose.position.tolist(),
                                       out.imu.orientation.tolist(), out.imu.angular_velocity.tolist())
        return cmd, self.mixer.mix(cmd.wrench).throttle

    def run(self, duration: float, record_every: int = 10) -> LoopRecord:
        """Fly for ``duration`` sim seconds; record every ``record_every`` steps."""
        rec = LoopRecord()
        out = self.sim.outputs
        steps = int(round(duration / self.sim.plant.config.dt))
        for k in range(steps):
            cmd, throttle = self.control(out)
            if k % record_every == 0:
                p = self.sim.plant
                wp = self.trajectory.at(p.time)
                rec.time.append(p.time)
                rec.drone.append(p.drone_position.copy())
                rec.payload.append(p.payload_position.copy())
                rec.setpoint.append((wp.x, wp.y, wp.z))
                rec.attitude_error.append(cmd.attitude_error)
                rec.swing.append(float(p.swing_angle))
                rec.throttle.append(throttle)
                rec.saturated.append(bool(cmd.saturated))
            out = self.sim.step(throttle)
        return rec
