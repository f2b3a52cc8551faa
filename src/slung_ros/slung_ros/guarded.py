"""Nodes whose callbacks never let an exception escape: rejected, counted, reported.

An exception that leaves an rclpy callback ends the executor's spin and, with it, the process
and every node composed in it (a recorder in the same container loses its bag). ``GuardedNode``
wraps every subscription and timer callback it creates: an exception is logged with its
traceback, counted (``callback_errors``, ``last_callback_error``), reported on ``/diagnostics``
by the node's ``Diagnostics`` at ERROR, and handed to ``on_callback_error`` — where a node
resets what the failure may have left inconsistent (the EKF restarts its filter). The node then
carries on with the next message.
"""

from __future__ import annotations

import time
import traceback
from typing import Any, Callable

from rclpy.node import Node


class GuardedNode(Node):
    """``rclpy.node.Node`` whose subscription and timer callbacks are guarded."""

    #: wall seconds between two ERROR statuses of failed callbacks (the count is in every status)
    REPORT_EVERY_S = 1.0

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.callback_errors = 0
        self.last_callback_error = ""
        self._reported_at = -float("inf")
        super().__init__(*args, **kwargs)

    def create_subscription(self, msg_type, topic, callback, qos_profile, **kwargs):
        """``Node.create_subscription`` with ``callback`` guarded."""
        guarded = self._guarded(callback, f"a message on {topic}")
        return super().create_subscription(msg_type, topic, guarded, qos_profile, **kwargs)

    def create_timer(self, timer_period_sec, callback, *args, **kwargs):
        """``Node.create_timer`` with ``callback`` guarded."""
        name = getattr(callback, "__name__", "timer")
        guarded = self._guarded(callback, f"timer {name}")
        return super().create_timer(timer_period_sec, guarded, *args, **kwargs)

    def _guarded(self, callback: Callable, what: str) -> Callable:
        def run(*args: Any) -> Any:
            try:
                return callback(*args)
            except Exception as exc:  # noqa: BLE001 - the guard's job: nothing escapes
                self._callback_failed(what, exc)
                return None

        return run

    def _callback_failed(self, what: str, exc: Exception) -> None:
        self.callback_errors += 1
        self.last_callback_error = f"{what}: {type(exc).__name__}: {exc}"
        self.get_logger().error(
            f"rejected {self.last_callback_error} (callback error {self.callback_errors}; "
            f"carrying on)\n{traceback.format_exc(limit=6)}",
            throttle_duration_sec=1.0,
        )
        diagnostics = getattr(self, "_diag", None)
        now = time.monotonic()
        if diagnostics is not None and now - self._reported_at >= self.REPORT_EVERY_S:
            self._reported_at = now
            diagnostics.report_error(self.last_callback_error)
        self.on_callback_error(exc)

    def on_callback_error(self, exc: Exception) -> None:
        """Reset what a failed callback may have left inconsistent (nothing by default)."""
