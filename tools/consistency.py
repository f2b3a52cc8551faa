#!/usr/bin/env python3
"""Where a run's EKF is over- or under-confident: per state and per time window.

Replays each bag through the estimator with the parameters it recorded (``slung replay``'s front
end) and prints, per window of sim time, the share of NEES inside its 95 % bound and each of the
ten states' mean e²/P (1: σ matches the error; below 1: conservative; above: overconfident), and
the payload x error's RMS beside its mean σ; then, over all the bags given, the share of every
estimate's NEES inside the bound (pooled), how many runs are inside 93-97 %, and the largest
payload x RMS. ``--set ekf.NAME=VALUE`` replays them with other ekf parameters, as ``slung
replay`` does.

Usage: ``source tools/env.sh && python tools/consistency.py BAG [BAG ...] [--window 5]
[--set ekf.NAME=VALUE ...]``
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np
import yaml

from slung_analysis.core.summary import nees_inside_pct, nees_values
from slung_experiments.tune_ekf import estimates_with, load_run

STATES = ("x", "y", "z", "px", "py", "vx", "vy", "vz", "pvx", "pvy")


def report(bag: pathlib.Path, window: float, overrides: dict) -> dict:
    """Print one bag's consistency per window; return the whole run's NEES share and x error."""
    run = load_run(bag, overrides)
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
    whole = est.within(series.t[0], series.t[-1])
    x_error = whole.relative[:, 0] - series.relative_truth(whole.t)[:, 0]
    result = {
        "share": nees_inside_pct(nees_values(whole, series)),
        "estimates": len(whole),
        "x_rms": float(np.sqrt(np.mean(x_error**2))),
    }
    print(
        f"  whole run: NEES inside {result['share']:.1f} %, payload x RMS "
        f"{result['x_rms'] * 100:.2f} cm"
    )
    return result


def ekf_overrides(sets: list[str]) -> dict:
    """Return ``ekf.NAME=VALUE`` settings as {NAME: value} (values read as YAML)."""
    overrides = {}
    for item in sets:
        name, _, value = item.partition("=")
        if not name.startswith("ekf.") or not value:
            raise SystemExit(f"consistency.py: --set takes ekf.NAME=VALUE, got {item!r}")
        overrides[name.removeprefix("ekf.")] = yaml.safe_load(value)
    return overrides


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bags", nargs="+")
    parser.add_argument("--window", type=float, default=5.0, help="seconds of sim time")
    parser.add_argument("--set", action="append", default=[], metavar="ekf.NAME=VALUE")
    args = parser.parse_args()
    overrides = ekf_overrides(args.set)
    runs = [report(pathlib.Path(name), args.window, overrides) for name in args.bags]
    inside = sum(r["share"] * r["estimates"] for r in runs) / 100.0
    total = sum(r["estimates"] for r in runs)
    within = sum(93.0 <= r["share"] <= 97.0 for r in runs)
    worst = max(r["x_rms"] for r in runs)
    print(
        f"pooled over {len(runs)} run(s): NEES inside {100.0 * inside / max(total, 1):.1f} %, "
        f"runs inside 93-97 %: {within} / {len(runs)}, largest payload x RMS {worst * 100:.2f} cm"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
