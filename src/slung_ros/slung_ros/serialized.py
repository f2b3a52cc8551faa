"""The lockstep topics' messages as serialized bytes: publish and read without rclpy's conversion.

rclpy converts every published message from Python to C and every received one from C to
Python (``bench/publish.py`` measures a publish both ways).
The loop's 1 kHz messages have a fixed layout once their strings are fixed, so a ``FixedLayout``
keeps the CDR bytes of a template message and the byte offsets of the fields that change (a
stamp, float64 fields and arrays, a bool): a publisher patches a copy of the template with
``struct.pack_into`` and publishes the bytes (rclpy's ``publish`` takes serialized messages), a
``raw=True`` subscriber reads the fields with ``struct.unpack_from``.

The offsets are not written by hand: they are found by serializing the template with a distinct
sentinel value in each field and locating it, and the layout checks itself at construction
(encode a sample, deserialize it with rclpy, compare). Bytes of another layout (e.g. another
``frame_id`` from a different publisher) are read through rclpy's ``deserialize_message``
instead; bytes rclpy cannot read raise ``ValueError``.
"""

from __future__ import annotations

import math
import struct
from typing import Any

from rclpy.serialization import deserialize_message, serialize_message

STAMP = "header.stamp"
_STAMP = struct.Struct("<iI")


def _get(message: Any, path: str) -> Any:
    for name in path.split("."):
        message = getattr(message, name)
    return message


def _set(message: Any, path: str, value: Any) -> None:
    *parents, name = path.split(".")
    for parent in parents:
        message = getattr(message, parent)
    setattr(message, name, value)


class FixedLayout:
    """Offsets of ``fields`` in the CDR of ``template`` (a message whose strings stay fixed).

    ``fields``: ``"header.stamp"`` (read and written as integer nanoseconds), dotted paths of
    float64 fields (``"orientation.w"``) or float64 arrays given as ``(path, length)``, and bool
    fields given as ``(path, "bool")``. Values go in and come out in the order of ``fields``,
    an array as a list.
    """

    def __init__(self, template: Any, fields: list):
        self.type = type(template)
        self.fields = [f if isinstance(f, tuple) else (f, 1) for f in fields]
        self._bytes = serialize_message(template)
        self._codecs = [self._locate(path, kind) for path, kind in self.fields]
        self._check()
        self.slow_reads = 0  # messages read through rclpy (another layout)

    # Construction ------------------------------------------------------------------------
    def _locate(self, path: str, kind) -> tuple[int, struct.Struct, str]:
        probe = deserialize_message(self._bytes, self.type)
        if path == STAMP:
            stamp = _get(probe, path)
            stamp.sec, stamp.nanosec = 0x1A2B3C4D, 0x0F1E2D3C
            return self._offset(probe, _STAMP.pack(0x1A2B3C4D, 0x0F1E2D3C)), _STAMP, "stamp"
        if kind == "bool":
            _set(probe, path, True)
            marked = serialize_message(probe)
            _set(probe, path, False)
            plain = serialize_message(probe)
            [offset] = [i for i, (a, b) in enumerate(zip(marked, plain)) if a != b]
            return offset, struct.Struct("<?"), "bool"
        sentinels = [math.pi * 1e-200 * (k + 2) for k in range(kind)]
        _set(probe, path, sentinels if kind > 1 else sentinels[0])
        packed = struct.pack(f"<{kind}d", *sentinels)
        codec = struct.Struct(f"<{kind}d")
        return self._offset(probe, packed), codec, "array" if kind > 1 else "d"

    def _offset(self, probe: Any, packed: bytes) -> int:
        data = serialize_message(probe)
        offset = data.find(packed)
        if offset < 0 or data.find(packed, offset + 1) >= 0 or len(data) != len(self._bytes):
            raise ValueError(f"{self.type.__name__}: a field is not at one fixed place in the CDR")
        return offset

    def _check(self) -> None:
        """Encode a sample, read it back with rclpy: the layout must give the same fields."""
        sample = []
        for k, (path, kind) in enumerate(self.fields):
            if path == STAMP:
                sample.append(1_234_567_890_123 + k)
            elif kind == "bool":
                sample.append(True)
            elif kind > 1:
                sample.append([0.25 * (k + j + 1) for j in range(kind)])
            else:
                sample.append(-0.5 * (k + 1))
        if self.read(self.encode(*sample)) != sample or self._slow_read(self.encode(*sample)) != (
            sample
        ):
            raise ValueError(f"{self.type.__name__}: the fixed layout does not round-trip")

    # Use ---------------------------------------------------------------------------------
    def encode(self, *values) -> bytes:
        """Return the template's bytes with ``values`` (in the order of ``fields``) written in."""
        buffer = bytearray(self._bytes)
        for (offset, codec, kind), value in zip(self._codecs, values):
            if kind == "stamp":
                codec.pack_into(buffer, offset, *divmod(int(value), 1_000_000_000))
            elif kind == "array":
                codec.pack_into(buffer, offset, *value)
            else:
                codec.pack_into(buffer, offset, value)
        return bytes(buffer)

    def read(self, data: bytes) -> list:
        """Return the fields of serialized ``data`` (``ValueError`` if rclpy cannot read it)."""
        if not self._same_layout(data):
            self.slow_reads += 1
            return self._slow_read(data)
        values = []
        for offset, codec, kind in self._codecs:
            fields = codec.unpack_from(data, offset)
            if kind == "stamp":
                values.append(fields[0] * 1_000_000_000 + fields[1])
            elif kind == "array":
                values.append(list(fields))
            else:
                values.append(fields[0])
        return values

    def _same_layout(self, data: bytes) -> bool:
        """Whether ``data`` has the template's encapsulation kind and ``frame_id`` length.

        The header's string is the only one before the fields, so with its length the offsets
        are the template's. DDS may pad the payload to a multiple of 4 bytes and say so in the
        encapsulation options (bytes 2-3): up to 3 more bytes than rclpy's own serialization.
        """
        extra = len(data) - len(self._bytes)
        return (
            0 <= extra <= 3 and data[:2] == self._bytes[:2] and data[12:16] == self._bytes[12:16]
        )

    def _slow_read(self, data: bytes) -> list:
        try:
            message = deserialize_message(data, self.type)
        except Exception as exc:  # rclpy raises its own error types for bad CDR
            raise ValueError(f"not a serialized {self.type.__name__}: {exc}") from exc
        values = []
        for path, kind in self.fields:
            value = _get(message, path)
            if path == STAMP:
                values.append(value.sec * 1_000_000_000 + value.nanosec)
            elif kind == "bool":
                values.append(bool(value))
            elif kind > 1:
                values.append([float(v) for v in value])
            else:
                values.append(float(value))
        return values


#: sensor_msgs/Imu as the plant publishes it: stamp, orientation w x y z, body rates, acceleration
IMU_FIELDS = [
    STAMP,
    "orientation.w",
    "orientation.x",
    "orientation.y",
    "orientation.z",
    "angular_velocity.x",
    "angular_velocity.y",
    "angular_velocity.z",
    "linear_acceleration.x",
    "linear_acceleration.y",
    "linear_acceleration.z",
]
#: geometry_msgs/WrenchStamped of the controller: stamp, thrust, torques (force x, y stay zero)
WRENCH_FIELDS = [
    STAMP,
    "wrench.force.z",
    "wrench.torque.x",
    "wrench.torque.y",
    "wrench.torque.z",
]
#: slung_msgs/MotorCommand: stamp, the four throttles, saturated
MOTOR_FIELDS = [STAMP, ("throttle", 4), ("saturated", "bool")]
