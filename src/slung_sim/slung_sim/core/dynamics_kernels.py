"""The model's dynamics compiled with numba for the simulator and the tuner, ROS-free.

``slung_model.dynamics`` writes the physics element-wise on scalars and imports no compiler
(a vehicle's flight nodes use the model without numba). The simulator runs *the same
functions*, compiled: ``compile_functions`` gives every listed function of a module a nopython
twin built from its code object, with the module's names rebound to the twins, so no line of
physics is written a second time. ``vehicle_step`` is the one-vehicle plant's control period in
one call (the float path's numbers to the bit); the batch kernels loop over the columns in
machine code, which removes numpy's per-call cost (a batched step was ~60 numpy calls per RK4
stage). A column of the batch gives the float path's numbers up to rounding (the tests hold
them to 1e-12).

Division by zero and the square root of a negative number give inf/NaN instead of raising
(numba's ``error_model="numpy"``): the plant finds such columns afterwards and holds them as
failed, as it did with numpy.

Compiled kernels are kept on disk (``kernel_options``) in a directory named by the content of
every source file they are built from, so an edit anywhere in them compiles afresh instead of
loading a stale kernel (numba itself checks only the file a function is defined in).
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import astuple, fields
import functools
import hashlib
import math
import os
import pathlib
import sys
import types
from typing import Any

import numba
import numpy as np

from slung_model import dynamics, rotations
from slung_model.layouts import VEHICLE_STEP

OPTIONS = {"nogil": True, "error_model": "numpy"}


#: The workspace's packages: a kernel's sources are the modules of these it reaches.
WORKSPACE_PACKAGE_PREFIX = "slung_"


def kernel_options(module: types.ModuleType) -> dict[str, Any]:
    """Return the njit options for the kernels of ``module``, with an on-disk cache.

    The cache is keyed by every source the kernels may compile or inline (``kernel_sources``);
    call it right before decorating, as numba reads the directory when a function is decorated.
    """
    return cache_options([pathlib.Path(m.__file__) for m in kernel_sources(module)])


def kernel_sources(module: types.ModuleType) -> list[types.ModuleType]:
    """Return ``module`` and every workspace module it reaches through its names, transitively.

    A name bound to a module, or to a function, class or compiled twin defined in one, leads to
    that module; only the workspace's own modules count. Every source a kernel compiles or
    inlines is reached so, and the digest needs no list of modules kept by hand.
    """
    found: dict[str, types.ModuleType] = {}
    pending = [module]
    while pending:
        current = pending.pop()
        if current.__name__ in found:
            continue
        found[current.__name__] = current
        pending.extend(
            owner
            for owner in map(_workspace_module_of, list(vars(current).values()))
            if owner is not None and owner.__name__ not in found
        )
    return [found[name] for name in sorted(found)]


def _workspace_module_of(value: Any) -> types.ModuleType | None:
    """Return the workspace module ``value`` is or was defined in (None: anything else)."""
    if isinstance(value, types.ModuleType):
        owner = value
    else:
        name = getattr(value, "__module__", None)
        owner = sys.modules.get(name) if isinstance(name, str) else None
    if owner is None or not getattr(owner, "__file__", None):
        return None
    return owner if owner.__name__.startswith(WORKSPACE_PACKAGE_PREFIX) else None


def cache_options(sources: list[pathlib.Path]) -> dict[str, Any]:
    """Return the njit options with numba's cache keyed by the bytes of ``sources``.

    Points numba's cache at ``__pycache__/numba-<digest>`` beside the first source, the digest
    covering every source's bytes and numba's version. Where that directory cannot be written
    the kernels are compiled in memory only.
    """
    digest = hashlib.sha256(numba.__version__.encode())
    for source in sources:
        digest.update(source.read_bytes())
    directory = sources[0].parent / "__pycache__" / f"numba-{digest.hexdigest()[:16]}"
    try:
        directory.mkdir(parents=True, exist_ok=True)
        writable = os.access(directory, os.W_OK)
    except OSError:
        writable = False
    if writable:
        numba.config.CACHE_DIR = str(directory)
    return OPTIONS | {"cache": writable}


def compile_functions(
    module: types.ModuleType,
    names: tuple[str, ...],
    overrides: dict[str, Any] | None = None,
    options: dict[str, Any] = OPTIONS,
) -> dict[str, Any]:
    """Return nopython twins of ``module``'s functions ``names``, calling each other.

    ``overrides`` replaces module names in the twins' namespace (compiled helpers of their own);
    ``options`` are numba's (``kernel_options``' to keep them on disk).
    """
    namespace = dict(vars(module)) | (overrides or {})
    for name in names:
        function = getattr(module, name)
        twin = types.FunctionType(
            function.__code__, namespace, name, function.__defaults__, function.__closure__
        )
        namespace[name] = numba.njit(**options)(twin)
    return {name: namespace[name] for name in names}


_KERNEL = kernel_options(sys.modules[__name__])

#: ``rotations``' scalar functions compiled once, for every batch kernel that calls them
ROTATIONS = compile_functions(
    rotations,
    ("euler_from_quaternion", "quaternion_product", "vector_into_body"),
    options=_KERNEL,
)


@numba.njit(**_KERNEL)
def advanced_array(x, h, k):
    """``dynamics.advanced`` into an array: numba's lists grow item by item (2x the RK4)."""
    out = np.empty(len(x))
    for i in range(len(x)):
        out[i] = x[i] + h * k[i]
    return out


