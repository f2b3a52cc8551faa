"""The RTK receiver against closed forms.

Rate and latency, its error statistics against their closed forms, the honesty of the covariance
it reports, the fix-state schedule, seeded streams.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from slung_model import dynamics
from slung_model.actuation import QDroneActuation
from slung_model.receivers import ACCURACY
from slung_sim.core.gnss import GnssConfig, GnssReceiver, parse_episodes
from slung_sim.core.plant import PlantConfig
from slung_sim.core.simulation import SensorConfig, VehicleSimulation

HOVER = np.full(4, QDroneActuation().hover_throttle(1.275))
STILL = np.array([1.0, -2.0, 3.0])


def fixes(config: GnssConfig, seconds: float, seed: int = 0, step_ns: int = 1_000_000):
    """Every fix of a receiver on a still antenna at STILL, sampled every ``step_ns``."""
    receiver = GnssReceiver(config, np.random.default_rng(seed))
    out = []
    for k in range(int(seconds * 1e9 / step_ns) + 1):
        t = k * step_ns
        receiver.observe(t, STILL)
        out += [(t, fix) for fix in receiver.release(t)]
    return out


def test_fixes_come_at_the_rate_each_released_after_the_latency():
    got = fixes(GnssConfig(rate=10.0, latency=0.05), 2.0)
    stamps = np.array([f.stamp_ns for _, f in got])
    released = np.array([t for t, _ in got])
    assert np.all(np.diff(stamps) == 100_000_000)
    assert np.all(released - stamps == 50_000_000)


def test_white_noise_has_the_fixed_states_sigma():
    """Without multipath the errors are N(0, σ²) per axis: σ within its chi-square interval."""
    config = GnssConfig(rate=100.0, latency=0.0, multipath_horizontal=0.0, multipath_vertical=0.0)
    errors = np.array([f.position - STILL for _, f in fixes(config, 60.0, 0, 10_000_000)])
    n = len(errors)
    expected = np.array([ACCURACY["fixed"].horizontal] * 2 + [ACCURACY["fixed"].vertical])
    low = np.sqrt(stats.chi2.ppf(0.0005, n - 1) / (n - 1))
    high = np.sqrt(stats.chi2.ppf(0.9995, n - 1) / (n - 1))
    ratio = errors.std(axis=0, ddof=1) / expected
    assert np.all((low < ratio) & (ratio < high)), ratio
    assert np.all(np.abs(errors.mean(axis=0)) < 4 * expected / math.sqrt(n))


def test_multipath_is_gauss_markov_with_its_time_constant():
    """The multipath alone: lag-k autocorrelation exp(−kΔt/τ), stationary σ_m (closed forms)."""
    tau, sigma = 1.0, 0.01
    config = GnssConfig(
        rate=10.0,
        latency=0.0,
        multipath_horizontal=sigma,
        multipath_vertical=sigma,
        multipath_time=tau,
    )
    runs = [
        np.array([f.position - STILL for _, f in fixes(config, 100.0, s, 100_000_000)])
        for s in range(10)
    ]
    white = ACCURACY["fixed"].horizontal
    east = np.concatenate([r[:, 0] for r in runs])
    # variance: σ_m² + the white σ²
    # (1000 time constants of data: the variance's relative standard error is about 4.5 %)
    assert east.var() == pytest.approx(sigma**2 + white**2, rel=0.15)
    for lag in (1, 5, 10):
        products = np.concatenate([r[lag:, 0] * r[:-lag, 0] for r in runs])
        # E[e_k e_{k+lag}] = σ_m² a^lag (the white part is uncorrelated)
        expected = sigma**2 * math.exp(-lag * 0.1 / tau)
        assert products.mean() == pytest.approx(expected, abs=0.15 * sigma**2)


def test_the_reported_covariance_is_the_true_one():
    """NEES of the fixes against their own covariance averages 3 (chi-square, 3 dof)."""
    got = [f for s in range(6) for _, f in fixes(GnssConfig(), 300.0, s, 100_000_000)]
    errors_and_sigmas = [(f.position - STILL, f.sigma) for f in got]
    nees = np.array([np.sum((e / s) ** 2) for e, s in errors_and_sigmas])
    assert nees.mean() == pytest.approx(3.0, rel=0.15)


def test_float_holds_a_bias_over_its_episode_and_an_outage_releases_nothing():
    config = GnssConfig(
        rate=10.0,
        latency=0.0,
        multipath_horizontal=0.0,
        multipath_vertical=0.0,
        episodes=parse_episodes(["float 2 12", "none 14 19"]),
    )
    got = [f for _, f in fixes(config, 25.0, 0, 100_000_000)]
    floating = np.array([f.position - STILL for f in got if f.state == "float"])
    assert len(floating) == 100
    bias = floating.mean(axis=0)
    # the bias: one draw of σ 0.2 / 0.4 m, far above the mean of 100 white draws (σ/10)
    assert np.linalg.norm(bias) > 3 * 0.4 / math.sqrt(100)
    assert {f.state for f in got} == {"fixed", "float"}
    assert not [f for f in got if 14.0 <= f.stamp_ns * 1e-9 < 19.0]
    assert got[-1].sigma[0] == pytest.approx(ACCURACY["fixed"].horizontal)


@pytest.mark.parametrize(
    "texts, message",
    [
        (["rtk 1 2"], "one of"),
        (["float 3"], "STATE START END"),
        (["float 5 4"], "start < end"),
        (["float 1 5", "none 4 6"], "overlap"),
    ],
)
def test_bad_episodes_are_refused_by_name(texts, message):
    with pytest.raises(ValueError, match=message):
        parse_episodes(texts)


def test_outdoors_the_plant_has_gnss_instead_of_mocap_and_the_imu_noise_is_unchanged():
    """A new sensor takes a new seeded stream: the IMU draws the same noise with GNSS on."""
    lab = VehicleSimulation(PlantConfig(), dynamics.initial_state(), SensorConfig(seed=4))
    outdoor = VehicleSimulation(
        PlantConfig(), dynamics.initial_state(), SensorConfig(seed=4), gnss=GnssConfig()
    )
    got_mocap = got_gnss = 0
    for _ in range(500):
        a, b = lab.step(HOVER), outdoor.step(HOVER)
        np.testing.assert_array_equal(a.imu.linear_acceleration, b.imu.linear_acceleration)
        got_mocap += len(a.mocap) + len(b.mocap)
        got_gnss += len(a.gnss) + len(b.gnss)
    assert got_gnss == 5  # 10 Hz from t = 0; the fix of 0.5 s is released at 0.55 s
    assert got_mocap == 50  # the lab's 100 Hz mocap only
