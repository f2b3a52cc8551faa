"""The PSO problem of thesis §6.2.2: a whole swarm flown as one batched closed loop, ROS-free.

A particle is a vector of flat gain names (``GainSet.tunable_names``: 15 IO, 24 FO; 20 SMC). The
swarm is one ``ClosedLoop`` over a batch of N vehicles: the same plant, operators, controllers and
mixer the nodes run, with one column per particle (no per-particle Python loop). ``evaluate_one``
flies one particle on the single-vehicle float path (the nodes' path); the two agree to round-off.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from slung_control.core.controller import ControllerConfig, make_controller
from slung_control.core.gains import from_flat
from slung_control.core.mixer import Mixer
from slung_control.core.trajectory import StepTrajectory
from slung_sim.core.batch import BatchSimulation
from slung_sim.core.plant import PlantConfig, PlantModelError
from slung_sim.core.simulation import SensorConfig, VehicleSimulation
from slung_sim.core.wind import WindConfig

from .batch_control import make_batch_controller
from .closed_loop import ClosedLoop, LoopRecord
from .compiled import BatchStepObjective
from .objective import StepObjective, StepTargets

#: Modes whose law runs on one vehicle only (its gains are matrices from a Riccati equation).
SCALAR_MODES = ("lqi",)


@dataclass(frozen=True)
class TuningProblem:
    """A scenario to fly, the controller to tune and the objective's step targets."""

    plant: PlantConfig
    initial_state: np.ndarray
    sensors: SensorConfig
    trajectory: StepTrajectory
    duration: float
    controller: ControllerConfig
    targets: StepTargets
    feedback_delay_steps: int = 0
    wind: WindConfig | None = None

    def config_for(self, flat: dict[str, Any]) -> ControllerConfig:
        """Return the controller configuration with ``flat`` gains (floats, arrays for a swarm)."""
        return replace(self.controller, gains=from_flat(self.controller.gains, flat))

    def with_controller(self, controller: ControllerConfig) -> "TuningProblem":
        """Return the same scenario flown by another controller."""
        return replace(self, controller=controller)

    def loop(self, flat: dict[str, Any], batch: int | None = None) -> ClosedLoop:
        """Return a closed loop with ``flat`` gains; ``batch`` columns (a swarm) or None (one)."""
        state = (
            self.initial_state
            if batch is None
            else np.repeat(self.initial_state[:, None], batch, axis=1)
        )
        simulation = VehicleSimulation if batch is None else BatchSimulation
        sim = simulation(self.plant, state, self.sensors, wind=self.wind)
        config = self.config_for(flat)
        controller = make_controller(config) if batch is None else make_batch_controller(config)
        return ClosedLoop(
            sim,
            controller,
            Mixer(self.plant.actuation),
            self.trajectory,
            self.feedback_delay_steps,
        )

    def evaluate(self, names: list[str], positions: np.ndarray) -> np.ndarray:
        """Eq. 6.46 for every row of ``positions`` (N, len(names)), as one batched simulation."""
        positions = np.atleast_2d(np.asarray(positions, dtype=float))
        if self.controller.mode in SCALAR_MODES:  # no batch path: one vehicle at a time
            return np.array([self.evaluate_one(names, row) for row in positions])
        flat = {name: positions[:, j].copy() for j, name in enumerate(names)}
        loop = self.loop(flat, batch=len(positions))
        objective = BatchStepObjective(self.targets, self.duration)
        loop.run(self.duration, [objective])
        return np.asarray(objective.cost(loop.sim.plant.failed), dtype=float)

    def evaluate_one(self, names: list[str], position: np.ndarray) -> float:
        """Eq. 6.46 for one particle on the single-vehicle float path."""
        flat = {name: float(v) for name, v in zip(names, position)}
        objective = StepObjective(self.targets, self.duration)
        try:
            self.loop(flat).run(self.duration, [objective])
        except (PlantModelError, ValueError):
            return float(objective.cost(True))
        return float(objective.cost())

    def simulate(
        self, flat: dict[str, float] | None = None, record_every: int = 10
    ) -> tuple[LoopRecord, StepObjective]:
        """One vehicle flown for the whole duration; its record and objective (for reports)."""
        record, objective = (
            LoopRecord(every=record_every),
            StepObjective(self.targets, self.duration),
        )
        self.loop(flat or {}).run(self.duration, [record, objective])
        return record, objective
