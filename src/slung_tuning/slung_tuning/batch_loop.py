"""The tuner's swarm flown as one closed loop compiled end to end, ROS-free.

A swarm is N independent vehicles that share the noise and gust draws (common random
numbers). ``ClosedLoop`` flies one of them on Python floats, step by step as the node graph
does; ``fly_swarm`` flies all N in one compiled call. Every control period runs, for every
column, the IMU's reading, the motion capture's sample, the controller (the cascade's nine
fractional operators with priming, conditional integration and failsafe, or the SMC with its
velocity filters), the mixer, the objective's sample of eq. 6.46 and the plant's period (a
slack cable included), each the scalar function the one-vehicle path runs, compiled
(``compile_functions``): no line of them is written again here. The work done on every column
alike (the operators' sections, the plant's RK4) runs in loops over the columns, which the
compiler turns into vector instructions; the laws run column by column.

What the loop's rules decide from the clock alone does not depend on the state: which pose the
controller holds (the motion capture releases each one after its transport delay), whether a step
flies the law or fails safe (``closed_loop.Feedback``, the pose timeout), the setpoint, and every
noise and gust draw. ``loop_schedule`` works it out before the kernel runs, with the simulator's
own ``MotionCapture``, ``Imu`` and ``DrydenWind``. A column equals ``ClosedLoop`` flying that
particle to 1e-9 on the tests' flights (``test_batch_loop.py``). A column whose plant leaves the
model's domain stops there: its cost is ``objective.FAILED_COST`` whatever it would do next.
"""

from __future__ import annotations

import math
import sys

import numba
import numpy as np

from slung_control.core import controller, fractional, mixer, smc
from slung_control.core.controller import (
    CascadeController,
    CascadeLimits,
    ControllerConfig,
    make_controller,
)
from slung_control.core.mixer import Mixer
from slung_control.core.smc import SlidingModeController, SmcLimits
from slung_model import actuation
from slung_sim.core import cable, dynamics_kernels, plant_kernels, wind
from slung_sim.core.batch import BatchPlant
from slung_sim.core.dynamics_kernels import ROTATIONS, compile_functions, kernel_options
from slung_sim.core.simulation import SensorConfig
from slung_sim.core.wind import WindConfig

from . import objective_kernels
from .loop_schedule import problem_schedule
from .objective import StepObjective
from .swarm_records import (
    BODY_RATES,
    CASCADE,
    DRONE_VELOCITY,
    PAYLOAD_VELOCITY,
    QUATERNION,
    SLIDING_MODE,
    CascadeArrays,
    DragCoefficients,
    ImuModel,
    LoopConstants,
    SmcArrays,
    SwarmLaws,
    SwarmPlant,
)

_KERNEL = kernel_options(sys.modules[__name__])  # its sources: every module it reaches
#: the loop's helpers are inlined into it: no call passes the loop's tuples of arrays on
_INLINED = _KERNEL | {"inline": "always"}
_OPERATOR = compile_functions(fractional, ("section_step", "section_prime"), options=_KERNEL)
_section_step, _section_prime = _OPERATOR["section_step"], _OPERATOR["section_prime"]
_CASCADE = compile_functions(
    controller,
    ("position_force", "attitude_torque", "cascade_law"),
    overrides=ROTATIONS,
    options=_KERNEL,
)
_attitude_torque, _cascade_law = _CASCADE["attitude_torque"], _CASCADE["cascade_law"]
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
_sliding_mode_law, _attitude_torques = _SMC["sliding_mode_law"], _SMC["attitude_torques"]
_mixed_throttles = compile_functions(
    mixer,
    ("mixed_throttles",),
    overrides=compile_functions(actuation, ("rows_times", "clipped_throttle"), options=_KERNEL),
    options=_KERNEL,
)["mixed_throttles"]
_drag = compile_functions(wind, ("drag_components",), options=_KERNEL)["drag_components"]
_payload_vertical = dynamics_kernels.DYNAMICS["payload_vertical"]
_euler = ROTATIONS["euler_from_quaternion"]


def _gain_rows(gains: tuple, n: int) -> np.ndarray:
    """Return a law's gains (floats, or the swarm's (n,) arrays), one contiguous row a column."""
    rows = np.array([np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in gains])
    return np.ascontiguousarray(rows.T)


# --- the controllers: every column in lockstep -----------------------------------------------
#
# The schedule is common to the swarm, so every column flies the law (or fails safe) at the
# same steps. An operator's sections then run over all columns at once, in loops over columns
# the compiler vectorizes (coefficients and state laid out (operators, sections, ·, N)); the
# laws themselves run column by column.


