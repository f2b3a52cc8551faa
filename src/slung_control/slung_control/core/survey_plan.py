"""The lawnmower a GPR survey flies over an area, as a setpoint schedule, ROS-free.

A survey scenario stores the plan (``SurveySpec``: area, heading, spacing, speed, antenna
height, lead-in, turns, acceleration limit), never its setpoints; ``plan_survey`` expands it,
deterministically, wherever the schedule is needed (the scenario's loading, the trace tools).

Lines run along ``heading`` across the area (a polygon in map), ``spacing`` apart, flown in
alternate directions. Each line is extended by a straight ``lead_in`` before it and a lead-out
after it, and consecutive lines are joined by a turn at the end reaching farther (the other
extended to it): two quarter circles of radius ``turn_radius`` (at most, and by default,
spacing / 2: then a half circle) with a straight across the lines between them. Along that path
the speed is at most ``speed`` on the lines and √(a r) in the turns (r the turn radius, a the
lateral acceleration ``max_acceleration``), and it
changes at most at a (forward and backward passes over the path's samples, as a trapezoidal
velocity planner does), from rest at the first lead-in to rest at the end. A lead-in too short
to reach ``speed`` from the turn's speed at a is lengthened to (v² − v_turn²) / (2 a), so every
line is flown at constant speed. The cable's angle follows the acceleration, tan θ = a / g:
0.5 m/s² keeps it under 3°.

The schedule holds the start for ``settle`` seconds, then gives a setpoint every 1/``rate`` s;
its z is the antenna's height above the ground (the controller's ``height_reference: ground``).
Each line's time on it (from its first to its last setpoint on it) is recorded with its number.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

PATH_STEP = 0.002  # m between the path's samples


@dataclass(frozen=True)
class SurveySpec:
    """What the survey flies (lengths in m, map)."""

    area: tuple[tuple[float, float], ...]  # polygon vertices
    spacing: float = 1.0
    turn_radius: float | None = None  # m, of the turns' quarter circles; None: spacing / 2
    speed: float = 1.0  # m/s on the lines
    antenna_height: float = 0.5  # the box's bottom above the ground
    lead_in: float = 1.0
    max_acceleration: float = 0.5  # m/s²
    heading: float = 0.0  # deg, the lines' direction from map x (counter-clockwise)
    rate: float = 50.0  # setpoints per second
    settle: float = 3.0  # s held at the start

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first value out of range."""
        if len(self.area) < 3:
            raise ValueError("the area needs at least 3 vertices")
        for name in ("spacing", "speed", "antenna_height", "max_acceleration", "rate"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"'{name}' must be > 0, got {value}")
        if not (self.lead_in >= 0.0 and self.settle >= 0.0):
            raise ValueError("'lead_in' and 'settle' must be >= 0")
        if self.turn_radius is not None and not 0.0 < self.turn_radius <= 0.5 * self.spacing:
            raise ValueError(
                f"'turn_radius' must be in (0, spacing / 2 = {0.5 * self.spacing}], "
                f"got {self.turn_radius}"
            )

    @property
    def radius(self) -> float:
        """Return the turns' radius [m]."""
        return 0.5 * self.spacing if self.turn_radius is None else self.turn_radius


@dataclass(frozen=True)
class SurveyPlan:
    """The schedule: waypoints (t, x, y, z), each line's (t_on, t_off, number), and the path."""

    waypoints: np.ndarray  # (K, 4)
    lines: np.ndarray  # (n, 3)
    segments: tuple[tuple[tuple[float, float], tuple[float, float]], ...]  # each line's ends
    lead_in: float  # as flown (lengthened if too short)

    @property
    def duration(self) -> float:
        """Time of the last setpoint [s]."""
        return float(self.waypoints[-1, 0])

    @property
    def start(self) -> tuple[float, float]:
        """Where the survey starts (x, y) [m]."""
        return float(self.waypoints[0, 1]), float(self.waypoints[0, 2])


def survey_lines(spec: SurveySpec) -> list[tuple[np.ndarray, np.ndarray]]:
    """Return each line's (start, end) in map: the area's chords along the heading.

    The lines lie spacing/2 in from the area's extreme across the heading, then every spacing;
    on a polygon that is not convex a line spans its outermost crossings.
    """
    a = math.radians(spec.heading)
    along, across = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
    vertices = np.asarray(spec.area, dtype=float)
    u, v = vertices @ along, vertices @ across
    lines = []
    offset = v.min() + 0.5 * spec.spacing
    while offset <= v.max() - 0.5 * spec.spacing + 1e-9 or not lines:
        crossings = _chord(u, v, min(offset, v.max()))
        if crossings is not None:
            low, high = crossings
            ends = [low * along + offset * across, high * along + offset * across]
            lines.append(tuple(ends) if len(lines) % 2 == 0 else tuple(reversed(ends)))
        offset += spec.spacing
    return lines


def _chord(u: np.ndarray, v: np.ndarray, level: float) -> tuple[float, float] | None:
    """Return the lowest and highest u where the polygon's edges cross v = level."""
    hits = []
    for i in range(len(u)):
        u0, v0, u1, v1 = u[i], v[i], u[(i + 1) % len(u)], v[(i + 1) % len(u)]
        if (v0 - level) * (v1 - level) <= 0.0 and v0 != v1:
            hits.append(u0 + (level - v0) / (v1 - v0) * (u1 - u0))
    return (min(hits), max(hits)) if len(hits) >= 2 and max(hits) > min(hits) else None


