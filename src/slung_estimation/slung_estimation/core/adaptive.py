"""Innovation-driven adaptation of the filter's noise (Q of the forces, R of detections), ROS-free.

A random-walk force state needs a spectral density q: too small and the filter cannot follow a
gust (its σ no longer covers its error), too large and in calm air it widens P for forces that
are not there (σ far above the error). No single q is consistent in both, so q is scaled online
by covariance matching on the normalized innovation squared (Mehra 1972; Bar-Shalom, Li and
Kirubarajan 2001, §11.7): a consistent filter has E[NIS] = m, the measurement's dimension. Each
accepted update moves the log of its sensor's scale by

    log λ ← clip(log λ + (Δt / τ) (NIS / m − 1), log λ_min, log λ_max),

a stochastic approximation of the root of E[NIS / m − 1] = 0 with time constant τ; Δt is the time
since that sensor's previous update, so τ does not depend on the sensor's rate. NIS above m
(innovations the filter did not expect) raises q; NIS below m (a filter more cautious than its
data) lowers it. The drone pose drives the drone's three force walks, the payload detection the
payload's two: each body's force shows first in its own measurement.

NIS alone cannot tell a Q too small from an R too small. The LiDAR's error is not a constant of the
sensor: it grows when the payload swings and the beams see its top face at an angle (in a 2 m/s
wind the detections' x error is about 7 mm against 5 mm in calm air). The detections' R is
therefore estimated from the post-fit residual ε = z − h(x⁺) (Mohamed and Schwarz 1999; Akhlaghi,
Zhou and Huang 2017): E[ε εᵀ] = R − H P⁺ Hᵀ, so

    R ← (1 − β) R + β (ε εᵀ + H P⁺ Hᵀ),   β = 1 − exp(−Δt / τ_R),

per axis (R stays diagonal, as eq. 4.32 has it) and never below ``min_variance``.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

#: which entries of the disturbance noise each sensor's NIS scales (drone x y z, payload x y)
SCALED_BY = {"pose": (0, 1, 2), "payload": (3, 4)}


@dataclass(frozen=True)
class AdaptationConfig:
    """Time constant and bounds of the scales; ``time_constant`` 0 keeps q fixed."""

    time_constant: float = 0.0  # τ [s]
    min_scale: float = 1e-3  # λ_min
    max_scale: float = 1e2  # λ_max

    @property
    def active(self) -> bool:
        """Whether the scales move at all."""
        return self.time_constant > 0.0


class DisturbanceNoiseAdaptation:
    """Keeps one scale per sensor and writes the scaled q into the filter's noise diagonal."""

    def __init__(self, config: AdaptationConfig, nominal: np.ndarray, offset: int):
        self.config = config
        self.nominal = np.asarray(nominal, dtype=float)  # the configured q (5,)
        self.offset = offset  # where q starts on the diagonal of the filter's noise matrix
        self.log_scale = {kind: 0.0 for kind in SCALED_BY}
        self._last_ns: dict[str, int] = {}
        self._bounds = (math.log(config.min_scale), math.log(config.max_scale))

    def scale(self, kind: str) -> float:
        """Return λ of a sensor's forces."""
        return math.exp(self.log_scale[kind])

    def observe(self, kind: str, stamp_ns: int, nis: float, dimension: int, noise: np.ndarray):
        """Move ``kind``'s scale by one accepted update's NIS; write q into ``noise`` in place."""
        last = self._last_ns.get(kind)
        self._last_ns[kind] = stamp_ns
        if last is None or not math.isfinite(nis):
            return
        step = (stamp_ns - last) * 1e-9 / self.config.time_constant
        low, high = self._bounds
        self.log_scale[kind] = min(
            high, max(low, self.log_scale[kind] + step * (nis / dimension - 1.0))
        )
        indices = np.asarray(SCALED_BY[kind])
        positions = self.offset + indices
        noise[positions, positions] = self.nominal[indices] * self.scale(kind)


class MeasurementNoiseAdaptation:
    """A diagonal R that follows the post-fit residuals of its sensor (time constant τ_R)."""

    def __init__(self, time_constant: float, initial, min_variance: float = 1e-12):
        self.time_constant = time_constant
        self.variance = np.array(initial, dtype=float)
        self.min_variance = min_variance
        self._last_ns: int | None = None

    def observe(self, stamp_ns: int, residual: np.ndarray, projected_covariance: np.ndarray):
        """Blend one accepted update's ε² + diag(H P⁺ Hᵀ) into R."""
        last, self._last_ns = self._last_ns, stamp_ns
        sample = np.asarray(residual, dtype=float) ** 2 + np.diag(projected_covariance)
        if last is None or not np.all(np.isfinite(sample)):
            return
        weight = 1.0 - math.exp(-(stamp_ns - last) * 1e-9 / self.time_constant)
        blended = (1.0 - weight) * self.variance + weight * sample
        self.variance = np.maximum(blended, self.min_variance)

    @property
    def matrix(self) -> np.ndarray:
        """Return R (diagonal matrix)."""
        return np.diag(self.variance)