@numba.njit(**_INLINED)
def _section(coeffs, k, s, c):
    """Section s of operator k of column c: (b0, b1, b2, a1, a2)."""
    return (
        coeffs[k, s, 0, c],
        coeffs[k, s, 1, c],
        coeffs[k, s, 2, c],
        coeffs[k, s, 3, c],
        coeffs[k, s, 4, c],
    )


@numba.njit(**_KERNEL)
def _prime_columns(coeffs, state, k, x):
    """``FractionalOperator.prime`` of operator k of every column at its input ``x`` (N,)."""
    y = x.copy()
    for s in range(coeffs.shape[1]):
        for c in range(y.shape[0]):
            y[c], (state[k, s, 0, c], state[k, s, 1, c]) = _section_prime(
                _section(coeffs, k, s, c), y[c]
            )


@numba.njit(**_KERNEL)
def _advance_columns(coeffs, state, k, signal):
    """Run one sample of operator k of every column, in place: ``signal`` (N,) in, output out."""
    for s in range(coeffs.shape[1]):
        for c in range(signal.shape[0]):
            signal[c], (state[k, s, 0, c], state[k, s, 1, c]) = _section_step(
                _section(coeffs, k, s, c), (state[k, s, 0, c], state[k, s, 1, c]), signal[c]
            )


@numba.njit(**_KERNEL)
def _evaluate_columns(coeffs, state, k, signal, pending):
    """``_advance_columns`` with the state it would leave written to ``pending`` (S, 2, N)."""
    for s in range(coeffs.shape[1]):
        for c in range(signal.shape[0]):
            signal[c], (pending[s, 0, c], pending[s, 1, c]) = _section_step(
                _section(coeffs, k, s, c), (state[k, s, 0, c], state[k, s, 1, c]), signal[c]
            )


@numba.njit(**_INLINED)
def _vector(rows, c):
    """Column c of three rows as a tuple."""
    return rows[0, c], rows[1, c], rows[2, c]


@numba.njit(**_KERNEL)
def _cascade_columns(law, state, setpoint, seen, prime, scratch, command):
    """``CascadeController.step`` of every column: the nine operators, the law, the commit."""
    coeffs, gains, limits = law.coeffs, law.gains, law.limits
    quaternions, rates, positions = seen
    signals, pending = scratch
    thrust, torque = command
    n = positions.shape[1]
    for c in range(n):  # the operators' inputs: errors, D inputs, -ω
        for i in range(3):
            error = setpoint[i] - positions[i, c]
            signals[i, c] = error
            signals[3 + i, c] = error if law.derivative_on_error else -positions[i, c]
            signals[6 + i, c] = -rates[i, c]
    if prime:  # the D inputs taken as constant before the first sample: no kick
        for k in range(3, 6):
            _prime_columns(coeffs, state, k, signals[k])
    for k in range(3):  # the integrators advance once the law says whether they are frozen
        _evaluate_columns(coeffs, state, k, signals[k], pending[k])
    for k in range(3, 9):
        _advance_columns(coeffs, state, k, signals[k])
    for c in range(n):
        position = _vector(positions, c)
        errors = (setpoint[0] - position[0], setpoint[1] - position[1], setpoint[2] - position[2])
        thrust[c], (torque[0, c], torque[1, c], torque[2, c]), _, _, _, _, frozen, _, _ = (
            _cascade_law(
                gains[c],
                limits,
                errors,
                signals[:, c],
                (quaternions[0, c], quaternions[1, c], quaternions[2, c], quaternions[3, c]),
            )
        )
        for k in range(3):  # a frozen integrator holds (conditional integration)
            if not frozen[k]:
                for s in range(state.shape[1]):
                    state[k, s, 0, c], state[k, s, 1, c] = pending[k, s, 0, c], pending[k, s, 1, c]


@numba.njit(**_KERNEL)
def _cascade_failsafe_columns(law, state, seen, scratch, command):
    """``CascadeController.failsafe`` of every column: only the attitude operators advance."""
    coeffs, gains = law.coeffs, law.gains
    quaternions, rates, _ = seen
    signals = scratch[0]
    thrust, torque = command
    n = rates.shape[1]
    for k in range(3):
        for c in range(n):
            signals[6 + k, c] = -rates[k, c]
        _advance_columns(coeffs, state, 6 + k, signals[6 + k])
    limit = law.limits.torque_limit
    for c in range(n):
        roll, pitch, yaw = _euler(
            quaternions[0, c], quaternions[1, c], quaternions[2, c], quaternions[3, c]
        )
        raw = _attitude_torque(
            gains[c], roll, pitch, yaw, signals[6, c], signals[7, c], signals[8, c]
        )
        thrust[c] = law.hover_thrust
        for i in range(3):
            torque[i, c] = min(max(raw[i], -limit), limit)


