"""The Quanser QDrone's actuation model (thesis §6.1.2.3, eqs. 6.33-6.38), ROS-free.

Motor layout implied by the thesis's torque rules, in base_link (FLU: x forward, y left):
motor 1 back-right, motor 2 front-right, motor 3 back-left, motor 4 front-left; motors 1 and 4
spin clockwise, 2 and 3 counter-clockwise. The plant applies ``M @ u`` and the mixer inverts
it, so the one matrix below is the single source of both.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from .parameters import default


@dataclass(frozen=True)
class QDroneActuation:
    """Actuator constants: Kf thrust per motor [N], Kt torque per propeller [N m], arms [m]."""

    kf: float = default("kf")
    kt: float = default("kt")
    l_roll: float = default("l_roll")  # motor distance along body y (not given by the thesis)
    l_pitch: float = default("l_pitch")  # motor distance along body x (not given by the thesis)

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first out-of-range constant."""
        for name in ("kf", "kt", "l_roll", "l_pitch"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"parameter '{name}' must be a finite number > 0, got {value!r}")

    def matrix(self) -> np.ndarray:
        """M of thesis eq. 6.38: [F, τx, τy, τz]ᵀ = M u."""
        kf, kt = self.kf, self.kt
        r = kf * self.l_roll / 2.0
        p = kf * self.l_pitch / 2.0
        return np.array([[kf, kf, kf, kf], [-r, -r, r, r], [p, -p, p, -p], [kt, -kt, -kt, kt]])

    def wrench_from_throttle(self, throttle: np.ndarray) -> np.ndarray:
        """[F, τx, τy, τz] (N, N m in base_link) from throttles u1..u4 (shape (4,) or (4, N))."""
        return self.matrix() @ np.asarray(throttle, dtype=float)

    def throttle_from_wrench(self, wrench: np.ndarray) -> np.ndarray:
        """U = M⁻¹ [F, τx, τy, τz] (thesis eq. 6.37), unclipped; shape (4,) or (4, N)."""
        return np.linalg.solve(self.matrix(), np.asarray(wrench, dtype=float))

    def hover_throttle(self, total_mass: float, gravity: float = default("gravity")) -> float:
        """Equal throttle on all motors whose thrust carries ``total_mass``: (M+m) g / (4 Kf)."""
        return total_mass * gravity / (4.0 * self.kf)


def clipped_throttle(u: float) -> float:
    """Return a motor's throttle held in its physical range [0, 1] (thesis eq. 6.38's input).

    The one-vehicle plant's clipping on Python floats, and compiled in the batch plant's kernel.
    """
    return min(max(u, 0.0), 1.0)


def rows_times(rows, values) -> tuple[float, float, float, float]:
    """Return a 4 × 4 matrix (nested lists, or an array) times four floats, as a 4-tuple.

    The plant's ``M u`` and the mixer's ``M⁻¹ w`` for one vehicle on Python floats (numpy's
    per-call cost would dominate four numbers), and compiled in the batch plant's kernel. Each
    sum in the matrix product's order of terms.
    """
    a, b, c, d = values
    return (
        rows[0][0] * a + rows[0][1] * b + rows[0][2] * c + rows[0][3] * d,
        rows[1][0] * a + rows[1][1] * b + rows[1][2] * c + rows[1][3] * d,
        rows[2][0] * a + rows[2][1] * b + rows[2][2] * c + rows[2][3] * d,
        rows[3][0] * a + rows[3][1] * b + rows[3][2] * c + rows[3][3] * d,
    )
