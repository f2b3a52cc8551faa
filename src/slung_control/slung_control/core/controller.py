"""Position PID + attitude PD cascade of thesis §6.1.2, integer (IO) or fractional (FO), ROS-free.

Per position axis (thesis eqs. 6.1-6.16): e = p_des − p, F = Kp e + Ki s^−ξ[e] + Kd s^ζ[−p].
The derivative acts on the measurement (the desired velocity is zero, thesis eqs. 6.8-6.10), which
also avoids a derivative kick at setpoint steps; ``derivative_on="error"`` gives the literal
eqs. 6.14-6.16. With ξ = ζ = 1 the operators are the exact integer ones (trapezoidal integrator,
filtered derivative s/(T_v s + 1) of eq. 6.7), so the IO controller is this same class in mode
``io``. Attitude (eqs. 6.21-6.32), desired attitude zero: τ = Kp e_θ + Kd s^(ζ−1)[−ω], i.e.
the derivative of the angle error s^ζ[e_θ] computed from the gyro rate ω (s e_θ = −ω near level),
so IO uses the rate directly (eq. 6.27) and FO adds the fractional remainder.
Force to command (eqs. 6.17-6.20): thrust = F_z (+ hover feed-forward (M+m)g), τx = −F_y L_roll/2,
τy = F_x L_pitch/2, τz = 0; the attitude torques are added.

Inputs and outputs are floats; the tuner's swarm flies the same laws compiled over its columns
(``slung_tuning.batch_loop``, the scalar laws compiled).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, NamedTuple

from slung_model.rotations import euler_from_quaternion

from .fractional import FractionalOperator, OperatorBank
from .law import MODES, ControllerConfig, ControllerOutput, any_of, clip  # noqa: F401 - public here
from .lqi import LqiController
from .smc import SlidingModeController


def position_force(kp, ki, kd, low, high, band, error, integral, derivative):
    """Return thesis eqs. 6.11-6.16 for one axis from its operators' outputs, on scalars.

    With conditional-integration anti-windup: (force, p, i, d, integrator frozen, clipped).
    """
    p = kp * error
    i = ki * integral
    d = kd * derivative
    unclipped = p + i + d
    force = min(max(unclipped, low), high)
    freeze = (
        (unclipped > high and error > 0)
        or (unclipped < low and error < 0)
        or (band > 0.0 and abs(error) >= band)
    )
    clipped = not (low <= unclipped <= high)
    return force, p, i, d, freeze, clipped


def attitude_torque(gains, roll, pitch, yaw, rate_x, rate_y, rate_z):
    """τ of the attitude PDs to level (thesis eqs. 6.27-6.32); floats or arrays.

    ``gains`` as ``cascade_law``'s (kp, kd of roll, pitch, yaw at 9-14); ``rate_*``: the
    s^(ζ−1) outputs of −ω.
    """
    return (
        gains[9] * -roll + gains[10] * rate_x,
        gains[11] * -pitch + gains[12] * rate_y,
        gains[13] * -yaw + gains[14] * rate_z,
    )


class CascadeLimits(NamedTuple):
    """The cascade's limits [N, N m] and feed-forward (``cascade_law``)."""

    xy_limit: float  # |F_x|, |F_y|
    z_low: float  # F_z about the hover feed-forward, low and high
    z_high: float
    integral_band: float  # x, y integrate only this near the setpoint [m]
    hover: float  # the hover thrust fed forward
    l_roll: float  # the arms of the roll and pitch torques [m]
    l_pitch: float
    torque_limit: float  # |τ|
    thrust_max: float


def cascade_law(gains, limits, errors, outputs, quaternion):
    """One vehicle's command from its operators' outputs (thesis eqs. 6.11-6.32), on scalars.

    ``gains``: kp ki kd of x, y, z, then kp kd of roll, pitch, yaw (15); ``limits``: a
    ``CascadeLimits``; ``outputs``: the nine operators' outputs (s^−ξ of
    the errors, s^ζ of the D inputs, s^(ζ−1) of −ω). Returns (thrust, torque, force, p, i, d,
    frozen, saturated, attitude error). The controller runs it on Python floats; a batch runs it
    compiled, column by column.
    """
    xy_limit, z_low, z_high, band, hover, l_roll, l_pitch, torque_limit, thrust_max = limits
    fx, px, ix, dx, freeze_x, clip_x = position_force(
        gains[0], gains[1], gains[2], -xy_limit, xy_limit, band, errors[0], outputs[0], outputs[3]
    )
    fy, py, iy, dy, freeze_y, clip_y = position_force(
        gains[3], gains[4], gains[5], -xy_limit, xy_limit, band, errors[1], outputs[1], outputs[4]
    )
    fz, pz, iz, dz, freeze_z, clip_z = position_force(  # z always integrates
        gains[6], gains[7], gains[8], z_low, z_high, 0.0, errors[2], outputs[2], outputs[5]
    )
    thrust = fz + hover
    roll, pitch, yaw = euler_from_quaternion(
        quaternion[0], quaternion[1], quaternion[2], quaternion[3]
    )
    attitude = attitude_torque(gains, roll, pitch, yaw, outputs[6], outputs[7], outputs[8])
    raw_torque = (  # + the force-to-torque map (eqs. 6.17-6.20)
        attitude[0] - fy * l_roll / 2.0,
        attitude[1] + fx * l_pitch / 2.0,
        attitude[2],
    )
    torque = (
        min(max(raw_torque[0], -torque_limit), torque_limit),
        min(max(raw_torque[1], -torque_limit), torque_limit),
        min(max(raw_torque[2], -torque_limit), torque_limit),
    )
    thrust_clipped = min(max(thrust, 0.0), thrust_max)
    saturated = (
        thrust_clipped != thrust
        or torque[0] != raw_torque[0]
        or torque[1] != raw_torque[1]
        or torque[2] != raw_torque[2]
        or clip_x
        or clip_y
        or clip_z
    )
    return (
        thrust_clipped,
        torque,
        (fx, fy, fz),
        (px, py, pz),
        (ix, iy, iz),
        (dx, dy, dz),
        (freeze_x, freeze_y, freeze_z),
        saturated,
        (-roll, -pitch, -yaw),
    )


