"""``ros2 run slung_bringup container NODE... --ros-args --params-file FILE``.

Several slung nodes composed on one executor in one process, as a ROS component container
holds components: ``slung run`` (split layout) puts the sensing chain, the estimator and the
recorder here, beside the lockstep loop's process, so both cores work. Each node takes its own
section of the params file by its name. SIGINT, SIGTERM and SIGHUP end it cleanly; the recorder
first takes what is still in flight (``slung_ros.executors.drain``).
"""

from __future__ import annotations

import importlib
import sys

from rclpy.utilities import remove_ros_args

from slung_bringup.core.scenario import NODES
from slung_ros.executors import run_nodes

#: The runner's own nodes: not scenario nodes, but they compose like them.
RUNNER_NODES = {
    "recorder": ("slung_bringup", "recorder", "slung_bringup.nodes.recorder:RecorderNode"),
    "live": ("slung_bringup", "live", "slung_bringup.nodes.live:LiveViewNode"),
}


def node_class(name: str):
    """Return the node class of ``name`` (a scenario node of ``NODES`` or a runner node)."""
    module, cls = {**NODES, **RUNNER_NODES}[name][2].split(":")
    return getattr(importlib.import_module(module), cls)


def main(args=None) -> int:
    """Compose the nodes named before ``--ros-args``; exit 2 on an unknown name."""
    argv = list(sys.argv if args is None else args)
    names = remove_ros_args(argv)[1:]
    unknown = [n for n in names if n not in RUNNER_NODES and n not in NODES]
    if not names or unknown:
        known = ", ".join([*RUNNER_NODES, *NODES])
        print(
            f"usage: container NODE... --ros-args --params-file FILE (nodes: {known})"
            f"{'; unknown: ' + ', '.join(unknown) if unknown else ''}",
            file=sys.stderr,
        )
        return 2
    return run_nodes([node_class(n) for n in names], argv)


if __name__ == "__main__":
    raise SystemExit(main())
