"""Test helpers (ROS-free): the thesis_step closed loop as a ``TuningProblem`` without bringup."""

from __future__ import annotations

from slung_control.core.controller import ControllerConfig
from slung_control.core.gains import DEFAULT_GAINS
from slung_control.core.trajectory import StepTrajectory, Waypoint
from slung_model import dynamics
from slung_sim.core.plant import PlantConfig
from slung_sim.core.simulation import SensorConfig

from .objective import step_targets
from .tuning import TuningProblem


def thesis_step_problem(
    mode: str = "io",
    duration: float = 30.0,
    step_time: float = 5.0,
    seed: int = 0,
    step: float = 1.0,
) -> TuningProblem:
    """Return thesis_step (docs/thesis-reference.md): default plant, sensors and gains."""
    trajectory = StepTrajectory(
        [Waypoint(0.0, 0.0, 0.0, 1.3), Waypoint(step_time, step, step, 1.3)]
    )
    state = dynamics.initial_state((0.0, 0.0, 1.1))
    plant = PlantConfig()
    return TuningProblem(
        plant,
        state,
        SensorConfig(seed=seed),
        trajectory,
        duration,
        ControllerConfig(mode=mode, gains=DEFAULT_GAINS[mode]),
        step_targets(trajectory, state, plant.params),
    )
