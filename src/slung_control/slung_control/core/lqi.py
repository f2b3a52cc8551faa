"""LQI control of the payload about hover, on the EKF's payload estimate, ROS-free.

The thesis ends (§6.4, ch. 7) on a model-based controller fed by the payload's position (§4.1).
This one is a linear-quadratic regulator with integral action (LQI) on the drone + pendulum
model linearized about hover, with the cascade's attitude PDs kept inside (the output is the
same "position force" F the cascade maps to torque, eqs. 6.17-6.20). Per horizontal axis, with
the payload offset r = x_p − x_d, tilt θ (pitch for x, −roll for y), T = (M+m) g:

    M v̇_d = T θ + m g r/L + b ṙ                  (the cable's pull and Rayleigh damping)
    r̈    = −(g/L) r − (b/m) ṙ − v̇_d             (the payload, m ẍ_p = −m g r/L − b ṙ)
    I q̇   = −k_p θ − k_d q + (l/2) F              (the attitude PD, eqs. 6.27-6.32, + F)
    ξ̇    = x_d + r − x_ref                        (the payload's position error, integrated)

The gains K = R⁻¹Bᵀ P come from the continuous algebraic Riccati equation on the run's own
parameters, with the weights of ``LqiWeights`` on the payload's position, the drone's velocity,
the swing and its rate, the integral and F. Drone-only control (no fresh payload estimate) is
the same regulator designed on the lumped vehicle (M+m, no pendulum states); the two are
blended by a weight that moves at a bounded rate, so a hand-over is smooth.

The reference (``SwingLimitedMove``) is the flat-output feed-forward of Sreenath, Lee and Kumar
(2013) in its linear form: the payload's path is planned first, rest to rest, with its horizontal
acceleration held under g tan(θ_max) (the cable's angle follows the payload's acceleration), and
the drone's path, the swing, tilt and F that realize it follow from the model above.

Vertical: an LQI on the lumped mass, (M+m) v̇_z = thrust − (M+m) g. Yaw: the attitude PD.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.linalg import solve_continuous_are

from slung_model.rotations import euler_from_quaternion, rotation_matrix

from .disturbance import ForceFilter, hold_shift
from .feedback import FRESH, DroneStateFilter, PayloadEstimate, PayloadFeedback
from .gains import LqiWeights
from .hover import AxisModel
from .law import ControllerConfig, ControllerOutput, clip
from .reference import FlatReference, ReferenceState


def lqr_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Return K = R⁻¹ Bᵀ P of the continuous Riccati equation AᵀP + PA − PBR⁻¹BᵀP + Q = 0."""
    P = solve_continuous_are(A, B, Q, R)
    return np.linalg.solve(R, B.T @ P)


def axis_gains(model: AxisModel, w: LqiWeights) -> tuple[np.ndarray, np.ndarray]:
    """Return (K with the payload, K drone-only), rows of ``AxisModel.matrices``' states."""
    A, B = model.matrices(payload=True)
    outputs = np.zeros((5, 7))
    outputs[0, [0, 2]] = 1.0  # the payload's position
    outputs[1, 1] = 1.0
    outputs[2, 2] = 1.0
    outputs[3, 3] = 1.0
    outputs[4, 6] = 1.0
    weights = np.diag([w.position, w.velocity, w.swing, w.swing_rate, w.integral])
    Q = outputs.T @ weights @ outputs + 1e-9 * np.eye(7)  # tilt and rate: only through F
    full = lqr_gain(A, B, Q, np.array([[w.force]]))
    A0, B0 = model.matrices(payload=False)
    Q0 = np.diag([w.position, w.velocity, 1e-9, 1e-9, w.integral])
    drone_only = lqr_gain(A0, B0, Q0, np.array([[w.force]]))
    return full[0], drone_only[0]


def vertical_gain(total_mass: float, w: LqiWeights) -> np.ndarray:
    """Return K of [z, v_z, ξ_z] for the lumped mass (thrust − (M+m) g as the input)."""
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    B = np.array([[0.0], [1.0 / total_mass], [0.0]])
    Q = np.diag([w.z_position, w.z_velocity, w.z_integral])
    return lqr_gain(A, B, Q, np.array([[w.z_force]]))[0]


