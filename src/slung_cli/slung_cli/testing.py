"""Helpers the bringup tests share (not used by the tools): short runs and estimate comparisons."""

from __future__ import annotations

import sys

import numpy as np

from slung_bringup.core.bagio import read_bag


def slung_command(*args: str) -> list[str]:
    """Return the command line that runs ``slung ARGS`` in this interpreter (a child process)."""
    return [sys.executable, "-m", "slung_cli.main", *args]


#: A short step flight for tuning tests: 4 s, the x/y step at 1 s.
SHORT_STEP = ["duration=4", "step_time=1", "trajectory.waypoints=[0,0,0,1.3,1,0.5,0.5,1.3]"]


def set_arguments(settings: list[str]) -> list[str]:
    """Return ``--set S`` for every setting S (the CLI's scenario overrides)."""
    return [arg for setting in settings for arg in ("--set", setting)]


def run_arguments(scenario: str, out, *options: str, settings: list[str] = ()) -> list[str]:
    """Return ``slung run`` of ``scenario`` into ``out``, without animation.gif (a test's run).

    ``options`` go as they are (``--composed``, ``WITHOUT_SENSING``), ``settings`` as ``--set``.
    """
    return [
        "run",
        scenario,
        "--no-animation",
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
