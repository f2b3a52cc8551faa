"""Simulated drone sensors, ROS-free: a Vicon-like motion capture and an IMU (thesis §6.1.1).

All noise is drawn from ``numpy.random.Generator`` streams spawned from one seed, one stream per
sensor, so a run is reproducible and adding a sensor does not change another's noise.
For a batch of vehicles (states of shape (k, N), the tuner) every vehicle sees the same noise
draw (common random numbers): the batch is then exactly N single runs with the same seed, and
particles are compared on equal terms.
Stamps are integer nanoseconds of sim time at which the data was *valid*; the motion capture
releases a sample only ``delay`` after that (transport delay, thesis §6.1.1: ≈ 10 ms).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
import math

import numpy as np

from slung_model.rotations import quaternion_product, vector_into_body


def sensor_generators(seed: int, count: int) -> list[np.random.Generator]:
    """``count`` independent generators from one seed."""
    return [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(count)]


def perturbed(qw, qx, qy, qz, nx, ny, nz, sqrt):
    """(qw, qx, qy, qz) ⊗ exp(δθ/2), normalized: a small body-frame rotation error δθ [rad].

    The quaternion on scalars or rows (a batch; ``sqrt`` math's or numpy's), the rotation error
    on scalars (one draw for every column). Compiles with numba (``slung_sim.core.plant_kernels``).
    """
    angle = math.sqrt(nx * nx + ny * ny + nz * nz)
    if angle < 1e-12:
        return qw, qx, qy, qz
    k = math.sin(angle / 2.0) / angle
    w, x, y, z = quaternion_product(qw, qx, qy, qz, math.cos(angle / 2.0), k * nx, k * ny, k * nz)
    norm = sqrt(w * w + x * x + y * y + z * z)
    return w / norm, x / norm, y / norm, z / norm


def perturb_quaternion(quat: np.ndarray, rotation_noise: np.ndarray) -> np.ndarray:
    """Quat ⊗ exp(δθ/2) (``perturbed``) of ``quat`` (4,) or a batch (4, N); one error for all."""
    nx, ny, nz = (float(v) for v in rotation_noise)
    if np.ndim(quat) == 1:
        return np.array(perturbed(*np.asarray(quat, dtype=float).tolist(), nx, ny, nz, math.sqrt))
    return np.array(perturbed(*np.asarray(quat, dtype=float), nx, ny, nz, np.sqrt))


def imu_reading(qw, qx, qy, qz, wx, wy, wz, ax, ay, az, noise, gravity, scales):
    """One vehicle's IMU reading on scalars: orientation (4), rates (3), specific force (3).

    Accelerometer: Rᵀ (a − g), g = (0, 0, −g); ``noise`` the nine standard normal draws of the
    sample, ``scales`` the orientation, gyro and accelerometer σ. Compiles with numba too.
    """
    so, sg, sa = scales
    fx, fy, fz = vector_into_body(qw, qx, qy, qz, ax, ay, az + gravity)
    return perturbed(qw, qx, qy, qz, so * noise[0], so * noise[1], so * noise[2], math.sqrt) + (
        wx + sg * noise[3],
        wy + sg * noise[4],
        wz + sg * noise[5],
        fx + sa * noise[6],
        fy + sa * noise[7],
        fz + sa * noise[8],
    )


def _as_column(noise: np.ndarray, like: np.ndarray) -> np.ndarray:
    """Return a (3,) noise vector shaped to add to ``like`` ((3,) or a batch (3, N))."""
    return noise if np.ndim(like) == 1 else noise[:, None]


@dataclass(frozen=True)
class MocapSample:
    """One motion-capture pose: stamp [ns] when valid, position [m] and quaternion in map."""

    stamp_ns: int
    position: np.ndarray
    orientation: np.ndarray


class MotionCapture:
    """Vicon-like pose sensor: ``rate_hz`` samples, Gaussian noise, fixed transport delay."""

    def __init__(
        self,
        rate_hz: float = 100.0,
        delay_s: float = 0.01,
        position_noise_m: float = 0.001,
        orientation_noise_rad: float = 0.001,
        rng: np.random.Generator | None = None,
    ):
        if not rate_hz > 0.0:
            raise ValueError(f"parameter 'mocap_rate' must be > 0, got {rate_hz!r}")
        if not delay_s >= 0.0:
            raise ValueError(f"parameter 'mocap_delay' must be >= 0, got {delay_s!r}")
        if not (position_noise_m >= 0.0 and orientation_noise_rad >= 0.0):
            raise ValueError(
                "parameters 'mocap_position_noise' and 'mocap_orientation_noise' must be >= 0"
            )
        self.period_ns = int(round(1e9 / rate_hz))
        self.delay_ns = int(round(delay_s * 1e9))
        self.position_noise = position_noise_m
        self.orientation_noise = orientation_noise_rad
        self.rng = rng or np.random.default_rng(0)
        self._pending: deque[tuple[int, MocapSample]] = deque()

    def observe(self, time_ns: int, position: np.ndarray, orientation: np.ndarray) -> None:
        """Take a sample if ``time_ns`` is a sampling instant; it is released after the delay."""
        if time_ns % self.period_ns:
            return
        position = np.asarray(position, dtype=float)
        noisy_position = position + _as_column(
            self.rng.normal(0.0, self.position_noise, 3), position
        )
        noisy_orientation = perturb_quaternion(
            orientation, self.rng.normal(0.0, self.orientation_noise, 3)
        )
        self._pending.append(
            (time_ns + self.delay_ns, MocapSample(time_ns, noisy_position, noisy_orientation))
        )

    def release(self, time_ns: int) -> list[MocapSample]:
        """Return the samples whose transport delay has elapsed by ``time_ns``, oldest first."""
        out = []
        while self._pending and self._pending[0][0] <= time_ns:
            out.append(self._pending.popleft()[1])
        return out


@dataclass(frozen=True)
class ImuSample:
    """Attitude estimate, body rates [rad/s] and specific force [m/s²] in base_link."""

    stamp_ns: int
    orientation: np.ndarray
    angular_velocity: np.ndarray
    linear_acceleration: np.ndarray


class Imu:
    """IMU on the drone: attitude (as the flight software's estimate), gyro and accelerometer.

    Noise is drawn in blocks of ``block`` samples (the same stream as one draw per sample would
    give, just fewer calls), since the IMU is sampled at the control rate.
    """

    def __init__(
        self,
        orientation_noise_rad: float = 0.002,
        gyro_noise_rad_s: float = 0.005,
        accel_noise_m_s2: float = 0.05,
        gravity: float = 9.81,
        rng: np.random.Generator | None = None,
        block: int = 1000,
    ):
        for name, value in (
            ("imu_orientation_noise", orientation_noise_rad),
            ("imu_gyro_noise", gyro_noise_rad_s),
            ("imu_accel_noise", accel_noise_m_s2),
        ):
            if not value >= 0.0:
                raise ValueError(f"parameter '{name}' must be >= 0, got {value!r}")
        self.orientation_noise = orientation_noise_rad
        self.gyro_noise = gyro_noise_rad_s
        self.accel_noise = accel_noise_m_s2
        self.gravity = gravity
        self.rng = rng or np.random.default_rng(1)
        self._block = block
        self._noise = np.empty((0, 9))
        self._next = 0

    def draws(self, count: int) -> np.ndarray:
        """Return the noise of the next ``count`` samples (count, 9): standard normal, unscaled."""
        return np.array([self._draw() for _ in range(count)]).reshape(count, 9)

    def _draw(self) -> np.ndarray:
        if self._next >= len(self._noise):
            self._noise = self.rng.normal(0.0, 1.0, (self._block, 9))
            self._next = 0
        row = self._noise[self._next]
        self._next += 1
        return row

    def sample(
        self,
        time_ns: int,
        orientation: np.ndarray,
        angular_velocity: np.ndarray,
        acceleration_world: np.ndarray,
    ) -> ImuSample:
        """Return the noisy reading at ``time_ns``; accelerometer: Rᵀ (a − g), g = (0, 0, −g)."""
        values = imu_reading(
            *np.asarray(orientation, dtype=float).tolist(),
            *np.asarray(angular_velocity, dtype=float).tolist(),
            *np.asarray(acceleration_world, dtype=float).tolist(),
            self._draw().tolist(),
            self.gravity,
            (self.orientation_noise, self.gyro_noise, self.accel_noise),
        )
        rows = np.array(values)
        return ImuSample(time_ns, rows[0:4], rows[4:7], rows[7:10])
