"""The control core's element-wise functions compiled with numba for a swarm, ROS-free.

``fractional.section_step`` (one second-order section), ``controller.cascade_law`` (one
vehicle's cascade from its operators' outputs) and ``smc.sliding_mode_law`` (one vehicle's
sliding-mode command) are the only places that arithmetic is written;
one controller runs them on Python floats, the tuner's batch runs their nopython twins
(``slung_sim.core.dynamics_kernels.compile_functions``) over every column, which replaces the
~10 numpy calls per section and the ~80 per law step that a batch otherwise pays each sample.
"""

from __future__ import annotations

import sys
from typing import Any

import numba
import numpy as np

from slung_control.core import controller, fractional, smc
from slung_model import layouts, rotations
from slung_model.layouts import CASCADE_CONTROLLER, CASCADE_LAW, LEVEL_TORQUES, SLIDING_MODE_LAW
from slung_sim.core import dynamics_kernels
from slung_sim.core.dynamics_kernels import ROTATIONS, compile_functions, kernel_options

_KERNEL = kernel_options(
    sys.modules[__name__], fractional, controller, smc, rotations, dynamics_kernels, layouts
)
_section_step = compile_functions(fractional, ("section_step",), options=_KERNEL)["section_step"]
_cascade_law = compile_functions(
    controller,
    ("position_force", "attitude_torque", "cascade_law"),
    overrides=ROTATIONS,
    options=_KERNEL,
)["cascade_law"]
_SMC = compile_functions(
    smc,
    (
        "saturation",
        "clip",
        "position_surface",
        "attitude_references",
        "attitude_torques",
        "sliding_mode_law",
    ),
    overrides=ROTATIONS | {"np": np},  # ``law.clip``'s array branch, which numba types away
    options=_KERNEL,
)
_sliding_mode_law = _SMC["sliding_mode_law"]
_attitude_torques = _SMC["attitude_torques"]


@numba.njit(**_KERNEL)
def _cascade_kernel(coeffs, state, x, y, pending):
    for k in range(coeffs.shape[2]):
        v = x[k]
        for s in range(coeffs.shape[0]):
            v, after = _section_step(coeffs[s, :, k], (state[s, 0, k], state[s, 1, k]), v)
            pending[s, 0, k] = after[0]
            pending[s, 1, k] = after[1]
        y[k] = v


@numba.njit(**_KERNEL)
def _store(out, c, thrust, vectors):
    """Column ``c`` of a law kernel's output: the thrust, then each 3-vector's rows in turn.

    The order of ``layouts.CASCADE_LAW``, ``CASCADE_CONTROLLER`` and ``SLIDING_MODE_LAW``.
    """
    out[0, c] = thrust
    for j in range(len(vectors)):
        for k in range(3):
            out[1 + 3 * j + k, c] = vectors[j][k]


@numba.njit(**_KERNEL)
def _law_kernel(gains, limits, errors, outputs, quaternion, out, frozen, saturated):
    for c in range(errors.shape[1]):
        thrust, torque, force, p, i, d, freeze, sat, attitude_error = _cascade_law(
            gains[:, c], limits, errors[:, c], outputs[:, c], quaternion[:, c]
        )
        _store(out, c, thrust, (torque, force, p, i, d, attitude_error))
        for k in range(3):
            frozen[k, c] = freeze[k]
        saturated[c] = sat


def rows_of(values: Any, n: int) -> np.ndarray:
    """Return a sequence of scalars or (n,) arrays as one contiguous (len, n) float array."""
    if type(values) is np.ndarray and values.shape[1:] == (n,):  # noqa: E721  built already
        return np.ascontiguousarray(values, dtype=float)
    if all(type(v) is np.ndarray and v.shape == (n,) for v in values):  # noqa: E721
        return np.array(values, dtype=float)
    return np.array([np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in values])


@numba.njit(**_KERNEL)
def _operator_inputs(setpoint, position, on_error, rates):
    """Return the nine operators' inputs (``CascadeController.bank``'s order) end to end."""
    n = position.shape[1]
    x = np.empty(9 * n)
    for i in range(3):
        for c in range(n):
            error = setpoint[i] - position[i, c]
            x[i * n + c] = error
            x[(3 + i) * n + c] = error if on_error else -position[i, c]
            x[(6 + i) * n + c] = -rates[i, c]
    return x


@numba.njit(**_KERNEL)
def _controller_kernel(
    coeffs, state, gains, limits, setpoint, position, on_error, quaternion, rates, out, flags
):
    frozen, saturated = flags
    n, sections = position.shape[1], coeffs.shape[0]
    pending = np.empty_like(state)
    outputs = np.empty(9 * n)
    _cascade_kernel(
        coeffs, state, _operator_inputs(setpoint, position, on_error, rates), outputs, pending
    )
    outputs = outputs.reshape(9, n)
    for c in range(n):
        errors = (
            setpoint[0] - position[0, c],
            setpoint[1] - position[1, c],
            setpoint[2] - position[2, c],
        )
        thrust, torque, force, p, i, d, freeze, sat, attitude_error = _cascade_law(
            gains[:, c], limits, errors, outputs[:, c], quaternion[:, c]
        )
        _store(out, c, thrust, (torque, force, p, i, d, attitude_error, errors))
        frozen[0, c], frozen[1, c], frozen[2, c] = freeze
        saturated[c] = sat
    for k in range(9):  # commit, but a frozen integrator holds (conditional integration)
        for s in range(sections):
            for c in range(n):
                if k >= 3 or not frozen[k, c]:
                    state[s, 0, k * n + c] = pending[s, 0, k * n + c]
                    state[s, 1, k * n + c] = pending[s, 1, k * n + c]


