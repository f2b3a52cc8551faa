"""A run survives its own faults: a dead child process, a full disk, a signal, a slack cable.

Facts checked on short seeded runs:
- a child process killed with SIGKILL (the sensing container, a loop node, the recorder) ends
  the run within seconds with exit code 1; the recording is in ``--out``, readable, with a
  summary whose status is ``failed`` and whose detail names the process;
- a run on a small disk ends with "no space left on device" instead of hanging;
- after SIGTERM the bag is in ``--out`` within a container's 5 s of grace;
- with the cable longer than the hover height (the payload rests on the ground, the cable is
  slack) and through a lift-off, the EKF switches model and its estimates stay honest.
"""

from __future__ import annotations

import json
import os
import pathlib
import signal
import subprocess

import numpy as np
import pytest
from rosbags.rosbag2 import Reader

from slung_bringup.core.bagio import read_bag
from slung_cli.main import main as slung
from slung_cli.testing import child_started_from, start_run, wait_until_recording

#: The flights' scenario duration [s of sim time]: a faulted run ends well before it.
DURATION_S = 60.0


def start(out: pathlib.Path, *extra: str) -> subprocess.Popen:
    return start_run(
        out, "thesis_step", "--set", f"duration={DURATION_S:g}", "--no-figures", *extra
    )


@pytest.mark.parametrize(
    "layout, executable, named",
    [
        ((), "/container", "process 'container'"),  # the split layout's sensing process
        (("--isolated",), "/controller", "process 'controller'"),  # on the lockstep path
        (("--isolated",), "/recorder", "process 'recorder'"),  # the plant paces on it
    ],
    ids=["container", "controller", "recorder"],
)
def test_a_killed_child_ends_the_run_promptly_and_the_recording_is_kept(
    tmp_path, layout, executable, named
):
    out = tmp_path / "run"
    proc = start(out, *layout)
    wait_until_recording(out, proc, 3_000_000)
    os.kill(child_started_from(proc, executable), signal.SIGKILL)
    output, _ = proc.communicate(timeout=120)  # a hang guard; promptness: bench/faults.py
    assert proc.returncode == 1, output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and named in summary["status_detail"], summary
    # ended by the kill, not by the scenario: the flight stopped well short of its duration
    assert 0.5 < summary["sim_time_s"] < DURATION_S - 1.0
    with Reader(out / "bag") as reader:  # the recording, whole up to the kill
        assert reader.message_count > 1000
    assert not list(tmp_path.glob(".run.staging-*"))


def test_a_full_disk_ends_the_run_with_no_space_left(tmp_path):
    disk = tmp_path / "small"
    disk.mkdir()
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=6m", "tmpfs", str(disk)], capture_output=True
    )
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here: {mounted.stderr.decode().strip()}")
    try:
        out = disk / "run"
        proc = start(out, "--no-figures")
        output, _ = proc.communicate(timeout=180)  # no hang
        assert proc.returncode == 1, output
        assert "no space left on device" in output
        assert "Traceback" not in output
        assert (out / "bag").is_dir()  # what was recorded stays
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)


def test_after_sigterm_the_bag_is_in_out_within_the_grace(tmp_path):
    out = tmp_path / "run"
    proc = start(out)
    wait_until_recording(out, proc, 3_000_000)
    proc.send_signal(signal.SIGTERM)
    output, _ = proc.communicate(timeout=60)  # a hang guard; the grace itself: bench/faults.py
    assert proc.returncode == 128 + signal.SIGTERM, output
    # the order after a signal: the finished bag moves into --out first, the summary after it
    metadata, summary = out / "bag" / "metadata.yaml", out / "summary.json"
    assert metadata.stat().st_mtime_ns <= summary.stat().st_mtime_ns, output
    with Reader(out / "bag") as reader:
        assert reader.message_count > 1000
    assert f"slung report {out} --force" in output  # where the rest comes from


def _estimate_errors(bag: pathlib.Path):
    """Return per estimate (model, payload − drone error, its 2×2 horizontal NEES)."""
    states = [m.msg for m in read_bag(bag, ["/slung/state"])]
    t = np.array([s.header.stamp.sec + s.header.stamp.nanosec * 1e-9 for s in states])
    rows = []
    for m in read_bag(bag, ["/slung/estimate"]):
        e = m.msg
        s = states[int(np.argmin(abs(t - (e.header.stamp.sec + e.header.stamp.nanosec * 1e-9))))]
        truth = np.array(
            [
                s.payload_position.x - s.drone_position.x,
                s.payload_position.y - s.drone_position.y,
                s.payload_position.z - s.drone_position.z,
            ]
        )
        rel = e.payload_relative
        error = np.array([rel.x, rel.y, rel.z]) - truth
        C = np.array(e.payload_relative_covariance).reshape(3, 3)
        nees = float(error[:2] @ np.linalg.solve(C[:2, :2], error[:2]))
        rows.append((e.cable_model, error, nees))
    return rows


@pytest.mark.parametrize(
    "scenario, sets, models",
    [
        # cable 1.6 m under a drone at 1.4 m: the payload rests, the cable is slack throughout
        ("qdrone_tracking", ["plant.cable_length=1.6", "duration=8"], {"resting"}),
        # resting beside the drone, then jerked off the ground and swinging below it
        ("liftoff", ["duration=8"], {"resting", "taut"}),
    ],
    ids=["resting", "liftoff"],
)
def test_the_ekf_outside_its_taut_model_switches_model_and_stays_honest(
    tmp_path, scenario, sets, models
):
    out = tmp_path / "run"
    args = [a for s in sets for a in ("--set", s)]
    assert slung(["run", scenario, "--composed", *args, "--out", str(out), "--no-figures"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed"
    rows = _estimate_errors(out / "bag")
    assert {model for model, _, _ in rows} == models
    nees = np.array([n for _, _, n in rows])
    # χ²(2) 95 % bound: a filter that knows how wrong it may be
    assert np.mean(nees < 5.99) > 0.9
    resting = np.array([err for model, err, _ in rows if model == "resting"])
    # resting, its height is the ground's (but for the last scan's time before a lift-off is seen)
    assert np.mean(np.abs(resting[:, 2]) < 0.01) > 0.9
