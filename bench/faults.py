"""How promptly a run ends after a fault: a killed child, and a SIGTERM (not a test: wall time).

For each case a ``thesis_step`` run of 60 s is started, left to record until its MCAP holds
3 MB, then faulted:

- a child killed (SIGKILL): the seconds until the ``slung run`` process has exited (the run
  watches its children every 0.2 s, stops the others and rebuilds the bag);
- SIGTERM to the run: the seconds until the finished bag is in ``--out`` (metadata.yaml in
  place), against the grace of ``slung_bringup.finish.SIGNAL_GRACE_S``.

The floor beside them is the same machine's start-up of a Python process that imports rclpy
(what the run's own children pay to wind down is of that order).

Usage: python bench/faults.py [REPEATS]
"""

from __future__ import annotations

import os
import pathlib
import signal
import statistics
import subprocess
import sys
import tempfile
import time

from slung_bringup.finish import SIGNAL_GRACE_S
from slung_cli.testing import child_started_from, start_run, wait_until_recording


def start(out: pathlib.Path, *extra: str) -> subprocess.Popen:
    return start_run(
        out,
        "thesis_step",
        "--set",
        "duration=60",
        *extra,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def killed_child(work: pathlib.Path, layout: tuple[str, ...], executable: str) -> float:
    out = work / f"kill{executable.replace('/', '-')}"
    proc = start(out, *layout)
    wait_until_recording(out, proc, 3_000_000, timeout=120.0)
    os.kill(child_started_from(proc, executable), signal.SIGKILL)
    killed = time.monotonic()
    proc.wait(timeout=120)
    return time.monotonic() - killed


def terminated(work: pathlib.Path) -> float:
    out = work / "term"
    proc = start(out)
    wait_until_recording(out, proc, 3_000_000, timeout=120.0)
    proc.send_signal(signal.SIGTERM)
    sent = time.monotonic()
    while not (out / "bag" / "metadata.yaml").exists() and time.monotonic() - sent < 60:
        time.sleep(0.01)
    in_out = time.monotonic() - sent
    proc.wait(timeout=60)
    return in_out


def python_with_rclpy() -> float:
    began = time.monotonic()
    subprocess.run([sys.executable, "-c", "import rclpy"], check=True)
    return time.monotonic() - began


def main() -> None:
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 1
    cases = {
        "container killed (split layout)": ((), "/container"),
        "controller killed (isolated)": (("--isolated",), "/controller"),
        "recorder killed (isolated)": (("--isolated",), "/recorder"),
    }
    with tempfile.TemporaryDirectory() as tmp:
        work = pathlib.Path(tmp)
        for name, (layout, executable) in cases.items():
            times = [killed_child(work / str(i), layout, executable) for i in range(repeats)]
            print(f"{name:34s} run ended {statistics.median(times):5.2f} s after the kill")
        times = [terminated(work / f"t{i}") for i in range(repeats)]
        print(
            f"{'SIGTERM':34s} bag in --out {statistics.median(times):5.2f} s after the signal "
            f"(grace {SIGNAL_GRACE_S:g} s)"
        )
    print(f"{'floor: python -c import rclpy':34s} {python_with_rclpy():5.2f} s")


if __name__ == "__main__":
    main()