@numba.njit(**_KERNEL)
def _smc_columns(law, state, setpoint, seen, prime, scratch, command):
    """``SlidingModeController.step`` of every column (``state``: the velocity filters')."""
    coeffs, gains, limits = law.coeffs, law.gains, law.limits
    quaternions, rates, positions = seen
    velocity = scratch[0]
    thrust, torque = command
    n = positions.shape[1]
    for k in range(3):
        if prime:  # the position taken as constant before the first sample
            _prime_columns(coeffs, state, k, positions[k])
        velocity[k] = positions[k]
        _advance_columns(coeffs, state, k, velocity[k])
    for c in range(n):
        position = _vector(positions, c)
        errors = (setpoint[0] - position[0], setpoint[1] - position[1], setpoint[2] - position[2])
        thrust[c], (torque[0, c], torque[1, c], torque[2, c]), _, _, _, _, _ = _sliding_mode_law(
            gains[c],
            limits,
            errors,
            _vector(velocity, c),
            (quaternions[0, c], quaternions[1, c], quaternions[2, c], quaternions[3, c]),
            _vector(rates, c),
        )


@numba.njit(**_KERNEL)
def _smc_failsafe_columns(law, seen, command):
    """``SlidingModeController.failsafe`` of every column: level attitude, hover thrust."""
    quaternions, rates, _ = seen
    thrust, torque = command
    for c in range(rates.shape[1]):
        angles = _euler(quaternions[0, c], quaternions[1, c], quaternions[2, c], quaternions[3, c])
        level, _, _ = _attitude_torques(
            law.gains[c], law.limits, (0.0, 0.0, 0.0), angles, _vector(rates, c)
        )
        thrust[c] = law.hover_thrust
        torque[0, c], torque[1, c], torque[2, c] = level


@numba.njit(**_INLINED)
def _throttle(inverse, thrust, torque):
    """``Mixer.mix`` of one column: u = M⁻¹ w in [0, 1]; a non-finite command counts as zero."""
    wrench = (thrust, torque[0], torque[1], torque[2])
    finite = (
        thrust if math.isfinite(thrust) else 0.0,
        wrench[1] if math.isfinite(wrench[1]) else 0.0,
        wrench[2] if math.isfinite(wrench[2]) else 0.0,
        wrench[3] if math.isfinite(wrench[3]) else 0.0,
    )
    return _mixed_throttles(inverse, finite)[1]


@numba.njit(**_INLINED)
def _gust_forces(air, state, free, slack, c, drag, length):
    """``DrydenWind.forces`` on column ``c``'s drone and payload for the air velocity ``air``."""
    v, p = DRONE_VELOCITY, PAYLOAD_VELOCITY
    if slack[c]:
        payload_velocity = (free[p, c], free[p + 1, c], free[cable.VZP, c])
    else:
        _, vzp = _payload_vertical(state[:, c], length, math.sqrt)
        payload_velocity = (state[p, c], state[p + 1, c], vzp)
    drone = _drag(
        air[0] - state[v, c],
        air[1] - state[v + 1, c],
        air[2] - state[v + 2, c],
        drag.drone_linear,
        drag.drone_area,
        drag.air_density,
        math.sqrt,
    )
    payload = _drag(
        air[0] - payload_velocity[0],
        air[1] - payload_velocity[1],
        air[2] - payload_velocity[2],
        drag.payload_linear,
        drag.payload_area,
        drag.air_density,
        math.sqrt,
    )
    return drone, payload


@numba.njit(**_INLINED)
def _imu_column(state, acceleration, c, noise, gravity, scales):
    """``sensors.imu_reading`` of column ``c``: orientation and body rates (the first 7)."""
    q, w = QUATERNION, BODY_RATES
    return plant_kernels.imu_reading(
        state[q, c],
        state[q + 1, c],
        state[q + 2, c],
        state[q + 3, c],
        state[w, c],
        state[w + 1, c],
        state[w + 2, c],
        acceleration[0, c],
        acceleration[1, c],
        acceleration[2, c],
        noise,
        gravity,
        scales,
    )


