"""One simulated vehicle with its sensors: what the plant node publishes each step, ROS-free."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .gnss import GnssConfig, GnssFix, GnssReceiver
from .plant import PlantConfig, SlungPlant
from .sensors import Imu, ImuSample, MocapSample, MotionCapture, sensor_generators
from .wind import DrydenWind, WindConfig


@dataclass
class SensorConfig:
    """Noise and timing of the drone's sensors (thesis §6.1.1); the plant node's defaults."""

    mocap_rate: float = 100.0  # Hz
    mocap_delay: float = 0.01  # s
    mocap_position_noise: float = 0.001  # m (1σ)
    mocap_orientation_noise: float = 0.001  # rad (1σ)
    imu_orientation_noise: float = 0.002  # rad (1σ)
    imu_gyro_noise: float = 0.005  # rad/s (1σ)
    imu_accel_noise: float = 0.05  # m/s² (1σ)
    seed: int = 0


@dataclass
class StepOutputs:
    """Sensor data at ``time_ns``: an IMU sample, the mocap samples and GNSS fixes released now.

    Outdoors there is no motion capture, in the lab no GNSS.
    """

    time_ns: int
    imu: ImuSample
    mocap: list[MocapSample] = field(default_factory=list)
    gnss: list[GnssFix] = field(default_factory=list)


def drone_sensors(sensors: SensorConfig, gravity: float) -> tuple[MotionCapture, Imu]:
    """Return the motion capture and the IMU of ``sensors``, each with its own seeded stream."""
    mocap_rng, imu_rng = sensor_generators(sensors.seed, SENSOR_STREAMS)[:2]
    s = sensors
    mocap = MotionCapture(
        s.mocap_rate, s.mocap_delay, s.mocap_position_noise, s.mocap_orientation_noise, mocap_rng
    )
    imu = Imu(s.imu_orientation_noise, s.imu_gyro_noise, s.imu_accel_noise, gravity, imu_rng)
    return mocap, imu


#: Seeded noise streams: mocap, IMU, GNSS (a new sensor takes a new stream, the others keep
#: theirs: ``SeedSequence.spawn`` gives the same first streams whatever the count).
SENSOR_STREAMS = 3


class VehicleSimulation:
    """A ``SlungPlant`` with an IMU and a motion capture (the lab) or a GNSS receiver attached."""

    def __init__(
        self,
        config: PlantConfig,
        state: np.ndarray,
        sensors: SensorConfig | None = None,
        payload_force=(0.0, 0.0, 0.0),
        drone_force=(0.0, 0.0, 0.0),
        wind: WindConfig | None = None,
        gnss: GnssConfig | None = None,
    ):
        """``gnss``: outdoors, a receiver instead of the motion capture."""
        self.sensors = sensors or SensorConfig()
        self.plant = SlungPlant(config, state)
        self.wind = DrydenWind(wind, config.dt) if wind is not None and wind.active else None
        self.mocap, self.imu = drone_sensors(self.sensors, config.params.gravity)
        self.gnss = (
            None
            if gnss is None
            else GnssReceiver(gnss, sensor_generators(self.sensors.seed, SENSOR_STREAMS)[2])
        )
        self.payload_force = np.asarray(payload_force, dtype=float)
        self.drone_force = np.asarray(drone_force, dtype=float)
        self._outputs = self._measure()

    @property
    def outputs(self) -> StepOutputs:
        """Sensor data at the current state."""
        return self._outputs

    def step(self, throttle) -> StepOutputs:
        """Advance one control period with ``throttle`` held; return the new sensor data."""
        drone_force, payload_force = self.drone_force, self.payload_force
        if self.wind is not None:
            p = self.plant
            drone_drag, payload_drag = self.wind.forces(p.drone_velocity, p.payload_velocity)
            drone_force = drone_drag + (
                drone_force if drone_drag.ndim == 1 else drone_force[:, None]
            )
            payload_force = payload_drag + (
                payload_force if payload_drag.ndim == 1 else payload_force[:, None]
            )
            self.wind.advance()
        self.plant.step(throttle, drone_force, payload_force)
        self._outputs = self._measure()
        return self._outputs

    def _measure(self) -> StepOutputs:
        p = self.plant
        t = p.time_ns
        imu = self.imu.sample(t, p.quaternion, p.angular_velocity, p.drone_acceleration)
        if self.gnss is not None:
            self.gnss.observe(t, p.drone_position)
            return StepOutputs(t, imu, gnss=self.gnss.release(t))
        self.mocap.observe(t, p.drone_position, p.quaternion)
        return StepOutputs(t, imu, self.mocap.release(t))
