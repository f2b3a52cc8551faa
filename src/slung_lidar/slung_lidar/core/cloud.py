"""The velodyne driver's PointCloud2 point layout as a numpy structured dtype, ROS-free.

x, y, z, intensity: float32 at offsets 0, 4, 8, 12; ring: uint16 at 16; time: float32 at 18
(seconds from the start of the scan); point_step 22 (docs/thesis-reference.md, "VLP-16").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

POINT_DTYPE = np.dtype(
    {
        "names": ["x", "y", "z", "intensity", "ring", "time"],
        "formats": ["<f4", "<f4", "<f4", "<f4", "<u2", "<f4"],
        "offsets": [0, 4, 8, 12, 16, 18],
        "itemsize": 22,
    }
)
#: sensor_msgs/PointField datatypes used here
FLOAT32, UINT16 = 7, 4
FIELDS = (
    ("x", 0, FLOAT32),
    ("y", 4, FLOAT32),
    ("z", 8, FLOAT32),
    ("intensity", 12, FLOAT32),
    ("ring", 16, UINT16),
    ("time", 18, FLOAT32),
)
_NUMPY_OF = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}


class CloudFormatError(ValueError):
    """The cloud's layout cannot be read as x, y, z points."""


def pack(points: np.ndarray, intensity: np.ndarray, ring: np.ndarray, time: np.ndarray) -> bytes:
    """One buffer of ``len(points)`` records in the driver layout."""
    out = np.empty(len(points), dtype=POINT_DTYPE)
    out["x"], out["y"], out["z"] = points[:, 0], points[:, 1], points[:, 2]
    out["intensity"], out["ring"], out["time"] = intensity, ring, time
    return out.tobytes()


@dataclass(frozen=True)
class FieldSpec:
    """A PointField as plain data."""

    name: str
    offset: int
    datatype: int
    count: int = 1


def unpack(
    data: bytes,
    fields: list[FieldSpec],
    point_step: int,
    width: int,
    height: int,
    is_bigendian: bool = False,
) -> np.ndarray:
    """Return a structured array with at least x, y, z (float) from a PointCloud2's parts.

    Raises ``CloudFormatError`` (with the reason) for missing x/y/z, a field outside the point,
    or a data length that does not match width × height × point_step.
    """
    names = {f.name: f for f in fields}
    missing = [n for n in ("x", "y", "z") if n not in names]
    if missing:
        raise CloudFormatError(f"cloud has no {', '.join(missing)} field(s)")
    formats, offsets, kept = [], [], []
    for f in fields:
        if f.datatype not in _NUMPY_OF or f.count != 1:
            if f.name in ("x", "y", "z"):
                raise CloudFormatError(
                    f"field {f.name} has unsupported datatype {f.datatype} / count {f.count}"
                )
            continue
        size = int(_NUMPY_OF[f.datatype][1])
        if f.offset < 0 or f.offset + size > point_step:
            raise CloudFormatError(
                f"field {f.name} at offset {f.offset} does not fit in point_step {point_step}"
            )
        kept.append(f.name)
        formats.append((">" if is_bigendian else "<") + _NUMPY_OF[f.datatype])
        offsets.append(f.offset)
    count = width * height
    if point_step <= 0 or len(data) != count * point_step:
        raise CloudFormatError(
            f"data has {len(data)} bytes, expected width*height*point_step = "
            f"{width}*{height}*{point_step}"
        )
    dtype = np.dtype(
        {"names": kept, "formats": formats, "offsets": offsets, "itemsize": point_step}
    )
    return np.frombuffer(data, dtype=dtype, count=count)
