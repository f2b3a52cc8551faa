"""How the EKF fared around a GNSS episode (RTK float, an outage) of an outdoor run.

Usage: python tools/gnss_episode.py RUN START END

RUN is a run's folder (or its bag), START and END the episode [s of sim time], as the run's
``plant.gnss_episodes`` gave it. For the stretches before, during and after the episode (5 s,
then the rest): the estimates' count, the drone's position error RMS against the truth, the mean
σ the EKF gave it, the share of NEES inside its 95 % bound, and the payload − drone error RMS;
then the last time after the episode that the drone's horizontal error exceeded 2 cm.
"""

from __future__ import annotations

import sys

import numpy as np

from slung_analysis.core.series import load_series
from slung_analysis.core.summary import NEES_BOUND_95, nees_values
from slung_bringup.core.bagio import find_bag


def main(run: str, start: float, end: float) -> None:
    """Print the table of the module docstring."""
    series = load_series(find_bag(run))
    est = series.estimates.within(series.t[0], series.t[-1])
    drone = est.x[:, :3] - series.truth_state(est.t)[:, :3]
    relative = est.relative - series.relative_truth(est.t)
    nees = nees_values(est, series)
    stretches = {
        "before": (min(2.0, start), start),
        "episode": (start, end),
        "5 s after": (end, end + 5.0),
        "later": (end + 5.0, series.t[-1]),
    }
    print(
        "stretch    estimates  drone RMS x/y/z [cm]  EKF σ_x [cm]  NEES in  payload−drone x/y [cm]"
    )
    for name, (low, high) in stretches.items():
        chosen = (est.t >= low) & (est.t < high)
        if not chosen.any():
            continue
        rms = 100.0 * np.sqrt(np.mean(drone[chosen] ** 2, axis=0))
        rel = 100.0 * np.sqrt(np.mean(relative[chosen, :2] ** 2, axis=0))
        sigma = 100.0 * np.mean(np.sqrt(est.P[chosen, 0, 0]))
        inside = 100.0 * np.mean(nees[chosen] <= NEES_BOUND_95)
        print(
            f"{name:10s} {chosen.sum():9d}  {rms[0]:5.2f} {rms[1]:5.2f} {rms[2]:5.2f}"
            f"          {sigma:5.2f}         {inside:4.0f} %   {rel[0]:5.2f} {rel[1]:5.2f}"
        )
    horizontal = np.hypot(drone[:, 0], drone[:, 1])
    late = est.t[(est.t >= end) & (horizontal > 0.02)]
    print(
        "after the episode the drone's horizontal error "
        + (f"last exceeded 2 cm at t = {late.max():.2f} s" if len(late) else "never exceeded 2 cm")
    )


if __name__ == "__main__":
    main(sys.argv[1], float(sys.argv[2]), float(sys.argv[3]))
