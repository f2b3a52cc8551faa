"""The disturbance-noise adaptation finds the true random-walk density from the innovations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slung_estimation.core.adaptive import (
    SCALED_BY,
    AdaptationConfig,
    DisturbanceNoiseAdaptation,
    MeasurementNoiseAdaptation,
)
from slung_estimation.core.ekf import ExtendedKalmanFilter


class RandomWalks:
    """Five independent random walks ḋ = w (the augmented filter's force states alone)."""

    def f(self, x, u):
        return np.zeros(5)

    def jacobians(self, x, u):
        return np.zeros((5, 5)), np.eye(5)


def adapted_scales(q_true: float, q_nominal: float, seconds: float = 100.0, seed: int = 0):
    """Track walks of density ``q_true`` with a filter told ``q_nominal``; mean log scales."""
    rng = np.random.default_rng(seed)
    dt, R = 0.01, 0.01
    adaptation = DisturbanceNoiseAdaptation(
        AdaptationConfig(time_constant=2.0), np.full(5, q_nominal), offset=0
    )
    kf = ExtendedKalmanFilter(
        RandomWalks(), np.zeros(5), np.eye(5), np.diag(np.full(5, q_nominal))
    )
    truth = np.zeros(5)
    logs = {kind: [] for kind in SCALED_BY}
    steps = int(seconds / dt)
    for k in range(1, steps + 1):
        truth += math.sqrt(q_true * dt) * rng.standard_normal(5)
        kf.predict(np.zeros(5), dt)
        kinds = ["pose"] + (["payload"] if k % 10 == 0 else [])  # 100 Hz and 10 Hz
        for kind in kinds:
            rows = list(SCALED_BY[kind])
            H = np.eye(5)[rows]
            z = truth[rows] + math.sqrt(R) * rng.standard_normal(len(rows))
            result = kf.update(z, kf.x[rows], H, R * np.eye(len(rows)))
            adaptation.observe(kind, int(k * dt * 1e9), result.nis, len(rows), kf.Qu)
            if k > steps // 2:
                logs[kind].append(adaptation.log_scale[kind])
    return {kind: math.exp(np.mean(v)) for kind, v in logs.items()}


@pytest.mark.parametrize("wrong_by", [100.0, 0.03])
def test_the_scale_converges_to_the_true_density_from_either_side(wrong_by):
    q_true = 1.0
    scales = adapted_scales(q_true, q_true * wrong_by)
    for kind, scale in scales.items():
        # the filter then runs on scale · q_nominal: within 20 % of the truth
        assert scale * wrong_by == pytest.approx(1.0, rel=0.2), (kind, scale * wrong_by)


def test_without_a_time_constant_the_filter_keeps_its_noise():
    assert not AdaptationConfig().active
    noise = np.diag(np.full(5, 2.0))
    adaptation = DisturbanceNoiseAdaptation(AdaptationConfig(1.0, 0.5, 2.0), np.full(5, 2.0), 0)
    adaptation.observe("pose", 0, 3.0, 3, noise)
    adaptation.observe("pose", 10**9, 1e9, 3, noise)  # a huge NIS: capped at max_scale
    np.testing.assert_allclose(np.diag(noise), [4.0, 4.0, 4.0, 2.0, 2.0])


def test_the_detection_noise_follows_the_residuals_to_the_true_variance():
    # a payload sensor 10x noisier than the filter is told: R converges to the true variance
    rng = np.random.default_rng(1)
    r_true, r_told, q, dt = 4e-4, 4e-5, 1e-4, 0.1
    adaptation = MeasurementNoiseAdaptation(2.0, [r_told, r_told])
    kf = ExtendedKalmanFilter(RandomWalks(), np.zeros(5), np.eye(5), np.diag(np.full(5, q)))
    truth, H, late = np.zeros(5), np.eye(5)[3:5], []
    for k in range(1, 3001):  # 300 s at 10 Hz
        truth += math.sqrt(q * dt) * rng.standard_normal(5)
        kf.predict(np.zeros(5), dt)
        z = truth[3:5] + math.sqrt(r_true) * rng.standard_normal(2)
        kf.update(z, kf.x[3:5], H, adaptation.matrix)
        adaptation.observe(int(k * dt * 1e9), z - kf.x[3:5], H @ kf.P @ H.T)
        if k > 1500:
            late.append(adaptation.variance)
    np.testing.assert_allclose(np.mean(late, axis=0), [r_true, r_true], rtol=0.15)
