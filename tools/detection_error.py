#!/usr/bin/env python3
"""Where a bag's LiDAR detection error comes from: the VLP-16's rings, and the view's elevation.

For every valid ``slung/payload/detection`` of a recorded run, the error of the centroid against
the true payload − drone offset (both in ``base_link``, the truth turned with the true attitude)
is set beside the payload's beam elevation (the angle the VLP-16 sees it at). Per axis it prints
the RMS, the lag-one correlation of successive errors, and the share of the error's variance a
deterministic function of the *ring phase* explains (the elevation's place inside the 2° grid of
the rings, binned in twentieths: the quantization of the centroid along the ring direction) and
what the same bins explain with the phases shuffled (the chance level of 20 bin means), then
for base x what a quadratic in the elevation explains of the rest and the lag-one correlation
left after both, and the x error's mean and spread per 2° band of elevation (the box spans about
±6° of the beam fan's ±15°, so beyond ~9° its far part is outside the fan).

The x error less the table that ``slung tune-ekf --ring-quantization`` fitted (the outdoor
filter's) is printed too.

Usage: ``source tools/env.sh && python tools/detection_error.py BAG [BAG ...]``
"""

from __future__ import annotations

import math
import pathlib
import sys

import numpy as np

from slung_estimation.core.config import FITTED_RING_ERROR
from slung_estimation.core.quantization import RingQuantization, ring_coordinate
from slung_experiments.tune_ekf import load_run
from slung_model.frames import RING_SPACING_DEG as RING_DEG
from slung_model.rotations import rotation_matrix
from slung_ros.stamps import from_time_msg

BINS = 20


def errors(bag: pathlib.Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the beam elevation [deg], the centroid error in base_link [m] and its base x's model.

    Shapes (n,), (n, 3), (n,): the last is the base-x error the fitted ring table
    (``FITTED_RING_ERROR``) predicts at the true payload's place in the rings.
    """
    run = load_run(bag)
    series = run.series
    table = RingQuantization(tuple(FITTED_RING_ERROR))
    elevation, error, predicted = [], [], []
    for msgtype, m in run.messages:
        if msgtype != "slung_msgs/msg/PayloadDetection" or not m.valid:
            continue
        t = from_time_msg(m.header.stamp) * 1e-9
        if not series.t[0] <= t <= series.t[-1]:
            continue
        q = np.array([np.interp(t, series.t, series.quaternion[:, i]) for i in range(4)])
        truth = rotation_matrix(q / np.linalg.norm(q)).T @ series.relative_truth(np.array([t]))[0]
        coordinate, spacing = ring_coordinate(truth)
        elevation.append(coordinate * RING_DEG)
        predicted.append(spacing * float(table.error(coordinate)))
        error.append(np.array([m.centroid.x, m.centroid.y, m.centroid.z]) - truth)
    return np.array(elevation), np.array(error), np.array(predicted)


def lag_one(e: np.ndarray) -> float:
    """Return the correlation of successive values."""
    return float(np.corrcoef(e[:-1], e[1:])[0, 1])


def without_ring_phase(e: np.ndarray, elevation: np.ndarray) -> np.ndarray:
    """Return ``e`` less its mean in each bin of the ring phase."""
    bins = np.minimum((np.mod(elevation, RING_DEG) / RING_DEG * BINS).astype(int), BINS - 1)
    means = np.array([e[bins == b].mean() if np.any(bins == b) else 0.0 for b in range(BINS)])
    return e - means[bins]


def report(bag: pathlib.Path) -> None:
    """Print the decomposition of one bag's detection error."""
    elevation, error, predicted = errors(bag)
    span = f"{elevation.min():.1f}..{elevation.max():.1f}°"
    print(f"{bag}: {len(error)} detections, elevation {span}")
    shuffled = np.random.default_rng(0).permuted(np.tile(elevation, (200, 1)), axis=1)
    for axis, label in enumerate(("x", "y", "z")):
        e = error[:, axis]
        rest = without_ring_phase(e, elevation)
        chance = np.mean([1 - without_ring_phase(e, p).var() / e.var() for p in shuffled])
        print(
            f"  base {label}: RMS {1e3 * math.sqrt(np.mean(e**2)):.2f} mm, lag-one "
            f"{lag_one(e):.2f}; ring phase explains {1 - rest.var() / e.var():.2f} "
            f"(by chance, phases shuffled: {chance:.2f}), lag-one of the rest {lag_one(rest):.2f}"
        )
    left = error[:, 0] - predicted
    print(
        f"  base x less the fitted ring table (ekf FITTED_RING_ERROR): RMS "
        f"{1e3 * math.sqrt(np.mean(left**2)):.2f} mm, lag-one {lag_one(left):.2f}"
    )
    rest = without_ring_phase(error[:, 0], elevation)
    design = np.stack([np.ones_like(elevation), elevation, elevation**2], axis=1)
    left = rest - design @ np.linalg.lstsq(design, rest, rcond=None)[0]
    print(
        f"  base x after the ring phase: a quadratic in the elevation explains "
        f"{1 - left.var() / rest.var():.2f}, lag-one of what is left {lag_one(left):.2f}"
    )
    for low in range(int(np.floor(elevation.min() / 2.0)) * 2, int(elevation.max()) + 1, 2):
        band = (elevation >= low) & (elevation < low + 2)
        if band.any():
            e = error[band, 0]
            print(
                f"  elevation {low:+d}..{low + 2:+d}°: {band.sum():3d} detections, x error mean "
                f"{1e3 * e.mean():+6.2f} mm, std {1e3 * e.std():5.2f} mm"
            )


def main() -> int:
    for name in sys.argv[1:]:
        report(pathlib.Path(name))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
