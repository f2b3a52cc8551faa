"""Stateful plant: the dynamics of ``dynamics`` driven by QDrone throttles, ROS-free.

``SlungPlant`` is one vehicle (state (17,)), what the plant node flies; ``batch.BatchPlant``
steps N vehicles together (state (17, N)) for the tuner. ``PlantBase`` holds what they share:
the configuration, the clock (integer nanoseconds, so stamps never drift), the start on the
ground, the slack columns' outputs and the views. Both step with the same lines (``dynamics``'
RK4 while the cable is taut, ``cable.free_period`` while it is slack): one vehicle on Python
floats and compiled calls, the batch in one compiled call, so a batch stays equal to single
plants.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np

from slung_model import dynamics
from slung_model.actuation import QDroneActuation, clipped_throttle, rows_times
from slung_model.dynamics import SlungParams
from slung_model.layouts import VEHICLE_STEP

from . import cable, dynamics_kernels
from .cable import Ground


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


class PlantBase:
    """What one vehicle and a batch share: configuration, clock, slack cable, ground, views.

    The cable is taut (the rigid-cable model of ``slung_model.dynamics``) or slack (both
    bodies free, ``cable``); the payload rests on the ground rather than passing through it. A
    vehicle whose cable is slack keeps its free state (payload height and vertical velocity
    added) in ``_free``, keyed by its batch column (None for one vehicle; the batch moves them
    into its arrays once it has started).
    """

    def __init__(self, config: PlantConfig, state: np.ndarray, ndim: int):
        config.validate()
        self.config = config
        self.state = np.array(state, dtype=float)
        if self.state.shape[0] != dynamics.STATE_SIZE or self.state.ndim != ndim:
            shape = "(17,)" if ndim == 1 else "(17, N)"
            raise ValueError(f"state must have shape {shape}, got {self.state.shape}")
        ground = config.ground
        #: whether the drone can reach the ground (not without one, nor held fixed)
        self._crashes = ground.enabled and not config.params.fixed_drone
        #: on flat ground, the drone's z at or below which it has crashed (-inf: it cannot)
        self._crash_height = ground.height_at(0.0, 0.0) if self._crashes else -math.inf
        self._mix = config.actuation.matrix()
        self._dt_ns = int(round(config.dt * 1e9))
        self.step_count = 0
        self._free: dict[int | None, list[float]] = {}
        self._kernel_params = dynamics_kernels.params_tuple(config.params)
        self._check_state()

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

    def _store(self, state: np.ndarray, c: int | None, rows: list[float]) -> None:
        if c is None:
            state[:] = rows
        else:
            state[:, c] = rows

    def _crashed_columns(self, state: np.ndarray) -> np.ndarray:
        """Say, per vehicle, whether the drone is at or below the ground under it."""
        ground = self.config.ground
        if ground.flat or not self._crashes:
            return np.asarray(state[2] <= self._crash_height)
        return np.asarray(state[2] <= ground.surface.height_at(state[0], state[1]))

    def _check_state(self) -> None:
        """Raise ``PlantModelError`` for a non-finite state or a payload at or above the drone."""
        s = self.state
        if not np.isfinite(s).all():
            raise PlantModelError(f"non-finite plant state at t={self.time:.3f} s")
        dx, dy = s[3] - s[0], s[4] - s[1]
        if not np.all(self.config.params.cable_length**2 - dx * dx - dy * dy > 0.0):
            raise PlantModelError(f"payload at or above the drone at t={self.time:.3f} s")

    def _free_flight_outputs(self, inputs=None) -> None:
        """Set the slack columns' outputs from their free states; the slack flags and counts.

        ``inputs``: one vehicle's (thrust, torque, drone force, payload force), or None (zero).
        """
        for c, free in self._free.items():
            self._free_outputs(c, free, inputs)
        if self.batch_shape:
            self.slack = np.zeros(self.batch_shape, dtype=bool)
            self.slack[list(self._free)] = True
        else:
            self.slack = bool(self._free)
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

    def _free_states(self) -> list[tuple[int | None, list[float]]]:
        """Return (column, free state) of every slack column (None: the one vehicle)."""
        return list(self._free.items())

    def _with_free(self, taut_values: np.ndarray, rows) -> np.ndarray:
        """Return ``taut_values`` with the slack columns' values from their free states."""
        free_states = self._free_states()
        if not free_states:
            return taut_values
        values = np.array(taut_values, dtype=float)
        for c, free in free_states:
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
        return self._with_free(taut, (cable.free_swing,))

    @property
    def energy(self):
        """Total mechanical energy [J]."""
        taut = dynamics.mechanical_energy(self.state, self.config.params)
        return self._with_free(taut, (lambda free: cable.free_energy(free, self.config.params),))


