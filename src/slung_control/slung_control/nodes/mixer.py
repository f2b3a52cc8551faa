"""``slung_control mixer``: u = M⁻¹ [F, τx, τy, τz] (thesis eqs. 6.37-6.38) to QDrone throttles.

Subscribes ``slung/wrench_cmd`` (WrenchStamped: force.z = thrust, torque = τx τy τz in base_link),
publishes ``slung/motor_cmd`` (MotorCommand, same stamp: the lockstep key) with u clipped to
[0, 1] and the ``saturated`` flag. A non-finite wrench is rejected, counted and never reaches the
motors.
"""

from __future__ import annotations

from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node

from slung_model.frames import BASE_FRAME
from slung_msgs.msg import MotorCommand
from slung_ros.diagnostics import Diagnostics
from slung_ros.executors import run_node
from slung_ros.parameters import declare_parameters
from slung_ros.qos import stream_qos
from slung_ros.stamps import from_time_msg

from ..core.config import MIXER_PARAMETERS, build_mixer


class MixerNode(Node):
    """Wraps ``Mixer``: wrench in, throttles out."""

    NODE_NAME = "mixer"

    def __init__(self, **node_kwargs):
        super().__init__(self.NODE_NAME, **node_kwargs)
        p = declare_parameters(self, MIXER_PARAMETERS)
        self.mixer = build_mixer(p)
        self.counters = {"commands": 0, "saturated": 0, "rejected": 0}
        self._command = MotorCommand()
        self._command.header.frame_id = BASE_FRAME
        self._pub = self.create_publisher(MotorCommand, "slung/motor_cmd", stream_qos(True))
        self._diag = Diagnostics(self)
        self._next_diag_ns = 0
        self.create_subscription(
            WrenchStamped, "slung/wrench_cmd", self._on_wrench, stream_qos(True)
        )
        self.get_logger().info("mixer ready: QDrone matrix, throttles clipped to [0, 1]")

    def _on_wrench(self, msg: WrenchStamped) -> None:
        w = msg.wrench
        stamp_ns = from_time_msg(msg.header.stamp)
        try:
            result = self.mixer.mix([w.force.z, w.torque.x, w.torque.y, w.torque.z])
        except ValueError as exc:
            self.counters["rejected"] += 1
            self.get_logger().error(
                f"rejected wrench command at t={stamp_ns * 1e-9:.3f} s: {exc}",
                throttle_duration_sec=1.0,
            )
            self._diag.publish(
                stamp_ns, Diagnostics.ERROR, "rejected a non-finite wrench command", self.counters
            )
            return
        self.counters["commands"] += 1
        self.counters["saturated"] += int(result.saturated)
        out = self._command  # reused: publish() serializes immediately
        out.throttle = result.throttle
        out.saturated = bool(result.saturated)
        out.header.stamp = msg.header.stamp
        self._pub.publish(out)
        if stamp_ns >= self._next_diag_ns:
            self._next_diag_ns = stamp_ns + 1_000_000_000
            level = Diagnostics.WARN if self.counters["rejected"] else Diagnostics.OK
            self._diag.publish(stamp_ns, level, "mixing", self.counters)


def main(args=None) -> int:
    """``ros2 run slung_control mixer``."""
    return run_node(MixerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
