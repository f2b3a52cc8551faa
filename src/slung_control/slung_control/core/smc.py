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
from typing import Any

import numpy as np

from slung_model.rotations import euler_from_quaternion

from .fractional import FractionalOperator
from .law import ControllerConfig, ControllerOutput, any_of, clip

#: The smallest boundary width used in a division; narrower is the sign law.
_MIN_WIDTH = 1e-12


def saturation(s: Any, width: Any) -> Any:
    """sat(s/φ) = clip(s/φ, −1, 1); φ = 0 gives sign(s)."""
    if isinstance(s, np.ndarray) or isinstance(width, np.ndarray):
        return np.clip(s / np.maximum(width, _MIN_WIDTH), -1.0, 1.0)
    return max(-1.0, min(1.0, s / max(width, _MIN_WIDTH)))


def reaching(surface: Any, gains: Any, width: Any) -> Any:
    """−ṡ of the reaching law: η s + k sat(s/φ)."""
    return gains.eta * surface + gains.k * saturation(surface, width)


class SlidingModeController:
    """Position surfaces → thrust and attitude references → attitude surfaces → torques."""

    def __init__(self, config: ControllerConfig):
        config.validate()
        if config.mode != "smc":
            raise ValueError("SlidingModeController needs mode 'smc'")
        self.config = config
        self.velocity = [FractionalOperator(1.0, config.operator) for _ in range(3)]  # filtered s
        self._primed = False

    def reset(self, like: Any = 0.0) -> None:
        """Zero every filter; the derivatives are primed on the next step."""
        for op in self.velocity:
            op.reset(like)
        self._primed = False

    def step(self, setpoint, position, quaternion, body_rates) -> ControllerOutput:
        """One control period (same signature and output as ``CascadeController.step``)."""
        c, g = self.config, self.config.gains
        if not self._primed:  # the position is taken as constant before the first sample
            for op, p in zip(self.velocity, position):
                op.prime(p)
            self._primed = True
        errors = tuple(s - p for s, p in zip(setpoint, position))
        velocity = [op.step(p) for op, p in zip(self.velocity, position)]
        equivalent, switching = [], []
        for axis_gains, e, v in zip((g.x, g.y, g.z), errors, velocity):
            surface = -v + axis_gains.lam * e
            equivalent.append(axis_gains.eta * surface - axis_gains.lam * v)
            switching.append(axis_gains.k * saturation(surface, g.position_boundary))
        accel = [a + b for a, b in zip(equivalent, switching)]
        roll, pitch, yaw = euler_from_quaternion(*quaternion)
        references, tilt_clipped = self._attitude_references(accel, yaw)
        thrust, thrust_clipped = self._thrust(accel[2], roll, pitch)
        torque, raw_torque, att_errors = self._attitude_torque(
            references, (roll, pitch, yaw), body_rates
        )
        m = c.total_mass
        saturated = any_of(
            [thrust_clipped, tilt_clipped] + [t != r for t, r in zip(torque, raw_torque)]
        )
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

    def _attitude_references(self, accel, yaw):
        """Roll/pitch references for the horizontal accelerations (yaw reference zero)."""
        c = self.config
        cos_yaw, sin_yaw = (
            (np.cos(yaw), np.sin(yaw))
            if isinstance(yaw, np.ndarray)
            else (math.cos(yaw), math.sin(yaw))
        )
        forward = cos_yaw * accel[0] + sin_yaw * accel[1]
        left = -sin_yaw * accel[0] + cos_yaw * accel[1]
        vertical = clip(c.gravity + accel[2], 0.1 * c.gravity, 3.0 * c.gravity)
        atan = (
            np.arctan
            if isinstance(forward, np.ndarray) or isinstance(vertical, np.ndarray)
            else math.atan
        )
        pitch_ref = atan(forward / vertical)
        roll_ref = atan(
            -left
            * (np.cos(pitch_ref) if isinstance(pitch_ref, np.ndarray) else math.cos(pitch_ref))
            / vertical
        )
        limited = tuple(clip(r, -c.max_tilt, c.max_tilt) for r in (roll_ref, pitch_ref))
        clipped = any_of([limited[0] != roll_ref, limited[1] != pitch_ref])
        return (limited[0], limited[1], 0.0 * roll_ref), clipped

    def _thrust(self, accel_z, roll, pitch):
        c = self.config
        cos = np.cos if isinstance(roll, np.ndarray) else math.cos
        tilt = clip(cos(roll) * cos(pitch), 0.5, 1.0)
        raw = c.total_mass * (c.gravity + accel_z) / tilt
        thrust = clip(raw, 0.0, c.thrust_max)
        return thrust, thrust != raw

    def _attitude_torque(self, references, angles, body_rates):
        """Torques of the attitude surfaces (eqs. 6.39-6.41 inverted), clipped; and the errors."""
        c, g = self.config, self.config.gains
        ix, iy, iz = c.inertia
        wx, wy, wz = body_rates
        gyroscopic = ((iz - iy) * wy * wz, (ix - iz) * wz * wx, (iy - ix) * wx * wy)
        raw, errors = [], []
        for k, (axis_gains, ref, angle, rate) in enumerate(
            zip((g.roll, g.pitch, g.yaw), references, angles, body_rates)
        ):
            e = ref - angle
            e_dot = -rate
            surface = e_dot + axis_gains.lam * e
            accel = axis_gains.lam * e_dot + reaching(surface, axis_gains, g.attitude_boundary)
            raw.append(c.inertia[k] * accel + gyroscopic[k])
            errors.append(e)
        torque = tuple(clip(t, -c.torque_limit, c.torque_limit) for t in raw)
        return torque, tuple(raw), tuple(errors)

    def failsafe(self, quaternion, body_rates) -> ControllerOutput:
        """Level attitude (references zero) and hover thrust; the position filters are kept."""
        c = self.config
        angles = euler_from_quaternion(*quaternion)
        zero = 0.0 * angles[0]
        torque, _, att_errors = self._attitude_torque((zero, zero, zero), angles, body_rates)
        return ControllerOutput.level_hover(c.hover_thrust, torque, att_errors, zero)
