"""Sliding-mode controller (thesis §6.4, after its ref. [70]) with a boundary layer, ROS-free.

The thesis gives no SMC equations; this is the law implemented (a classic model-based cascade):

Position, per map axis i ∈ {x, y, z}, with e = p_ref − p and ė = −v (constant setpoints; v from
the filtered derivative s/(T_v s + 1) of the measured position, thesis eq. 6.7):

    s = ė + λ e,   reaching law  ṡ = −η s − k sat(s/φ)   (Gao & Hung's constant-plus-proportional
    rate)

which, for the translational model (M+m) p̈ = F (thesis §3.2 with the payload taken as rigidly
attached), gives the commanded acceleration a_i = η s + k sat(s/φ) − λ v. The thrust is
(M+m)(g + a_z)/(cos φ cos θ); a_x and a_y become the attitude references (yaw-rotated, limited to
``max_tilt``): pitch_ref = atan(a_fwd/(g + a_z)), roll_ref = atan(−a_left cos(pitch_ref)/(g +
a_z)).

Attitude, per body axis with e = θ_ref − θ and ė = −ω (the reference's own rate is left out: it
would differentiate the measurement noise twice through the position loop):

    s = ė + λ e,   ṡ = −η s − k sat(s/φ),   τ = I (λ ė + η s + k sat(s/φ)) + gyroscopic terms

from Euler's equations (thesis eqs. 6.39-6.41): τx = Ix ω̇x + (Iz − Iy) ωy ωz, and cyclic.

sat(s/φ) = clip(s/φ, −1, 1); a width φ = 0 is the discontinuous sign law of the classic SMC,
which chatters at the control rate (thesis §6.4.1); φ > 0 is the boundary layer that removes it.
Inputs may be floats or arrays with a trailing batch axis (the tuner), gains likewise.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

from slung_model.rotations import euler_from_quaternion

from .fractional import FractionalOperator
from .law import ControllerConfig, ControllerOutput, clip

#: The smallest boundary width used in a division; narrower is the sign law.
_MIN_WIDTH = 1e-12


class SmcLimits(NamedTuple):
    """The sliding-mode law's constants and limits (``sliding_mode_law``)."""

    gravity: float  # m/s²
    max_tilt: float  # rad
    mass: float  # M + m [kg]
    thrust_max: float  # N
    torque_limit: float  # |τ| [N m]
    ix: float  # the drone's inertia [kg m²]
    iy: float
    iz: float


def saturation(s: float, width: float) -> float:
    """sat(s/φ) = clip(s/φ, −1, 1); φ = 0 gives sign(s). On scalars (a batch: compiled)."""
    return max(-1.0, min(1.0, s / max(width, _MIN_WIDTH)))


def position_surface(lam, eta, k, width, error, velocity):
    """One position axis: (equivalent, switching) parts of the commanded acceleration."""
    surface = -velocity + lam * error
    return eta * surface - lam * velocity, k * saturation(surface, width)


def attitude_references(gravity, max_tilt, ax, ay, az, yaw):
    """Roll/pitch references for the horizontal accelerations (yaw reference zero), on scalars.

    Returns (roll_ref, pitch_ref, clipped): tilted towards (a_fwd, a_left), limited to
    ``max_tilt``.
    """
    cos_yaw, sin_yaw = math.cos(yaw), math.sin(yaw)
    forward = cos_yaw * ax + sin_yaw * ay
    left = -sin_yaw * ax + cos_yaw * ay
    vertical = clip(gravity + az, 0.1 * gravity, 3.0 * gravity)
    pitch_ref = math.atan(forward / vertical)
    roll_ref = math.atan(-left * math.cos(pitch_ref) / vertical)
    roll_limited = clip(roll_ref, -max_tilt, max_tilt)
    pitch_limited = clip(pitch_ref, -max_tilt, max_tilt)
    return roll_limited, pitch_limited, roll_limited != roll_ref or pitch_limited != pitch_ref


def attitude_torques(gains, limits, references, angles, rates):
    """τ of the attitude surfaces (eqs. 6.39-6.41 inverted), clipped, on scalars.

    ``gains`` and ``limits`` as ``sliding_mode_law``'s. Returns (torque, raw torque, errors).
    """
    torque_limit, ix, iy, iz = limits.torque_limit, limits.ix, limits.iy, limits.iz
    wx, wy, wz = rates
    gyroscopic = ((iz - iy) * wy * wz, (ix - iz) * wz * wx, (iy - ix) * wx * wy)
    inertia = (ix, iy, iz)
    width = gains[19]
    raw = [0.0, 0.0, 0.0]
    errors = [0.0, 0.0, 0.0]
    for k in range(3):
        lam, eta, gain = gains[9 + 3 * k], gains[10 + 3 * k], gains[11 + 3 * k]
        e = references[k] - angles[k]
        e_dot = -rates[k]
        surface = e_dot + lam * e
        accel = lam * e_dot + (eta * surface + gain * saturation(surface, width))
        raw[k] = inertia[k] * accel + gyroscopic[k]
        errors[k] = e
    torque = (
        clip(raw[0], -torque_limit, torque_limit),
        clip(raw[1], -torque_limit, torque_limit),
        clip(raw[2], -torque_limit, torque_limit),
    )
    return torque, (raw[0], raw[1], raw[2]), (errors[0], errors[1], errors[2])


