"""N vehicles stepped together for the tuner's swarm: plant, IMU and simulation, ROS-free.

A batch is N independent vehicles (state (17, N), throttles (4, N)) that share the sensor-noise
and gust draws (common random numbers). It is kept apart from the one-vehicle classes the
nodes fly (as RotorPy keeps its batched simulator apart): ``BatchPlant`` runs the taut columns'
control period in one compiled call (``compiled.taut_batch_step``) and holds a column that
leaves the model's domain as failed instead of stopping the swarm; its slack columns fly with
the one-vehicle code of ``PlantBase``. ``BatchImu`` reads every column with the compiled twin
of ``sensors.imu_reading``. A column equals the one-vehicle plant to round-off (the tests hold
them to 1e-12).
"""

from __future__ import annotations

import numpy as np

from . import cable, compiled, dynamics_kernels
from .plant import PlantBase, PlantConfig
from .sensors import Imu, ImuSample
from .simulation import VehicleSimulation


class BatchPlant(PlantBase):
    """N drone + payload vehicles; a vehicle that leaves the model's domain is held as failed.

    ``failed`` (N,) flags the held vehicles (the tuner's unstable particles): each stays at its
    last valid state. The batch flies over flat ground only.
    """

    def __init__(self, config: PlantConfig, state: np.ndarray):
        """Start the batch at ``state`` (17, N)."""
        super().__init__(config, state, ndim=2)
        if not config.ground.flat:
            raise ValueError(
                "a batch (the tuner's) flies over flat ground only: set no ground_slope, "
                "ground_mounds or ground_grid"
            )
        n = self.batch_shape[0]
        self.failed = np.zeros(n, dtype=bool)
        self.throttle = np.zeros((4, n))
        self.slack = np.zeros(n, dtype=bool)
        self.slack_count = np.zeros(n, dtype=int)
        #: cable length, the drone's crash height, the payload's floor (the kernel's limits)
        self._limits = (
            float(config.params.cable_length),
            self._crash_height,
            float(config.ground.payload_floor),
        )
        self._taut_views: tuple[np.ndarray, ...] | None = None  # ``free_payload_views``
        self._start_on_the_ground()
        zero = np.zeros((3, 1))
        self.drone_acceleration, self.tension = dynamics_kernels.drone_acceleration_columns(
            self.state, np.zeros(n), zero, zero, config.params
        )
        self._free_flight_outputs(None)

    def step(self, throttle, drone_force=(0.0, 0.0, 0.0), payload_force=(0.0, 0.0, 0.0)) -> None:
        """Advance one control period with throttles (4, N) held, external forces in map [N].

        Forces are (3,) or (3, 1) for every vehicle, or (3, N). Raises ``ValueError`` for
        non-finite inputs (no state is touched). The taut columns' period runs as the
        one-vehicle plant's lines (mixing, RK4, the domain checks that hold a column as failed,
        the outputs at the new state) and reports those whose cable goes slack; the slack
        columns fly and leave with the one-vehicle code.
        """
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
            self._limits,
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
        thrust, _, drone_f, payload_f = self._inputs_of(inputs, k)
        acceleration, tension = dynamics_kernels.drone_acceleration_columns(
            state[:, k : k + 1], thrust, drone_f, payload_f, self.config.params
        )
        return acceleration[:, 0], float(tension[0])

    def _hold_failed_free_columns(self, previous, state, free: list[int]) -> None:
        """Hold the slack columns among ``free`` that left the model's domain (as the kernel)."""
        length, crash_height = self._limits[:2]
        for k in free:
            if compiled.column_left_domain(state[:, k], length, crash_height):
                state[:, k] = previous[:, k]
                self._free.pop(k, None)
                self.failed[k] = True

    def free_payload_views(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return which columns fly slack, and their payload positions (3, N) and swing (N,).

        The taut columns get zeros here (their views follow from the state); the objective's
        kernel reads only the slack ones, without ``payload_position``'s numpy.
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
            swing[k] = cable.free_swing(free)
        return slack, positions, swing


class BatchImu(Imu):
    """``Imu`` of a batch: every column read with the compiled ``sensors.imu_reading``."""

    def sample(self, time_ns, orientation, angular_velocity, acceleration_world) -> ImuSample:
        """Return the columns' readings (rows (4, N), (3, N), (3, N)), one noise draw for all."""
        scales = (self.orientation_noise, self.gyro_noise, self.accel_noise)
        rows = compiled.imu_columns(
            orientation, angular_velocity, acceleration_world, self._draw(), self.gravity, scales
        )
        return ImuSample(time_ns, rows[0:4], rows[4:7], rows[7:10])


class BatchSimulation(VehicleSimulation):
    """``VehicleSimulation`` of a batch: a ``BatchPlant`` with a shared motion capture and IMU."""

    plant_type = BatchPlant
    imu_type = BatchImu
