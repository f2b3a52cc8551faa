"""What the LQI reads: the drone's state now, the payload's offset now from a delayed estimate.

ROS-free. ``DroneStateFilter`` runs the drone's position and velocity at the control rate on the
accelerometer and corrects them with each motion-capture pose at the pose's own stamp (a
complementary filter; the pose's transport delay is taken out). ``PayloadFeedback`` keeps the
EKF's estimates and, at a control step at t, starts from the newest one stamped ≤ t − d and
carries its payload offset r and rate ṙ forward to t on the pendulum's relative equation
r̈ = −(g/L) r − (b/m) ṙ − a_d with the drone's measured acceleration a_d (``lqi``'s model).
"""

from __future__ import annotations

import bisect
from collections import deque
from dataclasses import dataclass
import math

import numpy as np

from .hover import zero_order_hold

FRESH, STALE, REJECTED = "fresh", "stale", "rejected"


class DroneStateFilter:
    """Position and velocity in map from the accelerometer (predict) and poses (correct).

    An α-β filter of bandwidth ``bandwidth`` [rad/s], damping ζ = 0.7, on the state now: with Δ
    the time since the previous pose, a pose's residual moves the position by α and the velocity
    by β/Δ, α = 1 − exp(−2ζωΔ) and β = α²/(2 − α) (Benedict-Bordner's critically damped pair).
    For poses close together that is the complementary filter's 2ζωΔ and ≈ω²Δ²; after a gap α
    stays below 1 and β below α, so the first pose after an outage (GNSS) moves the state toward
    it, never past it. The residual is taken against the state at the pose's stamp. A pose is
    applied at the first step ``wait`` s after its stamp, not when it arrives: then the same
    poses enter the same steps whatever order the pose and IMU streams happen to arrive in
    (``wait`` must exceed the pose's delay). The history of states covers ``wait`` and a
    margin at the control period ``dt``.
    """

    ZETA = 0.7

    def __init__(self, bandwidth: float, wait: float, dt: float = 0.001) -> None:
        self.bandwidth = bandwidth
        self.wait_ns = int(round(wait * 1e9))
        self.position: np.ndarray | None = None
        self.velocity = np.zeros(3)
        memory = int(math.ceil((wait + HISTORY_MARGIN_S) / dt)) + 1
        self._times: deque = deque(maxlen=memory)
        self._positions: deque = deque(maxlen=memory)
        self._pending: list[tuple[int, np.ndarray]] = []
        self.corrected_ns: int | None = None  # stamp of the last pose applied

    def add_pose(self, stamp_ns: int, measured) -> None:
        """Keep a pose stamped ``stamp_ns`` until its step (``wait`` later)."""
        bisect.insort(self._pending, (stamp_ns, np.asarray(measured, dtype=float)))

    def predict(self, stamp_ns: int, dt: float, acceleration: np.ndarray) -> None:
        """Apply the poses now due, then advance by ``dt`` with the acceleration in map."""
        while self._pending and self._pending[0][0] <= stamp_ns - self.wait_ns:
            self._correct(*self._pending.pop(0))
        if self.position is None:
            return
        self.position = self.position + self.velocity * dt + 0.5 * acceleration * dt * dt
        self.velocity = self.velocity + acceleration * dt
        self._times.append(stamp_ns)
        self._positions.append(self.position)

    def gains(self, span: float) -> tuple[float, float]:
        """Return (α, β) after ``span`` [s] since the previous pose."""
        alpha = 1.0 - math.exp(-2.0 * self.ZETA * self.bandwidth * span)
        return alpha, alpha * alpha / (2.0 - alpha)

    def _correct(self, stamp_ns: int, measured: np.ndarray) -> None:
        if self.position is None:
            self.position = measured.copy()
            self.corrected_ns = stamp_ns
            return
        i = bisect.bisect_right(self._times, stamp_ns) - 1
        then = self._positions[i] if i >= 0 else self.position
        span = 0.01 if self.corrected_ns is None else (stamp_ns - self.corrected_ns) * 1e-9
        span = max(span, 1e-4)
        self.corrected_ns = stamp_ns
        residual = measured - then
        alpha, beta = self.gains(span)
        self.position = self.position + alpha * residual
        self.velocity = self.velocity + (beta / span) * residual


#: The drone filter's history beyond ``wait`` [s]: a pose may arrive that much after its step.
HISTORY_MARGIN_S = 0.2


@dataclass(frozen=True)
class PayloadEstimate:
    """What the LQI takes of one SlungEstimate: stamp, offset r and rate ṙ (x, y), counters."""

    stamp_ns: int
    offset: tuple[float, float]
    rate: tuple[float, float]
    accepted: int  # payload updates accepted so far
    rejected: int  # payload updates rejected so far
    taut: bool
    # the EKF's estimate of the unmodelled forces [N] (drone x y z, payload x y): () if none
    disturbance: tuple[float, ...] = ()

    @property
    def payload_force(self) -> tuple[float, float]:
        """The external force on the payload (x, y) [N]; zero without a disturbance estimate."""
        return tuple(self.disturbance[3:5]) if len(self.disturbance) >= 5 else (0.0, 0.0)

    @property
    def drone_force(self) -> tuple[float, float]:
        """The external force on the drone (x, y) [N]; zero without a disturbance estimate."""
        return tuple(self.disturbance[0:2]) if len(self.disturbance) >= 5 else (0.0, 0.0)


