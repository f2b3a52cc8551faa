"""Input shaping of setpoint steps (ZV, ZVD) against the payload's swing, ROS-free.

A shaper convolves the setpoint signal with impulses chosen so that the vibration each one excites
in a mode of frequency ω and damping ζ cancels the others' (Singer and Seering 1990). With the
damped period T_d = 2π / (ω √(1 − ζ²)) and K = exp(−ζπ / √(1 − ζ²)):

- ZV: amplitudes 1/(1+K), K/(1+K) at 0 and T_d/2;
- ZVD: 1/(1+K)², 2K/(1+K)², K²/(1+K)² at 0, T_d/2 and T_d (robust to a frequency error).

A piecewise-constant schedule shaped this way stays piecewise constant: each step becomes two
(ZV) or three (ZVD) smaller ones, so the trajectory node still publishes steps.

The swing's frequency lies between √(g/L) (the drone held still: the pendulum alone) and
√(g(M+m)/(ML)) (a free drone, the two bodies swinging about their centre of mass). Which one a
closed loop shows depends on how firmly it holds the drone at that frequency: the IO cascade's
soft position loop leaves the free one (``bench/swing_frequency.py``); the damping is the cable's
Rayleigh term b on the relative velocity.
"""

from __future__ import annotations

import math

from .trajectory import StepTrajectory, Waypoint

SHAPERS = ("none", "zv", "zvd")
SWING_MODELS = ("held", "free")


def swing_mode(
    cable_length: float,
    drone_mass: float,
    payload_mass: float,
    damping: float,
    gravity: float,
    drone: str,
) -> tuple[float, float]:
    """Return the swing's natural frequency ω [rad/s] and damping ratio ζ.

    ``drone``: ``held`` (ω = √(g/L)) or ``free`` (ω = √(g(M+m)/(ML))); ζ = b / (2 m ω) for the
    held pendulum, b (M+m) / (2 M m ω) for the free pair (b acts on the relative velocity).
    """
    if drone not in SWING_MODELS:
        raise ValueError(f"parameter 'shaper_model' must be one of {SWING_MODELS}, got '{drone}'")
    if drone == "held":
        omega = math.sqrt(gravity / cable_length)
        zeta = damping / (2.0 * payload_mass * omega)
    else:
        ratio = (drone_mass + payload_mass) / drone_mass
        omega = math.sqrt(gravity * ratio / cable_length)
        zeta = damping * ratio / (2.0 * payload_mass * omega)
    return omega, zeta


def impulses(shaper: str, omega: float, zeta: float) -> list[tuple[float, float]]:
    """Return the shaper's (time [s], amplitude) impulses; they sum to 1."""
    if shaper not in SHAPERS:
        raise ValueError(f"parameter 'shaper' must be one of {SHAPERS}, got '{shaper}'")
    if not (omega > 0.0 and 0.0 <= zeta < 1.0):
        raise ValueError(f"a shaper needs ω > 0 and 0 <= ζ < 1, got ω={omega}, ζ={zeta}")
    if shaper == "none":
        return [(0.0, 1.0)]
    root = math.sqrt(1.0 - zeta * zeta)
    half_period = math.pi / (omega * root)
    k = math.exp(-zeta * math.pi / root)
    if shaper == "zv":
        return [(0.0, 1.0 / (1.0 + k)), (half_period, k / (1.0 + k))]
    norm = (1.0 + k) ** 2
    return [(0.0, 1.0 / norm), (half_period, 2.0 * k / norm), (2.0 * half_period, k * k / norm)]


def shaped(trajectory: StepTrajectory, pulses: list[tuple[float, float]]) -> StepTrajectory:
    """Return ``trajectory`` convolved with ``pulses``: s(t) = Σ A_i u(t − t_i).

    Before a pulse's time the schedule holds its first setpoint, so the start is unchanged.
    """
    if len(pulses) == 1:
        return trajectory
    first = trajectory.waypoints[0]
    times = sorted({w.time + t for w in trajectory.waypoints for t, _ in pulses})
    out = []
    for t in times:
        values = [0.0, 0.0, 0.0, 0.0]
        for delay, amplitude in pulses:
            since = t - delay + 1e-9  # a time this pulse's copy of a waypoint starts at, exactly
            w = trajectory.at(since) if since >= 0.0 else first
            for i, v in enumerate((w.x, w.y, w.z, w.yaw)):
                values[i] += amplitude * v
        out.append(Waypoint(t, *values))
    return StepTrajectory(out)
