#!/usr/bin/env python3
"""Benchmark (not a test): where the wall time of a short ``slung run`` goes.

Runs ``slung run thesis_step --set duration=D`` (with and without the animation) and ``slung
report`` of its bag, timestamping each line the run prints as it comes:

- flight: the lockstep loop's own wall time, as the run prints it ("sim 8.00 s in 4.5 s wall");
- start-up: from the command to the first lockstep step (the plant's "reached duration" less
  the flight): imports, validation, the container's start, discovery;
- finish: from "reached duration" to the command's exit (the bag closed, summary, report,
  figures, animation).

The floors beside them, measured in the same run:

- a Python process that imports rclpy, what every process of the graph pays first;
- the libraries a run cannot do without (numba for the plant, scipy, matplotlib for figures);
- two ROS processes: from starting a child that publishes to the first message here (Python,
  rclpy, discovery between two participants), and from its SIGINT to its exit.

Usage: python bench/run_phases.py [duration s] [repeats]
"""

from __future__ import annotations

import re
import statistics
import subprocess
import sys
import tempfile
import time

from slung_cli.testing import slung_command, start_run

DURATION = float(sys.argv[1]) if len(sys.argv) > 1 else 8.0
REPEATS = int(sys.argv[2]) if len(sys.argv) > 2 else 1
#: The run's line with the lockstep loop's wall time.
FLIGHT = re.compile(r"sim [\d.]+ s in ([\d.]+) s wall")


def phases(out, *extra: str) -> dict[str, float]:
    """Return the start-up, flight, finish and whole wall times [s] of one run."""
    began = time.monotonic()
    proc = start_run(out, "thesis_step", "--set", f"duration={DURATION:g}", "--force", *extra)
    reached, flight = None, None
    for line in proc.stdout:
        if "reached duration" in line and reached is None:
            reached = time.monotonic()
        if found := FLIGHT.search(line):
            flight = float(found.group(1))
    proc.wait()
    ended = time.monotonic()
    if proc.returncode != 0 or reached is None or flight is None:
        raise RuntimeError(f"the run failed ({proc.returncode}) or printed no flight")
    return {
        "start-up": reached - began - flight,
        "flight": flight,
        "finish": ended - reached,
        "whole": ended - began,
    }


def timed(command: list[str]) -> float:
    """Return the wall time [s] of a command that must succeed."""
    began = time.monotonic()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.monotonic() - began


#: What the finish draws: everything, no animation, neither figures nor animation.
FINISHES = (
    ("with animation", ()),
    ("--no-animation", ("--no-animation",)),
    ("--no-figures", ("--no-figures",)),
)


def main() -> None:
    """Print the median of each phase over ``REPEATS`` runs, for each of ``FINISHES``."""
    with tempfile.TemporaryDirectory() as tmp:
        for label, extra in FINISHES:
            runs = [phases(f"{tmp}/run", *extra) for _ in range(REPEATS)]
            median = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
            over = median["whole"] - median["flight"]
            print(
                f"slung run thesis_step duration={DURATION:g} {label:15s}: "
                + ", ".join(f"{k} {v:5.2f} s" for k, v in median.items())
                + f"; whole - flight {over:5.2f} s"
            )
        for label, extra in FINISHES:
            report = [
                timed(
                    slung_command("report", f"{tmp}/run", "--out", f"{tmp}/r", "--force", *extra)
                )
                for _ in range(REPEATS)
            ]
            print(f"slung report of that bag {label:15s}: {statistics.median(report):5.2f} s")
    floor = timed([sys.executable, "-c", "import rclpy"])
    print(f"floor: python -c 'import rclpy' {floor:5.2f} s")
    libraries = timed([sys.executable, "-c", f"import {', '.join(LIBRARIES)}"])
    print(f"floor: python -c 'import {', '.join(LIBRARIES)}' {libraries:5.2f} s")
    first, stop = two_processes()
    print(
        f"floor: a child ROS process to its first message here {first:5.2f} s, "
        f"stopped {stop:5.2f} s"
    )


#: What a run's processes import that no start-up can avoid.
LIBRARIES = ("rclpy", "numba", "scipy.linalg", "scipy.stats", "matplotlib.pyplot")

#: The child of ``two_processes``: a node publishing until SIGINT.
CHILD = """
import rclpy
from rclpy.executors import ExternalShutdownException
from std_msgs.msg import Empty
rclpy.init()
node = rclpy.create_node("floor_child")
publisher = node.create_publisher(Empty, "floor", 10)
node.create_timer(0.01, lambda: publisher.publish(Empty()))
try:
    rclpy.spin(node)
except (KeyboardInterrupt, ExternalShutdownException):
    pass
"""


def two_processes() -> tuple[float, float]:
    """Return [s] from starting a publishing child to its first message here, and its stop."""
    import signal

    import rclpy
    from std_msgs.msg import Empty

    rclpy.init()
    node = rclpy.create_node("floor_parent")
    got = []
    node.create_subscription(Empty, "floor", got.append, 10)
    began = time.monotonic()
    child = subprocess.Popen([sys.executable, "-c", CHILD])
    while not got:
        rclpy.spin_once(node, timeout_sec=0.01)
    first = time.monotonic() - began
    began = time.monotonic()
    child.send_signal(signal.SIGINT)
    child.wait()
    stop = time.monotonic() - began
    node.destroy_node()
    rclpy.shutdown()
    return first, stop


if __name__ == "__main__":
    main()