class PayloadFeedback:
    """Estimates → the payload offset at the control step's time, and whether it may be used.

    ``delay`` d: a step at t uses the newest estimate stamped ≤ t − d. ``timeout``: no accepted
    payload update for this long makes it stale; a rejected one (NIS gate) makes it rejected
    until the next accepted one; a cable not taut is stale.
    """

    def __init__(
        self,
        cable_length: float,
        damping_per_mass: float,
        gravity: float,
        dt: float,
        delay: float,
        timeout: float,
        payload_mass: float,
    ) -> None:
        self.payload_mass = payload_mass
        self._payload_acceleration = (0.0, 0.0)  # F_p / m of the estimate in use
        self.delay_ns = int(round(delay * 1e9))
        self.timeout_ns = int(round(timeout * 1e9))
        self.dt = dt
        A = np.array([[0.0, 1.0], [-gravity / cable_length, -damping_per_mass]])
        B = np.array([0.0, -1.0])
        # exact zero-order-hold discretization of [r, ṙ] over one control period
        self.phi, self.gamma = zero_order_hold(A, B, dt)
        self._step_coefficients = (*self.phi.ravel().tolist(), *self.gamma.tolist())
        self._estimates: deque = deque(maxlen=400)
        self._accelerations: deque = deque(maxlen=2000)  # (stamp, a_x, a_y) per control step
        self._used: PayloadEstimate | None = None
        self._state = np.zeros((2, 2))  # rows r, ṙ; columns x, y (predicted to ``_time_ns``)
        self._time_ns: int | None = None
        self._last_accepted: tuple[int, int] | None = None  # (count, stamp it rose at)
        self._verdict = STALE  # of the estimate in use: its judgement when it came

    def add(self, estimate: PayloadEstimate) -> None:
        """Keep an estimate (in stamp order; an older one than the newest is dropped)."""
        if self._estimates and estimate.stamp_ns < self._estimates[-1].stamp_ns:
            return
        self._estimates.append(estimate)

    def add_acceleration(self, stamp_ns: int, acceleration_xy) -> None:
        """Record the drone's horizontal acceleration from ``stamp_ns`` to the next step."""
        ax, ay = (float(v) for v in acceleration_xy[:2])
        self._accelerations.append((stamp_ns, ax, ay))

    def newest_due(self, stamp_ns: int) -> PayloadEstimate | None:
        """Return the newest estimate stamped ≤ ``stamp_ns`` − d."""
        cutoff = stamp_ns - self.delay_ns
        for estimate in reversed(self._estimates):
            if estimate.stamp_ns <= cutoff:
                return estimate
        return None

    def at(self, stamp_ns: int) -> tuple[str, np.ndarray, float]:
        """Return (status, [[r_x, r_y], [ṙ_x, ṙ_y]] at ``stamp_ns``, age of the estimate [s])."""
        estimate = self.newest_due(stamp_ns)
        if estimate is None:
            return STALE, np.zeros((2, 2)), math.inf
        if estimate is not self._used:
            self._take(estimate)
        self._advance_to(stamp_ns)
        age = (stamp_ns - estimate.stamp_ns) * 1e-9
        if self._verdict != FRESH:
            return self._verdict, self._state.copy(), age
        stale = stamp_ns - self._last_accepted[1] > self.timeout_ns + self.delay_ns
        return (STALE if stale else FRESH), self._state.copy(), age

    def _take(self, estimate: PayloadEstimate) -> None:
        """Start the prediction from ``estimate`` and judge it (taut, accepted, rejected)."""
        if self._last_accepted is None or estimate.accepted > self._last_accepted[0]:
            self._last_accepted = (estimate.accepted, estimate.stamp_ns)
        if not estimate.taut or estimate.accepted == 0:
            self._verdict = STALE
        elif self._used is not None and estimate.rejected > self._used.rejected:
            self._verdict = REJECTED  # the newest payload update failed the gate
        elif self._used is not None and estimate.accepted > self._used.accepted:
            self._verdict = FRESH
        elif self._used is None:
            self._verdict = FRESH
        self._used = estimate
        self._state = np.array([estimate.offset, estimate.rate], dtype=float)
        self._time_ns = estimate.stamp_ns
        # the wind's force on the payload drives r like −a_d does: r̈ = … − a_d + F_p / m
        self._payload_acceleration = tuple(f / self.payload_mass for f in estimate.payload_force)

    @property
    def used(self) -> PayloadEstimate | None:
        """The estimate the offsets are carried from (None before the first)."""
        return self._used

    def _advance_to(self, stamp_ns: int) -> None:
        """Carry the state from ``_time_ns`` to ``stamp_ns``, a control period at a time.

        Over each period the drone's acceleration is the one recorded at its start (or the last
        before it). On Python floats: a restart carries about a hundred periods, where numpy's
        per-call cost on 2×2 arrays would be most of the controller's time.
        """
        step_ns = int(round(self.dt * 1e9))
        if self._time_ns + step_ns > stamp_ns:
            return
        window = []
        for entry in reversed(self._accelerations):
            window.append(entry)
            if entry[0] <= self._time_ns:
                break
        window.reverse()
        p00, p01, p10, p11, g0, g1 = self._step_coefficients
        wind_x, wind_y = self._payload_acceleration
        (rx, ry), (vx, vy) = self._state.tolist()
        j, time_ns = 0, self._time_ns
        while time_ns + step_ns <= stamp_ns:
            while j + 1 < len(window) and window[j + 1][0] <= time_ns:
                j += 1
            ax, ay = window[j][1:] if window else (0.0, 0.0)
            ax, ay = ax - wind_x, ay - wind_y
            rx, vx = p00 * rx + p01 * vx + g0 * ax, p10 * rx + p11 * vx + g1 * ax
            ry, vy = p00 * ry + p01 * vy + g0 * ay, p10 * ry + p11 * vy + g1 * ay
            time_ns += step_ns
        self._state = np.array([[rx, ry], [vx, vy]])
        self._time_ns = time_ns
