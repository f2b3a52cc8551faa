"""A radar's files: MALÅ RAMAC ``.rd3``/``.rad`` and the plain trace table, ROS-free.

- ``.rd3``: the traces, int16 little-endian, one trace after another (``samples`` each), as
  MALÅ's RAMAC units and ImpDAR's ``load_ramac`` read them.
- ``.rad``: the RAMAC header, ``KEY:value`` lines in RAMAC's order (ImpDAR reads line 1
  SAMPLES, 2 FREQUENCY (the sampling frequency, MHz), 10 TIME INTERVAL and 23 LAST TRACE).
- ``.DZT``: GSSI's format, as RADAN and readgssi read it: a 1024-byte header (one channel;
  samples, bits, scans a second or a metre, range, creation time, εr, antenna name) and the
  scans, 32-bit signed, each led by two samples as a SIR unit writes them — the scan's number
  and its mark — that ``rh_zero = 2`` puts before time zero.
- ``.traces.csv``: ``trace,utc,time_s`` — each trace's number and the radar's own time stamp
  (UTC, microseconds), ``time_s`` the seconds since the radar's first trace. Any reader matches
  positions to traces through it (``slung survey georef``).
"""

from __future__ import annotations

from dataclasses import dataclass
import datetime
import pathlib
import struct

import numpy as np
from scipy.constants import c as C0  # m/s

FULL_SCALE = 32000  # int16 counts of the largest sample (.rd3)
DZT_FULL_SCALE = 2**30  # int32 counts of the largest sample (.DZT)
DZT_HEADER = 1024  # bytes: GSSI's minimal one-channel header
DZT_LEAD = 2  # samples before each scan's data: its number and its mark
DZT_SYNTHETIC = 0  # GSSI's system code of a synthetic (gprMax) file


class RadarFileError(ValueError):
    """A radar file is missing, truncated or inconsistent; the message names it."""


@dataclass(frozen=True)
class RadarLine:
    """One radar file: its traces (samples × traces), sampling and time stamps."""

    data: np.ndarray  # (samples, traces) float
    dt: float  # s between samples
    trace: np.ndarray  # (traces,) 1, 2, ...
    utc: list[datetime.datetime]
    frequency: float  # antenna centre [Hz]
    offset: float  # antenna separation [m]
    trace_interval: float  # s (time trigger) or m (distance trigger)
    by_distance: bool  # triggered by distance (else by time)
    permittivity: float  # εr of the top soil layer (the depth scale readers show)

    @property
    def seconds(self) -> np.ndarray:
        """Each trace's time since the first [s]."""
        return np.array([(u - self.utc[0]).total_seconds() for u in self.utc])


def rad_text(line: RadarLine, name: str) -> str:
    """Return the ``.rad`` header of ``line``."""
    samples, traces = line.data.shape
    fields = [
        ("SAMPLES", samples),
        ("FREQUENCY", f"{1e-6 / line.dt:.6f}"),
        ("FREQUENCY STEPS", 1),
        ("SIGNAL POSITION", 0),
        ("RAW SIGNAL POSITION", 0),
        ("DISTANCE FLAG", int(line.by_distance)),
        ("TIME FLAG", int(not line.by_distance)),
        ("PROGRAM FLAG", 0),
        ("EXTERNAL FLAG", 0),
        ("TIME INTERVAL", f"{0.0 if line.by_distance else line.trace_interval:.6f}"),
        ("DISTANCE INTERVAL", f"{line.trace_interval if line.by_distance else 0.0:.6f}"),
        ("OPERATOR", "slung survey radargram"),
        ("CUSTOMER", ""),
        ("SITE", name),
        ("ANTENNAS", f"{line.frequency / 1e6:.0f} MHz (gprMax)"),
        ("ANTENNA ORIENTATION", "NOT VALID FIELD"),
        ("ANTENNA SEPARATION", f"{line.offset:.4f}"),
        ("COMMENT", f"first trace {line.utc[0].isoformat()}"),
        ("TIMEWINDOW", f"{samples * line.dt * 1e9:.6f}"),
        ("STACKS", 1),
        ("STACK EXPONENT", 0),
        ("STACKING TIME", "0.000000"),
        ("LAST TRACE", traces),
        ("STOP POSITION", f"{line.seconds[-1]:.6f}"),
        ("SYSTEM CALIBRATION", "0.000000"),
        ("START POSITION", "0.000000"),
    ]
    return "".join(f"{key}:{value}\n" for key, value in fields)


