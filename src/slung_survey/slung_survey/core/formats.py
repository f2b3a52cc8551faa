"""A trace table in the files GPR software reads, ROS-free.

One datum convention: positions are WGS-84 (latitude, longitude, height h above the
ellipsoid), and where a format asks for an altitude it gets the height above mean sea level,
H = h − N, N the EGM2008 geoid's separation (``core.geoid``).

- ``csv``: every column of the table, map and (with a datum) WGS-84, h, N and H.
- ``dzg`` (GSSI, read by readgssi and RADAN): per trace ``$GSSIS,<trace>,<tick>`` (the tick:
  milliseconds since sim time 0) and a ``$GPGGA`` sentence with its NMEA checksum. Latitude and
  longitude carry 7 decimals of arc minutes (0.2 mm), the altitude H to the millimetre with N
  in the geoid-separation field, the fix quality of the trace's time (4 RTK fixed, 5 float,
  1 single, 6 "estimated" in an outage, from the bag's GNSS fixes; 8, NMEA's "simulation", in
  a lab bag) and the time UTC to the millisecond. Above 1000 traces/s two traces can fall in
  one millisecond; only the first of them gets a record (readgssi divides by the time between
  records, and a DZG of a receiver slower than the radar holds fewer records than traces too:
  readers place the traces between records by their numbers).
  No ``$GPRMC``: a survey crossing UTC midnight needs it.
- ``cor`` (MALÅ RAMAC, read by ImpDAR's ``load_ramac``): tab-separated ``trace date time lat N|S
  lon E|W elevation M pdop``, decimal degrees (9 decimals), H, PDOP 1.00 (the σ are in the
  csv). Its time has whole seconds, the format's; ImpDAR interpolates a .cor by trace number,
  so traces sharing a second are still placed apart.
- ``impdar`` (ImpDAR's kinematic GPS file, read by ``impproc geolocate FILE``): ``decday long
  lat elev`` space-separated without a header, decday the days since 0001-01-01 00:00 UTC (as
  ImpDAR's RAMAC loader counts them), elev H, matched to the radar's traces by time.
"""

from __future__ import annotations

from dataclasses import dataclass
import datetime
import functools
import operator
import pathlib

import numpy as np

from slung_model.geodesy import Datum
from slung_survey.core.geoid import undulation
from slung_survey.core.traces import TraceTable

FORMATS = ("csv", "dzg", "cor", "impdar")
SUFFIX = {"csv": ".csv", "dzg": ".DZG", "cor": ".cor", "impdar": ".impdar.txt"}
DAY_ZERO = datetime.datetime(1, 1, 1, tzinfo=datetime.timezone.utc)


@dataclass(frozen=True)
class GeoTraces:
    """A trace table with its WGS-84 positions and UTC times."""

    table: TraceTable
    latitude: np.ndarray
    longitude: np.ndarray
    height: np.ndarray  # ellipsoidal [m]
    utc: list[datetime.datetime]
    separation: np.ndarray  # the geoid's height above the ellipsoid, N [m]

    @property
    def sea_level_height(self) -> np.ndarray:
        """The height above mean sea level, H = h − N [m]."""
        return self.height - self.separation


def georeference(
    table: TraceTable,
    datum: Datum,
    utc_start: datetime.datetime,
    utc: list[datetime.datetime] | None = None,
) -> GeoTraces:
    """Return the table in WGS-84 through ``datum``, with the geoid's separation at each trace.

    Its UTC times are ``utc`` (a radar's own stamps) or ``utc_start`` + the sim time.
    """
    lat, lon, height = datum.to_geodetic(*table.position.T)
    if utc is None:
        utc = [utc_start + datetime.timedelta(seconds=float(t)) for t in table.time]
    return GeoTraces(table, lat, lon, height, utc, undulation(lat, lon))


def nmea_checksum(body: str) -> str:
    """Return the two hex digits of NMEA's checksum: the XOR of the characters of ``body``."""
    return f"{functools.reduce(operator.xor, (ord(c) for c in body), 0):02X}"


def _sentence(body: str) -> str:
    return f"${body}*{nmea_checksum(body)}"


def _nmea_angle(value: float, degree_digits: int) -> tuple[str, bool]:
    """Return (ddmm.mmmmmmm, positive) of an angle in degrees."""
    magnitude = abs(value)
    degrees = int(magnitude)
    minutes = (magnitude - degrees) * 60.0
    if round(minutes, 7) >= 60.0:  # 59.99999999 rounds up to the next degree
        degrees, minutes = degrees + 1, 0.0
    return f"{degrees:0{degree_digits}d}{minutes:010.7f}", value >= 0.0


