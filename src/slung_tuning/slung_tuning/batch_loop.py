"""The tuner's swarm flown as one closed loop compiled end to end, ROS-free.

A swarm is N independent vehicles that share the noise and gust draws (common random
numbers). ``ClosedLoop`` flies one of them on Python floats, step by step as the node graph
does; ``fly_swarm`` flies all N in one compiled call. For each column, every control period
runs the IMU's reading, the motion capture's sample, the controller (the cascade's nine
fractional operators with priming, conditional integration and failsafe, or the SMC with its
velocity filters), the mixer, the objective's sample of eq. 6.46 and the plant's period (a
slack cable included), each the scalar function the one-vehicle path runs, compiled
(``compile_functions``): no line of them is written again here.

What the loop's rules decide from the clock alone does not depend on the state: which IMU
sample and which pose the controller sees after the feedback delay, whether a step flies the
law or fails safe (``closed_loop.Feedback``, the pose timeout), the setpoint, and every noise
and gust draw. ``loop_schedule`` works it out before the kernel runs, with the simulator's own
``MotionCapture``, ``Imu`` and ``DrydenWind``. A column equals ``ClosedLoop`` flying that
particle to round-off (``test_batch_loop.py``). A column whose plant leaves the model's domain
stops there: its cost is ``objective.FAILED_COST`` whatever it would do next.
"""

from __future__ import annotations

from dataclasses import astuple, dataclass
import math
import sys

import numba
import numpy as np

from slung_control.core import controller, fractional, smc
from slung_control.core.controller import CascadeController, ControllerConfig, make_controller
from slung_control.core.mixer import Mixer
from slung_control.core.smc import SlidingModeController
from slung_control.core.trajectory import StepTrajectory
from slung_model import actuation, dynamics, rotations
from slung_sim.core import cable, dynamics_kernels, sensors, wind
from slung_sim.core import compiled as sim_kernels
from slung_sim.core.batch import BatchPlant
from slung_sim.core.dynamics_kernels import ROTATIONS, compile_functions, kernel_options
from slung_sim.core.simulation import SensorConfig, StepOutputs, drone_sensors
from slung_sim.core.wind import DrydenWind, WindConfig

from . import compiled as objective_kernels
from .closed_loop import Feedback
from .objective import StepObjective

_KERNEL = kernel_options(
    sys.modules[__name__],
    fractional,
    controller,
    smc,
    actuation,
    dynamics,
    rotations,
    cable,
    sensors,
    wind,
    dynamics_kernels,
    sim_kernels,
    objective_kernels,
)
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
_rows_times = compile_functions(actuation, ("rows_times",), options=_KERNEL)["rows_times"]
_drag = compile_functions(wind, ("drag_components",), options=_KERNEL)["drag_components"]
_payload_vertical = dynamics_kernels.DYNAMICS["payload_vertical"]
_euler = ROTATIONS["euler_from_quaternion"]

#: the laws ``fly_swarm`` compiles
CASCADE, SLIDING_MODE = 0, 1


@dataclass(frozen=True)
class LoopSchedule:
    """Everything of a flight that the clock decides, step by step (``steps`` rows).

    ``imu_seen[k]``: the step whose IMU sample the controller sees at step k;
    ``pose_taken[k]``: the motion-capture sample taken at step k (-1: none);
    ``pose_seen[k]``: the newest pose seen by then (-1: none); ``flies[k]``: the step flies
    the law (else it fails safe); ``pose_noise`` (samples, 3) and ``imu_noise`` (steps, 9)
    the sensors' draws; ``air`` (steps, 3) the wind's velocity when the plant advances.
    """

    setpoints: np.ndarray
    imu_noise: np.ndarray
    imu_seen: np.ndarray
    pose_taken: np.ndarray
    pose_seen: np.ndarray
    flies: np.ndarray
    pose_noise: np.ndarray
    air: np.ndarray
    delay_steps: int

    @property
    def pose_slots(self) -> int:
        """How many of the newest poses the loop must hold: from a pose's capture to its use."""
        newest = np.maximum.accumulate(self.pose_taken)
        seen = self.pose_seen >= 0
        return int((newest[seen] - self.pose_seen[seen]).max(initial=0)) + 1

    def arrays(self) -> tuple:
        """Return the schedule as the kernel takes it."""
        return (
            self.setpoints,
            self.imu_noise,
            self.imu_seen,
            self.pose_taken,
            self.pose_seen,
            self.flies,
            self.pose_noise,
            self.air,
            self.pose_slots,
        )


