"""``slung_bringup recorder``: records topics raw (CDR) into a rosbag2 MCAP bag with rosbags.

Parameters ``topics`` and ``types`` list what to record (defaults: the whole graph, see
docs/architecture.md); relative names follow the node's namespace. The bag is closed cleanly on
SIGINT/SIGTERM; if the process is killed, every completed chunk is already on disk (``BagWriter``).
A write that fails (a full disk: ENOSPC, a lost mount) stops the recording: the recorder says
what failed and how much it kept, sets ``failure`` and ends its process with exit code 1, so that
the run ends instead of pacing on a recorder that records nothing.
"""

from __future__ import annotations

import datetime
import pathlib

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rclpy.task import Future
from std_msgs.msg import Header, String

from slung_bringup.core.bagio import BagWriter, QosSpec, typestore
from slung_bringup.core.scene import SUBSURFACE_PARAMETER, SceneWriter, source_kind
from slung_bringup.core.topics import (
    CUSTOM_DATA_KEY,
    GRAPH_TOPICS,
    PARAMETERS_TOPIC,
    PARAMETERS_TYPE,
    import_message_class,
)
from slung_model.parameters import ParameterRangeError, ParamSpec, physical
from slung_model.terrain import TERRAIN_PARAMETERS
from slung_ros.executors import QuietClock, run_node
from slung_ros.guarded import GuardedNode
from slung_ros.parameters import declare_parameters
from slung_ros.qos import LATCHED_QOS, LOCKSTEP_QOS
from slung_ros.stamps import to_time_msg

RECORDER_PARAMETERS = (
    ParamSpec("output", "", "bag directory to create (default bags/slung-<date-time>)"),
    ParamSpec("topics", [t.name for t in GRAPH_TOPICS], "topics to record"),
    ParamSpec(
        "types", [t.msgtype for t in GRAPH_TOPICS], "their types, pkg/msg/Type, one per topic"
    ),
    ParamSpec(
        "reliable", True, "subscribe reliably (lockstep); false matches best-effort publishers too"
    ),
    ParamSpec(
        "scene",
        True,
        "also record /slung/scene/markers, computed from the state, setpoint and estimate streams",
    ),
    *physical("box_size", "cable_length", *TERRAIN_PARAMETERS),
    SUBSURFACE_PARAMETER,
    ParamSpec(
        "configuration",
        "",
        "the run's configuration (YAML): recorded on /slung/parameters and in metadata.yaml",
    ),
)


class RecorderNode(GuardedNode):
    """Raw subscriptions → ``BagWriter``."""

    NODE_NAME = "recorder"

    def __init__(self, **node_kwargs):
        super().__init__(self.NODE_NAME, **node_kwargs)
        p = declare_parameters(self, RECORDER_PARAMETERS)
        if len(p["topics"]) != len(p["types"]):
            raise ParameterRangeError("parameters 'topics' and 'types' must have the same length")
        output = p["output"] or f"bags/slung-{datetime.datetime.now():%Y%m%d-%H%M%S}"
        self.path = pathlib.Path(output)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.writer = BagWriter(self.path)
        self.failure: str | None = None  # why the recording stopped early (a write failed)
        self.done = Future()  # completed when it did: the process ends (``run_node``)
        self.exit_when_done = True
        self.quiet = QuietClock()  # the runner drains the recorder until nothing comes
        # the newest state recorded: a lockstep plant with max_lead stays within reach of it
        self._progress = self.create_publisher(Header, "slung/recorder/progress", LOCKSTEP_QOS)
        self.scene = (
            SceneWriter.from_values(self.writer, p, transforms=False) if p["scene"] else None
        )
        known = {t.name: t.qos for t in GRAPH_TOPICS}
        for name, msgtype in zip(p["topics"], p["types"]):
            try:
                cls = import_message_class(msgtype)
            except (ImportError, AttributeError, ValueError) as exc:
                raise ParameterRangeError(
                    f"parameter 'types': cannot import '{msgtype}': {exc}"
                ) from exc
            resolved = self.resolve_topic_name(name)
            offered = known.get(name, QosSpec(depth=200))
            self.writer.add_topic(resolved, msgtype, offered)
            qos = QoSProfile(
                history=HistoryPolicy.KEEP_LAST,
                depth=max(offered.depth, 10000),
                reliability=ReliabilityPolicy.RELIABLE
                if p["reliable"]
                else ReliabilityPolicy.BEST_EFFORT,
                durability=DurabilityPolicy.TRANSIENT_LOCAL
                if offered.transient_local
                else DurabilityPolicy.VOLATILE,
            )
            kind = source_kind(resolved) if self.scene is not None else None
            self.create_subscription(
                cls, resolved, self._callback(resolved, msgtype, kind), qos, raw=True
            )
        if p["configuration"]:
            self._record_configuration(p["configuration"])
        self.get_logger().info(f"recorder ready: {len(p['topics'])} topics -> {self.path}")

    def _record_configuration(self, text: str) -> None:
        """Keep the run's configuration in the bag (first message, custom_data) and latch it."""
        message = String(data=text)
        self.writer.add_topic(PARAMETERS_TOPIC, PARAMETERS_TYPE, QosSpec(True, True, 1))
        self.writer.write(PARAMETERS_TOPIC, 0, serialize_message(message))
        self.writer.set_custom_data(CUSTOM_DATA_KEY, text)
        self._parameters_pub = self.create_publisher(String, PARAMETERS_TOPIC, LATCHED_QOS)
        self._parameters_pub.publish(message)

    def _callback(self, topic: str, msgtype: str, scene_kind: str | None):
        clock = self.get_clock()
        store = typestore()
        is_state = topic == self.resolve_topic_name("slung/state")

        def on_message(data: bytes) -> None:
            self.quiet.tick()
            if self.writer is not None:
                now = clock.now().nanoseconds
                try:
                    self.writer.write(topic, now, data)
                except OSError as exc:
                    self._write_failed(exc, now)
                    return
                if scene_kind is not None or is_state:
                    msg = store.deserialize_cdr(data, msgtype)
                    if scene_kind is not None:
                        self.scene.take(scene_kind, now, msg)
                    if is_state:
                        stamp = msg.header.stamp
                        self._progress.publish(
                            Header(stamp=to_time_msg(stamp.sec * 1_000_000_000 + stamp.nanosec))
                        )

        return on_message

    def _write_failed(self, exc: OSError, now_ns: int) -> None:
        """Stop recording after a failed write: say what failed and what the bag keeps."""
        kept = sum(self.writer.counts.values())
        reason = (exc.strerror or str(exc)).lower()
        self.failure = (
            f"{reason} writing {self.path} at t={now_ns * 1e-9:.2f} s: recording stopped, "
            f"{kept} messages kept (slung bag reindex makes the bag readable once there is room)"
        )
        self.get_logger().error(self.failure)
        try:
            self.writer.close()
        except OSError:  # the disk is still full: the stream up to the failure stays as it is
            pass
        self.writer = None
        if not self.done.done():
            self.done.set_result("failed")

    def close(self) -> None:
        """Finish the bag (idempotent)."""
        if self.writer is not None:
            self.writer.close()
            self.get_logger().info(
                f"bag closed: {self.path} ({sum(self.writer.counts.values())} messages)"
            )
            self.writer = None

    def destroy_node(self) -> None:
        self.close()
        super().destroy_node()


def main(args=None) -> int:
    """``ros2 run slung_bringup recorder``."""
    return run_node(RecorderNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
