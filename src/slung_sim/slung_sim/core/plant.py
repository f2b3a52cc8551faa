"""Stateful plant: the dynamics of ``dynamics`` driven by QDrone throttles, ROS-free.

One ``SlungPlant`` is one vehicle (1-D state) or a batch of N vehicles stepped together
(state of shape (STATE_SIZE, N), throttles of shape (4, N)); the tuner uses the batch form,
the plant node the single form. Time is kept in integer nanoseconds so that stamps never drift.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np

from slung_model import dynamics
from slung_model.actuation import QDroneActuation, rows_times
from slung_model.dynamics import SlungParams
from slung_model.layouts import VEHICLE_STEP

from . import cable
from .cable import Ground

#: A tension below this (N) flags the cable as slack; the margin only hides round-off at zero.
SLACK_TENSION_N = -1e-6


class PlantModelError(RuntimeError):
    """The model left its domain (cable horizontal or above the drone, or NaN)."""

    reason = "model_error"


class PlantCrash(PlantModelError):
    """The drone touched the ground: the run ends as a crash."""

    reason = "crashed"


@dataclass
class PlantConfig:
    """Everything that defines a plant run apart from the initial state."""

    params: SlungParams = field(default_factory=SlungParams)
    actuation: QDroneActuation = field(default_factory=QDroneActuation)
    dt: float = 1e-3  # control period [s]; one ``step`` advances this much
    substeps: int = 1  # RK4 steps per control period
    ground: Ground = field(default_factory=Ground)

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first out-of-range parameter."""
        self.params.validate()
        self.actuation.validate()
        self.ground.validate()
        if not (self.dt > 0.0 and self.dt <= 0.1):
            raise ValueError(f"parameter 'dt' must be in (0, 0.1] s, got {self.dt!r}")
        if not (isinstance(self.substeps, int) and 1 <= self.substeps <= 100):
            raise ValueError(
                f"parameter 'substeps' must be an integer in [1, 100], got {self.substeps!r}"
            )