#: Time constant of the differentiator that gives the vertical loop its setpoint's rate [s].
SETPOINT_RATE_TIME = 0.1


class LqiController:
    """The LQI of this module's model on the drone's state and the predicted payload offset.

    ``on_pose`` and ``on_estimate`` feed ``DroneStateFilter`` and ``PayloadFeedback``; ``step``
    runs one control period from the IMU sample (attitude, rates, specific force) and the
    setpoint. Status counters: ``counters``.
    """

    def __init__(self, config: ControllerConfig):
        config.validate()
        self.config = c = config
        self.weights = w = c.gains.lqi
        w.validate()
        drone_mass = c.total_mass - c.payload_mass
        common = (drone_mass, c.payload_mass, c.cable_length, c.damping, c.gravity)
        g = c.gains
        self.models = (
            AxisModel(*common, c.inertia[1], c.l_pitch / 2.0, g.pitch.kp, g.pitch.kd),  # x
            AxisModel(*common, c.inertia[0], c.l_roll / 2.0, g.roll.kp, g.roll.kd),  # y
        )
        self.gains = [axis_gains(m, w) for m in self.models]  # (with the payload, drone-only)
        self.vertical = vertical_gain(c.total_mass, w)
        self.dt = c.operator.dt
        self.drone = DroneStateFilter(c.velocity_bandwidth, c.pose_wait, c.operator.dt)
        self.feedback = PayloadFeedback(
            c.cable_length,
            c.damping / c.payload_mass,
            c.gravity,
            self.dt,
            c.estimate_delay,
            c.estimate_timeout,
            c.payload_mass,
        )
        self.reference = FlatReference(self.models, self.dt)
        self.forces = ForceFilter(c.disturbance_bandwidth, self.dt, 4)  # F_p x y, F_d x y
        self.max_acceleration = c.gravity * math.tan(c.max_swing)
        self.weight = 0.0  # α: the payload feedback's share
        self.integral = np.zeros(3)
        self._z_lagged: float | None = None  # the z setpoint low-passed: its rate's filter
        self._started = False
        self._planned_to: tuple[float, float] | None = None
        self._fresh = False
        self.counters = {"estimate": 0, "stale": 0, "rejected": 0, "handovers": 0}

    def on_pose(self, stamp_ns: int, position) -> None:
        """Take a motion-capture position (map) stamped when it was measured."""
        self.drone.add_pose(stamp_ns, position)

    def on_estimate(self, estimate: PayloadEstimate) -> None:
        """Take the EKF's payload estimate."""
        self.feedback.add(estimate)

    def reset(self, like=0.0) -> None:
        """Forget the integrals (the states are measured)."""
        self.integral[:] = 0.0

    def propagate(self, stamp_ns: int, quaternion, specific_force) -> None:
        """Carry the drone's state and the payload's prediction over one period on the IMU.

        ``step`` does it first; a step that fails safe instead (a stale pose) calls it alone,
        so that the drone filter's state is that of now when the poses return (the first of
        them then corrects a state ``pose_wait`` old, not one frozen at the failsafe's start).
        """
        acceleration = rotation_matrix(quaternion) @ np.asarray(specific_force, dtype=float)
        acceleration[2] -= self.config.gravity
        self.drone.predict(stamp_ns, self.dt, acceleration)
        self.feedback.add_acceleration(stamp_ns, acceleration[:2])

    def step(self, stamp_ns: int, setpoint, quaternion, body_rates, specific_force):
        """One control period at ``stamp_ns``; None before the first pose came."""
        c = self.config
        self.propagate(stamp_ns, quaternion, specific_force)
        if self.drone.position is None:
            return None
        t = stamp_ns * 1e-9
        if not self._started:  # the payload hangs below the drone: plan from there
            self.reference.base = self.drone.position[:2].copy()
            self._started = True
        planned = (float(setpoint[0]), float(setpoint[1]))
        if planned != self._planned_to:  # a new setpoint: plan the payload's move to it
            self._planned_to = planned
            if np.hypot(*(np.asarray(setpoint[:2]) - self.reference.target)) > 1e-9:
                self.reference.add(t, setpoint[:2], self.max_acceleration, c.ramp_time)
        references = self.reference.at(t)
        status, relative, age = self.feedback.at(stamp_ns)
        self._count(status, relative)
        roll, pitch, yaw = euler_from_quaternion(*quaternion)
        tilts = ((pitch, body_rates[1]), (-roll, -body_rates[0]))
        forces, parts = [], []
        winds = self._winds()
        for axis in range(2):
            ref = (
                references[axis] if winds is None else self._in_wind(axis, references[axis], winds)
            )
            force, part = self._axis(axis, ref, relative[:, axis], tilts[axis])
            forces.append(force)
            parts.append(part)
        fz, part_z = self._vertical(setpoint[2])
        forces.append(fz)
        parts.append(part_z)
        return self._command(forces, parts, setpoint, (roll, pitch, yaw), body_rates, age)

    def _count(self, status: str, relative: np.ndarray) -> None:
        """Move α toward 1 (fresh) or 0 at the hand-over rate; count the steps and switches."""
        fresh = status == FRESH and all(math.isfinite(v) for v in relative.flat)
        if fresh != self._fresh and (self.counters["estimate"] or not fresh):
            self.counters["handovers"] += 1
        self._fresh = fresh
        self.counters["estimate" if fresh else status] += 1
        rate = self.dt / max(self.config.handover_time, self.dt)
        self.weight = min(max(self.weight + (rate if fresh else -rate), 0.0), 1.0)

    def _winds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """Return the EKF's forces filtered (F, Ḟ, F̈ of [F_p x, F_p y, F_d x, F_d y]), or None.

        None without a disturbance estimate (the thesis filter). Bandwidth 0: the forces as
        they are, with no rates (the static equilibrium).
        """
        used = self.feedback.used
        if used is None or not used.disturbance:
            return None
        raw = np.array([*used.payload_force, *used.drone_force], dtype=float)
        if self.forces.bandwidth <= 0.0:
            return raw, np.zeros(4), np.zeros(4)
        return self.forces.step(raw)

    def _in_wind(self, axis: int, ref: ReferenceState, winds) -> ReferenceState:
        """Return the reference shifted to hold the payload still under the EKF's forces.

        ``disturbance.hold_shift``: the payload's offset r = L F_p / (m g) and its rate, the
        tilt and the input that fly the drone r upwind of the payload as the forces change.
        The payload stays on the reference: the drone holds r upwind of it (the payload
        feedback's share α of it, as ``_axis`` blends).
        """
        force, rate, acceleration = winds
        shift = hold_shift(
            self.models[axis],
            (force[axis], rate[axis], acceleration[axis]),
            (force[2 + axis], rate[2 + axis]),
        )
        alpha = self.weight
        return dataclasses.replace(
            ref,
            drone=ref.drone - alpha * shift.swing,
            velocity=ref.velocity - alpha * shift.swing_rate,
            swing=ref.swing + shift.swing,
            swing_rate=ref.swing_rate + shift.swing_rate,
            tilt=ref.tilt + shift.tilt,
            tilt_rate=ref.tilt_rate + shift.tilt_rate,
            force=ref.force + shift.force,
        )

    def _axis(self, axis: int, ref: ReferenceState, relative, tilt) -> tuple[float, tuple]:
        """Return F of one horizontal axis and its (feed-forward + drone, integral, payload)."""
        c, alpha = self.config, self.weight
        full, drone_only = self.gains[axis]
        drone_error = (
            self.drone.position[axis] - ref.drone,
            self.drone.velocity[axis] - ref.velocity,
        )
        tilt_error = (tilt[0] - ref.tilt, tilt[1] - ref.tilt_rate)
        swing_error = (
            (relative[0] - ref.swing, relative[1] - ref.swing_rate) if alpha > 0 else (0.0, 0.0)
        )
        position_error = drone_error[0] + alpha * swing_error[0]
        drone_part = alpha * (
            full[0] * drone_error[0]
            + full[1] * drone_error[1]
            + full[4] * tilt_error[0]
            + full[5] * tilt_error[1]
        ) + (1.0 - alpha) * (
            drone_only[0] * drone_error[0]
            + drone_only[1] * drone_error[1]
            + drone_only[2] * tilt_error[0]
            + drone_only[3] * tilt_error[1]
        )
        payload_part = alpha * (full[2] * swing_error[0] + full[3] * swing_error[1])
        k_integral = alpha * full[6] + (1.0 - alpha) * drone_only[4]
        unclipped = ref.force - drone_part - payload_part - k_integral * self.integral[axis]
        force = clip(unclipped, -c.force_limit_xy, c.force_limit_xy)
        band_ok = c.integral_band <= 0.0 or abs(position_error) < c.integral_band
        if band_ok and force == unclipped:
            self.integral[axis] += position_error * self.dt
        return force, (ref.force - drone_part, -k_integral * self.integral[axis], -payload_part)

    def _vertical(self, z_setpoint: float) -> tuple[float, tuple]:
        """Return thrust − (M+m) g of the vertical LQI and its (state, integral) parts.

        The velocity error is taken against the setpoint's rate (a first-order differentiator
        of time constant ``SETPOINT_RATE_TIME``): terrain following moves the setpoint with the
        ground under the payload, 0.1 m/s on a 10 % slope at 1 m/s, and against the drone's
        velocity alone the loop lagged such a ramp by k_v / k_z of it. A constant setpoint has
        no rate: the hover and the lab's moves are as before.
        """
        c, k = self.config, self.vertical
        if self._z_lagged is None:
            self._z_lagged = float(z_setpoint)
        self._z_lagged += (self.dt / SETPOINT_RATE_TIME) * (z_setpoint - self._z_lagged)
        rate = (z_setpoint - self._z_lagged) / SETPOINT_RATE_TIME
        error = self.drone.position[2] - z_setpoint
        state = -(k[0] * error + k[1] * (self.drone.velocity[2] - rate))
        unclipped = state - k[2] * self.integral[2]
        low, high = -c.hover_thrust, c.thrust_max - c.hover_thrust
        force = clip(unclipped, low, high)
        if force == unclipped:
            self.integral[2] += error * self.dt
        return force, (state, -k[2] * self.integral[2], 0.0)

    def _command(self, forces, parts, setpoint, angles, body_rates, age) -> ControllerOutput:
        """Thrust and torques of the forces (eqs. 6.17-6.20) plus the attitude PDs."""
        c = self.config
        roll, pitch, yaw = angles
        raw, torque = self._torques(angles, body_rates, forces[0], forces[1])
        thrust = c.hover_thrust + forces[2]
        position = self.drone.position
        return ControllerOutput(
            thrust,
            torque,
            tuple(forces),
            tuple(float(s - p) for s, p in zip(setpoint, position)),
            (-roll, -pitch, -yaw),
            tuple(p[0] for p in parts),
            tuple(p[1] for p in parts),
            tuple(p[2] for p in parts),
            torque != raw or self._forces_at_limit(forces),
            False,
            payload_weight=self.weight,
            estimate_age=age,
        )

    def _forces_at_limit(self, forces) -> bool:
        """Say whether a horizontal force or the thrust sits at its limit."""
        c = self.config
        horizontal = any(abs(f) >= c.force_limit_xy for f in forces[:2])
        thrust = c.hover_thrust + forces[2]
        return horizontal or thrust <= 0.0 or thrust >= c.thrust_max

    def failsafe(self, quaternion, body_rates) -> ControllerOutput:
        """Level attitude and hover thrust (the integrals are kept)."""
        angles = euler_from_quaternion(*quaternion)
        _, torque = self._torques(angles, body_rates, 0.0, 0.0)
        attitude_error = tuple(-a for a in angles)
        return ControllerOutput.level_hover(self.config.hover_thrust, torque, attitude_error, 0.0)

    def _torques(self, angles, body_rates, force_x: float, force_y: float) -> tuple[tuple, tuple]:
        """Return (unclipped, clipped) τ: attitude PDs to level + the forces' map (6.17-6.20)."""
        c, g = self.config, self.config.gains
        roll, pitch, yaw = angles
        raw = (
            -g.roll.kp * roll - g.roll.kd * body_rates[0] - force_y * c.l_roll / 2.0,
            -g.pitch.kp * pitch - g.pitch.kd * body_rates[1] + force_x * c.l_pitch / 2.0,
            -g.yaw.kp * yaw - g.yaw.kd * body_rates[2],
        )
        return raw, tuple(clip(v, -c.torque_limit, c.torque_limit) for v in raw)
