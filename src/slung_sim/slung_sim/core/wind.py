"""Wind gusts on drone and payload (thesis §6.3's outdoor disturbances, future work), ROS-free.

Turbulence per map axis follows the Dryden longitudinal spectrum (MIL-F-8785C), whose shaping
filter H(s) = σ √(2 L/(π V)) / (1 + (L/V) s) is a first-order Gauss-Markov process with time
constant L/V; it is discretized exactly, w[k+1] = a w[k] + σ √(1 − a²) n[k], a = exp(−V dt / L),
so the stationary standard deviation is σ at any step size. V is a reference airspeed (a hovering
drone has none of its own, so the frozen-turbulence speed is a parameter). The air velocity is
``mean + turbulence``; with r = w − v the air velocity relative to a body, the force on it is

    F = c r + ½ ρ C_d A |r| r,

linear drag c (a rotorcraft's rotor drag is linear in its airspeed) plus bluff-body pressure drag
of drag area C_d A (thesis eq. 4.33, the law the thesis sized its W with; the payload box: its
drag grows with the square of the airspeed).
Seeded; one gust realization is shared by every vehicle of a batch (common random numbers).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np


@dataclass(frozen=True)
class WindConfig:
    """Mean wind, Dryden turbulence and drag coefficients; all zero is calm air."""

    mean: tuple[float, float, float] = (0.0, 0.0, 0.0)  # mean wind in map [m/s]
    sigma_horizontal: float = 0.0  # σ of the x, y turbulence [m/s]
    sigma_vertical: float = 0.0  # σ of the z turbulence [m/s]
    length_scale: float = 5.0  # Dryden scale length L [m]
    airspeed: float = 2.0  # frozen-turbulence reference speed V [m/s]
    drone_drag: float = 0.0  # c of the drone [N s/m]
    payload_drag: float = 0.0  # c of the payload [N s/m]
    seed: int = 0
    drone_drag_area: float = 0.0  # C_d A of the drone [m²]
    payload_drag_area: float = 0.0  # C_d A of the payload [m²]
    air_density: float = 1.225  # ρ [kg/m³] (ISA sea level)

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first out-of-range parameter."""
        for name in (
            "sigma_horizontal",
            "sigma_vertical",
            "drone_drag",
            "payload_drag",
            "drone_drag_area",
            "payload_drag_area",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(
                    f"parameter 'wind_{name}' must be a finite number >= 0, got {value!r}"
                )
        for name in ("length_scale", "airspeed", "air_density"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(
                    f"parameter 'wind_{name}' must be a finite number > 0, got {value!r}"
                )
        if len(self.mean) != 3 or not all(math.isfinite(v) for v in self.mean):
            raise ValueError(f"parameter 'wind_mean' must be 3 finite numbers, got {self.mean!r}")

    @property
    def active(self) -> bool:
        """Whether any force can arise."""
        return any(
            v > 0.0
            for v in (
                self.drone_drag,
                self.payload_drag,
                self.drone_drag_area,
                self.payload_drag_area,
            )
        )


class DrydenWind:
    """Air velocity over time and the drag forces it puts on drone and payload."""

    def __init__(self, config: WindConfig, dt: float):
        config.validate()
        self.config = config
        self.decay = math.exp(-config.airspeed * dt / config.length_scale)
        self.sigma = np.array(
            [config.sigma_horizontal, config.sigma_horizontal, config.sigma_vertical]
        )
        self.rng = np.random.default_rng(config.seed)
        self.turbulence = self.sigma * self.rng.standard_normal(
            3
        )  # start in the stationary distribution
        self.mean = np.asarray(config.mean, dtype=float)

    @property
    def air_velocity(self) -> np.ndarray:
        """Current wind vector in map [m/s]."""
        return self.mean + self.turbulence

    def advance(self) -> None:
        """One step of the exactly discretized shaping filters."""
        self.turbulence = self.decay * self.turbulence + self.sigma * math.sqrt(
            1.0 - self.decay**2
        ) * self.rng.standard_normal(3)

    def forces(
        self, drone_velocity: np.ndarray, payload_velocity: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Drag on drone and payload [N] for their velocities ((3,) or (3, N))."""
        w = self.air_velocity if np.ndim(drone_velocity) == 1 else self.air_velocity[:, None]
        c = self.config
        return (
            drag(w - drone_velocity, c.drone_drag, c.drone_drag_area, c.air_density),
            drag(w - payload_velocity, c.payload_drag, c.payload_drag_area, c.air_density),
        )


def drag(relative: np.ndarray, linear: float, area: float, density: float) -> np.ndarray:
    """F = c r + ½ ρ C_d A |r| r for relative air velocities ``r`` ((3,) or (3, N))."""
    sqrt = math.sqrt if np.ndim(relative) == 1 else np.sqrt
    rows = relative.tolist() if np.ndim(relative) == 1 else relative
    return np.array(drag_components(*rows, linear, area, density, sqrt))


def drag_components(rx, ry, rz, linear, area, density, sqrt):
    """``drag`` of one relative air velocity (rx, ry, rz), on scalars or (N,) rows; compiles."""
    if not area > 0.0:
        return linear * rx, linear * ry, linear * rz
    k = 0.5 * density * area * sqrt(rx * rx + ry * ry + rz * rz)
    return linear * rx + k * rx, linear * ry + k * ry, linear * rz + k * rz
