"""The VLP-16's ring quantization of a payload detection, as a measurement model, ROS-free.

The VLP-16's 16 rings lie 2° apart in elevation (3.5 cm at a payload 1 m below). Along the ring
direction — the drone's x axis, the sensor being mounted with its spin axis there — the tracker's
centroid of the box's returns moves only when a ring enters or leaves the box, so its x error is a
deterministic function of where the payload sits inside the ring grid, its *ring phase* φ (the
elevation it is seen at, in ring spacings, modulo 1): almost flat in φ (the centroid stays while
the box moves, error slope −1), with a jump where the set of rings that hit the box changes. On the
runs of ``slung robustness`` the table ``slung tune-ekf --ring-quantization`` fitted on one nominal
run takes the x error's RMS from 4.9-8.1 mm to 1.4-3.3 mm (``tools/detection_error.py``). That
error repeats while the payload stays within one cell (in a steady wind: lag-one correlation 0.4 of
successive detections), so a white R cannot describe it.

The model: z = d_xy + u · Δ g(φ(d)) + v, where d is payload − drone (world-aligned, on the taut
cable), u the drone's x axis in world x, y, Δ the ring spacing at the payload's range, g the
table (base-x error in ring spacings per bin of φ) and v white (R). h(x) is a staircase, so its
derivative says nothing within a cell and everything at a jump; the filter therefore linearizes
it *statistically* over its own prior (statistical linear regression: Gelb 1974, *Applied
Optimal Estimation*, §6.2; quantized measurements: Curry 1970): with φ ~ N(φ̂, σ²) from the
prior covariance,

    ḡ = E[Δ g(φ)],   k = Cov(Δ g, φ) / σ²,   R_q = Var(Δ g) − k² σ²,

by quadrature in φ alone (a dense grid over ±6σ). The update then uses z_pred = d̂_xy + u ḡ,
H = (I + u k ∂φ/∂d) ∂d/∂x and R + u R_q uᵀ. A prior narrower than the table's features gives
the local slope (no x information inside a flat cell, much at a jump); a wide one gives slope
≈ 0 of the error (H ≈ I) with R_q ≈ the quantization's variance, the usual white model.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from slung_model.frames import LIDAR_MOUNT_OFFSET, R_BASE_LIDAR, RING_SPACING_DEG


def normal_quadrature(span: float, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Return nodes on [−span, span] and weights (summing to 1) of a standard normal.

    An evenly spaced grid: g has kinks and near-jumps, which a Gauss-Hermite rule of a few nodes
    integrates badly (the Monte Carlo test of ``linearize`` failed with 15 of them).
    """
    nodes = np.linspace(-span, span, count)
    weights = np.exp(-0.5 * nodes**2)
    return nodes, weights / weights.sum()


_NODES, _WEIGHTS = normal_quadrature(6.0, 481)
_STEP_M = 1e-6  # central-difference step of ∂φ/∂d [m]


def ring_coordinate(base_offset, mount_offset=LIDAR_MOUNT_OFFSET) -> tuple[float, float]:
    """Return the elevation a base_link point is seen at, in ring spacings, and the spacing [m].

    The ring phase is the first value modulo 1; the spacing is the range × 2°.
    """
    b = np.asarray(base_offset, dtype=float) - np.asarray(mount_offset, dtype=float)
    seen = b @ R_BASE_LIDAR
    elevation = math.degrees(math.atan2(seen[2], math.hypot(seen[0], seen[1])))
    return elevation / RING_SPACING_DEG, float(np.linalg.norm(b)) * math.radians(RING_SPACING_DEG)


@dataclass(frozen=True)
class RingQuantization:
    """The table g: the centroid's base-x error [ring spacings] per bin of the ring phase."""

    table: tuple[float, ...]
    mount_offset: tuple[float, float, float] = LIDAR_MOUNT_OFFSET
    #: σ [ring spacings] of where the sensor sees the payload in the grid about where the model
    #: puts it (attitude error, the box's tilt, the table's bins): blurs the jumps
    phase_noise: float = 0.0

    @property
    def active(self) -> bool:
        """Whether the table models any error (all zeros: the plain white model)."""
        return any(v != 0.0 for v in self.table)

    def error(self, coordinate) -> np.ndarray:
        """Return g at ring coordinates (periodic linear interpolation between bin centres)."""
        n = len(self.table)
        centres = (np.arange(n) + 0.5) / n
        return np.interp(np.mod(coordinate, 1.0), centres, self.table, period=1.0)

    def linearize(
        self,
        relative_xy: np.ndarray,
        covariance_xy: np.ndarray,
        rotation: np.ndarray,
        length: float,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return the predicted detection, its Jacobian in (dx, dy) and the added R (2 × 2).

        ``relative_xy`` and ``covariance_xy``: the prior's payload − drone x, y (world) and
        their covariance; ``rotation``: base_link → map at the detection's stamp; ``length``:
        the cable (the vertical offset is −√(L² − dx² − dy²), as in the filter's model).
        """
        coordinate, spacing = self._coordinate(relative_xy, rotation, length)
        gradient = np.array(
            [
                (
                    self._coordinate(relative_xy + step, rotation, length)[0]
                    - self._coordinate(relative_xy - step, rotation, length)[0]
                )
                / (2.0 * _STEP_M)
                for step in (np.array([_STEP_M, 0.0]), np.array([0.0, _STEP_M]))
            ]
        )
        state_variance = max(float(gradient @ covariance_xy @ gradient), 0.0)
        sigma = max(math.sqrt(state_variance + self.phase_noise**2), 1e-6)
        values = spacing * self.error(coordinate + sigma * _NODES)
        mean = float(_WEIGHTS @ values)
        slope = float(_WEIGHTS @ ((values - mean) * _NODES)) / sigma  # E[dg/dφ] (Stein's lemma)
        variance = max(float(_WEIGHTS @ (values - mean) ** 2) - slope**2 * state_variance, 0.0)
        axis = rotation[:2, 0]  # the drone's x axis, along which the rings quantize, in map x, y
        jacobian = np.eye(2) + np.outer(axis, slope * gradient)
        return relative_xy + axis * mean, jacobian, variance * np.outer(axis, axis)

    def _coordinate(
        self, relative_xy: np.ndarray, rotation: np.ndarray, length: float
    ) -> tuple[float, float]:
        dx, dy = float(relative_xy[0]), float(relative_xy[1])
        below = math.sqrt(max(length * length - dx * dx - dy * dy, 1e-12))
        return ring_coordinate(rotation.T @ np.array([dx, dy, -below]), self.mount_offset)
