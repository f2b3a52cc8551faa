"""The simulated plant's and sensors' batch work compiled with numba, ROS-free.

``sensors.imu_reading`` (and what it calls: ``sensors.perturbed``,
``slung_model.rotations.quaternion_product`` and ``vector_into_body``) is written once on scalars;
one vehicle runs it on Python floats, the tuner's compiled closed loop runs its nopython twin
here (``dynamics_kernels.compile_functions``, ``imu_reading``) on every column, with one noise
draw for all (common random numbers).

``batch_step`` is a batch plant's whole control period (``batch.BatchPlant``): throttles
clipped and mixed, the RK4 substeps of the taut columns, the free flight of the slack ones
(``cable.free_period``, compiled: the same lines the one-vehicle plant runs on floats), the
domain checks that hold a column as failed, the drone's acceleration and the tension at the new
state, and the columns whose cable goes slack now — in one call, where the plant otherwise
pays ~30 numpy calls on N-vectors and a Python free flight per slack column. It calls the
dynamics' own compiled functions (``dynamics_kernels``).
"""

from __future__ import annotations

import math
import sys
from typing import Any, NamedTuple

import numba
import numpy as np

from slung_model import actuation, dynamics

from . import cable, dynamics_kernels, sensors
from .dynamics_kernels import compile_functions, kernel_options


class DomainLimits(NamedTuple):
    """Where the plant's model holds [m].

    The cable's length, the drone's crash height (-inf without a ground), the payload's floor.
    """

    cable_length: float
    crash_height: float
    payload_floor: float


class FlatGround(NamedTuple):
    """The flat ground a slack payload rests on: its floor [m] and friction."""

    payload_floor: float
    friction: float


class PlantInputs(NamedTuple):
    """What a batch period needs besides the state.

    The RK4 step h [s], substeps, the control period [s], the parameters
    (``dynamics_kernels.ParamsTuple``), the limits, the ground, the payload's restitution.
    """

    step: float
    substeps: int
    period: float
    params: Any
    limits: DomainLimits
    ground: FlatGround
    restitution: float


class SlackState(NamedTuple):
    """The columns' slack-cable state, updated in place.

    Free states (19, N), slack and failed (bool), slack-step counts (int).
    """

    free: np.ndarray
    slack: np.ndarray
    failed: np.ndarray
    slack_count: np.ndarray


class PeriodOutputs(NamedTuple):
    """A batch period's outputs.

    State (17, N), wrench (4, N), clipped throttles (4, N), the drone's acceleration (3, N),
    the cable tension (N,).
    """

    state: np.ndarray
    wrench: np.ndarray
    clipped: np.ndarray
    acceleration: np.ndarray
    tension: np.ndarray


_KERNEL = kernel_options(sys.modules[__name__])  # its sources: every module it reaches
_ACTUATION = compile_functions(actuation, ("rows_times", "clipped_throttle"), options=_KERNEL)
#: helpers inlined into the batch's period: no call passes its tuples of arrays on
_INLINED = _KERNEL | {"inline": "always"}
_rows_times, _clipped_throttle = _ACTUATION["rows_times"], _ACTUATION["clipped_throttle"]
_goes_slack = compile_functions(cable, ("goes_slack",), options=_KERNEL)["goes_slack"]
_drone_driven_acceleration = dynamics_kernels.drone_driven_acceleration
imu_reading = compile_functions(
    sensors, ("perturbed", "imu_reading"), overrides=dynamics_kernels.ROTATIONS, options=_KERNEL
)["imu_reading"]


#: ``batch_step``'s result codes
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
def _left_domain(x, length, crash_height):
    """Say for every column whether its new state left the model's domain (``PlantBase``'s).

    Non-finite, the drone crashed, or the payload level with the drone or above it. Loops
    over rows of columns (they vectorize).
    """
    n = x.shape[1]
    left = np.zeros(n, dtype=np.bool_)
    for i in range(x.shape[0]):
        for c in range(n):
            left[c] |= not math.isfinite(x[i, c])
    for c in range(n):
        dx, dy = x[3, c] - x[0, c], x[4, c] - x[1, c]
        left[c] |= not (length * length - dx * dx - dy * dy > 0.0) or x[2, c] <= crash_height
    return left


