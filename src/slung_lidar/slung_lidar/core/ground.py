"""The ground under the payload from one scan's other returns, ROS-free (the survey's altimeter).

The returns beyond the payload's range window (``PayloadTracker.range_window``) that lie below
the payload's bottom and within ``radius`` of its vertical (of the drone's, when no payload was
found) are ground. Around that vertical (u, v = x − c_x, y − c_y in base_link) they are fitted by
least squares with the local quadratic

    z = a₀ + a₁ u + a₂ v + a₃ u² + a₄ u v + a₅ v²

(a plane fits the disc's mean height, which a mound's curvature sets below its top),
rejecting in turn the returns farther than ``CLIP_SIGMAS`` robust σ (1.4826 × the median
absolute residual, at least the range noise) until none is. The ground below the payload is
(c_x, c_y, a₀), its upward normal (−a₁, −a₂, 1)/‖·‖, and its σ² the least-squares variance of a₀,
s² [(AᵀA)⁻¹]₀₀, s² the residual variance. With too few returns, or their spread too small to fix
the quadratic (one ring), the fit falls back to a plane, then to nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

CLIP_SIGMAS = 3.0
CLIP_ROUNDS = 4
MAD_TO_SIGMA = 1.4826
MIN_GROUND_POINTS = 12


@dataclass(frozen=True)
class GroundFitConfig:
    """Which returns are ground and how many the fit takes (lengths in m)."""

    radius: float = 0.8  # of the disc around the payload's vertical
    max_points: int = 800  # the fit takes every k-th candidate beyond this many
    range_noise: float = 0.015  # the floor of the robust σ
    clearance: float = 0.05  # ground returns lie this far below the payload's bottom at least


@dataclass
class GroundObservation:
    """The fitted ground below ``centre`` (base_link); meaningful only if ``valid``."""

    valid: bool
    detail: str = ""
    point: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    normal: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    sigma: float = float("nan")
    points: int = 0


def _design(u: np.ndarray, v: np.ndarray, quadratic: bool) -> np.ndarray:
    columns = [np.ones_like(u), u, v]
    if quadratic:
        columns += [u * u, u * v, v * v]
    return np.stack(columns, axis=1)


def _least_squares(A: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Return the coefficients and (AᵀA)⁻¹, or None when A cannot fix them."""
    normal = A.T @ A
    if np.linalg.cond(normal) > 1e10:
        return None
    inverse = np.linalg.inv(normal)
    return inverse @ (A.T @ z), inverse


def fit_ground(
    points: np.ndarray, centre_xy, payload_bottom_z: float, config: GroundFitConfig
) -> GroundObservation:
    """Fit the ground below ``centre_xy`` to the candidate ground ``points`` (N, 3), base_link.

    ``points`` are the scan's returns beyond the payload's range window; those above
    ``payload_bottom_z`` − ``clearance`` or outside the disc are left out (module docstring).
    """
    c = np.asarray(centre_xy, dtype=float)
    u, v = points[:, 0] - c[0], points[:, 1] - c[1]
    near = (u * u + v * v <= config.radius**2) & (
        points[:, 2] < payload_bottom_z - config.clearance
    )
    if np.count_nonzero(near) < MIN_GROUND_POINTS:
        return GroundObservation(
            False, f"{np.count_nonzero(near)} ground returns near the payload"
        )
    stride = max(1, int(np.ceil(np.count_nonzero(near) / config.max_points)))
    u, v, z = u[near][::stride], v[near][::stride], points[near, 2][::stride]
    for quadratic in (True, False):
        fitted = _clipped_fit(_design(u, v, quadratic), z, config)
        if fitted is not None:
            coefficients, variance, kept = fitted
            a0, a1, a2 = coefficients[:3]
            n = np.array([-a1, -a2, 1.0])
            return GroundObservation(
                True,
                "",
                np.array([c[0], c[1], a0]),
                n / np.linalg.norm(n),
                float(np.sqrt(variance)),
                kept,
            )
    return GroundObservation(False, "ground returns too few or too narrow to fit")


def _clipped_fit(
    A: np.ndarray, z: np.ndarray, config: GroundFitConfig
) -> tuple[np.ndarray, float, int] | None:
    """Return the coefficients, the variance of a₀ and the returns kept; None if unfit."""
    keep = np.ones(len(z), dtype=bool)
    for _ in range(CLIP_ROUNDS):
        if np.count_nonzero(keep) < max(MIN_GROUND_POINTS, 2 * A.shape[1]):
            return None
        solved = _least_squares(A[keep], z[keep])
        if solved is None:
            return None
        coefficients, inverse = solved
        residual = z - A @ coefficients
        spread = MAD_TO_SIGMA * np.median(np.abs(residual[keep]))
        inside = np.abs(residual) <= CLIP_SIGMAS * max(spread, config.range_noise)
        if np.array_equal(inside, keep):
            break
        keep = inside
    kept = int(np.count_nonzero(keep))
    dof = max(kept - A.shape[1], 1)
    s2 = float(residual[keep] @ residual[keep]) / dof
    return coefficients, s2 * float(inverse[0, 0]), kept
