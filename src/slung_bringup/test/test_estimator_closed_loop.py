"""The asynchronous estimator on a simulated flight: accuracy, consistency, ordering, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import chi2

from slung_control.core.controller import CascadeController, ControllerConfig
from slung_control.core.mixer import Mixer
from slung_control.core.trajectory import StepTrajectory, Waypoint
from slung_estimation.core.adaptive import AdaptationConfig
from slung_estimation.core.config import DISTURBANCE_NOISE
from slung_estimation.core.estimator import SlungEstimator
from slung_estimation.core.measurements import acceleration_in_map
from slung_estimation.core.quantization import RingQuantization, ring_coordinate
from slung_estimation.core.settings import EstimatorConfig
from slung_model import dynamics
from slung_model.rotations import rotation_matrix
from slung_sim.core.plant import PlantConfig
from slung_sim.core.simulation import SensorConfig, VehicleSimulation
from slung_tuning.closed_loop import ClosedLoop

PAYLOAD_SIGMA = np.sqrt([8e-5, 9e-6])
G = dynamics.SlungParams().gravity


def fly_and_estimate(seconds=8.0, seed=3, config=None, quantizer=None):
    """Fly a step, estimate; detections white (thesis R) or quantized by ``quantizer`` + 1 mm."""
    sim = VehicleSimulation(
        PlantConfig(), dynamics.initial_state((0.0, 0.0, 1.2)), SensorConfig(seed=seed)
    )
    loop = ClosedLoop(
        sim,
        CascadeController(ControllerConfig()),
        Mixer(),
        StepTrajectory([Waypoint(0, 0, 0, 1.2), Waypoint(1.0, 0.6, -0.4, 1.2)]),
    )
    x0 = np.concatenate([sim.plant.state[0:5], sim.plant.state[5:10]])
    est = SlungEstimator(config or EstimatorConfig(), x0)
    rng = np.random.default_rng(seed + 100)
    truth = {}
    estimates = []
    out = sim.outputs
    for k in range(int(seconds * 1000)):
        cmd, throttle = loop.control(out)
        t = out.time_ns
        truth[t] = np.concatenate([sim.plant.state[0:5], sim.plant.state[5:10]])
        est.add_input(t, throttle, out.imu.orientation)
        if est.config.accel_noise:
            imu = out.imu
            est.add_acceleration(
                t, acceleration_in_map(imu.orientation, imu.linear_acceleration, G)
            )
        for pose in out.mocap:
            est.add_pose(pose.stamp_ns, pose.position)
        if k % 100 == 0 and quantizer is None:
            rel = sim.plant.state[3:5] - sim.plant.state[0:2]
            est.add_payload(t, rel + rng.normal(0.0, PAYLOAD_SIGMA))
        elif k % 100 == 0:
            est.add_payload(t, *quantized_detection(sim, quantizer, rng))
        estimates += est.process()
        out = sim.step(throttle)
    estimates += est.process(flush=True)
    return est, estimates, truth


def quantized_detection(sim, quantizer, rng):
    """Return an ideal ring quantizer's detection (centroid at the cell centre) + 1 mm noise."""
    rotation = rotation_matrix(sim.plant.quaternion)
    relative = sim.plant.payload_position - sim.plant.drone_position
    coordinate, spacing = ring_coordinate(rotation.T @ relative)
    error = rotation[:, 0] * spacing * quantizer.error(coordinate)
    return (relative + error)[:2] + rng.normal(0.0, 1e-3, 2), rotation


@pytest.fixture(scope="module")
def run():
    return fly_and_estimate()


def test_errors_stay_inside_the_filters_own_three_sigma(run):
    _, estimates, truth = run
    inside, total = 0, 0
    for e in estimates:
        if e.stamp_ns < 1_000_000_000:
            continue  # after the initial transient
        err = e.x - truth[e.stamp_ns]
        sigma = np.sqrt(np.diag(e.P))
        inside += int(np.sum(np.abs(err) <= 3 * sigma))
        total += len(err)
    assert inside / total > 0.99


