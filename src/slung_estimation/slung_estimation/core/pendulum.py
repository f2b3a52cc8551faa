"""The fixed-drone rig (thesis §4.3.1.2): the 4-state pendulum filter on detections only.

``PendulumEstimator`` is the filter of eq. 4.17; ``PendulumFrontEnd`` takes the ekf node's
messages with the calls of ``front_end.EstimatorFrontEnd`` (``config.front_end`` builds one or
the other from ``model``), so the node and ``slung replay`` need not know which runs.
"""

from __future__ import annotations

import numpy as np

from slung_model.rotations import rotation_matrix

from .ekf import ExtendedKalmanFilter
from .estimator import Estimate
from .front_end import FRONT_END_COUNTERS, AttitudeHistory
from .ground import GroundReading
from .models import PendulumModel
from .settings import EstimatorConfig, PendulumConfig


class PendulumEstimator:
    """4-state EKF of thesis eq. 4.17 on LiDAR detections only (payload relative to the rig)."""

    def __init__(self, config: PendulumConfig, x0: np.ndarray, t0_ns: int):
        self.config = config
        self.filter = ExtendedKalmanFilter(
            PendulumModel(config.params),
            x0,
            np.diag([0.05**2] * 2 + [0.5**2] * 2),
            np.diag(config.input_noise),
            config.gate_probability,
        )
        self.time_ns = t0_ns
        self.counters = {"payload_accepted": 0, "payload_rejected": 0, "late": 0, "resets": 0}
        self.H = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])

    def add_detection(self, stamp_ns: int, relative_xy) -> Estimate | None:
        """Propagate to the detection's stamp and update with its x, y."""
        z = np.asarray(relative_xy, dtype=float)
        if stamp_ns < self.time_ns or not np.all(np.isfinite(z)):
            self.counters["late" if stamp_ns < self.time_ns else "payload_rejected"] += 1
            return None
        step_ns = int(self.config.max_step * 1e9)
        while self.time_ns < stamp_ns:
            end = min(stamp_ns, self.time_ns + step_ns)
            self.filter.predict(np.zeros(2), (end - self.time_ns) * 1e-9)
            self.time_ns = end
        result = self.filter.update(
            z, self.filter.x[:2], self.H, np.diag(self.config.payload_noise)
        )
        self.counters["payload_accepted" if result.accepted else "payload_rejected"] += 1
        if not self.filter.healthy():
            self.counters["resets"] += 1
            self.filter.reset()
        return Estimate(
            stamp_ns, self.filter.x.copy(), self.filter.P.copy(), result.nis, "payload"
        )


class PendulumFrontEnd:
    """The rig's messages → ``PendulumEstimator``: the drone fixed where the poses put it.

    IMU attitudes turn base_link detections into world-aligned offsets; motor commands are no
    input of this filter. Its estimates come in the 10-state layout of the drone + payload
    filter (``as_slung_estimate``), so that every consumer reads them alike.
    """

    def __init__(self, config: EstimatorConfig, pendulum: PendulumConfig):
        self.config = config
        self.pendulum_config = pendulum
        self.pendulum: PendulumEstimator | None = None
        self.attitudes = AttitudeHistory()
        self._drone = np.full(3, np.nan)
        self._newest_pose_ns: int | None = None
        self.restarts: list[str] = []  # the rig's filter resets itself; it is never restarted
        self.counters = dict.fromkeys(FRONT_END_COUNTERS, 0)

    def attitude_at(self, stamp_ns: int) -> list[float] | None:
        """Return the latest IMU attitude at or before ``stamp_ns`` (the oldest kept if none)."""
        return self.attitudes.at(stamp_ns)

    def on_imu(self, stamp_ns: int, quaternion, specific_force=None) -> list[Estimate]:
        """Keep a unit attitude; others are counted and dropped."""
        if self.attitudes.add(stamp_ns, quaternion) is None:
            self.counters["rejected_imu"] += 1
        return []

    def on_motor(self, stamp_ns: int, throttle) -> list[Estimate]:
        """Motor commands are no input of the rig's filter."""
        return []

    def on_pose(self, stamp_ns: int, position, covariance=None) -> list[Estimate]:
        """Take the fixed drone's position (where the estimates put it; its covariance unused)."""
        z = np.asarray(position, dtype=float)
        self._newest_pose_ns = max(stamp_ns, self._newest_pose_ns or stamp_ns)
        if np.all(np.isfinite(z)):
            self._drone = z
        return []

    def on_detection(
        self, stamp_ns: int, valid: bool, centroid_base, scan_start_ns=None, ground=None
    ) -> list[Estimate]:
        """Apply a detection at once (its base_link centroid rotated into world axes)."""
        c = np.asarray(centroid_base, dtype=float)
        if not valid or not np.all(np.isfinite(c)):
            self.counters["invalid_detections" if not valid else "rejected_detections"] += 1
            return []
        quat = self.attitude_at(stamp_ns)
        rel = (rotation_matrix(quat) @ c) if quat is not None else c
        if self.pendulum is None:
            self.pendulum = PendulumEstimator(
                self.pendulum_config, np.array([rel[0], rel[1], 0.0, 0.0]), stamp_ns
            )
        e = self.pendulum.add_detection(stamp_ns, rel[:2])
        return [] if e is None else [self.as_slung_estimate(e)]

    def as_slung_estimate(self, e: Estimate) -> Estimate:
        """Return the 4-state estimate in the 10-state layout (the drone at its fixed position)."""
        drone = np.where(np.isfinite(self._drone), self._drone, 0.0)
        x = np.array([*drone, drone[0] + e.x[0], drone[1] + e.x[1], 0.0, 0.0, 0.0, e.x[2], e.x[3]])
        P = np.eye(10) * 1e-6  # drone: known to the mocap's millimetre, at rest
        idx = [3, 4, 8, 9]
        P[np.ix_(idx, idx)] = e.P
        return Estimate(e.stamp_ns, x, P, e.nis, "payload")

    def flush(self) -> list[Estimate]:
        """Nothing waits: every detection is applied as it comes."""
        return []

    @property
    def progress_ns(self) -> int | None:
        """The newest pose's stamp (the estimates come with the detections; none wait)."""
        return self._newest_pose_ns

    @property
    def counter_source(self):
        """The rig's filter (None before the first detection)."""
        return self.pendulum

    def take_ground_readings(self) -> list[GroundReading]:
        """Return nothing: the rig composes no ground."""
        return []

    def restart(self, reason: str) -> None:
        """Drop the filter (a callback failed): it starts again at the next detection."""
        self.restarts.append(reason)
        self.pendulum = None
