"""The ground in the graph: lift-off from rest, the GPR survey's clearance and georeferencing.

Facts checked: in ``liftoff`` the payload does not move while the cable is slack, is lifted
off once it tightens and ends hanging one cable length below the drone; a drone flown into the
ground ends the run as a crash that the summary and report say; the survey (shortened to its
first line) keeps the payload box clear of the ground and georeferences it to centimetres.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from slung_analysis.core.series import load_series
from slung_cli.main import main as slung
from slung_cli.testing import WITHOUT_SENSING, run_arguments


def test_liftoff_stays_put_while_slack_then_lifts_and_hangs_l_below(tmp_path):
    assert slung(run_arguments("liftoff", tmp_path, settings=["duration=6"])) == 0
    series = load_series(tmp_path / "bag")
    slack = series.slack
    assert slack[0] and not slack[-1] and np.sum(slack[1:] & ~slack[:-1]) == 0  # slack once
    resting = series.payload[slack]
    assert np.ptp(resting, axis=0) == pytest.approx([0.0, 0.0, 0.0], abs=1e-6)
    assert resting[0] == pytest.approx([0.3, 0.0, 0.075], abs=1e-9)
    hang = series.drone[-1] - series.payload[-1]
    assert np.linalg.norm(hang) == pytest.approx(1.0, abs=1e-6)  # taut: L below the drone
    assert hang[2] > 0.95  # hanging, still swinging a little
    assert series.payload[-1][2] > 1.0  # off the ground
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["ground"]["ground_strikes"] == 0 and summary["cable_slack_events"] == 1
    assert summary["min_cable_tension_n"] == 0.0 and summary["status"] == "completed"


def test_a_drone_flown_into_the_ground_ends_the_run_as_a_crash(tmp_path):
    down = "trajectory.waypoints=[0,0,0,1.3,1,0,0,-1.0]"
    assert (
        slung(
            [
                "run",
                "thesis_step",
                "--set",
                down,
                "--set",
                "duration=8",
                *WITHOUT_SENSING,
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "crashed" and "reached the ground" in summary["status_detail"]
    assert summary["sim_time_s"] < 8.0
    assert "The run ended early: crashed" in (tmp_path / "report.md").read_text()


def test_the_survey_keeps_the_payload_clear_and_georeferences_it(tmp_path):
    assert slung(run_arguments("gpr_survey", tmp_path, settings=["duration=18"])) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    ground = summary["ground"]
    assert ground["ground_strikes"] == 0 and ground["ground_contact_s"] == 0.0
    assert 0.3 < ground["payload_clearance_min_m"] and ground["payload_clearance_mean_m"] < 0.6
    geo = summary["georeferencing"]
    # outdoors an estimate a GNSS fix (10 Hz) and a LiDAR scan (10 Hz)
    assert geo["estimates"] > 10 * 18 and geo["max_horizontal_m"] < 0.1
    assert max(geo["rms_m"].values()) < 0.03
