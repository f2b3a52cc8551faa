#!/usr/bin/env python3
"""Where a run's EKF is over- or under-confident: per state and per time window.

Replays each bag through the estimator with the parameters it recorded (``slung replay``'s front
end) and prints, per window of sim time, the share of NEES inside its 95 % bound and each of the
ten states' mean e²/P (1: σ matches the error; below 1: conservative; above: overconfident), and
the payload x error's RMS beside its mean σ.

Usage: ``source tools/env.sh && python tools/consistency.py BAG [BAG ...] [--window 5]``
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

from slung_bringup.core.summary import nees_inside_pct, nees_values
from slung_bringup.tune_ekf import estimates_with, load_run

STATES = ("x", "y", "z", "px", "py", "vx", "vy", "vz", "pvx", "pvy")


def report(bag: pathlib.Path, window: float) -> None:
    """Print one bag's consistency per window."""
    run = load_run(bag)
    series = run.series
    est = estimates_with(run, run.ekf["input_noise"])
    print(f"{bag}: states {' '.join(STATES)} (p: payload)")
    start = series.t[0]
    while start < series.t[-1] - 1e-9:
        part = est.within(start, min(start + window, series.t[-1]))
        error = part.x - series.truth_state(part.t)[:, :10]
        ratio = np.mean(error**2 / np.diagonal(part.P, axis1=1, axis2=2), axis=0)
        nees = nees_values(part, series)
        relative = part.relative[:, 0] - series.relative_truth(part.t)[:, 0]
        sigma = np.sqrt(part.relative_covariance[:, 0, 0])
        print(
            f"  {start - series.t[0]:5.1f}-{start - series.t[0] + window:5.1f} s: NEES inside "
            f"{nees_inside_pct(nees):5.1f} %, e²/P {np.round(ratio, 2)}, payload x "
            f"RMS {1e3 * np.sqrt(np.mean(relative**2)):.2f} mm, mean σ {1e3 * sigma.mean():.2f} mm"
        )
        start += window


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bags", nargs="+")
    parser.add_argument("--window", type=float, default=5.0, help="seconds of sim time")
    args = parser.parse_args()
    for name in args.bags:
        report(pathlib.Path(name), args.window)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
