"""Mocap and IMU models: rate, transport delay, noise level, specific force, reproducibility."""

from __future__ import annotations

import numpy as np
import pytest

from slung_model import dynamics
from slung_model.actuation import QDroneActuation
from slung_model.rotations import rotation_matrix
from slung_sim.core.plant import PlantConfig
from slung_sim.core.sensors import perturb_quaternion
from slung_sim.core.simulation import SensorConfig, VehicleSimulation

HOVER = np.full(4, QDroneActuation().hover_throttle(1.275))


def fly(seconds: float, sensors: SensorConfig):
    sim = VehicleSimulation(PlantConfig(), dynamics.initial_state(), sensors)
    mocap, imu = [], []
    for _ in range(int(seconds * 1000)):
        out = sim.step(HOVER)
        mocap += [(out.time_ns, s) for s in out.mocap]
        imu.append(out.imu)
    return sim, mocap, imu


def test_mocap_is_100_hz_delayed_10_ms_with_1_mm_noise():
    _, mocap, _ = fly(20.0, SensorConfig(seed=3))
    released_at = np.array([t for t, _ in mocap])
    stamps = np.array([s.stamp_ns for _, s in mocap])
    assert np.all(np.diff(stamps) == 10_000_000)  # 100 Hz
    assert np.all(released_at - stamps == 10_000_000)  # published 10 ms after it was valid
    errors = np.array([s.position - [0.0, 0.0, 1.1] for _, s in mocap])
    assert errors.std(axis=0) == pytest.approx([0.001] * 3, rel=0.1)
    assert np.abs(errors.mean(axis=0)).max() < 3 * 0.001 / np.sqrt(len(errors)) * 2


def test_imu_measures_gravity_as_upward_specific_force_at_hover():
    _, _, imu = fly(2.0, SensorConfig(seed=1))
    accel = np.array([s.linear_acceleration for s in imu])
    assert accel.mean(axis=0) == pytest.approx([0.0, 0.0, 9.81], abs=0.01)
    assert accel.std(axis=0) == pytest.approx([0.05] * 3, rel=0.15)


def test_same_seed_same_noise_other_seed_other_noise():
    _, a, _ = fly(0.5, SensorConfig(seed=7))
    _, b, _ = fly(0.5, SensorConfig(seed=7))
    _, c, _ = fly(0.5, SensorConfig(seed=8))
    assert all(np.array_equal(x.position, y.position) for (_, x), (_, y) in zip(a, b))
    assert not np.array_equal(a[0][1].position, c[0][1].position)


def test_quaternion_perturbation_is_a_rotation_of_the_given_angle():
    q = np.array([np.cos(0.3), np.sin(0.3), 0.0, 0.0])
    delta = np.array([0.0, 0.0, 0.01])
    r = rotation_matrix(perturb_quaternion(q, delta))
    r0 = rotation_matrix(q)
    angle = np.arccos((np.trace(r0.T @ r) - 1.0) / 2.0)
    assert angle == pytest.approx(0.01, rel=1e-6)
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-12)


def test_rotation_into_the_body_is_the_transpose_of_the_rotation_matrix():
    from slung_model.rotations import vector_into_body

    rng = np.random.default_rng(2)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        v = rng.normal(size=3)
        assert np.allclose(vector_into_body(*q, *v), rotation_matrix(q).T @ v, atol=1e-12)


def test_batched_rotation_matrices_equal_the_single_ones():
    from slung_model.rotations import rotation_matrices

    q = np.random.default_rng(3).normal(size=(7, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    assert np.allclose(rotation_matrices(q), [rotation_matrix(row) for row in q], atol=1e-15)


def test_the_compiled_imu_reading_is_the_float_paths_with_the_same_draw():
    """The swarm's compiled IMU (``plant_kernels.imu_reading``) against one vehicle's ``Imu``."""
    from slung_sim.core import plant_kernels
    from slung_sim.core.sensors import Imu

    rng = np.random.default_rng(11)
    quats = rng.normal((1.0, 0.0, 0.0, 0.0), 0.2, (6, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    rates, accels = rng.normal(0.0, 1.0, (6, 3)), rng.normal(0.0, 2.0, (6, 3))
    for k in range(6):
        imu = Imu(rng=np.random.default_rng(5))
        noise = Imu(rng=np.random.default_rng(5)).draws(1)[0]
        one = imu.sample(0, quats[k], rates[k], accels[k])
        scales = (imu.orientation_noise, imu.gyro_noise, imu.accel_noise)
        got = plant_kernels.imu_reading(*quats[k], *rates[k], *accels[k], noise, 9.81, scales)
        wanted = [*one.orientation, *one.angular_velocity, *one.linear_acceleration]
        np.testing.assert_allclose(got, wanted, rtol=0, atol=1e-15)
    # the specific force is Rᵀ (a + g ẑ): its norm does not depend on the attitude
    for q, w, a in zip(quats, rates, accels):
        noiseless = Imu(0.0, 0.0, 0.0, gravity=9.81).sample(0, q, w, a)
        expected = np.linalg.norm(a + (0.0, 0.0, 9.81))
        assert np.linalg.norm(noiseless.linear_acceleration) == pytest.approx(expected)