@numba.njit(**_INLINED)
def _measure(k, c, state, acceleration, imu_model, imu_noise, pose, sample, poses):
    """Step k's IMU sample into ``sample`` (7, N), its pose (if one is taken) into the poses'.

    ``pose``: the schedule's pose taken at k (-1: none) and the poses' noise.
    """
    noise = (
        imu_noise[k, 0],
        imu_noise[k, 1],
        imu_noise[k, 2],
        imu_noise[k, 3],
        imu_noise[k, 4],
        imu_noise[k, 5],
        imu_noise[k, 6],
        imu_noise[k, 7],
        imu_noise[k, 8],
    )
    reading = _imu_column(state, acceleration, c, noise, imu_model.gravity, imu_model.scales)
    for i in range(7):
        sample[i, c] = reading[i]
    j, pose_noise = pose
    if j >= 0:
        for i in range(3):
            poses[j % poses.shape[0], i, c] = state[i, c] + pose_noise[j, i]


@numba.njit(**_KERNEL)
def _command_columns(k, law, schedule, held, operators, primed, scratch, command):
    """Step k's thrust and torques of every column: the law on what it sees, or the failsafe."""
    sample, poses = held
    seen = (sample[0:4], sample[4:7], poses[max(schedule.pose_seen[k], 0) % poses.shape[0]])
    setpoints, flies = schedule.setpoints, schedule.flies[k]
    setpoint = (setpoints[k, 0], setpoints[k, 1], setpoints[k, 2])
    if flies and law.code == CASCADE:
        _cascade_columns(law.cascade, operators, setpoint, seen, not primed, scratch, command)
    elif flies:
        _smc_columns(law.sliding, operators, setpoint, seen, not primed, scratch, command)
    elif law.code == CASCADE:
        _cascade_failsafe_columns(law.cascade, operators, seen, scratch, command)
    else:
        _smc_failsafe_columns(law.sliding, seen, command)


@numba.njit(**_KERNEL)
def _fly_kernel(plant, imu_model, schedule, law, loop):
    """Fly every column for the schedule's steps (``fly_swarm``); the plant's arrays in place.

    Step by step: each live column's sensors; every column's command in lockstep; each live
    column's throttles and objective sample; every column's plant period in lockstep
    (``plant_kernels.batch_period``). A failed column is held and its sensors and samples left out.
    The loop's arrays are taken out of their tuples once, here: unpacking them in a helper
    each column and step costs more than the helper's arithmetic.
    """
    state, acceleration, tension = plant.state, plant.acceleration, plant.tension
    free, slack, failed = plant.slack_state.free, plant.slack_state.slack, plant.slack_state.failed
    imu_noise, pose_taken, flies = schedule.imu_noise, schedule.pose_taken, schedule.flies
    pose_noise, air = schedule.pose_noise, schedule.air
    inverse, drag, windy, length = loop.inverse, loop.drag, loop.windy, loop.length
    operator_shape, dt_ns = loop.operator_shape, loop.dt_ns
    targets, accumulators = loop.targets, loop.accumulators
    n, steps = state.shape[1], schedule.setpoints.shape[0]
    out = plant_kernels.PeriodOutputs(
        np.empty_like(state), np.empty((4, n)), np.empty((4, n)), acceleration, tension
    )
    sample, poses = np.zeros((7, n)), np.zeros((schedule.pose_slots, 3, n))
    operators = np.zeros(operator_shape + (n,))  # (operators, sections, 2, N)
    scratch = (np.empty((operator_shape[0], n)), np.empty((3,) + operator_shape[1:] + (n,)))
    thrust, torque, u = np.empty(n), np.empty((3, n)), np.zeros((4, n))
    width = n if windy else 1
    drone_force, payload_force = np.zeros((3, width)), np.zeros((3, width))
    primed = False
    for k in range(steps):
        live = 0
        for c in range(n):
            if not failed[c]:
                live += 1
                pose = (pose_taken[k], pose_noise)
                _measure(k, c, state, acceleration, imu_model, imu_noise, pose, sample, poses)
        if live == 0:
            return
        held, command = (sample, poses), (thrust, torque)
        _command_columns(k, law, schedule, held, operators, primed, scratch, command)
        primed = primed or flies[k]
        t = (k * dt_ns) * 1e-9
        for c in range(n):
            if failed[c]:
                continue
            throttle = _throttle(inverse, thrust[c], _vector(torque, c))
            for j in range(4):
                u[j, c] = throttle[j]
            objective_kernels.observe_column(
                t, state, free, slack, length, targets, accumulators, c
            )
            if windy:
                fd, fp = _gust_forces(air[k], state, free, slack, c, drag, length)
                for i in range(3):
                    drone_force[i, c], payload_force[i, c] = fd[i], fp[i]
        code = plant_kernels.batch_period(
            state,
            u,
            plant.mix,
            drone_force,
            payload_force,
            plant.inputs,
            plant.slack_state,
            out,
        )
        if code != plant_kernels.STEP_OK:
            raise ValueError("a non-finite throttle or force reached the swarm's plant")
        state[:] = out[0]