@numba.njit(**_INLINED)
def _extended(taut, zp, vzp):
    """``cable.extended`` into an array."""
    out = np.empty(cable.FREE_SIZE)
    for i in range(dynamics.STATE_SIZE):
        out[i] = taut[i]
    out[cable.ZP], out[cable.VZP] = zp, vzp
    return out


@numba.njit(**_INLINED)
def _flat_contact(ground, x, y):
    """``cable.contact_at`` of flat ground given as (payload floor, friction)."""
    return ground[0], (0.0, 0.0, 1.0), ground[1]


_CABLE = compile_functions(
    cable,
    (
        "free_state",
        "free_derivative",
        "free_rk4_step",
        "payload_relative",
        "jerk",
        "rest_on_ground",
        "free_period",
        "free_swing",
    ),
    overrides={
        "extended": _extended,
        "contact_at": _flat_contact,
        "advanced": dynamics_kernels.advanced_array,
        "rk4_combined": dynamics_kernels.rk4_combined_array,
        "attitude_derivative": dynamics_kernels.DYNAMICS["attitude_derivative"],
        "body_z_axis": dynamics_kernels.DYNAMICS["body_z_axis"],
        "payload_vertical": dynamics_kernels.DYNAMICS["payload_vertical"],
        "renormalize_quaternion": dynamics_kernels.DYNAMICS["renormalize_quaternion"],
    },
    options=_KERNEL,
)
_free_state, _free_derivative = _CABLE["free_state"], _CABLE["free_derivative"]
_rest_on_ground, _free_period = _CABLE["rest_on_ground"], _CABLE["free_period"]
#: the swing of a slack column's free state, for the batch's objective
free_swing = _CABLE["free_swing"]


@numba.njit(**_INLINED)
def _free_outputs(free, thrust, torque, fd, fp, params, acceleration, tension, c):
    """No tension; the drone's acceleration of the free flight (``PlantBase._free_outputs``)."""
    rates = _free_derivative(free, thrust, torque, fd, fp, params)
    acceleration[0, c], acceleration[1, c], acceleration[2, c] = rates[5], rates[6], rates[7]
    tension[c] = 0.0


@numba.njit(**_INLINED)
def _slack_period(new, c, forces, inputs, state, wrench):
    """Column ``c``'s period with its cable slack: its free flight into ``new``."""
    free, slack = state.free, state.slack
    thrust, torque = wrench[0, c], (wrench[1, c], wrench[2, c], wrench[3, c])
    s, now_taut = _free_period(
        free[:, c].copy(),
        inputs.step,
        inputs.substeps,
        thrust,
        torque,
        *forces,
        inputs.params,
        inputs.ground,
        inputs.restitution,
    )
    for i in range(new.shape[0]):
        new[i, c] = s[i]
    if now_taut:
        slack[c] = False
    else:
        free[:, c] = s


@numba.njit(**_INLINED)
def _mix_column(u, mix, clipped, wrench, c):
    """Column c's throttles clipped to [0, 1] and mixed into its wrench (thrust, torques)."""
    for j in range(4):
        clipped[j, c] = _clipped_throttle(u[j, c])
    mixed = _rows_times(mix, (clipped[0, c], clipped[1, c], clipped[2, c], clipped[3, c]))
    for i in range(4):
        wrench[i, c] = mixed[i]


@numba.njit(**_KERNEL)
def _go_slack(new, c, forces, inputs, state, out):
    """Column c's cable goes slack now: its free state (resting on the ground), its outputs."""
    wrench, params = out.wrench, inputs.params
    fd, fp = forces
    entering = _free_state(new[:, c], params)  # it would push, or the payload is down
    _rest_on_ground(entering, inputs.ground, inputs.period, fp, params)
    state.free[:, c] = entering
    state.slack[c] = True
    thrust, torque = wrench[0, c], (wrench[1, c], wrench[2, c], wrench[3, c])
    _free_outputs(entering, thrust, torque, fd, fp, params, out.acceleration, out.tension, c)


@numba.njit(**_KERNEL)
def _slack_outputs(c, forces, inputs, state, out):
    """Column c flying slack: the free flight's drone acceleration, no tension."""
    wrench = out.wrench
    fd, fp = forces
    thrust, torque = wrench[0, c], (wrench[1, c], wrench[2, c], wrench[3, c])
    _free_outputs(
        state.free[:, c], thrust, torque, fd, fp, inputs.params, out.acceleration, out.tension, c
    )