def test_accuracy_of_positions_and_consistency_of_nees(run):
    _, estimates, truth = run
    rel_err, drone_err, nees = [], [], []
    for e in estimates:
        if e.stamp_ns < 1_000_000_000:
            continue
        x_true = truth[e.stamp_ns]
        err = e.x - x_true
        drone_err.append(err[0:3])
        rel_err.append([err[3] - err[0], err[4] - err[1]])
        nees.append(err @ np.linalg.solve(e.P, err))
    assert np.sqrt(np.mean(np.square(drone_err), axis=0)).max() < 0.003
    # thesis H1: payload relative to the drone within 2.0 cm (x) and 1.7 cm (y), here with
    # measurements
    # as noisy as the thesis's R (eq. 4.32), not our tracker's (which is better)
    assert np.all(np.sqrt(np.mean(np.square(rel_err), axis=0)) < [0.020, 0.017])
    within = np.mean(np.array(nees) <= chi2.ppf(0.95, 10))
    assert within > 0.8


IDEAL_QUANTIZER = tuple(0.5 - (np.arange(20) + 0.5) / 20)  # error ½ − φ ring spacings


def payload_x_statistics(estimates, truth):
    """RMS of the payload − drone x error and the mean of its e² / P, after the first second."""
    error, ratio = [], []
    for e in estimates:
        if e.stamp_ns < 1_000_000_000:
            continue
        err = e.x - truth[e.stamp_ns]
        j = np.zeros(len(e.x))
        j[3], j[0] = 1.0, -1.0
        error.append(j @ err)
        ratio.append((j @ err) ** 2 / (j @ e.P @ j))
    return float(np.sqrt(np.mean(np.square(error)))), float(np.mean(ratio))


def test_a_ring_quantized_lidar_modelled_beats_the_best_white_noise_model():
    """The VLP-16's rings quantize the centroid along base x (2° cells, 3.5 cm at 1 m).

    An ideal quantizer (the centroid at the cell centre) + 1 mm white noise, a filter that trusts
    its model (W 1 % of the thesis's). Told white noise of the quantizer's variance (Δ²/12,
    Widrow's model: the best white R), the filter is less accurate than told the quantizer
    (``ring_error``, statistically linearized), whose σ still covers its error.
    """
    quantizer = RingQuantization(IDEAL_QUANTIZER)
    spacing = math.radians(2.0)  # at the 1 m cable
    trusting = tuple(1e-2 * w for w in EstimatorConfig.input_noise)
    white = EstimatorConfig(input_noise=trusting, payload_noise=(spacing**2 / 12 + 1e-6, 1e-6))
    modelled = EstimatorConfig(
        input_noise=trusting, payload_noise=(1e-6, 1e-6), ring_error=IDEAL_QUANTIZER
    )
    rms_white, _ = payload_x_statistics(*fly_and_estimate(config=white, quantizer=quantizer)[1:])
    rms_modelled, ratio_modelled = payload_x_statistics(
        *fly_and_estimate(config=modelled, quantizer=quantizer)[1:]
    )
    assert rms_modelled < 0.9 * rms_white  # measured: 0.48 against 0.57 cm
    assert 0.3 < ratio_modelled < 1.5  # mean e² / P of the payload x: 0.57


def drone_velocity_statistics(estimates, truth):
    """RMS of the drone's velocity error and the mean of its e² / P per axis, after 1 s."""
    rows = [e for e in estimates if e.stamp_ns >= 1_000_000_000]
    error = np.array([e.x[5:8] - truth[e.stamp_ns][5:8] for e in rows])
    variance = np.array([np.diag(e.P)[5:8] for e in rows])
    return np.sqrt(np.mean(error**2, axis=0)), np.mean(error**2 / variance, axis=0)


