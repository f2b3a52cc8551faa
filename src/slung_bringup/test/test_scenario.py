"""Scenario files and overrides: one name per physical quantity, seeds, clear errors."""

from __future__ import annotations

import pytest

from slung_bringup.core.scenario import (
    ScenarioError,
    load_scenario,
    parse_override,
    scenario_from_dict,
)

BASE = {
    "name": "t",
    "duration": 2.0,
    "nodes": {
        "plant": {"cable_length": 1.0},
        "controller": {"mode": "io"},
        "mixer": {},
        "trajectory": {},
    },
}


def test_thesis_step_is_installed_and_reads_as_designed():
    s = load_scenario("thesis_step")
    assert s.duration == 30.0 and s.step_time == 5.0
    assert s.nodes["trajectory"]["waypoints"] == [0.0, 0.0, 0.0, 1.3, 5.0, 1.0, 1.0, 1.3]
    assert s.node_parameters("plant")["initial_drone_position"] == [0.0, 0.0, 1.1]


def test_plant_quantities_reach_the_other_nodes_unless_they_set_their_own():
    s = scenario_from_dict(BASE, ["plant.cable_length=1.5"])
    assert s.node_parameters("controller")["cable_length"] == 1.5
    s = scenario_from_dict(BASE, ["plant.cable_length=1.5", "controller.cable_length=1.2"])
    assert s.node_parameters("controller")["cable_length"] == 1.2  # a deliberately wrong model
    s = scenario_from_dict(BASE, ["cable_length=2.0"])
    assert s.node_parameters("plant")["cable_length"] == 2.0


def test_seed_reseeds_every_noise_source_and_duration_reaches_the_plant():
    s = scenario_from_dict(BASE, ["seed=7", "duration=3"])
    assert (
        s.node_parameters("plant")["seed"] == 7 and s.node_parameters("plant")["duration"] == 3.0
    )
    assert s.node_parameters("controller")["use_sim_time"] is True
    assert s.node_parameters("plant")["use_sim_time"] is False  # the plant is the clock


@pytest.mark.parametrize(
    "override, message",
    [
        ("nokey", "key=value"),
        ("vlp99.x=1", "not in this scenario"),
        ("bogus=1", "neither"),
        ("duration=-1", "duration"),
    ],
)
def test_bad_overrides_say_what_is_wrong(override, message):
    with pytest.raises(ScenarioError, match=message):
        scenario_from_dict(BASE, [override])


def test_override_values_are_yaml():
    assert parse_override("controller.mode=fo") == ("controller.mode", "fo")
    assert parse_override("plant.initial_payload_offset=[0.1, 0.0]") == (
        "plant.initial_payload_offset",
        [0.1, 0.0],
    )


def test_unknown_scenario_lists_the_known_ones():
    with pytest.raises(ScenarioError, match="thesis_step"):
        load_scenario("no_such_scenario")


@pytest.mark.parametrize(
    "scenario, overrides, message",
    [
        ("thesis_step", ["controller.mode=lqi", "ekf.lag=0.15"], "ekf.lag 0.15 s"),
        ("payload_step", ["controller.estimate_delay=0.05"], "shorter than a LiDAR scan"),
        ("payload_step", ["ekf.enabled=false"], "add the ekf node"),
    ],
)
def test_a_controller_on_the_estimate_that_would_wait_forever_is_refused(
    scenario, overrides, message
):
    """In lockstep the lqi waits for estimates up to t − delay: the graph must give them.

    The EKF holds back what is newer than its inputs less its lag, and a sweep's detection exists
    only once the sweep is over.
    """
    with pytest.raises(ScenarioError, match=message):
        load_scenario(scenario, overrides)


def test_one_word_makes_thesis_step_fly_the_lqi_with_an_ekf_lag_it_can_wait_for():
    """The mode brings the EKF lag it needs: below estimate_delay less a pose period."""
    nodes = load_scenario("thesis_step", ["controller.mode=lqi"]).nodes
    delay = nodes["controller"].get("estimate_delay", 0.1)
    pose_period = 1.0 / nodes["plant"].get("mocap_rate", 100.0)
    assert nodes["ekf"]["lag"] + pose_period < delay
    assert "lag" not in load_scenario("thesis_step").nodes["ekf"]  # an io run keeps its EKF


def test_a_seed_that_is_no_integer_is_refused():
    with pytest.raises(ScenarioError, match="integer"):
        load_scenario("thesis_step", ["seed=1.5"])


def test_a_misspelt_name_is_answered_with_the_nearest():
    with pytest.raises(ScenarioError, match="did you mean 'mode'"):
        from slung_bringup.core.configuration import resolve_run

        resolve_run(load_scenario("thesis_step", ["controller.mdoe=fo"]))
    with pytest.raises(ScenarioError, match="did you mean 'thesis_step'"):
        load_scenario("thesis_stp")
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_scenario("/nonexistent/x.yaml")


def test_the_payload_step_scenario_and_a_free_running_lqi_are_accepted():
    assert load_scenario("payload_step").controller_mode == "lqi"
    load_scenario("thesis_step", ["controller.mode=lqi", "controller.lockstep=false"])
