"""The estimator's settings: noise models, sequencing and the cable's margins, ROS-free.

``config.ekf_parameters`` is the node's parameter table; ``config.estimator_config`` turns its
values into these.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from slung_model.dynamics import SlungParams
from slung_model.frames import LIDAR_MOUNT_OFFSET
from slung_model.parameters import ParameterRangeError, default
from slung_model.receivers import MULTIPATH_SIGMA

from .adaptive import AdaptationConfig


@dataclass(frozen=True)
class EstimatorConfig:
    """Noise models (thesis eqs. 4.32 and 4.34) and sequencing; the ekf node's defaults."""

    params: SlungParams = field(default_factory=SlungParams)
    kf: float = default("kf")
    input_noise: tuple[float, ...] = (4.9e-3, 4.9e-3, 4.9e-3, 1.44e-2, 1.44e-2)  # W, N²
    pose_noise: tuple[float, float, float] = (1e-6, 1e-6, 1e-6)  # R drone, m²
    # m, σ (horizontal per axis, vertical) of the slowly varying share of a GNSS fix's error
    # (multipath): taken out of each fix's R and added back to the absolute positions'
    # covariance (``SlungEstimator.consider``), since the fixes do not average it away
    gnss_bias_sigma: tuple[float, float] = MULTIPATH_SIGMA
    payload_noise: tuple[float, float] = (8e-5, 9e-6)  # R payload x, y, m²
    max_step: float = 0.005  # s, longest single prediction step
    lag: float = 0.15  # s, how long measurements wait for older ones
    gate_probability: float = 0.9999  # χ² gate
    initial_sigma: tuple[float, float] = (0.05, 0.2)  # m, m/s
    # s; measurements wait for the LiDAR detection of their scan while the newest input is at most
    # this much newer than the last detection (lockstep: makes the estimates independent of how
    # far the LiDAR chain lags); 0 waits for nothing (live sensors: the lag alone)
    detection_timeout: float = 5.0
    # s; the LiDAR's scan period: while they wait, measurements wait for the next scan that is
    # due (last scan + period), not for the next that comes, so that a consumer waiting on the
    # estimates in lockstep (the lqi controller) never waits for a scan still in the future
    scan_period: float = 60.0 / default("rpm")
    # augmented filter (``DisturbanceModel``): spectral densities of the random walks of the
    # unknown forces Fdx Fdy Fdz Fpx Fpy [N²/s]; empty: the thesis's 10-state filter
    disturbance_noise: tuple[float, ...] = ()
    disturbance_sigma: float = 1.0  # N, initial σ of the unknown forces
    # augmented filter: online scaling of disturbance_noise by the innovations (``adaptive``)
    adaptation: AdaptationConfig = field(default_factory=AdaptationConfig)
    # s; time constant of the detections' R following their post-fit residuals; 0: R fixed
    payload_noise_adaptation: float = 0.0
    # the detections' ring quantization (``quantization``): base-x error [ring spacings] per bin
    # of the ring phase; all zeros (or empty): not modelled, R alone (eq. 4.32)
    ring_error: tuple[float, ...] = ()
    ring_phase_noise: float = 0.0  # ring spacings, σ of the phase about the model's
    lidar_mount_offset: tuple[float, float, float] = LIDAR_MOUNT_OFFSET
    # m²/s⁴, R of the accelerometer as a measurement of the drone's acceleration in map, x y z
    # (``add_acceleration``); empty: the accelerometer is not used (the thesis filter)
    accel_noise: tuple[float, ...] = ()
    # s, the shortest spacing of the accelerometer samples used (0: every one). At max_step
    # they fall where the prediction steps end anyway and cost an update, no prediction step
    accel_interval: float = 0.005
    # where the payload can rest (``cable_state``): the ground's height [m] and the box's
    ground_height: float = default("ground_height")
    box_height: float = default("box_size")[2]
    # m; a detection this much nearer than the cable length means a slack cable (and a drone
    # this much lower than the cable hangs a payload on the ground)
    cable_state_margin: float = 0.05
    # m; a detected box bottom this close to the ground is a payload at rest on it (the
    # detection's height error is about a millimetre; thesis_step hangs the box 2.5 cm up)
    ground_contact_margin: float = 0.015
    # m/s; σ of the payload velocity change when a slack cable tightens again (the jerk)
    taut_jerk_sigma: float = 1.0

    def __post_init__(self):
        if self.accel_noise and not (
            len(self.accel_noise) == 3 and all(v > 0.0 for v in self.accel_noise)
        ):
            raise ParameterRangeError(
                "parameter 'accel_noise' must be all zeros (off) or three variances > 0, got "
                f"{list(self.accel_noise)}"
            )


@dataclass(frozen=True)
class PendulumConfig:
    """The fixed-drone rig's filter (thesis §4.3.1.2): Q and R of eqs. 4.22 and 4.24."""

    params: SlungParams = field(default_factory=SlungParams)
    input_noise: tuple[float, float] = (9e-2, 9e-2)  # N² on the payload forces (eq. 4.22)
    payload_noise: tuple[float, float] = (1e-2, 2.5e-3)  # m², LiDAR x, y (eq. 4.24)
    max_step: float = 0.005
    gate_probability: float = 0.9999
