"""The cable's models on sensed terrain, and their hysteresis.

Facts checked, from the geometry of a box on a cable of length L: over raised ground (a mound
0.4 m high while the configured ground is the floor at 0) a box whose bottom sits on the mound
is resting and a drone lower than L + b/2 above the mound cannot hang it — by the ground the
LiDAR sensed, not the flat height; the ground below is taken relative to the drone, so an error
in the drone's height moves both and changes nothing; a detection's distance noisy about the
slack threshold switches the model once, not at every crossing.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

from slung_estimation.core.cable_modes import RESTING, SLACK, TAUT, CableModes, must_rest
from slung_estimation.core.ground import GroundObservation, ground_below
from slung_estimation.core.settings import EstimatorConfig

CABLE, BOX = 1.0, 0.15


@dataclass
class FilterStub:
    """What ``CableModes.choose`` touches of a filter: its state, covariance and model."""

    x: np.ndarray
    P: np.ndarray = field(default_factory=lambda: np.eye(10) * 1e-4)
    model: str = TAUT


def modes() -> CableModes:
    config = EstimatorConfig()
    assert config.params.cable_length == CABLE and config.box_height == BOX
    assert config.ground_height == 0.0
    return CableModes(config, {TAUT: TAUT, SLACK: SLACK, RESTING: RESTING})


def filter_at(drone_z: float, payload_xy=(0.0, 0.0)) -> FilterStub:
    return FilterStub(np.array([0.0, 0.0, drone_z, *payload_xy, 0, 0, 0, 0, 0], dtype=float))


def test_the_ground_below_is_the_fitted_plane_under_the_payload_relative_to_the_drone():
    # level drone; the fit's point 1.2 m below and 0.1 m ahead, the ground rising 0.2 per metre
    n = np.array([-0.2, 0.0, 1.0]) / np.hypot(0.2, 1.0)
    seen = GroundObservation(np.array([0.1, 0.0, -1.2]), n, 0.01, 50)
    below = ground_below(np.array([0.4, 0.0, -0.9]), np.eye(3), seen)
    assert below == pytest.approx(-1.2 + 0.2 * (0.4 - 0.1))


def test_a_box_on_a_mound_rests_by_the_sensed_ground_not_the_flat_one():
    mound = 0.4
    for drone_error in (0.0, 0.05):  # the filter's drone height off by 5 cm: nothing changes
        cable = modes()
        drone_z = 1.2 + drone_error
        # the box's bottom on the mound, its centre 0.725 m below the drone: nearer than the
        # cable's length, slack by the flat ground's word; resting by the mound's
        relative = np.array([0.0, 0.0, -(1.2 - mound) + BOX / 2])
        cable.observe(relative, drone_z)
        assert cable.detected == SLACK
        cable.observe(relative, drone_z, ground_below=mound - 1.2)
        assert cable.detected == RESTING
        assert cable.choose(filter_at(drone_z)) and cable.state == RESTING
        height, _ = cable.payload_height(filter_at(drone_z))
        assert height == pytest.approx(relative[2])  # the box on the mound, below the drone


def test_a_drone_too_low_over_a_mound_cannot_hang_the_payload():
    config = modes().config
    drone_z = 0.4 + CABLE + BOX / 2 - 0.1  # 10 cm short of hanging it above the mound
    assert not must_rest(drone_z, config)  # the floor is far below
    assert must_rest(drone_z, config, ground_z=0.4)
    cable = modes()
    cable.observe(np.array([0.0, 0.0, -0.9]), drone_z, ground_below=0.4 - drone_z)
    assert cable.choose(filter_at(drone_z)) and cable.state == RESTING


def test_a_distance_noisy_about_the_slack_threshold_switches_the_model_once():
    cable = modes()
    threshold = CABLE - cable.config.cable_state_margin
    rng = np.random.default_rng(3)
    distances = threshold - 0.01 + 0.008 * rng.standard_normal(200)  # mostly slack, noisy
    changes = 0
    for d in distances:
        cable.observe(np.array([0.0, 0.0, -d]), 5.0)
        changes += cable.choose(filter_at(5.0))
    crossings = int(np.sum(np.diff(distances < threshold) != 0))
    assert crossings > 10  # without hysteresis the model would follow every one
    assert changes == 1 and cable.state == SLACK
    cable.observe(np.array([0.0, 0.0, -(CABLE - 0.01)]), 5.0)  # taut again, beyond half the margin
    assert cable.choose(filter_at(5.0)) and cable.state == TAUT