def table_text(line: RadarLine) -> str:
    """Return the trace table of ``line``."""
    rows = ["trace,utc,time_s"]
    seconds = line.seconds
    for i, trace in enumerate(line.trace):
        rows.append(f"{trace},{line.utc[i].isoformat(timespec='microseconds')},{seconds[i]:.6f}")
    return "\n".join(rows) + "\n"


def gssi_date(when: datetime.datetime) -> bytes:
    """Return GSSI's 32-bit date: s/2, min, h, day, month, year − 1980 from the low bits up."""
    when = when.astimezone(datetime.timezone.utc)
    value = (
        when.second // 2
        | when.minute << 5
        | when.hour << 11
        | when.day << 16
        | when.month << 21
        | (when.year - 1980) << 25
    )
    return struct.pack("<I", value)


def dzt_header(line: RadarLine, name: str) -> bytes:
    """Return the 1024-byte header of ``line``'s DZT (GSSI's field offsets, one channel)."""
    samples = line.data.shape[0] + DZT_LEAD
    window = samples * line.dt  # two-way time of the whole scan [s]
    per_unit = 1.0 / line.trace_interval
    speed = C0 / np.sqrt(line.permittivity)
    text = f"slung survey radargram {name}: gprMax, first trace {line.utc[0].isoformat()}"
    header = bytearray(DZT_HEADER)
    struct.pack_into("<5h", header, 0, 0x00FF, DZT_HEADER, samples, 32, DZT_LEAD)
    scans_per_second, scans_per_metre = (0.0, per_unit) if line.by_distance else (per_unit, 0.0)
    struct.pack_into(
        "<5fh", header, 10, scans_per_second, scans_per_metre, 0.0, 0.0, window * 1e9, 0
    )
    header[32:36] = header[36:40] = gssi_date(line.utc[0])
    struct.pack_into("<7h", header, 40, 0, 0, 128, len(text), 0, 0, 1)
    struct.pack_into("<3f", header, 54, line.permittivity, 0.0, speed * window / 2.0)
    header[98:112] = f"{line.frequency / 1e6:.0f}MHz".encode().ljust(14, b"\0")
    header[113] = DZT_SYNTHETIC << 3 | 2  # system, and "GPS-capable" (positions in a DZG)
    header[114:126] = name.encode()[:12].ljust(12, b"\0")
    header[128 : 128 + len(text)] = text.encode()
    return bytes(header)


def peak(line: RadarLine) -> float:
    """Return the largest |sample| of ``line`` (1 for an all-zero one): the files' full scale."""
    return float(np.max(np.abs(line.data))) or 1.0


def dzt_bytes(line: RadarLine, name: str) -> bytes:
    """Return ``line`` as a DZT file: header, then each scan's number, mark 0 and samples."""
    scans = np.zeros((line.data.shape[0] + DZT_LEAD, line.data.shape[1]), dtype="<i4")
    scans[0] = line.trace
    scans[DZT_LEAD:] = np.round(line.data / peak(line) * DZT_FULL_SCALE)
    return dzt_header(line, name) + scans.T.tobytes()


def write_radar_line(line: RadarLine, folder: pathlib.Path, name: str) -> list[pathlib.Path]:
    """Write ``name``.rd3/.rad/.DZT/.traces.csv into ``folder``, each whole or not at all."""
    folder.mkdir(parents=True, exist_ok=True)
    counts = np.round(line.data / peak(line) * FULL_SCALE).astype("<i2")
    contents = {
        folder / f"{name}.rd3": counts.T.tobytes(),  # trace after trace
        folder / f"{name}.rad": rad_text(line, name).encode(),
        folder / f"{name}.DZT": dzt_bytes(line, name),
        folder / f"{name}.traces.csv": table_text(line).encode(),
    }
    for path, data in contents.items():
        partial = path.with_name(path.name + ".partial")
        partial.write_bytes(data)
        partial.replace(path)
    return list(contents)


