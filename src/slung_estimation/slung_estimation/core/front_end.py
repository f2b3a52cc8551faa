"""What the ``ekf`` node does with each message, without ROS: the asynchronous front end.

The node and ``slung replay`` both drive an ``EstimatorFrontEnd`` (``config.front_end`` builds
it), so a bag replayed offline gives the node's estimates. It turns messages into the filter's
inputs and measurements at their stamps, whatever order the topics arrive in, and starts the
filter (``estimator.SlungEstimator``) at the first pose and again after a failure.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
import math

import numpy as np

from slung_model.rotations import rotation_matrix

from .cable_modes import ground_reach, must_rest
from .estimator import Estimate, SlungEstimator
from .ground import GroundObservation, GroundReading, ground_below, ground_reading
from .measurements import acceleration_in_map, floats, payload_relative
from .settings import EstimatorConfig

#: The front end's own counters (the filter's come with its estimates).
FRONT_END_COUNTERS = (
    "rejected_detections",
    "invalid_detections",
    "rejected_imu",
    "rejected_accel",
    "ground_readings",
    "ground_unmatched",
)


class AttitudeHistory:
    """The IMU's unit attitudes (w, x, y, z) by stamp, the oldest forgotten in blocks."""

    def __init__(self, memory: int = 2000):
        self.memory = memory
        self.times: list[int] = []
        self.quaternions: list[list[float]] = []

    def add(self, stamp_ns: int, quaternion) -> list[float] | None:
        """Keep a unit attitude and return it as floats; None (not kept) for any other.

        Once twice ``memory`` are held, the oldest ``memory`` are forgotten.
        """
        q = floats(quaternion)
        norm2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]
        if not (math.isfinite(norm2) and abs(norm2 - 1.0) < 1e-3):
            return None
        index = bisect.bisect_right(self.times, stamp_ns)
        self.times.insert(index, stamp_ns)
        self.quaternions.insert(index, q)
        if len(self.times) > 2 * self.memory:
            del self.times[: self.memory], self.quaternions[: self.memory]
        return q

    def at(self, stamp_ns: int) -> list[float] | None:
        """Return the latest attitude at or before ``stamp_ns`` (the oldest kept if none)."""
        if not self.times:
            return None
        i = bisect.bisect_right(self.times, stamp_ns) - 1
        return self.quaternions[max(i, 0)]

    @property
    def newest_ns(self) -> int | None:
        """The newest attitude's stamp (None: none yet)."""
        return self.times[-1] if self.times else None


