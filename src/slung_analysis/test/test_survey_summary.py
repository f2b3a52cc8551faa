"""The survey's summary against flights whose cross-track distance and coverage are known."""

from __future__ import annotations

import numpy as np
import pytest

from slung_analysis.core.series import RunSeries
from slung_analysis.core.summary import survey_summary


def flown(offset: float, reach: float) -> RunSeries:
    """Return a run whose antenna flies line 0 (x 0 → 4 m) ``offset`` m left, up to ``reach``."""
    t = np.linspace(0.0, 10.0, 1001)
    x = np.clip(t - 1.0, -1.0, reach)  # 1 m of lead-in before the line, then 1 m/s
    payload = np.stack([x, np.full_like(t, offset), np.full_like(t, 0.5)], axis=1)
    zeros = np.zeros_like(t)
    series = RunSeries(
        t=t,
        drone=payload + [0.0, 0.0, 1.0],
        payload=payload,
        rpy=np.zeros((len(t), 3)),
        swing=zeros,
        tension=zeros + 1.7,
        slack=np.zeros(len(t), dtype=bool),
    )
    # survey_lines: t_on t_off number x0 y0 x1 y1, and a turn (number -1) that is no line
    lines = [1.0, 5.0, 0, 0.0, 0.0, 4.0, 0.0, 5.0, 6.0, -1, 4.0, 0.0, 4.0, 1.0]
    series.configuration = {"nodes": {"trajectory": {"survey_lines": lines}}}
    return series


def test_a_line_flown_off_by_a_constant_distance_has_that_cross_track_error():
    survey = survey_summary(flown(0.03, 4.0))
    assert survey["lines"] == 1
    assert survey["cross_track_rms_m"] == pytest.approx(0.03)
    assert survey["cross_track_max_m"] == pytest.approx(0.03)
    assert survey["coverage_pct"] == pytest.approx(100.0, abs=0.5)


def test_a_line_flown_half_way_covers_half_of_it():
    survey = survey_summary(flown(0.0, 2.0))
    assert survey["coverage_pct"] == pytest.approx(50.0, abs=0.5)


def test_a_run_without_lines_has_no_survey():
    series = flown(0.0, 4.0)
    series.configuration = {"nodes": {"trajectory": {}}}
    assert survey_summary(series) is None
