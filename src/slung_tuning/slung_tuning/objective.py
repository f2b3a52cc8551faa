"""The tuning objective of thesis eq. 6.46 and the chattering metric, accumulated online, ROS-free.

f_obj = t_s,x + t_s,y + t_s,z + Σ θx² + Σ θy² + Σ θz²   (eqs. 6.46-6.52)

t_s per axis is the payload's settling time in the ±2 % band of its step (the same definition as
``slung_bringup``'s report: the time after the step until the payload stays in the band); the
sums run over the control-rate samples of the drone's attitude against the desired level attitude
(thesis §6.1.2: the attitude set-points are zero). One accumulator serves a single run (floats)
and a swarm (arrays with a batch axis).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from slung_control.core.trajectory import StepTrajectory
from slung_model import dynamics
from slung_model.rotations import euler_from_quaternion

#: Cost of a particle whose plant left the model's domain (diverged).
FAILED_COST = 1e4


@dataclass(frozen=True)
class StepTargets:
    """Per map axis: the payload's value before the step, its target and the step time [s]."""

    initial: tuple[float, float, float]
    target: tuple[float, float, float]
    step_time: tuple[float, float, float]
    band: float = 0.02


def axis_outside(t, value, step_time, target, half_width):
    """Say whether one axis of the payload is outside its ±band after its step at time ``t``."""
    return t >= step_time and abs(value - target) > half_width


def sample_update(t, position, angles, swing, targets, last_outside, attitude_sse, max_swing):
    """Account for one sample of eq. 6.46 on floats; returns the accumulators after it.

    ``position``: the payload (3 floats); ``angles``: the drone's roll, pitch, yaw; ``targets``:
    per axis (step time, target, half width of the band); ``last_outside``: per axis the time of
    the last sample outside the band. Returns (last_outside, outside now, attitude SSE, max
    swing), each per axis but the swing. Compiles with numba (``slung_tuning.objective_kernels``).
    """
    outside = (
        axis_outside(t, position[0], targets[0][0], targets[0][1], targets[0][2]),
        axis_outside(t, position[1], targets[1][0], targets[1][1], targets[1][2]),
        axis_outside(t, position[2], targets[2][0], targets[2][1], targets[2][2]),
    )
    last = (
        t if outside[0] else last_outside[0],
        t if outside[1] else last_outside[1],
        t if outside[2] else last_outside[2],
    )
    sse = (
        attitude_sse[0] + angles[0] * angles[0],
        attitude_sse[1] + angles[1] * angles[1],
        attitude_sse[2] + angles[2] * angles[2],
    )
    peak = max_swing if max_swing >= swing or math.isnan(max_swing) else swing  # NaN stays
    return last, outside, sse, peak


