"""What a swarm's flight decides from the clock alone, worked out before the kernel runs.

Which pose the controller holds (the motion capture releases each after its transport delay),
whether a step flies the law or fails safe (``closed_loop.Feedback``), the setpoint, and every
noise and gust draw: ``loop_schedule`` finds them with the simulator's own ``MotionCapture``,
``Imu`` and ``DrydenWind``, so the compiled loop (``batch_loop``) and one vehicle's
``ClosedLoop`` apply the same rules. ROS-free.
"""

from __future__ import annotations

from dataclasses import astuple

import numpy as np

from slung_control.core.trajectory import StepTrajectory
from slung_sim.core.simulation import SensorConfig, StepOutputs, drone_sensors
from slung_sim.core.wind import DrydenWind, WindConfig

from .closed_loop import Feedback
from .swarm_records import ScheduleArrays


def pose_slots(pose_taken: np.ndarray, pose_seen: np.ndarray) -> int:
    """Return how many of the newest poses the loop must hold: from a pose's capture to its use."""
    newest = np.maximum.accumulate(pose_taken)
    seen = pose_seen >= 0
    return int((newest[seen] - pose_seen[seen]).max(initial=0)) + 1


def loop_schedule(
    sensor_config: SensorConfig,
    gravity: float,
    dt: float,
    steps: int,
    trajectory: StepTrajectory,
    feedback: Feedback,
    wind_config: WindConfig | None = None,
) -> ScheduleArrays:
    """Work out the loop's clock-driven decisions and draws for ``steps`` control periods.

    The motion capture and the IMU are the simulator's (``drone_sensors``, the same streams),
    fed a drone at the origin: a pose's position is then its noise alone, which the kernel adds
    to the drone's position at that step. ``feedback`` applies the closed loop's rules.
    """
    mocap, imu = drone_sensors(sensor_config, gravity)
    dt_ns = int(round(dt * 1e9))
    origin, level = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
    pose_taken = np.full(steps, -1, dtype=np.int64)
    pose_seen = np.full(steps, -1, dtype=np.int64)
    flies = np.zeros(steps, dtype=np.bool_)
    noise: list[np.ndarray] = []
    index: dict[int, int] = {}  # a pose's stamp → its row of ``pose_noise``
    for k in range(steps):
        t = k * dt_ns
        mocap.observe(t, origin, level)
        released = mocap.release(t)
        for sample in released:
            index[sample.stamp_ns] = len(noise)
            pose_taken[sample.stamp_ns // dt_ns] = len(noise)
            noise.append(sample.position)
        feedback.see(StepOutputs(t, k, released))  # type: ignore[arg-type]
        flies[k] = feedback.flies(t)
        if feedback.pose is not None:
            pose_seen[k] = index[feedback.pose.stamp_ns]
    air = np.zeros((steps, 3))
    if wind_config is not None and wind_config.active:
        gusts = DrydenWind(wind_config, dt)
        for k in range(steps):
            air[k] = gusts.air_velocity
            gusts.advance()
    times = [k * dt_ns * 1e-9 for k in range(steps)]
    setpoints = np.array([(w.x, w.y, w.z) for w in map(trajectory.at, times)], dtype=float)
    return ScheduleArrays(
        setpoints.reshape(steps, 3),
        imu.draws(steps),
        pose_taken,
        pose_seen,
        flies,
        np.array(noise, dtype=float).reshape(len(noise), 3),
        air,
        pose_slots(pose_taken, pose_seen),
    )


_SCHEDULES: dict[tuple, ScheduleArrays] = {}


def problem_schedule(problem) -> ScheduleArrays:
    """Return the schedule of a ``TuningProblem``, kept: a tuning's evaluations share it."""
    key = (
        astuple(problem.sensors),
        problem.plant.params.gravity,
        problem.plant.dt,
        problem.duration,
        tuple(problem.trajectory.waypoints),
        problem.controller.pose_timeout,
        problem.wind,
    )
    if key not in _SCHEDULES:
        if len(_SCHEDULES) >= 8:  # a study's plants: the oldest goes
            _SCHEDULES.pop(next(iter(_SCHEDULES)))
        _SCHEDULES[key] = loop_schedule(
            problem.sensors,
            problem.plant.params.gravity,
            problem.plant.dt,
            int(round(problem.duration / problem.plant.dt)),
            problem.trajectory,
            Feedback(problem.controller),
            problem.wind,
        )
    return _SCHEDULES[key]