def test_the_accelerometer_makes_the_drone_velocity_more_accurate_and_keeps_it_honest():
    """The IMU's accelerometer as a measurement of the drone's acceleration (augmented model).

    It sees the drone's unknown force directly, so the velocity integrates a known acceleration
    instead of a random walk's guess. Measured on this flight: velocity RMS 5.7 / 5.8 / 4.9 mm/s
    without it, its e² / P 0.44-0.55 (a σ twice the error); with it 1.7-1.8 mm/s, e² / P
    0.83-0.95. Its R is the accelerometer's own (σ 0.05 m/s²) plus the attitude's share
    (``tune-ekf --accelerometer``). The estimates stay those of the poses and detections.
    """
    base = dict(
        input_noise=(8e-7, 8e-7, 8e-7, 2.4e-6, 2.4e-6),  # a model trusted (OUTDOOR's W)
        disturbance_noise=DISTURBANCE_NOISE,
        adaptation=AdaptationConfig(2.0),
    )
    plain = fly_and_estimate(config=EstimatorConfig(**base))
    accel = EstimatorConfig(**base, accel_noise=(3.6e-3, 3.5e-3, 2.7e-3))
    with_accel = fly_and_estimate(config=accel)
    rms_plain, ratio_plain = drone_velocity_statistics(*plain[1:])
    rms, ratio = drone_velocity_statistics(*with_accel[1:])
    assert np.all(rms < 0.5 * rms_plain), (rms, rms_plain)
    assert np.all((ratio > 0.6) & (ratio < 1.5)), ratio
    assert np.all(np.abs(np.log(ratio)) < np.abs(np.log(ratio_plain))), (ratio, ratio_plain)
    est = with_accel[0]
    # one sample every accel_interval (5 ms) of the 8 s
    assert est.counters["accel_accepted"] > 0.99 * 1600 and est.counters["accel_rejected"] < 10
    assert len(with_accel[1]) == len(plain[1])  # one estimate per pose and detection


def test_counters_and_ordering(run):
    est, estimates, _ = run
    assert est.counters["late"] == 0 and est.counters["resets"] == 0
    assert est.counters["pose_accepted"] > 700 and est.counters["payload_accepted"] >= 75
    stamps = [e.stamp_ns for e in estimates]
    assert stamps == sorted(stamps)


def test_late_and_non_finite_measurements_are_counted_not_applied():
    config = EstimatorConfig(accel_noise=(1e-2, 1e-2, 1e-2))
    est = SlungEstimator(config, np.array([0, 0, 1, 0, 0, 0, 0, 0, 0, 0], dtype=float))
    est.add_input(0, [0.612] * 4, [1, 0, 0, 0])
    est.add_pose(500_000_000, [0.0, 0.0, 1.0])
    est.process(flush=True)
    est.add_pose(100_000_000, [0.0, 0.0, 1.0])  # older than the filter now
    est.add_pose(600_000_000, [np.nan, 0.0, 1.0])
    est.add_input(600_000_000, [np.nan] * 4, [1, 0, 0, 0])
    est.add_acceleration(600_000_000, [0.0, np.inf, 0.0])
    est.process(flush=True)
    assert (
        est.counters["late"] == 1
        and est.counters["pose_rejected"] == 1
        and est.counters["rejected_inputs"] == 1
        and est.counters["accel_rejected"] == 1
    )
    assert np.all(np.isfinite(est.filter.x))


def test_pendulum_filter_tracks_the_rig_within_the_thesis_bounds():
    """Thesis §4.3.1.2 rig: L 1.71 m, m 0.65 kg, y0 0.65 m; LiDAR-like x, y at 10 Hz."""
    from slung_estimation.core.pendulum import PendulumEstimator
    from slung_estimation.core.settings import PendulumConfig
    from slung_model.dynamics import SlungParams
    from slung_sim.core.plant import SlungPlant

    params = SlungParams(payload_mass=0.65, cable_length=1.71, fixed_drone=True)
    plant = SlungPlant(
        PlantConfig(params), dynamics.initial_state((0, 0, 2.6), payload_offset=(0.0, 0.65))
    )
    est = PendulumEstimator(PendulumConfig(params), np.array([0.0, 0.65, 0.0, 0.0]), 0)
    rng = np.random.default_rng(1)
    errors = []
    for k in range(22000):
        plant.step(np.zeros(4))
        if k % 100 == 99:
            rel = plant.state[3:5] - plant.state[0:2]
            e = est.add_detection(plant.time_ns, rel + rng.normal(0.0, [0.009, 0.003]))
            errors.append(e.x[:2] - rel)
    errors = np.abs(np.array(errors[20:]))
    assert (
        errors[:, 0].max() < 0.06 and errors[:, 1].max() < 0.035
    )  # thesis: within ±6 cm (x), ±3.5 cm (y)
    assert est.counters["payload_accepted"] == 220