def plan_survey(spec: SurveySpec) -> SurveyPlan:
    """Return the schedule of ``spec`` (module docstring)."""
    spec.validate()
    lines = survey_lines(spec)
    turn_speed = min(spec.speed, math.sqrt(spec.max_acceleration * spec.radius))
    lead = max(spec.lead_in, (spec.speed**2 - turn_speed**2) / (2.0 * spec.max_acceleration))
    points, caps, numbers = _path(lines, lead, spec.speed, turn_speed, spec.radius)
    step = np.linalg.norm(np.diff(points, axis=0), axis=1)
    speed = _speed_profile(caps, step, spec.max_acceleration)
    mean = 0.5 * (speed[1:] + speed[:-1])
    dt = np.divide(step, mean, out=np.zeros_like(step), where=mean > 0)
    times = spec.settle + np.concatenate([[0.0], np.cumsum(dt)])
    ticks = np.arange(0.0, times[-1] + 1.0 / spec.rate, 1.0 / spec.rate)
    xy = _positions_at(ticks, times, points, speed, step)
    waypoints = np.column_stack([ticks, xy, np.full(len(ticks), spec.antenna_height)])
    moved = np.concatenate([[True], np.any(np.diff(waypoints[:, 1:3], axis=0) != 0.0, axis=1)])
    waypoints = waypoints[moved]  # a setpoint holds until the next: repeats are left out
    sample = np.clip(np.searchsorted(times, ticks, side="right") - 1, 0, len(times) - 1)
    on = np.where(ticks >= spec.settle, numbers[sample], -1)
    records = []
    for n in range(len(lines)):
        flown = ticks[on == n]
        if flown.size:
            records.append((float(flown[0]), float(flown[-1]), float(n)))
    segments = tuple((tuple(a.tolist()), tuple(b.tolist())) for a, b in lines)
    return SurveyPlan(waypoints, np.array(records), segments, lead)


def _path(lines, lead: float, speed: float, turn_speed: float, radius: float):
    """Return the path's samples (N, 2), their speed caps (N,) and line numbers (−1: off)."""
    pieces: list[tuple[np.ndarray, float, int]] = []
    for k, (a, b) in enumerate(lines):
        u = (b - a) / np.linalg.norm(b - a)
        start, end = a - lead * u, b + lead * u
        if k > 0:  # the turn, at the farther of the two ends along the last line
            out = pieces[-1][0][-1]
            back = -u  # the last line's direction
            reach = max(out @ back, start @ back)
            p, q = out + (reach - out @ back) * back, start + (reach - start @ back) * back
            pieces.append((_straight(out, p), turn_speed, -1))
            pieces.append((_turn(p, q, back, radius), turn_speed, -1))
            pieces.append((_straight(q, start), turn_speed, -1))
        pieces.append((_straight(start, a), speed, -1))
        pieces.append((_straight(a, b), speed, k))
        pieces.append((_straight(b, end), speed, -1))
    points = np.vstack([p for p, _, _ in pieces])
    caps = np.concatenate([np.full(len(p), cap) for p, cap, _ in pieces])
    numbers = np.concatenate([np.full(len(p), n) for p, _, n in pieces])
    keep = np.concatenate([[True], np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-12])
    points, caps, numbers = points[keep], caps[keep], numbers[keep]
    caps[0] = caps[-1] = 0.0  # from rest, to rest
    return points, caps, numbers


def _straight(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    n = max(2, int(math.ceil(np.linalg.norm(b - a) / PATH_STEP)) + 1)
    return a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)


def _turn(p: np.ndarray, q: np.ndarray, outward: np.ndarray, radius: float) -> np.ndarray:
    """Return the turn from ``p`` to ``q`` (across the lines) that bulges along ``outward``.

    A quarter circle of ``radius`` out of p, a straight across, a quarter circle into q; at
    radius |q − p| / 2 the straight vanishes: a half circle.
    """
    width = float(np.linalg.norm(q - p))
    w = (q - p) / width
    n = max(3, int(math.ceil(0.5 * math.pi * radius / PATH_STEP)) + 1)
    phi = np.linspace(0.0, 0.5 * math.pi, n)[:, None]
    first = p + radius * (1.0 - np.cos(phi)) * w + radius * np.sin(phi) * outward
    last = q - radius * (1.0 - np.cos(phi[::-1])) * w + radius * np.sin(phi[::-1]) * outward
    across = _straight(first[-1], last[0]) if width - 2.0 * radius > 1e-9 else first[-1:]
    return np.vstack([first, across[1:], last[1:]])


def _positions_at(ticks, times, points, speed, step) -> np.ndarray:
    """Return the path's positions at ``ticks``: constant acceleration along each sample step.

    Between samples i and i + 1 the speed goes from v_i to v_{i+1} at a = (v_{i+1}² − v_i²) /
    (2 ds): s(τ) = v_i τ + a τ² / 2 (linear in time would hold the speed per step).
    """
    i = np.clip(np.searchsorted(times, ticks, side="right") - 1, 0, len(step) - 1)
    tau = np.clip(ticks - times[i], 0.0, None)
    v0, v1 = speed[i], speed[i + 1]
    acceleration = (v1**2 - v0**2) / (2.0 * step[i])
    along = np.clip((v0 * tau + 0.5 * acceleration * tau**2) / step[i], 0.0, 1.0)
    return points[i] + along[:, None] * (points[i + 1] - points[i])


def _speed_profile(caps: np.ndarray, steps: np.ndarray, acceleration: float) -> np.ndarray:
    """Return the fastest speeds under ``caps`` whose changes stay within ``acceleration``.

    v² may grow by at most 2 a ds from one sample to the next, forwards and backwards.
    """
    v = caps.astype(float).copy()
    for i in range(1, len(v)):
        v[i] = min(v[i], math.sqrt(v[i - 1] ** 2 + 2.0 * acceleration * steps[i - 1]))
    for i in range(len(v) - 2, -1, -1):
        v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2.0 * acceleration * steps[i]))
    return v
