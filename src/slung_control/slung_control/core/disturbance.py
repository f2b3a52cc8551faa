"""The reference that holds the payload still under the EKF's external forces, ROS-free.

A force F_p on the payload (the wind's drag) is met only by the cable: for the payload to stay
where it is, x_p fixed, the lqi model's payload equation m ẍ_p = −m g r/L − b ṙ + F_p asks for
the offset r = L F_p / (m g) (the damping's share b ṙ is second order), and the drone must fly
x_d = x_p − r, so its acceleration is −r̈. The drone equation M v̇_d = T θ + m g r/L + b ṙ + F_d
then asks for the tilt θ = −(M r̈ + F_p + F_d) / T, and the attitude PD for the input
F = (k_p θ + k_d θ̇) / (l/2) (``hover.AxisModel``). Every state of the reference follows from the
forces and their first two derivatives.

The forces come from the EKF a few times per scan, noisy and in steps; with a bandwidth ω > 0
(``disturbance_bandwidth``) each goes through a critically damped second-order filter whose
states give F, Ḟ and F̈; with ω = 0 (the default) the forces are taken as they are, without
rates: the static equilibrium (the drone r upwind, the tilt that holds both bodies). The
rates pay only on forces known early: in the comparison's gusts, flown on the truth's forces
0.1 s late, ω = 10 rad/s brings the payload's hold drift from 31-37 cm to 17-22 cm; on the
EKF's forces (0.25 s late, 0.05 N RMS off) it does not (``bench/wind_feedforward.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .hover import AxisModel, zero_order_hold


@dataclass(frozen=True)
class HoldShift:
    """What one axis' reference changes by to hold the payload under the forces."""

    swing: float = 0.0  # r [m]
    swing_rate: float = 0.0  # ṙ [m/s]
    tilt: float = 0.0  # θ [rad]
    tilt_rate: float = 0.0  # θ̇ [rad/s]
    force: float = 0.0  # F [N]


class ForceFilter:
    """Critically damped second-order low-pass of (N,) forces: value, rate and acceleration.

    F̈ = ω² (u − F) − 2 ω Ḟ, advanced exactly over each step for an input held over it.
    """

    def __init__(self, bandwidth: float, dt: float, size: int) -> None:
        self.bandwidth = bandwidth
        w = bandwidth
        A = np.array([[0.0, 1.0], [-w * w, -2.0 * w]])
        self._transition, self._input = zero_order_hold(A, np.array([0.0, w * w]), dt)
        self.state = np.zeros((2, size))  # rows: F, Ḟ
        self._started = False

    def step(self, forces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance one step with ``forces`` held; return (F, Ḟ, F̈) after it."""
        u = np.asarray(forces, dtype=float)
        if not self._started:  # start at rest on the first forces: no transient from zero
            self.state[0], self._started = u, True
        self.state = self._transition @ self.state + np.outer(self._input, u)
        w = self.bandwidth
        acceleration = w * w * (u - self.state[0]) - 2.0 * w * self.state[1]
        return self.state[0], self.state[1], acceleration


def hold_shift(
    model: AxisModel, payload: tuple[float, float, float], drone: tuple[float, float]
) -> HoldShift:
    """Return the shift that holds the payload still under the forces on one axis.

    ``payload``: (F_p, Ḟ_p, F̈_p), ``drone``: (F_d, Ḟ_d) [N, N/s, N/s²] (module docstring).
    """
    M, m, L, g = model.drone_mass, model.payload_mass, model.cable_length, model.gravity
    thrust = (M + m) * g
    k = L / (m * g)
    force, rate, acceleration = payload
    tilt = -(M * k * acceleration + force + drone[0]) / thrust
    tilt_rate = -(rate + drone[1]) / thrust
    return HoldShift(
        swing=k * force,
        swing_rate=k * rate,
        tilt=tilt,
        tilt_rate=tilt_rate,
        force=(model.att_kp * tilt + model.att_kd * tilt_rate) / model.arm,
    )
