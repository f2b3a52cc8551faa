#!/usr/bin/env python3
"""Benchmark (not a test): the floor under the payload LQI's nominal hold drift on the LiDAR.

The target it measures: the LQI fed the EKF's estimate holds the payload within 10 % of the same
LQI fed the payload's truth, on the compare's hold drift (the payload's largest distance from its
target over the last 10 s of a 20 s ``thesis_step``, the median of seeds 0-2). What an estimate
of the payload can know in the hold is bounded by what the LiDAR sees, whatever the filter:

1. **The detections.** ``thesis_step`` in mode lqi flies through the graph (the compare's lqi
   row, seeds 0-2; or read from ``--bags``, a ``slung compare`` output directory). In the hold,
   the tracker's centroid less the payload's true offset from the drone, per axis: its σ, its
   lag-1 correlation (near 0: white) and the count N. Along the VLP-16's spin axis σ is the
   rings' quantization (2° apart, 3.5 cm at 1 m on a 20 cm box), across it the azimuth's.
2. **The information floor.** With N white detections of σ, no unbiased estimate of where a
   payload at rest hangs has an error below σ/√N (the Cramér-Rao bound of a Gaussian mean): the
   best case, an estimator that knows the payload stays still for the whole window and averages
   every detection in it, so its error is one constant e for the window. A better tracker
   could lower σ along the spin axis, down to what the rings allow: the best estimate from
   which rings hit a still box (``ring_hit_sigma``); the floor is drawn for that σ too. The
   IMU adds nothing here: in a steady hover the drone's tilt balances the cable's pull and the
   air's drag on the drone together, so it tells their sum, not the payload's share (only a
   filter that assumed still air could read the offset from the tilt, and it flies the gusts).
3. **What that error costs.** The LQI fed the truth flies the core loop (the compare's truth
   row), and again fed the truth + a constant e = ±2 σ/√N: the LQI's integral holds the estimate
   on the target, so the payload holds at target − G e, G measured per axis from those flights
   (near 1). The drift then is max_t |w(t) − G e|, w the truth-fed payload's deviation (printed
   beside the flown drift). Over draws of e ~ N(0, σ²/N) per axis and seed, the median-of-3
   drift against 1.1 × the truth-fed median; and for seeds 0-2 themselves, e their own
   detections' mean error over the hold (flown).

Usage: python bench/hold_floor.py [--bags DIR] [--draws M]   (repository root; `make build` first)
"""

from __future__ import annotations

import argparse
from dataclasses import replace
import pathlib
import subprocess
import tempfile

import numpy as np

from slung_analysis.core.series import load_series
from slung_bringup.core.scenario import load_scenario
from slung_control.core.feedback import PayloadEstimate
from slung_experiments.compare import GUST
from slung_experiments.compare_graph import row_settings, truth_scenario
from slung_experiments.compare_stats import HOLD_WINDOW_S
from slung_experiments.tune import tuning_problem
from slung_lidar.core.tracker import TrackerConfig
from slung_lidar.core.vlp16 import ELEVATIONS_DEG
from slung_tuning.closed_loop import ClosedLoop, LoopRecord, truth_estimate

ROOT = pathlib.Path(__file__).resolve().parents[1]
SEEDS = (0, 1, 2)
OVERRIDES = ("duration=20",)
TOLERANCE = 1.1  # the target: within 10 % of the truth-fed figure


def graph_bag(seed: int, bags: pathlib.Path | None, tmp: pathlib.Path) -> pathlib.Path:
    """Return the bag of the compare's lqi row, nominal, ``seed``: read from ``bags`` or flown."""
    if bags is not None:
        return bags / f"graph-lqi-nominal-seed{seed}" / "bag"
    out = tmp / f"lqi-seed{seed}"
    args = [str(ROOT / "slung"), "run", "thesis_step", "--out", str(out), "--no-animation"]
    for s in [*OVERRIDES, f"seed={seed}", *row_settings("lqi", None)]:
        args += ["--set", s]
    subprocess.run(args, check=True, capture_output=True)
    return out / "bag"


def detection_errors(bag: pathlib.Path) -> np.ndarray:
    """Return the hold's valid detections less the true payload offset in base_link (N, 2).

    The tracker's centroid error as the run's summary takes it (``payload_in_base_link``).
    """
    series = load_series(bag)
    d = series.detections
    hold = (d[:, 0] >= series.t[-1] - HOLD_WINDOW_S) & (d[:, 2] > 0.5)
    return (d[hold, 3:6] - series.payload_in_base_link(d[hold, 0]))[:, :2]