class CascadeController:
    """Position PIDs → force-to-command mapping + attitude PDs → [thrust, τx, τy, τz]."""

    def __init__(self, config: ControllerConfig):
        config.validate()
        self.config = config
        c = config
        hover = c.hover_thrust if c.hover_feedforward else 0.0
        self.derivative_on_error = c.derivative_on == "error"
        position = (c.gains.x, c.gains.y, c.gains.z)
        attitude = (c.gains.roll, c.gains.pitch, c.gains.yaw)
        #: ``cascade_law``'s gains (floats, or arrays of the batch's particles) and limits
        self.gains = tuple(v for g in position for v in (g.kp, g.ki, g.kd)) + tuple(
            v for g in attitude for v in (g.kp, g.kd)
        )
        self.limits = CascadeLimits(
            *(
                float(v)
                for v in (
                    c.force_limit_xy,
                    0.0 - hover,
                    c.thrust_max - hover,
                    c.integral_band,
                    hover,
                    c.l_roll,
                    c.l_pitch,
                    c.torque_limit,
                    c.thrust_max,
                )
            )
        )
        # operators 0-2: s^−ξ of the position errors; 3-5: s^ζ of the D inputs; 6-8: s^(ζ−1) of −ω
        derivative = replace(c.operator, dc_zero=c.derivative_dc_zero)
        self.bank = OperatorBank(
            [FractionalOperator(-g.xi, c.operator) for g in position]
            + [FractionalOperator(g.zeta, derivative) for g in position]
            + [FractionalOperator(g.zeta - 1.0, c.operator) for g in attitude]
        )
        self._primed = False

    def reset(self, like: Any = 0.0) -> None:
        """Zero every filter; the D operators are primed again on the next step."""
        self.bank.reset()
        self._primed = False

    def step(self, setpoint, position, quaternion, body_rates) -> ControllerOutput:
        """One control period from position setpoint/measurement (map), attitude and body rates."""
        errors = tuple(s - p for s, p in zip(setpoint, position))
        d_inputs = errors if self.derivative_on_error else tuple(-p for p in position)
        if not self._primed:  # the D inputs are taken as constant before the first sample: no kick
            for k, d in enumerate(d_inputs):
                self.bank.prime(3 + k, d)
            self._primed = True
        outputs, pending = self.bank.evaluate([*errors, *d_inputs, *(-w for w in body_rates)])
        law = self._law(errors, outputs, quaternion)
        thrust, torque, force, p, i, d, frozen, saturated, attitude_error = law
        self.bank.commit(pending, [*frozen] + [False] * 6)
        return ControllerOutput(
            thrust, torque, force, errors, attitude_error, p, i, d, saturated, any_of(frozen)
        )

    def _law(self, errors, outputs, quaternion) -> tuple:
        """``cascade_law`` of one vehicle's operator outputs."""
        return cascade_law(self.gains, self.limits, errors, outputs, quaternion)

    def _attitude(self, quaternion, rate_outputs):
        """τ of the attitude PDs to zero attitude (eqs. 6.27-6.32), and the attitude error."""
        angles = euler_from_quaternion(*quaternion)
        torque = attitude_torque(self.gains, *angles, *rate_outputs)
        return torque, tuple(-a for a in angles)

    def failsafe(self, quaternion, body_rates) -> ControllerOutput:
        """Level attitude and hover thrust; position loops untouched (their states are kept)."""
        c = self.config
        zero = 0.0 * body_rates[0]
        outputs, pending = self.bank.evaluate([zero] * 6 + [-w for w in body_rates])
        self.bank.commit(pending, [True] * 6 + [False] * 3)
        torque, att_error = self._attitude(quaternion, outputs[6:9])
        torque = tuple(clip(t, -c.torque_limit, c.torque_limit) for t in torque)
        zero = 0.0 * torque[0]
        return ControllerOutput.level_hover(c.hover_thrust, torque, att_error, zero)


def make_controller(
    config: ControllerConfig,
) -> CascadeController | SlidingModeController | LqiController:
    """Return the law of ``config.mode``: the cascade (io, fo), the SMC or the payload LQI."""
    if config.mode == "smc":
        return SlidingModeController(config)
    if config.mode == "lqi":
        return LqiController(config)
    return CascadeController(config)
