"""The EKF front end's sequencing: estimates independent of how late the LiDAR chain delivers."""

from __future__ import annotations

import numpy as np
import pytest

from slung_estimation.core.config import EKF_PARAMETERS, front_end
from slung_estimation.core.front_end import EstimatorFrontEnd
from slung_estimation.core.settings import EstimatorConfig
from slung_model.dynamics import SlungParams
from slung_model.parameters import ParameterRangeError, resolve_parameters

MS = 1_000_000


def _stream(detection_delay_ms: int) -> list[tuple[int, str, object]]:
    """3 s of hover: IMU and motor at 1 kHz, pose at 100 Hz, detections at 10 Hz.

    Returns (arrival order key, kind, payload) sorted by arrival: every message arrives at its
    stamp, except detections, which arrive ``detection_delay_ms`` after theirs.
    """
    params = SlungParams()
    hover = (params.drone_mass + params.payload_mass) * params.gravity / (4 * EstimatorConfig.kf)
    rng = np.random.default_rng(0)
    events = []
    for k in range(3000):
        t = k * MS
        events.append((t, 0, "imu", (t, (1.0, 0.0, 0.0, 0.0))))
        events.append((t, 1, "motor", (t, np.full(4, hover))))
        if k % 10 == 0:
            events.append((t, 2, "pose", (t, rng.normal(0.0, 1e-3, 3) + [0.0, 0.0, 1.3])))
        if k % 100 == 50:
            centroid = (rng.normal(0.0, 5e-3), rng.normal(0.0, 5e-3), -params.cable_length)
            events.append((t + detection_delay_ms * MS, 3, "detection", (t, True, centroid)))
    return sorted(events, key=lambda e: (e[0], e[1]))


def _run(detection_delay_ms: int, detection_timeout: float) -> tuple[list, dict]:
    front = EstimatorFrontEnd(EstimatorConfig(detection_timeout=detection_timeout))
    out = []
    for _, _, kind, args in _stream(detection_delay_ms):
        if kind == "imu":
            out += front.on_imu(*args)
        elif kind == "motor":
            out += front.on_motor(*args)
        elif kind == "pose":
            out += front.on_pose(*args)
        else:
            out += front.on_detection(*args)
    out += front.flush()
    return out, front.estimator.counters


def _same(a: list, b: list) -> bool:
    return len(a) == len(b) and all(
        x.stamp_ns == y.stamp_ns and np.allclose(x.x, y.x, atol=1e-12, rtol=0)
        for x, y in zip(a, b)
    )


def test_waiting_for_detections_makes_a_late_lidar_chain_invisible():
    prompt, prompt_counts = _run(80, detection_timeout=5.0)
    late, late_counts = _run(1500, detection_timeout=5.0)  # ten times the lag
    assert prompt_counts["payload_accepted"] == late_counts["payload_accepted"] == 30
    assert late_counts["late"] == 0
    assert _same(prompt, late)


def test_without_the_wait_the_lag_alone_drops_late_detections():
    prompt, prompt_counts = _run(80, detection_timeout=0.0)  # within the 0.15 s lag
    late, late_counts = _run(1500, detection_timeout=0.0)
    assert prompt_counts["late"] == 0 and prompt_counts["payload_accepted"] == 30
    # late: every detection older than the newest input (2.999 s) less the lag when it came
    assert late_counts["late"] == 28 and late_counts["payload_accepted"] == 2
    assert not _same(prompt, late)
    # the wait changes nothing when the detections are prompt
    assert _same(prompt, _run(80, detection_timeout=5.0)[0])


def test_a_dead_lidar_stalls_the_estimates_no_longer_than_the_timeout():
    front = EstimatorFrontEnd(EstimatorConfig(detection_timeout=0.5))
    hover = np.full(4, 0.5)
    stamps = []
    for k in range(2000):
        t = k * MS
        came = front.on_imu(t, (1.0, 0.0, 0.0, 0.0)) + front.on_motor(t, hover)
        if k % 10 == 0:
            came += front.on_pose(t, (0.0, 0.0, 1.3))
        stamps += [(t, e.stamp_ns) for e in came]
    assert stamps, "estimates came once the inputs ran past the timeout"
    first_arrival = stamps[0][0]
    assert 0.5e9 < first_arrival <= 0.5e9 + 20 * MS  # held for the timeout, then released
    later = [a - s for a, s in stamps if a > first_arrival]
    assert later and max(later) <= 0.15e9 + 10 * MS  # from then on only the lag


def _hover_with_unknown_force(accel_noise: tuple, samples: int = 2000) -> EstimatorFrontEnd:
    """Hold a hover on 90 % of the hover thrust: an unknown force carries the other 10 %.

    The IMU reads the specific force of a vehicle at rest (g up), every 100th sample NaN.
    """
    params = SlungParams()
    hover = (params.drone_mass + params.payload_mass) * params.gravity / (4 * EstimatorConfig.kf)
    config = EstimatorConfig(disturbance_noise=(0.07,) * 3 + (0.014,) * 2, accel_noise=accel_noise)
    front = EstimatorFrontEnd(config)
    rng = np.random.default_rng(1)
    for k in range(samples):
        t = k * MS
        force = (
            (np.nan, 0.0, params.gravity)
            if k % 100 == 99
            else rng.normal(0, 0.05, 3) + [0, 0, params.gravity]
        )
        front.on_imu(t, (1.0, 0.0, 0.0, 0.0), force)
        front.on_motor(t, np.full(4, 0.9 * hover))
        if k % 10 == 0:
            front.on_pose(t, rng.normal(0.0, 1e-3, 3) + [0.0, 0.0, 1.3])
    front.flush()
    return front


def test_the_accelerometer_finds_an_unknown_force_on_the_drone_and_rejects_nan_samples():
    params = SlungParams()
    missing = 0.1 * (params.drone_mass + params.payload_mass) * params.gravity
    with_accel = _hover_with_unknown_force((2.5e-3,) * 3)
    without = _hover_with_unknown_force(())
    f = with_accel.estimator.filter
    error, sigma = abs(f.x[12] - missing), np.sqrt(f.P[12, 12])
    assert error < 3.0 * sigma and sigma < 0.03 * missing, (f.x[12], missing, sigma)
    # from the poses alone the force shows only through two integrals
    assert sigma < np.sqrt(without.estimator.filter.P[12, 12]) / 3.0
    counters = {**with_accel.counters, **with_accel.estimator.counters}
    assert counters["rejected_accel"] == 20 and counters["accel_accepted"] > 390  # 200 Hz
    assert (
        "accel_accepted" in without.estimator.counters and without.counters["rejected_accel"] == 0
    )


def test_an_accelerometer_noise_partly_zero_is_refused_not_half_used():
    values = resolve_parameters(EKF_PARAMETERS, {"accel_noise": [0.0, 1e-3, 1e-3]}, "ekf")
    with pytest.raises(ParameterRangeError, match="accel_noise"):
        front_end(values)
    off = resolve_parameters(EKF_PARAMETERS, {}, "ekf")
    assert front_end(off).config.accel_noise == ()  # the default: the thesis filter
