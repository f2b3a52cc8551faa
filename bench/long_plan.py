#!/usr/bin/env python3
"""Benchmark (not a test): a 30-minute planned survey, from its plan to a controller's table.

A scenario with a ``survey:`` section is expanded where it is loaded (``expand_survey``); the
trajectory node publishes the whole schedule as one latched ``nav_msgs/Path`` and a controller
started after it (a late joiner, as in any graph) takes it. Printed: the plan's flight time and
setpoints, the wall time of each stage, and that the controller holds every setpoint.

Usage: python bench/long_plan.py [length of the lines, m]
"""

from __future__ import annotations

import sys
import time

from rclpy.parameter import Parameter

from slung_bringup.core.planned_survey import expand_survey
from slung_control.nodes.controller import ControllerNode
from slung_control.nodes.trajectory import TrajectoryNode
from slung_ros.testing import RosHarness

LENGTH = float(sys.argv[1]) if len(sys.argv) > 1 else 60.0
#: 30 lines 1 m apart at 1 m/s, 60 m long: about half an hour of flight
SURVEY = {"area": [[0.0, 0.0], [LENGTH, 0.0], [LENGTH, 29.0], [0.0, 29.0]], "spacing": 1.0}


def main() -> None:
    """Expand, publish and take the plan; print each stage's wall time."""
    start = time.perf_counter()
    scenario = expand_survey({"survey": dict(SURVEY), "nodes": {}})
    expanded = time.perf_counter()
    flat = scenario["nodes"]["trajectory"]["waypoints"]
    count = len(flat) // 4
    print(f"plan: {flat[-4] / 60.0:.1f} min of flight, {count} setpoints")
    print(f"  expanded in {expanded - start:.2f} s")
    ros = RosHarness()
    try:
        ros.add(
            TrajectoryNode(
                context=ros.context,
                parameter_overrides=[
                    Parameter("waypoints", value=flat),
                    Parameter("use_sim_time", value=True),
                ],
            )
        )
        published = time.perf_counter()
        print(f"  trajectory node up, plan published, in {published - expanded:.2f} s")
        controller = ros.add(
            ControllerNode(
                context=ros.context, parameter_overrides=[Parameter("use_sim_time", value=True)]
            )
        )
        whole = ros.spin_until(lambda: controller.setpoint_count >= count, 120.0)
        print(
            f"  a controller started after it holds {controller.setpoint_count} of {count} "
            f"setpoints ({'all' if whole else 'NOT all'}) {time.perf_counter() - published:.2f} s "
            "later"
        )
    finally:
        ros.close()


if __name__ == "__main__":
    main()
