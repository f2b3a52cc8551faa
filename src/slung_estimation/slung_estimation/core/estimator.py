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
front end starts the filter again from the next valid pose and detection.

The taut-cable model of eq. 4.28 holds only while the cable pulls. Each detection also says
which model the payload is in (``cable_state``): taut (its distance from the drone is the cable
length), slack (nearer), or resting on the ground (its bottom at the ground's height). The
filter switches to ``FreeBodiesModel`` while the cable is not taut and back when it is, at the
detection's stamp; each estimate names the model it ran.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field
import heapq
import itertools
import math

import numpy as np

from slung_model.dynamics import SlungParams
from slung_model.frames import LIDAR_MOUNT_OFFSET
from slung_model.parameters import ParameterRangeError, default
from slung_model.rotations import rotation_matrix, vector_into_body

from .adaptive import (
    SCALED_BY,
    AdaptationConfig,
    DisturbanceNoiseAdaptation,
    MeasurementNoiseAdaptation,
)
from .ekf import ExtendedKalmanFilter, UpdateResult
from .ground import GroundObservation, GroundReading, ground_reading
from .models import DisturbanceModel, FreeBodiesModel, PendulumModel, SlungModel
from .quantization import RingQuantization

#: the measurements after which an estimate is returned; the accelerations refine the filter
#: between them without multiplying the estimates (and the estimate topic's rate)
PUBLISHED = ("pose", "payload")
H_POSE = np.hstack([np.eye(3), np.zeros((3, 7))])
H_PAYLOAD = np.zeros((2, 10))
H_PAYLOAD[0, 3], H_PAYLOAD[0, 0], H_PAYLOAD[1, 4], H_PAYLOAD[1, 1] = 1.0, -1.0, 1.0, -1.0
#: The models of the cable (``cable_state``), in ``SlungEstimate.cable_model``'s words.
TAUT, SLACK, RESTING = "taut", "slack", "resting"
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
#: σ of the payload's height below the drone while the cable is slack (from the last detection
#: only; the free-flight model has no vertical payload state) [m]
SLACK_HEIGHT_SIGMA = 0.05


@dataclass(frozen=True)
class EstimatorConfig:
    """Noise models (thesis eqs. 4.32 and 4.34) and sequencing; the ekf node's defaults."""

    params: SlungParams = field(default_factory=SlungParams)
    kf: float = default("kf")
    input_noise: tuple[float, ...] = (4.9e-3, 4.9e-3, 4.9e-3, 1.44e-2, 1.44e-2)  # W, N²
    pose_noise: tuple[float, float, float] = (1e-6, 1e-6, 1e-6)  # R drone, m²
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


def must_rest(drone_z: float, config: EstimatorConfig) -> bool:
    """Whether the drone flies too low for the payload to hang: it rests on the ground.

    The box's bottom would be below the ground (less ``cable_state_margin``) on a taut cable.
    """
    lowest = drone_z - config.params.cable_length - 0.5 * config.box_height
    return lowest < config.ground_height - config.cable_state_margin


def cable_state(relative: np.ndarray, drone_z: float, config: EstimatorConfig) -> str:
    """Return which model a detection's payload − drone offset (map axes) says holds.

    Resting: the box's bottom within ``ground_contact_margin`` of the ground. Slack: the payload
    nearer the drone than the cable length by more than ``cable_state_margin``. Taut otherwise.
    """
    bottom = drone_z + float(relative[2]) - 0.5 * config.box_height
    if bottom <= config.ground_height + config.ground_contact_margin:
        return RESTING
    if float(np.linalg.norm(relative)) < config.params.cable_length - config.cable_state_margin:
        return SLACK
    return TAUT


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
        self.models = models
        model = models[TAUT]
        self.cable = TAUT
        self._detected = TAUT  # the model the newest detection says holds
        self._payload_height = math.nan  # the newest detection's height relative to the drone
        self.h_pose, self.h_payload = _padded(H_POSE, model), _padded(H_PAYLOAD, model)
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
        ring = RingQuantization(
            tuple(config.ring_error), tuple(config.lidar_mount_offset), config.ring_phase_noise
        )
        self.ring = ring if ring.active else None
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

    def add_pose(self, stamp_ns: int, position) -> None:
        """Queue a drone position (map) valid at ``stamp_ns``."""
        self._push(stamp_ns, "pose", np.asarray(position, dtype=float))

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

    def add_detected_offset(self, stamp_ns: int, relative) -> None:
        """Queue a detection's payload − drone offset (map axes, 3-D) at ``stamp_ns``.

        Applied in stamp order, before the detection's update: it says which cable model holds
        (``cable_state``, at the filter's drone height then). Queue it before the detection.
        """
        self._push(stamp_ns, "cable", np.asarray(relative, dtype=float))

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

    def _push(self, stamp_ns: int, kind: str, z: np.ndarray, rotation=None) -> None:
        if kind != "cable" and not np.all(np.isfinite(z)):  # a cable event's height may be NaN
            self.counters[f"{kind}_rejected"] += 1
            return
        heapq.heappush(self._queue, (stamp_ns, next(self._order), kind, z, rotation))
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
            stamp, _, kind, z, rotation = heapq.heappop(self._queue)
            if stamp < self.time_ns:
                if kind == "cable":  # a late word on the cable still holds: from now on
                    self._detected = cable_state(z, float(self.filter.x[2]), self.config)
                    self._payload_height = float(z[2])
                    self._choose_model()
                else:
                    self.counters["late"] += 1
                continue
            try:
                self._propagate(stamp)
                if kind == "cable":
                    self._detected = cable_state(z, float(self.filter.x[2]), self.config)
                    self._payload_height = float(z[2])
                    self._choose_model()
                    continue
                result = self._update(kind, z, rotation)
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

    def _estimate(self, stamp: int, nis: float, kind: str) -> Estimate:
        height = None
        if self.cable == RESTING:  # the box on the ground, below the estimated drone
            ground = self.config.ground_height + 0.5 * self.config.box_height
            height = (ground - float(self.filter.x[2]), math.sqrt(self.filter.P[2, 2]))
        elif self.cable == SLACK:
            known = math.isfinite(self._payload_height)
            height = (
                self._payload_height if known else -self.config.params.cable_length,
                SLACK_HEIGHT_SIGMA if known else self.config.params.cable_length,
            )
        return Estimate(
            stamp,
            self.filter.x.copy(),
            self.filter.P.copy(),
            nis,
            kind,
            self.cable,
            height,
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

    def _choose_model(self) -> None:
        """Run the model that holds now.

        Resting if the drone flies too low for the payload to hang (the geometry is a hard
        fact), else what the newest detection says — but a payload seen resting is lifted off as
        soon as the drone is a cable length from where it rests (the cable tightens between two
        scans).
        """
        c, x = self.config, self.filter.x
        if must_rest(float(x[2]), c):
            self._switch_cable(RESTING)
            return
        if self._detected == RESTING:
            drop = float(x[2]) - c.ground_height - 0.5 * c.box_height
            reach = math.sqrt((x[3] - x[0]) ** 2 + (x[4] - x[1]) ** 2 + drop**2)
            if reach >= c.params.cable_length - c.ground_contact_margin:
                self._detected = TAUT  # lifted off
        self._switch_cable(self._detected)

    def _switch_cable(self, state: str) -> None:
        """Run the model ``state`` from now on; back to taut, the payload is put within reach.

        The free model may have let the payload's offset grow past the cable; the taut model
        cannot evaluate that, so the offset is pulled in to 0.98 L and its σ widened by the
        distance moved.
        """
        if state == self.cable:
            return
        self.counters["cable_changes"] += 1
        self.cable = state
        self.filter.model = self.models[state]
        if state != TAUT:
            return
        x, P = self.filter.x, self.filter.P
        # the cable's jerk as it tightens changes the velocities by what the free model could
        # not know: the payload's up to the bodies' relative speed along the cable, the drone's
        # by the same impulse over its mass
        jerk = self.config.taut_jerk_sigma**2
        share = (self.config.params.payload_mass / self.config.params.drone_mass) ** 2
        for i in (5, 6, 7):
            P[i, i] += jerk * share
        P[8, 8] += jerk
        P[9, 9] += jerk
        dx, dy = x[3] - x[0], x[4] - x[1]
        reach = 0.98 * self.config.params.cable_length
        offset = math.hypot(dx, dy)
        if offset > reach:
            scale = reach / offset
            moved = offset - reach
            x[3], x[4] = x[0] + dx * scale, x[1] + dy * scale
            P[3, 3] += moved**2
            P[4, 4] += moved**2

    def _update(self, kind: str, z: np.ndarray, rotation=None):
        x = self.filter.x
        if kind == "accel":
            return self._acceleration_update(z)
        if kind == "pose":
            return self.filter.update(z, x[0:3], self.h_pose, np.diag(self.config.pose_noise))
        predicted, H, quantization = self._detection_model(rotation)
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

    def _detection_model(self, rotation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return a detection's predicted value, its H and the R added to eq. 4.32's.

        Eq. 4.31 (payload − drone, H constant, nothing added), or with ``ring_error`` the ring
        quantization statistically linearized over the prior (``RingQuantization.linearize``).
        """
        x, h = self.filter.x, self.h_payload
        if self.ring is None:
            return self._relative_xy(x), h, np.zeros((2, 2))
        rotation = np.eye(3) if rotation is None else rotation
        predicted, jacobian, added = self.ring.linearize(
            self._relative_xy(x),
            h @ self.filter.P @ h.T,
            rotation,
            self.config.params.cable_length,
        )
        return predicted, jacobian @ h, added

    @staticmethod
    def _relative_xy(x: np.ndarray) -> np.ndarray:
        """h(x) of a detection: payload − drone in x, y (eq. 4.31)."""
        return np.array([x[3] - x[0], x[4] - x[1]])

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


def period_ending_at(input_times: list[int], stamp_ns: int) -> int:
    """Return the index of the input held over the control period that ends at ``stamp_ns``.

    That is the newest input stamped strictly before it (−1: none): an IMU sample at t shows
    the state the plant flew into with the throttle of the period before t.
    """
    return bisect.bisect_left(input_times, stamp_ns) - 1


def thrust_in_map(kf: float, throttle, quaternion) -> tuple[float, float, float] | None:
    """Return the thrust Kf Σu R(q) e3 in map (eq. 4.29), or None for a non-finite message.

    The throttles are clipped to [0, 1] as the motors do; q need not be unit (R(q / |q|)).
    On Python floats: one input per control period (1 kHz).
    """
    values = _floats(throttle)
    w, x, y, z = _floats(quaternion)
    norm2 = w * w + x * x + y * y + z * z
    if not (math.isfinite(sum(values)) and math.isfinite(norm2) and norm2 > 0.0):
        return None
    thrust = kf * sum(min(max(v, 0.0), 1.0) for v in values)
    scale = thrust / norm2  # the third column of R(q / |q|): the body z axis in map
    return (
        2.0 * (x * z + w * y) * scale,
        2.0 * (y * z - w * x) * scale,
        thrust - 2.0 * (x * x + y * y) * scale,
    )


def acceleration_in_map(q, specific_force, gravity: float) -> list[float] | None:
    """Return a = R(q) f − g e3 of an accelerometer's specific force f (body), or None if NaN.

    The accelerometer measures f = Rᵀ (a − g⃗), g⃗ = (0, 0, −g) (REP-103: z up).
    """
    fx, fy, fz = _floats(specific_force)
    if not math.isfinite(fx + fy + fz):
        return None
    w, x, y, z = q
    ax, ay, az = vector_into_body(w, -x, -y, -z, fx, fy, fz)  # R(q) f: base_link into map
    return [ax, ay, az - gravity]


def _floats(values) -> list[float]:
    """Return a message's array field (numpy array, array.array, tuple) as Python floats."""
    return values.tolist() if hasattr(values, "tolist") else [float(v) for v in values]


def _padded(H: np.ndarray, model) -> np.ndarray:
    """``H`` of the 10 states with zero columns for a model's further states."""
    return np.hstack([H, np.zeros((len(H), model.n_states - H.shape[1]))])


def payload_relative(estimate: Estimate, cable_length: float) -> tuple[np.ndarray, np.ndarray]:
    """Return payload − drone (world-aligned) of an estimate and its 3×3 covariance.

    Taut, the height follows from the cable (``payload_relative_covariance``); slack or at rest
    it is the estimate's ``payload_height``, with its σ and no correlation with x and y.
    """
    if estimate.payload_height is None:
        return payload_relative_covariance(estimate.x, estimate.P, cable_length)
    x, P = estimate.x, estimate.P[:10, :10]
    J = np.zeros((2, 10))
    J[0, 3], J[0, 0], J[1, 4], J[1, 1] = 1.0, -1.0, 1.0, -1.0
    covariance = np.zeros((3, 3))
    covariance[:2, :2] = J @ P @ J.T
    height, sigma = estimate.payload_height
    covariance[2, 2] = sigma**2
    return np.array([x[3] - x[0], x[4] - x[1], height]), covariance


def payload_relative_covariance(
    x: np.ndarray, P: np.ndarray, cable_length: float, absolute: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Return payload − drone (world-aligned) of state ``x`` and its 3×3 covariance.

    The vertical offset is −h = −√(L² − Δx² − Δy²) (the taut cable of eq. 4.28's model), its
    variance by first order. With ``absolute`` the covariance is that of the payload's own
    position (drone position + offset, their correlation included).
    """
    P = P[:10, :10]  # the 10 states of eq. 4.28 (an augmented filter has more)
    dx, dy = x[3] - x[0], x[4] - x[1]
    h = np.sqrt(max(cable_length**2 - dx * dx - dy * dy, 1e-12))
    J = np.zeros((3, 10))
    J[0, 3], J[0, 0], J[1, 4], J[1, 1] = 1.0, -1.0, 1.0, -1.0
    J[2, :] = (dx * J[0] + dy * J[1]) / h  # d(−h) = (dx ddx + dy ddy) / h
    if absolute:
        J[:, 0:3] += np.eye(3)
    return np.array([dx, dy, -h]), J @ P @ J.T


class EstimatorFrontEnd:
    """What the ``ekf`` node does with each message, without ROS.

    The node and ``slung replay`` both call these, so a bag replayed offline gives the node's
    estimates.

    The first drone pose initializes the filter (payload hanging straight below, at rest); IMU
    attitudes are kept for a few seconds to turn throttles into world forces and base_link
    detections into world-aligned offsets at their stamps.
    """

    def __init__(
        self,
        config: EstimatorConfig,
        attitude_memory: int = 2000,
        pendulum: "PendulumConfig | None" = None,
    ):
        self.config = config
        self.pendulum_config = (
            pendulum  # the fixed-drone rig: the 4-state filter on detections only
        )
        self.pendulum: PendulumEstimator | None = None
        self._drone = np.full(3, np.nan)
        self.estimator: SlungEstimator | None = None
        self._imu_times: list[int] = []
        self._imu_quats: list[list[float]] = []
        self._memory = attitude_memory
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
        self.counters = {
            "rejected_detections": 0,
            "invalid_detections": 0,
            "rejected_imu": 0,
            "rejected_accel": 0,
            "ground_readings": 0,
            "ground_unmatched": 0,
        }

    def attitude_at(self, stamp_ns: int) -> list[float] | None:
        """Return the latest IMU attitude at or before ``stamp_ns`` (the oldest kept if none)."""
        if not self._imu_times:
            return None
        i = bisect.bisect_right(self._imu_times, stamp_ns) - 1
        return self._imu_quats[max(i, 0)]

    def on_imu(self, stamp_ns: int, quaternion, specific_force=None) -> list[Estimate]:
        """Keep a unit attitude (w, x, y, z); others are counted and dropped.

        Returns what got processed: measurements that waited for this input (``_unblocked``).

        The oldest attitudes are forgotten in blocks once twice ``attitude_memory`` are held.
        With ``accel_noise`` set, the accelerometer's ``specific_force`` (base_link) is also a
        measurement of the drone's acceleration (``_take_acceleration``).
        """
        q = _floats(quaternion)
        norm2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]
        if not (math.isfinite(norm2) and abs(norm2 - 1.0) < 1e-3):
            self.counters["rejected_imu"] += 1
            return []
        if specific_force is not None and self.config.accel_noise:
            self._take_acceleration(stamp_ns, q, _floats(specific_force))
        index = bisect.bisect_right(self._imu_times, stamp_ns)
        self._imu_times.insert(index, stamp_ns)
        self._imu_quats.insert(index, q)
        if len(self._imu_times) > 2 * self._memory:
            del self._imu_times[: self._memory], self._imu_quats[: self._memory]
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
        self._pending_motor.append((stamp_ns, _floats(throttle)))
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
        if not self._imu_times:
            return
        newest = self._imu_times[-1]
        if self.estimator is not None and self._pending_detections:
            ready = [d for d in self._pending_detections if d[0] <= newest]
            self._pending_detections = [d for d in self._pending_detections if d[0] > newest]
            for stamp, c, scan in ready:
                rotation = rotation_matrix(self.attitude_at(stamp))
                relative = rotation @ c
                self._last_relative = relative
                self.estimator.add_detected_offset(stamp, relative)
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

    def on_pose(self, stamp_ns: int, position) -> list[Estimate]:
        """Take a drone position: initialize the filter or queue it; return what got processed."""
        z = np.asarray(position, dtype=float)
        self._newest_pose_ns = max(stamp_ns, self._newest_pose_ns or stamp_ns)
        if self.pendulum_config is not None:
            if np.all(np.isfinite(z)):
                self._drone = z
            return []
        if self.estimator is None:
            if np.all(np.isfinite(z)):
                self._start(stamp_ns, z)
            return []
        self.estimator.add_pose(stamp_ns, z)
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
            self.estimator.widen_payload(self._ground_reach(float(drone[2])) / 2.0)
        for name, value in self._carried.items():
            self.estimator.counters[name] = self.estimator.counters.get(name, 0) + value
        for stamp, throttle, quat in self._early_inputs:
            self.estimator.add_input(stamp, throttle, quat)
        self._early_inputs = []

    def _ground_reach(self, drone_z: float) -> float:
        """Return how far from below the drone a payload resting on the ground can lie [m]."""
        c = self.config
        drop = drone_z - c.ground_height - 0.5 * c.box_height
        return math.sqrt(max(c.params.cable_length**2 - drop * drop, 0.0))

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

        On the rig it is applied at once by the pendulum filter, whose estimates are returned).
        """
        if self.pendulum_config is not None:
            return self._pendulum_detection(stamp_ns, valid, centroid_base)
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

    def _pendulum_detection(self, stamp_ns: int, valid: bool, centroid_base) -> list[Estimate]:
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
        return [] if e is None else [self._as_slung_estimate(e)]

    def _as_slung_estimate(self, e: Estimate) -> Estimate:
        """Return the 4-state estimate in the 10-state layout (the drone at its fixed position)."""
        drone = np.where(np.isfinite(self._drone), self._drone, 0.0)
        x = np.array([*drone, drone[0] + e.x[0], drone[1] + e.x[1], 0.0, 0.0, 0.0, e.x[2], e.x[3]])
        P = np.eye(10) * 1e-6  # drone: known to the mocap's millimetre, at rest
        idx = [3, 4, 8, 9]
        P[np.ix_(idx, idx)] = e.P
        return Estimate(e.stamp_ns, x, P, e.nis, "payload")

    def flush(self) -> list[Estimate]:
        """Process everything still queued (end of a replay)."""
        if self.estimator is None:
            return []
        return self._processed(self.estimator.process(flush=True))

    @property
    def counter_source(self):
        """The running filter's counters (the 10-state estimator's or the pendulum's).

        Between a restart and the next pose, the counters the dropped filter left.
        """
        if self.pendulum_config is not None:
            return self.pendulum
        if self.estimator is None:
            return _Counters(self.config, self._carried)
        return self.estimator


@dataclass(frozen=True)
class _Counters:
    """A stand-in ``counter_source`` while no filter runs: its configuration and counters."""

    config: EstimatorConfig
    counters: dict


@dataclass(frozen=True)
class PendulumConfig:
    """The fixed-drone rig's filter (thesis §4.3.1.2): Q and R of eqs. 4.22 and 4.24."""

    params: SlungParams = field(default_factory=SlungParams)
    input_noise: tuple[float, float] = (9e-2, 9e-2)  # N² on the payload forces (eq. 4.22)
    payload_noise: tuple[float, float] = (1e-2, 2.5e-3)  # m², LiDAR x, y (eq. 4.24)
    max_step: float = 0.005
    gate_probability: float = 0.9999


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
