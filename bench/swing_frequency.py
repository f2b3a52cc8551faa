"""The swing's period in the closed loop of each controller, against the two pendulum models.

The input shaper (``trajectory.shaper``) cancels one frequency. The swing's lies between
√(g/L) (the drone held still) and √(g(M+m)/(ML)) (a free drone); which one a closed loop shows
depends on how firmly its position loop holds the drone at that frequency. This flies
``thesis_step`` (20 s) through the ROS-free closed loop for each mode and measures the period of
the payload's x offset from the drone after the step (mean spacing of its upward zero crossings
from t = 9 s).

    python bench/swing_frequency.py
"""

from __future__ import annotations

import math

import numpy as np

from slung_bringup.core.scenario import load_scenario
from slung_control.core.shaper import swing_mode
from slung_experiments.tune import tuning_problem


def swing_period(mode: str, duration: float = 20.0, after: float = 9.0) -> float:
    """Return the mean period [s] of the payload's x offset after ``after`` s in ``mode``."""
    scenario = load_scenario("thesis_step", [f"controller.mode={mode}", f"duration={duration}"])
    record, _ = tuning_problem(scenario, mode).simulate(record_every=1)
    a = record.arrays()
    late = a["time"] > after
    offset = a["payload"][late, 0] - a["drone"][late, 0]
    offset -= offset.mean()
    t = a["time"][late]
    crossings = t[1:][(offset[1:] > 0) & (offset[:-1] <= 0)]
    return float(np.diff(crossings).mean()) if len(crossings) > 2 else math.nan


def main() -> None:
    """Print each mode's period beside the held and free pendulum's."""
    args = (1.0, 1.1, 0.175, 0.0073, 9.81)  # thesis_step: L, M, m, b, g
    held = 2.0 * math.pi / swing_mode(*args, drone="held")[0]
    free = 2.0 * math.pi / swing_mode(*args, drone="free")[0]
    print(f"pendulum periods: held {held:.3f} s, free {free:.3f} s")
    for mode in ("io", "fo", "smc"):
        print(f"{mode}: {swing_period(mode):.3f} s")


if __name__ == "__main__":
    main()
