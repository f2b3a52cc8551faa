"""A lockstep stream's publisher that holds its first messages until its readers have matched."""

from __future__ import annotations

import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node


class HeldPublisher:
    """Publish through ``publisher`` once it has ``readers`` matched subscriptions.

    A reliable, volatile reader that matches late misses what was sent before; in a lockstep
    run a node that starts sending (the VLP-16's clouds, the tracker's detections) before the
    run's recorder has matched it would leave a bag without its first messages (seen on a loaded
    machine: three detections). Until ``readers`` have matched, messages are queued and then
    sent in order; after ``hold_s`` wall seconds they go out anyway (``released_unmatched``
    counts them, with a warning). ``readers`` 0: no wait (live sensors, ``ros2 run``).
    """

    def __init__(self, node: Node, publisher, readers: int, hold_s: float = 5.0):
        self._node, self._publisher = node, publisher
        self._readers, self._hold_s = readers, hold_s
        self._queue: list = []
        self._held_since: float | None = None
        self.released_unmatched = 0
        self._timer = (
            node.create_timer(0.02, self._flush, clock=Clock(clock_type=ClockType.STEADY_TIME))
            if readers > 0
            else None
        )

    def publish(self, message) -> None:
        """Send ``message`` now, or queue it behind the held ones until the readers match."""
        if self._timer is None:
            self._publisher.publish(message)
            return
        self._queue.append(message)
        self._flush()

    def _flush(self) -> None:
        if self._timer is None or not self._queue:
            return
        now = time.monotonic()
        self._held_since = self._held_since if self._held_since is not None else now
        matched = self._publisher.get_subscription_count() >= self._readers
        if not matched and now - self._held_since < self._hold_s:
            return
        if not matched:
            self.released_unmatched += len(self._queue)
            self._node.get_logger().warn(
                f"{self._publisher.topic_name}: {self._readers} reader(s) not matched after "
                f"{self._hold_s:g} s; sending {len(self._queue)} held message(s) anyway"
            )
        for message in self._queue:
            self._publisher.publish(message)
        self._queue.clear()
        if matched:
            self._node.destroy_timer(self._timer)
            self._timer = None  # matched once: straight through from now on
