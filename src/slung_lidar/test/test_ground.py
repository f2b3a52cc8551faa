"""The ground fit below the payload against the terrain the scan was cast on.

Facts checked: on a 10 % slope with a 0.3 m mound the fitted height under the payload is the
terrain's to millimetres and its normal to a degree; returns of a bush on the ground are
rejected; its σ is the spread of the height over independent noisy scans; too few returns give
no ground, with the reason.
"""

from __future__ import annotations

import numpy as np
import pytest

from slung_lidar.core.config import TRACKER_PARAMETERS, build_tracker
from slung_lidar.core.ground import GroundFitConfig, fit_ground
from slung_lidar.core.vlp16 import SceneConfig, Vlp16Config, cast
from slung_lidar.testing import PATTERN, as_cloud, static_trajectory
from slung_model.parameters import resolve_parameters
from slung_model.terrain import Terrain

SURVEY = Terrain(slope=(0.1, 0.0), mounds=((0.3, 0.2, 0.3, 1.0),))
ANTENNA = 0.5  # m, the box's bottom above the ground


def scan_over(terrain: Terrain, x: float, rng, noise: float = 0.015):
    """Return (drone, tracker detection) of one scan with the payload hanging over (x, 0)."""
    drone = np.array([x, 0.0, float(terrain.height_at(x, 0.0)) + ANTENNA + 0.075 + 1.0])
    payload = drone - np.array([0.0, 0.0, 1.0])
    scene = SceneConfig(ground_z=terrain.height, terrain=terrain)
    scan = cast(
        PATTERN, static_trajectory(drone, payload), Vlp16Config(range_noise=noise), scene, rng
    )
    tracker = build_tracker(resolve_parameters(TRACKER_PARAMETERS, {}, "test"))
    return drone, tracker.process(as_cloud(scan))


@pytest.mark.parametrize("x", [-1.0, 0.0, 1.5])  # beside, on and past the mound's top
def test_the_ground_under_the_payload_is_the_terrains_to_millimetres(x, rng):
    drone, detection = scan_over(SURVEY, x, rng)
    ground = detection.ground
    assert detection.valid and ground.valid and ground.points > 300
    below = drone[:2] + ground.point[:2]
    truth = float(SURVEY.height_at(*below))
    assert drone[2] + ground.point[2] == pytest.approx(truth, abs=0.005)
    angle = np.degrees(np.arccos(ground.normal @ SURVEY.normal_at(*below)))
    assert angle < 2.0


def test_a_bush_on_the_ground_is_rejected_as_outliers(rng):
    drone, detection = scan_over(SURVEY, 0.0, rng)
    centre = detection.centroid
    bottom = centre[2] - 0.075
    ground = -(drone[2] - float(SURVEY.height_at(0.0, 0.0)))  # base_link z of the ground
    plain = flat_points(ground, rng)
    bush = np.column_stack(
        [rng.uniform(0.2, 0.4, 40), rng.uniform(0.2, 0.4, 40), np.full(40, ground + 0.25)]
    )
    config = GroundFitConfig()
    fitted = fit_ground(np.vstack([plain, bush]), centre[:2], bottom, config)
    assert fitted.valid and fitted.points <= len(plain)
    assert fitted.point[2] == pytest.approx(ground, abs=0.003)


def flat_points(z: float, rng, n: int = 600) -> np.ndarray:
    """Return ``n`` returns of level ground at base_link height ``z`` (1.5 cm noise)."""
    xy = rng.uniform(-0.8, 0.8, (n, 2))
    return np.column_stack([xy, z + rng.normal(0.0, 0.015, n)])


def test_its_sigma_is_the_spread_of_the_height_over_independent_scans(rng):
    flat = Terrain(height=0.0)
    errors, sigmas = [], []
    for _ in range(30):
        drone, detection = scan_over(flat, 0.0, rng)
        errors.append(drone[2] + detection.ground.point[2])
        sigmas.append(detection.ground.sigma)
    spread = float(np.std(errors, ddof=1))
    assert 0.6 < spread / float(np.mean(sigmas)) < 1.6  # 30 scans: the std to ±25 %
    assert abs(np.mean(errors)) < 3.0 * spread / np.sqrt(30)  # and no bias


def test_too_few_ground_returns_give_no_ground_and_say_so():
    points = np.array([[0.1, 0.0, -1.6], [0.0, 0.1, -1.6]])
    fitted = fit_ground(points, (0.0, 0.0), -1.1, GroundFitConfig())
    assert not fitted.valid and "2 ground returns" in fitted.detail


def test_level_ground_below_a_level_drone_has_the_upward_normal(rng):
    drone, detection = scan_over(Terrain(height=0.0), 0.0, rng)
    assert detection.ground.normal == pytest.approx([0.0, 0.0, 1.0], abs=0.01)
    assert detection.ground.point[2] == pytest.approx(-drone[2], abs=0.005)
