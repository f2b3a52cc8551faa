"""N vehicles stepped together for the tuner's swarm: plant, IMU and simulation, ROS-free.

A batch is N independent vehicles (state (17, N), throttles (4, N)) that share the sensor-noise
and gust draws (common random numbers). It is kept apart from the one-vehicle classes the
nodes fly (as RotorPy keeps its batched simulator apart): ``BatchPlant`` runs every column's
control period, taut or slack, in one compiled call (``compiled.batch_step``: the one-vehicle
plant's lines, compiled) and holds a column that leaves the model's domain as failed instead of
stopping the swarm. ``BatchImu`` reads every column with the compiled twin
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
    last valid state. A slack column's free state (``cable.FREE_SIZE`` rows) is kept in
    ``free_rows``. The batch flies over flat ground only.
    """

    def __init__(self, config: PlantConfig, state: np.ndarray):
        """Start the batch at ``state`` (17, N)."""
        super().__init__(config, state, ndim=2)
        ground = config.ground
        if not ground.flat:
            raise ValueError(
                "a batch (the tuner's) flies over flat ground only: set no ground_slope, "
                "ground_mounds or ground_grid"
            )
        n = self.batch_shape[0]
        self.failed = np.zeros(n, dtype=bool)
        self.throttle = np.zeros((4, n))
        self.slack = np.zeros(n, dtype=bool)
        self.slack_count = np.zeros(n, dtype=np.int64)
        self.free_rows = np.zeros((cable.FREE_SIZE, n))
        #: ``compiled.batch_step``'s inputs: RK4 step, substeps, period, parameters, limits
        #: (cable length, the drone's crash height, the payload's floor), ground, restitution
        self._inputs = (
            config.dt / config.substeps,
            config.substeps,
            config.dt,
            self._kernel_params,
            (float(config.params.cable_length), self._crash_height, ground.payload_floor),
            (ground.payload_floor, float(ground.friction)),
            float(ground.restitution),
        )
        self._taut_views: tuple[np.ndarray, ...] | None = None  # ``free_payload_views``
        self._start_on_the_ground()
        zero = np.zeros((3, 1))
        self.drone_acceleration, self.tension = dynamics_kernels.drone_acceleration_columns(
            self.state, np.zeros(n), zero, zero, config.params
        )
        self._free_flight_outputs(None)  # the columns that start on the ground fly slack
        for c, free in self._free.items():
            self.free_rows[:, c] = free
        self._free.clear()  # from here on, ``free_rows`` and ``slack`` hold them

    def step(self, throttle, drone_force=(0.0, 0.0, 0.0), payload_force=(0.0, 0.0, 0.0)) -> None:
        """Advance one control period with throttles (4, N) held, external forces in map [N].

        Forces are (3,) or (3, 1) for every vehicle, or (3, N). Raises ``ValueError`` for
        non-finite inputs (no state is touched). Every column, taut or slack, advances in one
        compiled call (``compiled.batch_step``) with the one-vehicle plant's lines.
        """
        state = (self.free_rows, self.slack, self.failed, self.slack_count)
        result = compiled.batch_step(
            self.state, throttle, self._mix, drone_force, payload_force, self._inputs, state
        )
        if result is None:
            raise ValueError("non-finite throttle or external force rejected by the plant")
        self.state, _, self.throttle, self.drone_acceleration, self.tension = result
        self.step_count += 1

    def free_payload_views(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return which columns fly slack, and their payload positions (3, N) and swing (N,).

        The taut columns get zeros here (their views follow from the state); the objective's
        kernel reads only the slack ones, without ``payload_position``'s numpy.
        """
        n = self.batch_shape[0]
        free_states = self._free_states()
        if not free_states:  # every cable taut: the same all-false views each step
            if self._taut_views is None:
                self._taut_views = (np.zeros(n, dtype=bool), np.zeros((3, n)), np.zeros(n))
            return self._taut_views
        positions, swing = np.zeros((3, n)), np.zeros(n)
        for k, free in free_states:
            positions[:, k] = (free[3], free[4], free[cable.ZP])
            swing[k] = cable.free_swing(free)
        return self.slack.copy(), positions, swing

    def _free_states(self) -> list[tuple[int, list[float]]]:
        """Return (column, free state) of every slack column, from ``free_rows``."""
        return [(int(c), self.free_rows[:, c].tolist()) for c in np.flatnonzero(self.slack)]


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
