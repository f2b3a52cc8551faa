"""The swarm loop's records: what ``batch_loop``'s kernel takes, named, ROS-free.

Each argument of the compiled loop is a named tuple (numba compiles attribute access on them),
so no kernel reads a bare position (``law.limits.torque_limit``, not ``limits[7]``); the rows
of the state the loop reads are named from ``slung_model.dynamics``' slices.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from slung_control.core.controller import CascadeLimits
from slung_control.core.smc import SmcLimits
from slung_model import dynamics
from slung_sim.core import plant_kernels

#: the laws ``fly_swarm`` compiles
CASCADE, SLIDING_MODE = 0, 1
#: the rows of the state (``slung_model.dynamics``) the loop reads by name: the drone's velocity,
#: the payload's horizontal velocity, the attitude quaternion (w x y z) and the body rates
DRONE_VELOCITY = dynamics.QDOT_SLICE.start
PAYLOAD_VELOCITY = DRONE_VELOCITY + 3
QUATERNION = dynamics.QUAT_SLICE.start
BODY_RATES = dynamics.OMEGA_SLICE.start


class CascadeArrays(NamedTuple):
    """The cascade as the kernel flies it: sections (9, S, 5, N), gains (N, 15), limits."""

    coeffs: np.ndarray
    gains: np.ndarray
    limits: CascadeLimits
    derivative_on_error: bool
    hover_thrust: float


class SmcArrays(NamedTuple):
    """The SMC as the kernel flies it: velocity filters' sections (3, S, 5, N), gains (N, 20)."""

    coeffs: np.ndarray
    gains: np.ndarray
    limits: SmcLimits
    hover_thrust: float


class SwarmLaws(NamedTuple):
    """Which law the swarm flies (``CASCADE``, ``SLIDING_MODE``), and both laws' arrays.

    The law not flown has empty arrays: the kernel is typed for both.
    """

    code: int
    cascade: CascadeArrays
    sliding: SmcArrays


class ImuModel(NamedTuple):
    """The IMU's gravity [m/s²] and noise scales (orientation, gyro, accelerometer)."""

    gravity: float
    scales: tuple[float, float, float]


class ScheduleArrays(NamedTuple):
    """Everything of a flight that the clock decides, step by step (``loop_schedule``).

    ``pose_taken[k]``: the motion-capture sample taken at step k (-1: none);
    ``pose_seen[k]``: the newest pose seen by then (-1: none); ``flies[k]``: the step flies
    the law (else it fails safe); ``pose_noise`` (samples, 3) and ``imu_noise`` (steps, 9)
    the sensors' draws; ``air`` (steps, 3) the wind's velocity when the plant advances;
    ``pose_slots`` how many of the newest poses the loop holds.
    """

    setpoints: np.ndarray
    imu_noise: np.ndarray
    pose_taken: np.ndarray
    pose_seen: np.ndarray
    flies: np.ndarray
    pose_noise: np.ndarray
    air: np.ndarray
    pose_slots: int


class DragCoefficients(NamedTuple):
    """The drag laws' coefficients (``wind.drag_components``) of the drone and the payload."""

    drone_linear: float
    drone_area: float
    payload_linear: float
    payload_area: float
    air_density: float


class SwarmPlant(NamedTuple):
    """The batch plant's arrays the kernel steps in place (``BatchPlant.kernel_arrays``)."""

    state: np.ndarray
    slack_state: plant_kernels.SlackState
    acceleration: np.ndarray
    tension: np.ndarray
    mix: np.ndarray
    inputs: plant_kernels.PlantInputs


class LoopConstants(NamedTuple):
    """The rest of a flight.

    The mixer's inverse, drag, whether it is windy, the flown law's operator state shape, the
    control period [ns], the cable length, the objective's targets and accumulators.
    """

    inverse: np.ndarray
    drag: DragCoefficients
    windy: bool
    operator_shape: tuple[int, int, int]
    dt_ns: int
    length: float
    targets: tuple
    accumulators: tuple
