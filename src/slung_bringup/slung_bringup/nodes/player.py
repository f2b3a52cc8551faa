"""``slung_bringup player`` (``slung bag play BAG``): a bag on its topics, with /clock.

Messages go out raw (the recorded CDR), in log-time order, at ``rate`` × the recorded speed;
``/clock`` follows the log time, so nodes with ``use_sim_time`` (the ``ekf`` node itself) run on
the bag's time. ``exclude`` leaves topics out (e.g. the recorded estimates when re-estimating).
"""

from __future__ import annotations

import pathlib
import time

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from rosgraph_msgs.msg import Clock

from slung_bringup.core.bagio import read_raw
from slung_bringup.core.topics import GRAPH_TOPICS, import_message_class
from slung_model.parameters import ParameterRangeError, ParamSpec
from slung_ros.executors import run_node
from slung_ros.guarded import GuardedNode
from slung_ros.parameters import declare_parameters
from slung_ros.qos import CLOCK_QOS
from slung_ros.stamps import to_time_msg

PLAYER_PARAMETERS = (
    ParamSpec("bag", "", "rosbag2 directory to play"),
    ParamSpec("rate", 1.0, "playback speed relative to the recording", 0.01, 100.0),
    ParamSpec("exclude", [""], "topics not to publish"),
    ParamSpec("clock", True, "publish /clock from the log time"),
    ParamSpec(
        "start_delay",
        1.0,
        "wall seconds to wait for subscribers before the first message",
        0.0,
        60.0,
    ),
)


class PlayerNode(GuardedNode):
    """Bag → publishers (one per topic, the recorded type, reliable with a deep queue)."""

    NODE_NAME = "player"
    MAX_PER_TICK = 50  # messages per 1 ms tick at most

    def __init__(self, **node_kwargs):
        super().__init__(self.NODE_NAME, **node_kwargs)
        p = declare_parameters(self, PLAYER_PARAMETERS)
        bag = pathlib.Path(p["bag"])
        if not p["bag"] or not bag.exists():
            raise ParameterRangeError(
                f"parameter 'bag' must name an existing bag, got '{p['bag']}'"
            )
        exclude = set(p["exclude"]) - {""}
        messages = [m for m in read_raw(bag) if m[0] not in exclude and m[0] != "/clock"]
        latched = {t.name.lstrip("/") for t in GRAPH_TOPICS if t.qos.transient_local}
        self._pubs = {}
        unplayable: dict[str, str] = {}
        for topic, msgtype, _, _ in messages:
            if topic in self._pubs or topic in unplayable:
                continue
            try:
                cls = import_message_class(msgtype)
            except (ImportError, AttributeError) as exc:
                unplayable[topic] = f"{msgtype} ({exc})"
                continue
            if topic not in self._pubs:
                qos = QoSProfile(
                    history=HistoryPolicy.KEEP_LAST,
                    depth=1000,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL
                    if topic.lstrip("/") in latched
                    else DurabilityPolicy.VOLATILE,
                )
                self._pubs[topic] = self.create_publisher(cls, topic, qos)
        if unplayable:  # e.g. /tf: no tf2_msgs Python package comes with the ROS wheels
            self.get_logger().warn(
                "not played, no Python message type here: "
                + ", ".join(f"{t}: {why}" for t, why in unplayable.items())
            )
        self._messages = [m for m in messages if m[0] in self._pubs]
        self._clock_pub = self.create_publisher(Clock, "/clock", CLOCK_QOS) if p["clock"] else None
        self._rate = p["rate"]
        self._next = 0
        self._t0_log = self._messages[0][2] if self._messages else 0
        self._t0_wall = time.monotonic() + p["start_delay"]
        self.done = Future()
        self.published = 0
        self._timer = self.create_timer(0.001, self._tick)
        self.get_logger().info(
            f"player ready: {len(self._messages)} messages on {len(self._pubs)} topics "
            f"from {bag}, rate {self._rate}"
        )

    def _tick(self) -> None:
        elapsed = time.monotonic() - self._t0_wall
        if elapsed < 0.0:
            return
        due = self._t0_log + int(elapsed * self._rate * 1e9)
        last_log = None
        budget = self.MAX_PER_TICK
        while (
            self._next < len(self._messages)
            and self._messages[self._next][2] <= due
            and budget > 0
        ):
            budget -= 1
            topic, _, log_ns, raw = self._messages[self._next]
            if self._clock_pub is not None and log_ns != last_log:
                self._clock_pub.publish(Clock(clock=to_time_msg(log_ns)))
                last_log = log_ns
            self._pubs[topic].publish(raw)
            self._next += 1
            self.published += 1
        if budget == 0 and self._next < len(self._messages):
            # behind schedule (a slow subscriber in this executor): slip instead of bursting, so
            # no subscriber's queue overflows
            lag_s = (due - self._messages[self._next][2]) * 1e-9 / self._rate
            self._t0_wall += lag_s
        if self._next >= len(self._messages) and not self.done.done():
            self._timer.cancel()
            self.get_logger().info(f"played {self.published} messages")
            self.done.set_result(self.published)


def main(args=None) -> int:
    """``ros2 run slung_bringup player --ros-args -p bag:=DIR``."""
    return run_node(PlayerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
