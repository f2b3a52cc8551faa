"""The asynchronous estimator on a simulated flight: accuracy, consistency, ordering, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import chi2

from slung_control.core.controller import CascadeController, ControllerConfig
from slung_control.core.mixer import Mixer
from slung_control.core.trajectory import StepTrajectory, Waypoint
from slung_estimation.core.estimator import EstimatorConfig, SlungEstimator
from slung_model import dynamics
from slung_sim.core.plant import PlantConfig
from slung_sim.core.simulation import SensorConfig, VehicleSimulation
from slung_tuning.closed_loop import ClosedLoop

PAYLOAD_SIGMA = np.sqrt([8e-5, 9e-6])


def fly_and_estimate(seconds=8.0, seed=3):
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
    est = SlungEstimator(EstimatorConfig(), x0)
    rng = np.random.default_rng(seed + 100)
    truth = {}
    estimates = []
    out = sim.outputs
    for k in range(int(seconds * 1000)):
        cmd, throttle = loop.control(out)
        t = out.time_ns
        truth[t] = np.concatenate([sim.plant.state[0:5], sim.plant.state[5:10]])
        est.add_input(t, throttle, out.imu.orientation)
        for pose in out.mocap:
            est.add_pose(pose.stamp_ns, pose.position)
        if k % 100 == 0:
            rel = sim.plant.state[3:5] - sim.plant.state[0:2]
            est.add_payload(t, rel + rng.normal(0.0, PAYLOAD_SIGMA))
        estimates += est.process()
        out = sim.step(throttle)
    estimates += est.process(flush=True)
    return est, estimates, truth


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


def test_counters_and_ordering(run):
    est, estimates, _ = run
    assert est.counters["late"] == 0 and est.counters["resets"] == 0
    assert est.counters["pose_accepted"] > 700 and est.counters["payload_accepted"] >= 75
    stamps = [e.stamp_ns for e in estimates]
    assert stamps == sorted(stamps)


def test_late_and_non_finite_measurements_are_counted_not_applied():
    est = SlungEstimator(EstimatorConfig(), np.array([0, 0, 1, 0, 0, 0, 0, 0, 0, 0], dtype=float))
    est.add_input(0, [0.612] * 4, [1, 0, 0, 0])
    est.add_pose(500_000_000, [0.0, 0.0, 1.0])
    est.process(flush=True)
    est.add_pose(100_000_000, [0.0, 0.0, 1.0])  # older than the filter now
    est.add_pose(600_000_000, [np.nan, 0.0, 1.0])
    est.add_input(600_000_000, [np.nan] * 4, [1, 0, 0, 0])
    est.process(flush=True)
    assert (
        est.counters["late"] == 1
        and est.counters["pose_rejected"] == 1
        and est.counters["rejected_inputs"] == 1
    )
    assert np.all(np.isfinite(est.filter.x))


def test_pendulum_filter_tracks_the_rig_within_the_thesis_bounds():
    """Thesis §4.3.1.2 rig: L 1.71 m, m 0.65 kg, y0 0.65 m; LiDAR-like x, y at 10 Hz."""
    from slung_estimation.core.estimator import PendulumConfig, PendulumEstimator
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
