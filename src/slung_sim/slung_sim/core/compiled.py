"""The simulated plant's and sensors' batch work compiled with numba, ROS-free.

``sensors.imu_reading`` (and what it calls: ``sensors.perturbed``,
``slung_model.rotations.quaternion_product`` and ``vector_into_body``) is written once on scalars;
one vehicle runs it on Python floats, a batch (the tuner's swarm) runs its nopython twin over
every column here (``dynamics_kernels.compile_functions``), instead of ~40 numpy calls on
N-vectors each step. Every column sees the same noise draw (common random numbers).

``taut_batch_step`` is a batch plant's whole control period while every cable is taut (the
tuner's common case): throttles clipped and mixed, the RK4 substeps, the domain checks that hold
a column as failed, the drone's acceleration and the tension at the new state, and the columns
whose cable goes slack now — in one call, where the plant otherwise pays ~30 numpy calls on
N-vectors. It calls the dynamics' own compiled functions (``dynamics_kernels``); the batch
plant (``batch.BatchPlant``) handles the rare slack columns it reports with the one-vehicle
code.
"""

from __future__ import annotations

import math
import sys

import numba
import numpy as np

from slung_model import actuation, dynamics, rotations

from . import cable, dynamics_kernels, sensors
from .dynamics_kernels import compile_functions, kernel_options

_KERNEL = kernel_options(
    sys.modules[__name__], sensors, cable, rotations, dynamics, actuation, dynamics_kernels
)
_rk4_rows = dynamics_kernels._rk4_rows
_ACTUATION = compile_functions(actuation, ("rows_times", "clipped_throttle"), options=_KERNEL)
_rows_times, _clipped_throttle = _ACTUATION["rows_times"], _ACTUATION["clipped_throttle"]
_goes_slack = compile_functions(cable, ("goes_slack",), options=_KERNEL)["goes_slack"]
_drone_driven_acceleration = dynamics_kernels._drone_driven_acceleration
_imu_reading = compile_functions(
    sensors, ("perturbed", "imu_reading"), overrides=dynamics_kernels.ROTATIONS, options=_KERNEL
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


#: ``taut_batch_step``'s result codes
STEP_OK, STEP_NON_FINITE_INPUT = 0, 1


@numba.njit(**_KERNEL)
def _finite_inputs(u, drone_force, payload_force):
    total = 0.0
    for v in (u, drone_force, payload_force):
        for i in range(v.shape[0]):
            for c in range(v.shape[1]):
                total += v[i, c]
    return math.isfinite(total)


@numba.njit(**_KERNEL)
def column_left_domain(x, length, crash_height):
    """Say whether a new state is non-finite, its payload at or above the drone, or crashed."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return True
    dx, dy = x[3] - x[0], x[4] - x[1]
    return not (length * length - dx * dx - dy * dy > 0.0) or x[2] <= crash_height


@numba.njit(**_KERNEL)
def _taut_kernel(
    previous, u, mix, h, substeps, drone_force, payload_force, params, limits, skip, out
):
    new, wrench, clipped, acceleration, tension, failed, leaving = out
    length, crash_height, payload_floor = limits
    if not _finite_inputs(u, drone_force, payload_force):
        return STEP_NON_FINITE_INPUT
    for c in range(previous.shape[1]):
        d, p = c % drone_force.shape[1], c % payload_force.shape[1]  # (3, 1): one for all
        fd = (drone_force[0, d], drone_force[1, d], drone_force[2, d])
        fp = (payload_force[0, p], payload_force[1, p], payload_force[2, p])
        for j in range(4):
            clipped[j, c] = _clipped_throttle(u[j, c])
        mixed = _rows_times(mix, (clipped[0, c], clipped[1, c], clipped[2, c], clipped[3, c]))
        for i in range(4):
            wrench[i, c] = mixed[i]
        torque = (mixed[1], mixed[2], mixed[3])
        x = previous[:, c].copy()
        if skip[c]:  # a slack cable: the plant flies this column itself
            new[:, c], leaving[c] = x, False
            continue
        for _ in range(substeps):
            x, _ = _rk4_rows(x, h, wrench[0, c], torque, fd, fp, params, math.sqrt)
        if failed[c] or column_left_domain(x, length, crash_height):
            x = previous[:, c].copy()  # held at its last valid state
            failed[c] = True
        new[:, c] = x
        qdd, tension[c] = _drone_driven_acceleration(x, wrench[0, c], fd, fp, params, math.sqrt)
        for i in range(3):
            acceleration[i, c] = qdd[i]
        dx, dy = x[3] - x[0], x[4] - x[1]
        zp = x[2] - dynamics_kernels.cable_height(dx, dy, length, math.sqrt)
        leaving[c] = not failed[c] and _goes_slack(tension[c], zp, payload_floor)
    return STEP_OK


def taut_batch_step(
    previous: np.ndarray,
    throttle,
    mix: np.ndarray,
    h: float,
    substeps: int,
    drone_force: np.ndarray,
    payload_force: np.ndarray,
    params,
    limits: tuple[float, float, float],
    failed: np.ndarray,
    skip: list[int],
):
    """One control period of a batch's taut columns (``BatchPlant.step``; ``SlungPlant``'s lines).

    ``limits``: cable length, the drone's crash height (-inf without a ground) and the
    payload's floor. ``failed`` (N,) is updated in place: a column that leaves the
    model's domain is held at ``previous``. The columns ``skip`` (slack cables) keep their
    state; their acceleration and tension are not meaningful. Returns None for non-finite
    throttles or forces (no state is touched), else (new state, wrench (4, N), clipped
    throttles, drone acceleration, tension, columns whose cable goes slack now).
    """
    n = previous.shape[1]
    skipped = np.zeros(n, dtype=np.bool_)
    skipped[skip] = True
    out = (
        np.empty((dynamics.STATE_SIZE, n)),
        np.empty((4, n)),
        np.empty((4, n)),
        np.empty((3, n)),
        np.empty(n),
        failed,
        np.empty(n, dtype=np.bool_),
    )
    code = _taut_kernel(
        np.ascontiguousarray(previous, dtype=float),
        dynamics_kernels._columns(throttle, 4, n),
        mix,
        float(h),
        int(substeps),
        dynamics_kernels._columns(drone_force, 3, n, shared=True),
        dynamics_kernels._columns(payload_force, 3, n, shared=True),
        params,
        limits,
        skipped,
        out,
    )
    return None if code == STEP_NON_FINITE_INPUT else out[:5] + out[6:]
