"""The ring-quantization measurement model against Monte Carlo and the ideal quantizer."""

from __future__ import annotations

import math

import numpy as np

from slung_estimation.core.quantization import RingQuantization, ring_coordinate
from slung_model.frames import RING_SPACING_DEG
from slung_model.rotations import rotation_matrix

LENGTH = 1.0
BINS = 20
#: the ideal quantizer: the centroid sits at the centre of the ring cell (error ½ − φ spacings)
IDEAL = tuple(0.5 - (np.arange(BINS) + 0.5) / BINS)


def detection(model: RingQuantization, d_xy: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Return the exact model: payload − drone on the taut cable + the table's base-x error."""
    below = math.sqrt(LENGTH**2 - d_xy @ d_xy)
    coordinate, spacing = ring_coordinate(rotation.T @ np.array([*d_xy, -below]))
    return d_xy + rotation[:2, 0] * spacing * model.error(coordinate)


def test_the_ring_coordinate_counts_ring_spacings_of_elevation():
    # a payload straight below is seen at elevation 0; 10 cm forward at 1 m: atan(0.1) forward
    assert ring_coordinate(np.array([0.0, 0.0, -1.0]))[0] == 0.0
    coordinate, spacing = ring_coordinate(np.array([0.1, 0.0, -1.0]))
    assert math.isclose(coordinate, math.degrees(math.atan(0.1)) / RING_SPACING_DEG)
    assert math.isclose(spacing, math.hypot(0.1, 1.0) * math.radians(RING_SPACING_DEG))


def test_statistical_linearization_matches_monte_carlo_of_the_exact_model():
    model = RingQuantization(IDEAL)
    q = np.array([0.998, 0.02, 0.05, 0.01])  # the drone tilted by a few degrees
    rotation = rotation_matrix(q / np.linalg.norm(q))
    mean = np.array([0.083, -0.02])
    covariance = np.array([[1.2e-4, 2e-5], [2e-5, 4e-5]])  # σ 1.1 cm: a third of a ring cell
    predicted, jacobian, added = model.linearize(mean, covariance, rotation, LENGTH)
    rng = np.random.default_rng(7)
    samples = rng.multivariate_normal(mean, covariance, size=40000)
    z = np.array([detection(model, s, rotation) for s in samples])
    np.testing.assert_allclose(predicted, z.mean(axis=0), atol=3e-4)
    # the regression of z on d (Cov(z, d) Σ⁻¹) and what it leaves
    cross = (z - z.mean(0)).T @ (samples - samples.mean(0)) / len(z)
    slope = cross @ np.linalg.inv(covariance)
    np.testing.assert_allclose(jacobian, slope, atol=0.06)
    left = z - samples @ slope.T
    np.testing.assert_allclose(added, np.cov(left.T), rtol=0.1, atol=2e-6)


def test_inside_a_ring_cell_the_ideal_quantizer_gives_no_information_along_the_rings():
    # the centroid stays at the cell centre while the payload moves: dz/dx = 0 along base x,
    # while across the rings (y) the detection follows the payload one to one
    model = RingQuantization(IDEAL)
    mean = np.array([0.0 + 0.35 * math.radians(RING_SPACING_DEG), 0.01])  # φ ≈ 0.35
    _, jacobian, added = model.linearize(mean, np.diag([1e-8, 1e-8]), np.eye(3), LENGTH)
    assert abs(jacobian[0, 0]) < 0.02 and math.isclose(jacobian[1, 1], 1.0)
    assert added[0, 0] < 1e-9  # a narrow prior: nothing to add
    # a prior spread over several cells: the detection follows the payload on average, and
    # the quantization's variance, Δ²/12, is added (Widrow's uniform model)
    _, jacobian, added = model.linearize(mean, np.diag([4e-3, 1e-8]), np.eye(3), LENGTH)
    spacing = ring_coordinate(np.array([*mean, -1.0]))[1]
    assert abs(jacobian[0, 0] - 1.0) < 0.05
    assert math.isclose(added[0, 0], spacing**2 / 12.0, rel_tol=0.1)


def test_an_all_zero_table_models_nothing():
    assert not RingQuantization((0.0,) * BINS).active and RingQuantization(IDEAL).active
