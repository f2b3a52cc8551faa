"""The simulated VLP-16 against the sensor's published geometry and against plain ray geometry."""

from __future__ import annotations

import numpy as np
import pytest

from slung_lidar.core import cloud, vlp16
from slung_lidar.core.vlp16 import (
    HIT_BOX,
    HIT_CABLE,
    HIT_GROUND,
    SceneConfig,
    Vlp16Config,
    box_rotations,
    cast,
)
from slung_lidar.testing import PATTERN, as_cloud, hanging, static_trajectory
from slung_model.terrain import Terrain


def test_rings_elevations_firing_order_and_azimuth_step():
    elevations = np.degrees(np.arcsin(PATTERN.direction[0, :, 2]))
    assert np.allclose(
        elevations, [-15, 1, -13, 3, -11, 5, -9, 7, -7, 9, -5, 11, -3, 13, -1, 15], atol=1e-9
    )
    assert sorted(np.array(vlp16.ELEVATIONS_DEG)[np.argsort(PATTERN.ring)]) == list(
        range(-15, 16, 2)
    )
    assert len(PATTERN.column_time) == 1808 and PATTERN.direction.size == 1808 * 16 * 3
    for rpm, step in ((300, 0.1), (600, 0.2), (1200, 0.4)):
        assert vlp16.scan_pattern(rpm).azimuth_step_deg == pytest.approx(step, rel=0.01)
    assert np.allclose(np.diff(PATTERN.time[0]), 2.304e-6) and np.allclose(
        np.diff(PATTERN.column_time), 55.296e-6
    )
    assert PATTERN.time.max() < 0.1


def test_box_returns_lie_on_the_faces_the_sensor_sees_only(rng):
    drone, payload = hanging(offset=(0.0, 0.4))
    scene = SceneConfig()
    sensor = Vlp16Config(range_noise=0.0)
    scan = cast(PATTERN, static_trajectory(drone, payload), sensor, scene, rng)
    box = scan.points[scan.hit == HIT_BOX] @ vlp16.R_BASE_LIDAR.T  # base_link = map here (level)
    assert len(box) > 100
    rot = box_rotations(drone[None], payload[None])[0]
    local = (box - (payload - drone)) @ rot  # in the box frame
    assert np.allclose(local[:, 2], 0.075, atol=1e-9)  # the top face only
    assert np.all(np.abs(local[:, :2]) <= 0.1 + 1e-9)
    # a sensor beside the attachment also sees the side that faces it, never the far sides
    offset = (0.0, 0.25, 0.0)
    scan = cast(
        PATTERN,
        static_trajectory(drone, payload),
        Vlp16Config(range_noise=0.0, mount_offset=offset),
        scene,
        rng,
    )
    local = (
        scan.points[scan.hit == HIT_BOX] @ vlp16.R_BASE_LIDAR.T + offset - (payload - drone)
    ) @ rot
    on_top = np.isclose(local[:, 2], 0.075, atol=1e-9)
    on_side = np.isclose(local[:, 1], 0.1, atol=1e-9)
    assert on_side.any() and np.all(on_top | on_side)


def test_box_returns_carry_the_range_noise(rng):
    drone, payload = hanging()
    scan = cast(
        PATTERN,
        static_trajectory(drone, payload),
        Vlp16Config(range_noise=0.015),
        SceneConfig(),
        rng,
    )
    box = scan.points[scan.hit == HIT_BOX] @ vlp16.R_BASE_LIDAR.T
    heights = box[:, 2] - (payload - drone)[2]
    # the top face seen from straight above: the range noise is the height noise (cos ≥ 0.98)
    assert np.std(heights) == pytest.approx(0.015, rel=0.15)


def test_ground_appears_where_the_geometry_puts_it(rng):
    drone, payload = hanging(drone_z=3.0)
    scan = cast(
        PATTERN,
        static_trajectory(drone, payload),
        Vlp16Config(range_noise=0.0),
        SceneConfig(),
        rng,
    )
    ground = scan.points[scan.hit == HIT_GROUND] @ vlp16.R_BASE_LIDAR.T + drone
    assert len(ground) > 5000
    assert np.allclose(ground[:, 2], 0.0, atol=1e-9)
    # spin axis along x: every return is within ±15° of the drone's y-z plane
    rel = ground - drone
    assert np.all(
        np.abs(rel[:, 0]) <= np.tan(np.radians(15.0)) * np.hypot(rel[:, 1], rel[:, 2]) * (1 + 1e-5)
    )
    # and the nearest ground return is straight below, at the drone's height
    assert np.min(np.linalg.norm(rel, axis=1)) == pytest.approx(3.0, rel=0.01)


def test_a_payload_inside_the_blind_zone_gives_no_payload_points(rng):
    drone, payload = hanging(length=0.4)
    scan = cast(
        PATTERN, static_trajectory(drone, payload), Vlp16Config(min_range=0.5), SceneConfig(), rng
    )
    assert not np.any(scan.hit == HIT_BOX)
    assert np.any(scan.hit == HIT_GROUND)


