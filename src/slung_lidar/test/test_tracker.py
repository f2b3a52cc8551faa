"""The k-means tracker against the known box position, and its handling of bad scans."""

from __future__ import annotations

import numpy as np
import pytest

from slung_lidar.core import tracker
from slung_lidar.core.tracker import PayloadTracker, TrackerConfig
from slung_lidar.core.vlp16 import SceneConfig, Vlp16Config, cast
from slung_lidar.testing import PATTERN, as_cloud, hanging, static_trajectory


def detect(cfg: TrackerConfig, drone, payload, rng, sensor=Vlp16Config(), scene=SceneConfig()):
    return PayloadTracker(cfg).process(
        as_cloud(cast(PATTERN, static_trajectory(drone, payload), sensor, scene, rng))
    )


@pytest.mark.parametrize("length, drone_z", [(1.71, 2.6), (1.0, 2.0), (1.0, 1.1)])
def test_centroid_is_within_a_centimetre_over_the_swing(length, drone_z, rng):
    errors = []
    for y in np.linspace(-0.35 * length, 0.35 * length, 9):
        drone, payload = hanging(drone_z, length, (0.0, y))
        d = detect(TrackerConfig(cable_length=length), drone, payload, rng)
        assert d.valid, d.detail
        errors.append(d.centroid - (payload - drone))
    errors = np.array(errors)
    assert np.abs(errors.mean(axis=0)).max() < 0.01 and np.abs(errors).max() < 0.02


def test_surface_bias_is_half_the_box_height_and_the_correction_removes_it(rng):
    drone, payload = hanging(2.6, 1.71, (0.0, 0.3))
    truth = payload - drone
    raw = detect(
        TrackerConfig(cable_length=1.71, surface_bias_correction=False), drone, payload, rng
    )
    fixed = detect(TrackerConfig(cable_length=1.71), drone, payload, rng)
    los = truth / np.linalg.norm(truth)
    assert (truth - raw.centroid) @ los == pytest.approx(
        0.075, abs=0.005
    )  # the top face is 7.5 cm nearer
    assert np.linalg.norm(fixed.centroid - truth) < 0.005


def test_cable_returns_are_not_taken_for_payload(rng):
    drone, payload = hanging(2.0, 1.0, (0.0, 0.3))
    offset = (0.0, -0.05, -0.05)
    sensor = Vlp16Config(mount_offset=offset)
    d = detect(
        TrackerConfig(mount_offset=offset),
        drone,
        payload,
        rng,
        sensor,
        SceneConfig(cable_radius=0.01),
    )
    assert d.valid and np.linalg.norm(d.centroid - (payload - drone)) < 0.03


def test_covariance_is_symmetric_positive_and_largest_along_the_spin_axis(rng):
    drone, payload = hanging(2.6, 1.71)
    d = detect(TrackerConfig(cable_length=1.71), drone, payload, rng)
    eig = np.linalg.eigvalsh(d.covariance)
    assert np.allclose(d.covariance, d.covariance.T) and eig.min() > 0
    assert np.argmax(np.diag(d.covariance)) == 0


def empty_cloud(n=0):
    return np.zeros(
        n, dtype=[("x", "f4"), ("y", "f4"), ("z", "f4"), ("ring", "u2"), ("time", "f4")]
    )


def test_bad_scans_are_rejected_with_a_status(rng):
    t = PayloadTracker(TrackerConfig())
    assert t.process(empty_cloud()).status == tracker.STATUS_EMPTY
    nan = empty_cloud(50)
    nan["x"] = np.nan
    d = t.process(nan)
    assert not d.valid and d.status == tracker.STATUS_NON_FINITE and d.dropped_non_finite == 50
    drone, payload = hanging(2.0, 1.0)
    scan = as_cloud(
        cast(PATTERN, static_trajectory(drone, payload), Vlp16Config(), SceneConfig(), rng)
    ).copy()
    scan["z"][:100] = np.inf  # a few bad points: dropped, counted, still tracked
    d = t.process(scan)
    assert d.valid and d.dropped_non_finite == 100
    few = as_cloud(
        cast(
            PATTERN,
            static_trajectory(drone, payload),
            Vlp16Config(),
            SceneConfig(box_size=(0.01, 0.01, 0.01)),
            rng,
        )
    )
    assert (
        PayloadTracker(TrackerConfig(box_size=(0.01, 0.01, 0.01), min_points=50))
        .process(few)
        .status
        == tracker.STATUS_TOO_FEW
    )


def test_blind_zone_and_beam_fan_losses_are_named(rng):
    drone, payload = hanging(2.0, 0.3)
    d = detect(TrackerConfig(cable_length=0.3), drone, payload, rng)
    assert d.status == tracker.STATUS_BLIND_ZONE
    t = PayloadTracker(TrackerConfig())
    edge_drone, edge_payload = hanging(2.0, 1.0, (np.sin(np.radians(12.0)), 0.0))
    first = t.process(
        as_cloud(
            cast(
                PATTERN,
                static_trajectory(edge_drone, edge_payload),
                Vlp16Config(),
                SceneConfig(),
                rng,
            )
        )
    )
    assert first.valid
    out_drone, out_payload = hanging(2.0, 1.0, (np.sin(np.radians(25.0)), 0.0))
    lost = t.process(
        as_cloud(
            cast(
                PATTERN,
                static_trajectory(out_drone, out_payload),
                Vlp16Config(),
                SceneConfig(),
                rng,
            )
        )
    )
    assert not lost.valid and lost.status == tracker.STATUS_OUT_OF_FAN


def _detected_at(angle_deg: float, rng) -> tracker.Detection:
    """Return the detection of a payload held still at ``angle_deg`` along the spin axis."""
    drone, payload = hanging(2.0, 1.0, (np.sin(np.radians(angle_deg)), 0.0))
    cloud = as_cloud(
        cast(PATTERN, static_trajectory(drone, payload), Vlp16Config(), SceneConfig(), rng)
    )
    return PayloadTracker(TrackerConfig()).process(cloud)


def test_a_payload_cut_by_the_fans_edge_is_rejected_not_reported_biased(rng):
    """Inside the fan the centroid is the box's; cut by its edge, none is reported.

    Along the spin axis the error inside the fan is the ring quantization: at most half a ring
    spacing (1° at 1 m: 1.75 cm).
    """
    for angle in (4.0, 8.0, 11.0):
        d = _detected_at(angle, rng)
        assert d.valid
        assert abs(d.centroid[0] - np.sin(np.radians(angle))) < np.radians(1.0)
    for angle in (16.0, 18.0):  # the box sticks out of the ±15° fan
        d = _detected_at(angle, rng)
        assert not d.valid and d.status == tracker.STATUS_OUT_OF_FAN
        assert "part of it is not seen" in d.detail


def test_same_seed_same_detection(rng):
    drone, payload = hanging(2.0, 1.0, (0.0, 0.2))
    cloud = as_cloud(
        cast(PATTERN, static_trajectory(drone, payload), Vlp16Config(), SceneConfig(), rng)
    )
    a = PayloadTracker(TrackerConfig(seed=5)).process(cloud)
    b = PayloadTracker(TrackerConfig(seed=5)).process(cloud)
    assert np.array_equal(a.centroid, b.centroid)
