"""``slung_control trajectory``: publishes a scenario's setpoint schedule on ``slung/setpoint``.

Each waypoint is a PoseStamped (frame map) whose header stamp is the sim time from which it holds.
The whole schedule is published at start on a latched (transient-local) topic, so that the
controller knows every setpoint before it is due and a lockstep run is deterministic; the active
waypoint is re-published at ``heartbeat_rate`` for late joiners and tools.
"""

from __future__ import annotations

import math

from geometry_msgs.msg import PoseStamped

from slung_model.frames import MAP_FRAME
from slung_ros.diagnostics import Diagnostics
from slung_ros.executors import run_node
from slung_ros.guarded import GuardedNode
from slung_ros.parameters import declare_parameters
from slung_ros.stamps import to_time_msg

from ..core.config import TRAJECTORY_PARAMETERS, build_trajectory
from ..core.trajectory import Waypoint
from .controller import SETPOINT_QOS


class TrajectoryNode(GuardedNode):
    """Wraps ``StepTrajectory``."""

    NODE_NAME = "trajectory"

    def __init__(self, **node_kwargs):
        super().__init__(self.NODE_NAME, **node_kwargs)
        p = declare_parameters(self, TRAJECTORY_PARAMETERS)
        self.trajectory = build_trajectory(p)
        self._pub = self.create_publisher(PoseStamped, "slung/setpoint", SETPOINT_QOS)
        self._diag = Diagnostics(self)
        for waypoint in self.trajectory.waypoints:
            self._pub.publish(self._message(waypoint))
        self.create_timer(1.0 / p["heartbeat_rate"], self._on_heartbeat)
        self.get_logger().info(
            f"trajectory ready: {len(self.trajectory.waypoints)} waypoints published"
        )

    def _message(self, w: Waypoint) -> PoseStamped:
        msg = PoseStamped()
        msg.header.stamp = to_time_msg(int(round(w.time * 1e9)))
        msg.header.frame_id = MAP_FRAME
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = w.x, w.y, w.z
        msg.pose.orientation.w, msg.pose.orientation.z = math.cos(w.yaw / 2), math.sin(w.yaw / 2)
        return msg

    def _on_heartbeat(self) -> None:
        now = self.get_clock().now().nanoseconds
        active = self.trajectory.at(now * 1e-9)
        self._pub.publish(self._message(active))
        self._diag.publish(
            now,
            Diagnostics.OK,
            f"setpoint ({active.x:.2f}, {active.y:.2f}, {active.z:.2f})",
            {"waypoints": len(self.trajectory.waypoints), "active_since_s": active.time},
        )


def main(args=None) -> int:
    """``ros2 run slung_control trajectory``."""
    return run_node(TrajectoryNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