def loop_schedule(
    sensor_config: SensorConfig,
    gravity: float,
    dt: float,
    steps: int,
    trajectory: StepTrajectory,
    feedback: Feedback,
    wind_config: WindConfig | None = None,
) -> LoopSchedule:
    """Work out the loop's clock-driven decisions and draws for ``steps`` control periods.

    The motion capture and the IMU are the simulator's (``drone_sensors``, the same streams),
    fed a drone at the origin: a pose's position is then its noise alone, which the kernel adds
    to the drone's position at that step. ``feedback`` applies the closed loop's rules.
    """
    mocap, imu = drone_sensors(sensor_config, gravity)
    dt_ns = int(round(dt * 1e9))
    origin, level = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
    pose_taken = np.full(steps, -1, dtype=np.int64)
    pose_seen = np.full(steps, -1, dtype=np.int64)
    imu_seen = np.empty(steps, dtype=np.int64)
    flies = np.zeros(steps, dtype=np.bool_)
    noise: list[np.ndarray] = []
    index: dict[int, int] = {}  # a pose's stamp → its row of ``pose_noise``
    for k in range(steps):
        t = k * dt_ns
        mocap.observe(t, origin, level)
        released = mocap.release(t)
        for sample in released:
            index[sample.stamp_ns] = len(noise)
            pose_taken[sample.stamp_ns // dt_ns] = len(noise)
            noise.append(sample.position)
        seen = feedback.see(StepOutputs(t, k, released))  # type: ignore[arg-type]
        imu_seen[k] = seen.imu if seen is not None else k
        flies[k] = feedback.flies(seen)
        if feedback.pose is not None:
            pose_seen[k] = index[feedback.pose.stamp_ns]
    air = np.zeros((steps, 3))
    if wind_config is not None and wind_config.active:
        gusts = DrydenWind(wind_config, dt)
        for k in range(steps):
            air[k] = gusts.air_velocity
            gusts.advance()
    times = [k * dt_ns * 1e-9 for k in range(steps)]
    setpoints = np.array([(w.x, w.y, w.z) for w in map(trajectory.at, times)], dtype=float)
    return LoopSchedule(
        setpoints.reshape(steps, 3),
        imu.draws(steps),
        imu_seen,
        pose_taken,
        pose_seen,
        flies,
        np.array(noise, dtype=float).reshape(len(noise), 3),
        air,
        feedback.delay,
    )


_SCHEDULES: dict[tuple, LoopSchedule] = {}


def problem_schedule(problem) -> LoopSchedule:
    """Return the schedule of a ``TuningProblem``, kept: a tuning's evaluations share it."""
    key = (
        astuple(problem.sensors),
        problem.plant.params.gravity,
        problem.plant.dt,
        problem.duration,
        tuple(problem.trajectory.waypoints),
        problem.feedback_delay_steps,
        problem.controller.pose_timeout,
        problem.wind,
    )
    if key not in _SCHEDULES:
        if len(_SCHEDULES) >= 8:  # a study's plants: the oldest goes
            _SCHEDULES.pop(next(iter(_SCHEDULES)))
        _SCHEDULES[key] = loop_schedule(
            problem.sensors,
            problem.plant.params.gravity,
            problem.plant.dt,
            int(round(problem.duration / problem.plant.dt)),
            problem.trajectory,
            Feedback(problem.feedback_delay_steps, problem.controller),
            problem.wind,
        )
    return _SCHEDULES[key]


def _gain_rows(gains: tuple, n: int) -> np.ndarray:
    """Return a law's gains (floats, or the swarm's (n,) arrays), one contiguous row a column."""
    rows = np.array([np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in gains])
    return np.ascontiguousarray(rows.T)


# --- the controllers, one column at a time ----------------------------------------------------


@numba.njit(**_INLINED)
def _section(coeffs, col, k, s):
    """Section s of operator k of column ``col``: (b0, b1, b2, a1, a2), read without a view."""
    return (
        coeffs[col, k, s, 0],
        coeffs[col, k, s, 1],
        coeffs[col, k, s, 2],
        coeffs[col, k, s, 3],
        coeffs[col, k, s, 4],
    )


@numba.njit(**_INLINED)
def _prime(coeffs, col, k, state, c, x):
    """``FractionalOperator.prime`` of column c's operator k: its sections steady at input x."""
    for s in range(coeffs.shape[2]):
        x, (state[c, k, s, 0], state[c, k, s, 1]) = _section_prime(_section(coeffs, col, k, s), x)


@numba.njit(**_INLINED)
def _filter(coeffs, col, k, state, c, x, pending):
    """One sample of column c's operator k: its output; the state it would leave, in pending."""
    for s in range(coeffs.shape[2]):
        x, (pending[k, s, 0], pending[k, s, 1]) = _section_step(
            _section(coeffs, col, k, s), (state[c, k, s, 0], state[c, k, s, 1]), x
        )
    return x


@numba.njit(**_INLINED)
def _advance(coeffs, col, k, state, c, x):
    """One sample of column c's operator k, its state advanced in place: its output."""
    for s in range(coeffs.shape[2]):
        x, (state[c, k, s, 0], state[c, k, s, 1]) = _section_step(
            _section(coeffs, col, k, s), (state[c, k, s, 0], state[c, k, s, 1]), x
        )
    return x


@numba.njit(**_INLINED)
def _keep(state, c, pending, k):
    """Make operator k's pending state column c's state (``FractionalOperator.commit``)."""
    for s in range(state.shape[2]):
        state[c, k, s, 0], state[c, k, s, 1] = pending[k, s, 0], pending[k, s, 1]


@numba.njit(**_INLINED)
def _cascade_step(law, c, state, setpoint, position, quaternion, rates, prime, scratch):
    """``CascadeController.step`` of column ``c`` (``state``: (N, 9, S, 2), the operators')."""
    coeffs, gains, limits, on_error, _ = law
    pending, outputs = scratch
    errors = (setpoint[0] - position[0], setpoint[1] - position[1], setpoint[2] - position[2])
    d_inputs = errors if on_error else (-position[0], -position[1], -position[2])
    if prime:  # the D inputs taken as constant before the first sample: no kick
        for k in range(3):
            _prime(coeffs, c, 3 + k, state, c, d_inputs[k])
    inputs = (*errors, *d_inputs, -rates[0], -rates[1], -rates[2])
    for k in range(3):  # the integrators advance once the law says whether they are frozen
        outputs[k] = _filter(coeffs, c, k, state, c, inputs[k], pending)
    for k in range(3, 9):  # the others always advance
        outputs[k] = _advance(coeffs, c, k, state, c, inputs[k])
    thrust, torque, _, _, _, _, frozen, _, _ = _cascade_law(
        gains[c], limits, errors, outputs, quaternion
    )
    for k in range(3):  # a frozen integrator holds (conditional integration)
        if not frozen[k]:
            _keep(state, c, pending, k)
    return thrust, torque


@numba.njit(**_INLINED)
def _cascade_failsafe(law, c, state, quaternion, rates, scratch):
    """``CascadeController.failsafe`` of column ``c``: only the attitude operators advance."""
    coeffs, gains, limits, _, hover_thrust = law
    outputs = scratch[1]
    for k in range(6, 9):
        outputs[k] = _advance(coeffs, c, k, state, c, -rates[k - 6])
    roll, pitch, yaw = _euler(quaternion[0], quaternion[1], quaternion[2], quaternion[3])
    raw = _attitude_torque(gains[c], roll, pitch, yaw, outputs[6], outputs[7], outputs[8])
    limit = limits[7]
    torque = (
        min(max(raw[0], -limit), limit),
        min(max(raw[1], -limit), limit),
        min(max(raw[2], -limit), limit),
    )
    return hover_thrust, torque


@numba.njit(**_INLINED)
def _smc_step(law, c, state, setpoint, position, quaternion, rates, prime, scratch):
    """``SlidingModeController.step`` of column ``c`` (``state``: the velocity filters')."""
    coeffs, gains, limits, _ = law
    velocity = scratch[1]
    if prime:  # the position taken as constant before the first sample
        for k in range(3):
            _prime(coeffs, 0, k, state, c, position[k])
    errors = (setpoint[0] - position[0], setpoint[1] - position[1], setpoint[2] - position[2])
    for k in range(3):
        velocity[k] = _advance(coeffs, 0, k, state, c, position[k])
    thrust, torque, _, _, _, _, _ = _sliding_mode_law(
        gains[c],
        limits,
        errors,
        (velocity[0], velocity[1], velocity[2]),
        quaternion,
        rates,
    )
    return thrust, torque


@numba.njit(**_INLINED)
def _smc_failsafe(law, c, quaternion, rates):
    """``SlidingModeController.failsafe`` of column ``c``: level attitude, hover thrust."""
    _, gains, limits, hover_thrust = law
    angles = _euler(quaternion[0], quaternion[1], quaternion[2], quaternion[3])
    torque, _, _ = _attitude_torques(gains[c], limits, (0.0, 0.0, 0.0), angles, rates)
    return hover_thrust, torque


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
    raw = _rows_times(inverse, finite)
    return (
        min(max(raw[0], 0.0), 1.0),
        min(max(raw[1], 0.0), 1.0),
        min(max(raw[2], 0.0), 1.0),
        min(max(raw[3], 0.0), 1.0),
    )


@numba.njit(**_INLINED)
def _gust_forces(air, state, free, slack, c, drag, length):
    """``DrydenWind.forces`` on column ``c``'s drone and payload for the air velocity ``air``."""
    drone_linear, drone_area, payload_linear, payload_area, density = drag
    if slack[c]:
        payload_velocity = (free[8, c], free[9, c], free[cable.VZP, c])
    else:
        _, vzp = _payload_vertical(state[:, c], length, math.sqrt)
        payload_velocity = (state[8, c], state[9, c], vzp)
    drone = _drag(
        air[0] - state[5, c],
        air[1] - state[6, c],
        air[2] - state[7, c],
        drone_linear,
        drone_area,
        density,
        math.sqrt,
    )
    payload = _drag(
        air[0] - payload_velocity[0],
        air[1] - payload_velocity[1],
        air[2] - payload_velocity[2],
        payload_linear,
        payload_area,
        density,
        math.sqrt,
    )
    return drone, payload


@numba.njit(**_INLINED)
def _imu_column(state, acceleration, c, noise, gravity, scales):
    """``sensors.imu_reading`` of column ``c``: orientation and body rates (the first 7)."""
    return sim_kernels.imu_reading(
        state[10, c],
        state[11, c],
        state[12, c],
        state[13, c],
        state[14, c],
        state[15, c],
        state[16, c],
        acceleration[0, c],
        acceleration[1, c],
        acceleration[2, c],
        noise,
        gravity,
        scales,
    )


@numba.njit(**_INLINED)
def _measure(k, c, state, acceleration, imu_model, schedule, held):
    """Step k's IMU sample into the delay's ring, its pose (if one is taken) into the poses'."""
    gravity, scales = imu_model
    imu_noise, pose_taken, pose_noise = schedule[1], schedule[3], schedule[6]
    ring, poses = held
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
    reading = _imu_column(state, acceleration, c, noise, gravity, scales)
    slot = k % ring.shape[0]
    for i in range(7):
        ring[slot, i, c] = reading[i]
    j = pose_taken[k]
    if j >= 0:
        for i in range(3):
            poses[j % poses.shape[0], i, c] = state[i, c] + pose_noise[j, i]


@numba.njit(**_INLINED)
def _command(k, c, law, schedule, held, operators, primed, scratch):
    """Step k's (thrust, torque) from what the controller sees: the law, or its failsafe."""
    code, cascade, sliding = law
    setpoints, imu_seen, pose_seen, flies = schedule[0], schedule[2], schedule[4], schedule[5]
    ring, poses = held
    seen = imu_seen[k] % ring.shape[0]
    quaternion = (ring[seen, 0, c], ring[seen, 1, c], ring[seen, 2, c], ring[seen, 3, c])
    rates = (ring[seen, 4, c], ring[seen, 5, c], ring[seen, 6, c])
    if flies[k]:
        p = pose_seen[k] % poses.shape[0]
        position = (poses[p, 0, c], poses[p, 1, c], poses[p, 2, c])
        setpoint = (setpoints[k, 0], setpoints[k, 1], setpoints[k, 2])
        if code == CASCADE:
            return _cascade_step(
                cascade, c, operators, setpoint, position, quaternion, rates, not primed, scratch
            )
        return _smc_step(
            sliding, c, operators, setpoint, position, quaternion, rates, not primed, scratch
        )
    if code == CASCADE:
        return _cascade_failsafe(cascade, c, operators, quaternion, rates, scratch)
    return _smc_failsafe(sliding, c, quaternion, rates)


@numba.njit(**_INLINED)
def _control_column(k, c, plant, imu_model, schedule, law, loop, memory):
    """Column c at step k: sensors, command and throttles, the objective's sample, the gusts."""
    state, free, slack, _, _, acceleration, _, _, _ = plant
    inverse, drag, windy, _, _, dt_ns, length, targets, accumulators = loop
    held, operators, primed, scratch, u, forces = memory
    _measure(k, c, state, acceleration, imu_model, schedule, held)
    thrust, torque = _command(k, c, law, schedule, held, operators, primed[c], scratch)
    primed[c] = primed[c] or schedule[5][k]
    throttle = _throttle(inverse, thrust, torque)
    for j in range(4):
        u[j, c] = throttle[j]
    t = (k * dt_ns) * 1e-9
    objective_kernels.observe_column(t, state, free, slack, length, targets, accumulators, c)
    if windy:
        fd, fp = _gust_forces(schedule[7][k], state, free, slack, c, drag, length)
        for i in range(3):
            forces[0][i, c], forces[1][i, c] = fd[i], fp[i]


@numba.njit(**_KERNEL)
def _fly_kernel(plant, imu_model, schedule, law, loop):
    """Fly every column for the schedule's steps (``fly_swarm``); the plant's arrays in place.

    Step by step, each live column's sensors, command and objective, then every column's
    plant period in lockstep (``compiled.batch_period``). A failed column is held and left out.
    """
    state, free, slack, failed, slack_count, acceleration, tension, mix, inputs = plant
    _, _, windy, delay, operator_shape, _, _, _, _ = loop
    n, steps = state.shape[1], schedule[0].shape[0]
    out = (np.empty_like(state), np.empty((4, n)), np.empty((4, n)), acceleration, tension)
    ring = np.empty((delay + 1, 7, n))  # the IMU samples the feedback delay holds back
    poses = np.empty((schedule[8], 3, n))  # the newest poses, slot = sample % slots
    operators = np.zeros((n,) + operator_shape)  # (N, operators, sections, 2)
    scratch = (np.empty(operator_shape), np.empty(operator_shape[0]))
    width = n if windy else 1
    forces = (np.zeros((3, width)), np.zeros((3, width)))
    memory = (
        (ring, poses),
        operators,
        np.zeros(n, dtype=np.bool_),
        scratch,
        np.zeros((4, n)),
        forces,
    )
    for k in range(steps):
        live = 0
        for c in range(n):
            if not failed[c]:
                live += 1
                _control_column(k, c, plant, imu_model, schedule, law, loop, memory)
        if live == 0:
            return
        code = sim_kernels.batch_period(
            state,
            memory[4],
            mix,
            forces[0],
            forces[1],
            inputs,
            (free, slack, failed, slack_count),
            out,
        )
        if code != sim_kernels.STEP_OK:
            raise ValueError("a non-finite throttle or force reached the swarm's plant")
        state[:] = out[0]


def _cascade_arrays(law: CascadeController, n: int) -> tuple:
    """Return the cascade's sections a column and operator (n, 9, S, 5), gains (n, 15), limits."""
    coeffs, _ = fractional.FractionalOperator.stack(law.bank.operators, n).arrays()
    sections = coeffs.shape[0]
    per_column = coeffs.reshape(sections, 5, 9, n).transpose(3, 2, 0, 1)
    return (
        np.ascontiguousarray(per_column),
        _gain_rows(law.gains, n),
        law.limits,
        law.derivative_on_error,
        float(law.config.hover_thrust),
    )


def _smc_arrays(law: SlidingModeController, n: int) -> tuple:
    """Return the SMC's velocity filters' sections (1, 3, S, 5), gains (n, 20) and limits."""
    sections = np.array(law.velocity[0]._coeffs, dtype=float)  # every axis alike
    return (
        np.ascontiguousarray(np.repeat(sections[None, None], 3, axis=1)),  # (1, 3, S, 5)
        _gain_rows(law.gains, n),
        tuple(float(v) for v in law.limits),
        float(law.config.hover_thrust),
    )


#: the arguments of the law a swarm does not fly (the kernel takes both laws' types)
_NO_CASCADE = (np.zeros((0, 9, 1, 5)), np.zeros((0, 15)), (0.0,) * 9, False, 0.0)
_NO_SMC = (np.zeros((1, 3, 1, 5)), np.zeros((0, 20)), (0.0,) * 8, 0.0)


def _imu_scales(s: SensorConfig) -> tuple[float, float, float]:
    return (
        float(s.imu_orientation_noise),
        float(s.imu_gyro_noise),
        float(s.imu_accel_noise),
    )


def _drag_coefficients(gusts: WindConfig) -> tuple[float, ...]:
    """Return the drag laws' coefficients as ``_gust_forces`` takes them."""
    return tuple(
        float(v)
        for v in (
            gusts.drone_drag,
            gusts.drone_drag_area,
            gusts.payload_drag,
            gusts.payload_drag_area,
            gusts.air_density,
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
    mix, inputs, plant_state = plant.kernel_arrays()
    gusts = problem.wind if problem.wind is not None else WindConfig()
    flown = cascade if code == CASCADE else sliding
    _fly_kernel(
        (plant.state, *plant_state, plant.drone_acceleration, plant.tension, mix, inputs),
        (float(problem.plant.params.gravity), _imu_scales(problem.sensors)),
        schedule.arrays(),
        (code, cascade, sliding),
        (
            np.ascontiguousarray(Mixer(problem.plant.actuation).inverse),
            _drag_coefficients(gusts),
            bool(gusts.active),
            schedule.delay_steps,
            (flown[0].shape[1], flown[0].shape[2], 2),  # the flown law's operator state
            int(round(problem.plant.dt * 1e9)),
            float(problem.plant.params.cable_length),
            accumulator.axis_targets,
            accumulator.accumulators(),
        ),
    )
    return accumulator, plant
