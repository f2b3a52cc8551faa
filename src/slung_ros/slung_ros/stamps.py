"""Conversions between ``builtin_interfaces/Time`` and integer nanoseconds."""

from __future__ import annotations

from builtin_interfaces.msg import Time


def to_time_msg(time_ns: int) -> Time:
    """``builtin_interfaces/Time`` from integer nanoseconds."""
    return Time(sec=int(time_ns // 1_000_000_000), nanosec=int(time_ns % 1_000_000_000))


def from_time_msg(stamp: Time) -> int:
    """Integer nanoseconds from ``builtin_interfaces/Time``."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
