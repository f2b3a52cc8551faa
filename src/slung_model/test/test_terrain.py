"""The ground's height field against closed forms and finite differences."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

from slung_model.parameters import PHYSICAL_PARAMETERS, ParameterRangeError, resolve_parameters
from slung_model.terrain import HeightGrid, Terrain, terrain_from_parameters

GROUND = [spec for name, spec in PHYSICAL_PARAMETERS.items() if name.startswith("ground_")]


def terrain(**overrides) -> Terrain:
    return terrain_from_parameters(resolve_parameters(GROUND, overrides, "test"))


def central_gradient(t: Terrain, x, y, h=1e-5):
    return (
        (t.height_at(x + h, y) - t.height_at(x - h, y)) / (2 * h),
        (t.height_at(x, y + h) - t.height_at(x, y - h)) / (2 * h),
    )


def test_the_defaults_are_the_flat_plane_of_ground_height():
    t = terrain(ground_height=0.4)
    assert t.flat
    x, y = np.meshgrid(np.linspace(-50, 50, 7), np.linspace(-50, 50, 7))
    assert np.all(t.height_at(x, y) == 0.4)
    assert np.all(t.normal_at(x, y) == [0.0, 0.0, 1.0])


def test_a_ten_percent_slope_rises_ten_centimetres_a_metre_and_tilts_the_normal():
    t = terrain(ground_slope=[0.1, 0.0])
    assert t.height_at(3.0, -2.0) == pytest.approx(0.3)
    assert t.normal_at(0.0, 0.0) == pytest.approx(np.array([-0.1, 0.0, 1.0]) / np.sqrt(1.01))


def test_a_mound_peaks_at_its_height_and_its_gradient_is_the_derivative():
    t = terrain(ground_mounds=[2.0, 1.0, 0.3, 0.5], ground_slope=[0.05, -0.02])
    assert t.height_at(2.0, 1.0) == pytest.approx(0.3 + 0.05 * 2.0 - 0.02 * 1.0)
    assert t.height_at(2.0 + 0.5, 1.0) - (0.05 * 2.5 - 0.02) == pytest.approx(0.3 * np.exp(-0.5))
    rng = np.random.default_rng(4)
    x, y = rng.uniform(0, 4, 50), rng.uniform(-1, 3, 50)
    for got, want in zip(t.gradient_at(x, y), central_gradient(t, x, y)):
        assert got == pytest.approx(want, abs=1e-8)


def test_a_grid_of_a_plane_is_that_plane_between_its_samples_and_holds_its_edge(tmp_path):
    xs, ys = 1.0 + 0.25 * np.arange(9), -1.0 + 0.25 * np.arange(5)
    plane = 0.2 * xs[:, None] - 0.1 * ys[None, :]
    np.save(tmp_path / "g.npy", plane)
    t = terrain(
        ground_grid=str(tmp_path / "g.npy"),
        ground_grid_origin=[1.0, -1.0],
        ground_grid_resolution=0.25,
    )
    x, y = np.array([1.1, 2.37, 2.9]), np.array([-0.93, 0.0, -0.21])
    assert t.height_at(x, y) == pytest.approx(0.2 * x - 0.1 * y)  # bilinear is exact on a plane
    gx, gy = t.gradient_at(x, y)
    assert gx == pytest.approx(0.2) and gy == pytest.approx(-0.1)
    assert t.height_at(10.0, -0.5) == pytest.approx(0.2 * 3.0 + 0.05)  # the x edge's value
    assert t.gradient_at(10.0, -0.5)[0] == 0.0


def test_a_rough_grid_interpolates_as_scipy_does_and_its_gradient_is_the_derivative():
    rng = np.random.default_rng(2)
    heights = rng.normal(0.0, 0.2, (12, 8))
    grid = HeightGrid(heights, (-3.0, 2.0), 0.5)
    peer = RegularGridInterpolator(
        (-3.0 + 0.5 * np.arange(12), 2.0 + 0.5 * np.arange(8)), heights, method="linear"
    )
    x, y = rng.uniform(-3.0, 2.5, 200), rng.uniform(2.0, 5.5, 200)
    assert grid.height(x, y) == pytest.approx(peer(np.stack([x, y], axis=1)), abs=1e-12)
    t = Terrain(grid=grid)
    inside = (np.abs((x + 3.0) / 0.5 % 1 - 0.5) < 0.45) & (
        np.abs((y - 2.0) / 0.5 % 1 - 0.5) < 0.45
    )
    for got, want in zip(t.gradient_at(x, y), central_gradient(t, x, y)):
        assert got[inside] == pytest.approx(want[inside], abs=1e-6)  # within a cell


def test_a_csv_grid_reads_rows_along_y(tmp_path):
    heights = np.array([[0.0, 1.0, 2.0], [3.0, 4.0, 5.0]])  # (nx = 2, ny = 3)
    np.savetxt(tmp_path / "g.csv", heights.T, delimiter=",")  # a row per y
    t = terrain(ground_grid=str(tmp_path / "g.csv"))
    assert t.height_at(1.0, 2.0) == pytest.approx(5.0)
    assert t.height_at(0.5, 0.5) == pytest.approx(2.0)


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"ground_mounds": [0.0, 0.0, 0.3]}, "groups of 4"),
        ({"ground_mounds": [0.0, 0.0, 0.3, 0.0]}, "radius > 0"),
        ({"ground_grid": "/no/such/file.npy"}, "cannot read"),
        ({"ground_grid": "heights.tif"}, ".npy or .csv"),
        ({"ground_slope": [3.0, 0.0]}, "out of range"),
    ],
)
def test_a_bad_terrain_is_refused_with_the_parameter_named(overrides, message):
    with pytest.raises(ParameterRangeError, match=message):
        terrain(**overrides)


def test_a_grid_smaller_than_two_by_two_is_refused():
    with pytest.raises(ParameterRangeError, match="2 × 2"):
        HeightGrid(np.zeros((1, 5)), (0.0, 0.0), 1.0)


def fan(n: int, seed: int = 0) -> np.ndarray:
    """Return ``n`` unit rays within ±15° of a vertical plane, all around it (a VLP-16 fan)."""
    rng = np.random.default_rng(seed)
    elevation, azimuth = np.radians(rng.uniform(-15, 15, n)), rng.uniform(0, 2 * np.pi, n)
    return np.stack(
        [
            np.sin(elevation),
            np.cos(elevation) * np.sin(azimuth),
            np.cos(elevation) * np.cos(azimuth),
        ],
        axis=1,
    )


def test_a_ray_meets_a_sloped_plane_where_the_closed_form_puts_it():
    slope = Terrain(height=0.2, slope=(0.1, -0.05))
    rays, origin = fan(5000), np.array([1.0, 2.0, 1.5])
    # o + t d on z = h0 + s·(x, y): t = (h0 + s·o_xy − o_z) / (d_z − s·d_xy)
    s = np.array(slope.slope)
    closing = rays[:, 2] - rays[:, :2] @ s
    t = (slope.height + origin[:2] @ s - origin[2]) / closing
    exact = np.where(t > 0.0, t, np.inf)
    exact[exact > 100.0] = np.inf
    hit = slope.first_hit(origin, rays, 100.0)
    assert np.array_equal(np.isfinite(hit), np.isfinite(exact))
    assert hit[np.isfinite(hit)] == pytest.approx(exact[np.isfinite(exact)], abs=1e-4)


@pytest.mark.parametrize("height", [1.9, 0.25])  # above the slope, and grazing the mound
def test_a_ray_meets_a_mound_at_its_first_crossing_found_by_dense_sampling(height):
    ground = Terrain(slope=(0.1, 0.0), mounds=((3.0, 0.0, 0.3, 1.0),))
    origin = np.array([1.0, 0.0, height + 0.1])
    rays = fan(1000, seed=1)
    hit = ground.first_hit(origin, rays, 60.0)
    t = np.linspace(0.0, 60.0, 30001)  # 2 mm apart
    points = origin + t[None, :, None] * rays[:, None, :]
    below = points[..., 2] < ground.height_at(points[..., 0], points[..., 1])
    crossed = below.any(axis=1)
    first = np.where(crossed, t[np.argmax(below, axis=1)], np.inf)
    assert crossed.sum() > 400
    assert np.array_equal(np.isfinite(hit), crossed)
    on = origin + hit[crossed, None] * rays[crossed]
    assert np.abs(on[:, 2] - ground.height_at(on[:, 0], on[:, 1])).max() <= 1.01e-5
    # along the ray, the height tolerance is 1e-5 / |df/dt| (long at a grazing angle)
    gx, gy = ground.gradient_at(on[:, 0], on[:, 1])
    d = rays[crossed]
    slack = 1.01e-5 / np.abs(d[:, 2] - gx * d[:, 0] - gy * d[:, 1])
    assert np.all(hit[crossed] <= first[crossed] + slack)  # no sample under the ground before
    assert np.all(hit[crossed] >= first[crossed] - 2e-3 - slack)