def _cascade_arrays(law: CascadeController, n: int) -> CascadeArrays:
    """Return the cascade's sections (9, S, 5, N), gains (N, 15), limits and rules."""
    coeffs, _ = fractional.FractionalOperator.stack(law.bank.operators, n).arrays()
    sections = coeffs.shape[0]
    per_operator = coeffs.reshape(sections, 5, 9, n).transpose(2, 0, 1, 3)
    return CascadeArrays(
        np.ascontiguousarray(per_operator),
        _gain_rows(law.gains, n),
        law.limits,
        bool(law.derivative_on_error),
        float(law.config.hover_thrust),
    )


def _smc_arrays(law: SlidingModeController, n: int) -> SmcArrays:
    """Return the SMC's velocity filters' sections (3, S, 5, N), gains (N, 20) and limits."""
    sections = np.array(law.velocity[0].sections, dtype=float)  # every axis and column alike
    return SmcArrays(
        np.ascontiguousarray(np.broadcast_to(sections[None, :, :, None], (3, *sections.shape, n))),
        _gain_rows(law.gains, n),
        law.limits,
        float(law.config.hover_thrust),
    )


#: the arguments of the law a swarm does not fly (the kernel takes both laws' types)
_NO_CASCADE = CascadeArrays(
    np.zeros((9, 1, 5, 0)), np.zeros((0, 15)), CascadeLimits(*(0.0,) * 9), False, 0.0
)
_NO_SMC = SmcArrays(np.zeros((3, 1, 5, 0)), np.zeros((0, 20)), SmcLimits(*(0.0,) * 8), 0.0)


def _imu_scales(s: SensorConfig) -> tuple[float, float, float]:
    return (
        float(s.imu_orientation_noise),
        float(s.imu_gyro_noise),
        float(s.imu_accel_noise),
    )


def _drag_coefficients(gusts: WindConfig) -> DragCoefficients:
    """Return the drag laws' coefficients as ``_gust_forces`` takes them."""
    return DragCoefficients(
        *(
            float(v)
            for v in (
                gusts.drone_drag,
                gusts.drone_drag_area,
                gusts.payload_drag,
                gusts.payload_drag_area,
                gusts.air_density,
            )
        )
    )


def fly_swarm(problem, config: ControllerConfig, n: int) -> tuple[StepObjective, BatchPlant]:
    """Fly ``n`` vehicles of ``problem`` with ``config`` (gains (n,) arrays) in one call.

    Modes io, fo and smc. Returns the objective's accumulators after the flight and the plant:
    its state at the end (a failed column's: its last valid one, where it stopped), ``failed``
    and ``slack_count`` per column.
    """
    law = make_controller(config)
    if isinstance(law, CascadeController):
        code, cascade, sliding = CASCADE, _cascade_arrays(law, n), _NO_SMC
    elif isinstance(law, SlidingModeController):
        code, cascade, sliding = SLIDING_MODE, _NO_CASCADE, _smc_arrays(law, n)
    else:
        raise ValueError(f"mode '{config.mode}' has no batch law (it flies one vehicle at a time)")
    schedule = problem_schedule(problem)
    plant = BatchPlant(problem.plant, np.repeat(problem.initial_state[:, None], n, axis=1))
    accumulator = StepObjective(problem.targets, problem.duration)
    accumulator.start((n,), problem.plant.dt)
    mix, inputs, slack_state = plant.kernel_arrays()
    gusts = problem.wind if problem.wind is not None else WindConfig()
    flown = cascade if code == CASCADE else sliding
    _fly_kernel(
        SwarmPlant(plant.state, slack_state, plant.drone_acceleration, plant.tension, mix, inputs),
        ImuModel(float(problem.plant.params.gravity), _imu_scales(problem.sensors)),
        schedule,
        SwarmLaws(code, cascade, sliding),
        LoopConstants(
            np.ascontiguousarray(Mixer(problem.plant.actuation).inverse),
            _drag_coefficients(gusts),
            bool(gusts.active),
            (flown.coeffs.shape[0], flown.coeffs.shape[1], 2),  # the flown law's operator state
            int(round(problem.plant.dt * 1e9)),
            float(problem.plant.params.cable_length),
            accumulator.axis_targets,
            accumulator.accumulators(),
        ),
    )
    return accumulator, plant
