"""The payload's reference for the LQI: swing-limited moves and the flat outputs, ROS-free.

A setpoint step becomes a planned move of the payload (rest to rest, its horizontal
acceleration under g tan θ_max: the cable's angle follows the payload's acceleration, tan θ = a/g)
and the states of the linear model that fly it (the differential flatness of the slung load,
Sreenath, Lee and Kumar 2013, in the linear form of ``lqi``).
"""

from __future__ import annotations

from dataclasses import dataclass
import heapq
import math

import numpy as np

from .hover import AxisModel


def _ramp(s: np.ndarray) -> np.ndarray:
    """0 → 1 with zero first to third derivatives at both ends (35s⁴ − 84s⁵ + 70s⁶ − 20s⁷)."""
    s = np.clip(s, 0.0, 1.0)
    return s**4 * (35.0 - 84.0 * s + 70.0 * s**2 - 20.0 * s**3)


def _acceleration_profile(t: np.ndarray, ramp: float, hold: float) -> np.ndarray:
    """Return the unit bang-coast-bang with smooth edges.

    Up over ``ramp``, +1 for ``hold``, to −1 over 2 ``ramp``, −1 for ``hold``, to 0 over ``ramp``.
    """
    down = ramp + hold
    up = down + 2.0 * ramp + hold
    return _ramp(t / ramp) - 2.0 * _ramp((t - down) / (2.0 * ramp)) + _ramp((t - up) / ramp)


def _integral(values: np.ndarray, dt: float) -> np.ndarray:
    """Return the running trapezoidal integral of samples ``dt`` apart, from 0."""
    return np.concatenate([[0.0], np.cumsum(0.5 * dt * (values[1:] + values[:-1]))])


class SwingLimitedMove:
    """A rest-to-rest payload move of ``distance`` along a unit ``direction``, sampled every dt.

    The payload's acceleration is at most ``max_acceleration`` (= g tan θ_max) and changes over
    ``ramp`` s; the coast at full acceleration is as long as the distance needs (none, and a
    lower peak, for a short move). The time it takes tends to the bound 2 √(d / (g tan θ)) as
    ``ramp`` → 0.
    """

    def __init__(self, distance: float, max_acceleration: float, ramp: float, dt: float) -> None:
        self.dt = dt
        peak, hold = max_acceleration, self._hold_for(distance, max_acceleration, ramp, dt)
        if hold is None:  # shorter than the two ramps alone: a lower peak
            hold = 0.0
            peak = max_acceleration * distance / self._distance(1.0, ramp, 0.0, dt)
        n = int(math.ceil((4.0 * ramp + 2.0 * hold) / dt)) + 1
        t = np.arange(n) * dt
        self.acceleration = peak * _acceleration_profile(t, ramp, hold)
        self.velocity = _integral(self.acceleration, dt)
        self.position = _integral(self.velocity, dt)
        scale = distance / self.position[-1]  # the grid's quadrature error, taken out
        self.acceleration, self.velocity, self.position = (
            self.acceleration * scale,
            self.velocity * scale,
            self.position * scale,
        )
        self.duration = float(t[-1])

    @staticmethod
    def _distance(peak: float, ramp: float, hold: float, dt: float) -> float:
        t = np.arange(int(math.ceil((4.0 * ramp + 2.0 * hold) / dt)) + 1) * dt
        return float(_integral(_integral(peak * _acceleration_profile(t, ramp, hold), dt), dt)[-1])

    @classmethod
    def _hold_for(cls, distance: float, peak: float, ramp: float, dt: float) -> float | None:
        """Return the coast that covers ``distance`` (bisection), None if even none is too long."""
        if cls._distance(peak, ramp, 0.0, dt) >= distance:
            return None
        low, high = 0.0, 1.0
        while cls._distance(peak, ramp, high, dt) < distance:
            high *= 2.0
        for _ in range(40):
            mid = 0.5 * (low + high)
            short = cls._distance(peak, ramp, mid, dt) < distance
            low, high = (mid, high) if short else (low, mid)
        return high


@dataclass
class ReferenceState:
    """One axis of the reference: payload position, drone position/velocity, swing, tilt, F."""

    payload: float = 0.0
    drone: float = 0.0
    velocity: float = 0.0
    swing: float = 0.0
    swing_rate: float = 0.0
    tilt: float = 0.0
    tilt_rate: float = 0.0
    force: float = 0.0


#: The fields of a ``ReferenceState``, in order: the columns of a move's table.
FIELDS = ("payload", "drone", "velocity", "swing", "swing_rate", "tilt", "tilt_rate", "force")


