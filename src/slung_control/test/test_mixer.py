"""Mixer against the plant's forward matrix and thesis §6.1.2.3's motor rules."""

from __future__ import annotations

import numpy as np
import pytest

from slung_control.core.mixer import Mixer
from slung_model.actuation import QDroneActuation


def test_round_trip_through_the_plant_matrix():
    act = QDroneActuation()
    mixer = Mixer(act)
    rng = np.random.default_rng(1)
    for u in rng.uniform(0.05, 0.95, (50, 4)):
        result = mixer.mix(act.wrench_from_throttle(u))
        assert np.allclose(result.throttle, u, atol=1e-12) and not result.saturated


@pytest.mark.parametrize("row, faster", [(1, {2, 3}), (2, {0, 2}), (3, {0, 3})])
def test_positive_torques_speed_up_the_motors_the_thesis_names(row, faster):
    """Roll: motors 3, 4; pitch: motors 1, 3; yaw: motors 1, 4 (thesis §6.1.2.3, 0-based here)."""
    wrench = np.array([12.5, 0.0, 0.0, 0.0])
    wrench[row] = 0.05
    u = Mixer().mix(wrench).throttle
    hover = Mixer().mix([12.5, 0.0, 0.0, 0.0]).throttle
    for motor in range(4):
        assert (u[motor] > hover[motor]) == (motor in faster)


def test_saturation_clips_and_flags():
    result = Mixer().mix([30.0, 0.5, 0.0, 0.0])
    assert result.saturated and result.throttle.max() == 1.0 and result.throttle.min() >= 0.0


@pytest.mark.parametrize("bad", [[np.nan, 0, 0, 0], [12.0, np.inf, 0, 0], [1.0, 2.0]])
def test_non_finite_or_malformed_wrenches_are_rejected(bad):
    with pytest.raises(ValueError):
        Mixer().mix(bad)


def test_batched_mixing():
    w = np.array([[12.5, 30.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    result = Mixer().mix(w)
    assert result.throttle.shape == (4, 2) and list(result.saturated) == [False, True]


def test_one_vehicle_on_floats_matches_the_batch_columns():
    """The float path of one vehicle against the batch's matrix product, saturation included."""
    rng = np.random.default_rng(4)
    wrenches = rng.normal([12.5, 0.0, 0.0, 0.0], [4.0, 0.3, 0.3, 0.05], (500, 4))
    batch = Mixer().mix(wrenches.T)
    for k, w in enumerate(wrenches):
        one = Mixer().mix(w)
        assert np.allclose(one.throttle, batch.throttle[:, k], rtol=0.0, atol=1e-14)
        assert one.saturated == bool(batch.saturated[k])
    assert 0.1 < batch.saturated.mean() < 0.9  # both sides of the clip were exercised
