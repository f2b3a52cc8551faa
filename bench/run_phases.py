#!/usr/bin/env python3
"""Benchmark (not a test): where the wall time of a short ``slung run`` goes.

Runs ``slung run thesis_step --set duration=D`` (with and without the animation) and ``slung
report`` of its bag, timestamping each line the run prints as it comes:

- start-up: from the command to the plant's "plant ready" (its first lockstep step follows);
- flight: from there to "reached duration";
- finish: from there to the command's exit (the bag closed, summary, report, figures,
  animation).

The floor beside them: a Python process that imports rclpy, what every process of the graph
pays before it does anything.

Usage: python bench/run_phases.py [duration s] [repeats]
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time

from slung_cli.testing import slung_command, start_run

DURATION = float(sys.argv[1]) if len(sys.argv) > 1 else 8.0
REPEATS = int(sys.argv[2]) if len(sys.argv) > 2 else 1


def phases(out, *extra: str) -> dict[str, float]:
    """Return the start-up, flight, finish and whole wall times [s] of one run."""
    began = time.monotonic()
    proc = start_run(out, "thesis_step", "--set", f"duration={DURATION:g}", "--force", *extra)
    marks: dict[str, float] = {}
    for line in proc.stdout:
        now = time.monotonic()
        if "plant ready" in line:
            marks.setdefault("ready", now)
        elif "reached duration" in line:
            marks.setdefault("reached", now)
    proc.wait()
    ended = time.monotonic()
    if proc.returncode != 0 or len(marks) != 2:
        raise RuntimeError(
            f"the run failed ({proc.returncode}) or printed no {set(marks) ^ {'ready', 'reached'}}"
        )
    return {
        "start-up": marks["ready"] - began,
        "flight": marks["reached"] - marks["ready"],
        "finish": ended - marks["reached"],
        "whole": ended - began,
    }


def timed(command: list[str]) -> float:
    """Return the wall time [s] of a command that must succeed."""
    began = time.monotonic()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.monotonic() - began


def main() -> None:
    """Print the median of each phase over ``REPEATS`` runs, with and without the animation."""
    with tempfile.TemporaryDirectory() as tmp:
        for label, extra in (("with animation", ()), ("--no-animation", ("--no-animation",))):
            runs = [phases(f"{tmp}/run", *extra) for _ in range(REPEATS)]
            median = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
            over = median["whole"] - median["flight"]
            print(
                f"slung run thesis_step duration={DURATION:g} {label:15s}: "
                + ", ".join(f"{k} {v:5.2f} s" for k, v in median.items())
                + f"; whole - flight {over:5.2f} s"
            )
        for label, extra in (("with animation", ()), ("--no-animation", ("--no-animation",))):
            report = [
                timed(
                    slung_command("report", f"{tmp}/run", "--out", f"{tmp}/r", "--force", *extra)
                )
                for _ in range(REPEATS)
            ]
            print(f"slung report of that bag {label:15s}: {statistics.median(report):5.2f} s")
    floor = timed([sys.executable, "-c", "import rclpy"])
    print(f"floor: python -c 'import rclpy' {floor:5.2f} s")


if __name__ == "__main__":
    main()
