"""In-process ROS test harness shared by the packages' tests (not used by the nodes).

Each harness owns its own rclpy ``Context`` on its own domain id, an executor and a ``probe``
node for publishing and subscribing, so tests never see each other's traffic.
"""

from __future__ import annotations

import itertools
import os
import time
from typing import Callable

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from . import domains

_domain_counter = itertools.count()


def _next_domain_id() -> int:
    # within ``domains.span()`` (away from the default 0), different per process and harness
    return domains.domain_at(os.getpid() * 7 + next(_domain_counter))


class RosHarness:
    """Context + executor + probe node; ``close()`` tears everything down."""

    def __init__(self) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=_next_domain_id())
        self.executor = SingleThreadedExecutor(context=self.context)
        self.probe = rclpy.create_node("probe", context=self.context)
        self.executor.add_node(self.probe)
        self._nodes: list[Node] = [self.probe]

    def add(self, node: Node) -> Node:
        """Spin ``node`` with the harness executor."""
        self.executor.add_node(node)
        self._nodes.append(node)
        return node

    def spin_for(self, seconds: float) -> None:
        """Process callbacks for ``seconds`` of wall time."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def spin_until(self, predicate: Callable[[], bool], timeout: float = 10.0) -> bool:
        """Process callbacks until ``predicate()`` holds; False if ``timeout`` (wall s) passed."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return predicate()

    def wait_for_match(self, publisher, subscriptions: int = 1, timeout: float = 10.0) -> bool:
        """Wait until ``publisher`` has at least ``subscriptions`` matched subscribers."""
        return self.spin_until(
            lambda: publisher.get_subscription_count() >= subscriptions, timeout
        )

    def close(self) -> None:
        """Destroy every node and shut the context down."""
        for node in reversed(self._nodes):
            self.executor.remove_node(node)
            node.destroy_node()
        self.executor.shutdown()
        rclpy.try_shutdown(context=self.context)
