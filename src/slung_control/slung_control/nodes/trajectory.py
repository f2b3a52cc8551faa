"""``slung_control trajectory``: publishes a scenario's setpoint schedule.

Each waypoint is a PoseStamped (frame map) whose header stamp is the sim time from which it holds.

- ``slung/plan`` (nav_msgs/Path, latched): the whole schedule as one message at start, so that the
  controller knows every setpoint before it is due and a lockstep run is deterministic, however
  long the survey (one message: no DDS history bounds it).
- ``slung/setpoint`` (latched): each waypoint as it comes due, and the active one again at
  ``heartbeat_rate``, for tools, the bag and a controller without the plan.
"""

from __future__ import annotations

import math

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path

from slung_model.frames import MAP_FRAME
from slung_ros.diagnostics import Diagnostics
from slung_ros.executors import run_node
from slung_ros.guarded import GuardedNode
from slung_ros.parameters import declare_parameters
from slung_ros.qos import PLAN_QOS, SETPOINT_QOS
from slung_ros.stamps import to_time_msg

from ..core.config import TRAJECTORY_PARAMETERS, build_trajectory
from ..core.trajectory import Waypoint


class TrajectoryNode(GuardedNode):
    """Wraps ``StepTrajectory``."""

    NODE_NAME = "trajectory"

    def __init__(self, **node_kwargs):
        super().__init__(self.NODE_NAME, **node_kwargs)
        p = declare_parameters(self, TRAJECTORY_PARAMETERS)
        self.trajectory = build_trajectory(p)
        self._pub = self.create_publisher(PoseStamped, "slung/setpoint", SETPOINT_QOS)
        self._plan_pub = self.create_publisher(Path, "slung/plan", PLAN_QOS)
        self._diag = Diagnostics(self)
        self._plan_pub.publish(self._plan())
        self._published = 0  # the waypoints published on slung/setpoint so far
        self._publish_due(0)
        self.create_timer(self._due_period(p["heartbeat_rate"]), self._on_due)
        self.create_timer(1.0 / p["heartbeat_rate"], self._on_heartbeat)
        self.get_logger().info(
            f"trajectory ready: {len(self.trajectory.waypoints)} waypoints published as a plan"
        )

    def _plan(self) -> Path:
        plan = Path()
        plan.header.frame_id = MAP_FRAME
        plan.poses = [self._message(w) for w in self.trajectory.waypoints]
        return plan

    def _due_period(self, heartbeat_rate: float) -> float:
        """How often to look for waypoints come due: their shortest gap, at most a heartbeat."""
        gap = self.trajectory.shortest_gap()
        return max(1e-3, min(1.0 / heartbeat_rate, gap if gap is not None else math.inf))

    def _publish_due(self, now_ns: int) -> None:
        """Publish, in order, every waypoint whose time has come and that is not out yet."""
        due = self.trajectory.index_at(now_ns * 1e-9) + 1
        for waypoint in self.trajectory.waypoints[self._published : due]:
            self._pub.publish(self._message(waypoint))
        self._published = max(self._published, due)

    def _on_due(self) -> None:
        self._publish_due(self.get_clock().now().nanoseconds)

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