class SlungPlant(PlantBase):
    """One drone + payload integrated with RK4; thrust and torques from throttles (eq. 6.38).

    The taut period is one compiled call (``dynamics_kernels.vehicle_step``: the same functions
    as ``dynamics.rk4_step`` on floats, to the bit); a slack cable flies ``cable``'s free model.
    The drone reaching the ground raises ``PlantCrash``.
    """

    failed = False  # one vehicle raises instead (``BatchPlant`` holds its failed columns)

    def __init__(self, config: PlantConfig, state: np.ndarray):
        """Start the plant at ``state`` (17,)."""
        super().__init__(config, state, ndim=1)
        self._mix_rows = self._mix.tolist()
        self.throttle = np.zeros(4)
        self.slack, self.slack_count = False, 0
        # (drone acceleration, tension) at the state the last compiled step reached
        self._outputs_at_new_state: tuple[np.ndarray, float] | None = None
        zero = (0.0, 0.0, 0.0)  # compile (or load) the kernel now, not at the first step
        dynamics_kernels.vehicle_step(
            self.state, 0.0, 1, 0.0, zero, zero, zero, self._kernel_params
        )
        self._start_on_the_ground()
        self._update_outputs(0.0, zero, zero)

    def step(self, throttle, drone_force=(0.0, 0.0, 0.0), payload_force=(0.0, 0.0, 0.0)) -> None:
        """Advance one control period with throttles u1..u4 (held), external forces in map [N].

        Throttles must be finite; they are clipped to the physical range [0, 1].
        Raises ``ValueError`` for non-finite inputs (the state is left untouched),
        ``PlantModelError`` when the model leaves its domain and ``PlantCrash`` when the drone
        reaches the ground.
        """
        inputs = self._inputs(throttle, drone_force, payload_force)
        thrust, torque, drone_f, payload_f, u = inputs
        taut = None not in self._free
        if taut:
            state = self._integrate_taut(self.state, thrust, torque, drone_f, payload_f)
        else:
            state = self.state.copy()
            self._step_free(state, self._inputs_of(inputs))
        self._check_drone_above_ground(state)  # before committing: the last state is kept
        self.state = state
        self.throttle = u
        self.step_count += 1
        self._check_state()
        self._update_outputs(thrust, drone_f, payload_f, taut, inputs)

    def _inputs_of(self, inputs):
        """Return (thrust, torque, drone force, payload force) of ``_inputs``' tuple as floats."""
        thrust, torque, drone_f, payload_f, _ = inputs
        return thrust, tuple(torque), list(drone_f), list(payload_f)

    def _step_free(self, state: np.ndarray, inputs) -> None:
        """One control period of the slack cable (``cable.free_period``); taut again at a jerk."""
        thrust, torque, drone_f, payload_f = inputs
        config = self.config
        s, taut = cable.free_period(
            self._free[None],
            config.dt / config.substeps,
            config.substeps,
            thrust,
            torque,
            drone_f,
            payload_f,
            config.params,
            config.ground,
            config.ground.restitution,
        )
        if taut:
            del self._free[None]
        else:
            self._free[None] = s
        state[:] = cable.taut_state(s)

    def _go_slack(self, payload_force) -> None:
        """Let the cable go slack (it would push, or the payload reached the ground)."""
        params, ground = self.config.params, self.config.ground
        free = cable.free_state(self.state.tolist(), params)
        cable.rest_on_ground(free, ground, self.config.dt, payload_force, params)
        self._free[None] = free

    def _inputs(self, throttle, drone_force, payload_force):
        """Return thrust, torques, forces and clipped throttles on Python floats."""
        u, drone_f, payload_f = (
            v.tolist() if isinstance(v, np.ndarray) else [float(x) for x in v]
            for v in (throttle, drone_force, payload_force)
        )
        if len(u) != 4 or not math.isfinite(sum(u) + sum(drone_f) + sum(payload_f)):
            raise ValueError("non-finite throttle or external force rejected by the plant")
        u = [clipped_throttle(v) for v in u]
        thrust, tx, ty, tz = rows_times(self._mix_rows, u)
        return thrust, (tx, ty, tz), drone_f, payload_f, np.array(u)

    def _integrate_taut(self, state, thrust, torque, drone_f, payload_f) -> np.ndarray:
        """``substeps`` RK4 steps of the rigid-cable model in one compiled call.

        The call also gives the drone's acceleration and the tension at the new state for
        ``_update_outputs``.
        """
        c = self.config
        out = dynamics_kernels.vehicle_step(
            state,
            c.dt / c.substeps,
            c.substeps,
            thrust,
            tuple(torque),
            tuple(drone_f),
            tuple(payload_f),
            self._kernel_params,
        )
        values = out.tolist()
        if not math.isfinite(sum(values)):  # the square root of a negative number: NaN here
            raise PlantModelError(
                f"rigid-cable model left its domain at t={self.time:.3f} s: the cable passed "
                "horizontal (non-finite state)"
            )
        self._outputs_at_new_state = (
            out[VEHICLE_STEP["drone_acceleration"]],
            values[VEHICLE_STEP.start("tension")],
        )
        return out[VEHICLE_STEP["state"]]

    def _check_state(self) -> None:
        """``PlantBase._check_state`` on Python floats (numpy's per-call cost, every step)."""
        s = self.state.tolist()
        if not math.isfinite(sum(s)):
            raise PlantModelError(f"non-finite plant state at t={self.time:.3f} s")
        dx, dy = s[3] - s[0], s[4] - s[1]
        if not self.config.params.cable_length**2 - dx * dx - dy * dy > 0.0:
            raise PlantModelError(f"payload at or above the drone at t={self.time:.3f} s")

    def _check_drone_above_ground(self, state: np.ndarray) -> None:
        if self.config.ground.flat:
            crashed = float(state[2]) <= self._crash_height
        else:
            crashed = bool(self._crashed_columns(state))
        if crashed:
            x, y = float(state[0]), float(state[1])
            raise PlantCrash(
                f"the drone reached the ground (z <= {self.config.ground.height_at(x, y):.3f} m "
                f"under it) at t={self.time:.3f} s"
            )

    def _update_outputs(self, thrust, drone_force, payload_force, taut=False, inputs=None) -> None:
        """Drone acceleration, cable tension and slack flag at the current state and held input.

        A cable that was taut during the step and would now push, or whose payload reached the
        ground, goes slack here.
        """
        s = self.state.tolist()
        if self._outputs_at_new_state is not None:  # computed with the step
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
            zp = s[2] - dynamics.cable_height(s[3] - s[0], s[4] - s[1], length, math.sqrt)
            floor = self.config.ground.payload_floor_at(s[3], s[4])
            if cable.goes_slack(tension, zp, floor):
                self._go_slack(payload_force)
        self._free_flight_outputs(self._inputs_of(inputs) if inputs else None)