class StepObjective:
    """Observer of a ``ClosedLoop`` that accumulates eq. 6.46 step by step.

    One vehicle runs ``sample_update`` on floats; a swarm runs it compiled on each column
    (``slung_tuning.batch_loop``, into the same accumulators: ``accumulators``).
    """

    def __init__(self, targets: StepTargets, duration: float):
        self.targets = targets
        self.duration = duration
        self.initial = np.asarray(targets.initial, dtype=float)
        self.target = np.asarray(targets.target, dtype=float)
        self.step_time = np.asarray(targets.step_time, dtype=float)
        self.half_width = targets.band * np.abs(self.target - self.initial)
        if np.any(self.half_width <= 0.0):
            raise ValueError("every axis of the objective needs a non-zero step")
        #: per axis (step time, target, band half width), as ``sample_update`` takes them
        self.axis_targets = tuple(
            (float(a), float(b), float(c))
            for a, b, c in zip(self.step_time, self.target, self.half_width)
        )
        self.last_outside: np.ndarray | None = None  # (3,[N]): time of the last sample outside
        self.outside_now: np.ndarray | None = None
        self.attitude_sse: np.ndarray | None = None
        self.max_swing = None
        self.dt = None

    def start(self, batch_shape: tuple[int, ...], dt: float) -> None:
        """Zero the accumulators for a vehicle (``()``) or a batch, sampled every ``dt`` s."""
        shape = (3,) + batch_shape
        self.last_outside = np.full(shape, -np.inf)
        self.outside_now = np.zeros(shape, dtype=bool)
        self.attitude_sse = np.zeros(shape)
        self.max_swing = np.zeros(batch_shape)
        self.dt = dt

    def accumulators(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return the arrays a compiled batch updates in place.

        The last time outside the band, outside now, the attitude sums, the peak swing.
        """
        return self.last_outside, self.outside_now, self.attitude_sse, self.max_swing

    def observe(self, loop, command, throttle) -> None:
        """Account for the one vehicle's state at this step."""
        p = loop.sim.plant
        if self.last_outside is None:
            self.start((), p.config.dt)
        self.observe_sample(
            p.time, p.payload_position.tolist(), p.quaternion.tolist(), float(p.swing_angle)
        )

    def observe_sample(self, t: float, position, quaternion, swing: float) -> None:
        """Account for one vehicle's sample: payload position, drone attitude (w, x, y, z)."""
        last, outside, sse, peak = sample_update(
            t,
            position,
            euler_from_quaternion(*quaternion),
            swing,
            self.axis_targets,
            self.last_outside.tolist(),
            self.attitude_sse.tolist(),
            float(self.max_swing),
        )
        self.last_outside[:], self.outside_now[:], self.attitude_sse[:] = last, outside, sse
        self.max_swing = np.float64(peak)

    def settling_times(self) -> np.ndarray:
        """(3,[N]) settling times [s]; NaN where still outside the band at the end."""
        shape = self.last_outside.shape[:1] + (1,) * (self.last_outside.ndim - 1)
        since_step = self.last_outside + self.dt - self.step_time.reshape(shape)
        settled = np.where(np.isinf(self.last_outside), 0.0, since_step)
        return np.where(self.outside_now, np.nan, settled)

    def cost(self, failed=False) -> np.ndarray | float:
        """Return eq. 6.46; an unsettled axis counts twice its time left, a failure FAILED_COST."""
        shape = self.last_outside.shape[:1] + (1,) * (self.last_outside.ndim - 1)
        penalty = (
            2.0
            * (self.duration - self.step_time.reshape(shape))
            * np.ones(self.last_outside.shape)
        )
        settling = self.settling_times()
        settling = np.where(np.isnan(settling), penalty, settling)
        total = settling.sum(axis=0) + self.attitude_sse.sum(axis=0)
        total = np.where(failed, FAILED_COST, total)
        return float(total) if np.ndim(total) == 0 else total


def flight_objective(
    targets: StepTargets,
    duration: float,
    t: np.ndarray,
    payload: np.ndarray,
    quaternion: np.ndarray,
    swing: np.ndarray,
    control_period: float,
) -> StepObjective:
    """Return eq. 6.46's accumulator over a recorded flight's samples before ``duration``.

    The samples: times ``t`` (N,), the payload's position (N, 3), the drone's attitude (N, 4:
    w, x, y, z) and the swing (N,) [rad].

    A flight recorded at the control rate gives the tuner's number for the same flight (its
    loop accounts for the state at every step before the plant advances, t = 0 included); at a
    lower rate the settling times have the samples' resolution and the attitude sums are scaled
    to the control rate, as ``slung_bringup``'s report does.
    """
    keep = np.asarray(t, dtype=float) < duration - 0.5 * control_period
    t = np.asarray(t, dtype=float)[keep]
    period = float(np.median(np.diff(t))) if len(t) > 1 else control_period
    accumulator = StepObjective(targets, duration)
    accumulator.start((), period)
    rows = zip(t.tolist(), payload[keep].tolist(), quaternion[keep].tolist(), swing[keep])
    for time, position, attitude, angle in rows:
        accumulator.observe_sample(time, position, attitude, float(angle))
    accumulator.attitude_sse *= period / control_period
    return accumulator


def step_targets(
    trajectory: StepTrajectory,
    initial_state: np.ndarray,
    params: dynamics.SlungParams,
    band: float = 0.02,
) -> StepTargets:
    """Return the payload's steps in a step trajectory.

    Initial payload position, final setpoint (z − L), and for each axis the time of the last
    waypoint that changes it.
    """
    start = dynamics.payload_position(np.asarray(initial_state, dtype=float), params)
    final = trajectory.waypoints[-1]
    target = (final.x, final.y, final.z - params.cable_length)
    times = []
    for axis in ("x", "y", "z"):
        changes = [
            w.time
            for prev, w in zip(trajectory.waypoints, trajectory.waypoints[1:])
            if getattr(prev, axis) != getattr(w, axis)
        ]
        times.append(changes[-1] if changes else trajectory.waypoints[0].time)
    return StepTargets(tuple(float(v) for v in start), target, tuple(times), band)


def chattering(torque: np.ndarray, dt: float, limit: float) -> dict[str, list[float]]:
    """Total variation of each torque command per second and the share of samples at its limit.

    ``torque`` is (samples, 3) at the control period ``dt``; a sign-law SMC switching every step
    has a total variation of ~2 k / dt per second, a smooth controller a few N m/s.
    """
    torque = np.asarray(torque, dtype=float)
    seconds = max(len(torque) - 1, 1) * dt
    variation = np.abs(np.diff(torque, axis=0)).sum(axis=0) / seconds
    at_limit = (np.abs(torque) >= limit * (1.0 - 1e-9)).mean(axis=0)
    return {
        "torque_total_variation_per_s": variation.tolist(),
        "torque_at_limit_share": at_limit.tolist(),
    }
