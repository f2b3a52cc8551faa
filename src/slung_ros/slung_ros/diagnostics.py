"""One node's health on ``/diagnostics``."""

from __future__ import annotations

from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from .qos import DIAGNOSTICS_QOS
from .stamps import to_time_msg


class Diagnostics:
    """Publishes one ``DiagnosticStatus`` of this node on ``/diagnostics``."""

    OK = DiagnosticStatus.OK
    WARN = DiagnosticStatus.WARN
    ERROR = DiagnosticStatus.ERROR

    def __init__(self, node: Node, hardware_id: str = "slung"):
        self._node = node
        self._pub = node.create_publisher(DiagnosticArray, "/diagnostics", DIAGNOSTICS_QOS)
        self._name = f"{node.get_namespace().rstrip('/')}/{node.get_name()}".lstrip("/")
        self._hardware_id = hardware_id
        self._last_stamp_ns = 0

    def publish(self, stamp_ns: int, level: bytes, message: str, values: dict[str, Any]) -> None:
        """Publish ``level`` (OK/WARN/ERROR), a one-line ``message`` and key/value counters.

        A node's guarded callback errors (``slung_ros.guarded``) are added to the values, and
        while there are any the level is at least WARN.
        """
        self._last_stamp_ns = max(self._last_stamp_ns, stamp_ns)
        errors = getattr(self._node, "callback_errors", 0)
        if errors:
            values = dict(
                values,
                callback_errors=errors,
                last_callback_error=self._node.last_callback_error,
            )
            level = max(level, self.WARN)
        status = DiagnosticStatus(
            level=level,
            name=self._name,
            message=message,
            hardware_id=self._hardware_id,
            values=[KeyValue(key=str(k), value=str(v)) for k, v in values.items()],
        )
        array = DiagnosticArray(status=[status])
        array.header.stamp = to_time_msg(stamp_ns)
        self._pub.publish(array)

    def report_error(self, text: str, values: dict[str, Any] | None = None) -> None:
        """Publish an ERROR now, stamped as the last status was (something just failed)."""
        self.publish(self._last_stamp_ns, self.ERROR, text, values or {})
