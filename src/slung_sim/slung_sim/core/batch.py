"""N plants stepped together for the tuner's swarm, ROS-free.

A batch is N independent vehicles (state (17, N), throttles (4, N)). It is kept apart from the
one-vehicle plant the nodes fly (as RotorPy keeps its batched simulator apart): ``BatchPlant``
runs every column's control period, taut or slack, in one compiled call
(``plant_kernels.batch_step``: the one-vehicle plant's lines, compiled) and holds a column that
leaves the model's domain as failed instead of stopping the swarm. The tuner's compiled closed
loop (``slung_tuning.batch_loop``) starts from it and steps its columns with the same compiled
period (``plant_kernels.batch_period``). A column equals the one-vehicle plant to round-off (the
tests hold them to 1e-12).
"""

from __future__ import annotations

import numpy as np

from . import cable, dynamics_kernels, plant_kernels
from .plant import PlantBase, PlantConfig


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
        #: ``plant_kernels.batch_step``'s inputs
        self._inputs = plant_kernels.PlantInputs(
            step=config.dt / config.substeps,
            substeps=config.substeps,
            period=config.dt,
            params=self._kernel_params,
            limits=plant_kernels.DomainLimits(
                float(config.params.cable_length), self._crash_height, ground.payload_floor
            ),
            ground=plant_kernels.FlatGround(ground.payload_floor, float(ground.friction)),
            restitution=float(ground.restitution),
        )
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
        compiled call (``plant_kernels.batch_step``) with the one-vehicle plant's lines.
        """
        result = plant_kernels.batch_step(
            self.state,
            throttle,
            self._mix,
            drone_force,
            payload_force,
            self._inputs,
            self.slack_state,
        )
        if result is None:
            raise ValueError("non-finite throttle or external force rejected by the plant")
        self.state, self.throttle = result.state, result.clipped
        self.drone_acceleration, self.tension = result.acceleration, result.tension
        self.step_count += 1

    @property
    def slack_state(self) -> plant_kernels.SlackState:
        """The columns' free states, slack, failed and slack-step counts (views, updated)."""
        return plant_kernels.SlackState(self.free_rows, self.slack, self.failed, self.slack_count)

    def kernel_arrays(
        self,
    ) -> tuple[np.ndarray, plant_kernels.PlantInputs, plant_kernels.SlackState]:
        """Return the mixing matrix, ``plant_kernels.batch_step``'s inputs, the slack state.

        For a compiled loop that steps the columns itself (``plant_kernels.batch_period``),
        which updates the slack state in place.
        """
        return self._mix, self._inputs, self.slack_state

    def _free_states(self) -> list[tuple[int, list[float]]]:
        """Return (column, free state) of every slack column, from ``free_rows``."""
        return [(int(c), self.free_rows[:, c].tolist()) for c in np.flatnonzero(self.slack)]