def rad_path(path: str | pathlib.Path) -> pathlib.Path:
    """Return the ``.rad`` of a radar file named by its .rad, .rd3 or stem."""
    path = pathlib.Path(path)
    if path.suffix.lower() in (".rad", ".rd3"):
        return path.with_suffix(".rad")
    return path.with_name(path.name + ".rad")


def radar_files(path: str | pathlib.Path) -> list[pathlib.Path]:
    """Return the ``.rad`` files of a radar file or of a folder of them (sorted)."""
    path = pathlib.Path(path)
    if path.is_dir():
        found = sorted(path.glob("*.rad"))
        if not found:
            raise RadarFileError(f"{path}: a folder without radar files (.rad/.rd3)")
        return found
    rad = rad_path(path)
    if not rad.exists():
        raise RadarFileError(f"{path}: no such radar file (looked for {rad})")
    return [rad]


def _header(rad: pathlib.Path) -> dict[str, str]:
    fields = {}
    for row in rad.read_text(errors="replace").splitlines():
        if ":" in row:
            key, value = row.split(":", 1)
            fields[key.strip()] = value.strip()
    return fields


def check_dzt(dzt: pathlib.Path, samples: int, traces: int) -> None:
    """Refuse a DZT beside the RD3 that is not its radargram or is truncated (none is fine)."""
    if not dzt.exists():
        return
    head = dzt.read_bytes()[:DZT_HEADER]
    fields = struct.unpack_from("<5h", head) if len(head) == DZT_HEADER else None
    if fields is None or fields[0] != 0x00FF or fields[2:4] != (samples + DZT_LEAD, 32):
        raise RadarFileError(f"{dzt}: not a one-channel 32-bit DZT of this radargram's samples")
    size = dzt.stat().st_size
    if size != DZT_HEADER + 4 * (samples + DZT_LEAD) * traces:
        raise RadarFileError(
            f"{dzt}: holds {size} bytes, {traces} scans of {samples + DZT_LEAD} samples need "
            f"{DZT_HEADER + 4 * (samples + DZT_LEAD) * traces} (truncated or not this file's)"
        )


def read_trace_table(rad: pathlib.Path) -> tuple[np.ndarray, list[datetime.datetime]]:
    """Return a radar file's trace numbers and UTC stamps, checked against its header and data.

    Raises ``RadarFileError`` when the table is missing or unreadable, or when the header, the
    ``.rd3``, the ``.DZT`` (when there is one) and the table disagree on the number of traces
    (a truncated or mixed-up file).
    """
    table = rad.with_suffix(".traces.csv")
    header = _header(rad)
    try:
        samples, traces = int(header["SAMPLES"]), int(header["LAST TRACE"])
    except (KeyError, ValueError) as exc:
        raise RadarFileError(f"{rad}: not a RAMAC header (SAMPLES, LAST TRACE): {exc}") from exc
    rd3 = rad.with_suffix(".rd3")
    size = rd3.stat().st_size if rd3.exists() else -1
    if size != 2 * samples * traces:
        raise RadarFileError(
            f"{rd3}: holds {max(size, 0)} bytes, the header's {traces} traces of {samples} "
            f"samples need {2 * samples * traces} (truncated or not this header's data)"
        )
    check_dzt(rad.with_suffix(".DZT"), samples, traces)
    if not table.exists():
        raise RadarFileError(f"{rad}: no trace table {table.name} (trace,utc,time_s) beside it")
    numbers, stamps = [], []
    for row in table.read_text().splitlines()[1:]:
        if not row.strip():
            continue
        try:
            number, utc, _ = row.split(",")
            numbers.append(int(number))
            stamp = datetime.datetime.fromisoformat(utc)
        except ValueError as exc:
            raise RadarFileError(f"{table}: unreadable row '{row}'") from exc
        stamps.append(stamp if stamp.tzinfo else stamp.replace(tzinfo=datetime.timezone.utc))
    if len(numbers) != traces:
        raise RadarFileError(
            f"{table}: {len(numbers)} traces, but {rad.name} declares {traces}: the table is "
            "not this file's"
        )
    return np.array(numbers), stamps
