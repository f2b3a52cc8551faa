"""The tuner's cost of a flight is the graph's: the same gains through ``slung run`` and the tuner.

The tuner scores a particle on the ROS-free closed loop (``slung_tuning``); a run flies the node
graph and its summary computes eq. 6.46 from the recorded states. Recorded at the control rate
(``plant.state_rate=1000``), the two must agree to 1e-6 relative, with the loop's rules (the
pose timeout) and the sensors' delays applying in both, on the tuner's single-vehicle path and
on its compiled batch.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from slung_bringup.core.scenario import load_scenario
from slung_cli.main import main as slung
from slung_cli.testing import SHORT_STEP, WITHOUT_SENSING, run_arguments
from slung_control.core.gains import DEFAULT_GAINS
from slung_experiments.compare_graph import condition_settings
from slung_experiments.tune import load_bounds, tuning_problem

#: gains off the defaults, so that the flight is the tuner's particle and not the start point
SCALED = {"x_kp": 1.2, "y_kd": 0.9, "z_ki": 1.1, "roll_kp": 1.05}


def particle(mode: str) -> tuple[list[str], np.ndarray]:
    """Return the tuner's gain names of ``mode`` and a particle: the defaults, some scaled."""
    names, _, _ = load_bounds(mode)
    start = DEFAULT_GAINS[mode].to_flat()
    return names, np.array([start[n] * SCALED.get(n, 1.0) for n in names])


def condition_sets(condition: str) -> list[str]:
    """``--set`` of a flight's condition."""
    if condition == "delay_10ms":  # the compare's: poses 20 ms old on arrival
        return condition_settings(condition, load_scenario("thesis_step", SHORT_STEP), None)
    if condition == "pose_timeout":  # poses 10-20 ms old, a 15 ms timeout: every other step fails
        return ["controller.pose_timeout=0.015"]
    return []


@pytest.mark.parametrize(
    ("mode", "condition", "settles"),
    [("fo", "nominal", True), ("smc", "delay_10ms", True), ("io", "pose_timeout", False)],
)
def test_the_same_gains_cost_the_same_through_the_graph_and_the_tuner(
    tmp_path, mode, condition, settles
):
    names, position = particle(mode)
    gains = [f"controller.{n}={v!r}" for n, v in zip(names, position.tolist())]
    settings = [*SHORT_STEP, "duration=7", f"controller.mode={mode}", *condition_sets(condition)]
    run = [*settings, "plant.state_rate=1000", *gains]
    assert slung(run_arguments("thesis_step", tmp_path, *WITHOUT_SENSING, settings=run)) == 0
    graph = json.loads((tmp_path / "summary.json").read_text())["objective"]
    assert graph["sample_rate_hz"] == pytest.approx(1000.0)
    problem = tuning_problem(load_scenario("thesis_step", settings), mode)
    one = problem.evaluate_one(names, position)
    batch = problem.evaluate(names, position[None, :])[0]
    assert graph["cost"] == pytest.approx(one, rel=1e-6)
    assert batch == pytest.approx(one, rel=1e-9)
    # and term by term: the settling times (settled ones among them) and the attitude sums
    _, objective = problem.simulate(dict(zip(names, position.tolist())))
    settling = [
        None if np.isnan(v) else pytest.approx(v, abs=1e-9) for v in objective.settling_times()
    ]
    assert graph["settling_time_s"] == settling
    assert any(v is not None for v in settling) == settles
    assert graph["attitude_sse"] == pytest.approx(objective.attitude_sse.tolist(), rel=1e-6)


def test_the_pose_rule_changes_the_cost():
    # the rule is live in the tuner's loop: failing safe every other step costs otherwise
    settings = [*SHORT_STEP, "controller.mode=io"]
    names, position = particle("io")
    costs = [
        tuning_problem(load_scenario("thesis_step", settings + extra), "io").evaluate_one(
            names, position
        )
        for extra in ([], ["controller.pose_timeout=0.015"])
    ]
    assert costs[0] != pytest.approx(costs[1], rel=1e-3)
