"""``map`` (ENU at a datum) ↔ WGS-84 geodetic coordinates, with pyproj, ROS-free.

``map`` is a local east-north-up frame (REP-105's ``map`` with REP-103 axes) whose origin is the
datum (latitude, longitude in degrees, ellipsoidal height in m). The conversion is PROJ's
topocentric pipeline: geodetic → geocentric (``cart``) → ``topocentric`` at the datum, exact (no
flat-earth approximation), and its inverse.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class Datum:
    """The geodetic position of ``map``'s origin."""

    latitude: float  # deg
    longitude: float  # deg
    height: float = 0.0  # m above the WGS-84 ellipsoid

    @classmethod
    def parse(cls, text: str) -> "Datum":
        """Return the datum of ``LAT,LON,ALT``; ``ValueError`` naming what is wrong."""
        try:
            values = [float(v) for v in text.split(",")]
        except ValueError as exc:
            raise ValueError(f"datum must read LAT,LON,ALT (degrees, m), got '{text}'") from exc
        if len(values) != 3:
            raise ValueError(
                f"datum must read LAT,LON,ALT (degrees, degrees, m above the ellipsoid), e.g. "
                f"46.5197,6.5657,422.3; got '{text}'"
            )
        datum = cls(*values)
        if not (-90.0 <= datum.latitude <= 90.0 and -180.0 <= datum.longitude <= 180.0):
            raise ValueError(f"datum latitude/longitude out of range: '{text}'")
        return datum

    @cached_property
    def _to_map(self):
        from pyproj import Transformer

        pipeline = (
            "+proj=pipeline +step +proj=cart +ellps=WGS84 +step +proj=topocentric +ellps=WGS84 "
            f"+lat_0={self.latitude!r} +lon_0={self.longitude!r} +h_0={self.height!r}"
        )
        return Transformer.from_pipeline(pipeline)

    def to_geodetic(self, east, north, up) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (latitude°, longitude°, ellipsoidal height m) of map points."""
        from pyproj.enums import TransformDirection

        lon, lat, height = self._to_map.transform(
            np.asarray(east, float),
            np.asarray(north, float),
            np.asarray(up, float),
            direction=TransformDirection.INVERSE,
        )
        return np.asarray(lat), np.asarray(lon), np.asarray(height)

    def to_map(self, latitude, longitude, height) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (east, north, up) in map of geodetic points (degrees, m)."""
        east, north, up = self._to_map.transform(
            np.asarray(longitude, float), np.asarray(latitude, float), np.asarray(height, float)
        )
        return np.asarray(east), np.asarray(north), np.asarray(up)
