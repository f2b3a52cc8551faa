#!/usr/bin/env python3
"""Benchmark (not a test): what the payload LQI in the loop costs the graph's real-time factor.

Runs, alternating so that the VM's drift falls on every row alike, ``slung run`` (split layout,
20 s of sim) of:

1. ``thesis_step`` (mode io): the demo, the loop without the payload controller;
2. ``payload_step`` (mode lqi, lockstep with the EKF, ``estimate_delay`` 0.1 s: one scan);
3. ``payload_step`` with ``estimate_delay`` 0.25 s: the LiDAR chain never holds a step back, so
   the difference to 2 is what the waiting at each scan's end costs;
4. ``payload_step`` with the controller out of lockstep (it takes the estimates as they come):
   the LQI's own cost on the loop, with no waiting machinery at all.

Prints the real-time factor of each run (the summary's: sim time over the wall time from the
plant's first step to its last) and each row's median over the repeats.

Usage: python bench/payload_graph.py [repeats]   (from the repository root; `make build` first)
"""

from __future__ import annotations

import json
import pathlib
import statistics
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
REPEATS = int(sys.argv[1]) if len(sys.argv) > 1 else 3
ROWS = {
    "thesis_step (io)": ("thesis_step", []),
    "payload_step (lqi, d = 0.1 s)": ("payload_step", []),
    "payload_step, d = 0.25 s": ("payload_step", ["controller.estimate_delay=0.25"]),
    "payload_step, controller not in lockstep": ("payload_step", ["controller.lockstep=false"]),
}


def real_time_factor(scenario: str, sets: list[str], out: pathlib.Path) -> float:
    """Run one scenario for 20 s of sim; return its real-time factor."""
    args = [str(ROOT / "slung"), "run", scenario, "--out", str(out), "--force", "--no-animation"]
    for s in ["duration=20", *sets]:
        args += ["--set", s]
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return json.loads((out / "summary.json").read_text())["real_time_factor"]


def main() -> int:
    """Run every row ``REPEATS`` times, alternating; print the table."""
    factors: dict[str, list[float]] = {row: [] for row in ROWS}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(REPEATS):
            for row, (scenario, sets) in ROWS.items():
                factors[row].append(real_time_factor(scenario, sets, pathlib.Path(tmp) / "run"))
                print(f"{row}: {factors[row][-1]:.2f}", file=sys.stderr, flush=True)
    print("| run (split layout, 20 s of sim) | real-time factor per run | median |")
    print("|---|---|---|")
    for row, values in factors.items():
        runs = ", ".join(f"{v:.2f}" for v in values)
        print(f"| {row} | {runs} | {statistics.median(values):.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
