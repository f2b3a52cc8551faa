#!/usr/bin/env python3
"""Benchmark (not a test): the swing a gust forces on a payload held still, whatever flies it.

A payload held where it is (no acceleration) under a horizontal force F_h and a vertical F_z
hangs at atan(|F_h| / (m g − F_z)) from the vertical: the cable must pull against the force,
and no controller changes that. This prints that angle for the robustness comparison's gusts
(``slung_experiments.compare.GUST``: zero-mean Dryden turbulence of σ 1 m/s horizontal and
0.5 m/s vertical, τ = L / V = 2.5 s, linear drag 0.2 N s/m on the payload), drawn by the plant's
own wind model (``slung_sim.core.wind.DrydenWind``) at the plant's step over the comparison's
20 s flight, for many draws: the largest over the flight and over its last 10 s (the hold).
And for a mean wind with pressure drag (the outdoor survey's, C_d A 0.0315 m² on the box):
hovering, and on a line flown at 1 m/s into the wind.

Usage: python bench/swing_floor.py [draws, default 200]
"""

from __future__ import annotations

import dataclasses
import math
import statistics
import sys

import numpy as np

from slung_experiments.compare import GUST
from slung_model.parameters import default
from slung_sim.core.wind import DrydenWind, drag

DRAWS = int(sys.argv[1]) if len(sys.argv) > 1 else 200
DT, FLIGHT, HOLD = 0.001, 20.0, 10.0
MASS, GRAVITY = float(default("payload_mass")), float(default("gravity"))


def lean(force: np.ndarray) -> np.ndarray:
    """Return the cable's angle from the vertical holding the payload against ``force`` (N, 3)."""
    return np.degrees(np.arctan2(np.hypot(force[:, 0], force[:, 1]), MASS * GRAVITY - force[:, 2]))


def gust_draw(seed: int) -> tuple[float, float]:
    """Return the largest forced swing over the flight and over the hold of one gust draw."""
    wind = DrydenWind(dataclasses.replace(GUST, seed=seed), DT)
    steps = int(round(FLIGHT / DT))
    forces = np.empty((steps, 3))
    still = np.zeros(3)
    for k in range(steps):
        forces[k] = wind.forces(still, still)[1]
        wind.advance()
    angles = lean(forces)
    return float(angles.max()), float(angles[-int(round(HOLD / DT)) :].max())


def mean_wind(speed: float, area: float = 0.0315) -> float:
    """Return the swing a steady wind of ``speed`` [m/s] asks of the payload (pressure drag)."""
    force = drag(np.array([speed, 0.0, 0.0]), 0.0, area, 1.225)
    return float(lean(force[None, :])[0])


def main() -> None:
    """Print the floors of the module docstring."""
    draws = [gust_draw(seed) for seed in range(DRAWS)]
    flights, holds = [d[0] for d in draws], [d[1] for d in draws]
    quartiles = statistics.quantiles
    print(f"compare's gusts, {DRAWS} draws, payload held still (linear drag 0.2 N s/m):")
    print(
        f"  largest over the 20 s flight: median {statistics.median(flights):.1f} deg, "
        f"quartiles {quartiles(flights)[0]:.1f}-{quartiles(flights)[2]:.1f}, "
        f"below 10 deg in {100 * np.mean(np.array(flights) < 10):.0f} % of draws"
    )
    print(
        f"  largest over the last 10 s (the hold): median {statistics.median(holds):.1f} deg, "
        f"below 10 deg in {100 * np.mean(np.array(holds) < 10):.0f} % of draws"
    )
    print("steady wind on the box (C_d A 0.0315 m^2), payload unaccelerated:")
    for label, speed in (("4 m/s, hovering", 4.0), ("4 m/s + 1 m/s flown into it", 5.0)):
        print(f"  {label}: {mean_wind(speed):.1f} deg")
    speed = 4.0 * math.sqrt(2.0) / 2.0
    along = math.hypot(speed + 1.0, speed)  # SW wind, a line flown west: 2.83 + 1 and 2.83
    print(f"  4 m/s from the SW, a line flown west at 1 m/s: {mean_wind(along):.1f} deg")


if __name__ == "__main__":
    main()
