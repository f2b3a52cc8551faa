"""Step metrics against closed-form responses; a run's status from its runner and its plant."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slung_analysis.core.metrics import attitude_sse, enu_z_to_thesis_z, step_metrics
from slung_analysis.core.series import RunSeries
from slung_analysis.core.summary import chattering_summary


def test_first_order_response_settles_at_tau_ln_50():
    tau, t = 0.8, np.arange(0.0, 20.0, 1e-3)
    y = np.where(t < 5.0, 0.0, 1.0 - np.exp(-(t - 5.0) / tau))
    m = step_metrics(t, y, 0.0, 1.0, 5.0)
    assert m.settling_time_s == pytest.approx(tau * math.log(50.0), abs=2e-3)
    assert m.overshoot_pct == 0.0 and m.steady_state_error_m < 1e-6


def test_second_order_overshoot_matches_the_damping_formula():
    zeta, wn = 0.3, 2.0
    t = np.arange(0.0, 30.0, 1e-3)
    wd = wn * math.sqrt(1 - zeta**2)
    y = 2.0 - 2.0 * np.exp(-zeta * wn * t) * (
        np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t)
    )
    m = step_metrics(t, y, 0.0, 2.0, 0.0)
    assert m.overshoot_pct == pytest.approx(
        100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)), rel=1e-3
    )


def test_a_response_that_never_settles_is_reported_as_none():
    t = np.arange(0.0, 10.0, 1e-2)
    m = step_metrics(t, np.sin(t), 0.0, 1.0, 0.0)
    assert m.settling_time_s is None


def test_attitude_sse_scales_to_control_rate_samples_and_z_flips_for_the_thesis():
    assert attitude_sse(np.full(100, 0.1), sample_rate=100.0) == pytest.approx(1000 * 0.01)
    assert list(enu_z_to_thesis_z([1.3, -0.2])) == [-1.3, 0.2]


def test_chattering_counts_only_the_commands_the_plant_flew():
    """A sign law switching every 1 ms step has a total variation of 2 k / dt per second.

    The answer to the final state (never applied) and a second answer to the first sample,
    recorded or not depending on the run's first and last moments, change nothing.
    """
    t = np.arange(0.0, 1.0 + 1e-9, 0.01)  # states at 100 Hz up to the final one at 1 s
    zeros = np.zeros((len(t), 3))
    series = RunSeries(t, zeros, zeros, zeros, t * 0.0, t * 0.0, t * 0.0 > 1.0)
    stamps = np.arange(0.0, 1.0 - 1e-9, 1e-3)  # the commands flown: 0 .. 0.999 s
    k = 0.3
    switching = k * (-1.0) ** np.arange(len(stamps))
    series.torque = np.stack([stamps, switching, 0.0 * stamps, 0.0 * stamps], axis=1)
    flown = chattering_summary(series)
    assert flown["torque_total_variation_per_s"]["roll"] == pytest.approx(2 * k / 1e-3, rel=2e-3)
    series.torque = np.vstack([series.torque[:1], series.torque, [1.0, 5.0, 0.0, 0.0]])
    assert chattering_summary(series) == flown


def test_an_interrupted_run_is_interrupted_though_the_plants_last_word_was_lost():
    from slung_analysis.core.summary import run_status

    running = {"stop_reason": "running", "stop_detail": "stepping"}
    lost = run_status({"interrupted": "true"}, running, 3.63)
    assert lost["status"] == "interrupted" and "t=3.630 s" in lost["status_detail"]
    said = {"stop_reason": "interrupted", "stop_detail": "by SIGINT at t=3.620 s"}
    assert run_status({"interrupted": "true"}, said, 3.63) == {
        "status": "interrupted",
        "status_detail": "by SIGINT at t=3.620 s",
    }
    failed = {"interrupted": "false", "status": "failed", "status_detail": "recorder died"}
    assert run_status(failed, running, 3.63)["status"] == "failed"
    assert run_status({"interrupted": "false"}, running, 3.63)["status"] == "running"