def cascade_controller_columns(
    coeffs, state, gains, limits, setpoint, position, on_error: bool, quaternion, rates
):
    """``CascadeController.step`` of a batch: the nine operators, the law and the commit.

    ``coeffs``/``state``: the stacked cascade's arrays (``StackedOperator.arrays``; ``state``
    advances in place); ``gains`` as ``rows_of``; ``limits`` a tuple of floats (or numbers).
    Returns ``cascade_law_columns``' tuple and the position errors.
    """
    n = gains.shape[1]
    out = np.empty((CASCADE_CONTROLLER.rows, n))
    flags = (np.empty((3, n), dtype=np.bool_), np.empty(n, dtype=np.bool_))
    _controller_kernel(
        coeffs,
        state,
        gains,
        limits if type(limits) is tuple else tuple(float(v) for v in limits),  # noqa: E721
        (float(setpoint[0]), float(setpoint[1]), float(setpoint[2])),
        rows_of(position, n),
        bool(on_error),
        rows_of(quaternion, n),
        rows_of(rates, n),
        out,
        flags,
    )
    return _law_tuple(out, *flags) + (tuple(out[CASCADE_CONTROLLER["position_error"]]),)


def cascade_law_columns(gains, limits, errors, outputs: np.ndarray, quaternion):
    """``controller.cascade_law`` of every column of a batch: the same tuple, of (N,) arrays.

    ``gains`` may be ``rows_of`` the gains already (they hold over a run: built once).
    """
    n = outputs.shape[1]
    out = np.empty((CASCADE_LAW.rows, n))
    frozen = np.empty((3, n), dtype=np.bool_)
    saturated = np.empty(n, dtype=np.bool_)
    _law_kernel(
        rows_of(gains, n),
        tuple(float(v) for v in limits),
        rows_of(errors, n),
        np.ascontiguousarray(outputs),
        rows_of(quaternion, n),
        out,
        frozen,
        saturated,
    )
    return _law_tuple(out, frozen, saturated)


def _law_tuple(out: np.ndarray, frozen: np.ndarray, saturated: np.ndarray) -> tuple:
    """``cascade_law``'s tuple from a law kernel's output rows and flags (rows of (N,))."""
    thrust, torque, force, p, i, d, attitude_error = CASCADE_LAW.split(out)
    return thrust, torque, force, p, i, d, tuple(frozen), saturated, attitude_error


@numba.njit(**_KERNEL)
def _smc_kernel(gains, limits, errors, velocity, quaternion, rates, out, saturated):
    for c in range(errors.shape[1]):
        thrust, torque, accel, attitude_error, equivalent, switching, sat = _sliding_mode_law(
            gains[:, c],
            limits,
            (errors[0, c], errors[1, c], errors[2, c]),
            (velocity[0, c], velocity[1, c], velocity[2, c]),
            (quaternion[0, c], quaternion[1, c], quaternion[2, c], quaternion[3, c]),
            (rates[0, c], rates[1, c], rates[2, c]),
        )
        _store(out, c, thrust, (torque, accel, attitude_error, equivalent, switching))
        saturated[c] = sat


def sliding_mode_law_columns(gains: np.ndarray, limits, errors, velocity, quaternion, rates):
    """``smc.sliding_mode_law`` of every column of a batch (``gains`` as ``rows_of``)."""
    n = gains.shape[1]
    out = np.empty((SLIDING_MODE_LAW.rows, n))
    saturated = np.empty(n, dtype=np.bool_)
    _smc_kernel(
        gains,
        tuple(float(v) for v in limits),
        rows_of(errors, n),
        rows_of(velocity, n),
        rows_of(quaternion, n),
        rows_of(rates, n),
        out,
        saturated,
    )
    return (*SLIDING_MODE_LAW.split(out), saturated)


_LEVEL_TORQUE, _LEVEL_ERROR = LEVEL_TORQUES.start("torque"), LEVEL_TORQUES.start("attitude_error")


@numba.njit(**_KERNEL)
def _level_kernel(gains, limits, angles, rates, out):
    for c in range(angles.shape[1]):
        torque, _, errors = _attitude_torques(
            gains[:, c],
            limits,
            (0.0, 0.0, 0.0),
            (angles[0, c], angles[1, c], angles[2, c]),
            (rates[0, c], rates[1, c], rates[2, c]),
        )
        for k in range(3):
            out[_LEVEL_TORQUE + k, c] = torque[k]
            out[_LEVEL_ERROR + k, c] = errors[k]


def attitude_torques_columns(gains: np.ndarray, limits, angles, rates):
    """``smc.attitude_torques`` to level attitude for every column: (torque, attitude error)."""
    n = gains.shape[1]
    out = np.empty((LEVEL_TORQUES.rows, n))
    _level_kernel(
        gains, tuple(float(v) for v in limits), rows_of(angles, n), rows_of(rates, n), out
    )
    return LEVEL_TORQUES.split(out)