class FlatReference:
    """The moves' payload paths → every state of the linear model (flat outputs), per axis.

    From the payload's path x_p(t): r = −(L/g)(a_p + (b/m) ṙ) (payload equation), x_d = x_p − r,
    θ = (M v̇_d − m g r/L − b ṙ)/T (drone equation), F = (I θ̈ + k_p θ + k_d θ̇)/(l/2).
    Derivatives are taken on the dt grid of the moves. Each move is a table, (steps, axis,
    ``FIELDS``) along its direction; the model being linear, the moves superpose, so each table
    is added once into a timeline of the reference's steps ahead, and a control step reads one
    row of it, however many moves run (a survey's 50 Hz setpoints keep about a hundred running).
    A finished move's end joins ``base``.
    """

    def __init__(self, models: tuple[AxisModel, AxisModel], dt: float) -> None:
        self.models = models  # x, y
        self.dt = dt
        self.base = np.zeros(2)  # where the payload rests once the moves have finished
        self._timeline = np.zeros((0, 2, len(FIELDS)))  # the running moves' sum, step by step
        self._origin = 0  # the step of the timeline's first row
        self._ends: list[tuple[int, float, float]] = []  # (step it ends, its end x, y): a heap

    @property
    def target(self) -> np.ndarray:
        """Return where the payload comes to rest once every move added has finished."""
        ends = np.array([[x, y] for _, x, y in self._ends]).reshape(-1, 2)
        return self.base + ends.sum(axis=0)

    def add(self, start: float, target, max_acceleration: float, ramp: float) -> None:
        """Plan a move of the payload from ``target`` so far to ``target``, from ``start`` [s].

        A move added while others run is superposed on them (the model is linear).
        """
        delta = np.asarray(target, dtype=float) - self.target
        distance = float(np.hypot(*delta))
        if distance < 1e-9:
            return
        move = SwingLimitedMove(distance, max_acceleration, ramp, self.dt)
        direction = delta / distance
        table = np.stack(
            [d * self._profiles(model, move) for d, model in zip(direction, self.models)], axis=1
        )
        first = int(round(start / self.dt))
        if not self._ends:  # nothing runs: the timeline ahead is empty, start it here
            self._timeline, self._origin = self._timeline[:0], first
        self._reach(first + len(table))
        offset = first - self._origin
        self._timeline[offset : offset + len(table)] += table
        end = first + len(table)  # from this step on the move has finished
        heapq.heappush(self._ends, (end, float(table[-1, 0, 0]), float(table[-1, 1, 0])))

    def _reach(self, step: int) -> None:
        """Grow the timeline to hold the steps before ``step`` (doubling: amortized)."""
        needed = step - self._origin
        if needed > len(self._timeline):
            grown = np.zeros((max(needed, 2 * len(self._timeline)), 2, len(FIELDS)))
            grown[: len(self._timeline)] = self._timeline
            self._timeline = grown

    def _profiles(self, c: AxisModel, move: SwingLimitedMove) -> np.ndarray:
        """Return the (steps, ``FIELDS``) profiles of a unit move along one axis."""
        dt = self.dt
        M, m, L, b, g = c.drone_mass, c.payload_mass, c.cable_length, c.damping, c.gravity
        a = move.acceleration
        jerk = np.gradient(a, dt)
        swing = -(L / g) * a + (L / g) ** 2 * (b / m) * jerk
        swing_rate = np.gradient(swing, dt)
        drone = move.position - swing
        velocity = move.velocity - swing_rate
        drone_acc = np.gradient(velocity, dt)
        tilt = (M * drone_acc - m * g * swing / L - b * swing_rate) / ((M + m) * g)
        tilt_rate = np.gradient(tilt, dt)
        tilt_acc = np.gradient(tilt_rate, dt)
        force = (c.inertia * tilt_acc + c.att_kp * tilt + c.att_kd * tilt_rate) / c.arm
        columns = (move.position, drone, velocity, swing, swing_rate, tilt, tilt_rate, force)
        return np.stack(columns, axis=1)

    def at(self, t: float) -> tuple[ReferenceState, ReferenceState]:
        """Return the x and y reference at ``t`` [s]; finished moves are folded into ``base``."""
        step = int(round(t / self.dt))
        while self._ends and self._ends[0][0] <= step:
            _, x, y = heapq.heappop(self._ends)
            self.base = self.base + (x, y)
        self._forget_before(step)
        row = step - self._origin
        state = (
            self._timeline[row].copy()
            if 0 <= row < len(self._timeline)
            else np.zeros((2, len(FIELDS)))
        )
        state[:, 0] += self.base
        state[:, 1] += self.base
        return tuple(ReferenceState(*values) for values in state.tolist())

    def _forget_before(self, step: int) -> None:
        """Drop the timeline's rows before ``step`` now and then (the steps come in order)."""
        if step - self._origin > FORGET_AFTER_STEPS:
            cut = min(step - self._origin, len(self._timeline))
            self._timeline = self._timeline[cut:].copy()
            self._origin += cut


#: Rows of the timeline already passed that are kept before it is cut (one copy per so many).
FORGET_AFTER_STEPS = 4096
