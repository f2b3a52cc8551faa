"""Helpers the bringup tests share (not used by the tools): short runs and estimate comparisons."""

from __future__ import annotations

import numpy as np

from .core.bagio import read_bag

#: ``--set`` arguments that leave the sensing chain (VLP-16, tracker, EKF) out of a run.
WITHOUT_SENSING = [
    "--set",
    "vlp16.enabled=false",
    "--set",
    "tracker.enabled=false",
    "--set",
    "ekf.enabled=false",
]


def estimates(bag) -> list:
    """Return the SlungEstimate messages of a bag."""
    return [m.msg for m in read_bag(bag, ["/slung/estimate"])]


def assert_same_estimates(node: list, offline: list, minimum: int = 250) -> None:
    """Check that ``offline`` repeats ``node`` (stamps, states, covariances to 1e-9).

    The node stops with its last lag of measurements still queued; the replay flushes them, so
    it may hold more.
    """
    assert len(node) > minimum and len(offline) >= len(node)
    for a, b in zip(node, offline):
        assert (a.header.stamp.sec, a.header.stamp.nanosec) == (
            b.header.stamp.sec,
            b.header.stamp.nanosec,
        )
        assert np.allclose(a.state, b.state, rtol=0, atol=1e-9)
        assert np.allclose(a.covariance, b.covariance, rtol=0, atol=1e-9)