class SlungPlant:
    """Drone + payload integrated with RK4; thrust and torques from throttles (thesis eq. 6.38).

    The cable is taut (the rigid-cable model of ``slung_model.dynamics``) or slack (both bodies
    free, ``cable``); the payload rests on the ground rather than passing through it; the drone
    reaching the ground raises ``PlantCrash``. A vehicle whose cable is slack keeps its free
    state (payload height and vertical velocity added) in ``_free``, keyed by its batch column
    (None for one vehicle); the batch steps those columns one by one with the same code as one
    vehicle, so a batch stays equal to single plants.
    """

    def __init__(self, config: PlantConfig, state: np.ndarray, hold_failed: bool = False):
        """Start the plant at ``state`` (one vehicle, or a batch (17, N)).

        ``hold_failed`` (batches only): a vehicle that leaves the model's domain is frozen at its
        last valid state and flagged in ``failed`` instead of raising for the whole batch (the
        tuner's unstable particles).
        """
        config.validate()
        self.config = config
        self.state = np.array(state, dtype=float)
        if self.state.shape[0] != dynamics.STATE_SIZE or self.state.ndim not in (1, 2):
            raise ValueError(
                f"state must have shape ({dynamics.STATE_SIZE},) or ({dynamics.STATE_SIZE}, N)"
            )
        ground = config.ground
        #: whether the drone can reach the ground (not without one, nor held fixed)
        self._crashes = ground.enabled and not config.params.fixed_drone
        #: on flat ground, the drone's z at or below which it has crashed (-inf: it cannot)
        self._crash_height = ground.height_at(0.0, 0.0) if self._crashes else -math.inf
        self._mix = config.actuation.matrix()
        self._mix_rows = self._mix.tolist()
        self._dt_ns = int(round(config.dt * 1e9))
        self.step_count = 0
        self.hold_failed = bool(hold_failed and self.batch_shape)
        self.failed = np.zeros(self.batch_shape, dtype=bool) if self.batch_shape else False
        zeros = np.zeros(self.batch_shape)
        self.throttle = np.zeros((4,) + self.batch_shape)
        self.drone_acceleration = np.zeros((3,) + self.batch_shape)
        self.tension = zeros.copy() if self.batch_shape else 0.0
        self.slack = np.zeros(self.batch_shape, dtype=bool) if self.batch_shape else False
        self.slack_count = np.zeros(self.batch_shape, dtype=int) if self.batch_shape else 0
        self._free: dict[int | None, list[float]] = {}
        self._kernel_params = None  # the parameters as the compiled steps take them
        self._taut_limits: tuple[float, float, float, float] | None = None  # the batch's
        self._taut_views: tuple[np.ndarray, ...] | None = (
            None  # ``free_payload_views``, none slack
        )
        # (drone acceleration, tension) at the state the last compiled step reached
        self._outputs_at_new_state: tuple[np.ndarray, float] | None = None
        self._check_state()
        if not self.batch_shape:
            self._load_vehicle_kernel()
        elif self.hold_failed:
            self._load_batch_kernel()
        self._start_on_the_ground()
        zero = np.zeros((3, 1)) if self.batch_shape else [0.0, 0.0, 0.0]
        self._update_outputs(0.0, zero, zero)

    def _columns(self) -> list[int | None]:
        return list(range(self.batch_shape[0])) if self.batch_shape else [None]

    def _column(self, state: np.ndarray, c: int | None) -> list[float]:
        return (state if c is None else state[:, c]).tolist()

    def _start_on_the_ground(self) -> None:
        """Start a payload that would hang below the ground resting on it, the cable slack."""
        params = self.config.params
        for c in self._columns():
            s = self._column(self.state, c)
            payload = dynamics.payload_position(np.asarray(s), params)
            floor = self.config.ground.payload_floor_at(float(payload[0]), float(payload[1]))
            if float(payload[2]) >= floor:
                continue
            free = s + [floor, 0.0]  # closer to the drone than L: the cable is slack
            free[8] = free[9] = 0.0  # the payload at rest on the ground
            self._free[c] = free
            self._store(self.state, c, cable.taut_state(free))
        if np.any(self._crashed_columns(self.state)):
            raise ValueError(
                "parameter 'initial_drone_position' puts the drone at or below the ground"
            )

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """() for one plant, (N,) for a batch."""
        return self.state.shape[1:]

    @property
    def time_ns(self) -> int:
        """Sim time [ns] of the current state."""
        return self.step_count * self._dt_ns

    @property
    def time(self) -> float:
        """Sim time [s] of the current state."""
        return self.time_ns * 1e-9

    def step(self, throttle, drone_force=(0.0, 0.0, 0.0), payload_force=(0.0, 0.0, 0.0)) -> None:
        """Advance one control period with throttles u1..u4 (held), external forces in map [N].

        Throttles must be finite; they are clipped to the physical range [0, 1].
        Raises ``ValueError`` for non-finite inputs (the state is left untouched),
        ``PlantModelError`` when the model leaves its domain and ``PlantCrash`` when the drone
        reaches the ground.
        """
        if self.hold_failed:
            return self._step_held_batch(throttle, drone_force, payload_force)
        batch = bool(self.batch_shape)
        inputs = (self._batch_inputs if batch else self._single_inputs)(
            throttle, drone_force, payload_force
        )
        thrust, torque, drone_f, payload_f, u = inputs
        previous = self.state
        taut = [c for c in self._columns() if c not in self._free] if self._free else None
        if taut is None or taut:
            state = self._integrate_taut(previous, thrust, torque, drone_f, payload_f)
            taut = taut if taut is not None else self._columns()
        else:
            state = previous.copy()
        for c in list(self._free):
            self._step_free(state, c, self._inputs_of(inputs, c))
        self._check_drone_above_ground(state)  # before committing: the last state is kept
        self.state = state
        self.throttle = u
        self.step_count += 1
        self._check_state()
        self._update_outputs(thrust, drone_f, payload_f, taut, inputs)

    def _step_held_batch(self, throttle, drone_force, payload_force) -> None:
        """``step`` of a batch that holds its failed columns, the taut ones in one compiled call.

        ``compiled.taut_batch_step`` runs the taut columns' period as the plant's lines do
        (mixing, RK4, the domain checks that hold a column as failed, the outputs at the new
        state) and reports those whose cable goes slack; the slack columns fly and leave with
        the code one vehicle uses. A failed column goes back to its last valid state and stays
        there.
        """
        from . import compiled

        c, free = self.config, list(self._free)
        previous = self.state
        result = compiled.taut_batch_step(
            previous,
            throttle,
            self._mix,
            c.dt / c.substeps,
            c.substeps,
            drone_force,
            payload_force,
            self._kernel_params,
            self._taut_limits,
            self.failed,
            free,
        )
        if result is None:
            raise ValueError("non-finite throttle or external force rejected by the plant")
        state, wrench, self.throttle, acceleration, tension, leaving = result
        going = np.flatnonzero(leaving)
        if not (free or going.size):  # the common case: every cable taut before and after
            self.state, self.drone_acceleration, self.tension = state, acceleration, tension
            self.step_count += 1
            if self.slack.any():
                self.slack = np.zeros(self.batch_shape, dtype=bool)
            return
        forces = [np.asarray(f, dtype=float).reshape(3, -1) for f in (drone_force, payload_force)]
        inputs = (wrench[0], wrench[1:4], *forces, self.throttle)
        for k in free:
            self._step_free(state, k, self._inputs_of(inputs, k))
        self._hold_failed_free_columns(previous, state, free)
        for k in free:  # taut again: the outputs of the taut model at the new state
            if k not in self._free and not self.failed[k]:
                acceleration[:, k], tension[k] = self._taut_outputs(state, inputs, k)
        self.state, self.drone_acceleration, self.tension = state, acceleration, tension
        self.step_count += 1
        self._enter_slack([int(k) for k in going], inputs)
        self._free_flight_outputs(inputs)

    def _taut_outputs(self, state, inputs, k: int) -> tuple[np.ndarray, float]:
        """Return the drone's acceleration (3,) and the tension of column ``k`` (taut model)."""
        from slung_model import compiled

        thrust, _, drone_f, payload_f = self._inputs_of(inputs, k)
        acceleration, tension = compiled.drone_acceleration_columns(
            state[:, k : k + 1], thrust, drone_f, payload_f, self.config.params
        )
        return acceleration[:, 0], float(tension[0])

    def _hold_failed_free_columns(self, previous, state, free: list[int]) -> None:
        """Hold the slack columns among ``free`` that left the model's domain (as the kernel)."""
        from .compiled import column_left_domain

        length, crash_height = self._taut_limits[:2]
        for k in free:
            if column_left_domain(state[:, k], length, crash_height):
                state[:, k] = previous[:, k]
                self._free.pop(k, None)
                self.failed[k] = True

    def free_payload_views(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return which columns fly slack, and their payload positions (3, N) and swing (N,).

        A batch's taut columns get zeros here (their views follow from the state); the
        objective's kernel reads only the slack ones, without ``payload_position``'s numpy.
        """
        n = self.batch_shape[0]
        if not self._free:  # every cable taut: the same all-false views each step
            if self._taut_views is None:
                self._taut_views = (np.zeros(n, dtype=bool), np.zeros((3, n)), np.zeros(n))
            return self._taut_views
        slack, positions, swing = np.zeros(n, dtype=bool), np.zeros((3, n)), np.zeros(n)
        for k, free in self._free.items():
            slack[k] = True
            positions[:, k] = (free[3], free[4], free[cable.ZP])
            swing[k] = _free_swing(free)
        return slack, positions, swing

    def _integrate_taut(self, state, thrust, torque, drone_f, payload_f):
        try:
            if self.batch_shape:
                with np.errstate(invalid="ignore", over="ignore"):  # NaN columns are found below
                    return self._integrate(state, thrust, torque, drone_f, payload_f)
            return self._integrate(state, thrust, torque, drone_f, payload_f)
        except ValueError as exc:  # math.sqrt of a negative number: the cable passed horizontal
            raise PlantModelError(
                f"rigid-cable model left its domain at t={self.time:.3f} s: {exc}"
            ) from exc

    def _inputs_of(self, inputs, c: int | None):
        """Return (thrust, torque, drone force, payload force) of column ``c`` as floats."""
        thrust, torque, drone_f, payload_f, _ = inputs
        if c is None:
            return thrust, tuple(torque), list(drone_f), list(payload_f)

        def column(force: np.ndarray) -> list[float]:  # (3, 1): one force for every column
            return force[:, c if force.shape[1] > 1 else 0].tolist()

        return (
            float(thrust[c]),
            (float(torque[0][c]), float(torque[1][c]), float(torque[2][c])),
            column(drone_f),
            column(payload_f),
        )

    def _store(self, state: np.ndarray, c: int | None, rows: list[float]) -> None:
        if c is None:
            state[:] = rows
        else:
            state[:, c] = rows

    def _step_free(self, state: np.ndarray, c: int | None, inputs) -> None:
        """One control period of a slack cable (column ``c``); taut again when it jerks."""
        thrust, torque, drone_f, payload_f = inputs
        params, ground = self.config.params, self.config.ground
        h = self.config.dt / self.config.substeps
        s = self._free[c]
        for _ in range(self.config.substeps):
            s = cable.free_rk4_step(s, h, thrust, torque, drone_f, payload_f, params)
            cable.rest_on_ground(s, ground, h, payload_f, params)
        if math.dist(s[0:3], (s[3], s[4], s[cable.ZP])) >= params.cable_length:
            radial = cable.jerk(s, params, ground.restitution)
            cable.rest_on_ground(s, ground, 0.0, payload_f, params)
            if abs(radial) < 1e-9 and s[cable.ZP] < s[2]:
                del self._free[c]
                self._store(state, c, cable.taut_state(s))
                return
        self._free[c] = s
        self._store(state, c, cable.taut_state(s))

    def _go_slack(self, c: int | None, payload_force) -> None:
        """Column ``c``'s cable goes slack (it would push, or the payload reached the ground)."""
        params, ground = self.config.params, self.config.ground
        free = cable.free_state(self._column(self.state, c), params)
        cable.rest_on_ground(free, ground, self.config.dt, payload_force, params)
        self._free[c] = free

    def _crashed_columns(self, state: np.ndarray) -> np.ndarray:
        """Say, per vehicle, whether the drone is at or below the ground under it."""
        ground = self.config.ground
        if ground.flat or not self._crashes:
            return np.asarray(state[2] <= self._crash_height)
        return np.asarray(state[2] <= ground.surface.height_at(state[0], state[1]))

    def _check_drone_above_ground(self, state: np.ndarray) -> None:
        if self.batch_shape or not self.config.ground.flat:
            crashed = bool(np.any(self._crashed_columns(state)))
        else:  # on a float: the one-vehicle plant's every step
            crashed = float(state[2]) <= self._crash_height
        if crashed:
            x, y = (float(np.ravel(state[i])[0]) for i in (0, 1))
            raise PlantCrash(
                f"the drone reached the ground (z <= {self.config.ground.height_at(x, y):.3f} m "
                f"under it) at t={self.time:.3f} s"
            )

    def _integrate(self, state, thrust, torque, drone_f, payload_f):
        """``substeps`` RK4 steps over one control period."""
        h = self.config.dt / self.config.substeps
        if not self.batch_shape:
            return self._integrate_vehicle(state, h, thrust, torque, drone_f, payload_f)
        for _ in range(self.config.substeps):
            state, _ = dynamics.rk4_step(
                state, h, thrust, torque, drone_f, payload_f, self.config.params
            )
        return state

    def _load_vehicle_kernel(self) -> None:
        """Load the compiled one-vehicle step now (compiled the first time on a machine).

        Then it is not the first step that waits for it.
        """
        from slung_model import compiled  # numba: a few µs a step instead of ~20 µs of Python

        self._kernel_params = compiled.params_tuple(self.config.params)
        zero = (0.0, 0.0, 0.0)
        compiled.vehicle_step(self.state, 0.0, 1, 0.0, zero, zero, zero, self._kernel_params)

    def _load_batch_kernel(self) -> None:
        """Keep the parameters and limits of the compiled taut batch step."""
        from slung_model import compiled

        c = self.config
        if not c.ground.flat:
            raise ValueError(
                "a batch that holds its failed vehicles (the tuner's) flies over flat ground "
                "only: set no ground_slope, ground_mounds or ground_grid"
            )
        self._kernel_params = compiled.params_tuple(c.params)
        self._taut_limits = (
            float(c.params.cable_length),
            self._crash_height,
            float(c.ground.payload_floor),
            SLACK_TENSION_N,
        )

    def _integrate_vehicle(self, state, h, thrust, torque, drone_f, payload_f):
        """One vehicle's control period in one compiled call (``compiled.vehicle_step``).

        The same functions as ``dynamics.rk4_step`` on floats, to the bit; the call also gives
        the drone's acceleration and the tension at the new state for ``_update_outputs``.
        """
        from slung_model import compiled

        out = compiled.vehicle_step(
            state,
            h,
            self.config.substeps,
            thrust,
            tuple(torque),
            tuple(drone_f),
            tuple(payload_f),
            self._kernel_params,
        )
        values = out.tolist()
        if not math.isfinite(sum(values)):  # the square root of a negative number: NaN here
            raise ValueError("the cable passed horizontal (non-finite state)")
        self._outputs_at_new_state = (
            out[VEHICLE_STEP["drone_acceleration"]],
            values[VEHICLE_STEP.start("tension")],
        )
        return out[VEHICLE_STEP["state"]]

    def _batch_inputs(self, throttle, drone_force, payload_force):
        u = np.asarray(throttle, dtype=float)
        drone_f = np.asarray(drone_force, dtype=float).reshape(3, -1)
        payload_f = np.asarray(payload_force, dtype=float).reshape(3, -1)
        if not (
            np.isfinite(u).all() and np.isfinite(drone_f).all() and np.isfinite(payload_f).all()
        ):
            raise ValueError("non-finite throttle or external force rejected by the plant")
        u = np.minimum(np.maximum(u, 0.0), 1.0)
        wrench = self._mix @ u
        return wrench[0], wrench[1:4], drone_f, payload_f, u

    def _single_inputs(self, throttle, drone_force, payload_force):
        """Convert the same on Python floats (numpy's per-call cost dominates 4 numbers)."""
        u, drone_f, payload_f = (
            v.tolist() if isinstance(v, np.ndarray) else [float(x) for x in v]
            for v in (throttle, drone_force, payload_force)
        )
        if len(u) != 4 or not math.isfinite(sum(u) + sum(drone_f) + sum(payload_f)):
            raise ValueError("non-finite throttle or external force rejected by the plant")
        u = [min(max(v, 0.0), 1.0) for v in u]
        thrust, tx, ty, tz = rows_times(self._mix_rows, u)
        return thrust, (tx, ty, tz), drone_f, payload_f, np.array(u)

    def _check_state(self) -> None:
        batch = bool(self.batch_shape)
        s = self.state if batch else self.state.tolist()
        if not (np.isfinite(s).all() if batch else math.isfinite(sum(s))):
            raise PlantModelError(f"non-finite plant state at t={self.time:.3f} s")
        dx, dy = s[3] - s[0], s[4] - s[1]
        below = self.config.params.cable_length**2 - dx * dx - dy * dy > 0.0
        if not (below.all() if batch else below):
            raise PlantModelError(f"payload at or above the drone at t={self.time:.3f} s")

    def _update_outputs(self, thrust, drone_force, payload_force, taut=(), inputs=None) -> None:
        """Drone acceleration, cable tension and slack flag at the current state and held input.

        The columns in ``taut`` were taut during the step: one whose cable would now push, or
        whose payload reached the ground, goes slack here.
        """
        batch = bool(self.batch_shape)
        s = self.state if batch else self.state.tolist()
        if batch:
            from slung_model import compiled

            self.drone_acceleration, tension = compiled.drone_acceleration_columns(
                self.state, thrust, drone_force, payload_force, self.config.params
            )
        elif self._outputs_at_new_state is not None:  # computed with the step
            self.drone_acceleration, tension = self._outputs_at_new_state
            self._outputs_at_new_state = None
        else:
            qdd, tension = dynamics.drone_driven_acceleration(
                s, thrust, drone_force, payload_force, self.config.params, math.sqrt
            )
            self.drone_acceleration = np.array(qdd[:3])
        self.tension = tension
        if taut:
            length = self.config.params.cable_length
            dx, dy = s[3] - s[0], s[4] - s[1]
            zp = s[2] - (np.sqrt if batch else math.sqrt)(length * length - dx * dx - dy * dy)
            leaving = (tension < SLACK_TENSION_N) | (zp < self._payload_floor(s))
            if not batch:
                going = [None] if leaving else []
            else:
                was_taut = np.zeros(self.batch_shape, dtype=bool)
                was_taut[taut] = True
                going = [int(c) for c in np.flatnonzero(leaving & was_taut & ~self.failed)]
            self._enter_slack(going, inputs)
        self._free_flight_outputs(inputs)

    def _payload_floor(self, s):
        """Return the lowest the payload's centre can be under each vehicle's payload [m]."""
        ground = self.config.ground
        if ground.flat:
            return ground.payload_floor
        if not self.batch_shape:
            return ground.payload_floor_at(s[3], s[4])
        return ground.surface.height_at(s[3], s[4]) + ground.contact_height

    def _enter_slack(self, going, inputs) -> None:
        """Take the columns ``going`` from the taut model into free flight."""
        for c in going:
            self._go_slack(c, self._inputs_of(inputs, c)[3])

    def _free_flight_outputs(self, inputs) -> None:
        """Set the slack columns' outputs from their free states; the slack flags and counts."""
        batch = bool(self.batch_shape)
        for c, free in self._free.items():
            self._free_outputs(c, free, self._inputs_of(inputs, c) if inputs else None)
        self.slack = np.zeros(self.batch_shape, dtype=bool) if batch else False
        for c in self._free:
            if batch:
                self.slack[c] = True
            else:
                self.slack = True
        self.slack_count = self.slack_count + self.slack

    def _free_outputs(self, c: int | None, free: list[float], inputs) -> None:
        """No tension; the drone's acceleration of the free flight."""
        thrust, torque, drone_f, payload_f = inputs or (0.0, (0.0, 0.0, 0.0), [0.0] * 3, [0.0] * 3)
        rates = cable.free_derivative(free, thrust, torque, drone_f, payload_f, self.config.params)
        if c is None:
            self.drone_acceleration = np.array(rates[5:8])
            self.tension = 0.0
        else:
            self.drone_acceleration[:, c] = rates[5:8]
            self.tension[c] = 0.0

    # Convenience views -------------------------------------------------------------------
    @property
    def drone_position(self) -> np.ndarray:
        """(xd, yd, zd) in map [m]."""
        return self.state[0:3]

    @property
    def drone_velocity(self) -> np.ndarray:
        """(ẋd, ẏd, żd) in map [m/s]."""
        return self.state[5:8]

    @property
    def quaternion(self) -> np.ndarray:
        """Unit quaternion (w, x, y, z), base_link → map."""
        return self.state[dynamics.QUAT_SLICE]

    @property
    def angular_velocity(self) -> np.ndarray:
        """Body rates (FLU) [rad/s]."""
        return self.state[dynamics.OMEGA_SLICE]

    def _with_free(self, taut_values: np.ndarray, rows) -> np.ndarray:
        """Return ``taut_values`` with the slack columns' values from their free states."""
        if not self._free:
            return taut_values
        values = np.array(taut_values, dtype=float)
        for c, free in self._free.items():
            picked = [f(free) if callable(f) else free[f] for f in rows]
            if c is None:
                values = np.array(picked, dtype=float) if values.ndim else np.float64(picked[0])
            else:
                values[..., c] = picked if values.ndim > 1 else picked[0]
        return values

    @property
    def payload_position(self) -> np.ndarray:
        """(xp, yp, zp) in map [m]."""
        taut = dynamics.payload_position(self.state, self.config.params)
        return self._with_free(taut, (3, 4, cable.ZP))

    @property
    def payload_velocity(self) -> np.ndarray:
        """Payload velocity in map [m/s]."""
        taut = dynamics.payload_velocity(self.state, self.config.params)
        return self._with_free(taut, (8, 9, cable.VZP))

    @property
    def swing_angle(self):
        """Angle of the drone → payload line from the downward vertical [rad]."""
        taut = dynamics.swing_angle(self.state, self.config.params)
        return self._with_free(taut, (_free_swing,))

    @property
    def energy(self):
        """Total mechanical energy [J]."""
        taut = dynamics.mechanical_energy(self.state, self.config.params)
        return self._with_free(taut, (lambda free: cable.free_energy(free, self.config.params),))


def _free_swing(free: list[float]) -> float:
    dx, dy, dz = cable.payload_relative(free)
    return math.atan2(math.hypot(dx, dy), -dz)
