"""The swarm's compiled closed loop (``batch_loop``): every column flies as the one-vehicle loop.

The reference is ``ClosedLoop`` on Python floats, the path the nodes' core objects take. Each
column must end in the same state with the same eq. 6.46 accumulators, through the branches a
swarm meets: fractional orders across integer boundaries (other section counts per column),
the feedback delay and the pose timeout (failsafe steps, priming after them), saturation and
conditional integration, slack cables, gusts and a particle that diverges.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pytest

from slung_control.core.gains import DEFAULT_GAINS
from slung_model import dynamics
from slung_sim.core.plant import PlantModelError
from slung_sim.core.wind import WindConfig
from slung_tuning.batch_loop import fly_swarm
from slung_tuning.objective import FAILED_COST, StepObjective
from slung_tuning.testing import thesis_step_problem


def start_vector(mode):
    names = DEFAULT_GAINS[mode].tunable_names(mode)
    flat = DEFAULT_GAINS[mode].to_flat()
    return names, np.array([flat[n] for n in names])


@dataclass
class Branches:
    """What the one-vehicle loop went through (so a test knows its branches were flown)."""

    failsafe: int = 0
    anti_windup: int = 0
    saturated: int = 0
    slack: int = 0

    def observe(self, loop, command, throttle) -> None:
        self.failsafe += bool(command.failsafe)
        self.anti_windup += bool(command.anti_windup)
        self.saturated += bool(command.saturated)
        self.slack += bool(loop.sim.plant.slack)


def fly_one(problem, names, row):
    """Fly the one-vehicle loop: its objective, plant (None if it failed) and branches."""
    objective, branches = StepObjective(problem.targets, problem.duration), Branches()
    loop = problem.loop({n: float(v) for n, v in zip(names, row)})
    try:
        loop.run(problem.duration, [objective, branches])
    except PlantModelError:
        return objective, None, branches
    return objective, loop.sim.plant, branches


def fly_both(problem, names, particles):
    """Fly the swarm compiled and every particle alone; check each column against its run."""
    flat = {n: particles[:, j].copy() for j, n in enumerate(names)}
    swarm, plant = fly_swarm(problem, problem.config_for(flat), len(particles))
    runs = [fly_one(problem, names, row) for row in particles]
    for i, (objective, single, _) in enumerate(runs):
        assert bool(plant.failed[i]) == (single is None)
        if single is None:
            continue
        np.testing.assert_allclose(plant.state[:, i], single.state, rtol=0, atol=1e-9)
        np.testing.assert_allclose(swarm.attitude_sse[:, i], objective.attitude_sse, rtol=1e-9)
        np.testing.assert_allclose(swarm.max_swing[i], objective.max_swing, rtol=1e-9)
        np.testing.assert_array_equal(swarm.last_outside[:, i], objective.last_outside)
        np.testing.assert_array_equal(swarm.outside_now[:, i], objective.outside_now)
    costs = swarm.cost(plant.failed)
    wanted = [objective.cost(single is None) for objective, single, _ in runs]
    np.testing.assert_allclose(costs, wanted, rtol=1e-9)
    return plant, runs


@pytest.mark.parametrize("mode", ["io", "fo", "smc"])
def test_each_column_flies_as_the_one_vehicle_loop(mode):
    problem = thesis_step_problem(mode, duration=2.0, step_time=0.5)
    names, start = start_vector(mode)
    particles = start * np.random.default_rng(5).uniform(0.8, 1.2, (3, len(names)))
    if mode == "fo":  # orders across integer boundaries: different section counts per column
        particles[1, names.index("x_xi")] = 1.3
        particles[2, names.index("z_zeta")] = 0.45
    plant, runs = fly_both(problem, names, particles)
    for _, single, _ in runs:
        moved = single.state[:2] - problem.initial_state[:2]
        assert np.abs(moved).max() > 0.05  # the vehicle really flew its step


@pytest.mark.parametrize("mode", ["fo", "smc"])
def test_the_delay_and_the_pose_timeout_fail_safe_in_the_same_steps(mode):
    """13 ms of motion-capture delay and a pose timeout shorter than the poses' age at times."""
    problem = thesis_step_problem(mode, duration=1.5, step_time=0.5)
    problem = replace(
        problem,
        sensors=replace(problem.sensors, mocap_delay=0.013),
        controller=replace(problem.controller, pose_timeout=0.017),
    )
    names, start = start_vector(mode)
    particles = start * np.random.default_rng(8).uniform(0.9, 1.1, (2, len(names)))
    _, runs = fly_both(problem, names, particles)
    steps = round(problem.duration / problem.plant.dt)
    assert 0.2 * steps < runs[0][2].failsafe < 0.8 * steps  # many steps of each kind


