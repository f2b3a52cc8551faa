#!/usr/bin/env python3
"""Benchmark (not a test): the lockstep loop's own Python work per 1 ms step, without ROS.

What the plant, controller and mixer nodes compute for one step besides sending and receiving:
the plant's step with its sensors and the IMU encoded as the node's bytes, the controller's read
of them, its law and its wrench encoded, the mixer's read, mix and motor command encoded — the
same core objects and ``FixedLayout`` the nodes use, one process, hot caches (2000 untimed
steps first). Set beside ``bench/graph.py``'s isolated run and its ring floor, it says how much
of the loop's time the nodes' Python is (in a run each step also switches three processes on
one core, which costs the same code more than it does here).

Usage: python bench/node_work.py [steps]   (from the repository root; `make build` first)
"""

from __future__ import annotations

import sys
import time

from geometry_msgs.msg import WrenchStamped
import numpy as np
from sensor_msgs.msg import Imu

from slung_control.core.controller import CascadeController, ControllerConfig
from slung_control.core.mixer import Mixer
from slung_model import dynamics
from slung_msgs.msg import MotorCommand
from slung_ros.serialized import IMU_FIELDS, MOTOR_FIELDS, WRENCH_FIELDS, FixedLayout
from slung_sim.core.plant import PlantConfig
from slung_sim.core.simulation import SensorConfig, VehicleSimulation

STEPS = int(sys.argv[1]) if len(sys.argv) > 1 else 5000
SETPOINT = (0.0, 0.0, 1.2)
WARM_UP = 2000  # untimed first steps: caches, the plant's compiled step loaded


def main() -> int:
    sim = VehicleSimulation(PlantConfig(), dynamics.initial_state(SETPOINT), SensorConfig(seed=1))
    controller, mixer = CascadeController(ControllerConfig()), Mixer()
    imu_layout = FixedLayout(Imu(), IMU_FIELDS)
    wrench_layout = FixedLayout(WrenchStamped(), WRENCH_FIELDS)
    motor_layout = FixedLayout(MotorCommand(), MOTOR_FIELDS)
    command = motor_layout.encode(0, [0.6] * 4, False)
    spent = np.zeros(3)
    for step in range(WARM_UP + STEPS):
        if step == WARM_UP:
            spent[:] = 0.0
        t0 = time.perf_counter()
        _, throttle, _ = motor_layout.read(command)
        imu = sim.step(np.array(throttle)).imu
        data = imu_layout.encode(
            sim.plant.time_ns,
            *imu.orientation.tolist(),
            *imu.angular_velocity.tolist(),
            *imu.linear_acceleration.tolist(),
        )
        t1 = time.perf_counter()
        stamp, qw, qx, qy, qz, wx, wy, wz, *_ = imu_layout.read(data)
        out = controller.step(
            SETPOINT, sim.plant.drone_position.tolist(), [qw, qx, qy, qz], [wx, wy, wz]
        )
        tx, ty, tz = (float(v) for v in out.torque)
        wrench = wrench_layout.encode(stamp, float(out.thrust), tx, ty, tz)
        t2 = time.perf_counter()
        stamp, *forces = wrench_layout.read(wrench)
        result = mixer.mix(forces)
        command = motor_layout.encode(stamp, result.throttle.tolist(), bool(result.saturated))
        spent += (t1 - t0, t2 - t1, time.perf_counter() - t2)
    plant, control, mix = 1e6 * spent / STEPS
    print(
        f"per step ({STEPS} steps): plant {plant:.1f} µs, controller {control:.1f} µs, mixer "
        f"{mix:.1f} µs, loop {plant + control + mix:.1f} µs"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
