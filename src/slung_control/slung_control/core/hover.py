"""The drone + pendulum + attitude-loop model of one horizontal axis, linearized about hover.

ROS-free; the equations are ``lqi``'s (its module docstring); ``zero_order_hold`` steps such
linear systems exactly over a control period. States [x_d, v_d, r, ṙ, θ, q, ξ]
with the payload, [x_d, v_d, θ, q, ξ] for the lumped vehicle (drone and payload as one mass).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import cont2discrete


@dataclass(frozen=True)
class AxisModel:
    """The linearized horizontal axis: masses, cable, damping, inertia, arm, attitude PD."""

    drone_mass: float
    payload_mass: float
    cable_length: float
    damping: float
    gravity: float
    inertia: float
    arm: float  # l/2: torque per unit F [m]
    att_kp: float
    att_kd: float

    def matrices(self, payload: bool) -> tuple[np.ndarray, np.ndarray]:
        """Return (A, B) of [x_d, v_d, r, ṙ, θ, q, ξ] (payload) or [x_d, v_d, θ, q, ξ]."""
        M, m, L, b, g = (
            self.drone_mass,
            self.payload_mass,
            self.cable_length,
            self.damping,
            self.gravity,
        )
        thrust = (M + m) * g
        if not payload:  # the lumped vehicle
            A = np.zeros((5, 5))
            A[0, 1] = 1.0
            A[1, 2] = thrust / (M + m)
            A[2, 3] = 1.0
            A[3, 2], A[3, 3] = -self.att_kp / self.inertia, -self.att_kd / self.inertia
            A[4, 0] = 1.0
            B = np.zeros((5, 1))
            B[3, 0] = self.arm / self.inertia
            return A, B
        A = np.zeros((7, 7))
        A[0, 1] = 1.0
        A[1, 2], A[1, 3], A[1, 4] = m * g / (L * M), b / M, thrust / M  # v̇_d
        A[2, 3] = 1.0
        A[3] = -A[1]  # r̈ = −v̇_d − (g/L) r − (b/m) ṙ
        A[3, 2] -= g / L
        A[3, 3] -= b / m
        A[4, 5] = 1.0
        A[5, 4], A[5, 5] = -self.att_kp / self.inertia, -self.att_kd / self.inertia
        A[6, 0], A[6, 2] = 1.0, 1.0  # ξ̇ = x_p − x_ref
        B = np.zeros((7, 1))
        B[5, 0] = self.arm / self.inertia
        return A, B


def zero_order_hold(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Return (Φ, Γ) of ẋ = A x + B u with u held over ``dt`` (exact; B one input column)."""
    n = len(A)
    phi, gamma, *_ = cont2discrete(
        (A, np.reshape(B, (n, 1)), np.zeros((1, n)), np.zeros((1, 1))), dt, method="zoh"
    )
    return phi, gamma[:, 0]
