"""``slung_control mixer``: u = M⁻¹ [F, τx, τy, τz] (thesis eqs. 6.37-6.38) to QDrone throttles.

Subscribes ``slung/wrench_cmd`` (WrenchStamped: force.z = thrust, torque = τx τy τz in base_link),
publishes ``slung/motor_cmd`` (MotorCommand, same stamp: the lockstep key) with u clipped to
[0, 1] and the ``saturated`` flag. A non-finite wrench is rejected, counted and never reaches the
motors.
"""

from __future__ import annotations

from geometry_msgs.msg import WrenchStamped

from slung_model.frames import BASE_FRAME
from slung_msgs.msg import MotorCommand
from slung_ros.diagnostics import Diagnostics
from slung_ros.executors import run_node
from slung_ros.guarded import GuardedNode
from slung_ros.parameters import declare_parameters
from slung_ros.qos import stream_qos
from slung_ros.serialized import MOTOR_FIELDS, WRENCH_FIELDS, FixedLayout

from ..core.config import MIXER_PARAMETERS, build_mixer


class MixerNode(GuardedNode):
    """Wraps ``Mixer``: wrench in, throttles out."""

    NODE_NAME = "mixer"

    def __init__(self, **node_kwargs):
        super().__init__(self.NODE_NAME, **node_kwargs)
        p = declare_parameters(self, MIXER_PARAMETERS)
        self.mixer = build_mixer(p)
        self.counters = {"commands": 0, "saturated": 0, "rejected": 0}
        command, wrench = MotorCommand(), WrenchStamped()
        command.header.frame_id = wrench.header.frame_id = BASE_FRAME
        # both as bytes: no conversion of the 1 kHz messages
        self._command_layout = FixedLayout(command, MOTOR_FIELDS)
        self._wrench_layout = FixedLayout(wrench, WRENCH_FIELDS)
        self._pub = self.create_publisher(MotorCommand, "slung/motor_cmd", stream_qos(True))
        self._diag = Diagnostics(self)
        self._next_diag_ns = 0
        self._last_stamp_ns = 0  # of the last wrench taken (a rejected one has none of its own)
        self.create_subscription(
            WrenchStamped, "slung/wrench_cmd", self._on_wrench, stream_qos(True), raw=True
        )
        self.get_logger().info("mixer ready: QDrone matrix, throttles clipped to [0, 1]")

    def _on_wrench(self, data: bytes) -> None:
        stamp_ns = self._last_stamp_ns  # a malformed message has no stamp of its own
        try:
            stamp_ns, *wrench = self._wrench_layout.read(data)
            result = self.mixer.mix(wrench)
        except ValueError as exc:
            self.counters["rejected"] += 1
            self.get_logger().error(
                f"rejected wrench command at t={stamp_ns * 1e-9:.3f} s: {exc}",
                throttle_duration_sec=1.0,
            )
            self._diag.publish(
                stamp_ns, Diagnostics.ERROR, "rejected a wrench command", self.counters
            )
            return
        self._last_stamp_ns = stamp_ns
        self.counters["commands"] += 1
        self.counters["saturated"] += int(result.saturated)
        self._pub.publish(
            self._command_layout.encode(stamp_ns, result.throttle.tolist(), bool(result.saturated))
        )
        if stamp_ns >= self._next_diag_ns:
            self._next_diag_ns = stamp_ns + 1_000_000_000
            level = Diagnostics.WARN if self.counters["rejected"] else Diagnostics.OK
            self._diag.publish(stamp_ns, level, "mixing", self.counters)


def main(args=None) -> int:
    """``ros2 run slung_control mixer``."""
    return run_node(MixerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