def test_saturation_and_conditional_integration_match():
    problem = thesis_step_problem("io", duration=2.0, step_time=0.3)
    limited = replace(problem.controller, force_limit_xy=0.8, integral_band=0.4)
    problem = replace(problem, controller=limited)
    names, start = start_vector("io")
    particles = start * np.random.default_rng(3).uniform(0.9, 1.3, (2, len(names)))
    _, runs = fly_both(problem, names, particles)
    branches = runs[0][2]
    assert branches.anti_windup > 50 and branches.saturated > 50


def test_a_payload_on_the_ground_lifts_off_through_a_slack_cable():
    """The drone starts 0.6 m up (the cable's 1 m): slack, then taut with a jerk."""
    problem = thesis_step_problem("fo", duration=2.0, step_time=0.5)
    problem = replace(problem, initial_state=dynamics.initial_state((0.0, 0.0, 0.6)))
    names, start = start_vector("fo")
    particles = start * np.random.default_rng(4).uniform(0.9, 1.1, (2, len(names)))
    plant, runs = fly_both(problem, names, particles)
    assert runs[0][2].slack > 10 and plant.slack_count[0] == runs[0][2].slack
    assert not plant.slack.any()  # lifted: taut at the end


def test_gusts_and_drag_on_every_column():
    gusts = WindConfig(
        mean=(1.5, -0.5, 0.0),
        sigma_horizontal=0.8,
        sigma_vertical=0.3,
        drone_drag=0.2,
        payload_drag_area=0.02,
        seed=3,
    )
    problem = replace(thesis_step_problem("io", duration=1.5, step_time=0.5), wind=gusts)
    names, start = start_vector("io")
    particles = start * np.random.default_rng(6).uniform(0.8, 1.2, (3, len(names)))
    plant, _ = fly_both(problem, names, particles)
    calm, _ = fly_both(replace(problem, wind=None), names, particles)
    assert np.abs(plant.state[:2] - calm.state[:2]).max() > 0.01  # the gusts pushed


def test_a_diverging_particle_fails_alone():
    problem = thesis_step_problem("io", duration=3.0, step_time=0.5)
    names, start = start_vector("io")
    particles = np.stack([start, start.copy()])
    particles[1, names.index("roll_kp")] = -5.0  # positive attitude feedback: it tumbles
    particles[1, names.index("pitch_kp")] = -5.0
    plant, _ = fly_both(problem, names, particles)
    assert plant.failed.tolist() == [False, True]
    costs = problem.evaluate(names, particles)
    assert costs[1] == FAILED_COST and costs[0] < 100.0


def test_only_the_batched_laws_fly_as_a_swarm():
    problem = thesis_step_problem("lqi", duration=0.1, step_time=0.05)
    with pytest.raises(ValueError, match="one vehicle at a time"):
        fly_swarm(problem, problem.controller, 2)


def test_the_kernels_sources_are_found_from_their_names_not_a_list():
    """Every module the swarm loop compiles or inlines, as once listed by hand, is reached."""
    from slung_sim.core.dynamics_kernels import kernel_sources
    from slung_tuning import batch_loop

    found = {m.__name__ for m in kernel_sources(batch_loop)}
    listed_by_hand = {
        "slung_tuning.batch_loop",
        "slung_control.core.fractional",
        "slung_control.core.controller",
        "slung_control.core.law",
        "slung_control.core.mixer",
        "slung_control.core.smc",
        "slung_model.actuation",
        "slung_model.dynamics",
        "slung_model.rotations",
        "slung_sim.core.cable",
        "slung_sim.core.sensors",
        "slung_sim.core.wind",
        "slung_sim.core.dynamics_kernels",
        "slung_sim.core.plant_kernels",
        "slung_tuning.objective_kernels",
        "slung_tuning.objective",
    }
    assert listed_by_hand <= found
    assert all(name.startswith("slung_") for name in found)  # numpy, numba: their own caches