def sliding_mode_law(gains, limits, errors, velocity, quaternion, rates):
    """One vehicle's sliding-mode command (module docstring), on scalars.

    ``gains``: λ, η, k of x, y, z, roll, pitch, yaw (18), then the position and attitude
    boundary widths (``SlidingModeController.gains``); ``limits``: a ``SmcLimits``. Returns
    (thrust, torque, acceleration, attitude error, equivalent, switching, saturated). The
    controller runs it on Python floats; a batch runs it compiled, column by column.
    """
    gravity, max_tilt, mass, thrust_max = (
        limits.gravity,
        limits.max_tilt,
        limits.mass,
        limits.thrust_max,
    )
    eq_x, sw_x = position_surface(gains[0], gains[1], gains[2], gains[18], errors[0], velocity[0])
    eq_y, sw_y = position_surface(gains[3], gains[4], gains[5], gains[18], errors[1], velocity[1])
    eq_z, sw_z = position_surface(gains[6], gains[7], gains[8], gains[18], errors[2], velocity[2])
    ax, ay, az = eq_x + sw_x, eq_y + sw_y, eq_z + sw_z
    roll, pitch, yaw = euler_from_quaternion(
        quaternion[0], quaternion[1], quaternion[2], quaternion[3]
    )
    roll_ref, pitch_ref, tilt_clipped = attitude_references(gravity, max_tilt, ax, ay, az, yaw)
    tilt = clip(math.cos(roll) * math.cos(pitch), 0.5, 1.0)
    raw_thrust = mass * (gravity + az) / tilt
    thrust = clip(raw_thrust, 0.0, thrust_max)
    torque, raw_torque, attitude_error = attitude_torques(
        gains, limits, (roll_ref, pitch_ref, 0.0 * roll_ref), (roll, pitch, yaw), rates
    )
    saturated = (
        thrust != raw_thrust
        or tilt_clipped
        or torque[0] != raw_torque[0]
        or torque[1] != raw_torque[1]
        or torque[2] != raw_torque[2]
    )
    return (
        thrust,
        torque,
        (ax, ay, az),
        attitude_error,
        (eq_x, eq_y, eq_z),
        (sw_x, sw_y, sw_z),
        saturated,
    )


class SlidingModeController:
    """Position surfaces → thrust and attitude references → attitude surfaces → torques."""

    def __init__(self, config: ControllerConfig):
        config.validate()
        if config.mode != "smc":
            raise ValueError("SlidingModeController needs mode 'smc'")
        self.config = config
        c, g = config, config.gains
        self.velocity = [FractionalOperator(1.0, config.operator) for _ in range(3)]  # filtered s
        self._primed = False
        axes = (g.x, g.y, g.z, g.roll, g.pitch, g.yaw)
        #: ``sliding_mode_law``'s gains (floats, or arrays of the batch's particles) and limits
        self.gains = tuple(v for a in axes for v in (a.lam, a.eta, a.k)) + (
            g.position_boundary,
            g.attitude_boundary,
        )
        self.limits = SmcLimits(
            *(
                float(v)
                for v in (c.gravity, c.max_tilt, c.total_mass, c.thrust_max, c.torque_limit)
                + tuple(c.inertia)
            )
        )

    def reset(self, like: Any = 0.0) -> None:
        """Zero every filter; the derivatives are primed on the next step."""
        for op in self.velocity:
            op.reset(like)
        self._primed = False

    def step(self, setpoint, position, quaternion, body_rates) -> ControllerOutput:
        """One control period (same signature and output as ``CascadeController.step``)."""
        if not self._primed:  # the position is taken as constant before the first sample
            for op, p in zip(self.velocity, position):
                op.prime(p)
            self._primed = True
        errors = tuple(s - p for s, p in zip(setpoint, position))
        velocity = tuple(op.step(p) for op, p in zip(self.velocity, position))
        law = self._law(errors, velocity, quaternion, body_rates)
        thrust, torque, accel, att_errors, equivalent, switching, saturated = law
        m = self.config.total_mass
        zero = 0.0 * thrust
        return ControllerOutput(
            thrust,
            torque,
            tuple(m * a for a in accel),
            errors,
            att_errors,
            tuple(m * a for a in equivalent),
            (zero, zero, zero),
            tuple(m * a for a in switching),
            saturated,
            False * saturated,
        )

    def failsafe(self, quaternion, body_rates) -> ControllerOutput:
        """Level attitude (references zero) and hover thrust; the position filters are kept."""
        c = self.config
        angles = euler_from_quaternion(*quaternion)
        zero = 0.0 * angles[0]
        torque, att_errors = self._level(angles, body_rates)
        return ControllerOutput.level_hover(c.hover_thrust, torque, att_errors, zero)

    def _law(self, errors, velocity, quaternion, body_rates) -> tuple:
        """``sliding_mode_law`` of one vehicle."""
        return sliding_mode_law(self.gains, self.limits, errors, velocity, quaternion, body_rates)

    def _level(self, angles, body_rates) -> tuple:
        """``attitude_torques`` to level attitude: (torque, attitude error)."""
        torque, _, att_errors = attitude_torques(
            self.gains, self.limits, (0.0, 0.0, 0.0), angles, body_rates
        )
        return torque, att_errors
