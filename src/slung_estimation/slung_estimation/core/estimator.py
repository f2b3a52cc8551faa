"""Asynchronous drone + payload estimator around the EKF (thesis §4.3.2), ROS-free.

Inputs arrive at the control rate (throttles + attitude → u of eq. 4.29), drone poses at 100 Hz
(10 ms late), payload detections at 10 Hz (~75 ms late: a LiDAR sweep), and, when configured,
the accelerometer's drone acceleration (one sample every ``accel_interval``). Every measurement is
applied at its own stamp, in stamp order: measurements wait in a queue for ``lag`` seconds of
newer data (a fixed-lag sequencer, as robot_localization replays lagged measurements), then the
filter is propagated to the stamp with the inputs that were valid in between and updated.
A measurement older than the filter when it comes out of the queue is counted as late. A filter
whose state or covariance stops being finite / positive definite is reset and counted; a step
the model cannot evaluate (a state outside its domain) is counted as a model error, and the
front end (``front_end``) starts the filter again from the next valid pose and detection.

The cable's model (taut, slack, resting) is ``cable_modes``' business; the measurement models
are ``measurements``'.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
import heapq
import itertools
import math

import numpy as np

from .adaptive import SCALED_BY, DisturbanceNoiseAdaptation, MeasurementNoiseAdaptation
from .cable_modes import RESTING, SLACK, TAUT, CableModes
from .ekf import ExtendedKalmanFilter, UpdateResult
from .measurements import H_POSE, DetectionModel, padded, period_ending_at, thrust_in_map
from .models import DisturbanceModel, FreeBodiesModel, SlungModel
from .quantization import RingQuantization
from .settings import EstimatorConfig

#: the measurements after which an estimate is returned; the accelerations refine the filter
#: between them without multiplying the estimates (and the estimate topic's rate)
PUBLISHED = ("pose", "payload")
#: What a step of the filter raises when its state has left the model's domain (a cable offset
#: longer than the cable, an overflow): the measurement is rejected and the filter restarted.
MODEL_ERRORS = (
    ValueError,
    ZeroDivisionError,
    OverflowError,
    FloatingPointError,
    np.linalg.LinAlgError,
)
#: Drone poses rejected by the gate in a row after which the filter counts as diverged (0.2 s of
#: a 100 Hz motion capture whose millimetre noise no consistent filter gates out)
DIVERGED_AFTER_POSES = 20
#: ... and after this many the drone's states are widened first (``_widen_drone``)
WIDEN_AFTER_POSES = 5
#: How far a missed jerk may have put the drone off its prediction: position [m], velocity [m/s]
WIDEN_DRONE_SIGMA = (0.02, 0.5)


@dataclass
class Estimate:
    """The filter after one measurement update.

    ``cable``: the model it ran (``TAUT``, ``SLACK``, ``RESTING``); ``payload_height``: the
    payload's height relative to the drone while the cable is not taut (the model has no such
    state then), with its σ.
    """

    stamp_ns: int
    x: np.ndarray
    P: np.ndarray
    nis: float
    sensor: str
    cable: str = TAUT
    payload_height: tuple[float, float] | None = None
    counters: dict[str, int] | None = None  # the filter's counters after this update


class SlungEstimator:
    """Fixed-lag sequencer + ``ExtendedKalmanFilter`` on ``SlungModel``."""

    def __init__(
        self,
        config: EstimatorConfig,
        x0: np.ndarray,
        t0_ns: int = 0,
        next_scan_ns: int | None = None,
    ):
        """Start at ``x0`` at ``t0_ns``; ``next_scan_ns``: a former filter's next scan due."""
        self.config = config
        pos, vel = config.initial_sigma
        variances = [pos**2] * 5 + [vel**2] * 5
        noise = list(config.input_noise)
        models = {
            TAUT: SlungModel(config.params),
            SLACK: FreeBodiesModel(config.params, resting=False),
            RESTING: FreeBodiesModel(config.params, resting=True),
        }
        if config.disturbance_noise:
            models = {k: DisturbanceModel(config.params, m) for k, m in models.items()}
            variances += [config.disturbance_sigma**2] * 5
            noise += list(config.disturbance_noise)
            x0 = np.concatenate([np.asarray(x0, dtype=float)[:10], np.zeros(5)])
        self.cable = CableModes(config, models)
        model = models[TAUT]
        self.h_pose = padded(H_POSE, model.n_states)
        self.detection = DetectionModel(
            RingQuantization(
                tuple(config.ring_error), tuple(config.lidar_mount_offset), config.ring_phase_noise
            ),
            config.params.cable_length,
            model.n_states,
        )
        # the states an acceleration may change: drone velocity [, the drone's unknown force]
        self.accel_updated = np.array(
            [5, 6, 7, 10, 11, 12] if isinstance(model, DisturbanceModel) else [5, 6, 7]
        )
        self.filter = ExtendedKalmanFilter(
            model, x0, np.diag(variances), np.diag(noise), config.gate_probability
        )
        self.adaptation = (
            DisturbanceNoiseAdaptation(config.adaptation, config.disturbance_noise, offset=5)
            if config.disturbance_noise and config.adaptation.active
            else None
        )
        self.payload_r = MeasurementNoiseAdaptation(
            config.payload_noise_adaptation or math.inf, config.payload_noise
        )
        self.time_ns = t0_ns
        self._input_times: list[int] = []
        self._inputs: list[np.ndarray] = []
        self._queue: list = []
        self._order = itertools.count()
        self._newest_ns = t0_ns
        self._newest_input_ns: int | None = None
        # the earliest stamp the next LiDAR detection can have (``note_scan``); until one came,
        # measurements after the start wait for the first
        self._next_scan_ns = t0_ns + 1 if next_scan_ns is None else next_scan_ns
        self._last_accel_ns = -(2**62)  # stamp of the last accelerometer sample taken
        self.processed_ns = t0_ns  # every measurement stamped up to this is processed
        self.counters = {
            "pose_accepted": 0,
            "pose_rejected": 0,
            "payload_accepted": 0,
            "payload_rejected": 0,
            "late": 0,
            "resets": 0,
            "rejected_inputs": 0,
            "accel_accepted": 0,
            "accel_rejected": 0,
            "model_errors": 0,
            "cable_changes": 0,
            "widened": 0,
        }
        self.last_nis = float("nan")
        self._gnss_fused = False  # a GNSS fix came: the estimates carry its bias (``consider``)
        self.failed: str | None = None  # why the filter cannot go on (the front end restarts)
        self._poses_rejected_in_a_row = 0
        self._choose_model()  # a start too low for the payload to hang: resting from the start

    # Inputs ------------------------------------------------------------------------------
    def add_input(self, stamp_ns: int, throttle, quaternion) -> bool:
        """Queue U = [Kf Σu R(q) e3, 0, 0] (thrust on body z, no payload force) at ``stamp_ns``.

        On Python floats: one input per control period (1 kHz), where numpy's per-call cost of
        small arrays would be most of the work.
        """
        force = thrust_in_map(self.config.kf, throttle, quaternion)
        if force is None:
            self.counters["rejected_inputs"] += 1
            return False
        index = bisect.bisect_right(self._input_times, stamp_ns)
        self._input_times.insert(index, stamp_ns)
        self._inputs.insert(index, np.array([force[0], force[1], force[2], 0.0, 0.0]))
        self._newest_input_ns = (
            stamp_ns if self._newest_input_ns is None else max(self._newest_input_ns, stamp_ns)
        )
        return True

    def add_pose(self, stamp_ns: int, position, covariance=None) -> None:
        """Queue a drone position (map) valid at ``stamp_ns``; ``covariance``: its R (3, 3).

        Without one, R is ``pose_noise``'s (the motion capture's); a GNSS fix brings its own.
        """
        self._push(stamp_ns, "pose", np.asarray(position, dtype=float), covariance)

    def add_payload(self, stamp_ns: int, relative_world_xy, rotation=None) -> None:
        """Queue a payload − drone (x, y) measurement, world-aligned, valid at ``stamp_ns``.

        ``rotation`` (base_link → map at the stamp) places the detection in the VLP-16's ring
        grid for the quantization model; without it the payload is taken as seen level.
        """
        self._push(stamp_ns, "payload", np.asarray(relative_world_xy, dtype=float), rotation)

    def add_acceleration(self, stamp_ns: int, acceleration_world) -> None:
        """Queue the drone's acceleration in map (R(q) f − g e3 of the IMU) at ``stamp_ns``.

        Ignored unless the configuration gives the accelerometer's R (``accel_noise``), and for a
        sample less than ``accel_interval`` after the previous one taken.
        """
        if not self.accel_due(stamp_ns):
            return
        self._last_accel_ns = stamp_ns
        self._push(stamp_ns, "accel", np.asarray(acceleration_world, dtype=float))

    def accel_due(self, stamp_ns: int) -> bool:
        """Whether an accelerometer sample at ``stamp_ns`` would be taken (``add_acceleration``).

        A sample jittering a little early (0.9 of ``accel_interval``) still counts as the next.
        """
        return bool(self.config.accel_noise) and (
            stamp_ns - self._last_accel_ns >= 0.9 * self.config.accel_interval * 1e9
        )

    def add_detected_offset(self, stamp_ns: int, relative, ground_below: float = math.nan) -> None:
        """Queue a detection's payload − drone offset (map axes, 3-D) at ``stamp_ns``.

        Applied in stamp order, before the detection's update: it says which cable model holds
        (``cable_state``, at the filter's drone height then). Queue it before the detection.
        ``ground_below``: the sensed ground's height under the payload relative to the drone
        (``ground.ground_below``; NaN: no fit with this detection).
        """
        event = np.append(np.asarray(relative, dtype=float), ground_below)
        self._push(stamp_ns, "cable", event)

    def note_scan(self, stamp_ns: int, scan_start_ns: int | None = None) -> None:
        """Note that a LiDAR detection came, valid or not (``horizon_ns``).

        The next is due one ``scan_period`` after its sweep's start ``scan_start_ns``; without
        one (a bag recorded before the field), right after its stamp.
        """
        due = (
            stamp_ns + 1
            if scan_start_ns is None
            else scan_start_ns + int(round(self.config.scan_period * 1e9))
        )
        self._next_scan_ns = max(self._next_scan_ns, due)

    @property
    def next_scan_ns(self) -> int:
        """Return the earliest stamp the next LiDAR detection can have."""
        return self._next_scan_ns

    def _push(self, stamp_ns: int, kind: str, z: np.ndarray, context=None) -> None:
        """Queue a measurement; ``context``: a detection's rotation, a pose's own covariance."""
        if kind != "cable" and not np.all(np.isfinite(z)):  # a cable event's height may be NaN
            self.counters[f"{kind}_rejected"] += 1
            return
        heapq.heappush(self._queue, (stamp_ns, next(self._order), kind, z, context))
        self._newest_ns = max(self._newest_ns, stamp_ns)

    @property
    def horizon_ns(self) -> int:
        """Return the time up to which measurements are applied.

        Propagation needs the inputs, so once inputs come the horizon follows the newest input (not
        a measurement that outran them), less ``lag``. With ``detection_timeout`` it stays just
        before the next LiDAR detection due (``note_scan``; at the start, the first) until it
        comes, unless the inputs ran ``detection_timeout`` past that (no LiDAR, or a dead one): a
        detection, however late it comes within that time, is then never late.
        """
        newest = self._newest_input_ns if self._newest_input_ns is not None else self._newest_ns
        horizon = newest - int(self.config.lag * 1e9)
        timeout_ns = int(self.config.detection_timeout * 1e9)
        if timeout_ns > 0 and newest - self._next_scan_ns < timeout_ns:
            horizon = min(horizon, self._next_scan_ns - 1)
        return horizon

    # Processing --------------------------------------------------------------------------
    def has_due(self) -> bool:
        """Say whether a queued measurement lies within the horizon: ``process`` would apply it."""
        return bool(self._queue) and self._queue[0][0] <= self.horizon_ns

    def process(self, flush: bool = False) -> list[Estimate]:
        """Apply every queued measurement older than newest − lag (all of them if ``flush``).

        Returns the estimate after each pose and detection (``PUBLISHED``).
        """
        horizon = self.horizon_ns
        out = []
        while self.failed is None and self._queue and (flush or self._queue[0][0] <= horizon):
            stamp, _, kind, z, context = heapq.heappop(self._queue)
            if stamp < self.time_ns:
                if kind == "cable":  # a late word on the cable still holds: from now on
                    self._observe_cable(z)
                else:
                    self.counters["late"] += 1
                continue
            try:
                self._propagate(stamp)
                if kind == "cable":
                    self._observe_cable(z)
                    continue
                result = self._update(kind, z, context)
            except MODEL_ERRORS as exc:
                self.counters["model_errors"] += 1
                self.failed = f"{kind} at t={stamp * 1e-9:.3f} s: {type(exc).__name__}: {exc}"
                break
            self.counters[f"{kind}_{'accepted' if result.accepted else 'rejected'}"] += 1
            if kind == "pose":
                self._poses_rejected_in_a_row = (
                    0 if result.accepted else (self._poses_rejected_in_a_row + 1)
                )
                if self._poses_rejected_in_a_row == WIDEN_AFTER_POSES:
                    self._widen_drone()  # a jerk the model missed: let the poses back in
                if self._poses_rejected_in_a_row >= DIVERGED_AFTER_POSES:
                    self.failed = (
                        f"diverged at t={stamp * 1e-9:.3f} s: {DIVERGED_AFTER_POSES} drone poses "
                        "in a row outside the gate"
                    )
            if result.accepted:
                self.last_nis = result.nis
                if self.adaptation is not None and kind in SCALED_BY:
                    self.adaptation.observe(kind, stamp, result.nis, len(z), self.filter.Qu)
            if not self.filter.healthy():  # restarted at the next pose (the front end)
                self.failed = f"{kind} at t={stamp * 1e-9:.3f} s left P not positive definite"
                break
            if kind in PUBLISHED:
                out.append(self._estimate(stamp, result.nis, kind))
        if self.failed is None and not flush:
            self.processed_ns = max(self.processed_ns, horizon)
        self._forget_inputs()
        return out

    def _white(self, covariance: np.ndarray) -> np.ndarray:
        """Return a GNSS fix's R less its slowly varying share (``gnss_bias_sigma``).

        What is left is the share that averages away over fixes; at least a tenth of the fix's
        own. From the first such fix on, the estimates carry the share back (``consider``).
        """
        self._gnss_fused = True
        horizontal, vertical = self.config.gnss_bias_sigma
        white = covariance - np.diag([horizontal**2, horizontal**2, vertical**2])
        if np.linalg.eigvalsh(white)[0] <= 0.1 * np.linalg.eigvalsh(covariance)[0]:
            return 0.1 * covariance
        return white

    @property
    def consider(self) -> np.ndarray:
        """The covariance the fixes' common bias adds to the absolute positions (n × n).

        A Schmidt-Kalman "consider" term: the drone's position and the payload's (x, y) share
        one bias of σ ``gnss_bias_sigma`` per axis (a constant over the filter's memory, which is
        far shorter than the multipath's time constant), so it adds b² to each and to their
        cross-covariance, and nothing to the payload relative to the drone. Zero until a GNSS
        fix came (the lab).
        """
        n = len(self.filter.x)
        out = np.zeros((n, n))
        if not self._gnss_fused:
            return out
        horizontal, vertical = self.config.gnss_bias_sigma
        for drone, payload in ((0, 3), (1, 4)):
            out[np.ix_([drone, payload], [drone, payload])] = horizontal**2
        out[2, 2] = vertical**2
        return out

    def _estimate(self, stamp: int, nis: float, kind: str) -> Estimate:
        return Estimate(
            stamp,
            self.filter.x.copy(),
            self.filter.P + self.consider,
            nis,
            kind,
            self.cable.state,
            self.cable.payload_height(self.filter),
            dict(self.counters),
        )

    def _widen_drone(self) -> None:
        """Widen the drone's position and velocity: poses out of the gate in a row say so."""
        self.counters["widened"] += 1
        position, velocity = WIDEN_DRONE_SIGMA
        P = self.filter.P
        for i in (0, 1, 2):
            P[i, i] += position**2
            P[i + 5, i + 5] += velocity**2

    def widen_payload(self, sigma: float) -> None:
        """Make the payload's horizontal position this uncertain (σ per axis, m) at least."""
        P = self.filter.P
        for i in (3, 4):
            P[i, i] = max(P[i, i], sigma**2)

    def _observe_cable(self, event: np.ndarray) -> None:
        """Take a detection's word on the cable (at the filter's drone height then).

        ``event``: the payload − drone offset (3) and the sensed ground below (``add_detected_
        offset``).
        """
        self.cable.observe(event[:3], float(self.filter.x[2]), float(event[3]))
        self._choose_model()

    def _choose_model(self) -> None:
        """Run the cable's model that holds now (``CableModes.choose``), counting a change."""
        if self.cable.choose(self.filter):
            self.counters["cable_changes"] += 1

    def _update(self, kind: str, z: np.ndarray, context=None):
        x = self.filter.x
        if kind == "accel":
            return self._acceleration_update(z)
        if kind == "pose":
            noise = np.diag(self.config.pose_noise) if context is None else self._white(context)
            return self.filter.update(z, x[0:3], self.h_pose, noise)
        predicted, H, quantization = self.detection.linearize(x, self.filter.P, context)
        result = self.filter.update(z, predicted, H, self.payload_r.matrix + quantization)
        if result.accepted and self.config.payload_noise_adaptation > 0.0:
            P = self.filter.P
            # ε = z − h(x⁺) to first order; E[ε εᵀ] + H P⁺ Hᵀ is R + the quantization's share
            residual = z - predicted - H @ (self.filter.x - x)
            self.payload_r.observe(self.time_ns, residual, H @ P @ H.T - quantization)
        return result

    def _acceleration_update(self, z: np.ndarray) -> UpdateResult:
        """Update with the drone's measured acceleration: h(x) = f(x, u)[5:8], H = ∂f/∂x[5:8].

        f is the model's eq. 4.28 (with the augmented model's unknown forces added to u); u is
        the input held over the control period that ends at the stamp (the one the plant flew
        into the sample). The update may change only the drone's velocity and, in the augmented
        model, the drone's unknown force (``accel_updated``); the payload's states are consider
        states: the drone's acceleration depends on the cable's angle through the tension, which
        a wrong payload mass makes wrong, so the accelerometer must not place the payload.
        A state the model cannot evaluate (a cable past horizontal) rejects the sample.
        """
        model, x = self.filter.model, self.filter.x
        u = self._input_ending_at(self.time_ns)
        try:
            G, _ = model.jacobians(x, u)
            predicted = model.f(x, u)[5:8]
        except (ValueError, ZeroDivisionError):
            return UpdateResult(False, math.inf, np.full(3, np.nan))
        R = np.diag(self.config.accel_noise)
        return self.filter.update(z, predicted, G[5:8], R, updated=self.accel_updated)

    def _input_ending_at(self, stamp_ns: int) -> np.ndarray:
        """Return the input held over the period that ends at ``stamp_ns`` (hover if none)."""
        i = period_ending_at(self._input_times, stamp_ns)
        return self._inputs[max(i, 0)] if self._inputs else self._hover_input()

    def _hover_input(self) -> np.ndarray:
        """Return the input that holds drone and payload at rest (before any input came)."""
        g = self.config.params.gravity
        total = self.config.params.drone_mass + self.config.params.payload_mass
        return np.array([0.0, 0.0, total * g, 0.0, 0.0])

    def _propagate(self, stamp_ns: int) -> None:
        """Predict from the filter time to ``stamp_ns`` in steps ≤ max_step with the mean input."""
        step_ns = int(self.config.max_step * 1e9)
        while self.time_ns < stamp_ns:
            end = min(stamp_ns, self.time_ns + step_ns)
            self.filter.predict(self._mean_input(self.time_ns, end), (end - self.time_ns) * 1e-9)
            self.time_ns = end

    def _mean_input(self, start: int, end: int) -> np.ndarray:
        """Time-weighted mean of the piecewise-constant input over [start, end)."""
        if not self._inputs:
            return self._hover_input()
        i = max(0, bisect.bisect_right(self._input_times, start) - 1)
        acc, t = np.zeros(5), start
        while t < end:
            following = self._input_times[i + 1] if i + 1 < len(self._input_times) else end
            segment_end = min(end, max(following, t))
            acc += self._inputs[i] * (segment_end - t)
            t = segment_end
            if t < end:
                i += 1
        return acc / (end - start)

    def _forget_inputs(self) -> None:
        keep = max(0, bisect.bisect_right(self._input_times, self.time_ns) - 2)
        if keep:
            del self._input_times[:keep]
            del self._inputs[:keep]
