"""Helpers the tests and benches share (not the tools): runs, their processes, estimates."""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys
import time

import numpy as np

from slung_bringup.core.bagio import read_bag


def slung_command(*args: str) -> list[str]:
    """Return the command line that runs ``slung ARGS`` in this interpreter (a child process)."""
    return [sys.executable, "-m", "slung_cli.main", *args]


def start_run(out: pathlib.Path, *arguments: str, **popen) -> subprocess.Popen:
    """Start ``slung run ARGUMENTS --out OUT`` as a child process, its output unbuffered.

    Its stdout and stderr come together as text on ``stdout`` unless ``popen`` says otherwise.
    """
    options = {"stdout": subprocess.PIPE, "stderr": subprocess.STDOUT, "text": True} | popen
    return subprocess.Popen(
        slung_command("run", *arguments, "--out", str(out)),
        env=dict(os.environ, PYTHONUNBUFFERED="1"),
        **options,
    )


def wait_until_recording(
    out: pathlib.Path, proc: subprocess.Popen, size: int = 2_000_000, timeout: float = 90.0
) -> None:
    """Wait until the staged bag of the run into ``out`` holds an MCAP of ``size`` bytes.

    Raises ``AssertionError`` if the run ended first or ``timeout`` [s] passed.
    """
    end = time.monotonic() + timeout
    while time.monotonic() < end and proc.poll() is None:
        files = list(out.parent.glob(f".{out.name}.staging-*/bag/*.mcap"))
        if files and files[0].stat().st_size > size:
            return
        time.sleep(0.05)
    raise AssertionError(f"the run did not start recording: {proc.poll()}")


def _process_stat(entry: pathlib.Path) -> list[str]:
    """Return the fields of /proc/PID/stat after the command's name (state, parent, ...)."""
    return (entry / "stat").read_text().rsplit(")", 1)[1].split()


def children_of(pid: int) -> list[int]:
    """Return the pids of the live (not zombie) children of ``pid``, from /proc."""
    found = []
    for entry in pathlib.Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = _process_stat(entry)
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                found.append(int(entry.name))
    return found


def child_started_from(proc: subprocess.Popen, executable: str) -> int:
    """Return the pid of ``proc``'s child whose command line ends with ``executable``."""
    for pid in children_of(proc.pid):
        try:
            argv = pathlib.Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if any(a.endswith(executable.encode()) for a in argv):
            return pid
    raise AssertionError(f"no child '{executable}' of {proc.pid}")


#: A short step flight for tuning tests: 4 s, the x/y step at 1 s.
SHORT_STEP = ["duration=4", "step_time=1", "trajectory.waypoints=[0,0,0,1.3,1,0.5,0.5,1.3]"]


def set_arguments(settings: list[str]) -> list[str]:
    """Return ``--set S`` for every setting S (the CLI's scenario overrides)."""
    return [arg for setting in settings for arg in ("--set", setting)]


#: ``slung run``'s layout options.
LAYOUTS = ("--composed", "--split", "--isolated")


def run_arguments(
    scenario: str, out, *options: str, settings: list[str] = (), figures: bool = False
) -> list[str]:
    """Return ``slung run`` of ``scenario`` into ``out``, without animation.gif (a test's run).

    ``options`` go as they are (``--isolated``, ``WITHOUT_SENSING``), ``settings`` as ``--set``;
    the figures only with ``figures``. In one process (``--composed``) unless ``options`` name
    a layout: the layouts fly alike (``test_graph``, ``test_payload_graph``), and one process
    costs the suite the least.
    """
    layout = [] if set(options) & set(LAYOUTS) else ["--composed"]
    return [
        "run",
        scenario,
        *layout,
        "--no-animation" if figures else "--no-figures",
        *options,
        *set_arguments(list(settings)),
        "--out",
        str(out),
    ]


#: ``--set`` arguments that leave the sensing chain (VLP-16, tracker, EKF) out of a run.
WITHOUT_SENSING = [
    "--set",
    "vlp16.enabled=false",
    "--set",
    "tracker.enabled=false",
    "--set",
    "ekf.enabled=false",
]


#: Summary keys that depend on the machine and the layout, not on the seed: the wall time, the
#: tracker's processing time, and the recording lag, which in lockstep counts how far the
#: sensing chain ran behind the loop.
VOLATILE_KEYS = ("wall_time_s", "real_time_factor", "bag")
VOLATILE_TRACKER_KEYS = ("mean_latency_ms", "max_latency_ms", "recording_lag_ms")


def comparable(summary: dict) -> dict:
    """``summary`` without what may differ between two runs of the same seed."""
    out = {k: v for k, v in summary.items() if k not in VOLATILE_KEYS}
    if isinstance(out.get("tracker"), dict):
        out["tracker"] = {
            k: v for k, v in out["tracker"].items() if k not in VOLATILE_TRACKER_KEYS
        }
    return out


def estimates(bag) -> list:
    """Return the SlungEstimate messages of a bag."""
    return [m.msg for m in read_bag(bag, ["/slung/estimate"])]


def assert_same_estimates(node: list, offline: list, minimum: int = 250) -> None:
    """Check that ``offline`` repeats ``node`` (stamps, states, covariances to 1e-9).

    Both flush what they still hold at the end (the node when the run winds down), so the
    offline stream holds at least the node's.
    """
    assert len(node) > minimum and len(offline) >= len(node)
    for a, b in zip(node, offline):
        assert (a.header.stamp.sec, a.header.stamp.nanosec) == (
            b.header.stamp.sec,
            b.header.stamp.nanosec,
        )
        assert np.allclose(a.state, b.state, rtol=0, atol=1e-9)
        assert np.allclose(a.covariance, b.covariance, rtol=0, atol=1e-9)