#: ``dynamics.rk4_combination`` compiled: every RK4 of the kernels combines its stages with it
rk4_combination = compile_functions(dynamics, ("rk4_combination",), options=_KERNEL)[
    "rk4_combination"
]


@numba.njit(**_KERNEL)
def rk4_combined_array(x0, dt, k1, k2, k3, k4):
    """``dynamics.rk4_combined`` into an array."""
    out = np.empty(len(x0))
    for i in range(len(x0)):
        out[i] = rk4_combination(x0[i], dt, k1[i], k2[i], k3[i], k4[i])
    return out


DYNAMICS = compile_functions(
    dynamics,
    (
        "body_z_axis",
        "cable_height",
        "cable_swing",
        "payload_vertical",
        "translational_acceleration",
        "drone_driven_acceleration",
        "attitude_derivative",
        "derivative_rows",
        "renormalize_quaternion",
        "rk4_rows",
    ),
    overrides={"advanced": advanced_array, "rk4_combined": rk4_combined_array},
    options=_KERNEL,
)
rk4_rows = DYNAMICS["rk4_rows"]
#: the derivative's parts inlined into the loops over columns below (so they vectorize)
_INLINED = compile_functions(
    dynamics,
    (
        "body_z_axis",
        "cable_height",
        "translational_acceleration",
        "drone_driven_acceleration",
        "attitude_derivative",
    ),
    options=_KERNEL | {"inline": "always"},
)
_drone_driven_acceleration_inlined = _INLINED["drone_driven_acceleration"]
_attitude_derivative_inlined = _INLINED["attitude_derivative"]


@numba.njit(**_KERNEL)
def column_of(x, c):
    """Column ``c`` of a (17, N) state as a tuple: no array view, no reference count to keep."""
    return (
        x[0, c],
        x[1, c],
        x[2, c],
        x[3, c],
        x[4, c],
        x[5, c],
        x[6, c],
        x[7, c],
        x[8, c],
        x[9, c],
        x[10, c],
        x[11, c],
        x[12, c],
        x[13, c],
        x[14, c],
        x[15, c],
        x[16, c],
    )


@numba.njit(**_KERNEL | {"inline": "always"})
def forces_of(drone_force, payload_force, c):
    """Return column c's external forces on drone and payload; (3, 1) arrays hold one for all."""
    d, p = c % drone_force.shape[1], c % payload_force.shape[1]
    return (
        (drone_force[0, d], drone_force[1, d], drone_force[2, d]),
        (payload_force[0, p], payload_force[1, p], payload_force[2, p]),
    )


