"""The ground under the payload in ``map``: the tracker's fit with the filter's estimate, ROS-free.

The tracker fits the ground below the payload in base_link (a point q_b and the upward normal
n_b, σ_fit; ``slung_lidar.core.ground``). With the drone's estimated position p_d and the IMU's
attitude R at the scan, the ground in map is the plane through q = p_d + R q_b with normal
n = R n_b, slope g = (−n_x/n_z, −n_y/n_z), and under the payload's estimated (x_p, y_p)

    h = q_z + g · ((x_p, y_p) − (q_x, q_y)),   σ_h² = σ_fit² + σ_zd² + g P_p g

(P_p the payload's horizontal covariance). The antenna (the box's bottom, ``box_height`` / 2
below the payload's centre, which hangs Δz below the drone) is at

    a = Δz − box_height / 2 − (R q_b)_z − g · (Δxy − (R q_b)_xy)

above it, in which the drone's height cancels: σ_a² = σ_fit² + σ_Δz² + g P_Δxy g.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GroundObservation:
    """The tracker's ground below the payload (base_link), as the PayloadDetection carries it."""

    point: np.ndarray  # (3,) m
    normal: np.ndarray  # (3,) unit, upward
    sigma: float  # m, of point's height
    points: int


@dataclass(frozen=True)
class GroundReading:
    """The ground under the payload in map, at a scan's stamp (what ``slung/ground`` carries)."""

    stamp_ns: int
    point: np.ndarray  # (3,) the payload's x, y and the ground's height there [m]
    height_sigma: float
    normal: np.ndarray  # (3,) unit, upward
    antenna_height: float  # the box's bottom above the ground [m]
    antenna_height_sigma: float
    points: int

    @property
    def slope(self) -> tuple[float, float]:
        """Return the ground's gradient (∂h/∂x, ∂h/∂y) at ``point``."""
        n = self.normal
        return -n[0] / n[2], -n[1] / n[2]

    def height_at(self, x: float, y: float) -> float:
        """Return the local plane's height at (x, y) [m] (the fit is local: stay near)."""
        gx, gy = self.slope
        return float(self.point[2] + gx * (x - self.point[0]) + gy * (y - self.point[1]))


def plane_in_map(
    rotation: np.ndarray, observation: GroundObservation
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the fit in map axes: drone → ground point R q_b, normal R n_b, slope g."""
    offset = rotation @ np.asarray(observation.point, dtype=float)
    n = rotation @ np.asarray(observation.normal, dtype=float)
    return offset, n, np.array([-n[0] / n[2], -n[1] / n[2]])


def ground_below(
    relative: np.ndarray, rotation: np.ndarray, observation: GroundObservation
) -> float:
    """Return the sensed ground's height under the payload relative to the drone [m].

    The plane through R q_b with normal R n_b, at the payload's offset ``relative`` (map axes):
    (R q_b)_z + g · (Δxy − (R q_b)_xy), what the cable's models compare the box with.
    """
    offset, _, g = plane_in_map(rotation, observation)
    return _below(relative, offset, g)


def _below(relative: np.ndarray, offset: np.ndarray, g: np.ndarray) -> float:
    return float(offset[2] + g @ (np.asarray(relative[:2], dtype=float) - offset[:2]))


def ground_reading(
    stamp_ns: int,
    drone: np.ndarray,
    drone_z_variance: float,
    payload_xy: np.ndarray,
    payload_xy_covariance: np.ndarray,
    relative: np.ndarray,
    relative_covariance: np.ndarray,
    rotation: np.ndarray,
    observation: GroundObservation,
    box_height: float,
) -> GroundReading:
    """Return the ground under the payload in map (module docstring)."""
    offset, n, g = plane_in_map(rotation, observation)
    q = drone + offset
    height = float(q[2] + g @ (payload_xy - q[:2]))
    fit = observation.sigma**2
    height_var = fit + drone_z_variance + float(g @ payload_xy_covariance @ g)
    antenna = float(relative[2]) - 0.5 * box_height - _below(relative, offset, g)
    antenna_var = fit + relative_covariance[2, 2] + float(g @ relative_covariance[:2, :2] @ g)
    return GroundReading(
        stamp_ns,
        np.array([payload_xy[0], payload_xy[1], height]),
        float(np.sqrt(height_var)),
        n / np.linalg.norm(n),
        antenna,
        float(np.sqrt(antenna_var)),
        observation.points,
    )
