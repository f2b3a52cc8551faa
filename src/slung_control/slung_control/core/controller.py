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

Inputs and outputs are floats (one controller) or arrays with a trailing batch axis (the tuner).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from slung_model.rotations import euler_from_quaternion  # noqa: F401 - public here too

from .fractional import FractionalOperator, OperatorBank
from .gains import PositionGains
from .law import MODES, ControllerConfig, ControllerOutput, any_of, clip  # noqa: F401 - public here
from .smc import SlidingModeController


def position_force(
    gains: PositionGains,
    low: float,
    high: float,
    integral_band: float,
    error,
    integral,
    derivative,
):
    """Return thesis eqs. 6.11-6.16 for one axis from its operators' outputs.

    With conditional-integration anti-windup: (force, p, i, d, integrator frozen, clipped).
    """
    p = gains.kp * error
    i = gains.ki * integral
    d = gains.kd * derivative
    unclipped = p + i + d
    force = clip(unclipped, low, high)
    if isinstance(unclipped, np.ndarray):
        freeze = (unclipped > high) & (error > 0) | (unclipped < low) & (error < 0)
        if integral_band > 0.0:
            freeze = freeze | (np.abs(error) >= integral_band)
        clipped = (unclipped > high) | (unclipped < low)
    else:
        freeze = (
            (unclipped > high and error > 0)
            or (unclipped < low and error < 0)
            or (integral_band > 0.0 and abs(error) >= integral_band)
        )
        clipped = not (low <= unclipped <= high)
    return force, p, i, d, freeze, clipped


class CascadeController:
    """Position PIDs → force-to-command mapping + attitude PDs → [thrust, τx, τy, τz]."""

    def __init__(self, config: ControllerConfig):
        config.validate()
        self.config = config
        c = config
        lim = c.force_limit_xy
        z_low = -c.hover_thrust if c.hover_feedforward else 0.0
        z_high = c.thrust_max - (c.hover_thrust if c.hover_feedforward else 0.0)
        self.derivative_on_error = c.derivative_on == "error"
        self.position_gains = (c.gains.x, c.gains.y, c.gains.z)
        self.limits = ((-lim, lim), (-lim, lim), (z_low, z_high))
        self.integral_bands = (c.integral_band, c.integral_band, 0.0)  # z always integrates
        self.attitude_gains = (c.gains.roll, c.gains.pitch, c.gains.yaw)
        # operators 0-2: s^−ξ of the position errors; 3-5: s^ζ of the D inputs; 6-8: s^(ζ−1) of −ω
        derivative = replace(c.operator, dc_zero=c.derivative_dc_zero)
        self.bank = OperatorBank(
            [FractionalOperator(-g.xi, c.operator) for g in self.position_gains]
            + [FractionalOperator(g.zeta, derivative) for g in self.position_gains]
            + [FractionalOperator(g.zeta - 1.0, c.operator) for g in self.attitude_gains]
        )
        self._primed = False

    def reset(self, like: Any = 0.0) -> None:
        """Zero every filter; the D operators are primed again on the next step."""
        self.bank.reset()
        self._primed = False

    def _attitude(self, quaternion, rate_outputs):
        """τ of the attitude PDs to zero attitude (eqs. 6.27-6.32), and the attitude error."""
        errors = tuple(-a for a in euler_from_quaternion(*quaternion))
        torque = tuple(
            g.kp * e + g.kd * r for g, e, r in zip(self.attitude_gains, errors, rate_outputs)
        )
        return torque, errors

    def step(self, setpoint, position, quaternion, body_rates) -> ControllerOutput:
        """One control period from position setpoint/measurement (map), attitude and body rates."""
        c = self.config
        errors = tuple(s - p for s, p in zip(setpoint, position))
        d_inputs = errors if self.derivative_on_error else tuple(-p for p in position)
        if not self._primed:  # the D inputs are taken as constant before the first sample: no kick
            for k, d in enumerate(d_inputs):
                self.bank.prime(3 + k, d)
            self._primed = True
        outputs, pending = self.bank.evaluate([*errors, *d_inputs, *(-w for w in body_rates)])
        results = [
            position_force(g, low, high, band, e, outputs[k], outputs[3 + k])
            for k, (g, (low, high), band, e) in enumerate(
                zip(self.position_gains, self.limits, self.integral_bands, errors)
            )
        ]
        self.bank.commit(pending, [r[4] for r in results] + [False] * 6)
        fx, fy, fz = (r[0] for r in results)
        thrust = fz + (c.hover_thrust if c.hover_feedforward else 0.0)
        att_torque, att_error = self._attitude(quaternion, outputs[6:9])
        tau_pos = (-fy * c.l_roll / 2.0, fx * c.l_pitch / 2.0, 0.0 * fx)
        raw_torque = tuple(a + b for a, b in zip(att_torque, tau_pos))
        torque = tuple(clip(t, -c.torque_limit, c.torque_limit) for t in raw_torque)
        thrust_clipped = clip(thrust, 0.0, c.thrust_max)
        saturated = any_of(
            [thrust_clipped != thrust]
            + [t != r for t, r in zip(torque, raw_torque)]
            + [r[5] for r in results]
        )
        return ControllerOutput(
            thrust_clipped,
            torque,
            (fx, fy, fz),
            errors,
            att_error,
            tuple(r[1] for r in results),
            tuple(r[2] for r in results),
            tuple(r[3] for r in results),
            saturated,
            any_of([r[4] for r in results]),
        )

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


def make_controller(config: ControllerConfig) -> CascadeController | SlidingModeController:
    """Return the law of ``config.mode``: the cascade (io, fo) or the sliding-mode controller."""
    if config.mode == "smc":
        return SlidingModeController(config)
    return CascadeController(config)
