"""``map`` ↔ WGS-84 against an independent reference.

pyproj's geodetic → ECEF (EPSG:4979 → EPSG:4978) with the textbook ECEF → ENU rotation, not
slung's topocentric pipeline.
"""

from __future__ import annotations

import numpy as np
from pyproj import Transformer
import pytest

from slung_model.geodesy import Datum

TO_ECEF = Transformer.from_crs("EPSG:4979", "EPSG:4978", always_xy=True)


def enu_by_ecef(datum: Datum, latitude, longitude, height) -> np.ndarray:
    """ENU of geodetic points at ``datum``: ECEF difference rotated by the datum's lat/lon."""
    origin = np.array(TO_ECEF.transform(datum.longitude, datum.latitude, datum.height))
    point = np.array(TO_ECEF.transform(longitude, latitude, height))
    phi, lam = np.radians(datum.latitude), np.radians(datum.longitude)
    rotation = np.array(
        [
            [-np.sin(lam), np.cos(lam), 0.0],
            [-np.sin(phi) * np.cos(lam), -np.sin(phi) * np.sin(lam), np.cos(phi)],
            [np.cos(phi) * np.cos(lam), np.cos(phi) * np.sin(lam), np.sin(phi)],
        ]
    )
    return rotation @ (point - origin)


@pytest.mark.parametrize(
    "datum",
    [Datum(46.5197, 6.5657, 420.0), Datum(-33.87, 151.21, 58.0), Datum(64.1, -21.9, 30.0)],
    ids=["lausanne", "sydney", "reykjavik"],
)
def test_map_is_enu_at_the_datum(datum):
    """Points 1 km around the datum: slung's map coordinates equal the ECEF route's to 0.1 mm."""
    rng = np.random.default_rng(1)
    latitudes = datum.latitude + rng.uniform(-0.01, 0.01, 20)
    longitudes = datum.longitude + rng.uniform(-0.01, 0.01, 20)
    heights = datum.height + rng.uniform(-50.0, 200.0, 20)
    east, north, up = datum.to_map(latitudes, longitudes, heights)
    for k in range(20):
        expected = enu_by_ecef(datum, latitudes[k], longitudes[k], heights[k])
        np.testing.assert_allclose([east[k], north[k], up[k]], expected, atol=1e-4)


def test_geodetic_of_map_points_comes_back():
    datum = Datum(-33.87, 151.21, 58.0)
    east, north, up = np.array([10.0, -250.0]), np.array([-3.0, 400.0]), np.array([1.2, -5.0])
    latitude, longitude, height = datum.to_geodetic(east, north, up)
    back = np.array(datum.to_map(latitude, longitude, height))
    np.testing.assert_allclose(back, [east, north, up], atol=1e-6)
    # north of the datum is a higher latitude, east a higher longitude (southern hemisphere too)
    assert latitude[1] > datum.latitude > latitude[0]
    assert longitude[0] > datum.longitude > longitude[1]