def gga(
    utc: datetime.datetime,
    latitude: float,
    longitude: float,
    altitude: float,
    separation: float,
    quality: int = 8,
) -> str:
    """Return a ``$GPGGA`` sentence of fix ``quality`` (8: simulated) with its checksum.

    ``altitude`` is above mean sea level, ``separation`` the geoid's above the ellipsoid (GGA's
    fields 9 and 11); the time carries milliseconds (``dzg_text`` writes one record a
    millisecond at most).
    """
    lat, north = _nmea_angle(latitude, 2)
    lon, east = _nmea_angle(longitude, 3)
    hhmmss = f"{utc:%H%M%S}.{utc.microsecond // 1000:03d}"
    body = (
        f"GPGGA,{hhmmss},{lat},{'N' if north else 'S'},{lon},{'E' if east else 'W'},"
        f"{quality},12,1.0,{altitude:.3f},M,{separation:.3f},M,,"
    )
    return _sentence(body)


def dzg_text(geo: GeoTraces) -> str:
    """Return the DZG file of ``geo``: a record a trace, one a millisecond at most."""
    lines, last_tick = [], None
    for i, trace in enumerate(geo.table.trace):
        tick = int(round(geo.table.time[i] * 1000.0))
        if tick == last_tick:
            continue  # the same millisecond as the record before: its GGA time too
        last_tick = tick
        lines.append(f"$GSSIS,{trace},{tick}")
        quality = int(geo.table.quality[i])
        lines.append(
            gga(
                geo.utc[i],
                geo.latitude[i],
                geo.longitude[i],
                geo.sea_level_height[i],
                geo.separation[i],
                quality,
            )
        )
        lines.append("")
    return "\n".join(lines)


def cor_text(geo: GeoTraces) -> str:
    """Return the MALÅ .cor file of ``geo``."""
    rows = []
    for i, trace in enumerate(geo.table.trace):
        lat, lon = geo.latitude[i], geo.longitude[i]
        rows.append(
            "\t".join(
                [
                    str(trace),
                    f"{geo.utc[i]:%Y-%m-%d}",
                    f"{geo.utc[i]:%H:%M:%S}",
                    f"{abs(lat):.9f}",
                    "N" if lat >= 0 else "S",
                    f"{abs(lon):.9f}",
                    "E" if lon >= 0 else "W",
                    f"{geo.sea_level_height[i]:.3f}",
                    "M",
                    "1.00",
                ]
            )
        )
    return "\n".join(rows) + "\n"


def decimal_days(utc: list[datetime.datetime]) -> np.ndarray:
    """Return days since 0001-01-01 00:00 UTC (ImpDAR's RAMAC ``decday``)."""
    return np.array([(t - DAY_ZERO).total_seconds() / 86400.0 for t in utc])


def impdar_text(geo: GeoTraces) -> str:
    """Return ImpDAR's kinematic GPS file of ``geo``: ``decday long lat elev``, no header.

    Space-separated, as ``impproc geolocate`` reads it (numpy's default delimiter); ``elev``
    above mean sea level.
    """
    days = decimal_days(geo.utc)
    rows = [
        f"{d:.12f} {lon:.10f} {lat:.10f} {h:.4f}"
        for d, lon, lat, h in zip(days, geo.longitude, geo.latitude, geo.sea_level_height)
    ]
    return "\n".join(rows) + "\n"


CSV_COLUMNS = (
    "trace,time_s,line,x_m,y_m,z_m,sigma_x_m,sigma_y_m,sigma_z_m,height_above_ground_m,"
    "sigma_height_m,gga_quality"
)


def csv_text(table: TraceTable, geo: GeoTraces | None) -> str:
    """Return the plain csv: map columns, then UTC and WGS-84 ones when georeferenced."""
    header = CSV_COLUMNS + (
        ",utc,latitude_deg,longitude_deg,height_m,geoid_separation_m,sea_level_height_m"
        if geo
        else ""
    )
    rows = [header]
    for i in range(len(table)):
        p, s = table.position[i], table.sigma[i]
        row = (
            f"{table.trace[i]},{table.time[i]:.4f},{table.line[i]},{p[0]:.5f},{p[1]:.5f},"
            f"{p[2]:.5f},{s[0]:.5f},{s[1]:.5f},{s[2]:.5f},{table.height[i]:.5f},"
            f"{table.height_sigma[i]:.5f},{table.quality[i]}"
        )
        if geo:
            row += (
                f",{geo.utc[i].isoformat(timespec='microseconds')},{geo.latitude[i]:.10f},"
                f"{geo.longitude[i]:.10f},{geo.height[i]:.4f},{geo.separation[i]:.4f},"
                f"{geo.sea_level_height[i]:.4f}"
            )
        rows.append(row)
    return "\n".join(rows) + "\n"


def write_traces(
    table: TraceTable, formats: list[str], out: pathlib.Path, stem: str, geo: GeoTraces | None
) -> list[pathlib.Path]:
    """Write ``table`` in each format into ``out``; return the files."""
    writers = {
        "csv": lambda: csv_text(table, geo),
        "dzg": lambda: dzg_text(geo),
        "cor": lambda: cor_text(geo),
        "impdar": lambda: impdar_text(geo),
    }
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name in formats:
        if name != "csv" and geo is None:
            raise ValueError(f"format '{name}' is geodetic: give --datum LAT,LON,ALT")
        path = out / f"{stem}{SUFFIX[name]}"
        path.write_text(writers[name]())
        written.append(path)
    return written