@numba.njit(**_KERNEL)
def translational_columns(x, thrust, drone_force, payload_force, params):
    """``dynamics.drone_driven_acceleration`` of every column of ``x`` (17, N), in one loop.

    Returns q̈ (5, N) and the tensions (N,). Forces (3, N), or (3, 1) for all. The compiler
    turns such a short loop into vector instructions, several columns at once, where it writes
    only fresh arrays, reads a tuple only at constant indices (else it sits in memory), passes
    no array to a helper (a reference count) and the forces need no gather.
    """
    n = x.shape[1]
    qdd, tension = np.empty((5, n)), np.empty(n)
    if drone_force.shape[1] == 1 and payload_force.shape[1] == 1:
        fd = (drone_force[0, 0], drone_force[1, 0], drone_force[2, 0])
        fp = (payload_force[0, 0], payload_force[1, 0], payload_force[2, 0])
        for c in range(n):
            a, tension[c] = _drone_driven_acceleration_inlined(
                column_of(x, c), thrust[c], fd, fp, params, math.sqrt
            )
            qdd[0, c], qdd[1, c], qdd[2, c], qdd[3, c], qdd[4, c] = a[0], a[1], a[2], a[3], a[4]
        return qdd, tension
    for c in range(n):  # a force per column (gusts)
        fd, fp = forces_of(drone_force, payload_force, c)
        a, tension[c] = _drone_driven_acceleration_inlined(
            column_of(x, c), thrust[c], fd, fp, params, math.sqrt
        )
        qdd[0, c], qdd[1, c], qdd[2, c], qdd[3, c], qdd[4, c] = a[0], a[1], a[2], a[3], a[4]
    return qdd, tension


@numba.njit(**_KERNEL)
def _derivative_columns(x, thrust, torque, drone_force, payload_force, params, sqrt):
    """``dynamics.derivative_rows`` of every column of ``x`` (17, N): ẋ (17, N), tensions.

    Its parts each in a loop of its own over the columns (short loops vectorize): the
    velocities, the translational accelerations with the tension, the attitude's rates.
    """
    n = x.shape[1]
    rates = np.empty((dynamics.STATE_SIZE, n))
    rates[:5] = x[5:10]
    qdd, tension = translational_columns(x, thrust, drone_force, payload_force, params)
    rates[5:10] = qdd
    for c in range(n):
        q, w = _attitude_derivative_inlined(
            column_of(x, c), (torque[0, c], torque[1, c], torque[2, c]), params
        )
        rates[10, c], rates[11, c], rates[12, c], rates[13, c] = q[0], q[1], q[2], q[3]
        rates[14, c], rates[15, c], rates[16, c] = w[0], w[1], w[2]
    return rates, tension


@numba.njit(**_KERNEL)
def _advanced_columns(x, h, k):
    """``dynamics.advanced`` of (17, N) columns."""
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        for c in range(x.shape[1]):
            out[i, c] = x[i, c] + h * k[i, c]
    return out


@numba.njit(**_KERNEL)
def _rk4_combined_columns(x0, dt, k1, k2, k3, k4):
    """``dynamics.rk4_combined`` of (17, N) columns."""
    out = np.empty_like(x0)
    for i in range(x0.shape[0]):
        for c in range(x0.shape[1]):
            out[i, c] = rk4_combination(x0[i, c], dt, k1[i, c], k2[i, c], k3[i, c], k4[i, c])
    return out


@numba.njit(**_KERNEL)
def _renormalize_columns(rows, sqrt):
    """``dynamics.renormalize_quaternion`` of every column of (17, N) rows, in place."""
    for c in range(rows.shape[1]):
        q = (rows[10, c], rows[11, c], rows[12, c], rows[13, c])
        norm = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
        for i in range(4):
            rows[10 + i, c] = q[i] / norm
    return rows


#: ``dynamics.rk4_rows`` of N vehicles in lockstep: x (17, N), thrust (N,), torque (3, N),
#: forces (3, N) or (3, 1). Each stage runs every column's derivative in one loop, so the
#: columns' independent arithmetic overlaps in the processor where one vehicle's RK4 waits on
#: its own chain of square roots and divisions (1.7x faster a column here); a column equals
#: ``rk4_rows`` of that vehicle to the bit.
rk4_columns = compile_functions(
    dynamics,
    ("rk4_rows",),
    overrides={
        "derivative_rows": _derivative_columns,
        "advanced": _advanced_columns,
        "rk4_combined": _rk4_combined_columns,
        "renormalize_quaternion": _renormalize_columns,
    },
    options=_KERNEL,
)["rk4_rows"]
drone_driven_acceleration = DYNAMICS["drone_driven_acceleration"]
cable_height, cable_swing = DYNAMICS["cable_height"], DYNAMICS["cable_swing"]

