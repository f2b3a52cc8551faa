"""The simulated sensors' element-wise functions compiled with numba for a batch, ROS-free.

``sensors.imu_reading`` (and what it calls: ``sensors.perturbed``,
``slung_model.rotations.quaternion_product`` and ``vector_into_body``) is written once on scalars;
one vehicle runs it on Python floats, a batch (the tuner's swarm) runs its nopython twin over
every column here (``slung_model.compiled.compile_functions``), instead of ~40 numpy calls on
N-vectors each step. Every column sees the same noise draw (common random numbers).
"""

from __future__ import annotations

import sys

import numba
import numpy as np

from slung_model import rotations
from slung_model.compiled import compile_functions, kernel_options

from . import sensors

_KERNEL = kernel_options(sys.modules[__name__], sensors, rotations)
_rotations = compile_functions(
    rotations, ("quaternion_product", "vector_into_body"), options=_KERNEL
)
_imu_reading = compile_functions(
    sensors, ("perturbed", "imu_reading"), overrides=_rotations, options=_KERNEL
)["imu_reading"]


@numba.njit(**_KERNEL)
def _imu_kernel(quaternion, rates, acceleration, noise, gravity, scales, out):
    for c in range(quaternion.shape[1]):
        values = _imu_reading(
            quaternion[0, c],
            quaternion[1, c],
            quaternion[2, c],
            quaternion[3, c],
            rates[0, c],
            rates[1, c],
            rates[2, c],
            acceleration[0, c],
            acceleration[1, c],
            acceleration[2, c],
            noise,
            gravity,
            scales,
        )
        for i in range(10):
            out[i, c] = values[i]


def imu_columns(quaternion, rates, acceleration, noise, gravity: float, scales) -> np.ndarray:
    """``sensors.imu_reading`` of every column of a batch: (10, N) rows (orientation, rates, f)."""
    quaternion = np.ascontiguousarray(quaternion, dtype=float)
    out = np.empty((10, quaternion.shape[1]))
    _imu_kernel(
        quaternion,
        np.ascontiguousarray(rates, dtype=float),
        np.ascontiguousarray(acceleration, dtype=float),
        np.ascontiguousarray(noise, dtype=float),
        float(gravity),
        tuple(float(v) for v in scales),
        out,
    )
    return out