@numba.njit(**_KERNEL)
def batch_period(previous, u, mix, drone_force, payload_force, inputs, state, out):
    """One control period of every column (``batch_step``; the compiled swarm's plant too).

    Throttles ``u`` (4, N) clipped and mixed; the taut RK4 substeps of all columns in lockstep
    (``dynamics_kernels.rk4_columns``); a slack column's free flight instead; the domain
    check (a column that leaves it is held at ``previous`` and flagged failed); the drone's
    acceleration and the tension at the new states in lockstep; then each column's outputs and
    a cable that goes slack now. ``state``: free states, slack, failed, slack-step counts,
    updated in place. The work on all columns runs in loops over rows of columns (they
    vectorize), its arrays taken out of their tuples once; only the rare columns (slack,
    failed, going slack) take a path of their own.
    """
    if not _finite_inputs(u, drone_force, payload_force):
        return STEP_NON_FINITE_INPUT
    new, wrench, clipped, acceleration, tension = out
    h, substeps, params, limits = inputs.step, inputs.substeps, inputs.params, inputs.limits
    slack, failed, slack_count = state.slack, state.failed, state.slack_count
    n = previous.shape[1]
    for c in range(n):
        _mix_column(u, mix, clipped, wrench, c)
    taut = previous
    for _ in range(substeps):
        taut, _ = dynamics_kernels.rk4_columns(
            taut, h, wrench[0], wrench[1:4], drone_force, payload_force, params, math.sqrt
        )
    new[:] = taut
    was_taut = ~slack
    for c in range(n):
        if slack[c] and not failed[c]:
            _slack_period(
                new,
                c,
                dynamics_kernels.forces_of(drone_force, payload_force, c),
                inputs,
                state,
                wrench,
            )
    left = _left_domain(new, limits.cable_length, limits.crash_height)
    for c in range(n):
        if failed[c] or left[c]:  # held at its last valid state
            for i in range(new.shape[0]):
                new[i, c] = previous[i, c]
            failed[c], slack[c] = True, False
    qdd, taut_tension = dynamics_kernels.translational_columns(  # the taut model's, at new
        new, wrench[0], drone_force, payload_force, params
    )
    tension[:] = taut_tension
    acceleration[:] = qdd[:3]
    length, floor = limits.cable_length, limits.payload_floor
    for c in range(n):
        if slack[c]:
            _slack_outputs(
                c, dynamics_kernels.forces_of(drone_force, payload_force, c), inputs, state, out
            )
        elif was_taut[c] and not failed[c]:
            dx, dy = new[3, c] - new[0, c], new[4, c] - new[1, c]
            zp = new[2, c] - dynamics_kernels.cable_height(dx, dy, length, math.sqrt)
            if _goes_slack(tension[c], zp, floor):
                _go_slack(
                    new,
                    c,
                    dynamics_kernels.forces_of(drone_force, payload_force, c),
                    inputs,
                    state,
                    out,
                )
        slack_count[c] += slack[c]
    return STEP_OK


def batch_step(
    previous: np.ndarray,
    throttle,
    mix: np.ndarray,
    drone_force,
    payload_force,
    inputs: PlantInputs,
    state: SlackState,
) -> PeriodOutputs | None:
    """One control period of a batch (``BatchPlant.step``'s lines), slack cables included.

    ``state`` is updated in place. A column that leaves the model's domain is held at
    ``previous`` and flagged failed. Returns None for non-finite throttles or forces (nothing is
    touched), else the period's outputs.
    """
    n = previous.shape[1]
    out = PeriodOutputs(
        np.empty((dynamics.STATE_SIZE, n)),
        np.empty((4, n)),
        np.empty((4, n)),
        np.empty((3, n)),
        np.empty(n),
    )
    code = batch_period(
        np.ascontiguousarray(previous, dtype=float),
        dynamics_kernels.columns(throttle, 4, n),
        mix,
        dynamics_kernels.columns(drone_force, 3, n, shared=True),
        dynamics_kernels.columns(payload_force, 3, n, shared=True),
        inputs,
        state,
        out,
    )
    return None if code == STEP_NON_FINITE_INPUT else out