def truth_fed(seed: int, offset=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """Fly the compare's truth row (nominal, ``seed``) with the estimate off by ``offset``.

    Return the hold's payload deviation from its target (K, 2) and the target.
    """
    scenario = truth_scenario(load_scenario("thesis_step"), seed, "nominal", GUST, OVERRIDES)
    problem = tuning_problem(scenario, "lqi")
    loop = problem.loop(problem.controller.gains.to_flat())

    def shifted(loop: ClosedLoop, stamp_ns: int, count: int) -> PayloadEstimate:
        true = truth_estimate(loop, stamp_ns, count)
        return replace(true, offset=(true.offset[0] + offset[0], true.offset[1] + offset[1]))

    loop.payload_estimates = shifted
    (record,) = loop.run(problem.duration, [LoopRecord(every=1)])
    a = record.arrays()
    target = np.asarray(problem.targets.target[:2])
    hold = a["time"] >= a["time"][-1] - HOLD_WINDOW_S
    return a["payload"][hold, :2] - target, target


def ring_hit_sigma(config: TrackerConfig, samples: int = 200_000) -> float:
    """Return the RMS error of the best estimate of the box centre along the spin axis [m].

    A still box under the sensor: its top face (``cable_length`` − h/2 below) is hit by the
    rings whose footprint D tan ω falls on it. Whatever a scan's ranges say, where along the spin
    axis the centre lies is known only as the interval consistent with which rings hit and which
    missed; its midpoint is the least-squares estimate for a centre uniform over a ring spacing.
    """
    depth = config.cable_length - 0.5 * config.box_size[2]
    rings = np.sort(depth * np.tan(np.radians(ELEVATIONS_DEG)))
    half = 0.5 * config.box_size[0]
    centre = np.random.default_rng(1).uniform(-0.02, 0.02, samples)
    inside = np.abs(rings[None, :] - centre[:, None]) <= half
    first, last = inside.argmax(axis=1), len(rings) - 1 - inside[:, ::-1].argmax(axis=1)
    low = np.maximum(rings[last] - half, rings[first - 1] + half)
    high = np.minimum(rings[first] + half, rings[last + 1] - half)
    return float(np.sqrt(np.mean((0.5 * (low + high) - centre) ** 2)))


def drift_of(deviation: np.ndarray, offset: np.ndarray) -> float:
    """Return the hold drift of the truth-fed ``deviation`` less a constant ``offset``."""
    return float(np.max(np.hypot(*(deviation - offset).T)))


def main() -> int:
    """Measure the detections, check the shift, draw the floor; print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bags", type=pathlib.Path, help="a slung compare output directory")
    parser.add_argument("--draws", type=int, default=20000)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        errors = [detection_errors(graph_bag(s, args.bags, pathlib.Path(tmp))) for s in SEEDS]
    print("| seed | detections N | σ x / y [cm] | mean x / y [cm] | lag-1 corr. x / y |")
    print("|---|---|---|---|---|")
    for seed, e in zip(SEEDS, errors):
        corr = [np.corrcoef(e[:-1, i], e[1:, i])[0, 1] for i in range(2)]
        print(
            f"| {seed} | {len(e)} | {100 * e[:, 0].std():.3f} / {100 * e[:, 1].std():.3f} | "
            f"{100 * e[:, 0].mean():.3f} / {100 * e[:, 1].mean():.3f} | "
            f"{corr[0]:.2f} / {corr[1]:.2f} |"
        )
    floors = np.array([e.std(axis=0) / np.sqrt(len(e)) for e in errors])  # σ/√N per seed, axis
    print(f"\nσ/√N per seed [mm]: {np.round(1e3 * floors, 3).tolist()}")

    deviations = [truth_fed(seed)[0] for seed in SEEDS]
    truth = [drift_of(w, np.zeros(2)) for w in deviations]
    print(f"truth-fed hold drift [cm]: {[round(100 * d, 4) for d in truth]}")
    print("\n| seed | offset e [mm] | hold shift / e, x / y | drift: shift model / flown [cm] |")
    print("|---|---|---|---|")
    flights, gains = [], []
    for seed, w, floor in zip(SEEDS, deviations, floors):
        for sign in (1.0, -1.0):
            e = sign * 2.0 * floor
            flown = truth_fed(seed, tuple(e))[0]
            gains.append((w.mean(axis=0) - flown.mean(axis=0)) / e)  # payload at target − G e
            flights.append((seed, w, e, flown))
    gain = np.mean(gains, axis=0)
    for (seed, w, e, flown), g in zip(flights, gains):
        print(
            f"| {seed} | {np.round(1e3 * e, 3).tolist()} | {g[0]:.3f} / {g[1]:.3f} | "
            f"{100 * drift_of(w, gain * e):.4f} / {100 * drift_of(flown, np.zeros(2)):.4f} |"
        )

    allowed = TOLERANCE * float(np.median(truth))
    own = [  # the window's average of these seeds' own detections: e is their mean error
        drift_of(truth_fed(seed, tuple(e.mean(axis=0)))[0], np.zeros(2))
        for seed, e in zip(SEEDS, errors)
    ]
    print(
        f"\nthese seeds' detections averaged over the hold (e = their mean error), flown: drift "
        f"{[round(100 * d, 4) for d in own]} cm, median {100 * np.median(own):.4f} cm"
    )
    ideal = ring_hit_sigma(TrackerConfig())
    print(
        f"\nthe best per-scan estimate from which rings hit: σ x {100 * ideal:.3f} cm "
        f"(the tracker's: {100 * np.mean([e[:, 0].std() for e in errors]):.3f} cm)"
    )
    rng = np.random.default_rng(0)
    print(f"\ntarget: median-of-3 hold drift ≤ {100 * allowed:.4f} cm (1.1 × truth-fed median)")
    print("| per-scan σ | median-of-3 drift at the floor [cm]: median [5–95 %] | draws within |")
    print("|---|---|---|")
    counts = np.array([len(e) for e in errors])[:, None]
    for label, floor in (
        ("the tracker's", floors),
        ("rings' best in x", np.column_stack([ideal / np.sqrt(counts[:, 0]), floors[:, 1]])),
    ):
        draws = rng.standard_normal((args.draws, len(SEEDS), 2)) * floor
        median = np.median(
            [
                [drift_of(w, gain * draws[k, s]) for s, w in enumerate(deviations)]
                for k in range(args.draws)
            ],
            axis=1,
        )
        q5, q95 = np.quantile(median, (0.05, 0.95))
        print(
            f"| {label} | {100 * np.median(median):.4f} [{100 * q5:.4f}–{100 * q95:.4f}] | "
            f"{100 * np.mean(median <= allowed):.1f} % |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