def test_cable_is_seen_only_from_beside_it(rng):
    drone, payload = hanging(offset=(0.0, 0.3))
    scene = SceneConfig(cable_radius=0.01)
    on_axis = cast(PATTERN, static_trajectory(drone, payload), Vlp16Config(), scene, rng)
    beside = cast(
        PATTERN,
        static_trajectory(drone, payload),
        Vlp16Config(mount_offset=(0.0, -0.05, -0.05)),
        scene,
        rng,
    )
    assert not np.any(on_axis.hit == HIT_CABLE) and np.any(beside.hit == HIT_CABLE)


def test_a_moving_payload_is_cast_at_each_column_time(rng):
    """Motion distortion: each return sits on the box where the box was at that return's time."""
    drone = np.array([0.0, 0.0, 2.5])
    c = len(PATTERN.column_time)
    y = np.linspace(-0.2, 0.2, c)  # 4 m/s sweep over the 0.1 s revolution
    payload = np.stack([np.zeros(c), y, drone[2] - np.sqrt(1.0 - y**2)], axis=1)
    traj = vlp16.ScanTrajectory(np.tile(drone, (c, 1)), np.tile(np.eye(3), (c, 1, 1)), payload)
    scan = cast(PATTERN, traj, Vlp16Config(range_noise=0.0), SceneConfig(), rng)
    box = scan.hit == HIT_BOX
    times = scan.time[box]
    at_time = np.stack(
        [np.interp(times, PATTERN.column_time, payload[:, i]) for i in range(3)], axis=1
    )
    pts = scan.points[box] @ vlp16.R_BASE_LIDAR.T + drone
    assert np.all(np.abs(pts[:, 1] - at_time[:, 1]) < 0.12)
    static = cast(
        PATTERN,
        static_trajectory(drone, payload[c // 2]),
        Vlp16Config(range_noise=0.0),
        SceneConfig(),
        rng,
    )
    assert not np.allclose(
        np.sort(pts[:, 1])[:10],
        np.sort((static.points[static.hit == HIT_BOX] @ vlp16.R_BASE_LIDAR.T + drone)[:, 1])[:10],
    )


def test_cloud_layout_is_the_velodyne_drivers_and_round_trips(rng):
    drone, payload = hanging()
    scan = cast(PATTERN, static_trajectory(drone, payload), Vlp16Config(), SceneConfig(), rng)
    assert cloud.POINT_DTYPE.itemsize == 22
    assert [
        cloud.POINT_DTYPE.fields[n][1] for n in ("x", "y", "z", "intensity", "ring", "time")
    ] == [0, 4, 8, 12, 16, 18]
    arr = as_cloud(scan)
    assert np.array_equal(arr["x"], scan.points[:, 0]) and np.array_equal(arr["ring"], scan.ring)
    assert arr["ring"].max() == 15 and 0.0 <= arr["time"].min() and arr["time"].max() < 0.1


@pytest.mark.parametrize(
    "fields, step, length, message",
    [
        ([("x", 0, 7), ("y", 4, 7)], 22, 22 * 3, "no z"),
        ([("x", 0, 7), ("y", 4, 7), ("z", 8, 7)], 10, 30, "does not fit"),
        ([("x", 0, 7), ("y", 4, 7), ("z", 8, 7)], 22, 22 * 3 - 5, "expected"),
    ],
)
def test_malformed_clouds_are_refused_with_the_reason(fields, step, length, message):
    with pytest.raises(cloud.CloudFormatError, match=message):
        cloud.unpack(bytes(length), [cloud.FieldSpec(*f) for f in fields], step, 3, 1)


def test_the_rings_are_spaced_as_the_estimators_quantization_model_assumes():
    from slung_model.frames import RING_SPACING_DEG

    spacing = np.diff(sorted(vlp16.ELEVATIONS_DEG))
    np.testing.assert_allclose(spacing, RING_SPACING_DEG)


def test_ground_returns_lie_on_uneven_terrain_at_the_first_crossing(rng):
    terrain = Terrain(slope=(0.1, 0.0), mounds=((0.5, 1.0, 0.3, 0.8),))
    drone, payload = hanging(drone_z=2.0)
    scan = cast(
        PATTERN,
        static_trajectory(drone, payload),
        Vlp16Config(range_noise=0.0),
        SceneConfig(ground_z=terrain.height, terrain=terrain),
        rng,
    )
    ground = scan.points[scan.hit == HIT_GROUND].astype(float) @ vlp16.R_BASE_LIDAR.T + drone
    assert len(ground) > 5000
    on = ground[:, 2] - terrain.height_at(ground[:, 0], ground[:, 1])
    assert np.abs(on).max() < 1e-4  # float32 points: 0.1 mm
    # no return lies behind ground nearer along its beam (dense samples of every 50th beam)
    rays = ground[::50] - drone
    samples = np.linspace(0.0, 0.999, 2000)[:, None, None] * rays[None]
    points = drone + samples
    assert np.all(points[..., 2] - terrain.height_at(points[..., 0], points[..., 1]) > -1e-4)
    # the mound rises into the scan: returns on it are higher than the slope alone
    on_mound = np.hypot(ground[:, 0] - 0.5, ground[:, 1] - 1.0) < 0.3
    assert on_mound.sum() > 20
    assert np.all(ground[on_mound, 2] > 0.1 * ground[on_mound, 0] + 0.2)
