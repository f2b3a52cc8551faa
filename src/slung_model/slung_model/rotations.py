"""Rotations and attitude representations shared by every package, ROS-free.

Quaternions are (w, x, y, z) and rotate body (``base_link``, FLU) vectors into the world
(``map``, ENU); Euler angles are roll, pitch, yaw in the ZYX convention, R = Rz(yaw) Ry(pitch)
Rx(roll). Functions take one quaternion or, where they say so, a batch.
"""

from __future__ import annotations

import math

import numpy as np


def quaternion_product(aw, ax, ay, az, bw, bx, by, bz):
    """Hamilton product a ⊗ b of (w, x, y, z) quaternions, on scalars or rows (compiles too)."""
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def vector_into_body(w, x, y, z, vx, vy, vz):
    """Rᵀ v for the rotation (body → world) of a unit quaternion, on scalars or rows."""
    # v' = v + 2 u × (u × v − w v) with u = −(x, y, z) (the conjugate rotation)
    ux, uy, uz = -x, -y, -z
    cx = uy * vz - uz * vy + w * vx
    cy = uz * vx - ux * vz + w * vy
    cz = ux * vy - uy * vx + w * vz
    return (
        vx + 2.0 * (uy * cz - uz * cy),
        vy + 2.0 * (uz * cx - ux * cz),
        vz + 2.0 * (ux * cy - uy * cx),
    )


def rotation_matrix(quat: np.ndarray) -> np.ndarray:
    """3×3 rotation matrix (body → world) of a unit quaternion (w, x, y, z)."""
    w, x, y, z = quat
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def rotation_matrices(q: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotation matrices (body → world) of (N, 4) unit quaternions (w, x, y, z)."""
    w, x, y, z = np.asarray(q, dtype=float).T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=1,
    )


def euler_from_quaternion(qw, qx, qy, qz):
    """Roll, pitch, yaw (ZYX) [rad] of a unit quaternion (w, x, y, z); floats or arrays.

    Compiles with numba too (``slung_sim.core.dynamics_kernels``), which resolves the float branch.
    """
    if isinstance(qw, float):
        atan2, asin = math.atan2, math.asin
        sin_pitch = max(-1.0, min(1.0, 2.0 * (qw * qy - qz * qx)))
    else:
        atan2, asin = np.arctan2, np.arcsin
        sin_pitch = np.clip(2.0 * (qw * qy - qz * qx), -1.0, 1.0)
    roll = atan2(2.0 * (qw * qx + qy * qz), 1.0 - 2.0 * (qx * qx + qy * qy))
    yaw = atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    return roll, asin(sin_pitch), yaw


def quaternion_from_rpy(
    roll: float, pitch: float, yaw: float
) -> tuple[float, float, float, float]:
    """(w, x, y, z) of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )
