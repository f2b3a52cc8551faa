"""Mode lqi through the node graph: the estimate in the loop, deterministic in every layout."""

from __future__ import annotations

import json

import numpy as np
import pytest

from slung_bringup.core.bagio import read_bag
from slung_cli.main import main as slung
from slung_cli.testing import assert_same_estimates, comparable, estimates, run_arguments

#: A 0.4 m diagonal step at 1 s and a LiDAR blackout from 1.6 to 2.4 s, 3.5 s in all.
SETTINGS = [
    "duration=3.5",
    "seed=5",
    "trajectory.waypoints=[0.0,0.0,0.0,1.3,1.0,0.4,0.4,1.3]",
    "vlp16.blackout=[1.6,2.4]",
]


def commands(bag) -> np.ndarray:
    """Return one command per stamp; the plant's re-sends are answered again, identically."""
    by_stamp: dict[int, tuple] = {}
    for m in read_bag(bag, ["/slung/wrench_cmd"]):
        w, h = m.msg.wrench, m.msg.header.stamp
        row = (w.force.z, w.torque.x, w.torque.y, w.torque.z)
        assert by_stamp.setdefault(h.sec * 10**9 + h.nanosec, row) == row
    return np.array([by_stamp[k] for k in sorted(by_stamp)])


def statuses(bag) -> list:
    return [m.msg for m in read_bag(bag, ["/slung/controller/status"])]


@pytest.fixture(scope="module")
def layouts(tmp_path_factory):
    base = tmp_path_factory.mktemp("lqi")
    outs = {}
    for layout in ("composed", "split", "isolated"):
        out = base / layout
        assert slung(run_arguments("payload_step", out, f"--{layout}", settings=SETTINGS)) == 0
        outs[layout] = out
    return outs


def test_every_layout_flies_the_same_commands_on_the_same_estimates(layouts):
    """The controller waits for the EKF's word in lockstep: where the nodes run does not matter."""
    runs = [layouts[name] for name in ("composed", "split", "isolated")]
    summaries = [comparable(json.loads((out / "summary.json").read_text())) for out in runs]
    assert summaries[0]["sim_time_s"] == pytest.approx(3.5)
    assert summaries[1] == summaries[0]
    assert summaries[2] == summaries[0]
    streams = [estimates(out / "bag") for out in runs]
    assert_same_estimates(streams[0], streams[1], minimum=300)
    assert_same_estimates(streams[0], streams[2], minimum=300)
    wrenches = [commands(out / "bag") for out in runs]
    assert len(wrenches[0]) == 3501
    np.testing.assert_array_equal(wrenches[1], wrenches[0])
    np.testing.assert_array_equal(wrenches[2], wrenches[0])


def test_the_blackout_hands_over_to_drone_only_control_and_back_without_a_failsafe(layouts):
    status = statuses(layouts["composed"] / "bag")
    t = np.array([s.header.stamp.sec + s.header.stamp.nanosec * 1e-9 for s in status])
    weight = np.array([s.payload_weight for s in status])
    assert weight[(t > 1.3) & (t < 1.6)].min() == 1.0  # flying on the estimate
    assert weight[(t > 2.43) & (t < 2.52)].max() == 0.0  # no detection for 0.3 s: drone-only
    assert weight[-1] == 1.0  # the detections are back
    last = status[-1]
    assert last.handovers == 2
    assert last.estimate_stale_steps > 0 and last.estimate_steps > 2000
    assert not any(
        s.failsafe for s in status if s.header.stamp.sec * 1e9 + s.header.stamp.nanosec > 1e8
    )
    age = np.array([s.estimate_age for s in status])[t > 0.2]
    assert np.all((age >= 0.1 - 1e-9) & (age <= 0.1 + 0.021))  # t − d, at the pose period


def test_the_lqi_status_and_summary_say_what_flew(layouts):
    summary = json.loads((layouts["composed"] / "summary.json").read_text())
    assert summary["controller"] == "lqi"
    assert summary["status"] == "completed"
    assert summary["max_swing_deg"] < 2.5  # a short, small step: within the planned swing


def test_outdoors_every_layout_flies_the_same_commands(tmp_path):
    """On GNSS the drone's pose is the EKF's, as late as it comes: the lockstep rule still holds.

    The first outdoor flights differed run to run: the controller flew before the first
    odometry arrived or after, as the container's timing had it.
    """
    runs = []
    for layout in ("composed", "split"):
        out = tmp_path / layout
        argv = run_arguments(
            "thesis_step", out, f"--{layout}", settings=["duration=2", "sensing=outdoor"]
        )
        assert slung(argv) == 0
        runs.append(out)
    summaries = [comparable(json.loads((out / "summary.json").read_text())) for out in runs]
    assert summaries[1] == summaries[0]
    wrenches = [commands(out / "bag") for out in runs]
    assert len(wrenches[0]) == 2001
    np.testing.assert_array_equal(wrenches[1], wrenches[0])