#: ``SlungParams`` as numba sees it: a named tuple with the same field names.
ParamsTuple = namedtuple("ParamsTuple", [f.name for f in fields(dynamics.SlungParams)])


@functools.lru_cache(maxsize=64)
def params_tuple(params: dynamics.SlungParams) -> ParamsTuple:
    """Return ``params`` as the named tuple the compiled functions take."""
    return ParamsTuple(*(float(v) if not isinstance(v, bool) else v for v in astuple(params)))


#: ``VEHICLE_STEP``'s rows as the kernel's constants
_STATE_END = VEHICLE_STEP["state"].stop
_ACCELERATION = VEHICLE_STEP.start("drone_acceleration")
_TENSION = VEHICLE_STEP.start("tension")


@numba.njit(**_KERNEL)
def _vehicle_kernel(state, h, substeps, thrust, torque, drone_force, payload_force, params, out):
    x = state
    for _ in range(substeps):
        x, _ = rk4_rows(x, h, thrust, torque, drone_force, payload_force, params, math.sqrt)
    out[:_STATE_END] = x
    qdd, out[_TENSION] = drone_driven_acceleration(
        out, thrust, drone_force, payload_force, params, math.sqrt
    )
    for i in range(3):
        out[_ACCELERATION + i] = qdd[i]


def vehicle_step(
    state: np.ndarray,
    h: float,
    substeps: int,
    thrust: float,
    torque,
    drone_force,
    payload_force,
    params: ParamsTuple,
) -> np.ndarray:
    """One vehicle's ``substeps`` RK4 steps of ``h`` with the cable taut, in one compiled call.

    The same functions as ``dynamics.rk4_rows`` on floats (equal to the bit); returns the rows
    of ``layouts.VEHICLE_STEP``: the new state, the drone's acceleration and the cable tension at
    it. Inputs are
    floats and 3-tuples of floats; ``params`` is ``params_tuple``'s. Division by zero and the
    square root of a negative number give inf/NaN here (the caller checks the state).
    """
    out = np.empty(VEHICLE_STEP.rows)
    _vehicle_kernel(state, h, substeps, thrust, torque, drone_force, payload_force, params, out)
    return out


def columns(values: Any, rows: int, n: int, shared: bool = False) -> np.ndarray:
    """``values`` as a contiguous (rows, n) float array; ``shared``: (rows, 1) is kept as is."""
    shapes = ((rows, n), (rows, 1)) if shared else ((rows, n),)
    if (
        type(values) is np.ndarray  # noqa: E721  the batch's own arrays pass as they are
        and values.shape in shapes
        and values.dtype == np.float64
        and values.flags.c_contiguous
    ):
        return values
    values = np.asarray(values, dtype=float).reshape(rows, -1)
    if shared and values.shape[1] == 1:
        return np.ascontiguousarray(values)
    shape = (rows, n)
    return np.ascontiguousarray(np.broadcast_to(values, shape))


def _vector(values: Any, n: int) -> np.ndarray:
    """``values`` as a contiguous (n,) float array."""
    if type(values) is np.ndarray and values.shape == (n,) and values.dtype == np.float64:  # noqa: E721
        return np.ascontiguousarray(values)
    return np.ascontiguousarray(np.broadcast_to(np.asarray(values, dtype=float), (n,)))


def _inputs(state, thrust, drone_force, payload_force):
    """Return the state, thrust and (drone, payload) forces as the arrays the kernels take."""
    n = state.shape[1]
    forces = (columns(drone_force, 3, n, shared=True), columns(payload_force, 3, n, shared=True))
    return np.ascontiguousarray(state, dtype=float), _vector(thrust, n), forces


def drone_acceleration_columns(
    state: np.ndarray, thrust, drone_force, payload_force, params
) -> tuple[np.ndarray, np.ndarray]:
    """Return the drone's acceleration (3, N) and the tension (N,) of a taut batch at ``state``."""
    state, thrust, forces = _inputs(state, thrust, drone_force, payload_force)
    qdd, tension = translational_columns(state, thrust, *forces, params_tuple(params))
    return np.ascontiguousarray(qdd[:3]), tension
