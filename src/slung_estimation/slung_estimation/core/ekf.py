"""Discrete EKF of thesis §4.2: van Loan discretization, Joseph-form update, gating. ROS-free."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.linalg import expm
from scipy.special import chdtri

from .models import rk4


def van_loan(
    G: np.ndarray, B: np.ndarray, Q: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """A_k and Q_k of thesis eqs. 4.7-4.9 for ẋ = G x + B (u + w), E[w wᵀ] = Q δ(t).

    E = [[−G, B Q Bᵀ], [0, Gᵀ]] Δt, C = expm(E); A_k = (lower-right of C)ᵀ,
    Q_k = A_k · (upper-right of C). (The thesis's eq. 4.7 writes one more Δt inside the block;
    the standard form used here is the one whose Q_k matches the closed form, see the tests.)
    """
    n = G.shape[0]
    E = np.zeros((2 * n, 2 * n))
    E[:n, :n] = -G
    E[:n, n:] = B @ Q @ B.T
    E[n:, n:] = G.T
    C = expm(E * dt)
    A = C[n:, n:].T
    Qk = A @ C[:n, n:]
    return A, 0.5 * (Qk + Qk.T)


@lru_cache(maxsize=64)
def gate_bound(probability: float, dimension: int) -> float:
    """Return the χ² quantile of the innovation gate (cached: ~0.1 ms a call).

    ``scipy.special.chdtri`` is what ``scipy.stats.chi2.ppf`` evaluates (the same number), without
    importing ``scipy.stats`` (a third of a second in every process that loads the EKF).
    """
    return float(chdtri(dimension, 1.0 - probability))


@dataclass
class UpdateResult:
    """What one measurement update did."""

    accepted: bool
    nis: float
    innovation: np.ndarray


class ExtendedKalmanFilter:
    """State, covariance, and the two EKF steps; keeps P symmetric positive definite."""

    def __init__(
        self,
        model,
        x0: np.ndarray,
        P0: np.ndarray,
        input_noise: np.ndarray,
        gate_probability: float = 0.9999,
    ):
        self.model = model
        self.x = np.array(x0, dtype=float)
        self.P = np.array(P0, dtype=float)
        self.Qu = np.array(input_noise, dtype=float)
        self.gate_probability = gate_probability
        self._x0, self._P0 = self.x.copy(), self.P.copy()

    def predict(self, u: np.ndarray, dt: float) -> None:
        """Time update over ``dt`` with input ``u`` held (eqs. 4.5-4.10); the state by RK4 on f."""
        G, B = self.model.jacobians(self.x, u)
        A, Qk = van_loan(G, B, self.Qu, dt)
        self.x = rk4(self.model.f, self.x, np.asarray(u, dtype=float), dt)
        self.P = A @ self.P @ A.T + Qk
        self.P = 0.5 * (self.P + self.P.T)

    def update(
        self,
        z: np.ndarray,
        hx: np.ndarray,
        H: np.ndarray,
        R: np.ndarray,
        gate: bool = True,
        updated: np.ndarray | None = None,
    ) -> UpdateResult:
        """Measurement update (eqs. 4.11-4.13, Joseph form) with a χ² innovation gate.

        ``updated``: the indices of the states the measurement may change; the others are
        *consider* states (Schmidt 1966): their uncertainty enters S, their gain rows are zero.
        The Joseph form keeps P right for that suboptimal gain.
        """
        y = np.asarray(z, dtype=float) - hx
        S = H @ self.P @ H.T + R
        nis = float(y @ np.linalg.solve(S, y))
        if gate and nis > gate_bound(self.gate_probability, len(y)):
            return UpdateResult(False, nis, y)
        K = np.linalg.solve(S, H @ self.P).T
        if updated is not None:
            gain = np.zeros_like(K)
            gain[updated] = K[updated]
            K = gain
        self.x = self.x + K @ y
        I_KH = np.eye(len(self.x)) - K @ H
        self.P = I_KH @ self.P @ I_KH.T + K @ R @ K.T
        self.P = 0.5 * (self.P + self.P.T)
        return UpdateResult(True, nis, y)

    def healthy(self) -> bool:
        """Finite state and a positive-definite covariance."""
        if not (np.all(np.isfinite(self.x)) and np.all(np.isfinite(self.P))):
            return False
        try:
            np.linalg.cholesky(self.P)
        except np.linalg.LinAlgError:
            return False
        return True

    def reset(self, x0: np.ndarray | None = None) -> None:
        """Back to the initial covariance (at ``x0`` if given)."""
        self.x = self._x0.copy() if x0 is None else np.array(x0, dtype=float)
        self.P = self._P0.copy()
