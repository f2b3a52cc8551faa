"""The estimator's measurement models and input conversions, each built once (thesis §4.3.2).

- a drone pose: h(x) = the drone's position, ``H_POSE``;
- a payload detection: h(x) = payload − drone in x, y (eq. 4.31), ``payload_xy_jacobian``;
  with the VLP-16's ring quantization statistically linearized (``DetectionModel``);
- the payload relative to the drone in 3-D with its covariance (``payload_relative``), taut from
  the cable, slack or resting from the detection;
- the inputs: throttles + attitude → the thrust in map (eq. 4.29), an accelerometer's specific
  force → the drone's acceleration in map.
"""

from __future__ import annotations

import bisect
import math
from typing import TYPE_CHECKING

import numpy as np

from slung_model.rotations import vector_into_body

from .quantization import RingQuantization

if TYPE_CHECKING:
    from .estimator import Estimate

#: The states of eq. 4.28: drone x y z, payload x y, then their velocities.
SLUNG_STATES = 10
#: The drone pose's H: the drone's position, states 0–2.
H_POSE = np.hstack([np.eye(3), np.zeros((3, SLUNG_STATES - 3))])


def payload_xy_jacobian(n_states: int = SLUNG_STATES) -> np.ndarray:
    """H of payload − drone in x, y (eq. 4.31) over ``n_states`` states (constant)."""
    H = np.zeros((2, n_states))
    H[0, 3], H[0, 0], H[1, 4], H[1, 1] = 1.0, -1.0, 1.0, -1.0
    return H


def padded(H: np.ndarray, n_states: int) -> np.ndarray:
    """``H`` of the 10 states with zero columns for a model's further states."""
    return np.hstack([H, np.zeros((len(H), n_states - H.shape[1]))])


def relative_xy(x: np.ndarray) -> np.ndarray:
    """h(x) of a detection: payload − drone in x, y (eq. 4.31)."""
    return np.array([x[3] - x[0], x[4] - x[1]])


class DetectionModel:
    """A detection's predicted value, H and added R: eq. 4.31, or with the ring quantization."""

    def __init__(self, ring: RingQuantization, cable_length: float, n_states: int):
        self.ring = ring if ring.active else None
        self.cable_length = cable_length
        self.H = payload_xy_jacobian(n_states)

    def linearize(
        self, x: np.ndarray, P: np.ndarray, rotation
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (h(x), H, R added to eq. 4.32's) at the prior ``x``, ``P``.

        Without ``ring_error`` eq. 4.31 (H constant, nothing added); with it the quantization
        linearized over the prior (``RingQuantization.linearize``), at ``rotation`` (base_link →
        map; None: seen level).
        """
        if self.ring is None:
            return relative_xy(x), self.H, np.zeros((2, 2))
        rotation = np.eye(3) if rotation is None else rotation
        predicted, jacobian, added = self.ring.linearize(
            relative_xy(x), self.H @ P @ self.H.T, rotation, self.cable_length
        )
        return predicted, jacobian @ self.H, added


def payload_relative(estimate: "Estimate", cable_length: float) -> tuple[np.ndarray, np.ndarray]:
    """Return payload − drone (world-aligned) of an estimate and its 3×3 covariance.

    Taut, the height follows from the cable (``payload_relative_covariance``); slack or at rest
    it is the estimate's ``payload_height``, with its σ and no correlation with x and y.
    """
    if estimate.payload_height is None:
        return payload_relative_covariance(estimate.x, estimate.P, cable_length)
    x, P = estimate.x, estimate.P[:SLUNG_STATES, :SLUNG_STATES]
    J = payload_xy_jacobian()
    covariance = np.zeros((3, 3))
    covariance[:2, :2] = J @ P @ J.T
    height, sigma = estimate.payload_height
    covariance[2, 2] = sigma**2
    return np.append(relative_xy(x), height), covariance


def payload_relative_covariance(
    x: np.ndarray, P: np.ndarray, cable_length: float, absolute: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Return payload − drone (world-aligned) of state ``x`` and its 3×3 covariance.

    The vertical offset is −h = −√(L² − Δx² − Δy²) (the taut cable of eq. 4.28's model), its
    variance by first order. With ``absolute`` the covariance is that of the payload's own
    position (drone position + offset, their correlation included).
    """
    P = P[:SLUNG_STATES, :SLUNG_STATES]  # the states of eq. 4.28 (an augmented filter has more)
    dx, dy = x[3] - x[0], x[4] - x[1]
    h = np.sqrt(max(cable_length**2 - dx * dx - dy * dy, 1e-12))
    xy = payload_xy_jacobian()
    J = np.vstack([xy, (dx * xy[0] + dy * xy[1]) / h])  # d(−h) = (dx ddx + dy ddy) / h
    if absolute:
        J[:, 0:3] += np.eye(3)
    return np.array([dx, dy, -h]), J @ P @ J.T


def period_ending_at(input_times: list[int], stamp_ns: int) -> int:
    """Return the index of the input held over the control period that ends at ``stamp_ns``.

    That is the newest input stamped strictly before it (−1: none): an IMU sample at t shows
    the state the plant flew into with the throttle of the period before t.
    """
    return bisect.bisect_left(input_times, stamp_ns) - 1


def thrust_in_map(kf: float, throttle, quaternion) -> tuple[float, float, float] | None:
    """Return the thrust Kf Σu R(q) e3 in map (eq. 4.29), or None for a non-finite message.

    The throttles are clipped to [0, 1] as the motors do; q need not be unit (R(q / |q|)).
    On Python floats: one input per control period (1 kHz).
    """
    values = floats(throttle)
    w, x, y, z = floats(quaternion)
    norm2 = w * w + x * x + y * y + z * z
    if not (math.isfinite(sum(values)) and math.isfinite(norm2) and norm2 > 0.0):
        return None
    thrust = kf * sum(min(max(v, 0.0), 1.0) for v in values)
    scale = thrust / norm2  # the third column of R(q / |q|): the body z axis in map
    return (
        2.0 * (x * z + w * y) * scale,
        2.0 * (y * z - w * x) * scale,
        thrust - 2.0 * (x * x + y * y) * scale,
    )


def acceleration_in_map(q, specific_force, gravity: float) -> list[float] | None:
    """Return a = R(q) f − g e3 of an accelerometer's specific force f (body), or None if NaN.

    The accelerometer measures f = Rᵀ (a − g⃗), g⃗ = (0, 0, −g) (REP-103: z up).
    """
    fx, fy, fz = floats(specific_force)
    if not math.isfinite(fx + fy + fz):
        return None
    w, x, y, z = q
    ax, ay, az = vector_into_body(w, -x, -y, -z, fx, fy, fz)  # R(q) f: base_link into map
    return [ax, ay, az - gravity]


def floats(values) -> list[float]:
    """Return a message's array field (numpy array, array.array, tuple) as Python floats."""
    return values.tolist() if hasattr(values, "tolist") else [float(v) for v in values]
