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

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .fractional import FractionalOperator, OperatorBank, OperatorSpec
from .gains import IO_GAINS, GainSet, PositionGains, SmcGainSet

MODES = ("io", "fo", "smc")


@dataclass(frozen=True)
class ControllerConfig:
    """Everything that defines the controller apart from its state."""

    mode: str = "io"
    gains: GainSet = IO_GAINS
    operator: OperatorSpec = field(default_factory=OperatorSpec)
    total_mass: float = 1.275          # M + m [kg], for the hover feed-forward
    gravity: float = 9.81
    hover_feedforward: bool = True     # add (M+m)g to the thrust command
    l_roll: float = 0.2                # [m], eq. 6.18
    l_pitch: float = 0.2               # [m], eq. 6.19
    force_limit_xy: float = 10.0       # |F_x|, |F_y| limit [N]
    thrust_max: float = 4 * 5.11       # 4 Kf [N]
    torque_limit: float = 1.0          # |τ| limit per axis [N m]
    derivative_on: str = "measurement"  # or "error"
    integral_band: float = 0.05        # x, y integrate only while |e| < band [m]; 0 = always (literal thesis)
    inertia: tuple[float, float, float] = (0.01, 0.0082, 0.0148)  # Ix, Iy, Iz [kg m²] (SMC's model)
    max_tilt: float = 0.35             # attitude reference limit of the SMC [rad]

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first inconsistent setting."""
        if self.mode not in MODES:
            raise ValueError(f"parameter 'mode' must be one of {MODES}, got '{self.mode}'")
        if self.derivative_on not in ("measurement", "error"):
            raise ValueError(f"parameter 'derivative_on' must be 'measurement' or 'error', got '{self.derivative_on}'")
        for name in ("total_mass", "gravity", "l_roll", "l_pitch", "force_limit_xy", "thrust_max", "torque_limit",
                     "max_tilt"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"parameter '{name}' must be a finite number > 0, got {value}")
        if not all(math.isfinite(i) and i > 0.0 for i in self.inertia):
            raise ValueError(f"parameters 'inertia_x/y/z' must be finite numbers > 0, got {self.inertia}")
        if (self.mode == "smc") != isinstance(self.gains, SmcGainSet):
            raise ValueError(f"mode '{self.mode}' needs {'SMC' if self.mode == 'smc' else 'PID/PD'} gains")
        if self.mode == "io":
            for axis in ("x", "y", "z", "roll", "pitch", "yaw"):
                g = getattr(self.gains, axis)
                if np.any(np.asarray(g.zeta) != 1.0) or np.any(np.asarray(getattr(g, "xi", 1.0)) != 1.0):
                    raise ValueError(f"parameter '{axis}_zeta'/'{axis}_xi' must be 1 in mode 'io'")

    @property
    def hover_thrust(self) -> float:
        """(M+m) g [N]."""
        return self.total_mass * self.gravity


def euler_from_quaternion(qw, qx, qy, qz):
    """Roll, pitch, yaw (ZYX) [rad] of a unit quaternion (w, x, y, z); floats or arrays."""
    if isinstance(qw, np.ndarray):
        atan2, asin = np.arctan2, np.arcsin
        sin_pitch = np.clip(2.0 * (qw * qy - qz * qx), -1.0, 1.0)
    else:
        atan2, asin = math.atan2, math.asin
        sin_pitch = max(-1.0, min(1.0, 2.0 * (qw * qy - qz * qx)))
    roll = atan2(2.0 * (qw * qx + qy * qz), 1.0 - 2.0 * (qx * qx + qy * qy))
    yaw = atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    return roll, asin(sin_pitch), yaw


def _clip(x, low, high):
    if isinstance(x, np.ndarray):
        return np.minimum(np.maximum(x, low), high)
    return min(max(x, low), high)


def position_force(gains: PositionGains, low: float, high: float, integral_band: float, error, integral, derivative):
    """Thesis eqs. 6.11-6.16 for one axis from its operators' outputs, with conditional-integration
    anti-windup: (force, p, i, d, integrator frozen, force clipped)."""
    p = gains.kp * error
    i = gains.ki * integral
    d = gains.kd * derivative
    unclipped = p + i + d
    force = _clip(unclipped, low, high)
    if isinstance(unclipped, np.ndarray):
        freeze = (unclipped > high) & (error > 0) | (unclipped < low) & (error < 0)
        if integral_band > 0.0:
            freeze = freeze | (np.abs(error) >= integral_band)
        clipped = (unclipped > high) | (unclipped < low)
    else:
        freeze = (unclipped > high and error > 0) or (unclipped < low and error < 0) \
            or (integral_band > 0.0 and abs(error) >= integral_band)
        clipped = not (low <= unclipped <= high)
    return force, p, i, d, freeze, clipped


@dataclass
class ControllerOutput:
    """One control step: commands and the internals the status message reports."""

    thrust: Any
    torque: tuple[Any, Any, Any]
    force: tuple[Any, Any, Any]
    position_error: tuple[Any, Any, Any]
    attitude_error: tuple[Any, Any, Any]
    p_term: tuple[Any, Any, Any]
    i_term: tuple[Any, Any, Any]
    d_term: tuple[Any, Any, Any]
    saturated: Any
    anti_windup: Any
    failsafe: bool = False

    @property
    def wrench(self) -> np.ndarray:
        """[F, τx, τy, τz] for the mixer (shape (4,) or (4, N))."""
        return np.array([self.thrust, *self.torque])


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
        self.integral_bands = (c.integral_band, c.integral_band, 0.0)   # z always integrates
        self.attitude_gains = (c.gains.roll, c.gains.pitch, c.gains.yaw)
        # operators 0-2: s^−ξ of the position errors; 3-5: s^ζ of the D inputs; 6-8: s^(ζ−1) of −ω
        self.bank = OperatorBank([FractionalOperator(-g.xi, c.operator) for g in self.position_gains]
                                 + [FractionalOperator(g.zeta, c.operator) for g in self.position_gains]
                                 + [FractionalOperator(g.zeta - 1.0, c.operator) for g in self.attitude_gains])
        self._primed = False

    def reset(self, like: Any = 0.0) -> None:
        """Zero every filter; the D operators are primed again on the next step."""
        self.bank.reset()
        self._primed = False

    def _attitude(self, quaternion, rate_outputs):
        """τ of the attitude PDs to zero attitude (eqs. 6.27-6.32), and the attitude error."""
        errors = tuple(-a for a in euler_from_quaternion(*quaternion))
        torque = tuple(g.kp * e + g.kd * r for g, e, r in zip(self.attitude_gains, errors, rate_outputs))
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
        results = [position_force(g, low, high, band, e, outputs[k], outputs[3 + k])
                   for k, (g, (low, high), band, e) in enumerate(zip(self.position_gains, self.limits,
                                                                     self.integral_bands, errors))]
        self.bank.commit(pending, [r[4] for r in results] + [False] * 6)
        fx, fy, fz = (r[0] for r in results)
        thrust = fz + (c.hover_thrust if c.hover_feedforward else 0.0)
        att_torque, att_error = self._attitude(quaternion, outputs[6:9])
        tau_pos = (-fy * c.l_roll / 2.0, fx * c.l_pitch / 2.0, 0.0 * fx)
        raw_torque = tuple(a + b for a, b in zip(att_torque, tau_pos))
        torque = tuple(_clip(t, -c.torque_limit, c.torque_limit) for t in raw_torque)
        thrust_clipped = _clip(thrust, 0.0, c.thrust_max)
        saturated = _any_of([thrust_clipped != thrust] + [t != r for t, r in zip(torque, raw_torque)]
                            + [r[5] for r in results])
        return ControllerOutput(thrust_clipped, torque, (fx, fy, fz), errors, att_error,
                                tuple(r[1] for r in results), tuple(r[2] for r in results),
                                tuple(r[3] for r in results), saturated, _any_of([r[4] for r in results]))

    def failsafe(self, quaternion, body_rates) -> ControllerOutput:
        """Level attitude and hover thrust; position loops untouched (their states are kept)."""
        c = self.config
        zero = 0.0 * body_rates[0]
        outputs, pending = self.bank.evaluate([zero] * 6 + [-w for w in body_rates])
        self.bank.commit(pending, [True] * 6 + [False] * 3)
        torque, att_error = self._attitude(quaternion, outputs[6:9])
        torque = tuple(_clip(t, -c.torque_limit, c.torque_limit) for t in torque)
        zero = 0.0 * torque[0]
        zeros = (zero, zero, zero)
        return ControllerOutput(c.hover_thrust + zero, torque, zeros, zeros, att_error, zeros, zeros, zeros,
                                False, False, failsafe=True)


def make_controller(config: ControllerConfig) -> Any:
    """The controller of ``config.mode``: the cascade (io, fo) or the sliding-mode controller (smc)."""
    if config.mode == "smc":
        from .smc import SlidingModeController
        return SlidingModeController(config)
    return CascadeController(config)


def _any_of(flags: list) -> Any:
    if any(isinstance(f, np.ndarray) for f in flags):
        return np.logical_or.reduce([np.asarray(f) for f in flags])
    return any(bool(f) for f in flags)