class EstimatorFrontEnd:
    """What the ``ekf`` node does with each message, without ROS.

    The node and ``slung replay`` both call these, so a bag replayed offline gives the node's
    estimates.

    The first drone pose initializes the filter (payload hanging straight below, at rest); IMU
    attitudes are kept for a few seconds (``AttitudeHistory``) to turn throttles into world forces
    and base_link detections into world-aligned offsets at their stamps. The fixed-drone rig has
    its own front end (``pendulum.PendulumFrontEnd``) with the same calls.
    """

    def __init__(self, config: EstimatorConfig, attitude_memory: int = 2000):
        self.config = config
        self.estimator: SlungEstimator | None = None
        self.attitudes = AttitudeHistory(attitude_memory)
        self._pending_motor: list[tuple[int, list[float]]] = []  # waiting for their stamp's IMU
        self._pending_detections: list[tuple[int, np.ndarray, int | None]] = []
        self._early_inputs: list[tuple[int, list[float], list[float]]] = []  # before the filter
        self._last_relative: np.ndarray | None = None  # the newest detection, map axes
        self._ground_waiting: dict[int, GroundObservation] = {}  # by detection stamp
        self.ground_readings: list[GroundReading] = []  # composed, not yet taken
        self._next_scan_ns: int | None = None  # when the next detection is due (``note_scan``)
        self._newest_pose_ns: int | None = None
        self._carried: dict[str, int] = {}  # the counters of filters restarted before this one
        self.restarts: list[str] = []  # why the filter was started again, in order
        self.counters = dict.fromkeys(FRONT_END_COUNTERS, 0)

    def attitude_at(self, stamp_ns: int) -> list[float] | None:
        """Return the latest IMU attitude at or before ``stamp_ns`` (the oldest kept if none)."""
        return self.attitudes.at(stamp_ns)

    def on_imu(self, stamp_ns: int, quaternion, specific_force=None) -> list[Estimate]:
        """Keep a unit attitude (w, x, y, z); others are counted and dropped.

        Returns what got processed: measurements that waited for this input (``_unblocked``).

        The oldest attitudes are forgotten in blocks once twice ``attitude_memory`` are held.
        With ``accel_noise`` set, the accelerometer's ``specific_force`` (base_link) is also a
        measurement of the drone's acceleration (``_take_acceleration``).
        """
        q = self.attitudes.add(stamp_ns, quaternion)
        if q is None:
            self.counters["rejected_imu"] += 1
            return []
        if specific_force is not None and self.config.accel_noise:
            self._take_acceleration(stamp_ns, q, floats(specific_force))
        self._release_motor()
        return self._unblocked()

    def _take_acceleration(self, stamp_ns: int, q: list[float], force: list[float]) -> None:
        """Queue the drone's acceleration in map of one IMU sample the filter takes.

        Samples before the filter starts, or between those ``accel_interval`` apart, are not
        rotated at all (1 kHz on the node's hot path).
        """
        if not math.isfinite(sum(force)):
            self.counters["rejected_accel"] += 1
        elif self.estimator is not None and self.estimator.accel_due(stamp_ns):
            acceleration = acceleration_in_map(q, force, self.config.params.gravity)
            self.estimator.add_acceleration(stamp_ns, acceleration)

    def on_motor(self, stamp_ns: int, throttle) -> list[Estimate]:
        """Take a motor command: one input of the filter, once the attitude at its stamp is known.

        Waiting for the IMU sample of the same stamp makes the input independent of the order in
        which the two topics happen to arrive (live, played back or replayed). Returns what got
        processed (``_unblocked``).
        """
        self._pending_motor.append((stamp_ns, floats(throttle)))
        self._release_motor()
        return self._unblocked()

    def _unblocked(self) -> list[Estimate]:
        """Process the measurements the inputs just taken bring within the horizon.

        The horizon follows the newest input, so a pose or detection that outran the inputs
        waits for them; when they come after it, and after the last measurement (the end of a
        stream, a loaded machine), nothing else would apply it.
        """
        if self.estimator is None or not self.estimator.has_due():
            return []
        return self._processed(self.estimator.process())

    def _release_motor(self) -> None:
        newest = self.attitudes.newest_ns
        if newest is None:
            return
        if self.estimator is not None and self._pending_detections:
            ready = [d for d in self._pending_detections if d[0] <= newest]
            self._pending_detections = [d for d in self._pending_detections if d[0] > newest]
            for stamp, c, scan in ready:
                rotation = rotation_matrix(self.attitude_at(stamp))
                relative = rotation @ c
                self._last_relative = relative
                ground = self._ground_waiting.get(stamp)
                below = math.nan if ground is None else ground_below(relative, rotation, ground)
                self.estimator.add_detected_offset(stamp, relative, below)
                self.estimator.add_payload(stamp, relative[:2], rotation)
                self._note_scan(stamp, scan)
        if not self._pending_motor:
            return
        ready = [m for m in self._pending_motor if m[0] <= newest]
        self._pending_motor = [m for m in self._pending_motor if m[0] > newest]
        for stamp, throttle in ready:
            quat = self.attitude_at(stamp)
            if self.estimator is None:
                self._early_inputs.append((stamp, throttle, quat))
            else:
                self.estimator.add_input(stamp, throttle, quat)

    def on_pose(self, stamp_ns: int, position, covariance=None) -> list[Estimate]:
        """Take a drone position: initialize the filter or queue it; return what got processed.

        ``covariance`` (3, 3): the measurement's own (a GNSS fix's), else ``pose_noise``'s.
        """
        z = np.asarray(position, dtype=float)
        self._newest_pose_ns = max(stamp_ns, self._newest_pose_ns or stamp_ns)
        if self.estimator is None:
            if np.all(np.isfinite(z)):
                self._start(stamp_ns, z)
            return []
        self.estimator.add_pose(stamp_ns, z, covariance)
        return self._processed(self.estimator.process())

    def _start(self, stamp_ns: int, drone) -> None:
        """Start the filter at a pose: the payload below it, or where it was last detected."""
        offset = self._last_relative
        px, py = (
            (drone[0], drone[1])
            if offset is None
            else (drone[0] + offset[0], drone[1] + offset[1])
        )
        x0 = np.array([drone[0], drone[1], drone[2], px, py, 0, 0, 0, 0, 0], dtype=float)
        self.estimator = SlungEstimator(self.config, x0, stamp_ns, self._next_scan_ns)
        if offset is not None:
            self.estimator.add_detected_offset(stamp_ns, offset)
        elif must_rest(float(drone[2]), self.config):
            # resting, never seen: anywhere the slack cable reaches on the ground
            self.estimator.widen_payload(ground_reach(float(drone[2]), self.config) / 2.0)
        for name, value in self._carried.items():
            self.estimator.counters[name] = self.estimator.counters.get(name, 0) + value
        for stamp, throttle, quat in self._early_inputs:
            self.estimator.add_input(stamp, throttle, quat)
        self._early_inputs = []

    def _processed(self, estimates: list[Estimate]) -> list[Estimate]:
        """Return ``estimates``; a filter that failed is dropped, to start again at the next pose.

        The estimate at a detection that carried the ground composes that ground in map
        (``ground_readings``).

        As robot_localization does after a failure: the next valid pose (and the newest
        detection, for the payload) initializes it again; its counters carry on, one reset more.
        """
        if self._ground_waiting:
            self._compose_ground(estimates)
        failed = self.estimator.failed
        if failed is not None:
            self.restarts.append(failed)
            self._carried = dict(self.estimator.counters)
            self._carried["resets"] = self._carried.get("resets", 0) + 1
            self.estimator = None
            self._pending_detections = []
        return estimates

    def _compose_ground(self, estimates: list[Estimate]) -> None:
        """Turn the ground seen at each detection into map with the estimate at its stamp.

        The estimate at a valid detection's stamp is its own; an invalid one's ground (the fit
        below the drone: the payload not found) takes the first estimate after it.
        """
        for e in estimates:
            due = [s for s in self._ground_waiting if s <= e.stamp_ns]
            for stamp in sorted(due):
                observation = self._ground_waiting.pop(stamp)
                self.ground_readings.append(self._ground_reading(stamp, e, observation))
                self.counters["ground_readings"] += 1
        processed = self.progress_ns
        for stamp in [s for s in self._ground_waiting if processed is not None and s < processed]:
            del self._ground_waiting[stamp]  # its detection came after the filter passed it
            self.counters["ground_unmatched"] += 1

    def _ground_reading(self, stamp: int, e: Estimate, observation) -> GroundReading:
        relative, relative_covariance = payload_relative(e, self.config.params.cable_length)
        return ground_reading(
            stamp,
            e.x[0:3],
            float(e.P[2, 2]),
            e.x[3:5],
            e.P[3:5, 3:5],
            relative,
            relative_covariance,
            rotation_matrix(self.attitude_at(stamp)),
            observation,
            self.config.box_height,
        )

    def take_ground_readings(self) -> list[GroundReading]:
        """Return the ground readings composed since the last call."""
        readings, self.ground_readings = self.ground_readings, []
        return readings

    def restart(self, reason: str) -> None:
        """Drop the filter now (a node's callback failed): it starts again at the next pose."""
        if self.estimator is not None:
            self.estimator.failed = reason
            self._processed([])

    def on_detection(
        self,
        stamp_ns: int,
        valid: bool,
        centroid_base,
        scan_start_ns: int | None = None,
        ground: GroundObservation | None = None,
    ) -> list[Estimate]:
        """Take a tracker detection (base_link centroid): world axes, queued, processed.

        ``scan_start_ns``: its sweep's start (None: its stamp), from which the next is due.
        ``ground``: the ground the tracker fitted below it, composed in map with the estimate at
        the detection (``ground_readings``).
        """
        if self.estimator is None:
            return []
        scan = None if scan_start_ns is None else min(scan_start_ns, stamp_ns)
        c = np.asarray(centroid_base, dtype=float)
        if ground is not None:
            self._ground_waiting[stamp_ns] = ground
        if not valid or not np.all(np.isfinite(c)):
            self.counters["invalid_detections" if not valid else "rejected_detections"] += 1
            self._note_scan(stamp_ns, scan)  # the scan came, without a measurement
            return self._processed(self.estimator.process())
        # rotated with the attitude at its stamp once that IMU sample is here (any arrival order)
        self._pending_detections.append((stamp_ns, c, scan))
        self._release_motor()
        return self._processed(self.estimator.process())  # what waited for this scan

    def _note_scan(self, stamp_ns: int, scan_start_ns: int | None) -> None:
        self.estimator.note_scan(stamp_ns, scan_start_ns)
        self._next_scan_ns = self.estimator.next_scan_ns

    @property
    def progress_ns(self) -> int | None:
        """Return the stamp up to which every estimate there will be has been returned.

        What the running filter has processed; without one (none yet, or restarted) the newest
        pose's stamp, since a filter started at a pose estimates only after it. None before any
        pose.
        """
        if self.estimator is not None:
            return self.estimator.processed_ns
        return self._newest_pose_ns

    def flush(self) -> list[Estimate]:
        """Process everything still queued (end of a replay)."""
        if self.estimator is None:
            return []
        return self._processed(self.estimator.process(flush=True))

    @property
    def counter_source(self):
        """The running filter's counters; between a restart and the next pose, those it left."""
        if self.estimator is None:
            return _Counters(self.config, self._carried)
        return self.estimator


@dataclass(frozen=True)
class _Counters:
    """A stand-in ``counter_source`` while no filter runs: its configuration and counters."""

    config: EstimatorConfig
    counters: dict
