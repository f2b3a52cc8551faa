#!/usr/bin/env python3
"""Benchmark (not a test): the tuner's batched swarm against the same particles one by one.

Both sides fly the same particles through the same core (plant, sensors, operators, controller,
mixer, objective) for ``DURATION`` sim seconds, in this process, in this run:
- one by one: ``TuningProblem.evaluate_one`` per particle, the single-vehicle float path the nodes
run
  (the fastest way the core flies one vehicle);
- batched: ``TuningProblem.evaluate`` on all particles at once (one column per particle).
The ratio is per particle. Also shown: one particle through the batch path (a batch of 1), and
the FO swarm's operator design, scipy's chain per order against the closed form, and the time
numba takes to compile the batch kernels (paid once per process, kept out of the table). The wall
time of a full tuning is measured by ``slung tune`` itself (tune.json, README). The last column
is the batch's throughput in vehicle-steps (one vehicle's 1 ms control period: plant substeps,
IMU, controller, mixer, objective sample) per second of one core (the batch runs in this
process on one core), the unit simulator papers quote: QuadSwarm's paper reports 48.5k samples/s
on 16 cores for a quadrotor alone.

Run: ``make bench`` or ``source tools/env.sh && python bench/tune.py [duration]``.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from slung_control.core.fractional import (
    OperatorSpec,
    continuous_zpk,
    discretize,
    oustaloup_tustin_sos,
)
from slung_control.core.gains import DEFAULT_GAINS
from slung_tuning.testing import thesis_step_problem

DURATION = float(sys.argv[1]) if len(sys.argv) > 1 else 3.0
SINGLES = 3


def particles(mode: str, count: int) -> tuple[list[str], np.ndarray]:
    names = DEFAULT_GAINS[mode].tunable_names(mode)
    start = np.array([DEFAULT_GAINS[mode].to_flat()[n] for n in names])
    return names, start * np.random.default_rng(0).uniform(0.8, 1.2, (count, len(names)))


def seconds(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def main() -> None:
    print(f"{DURATION:g} s flights of thesis_step (step at 1 s), costs per particle")
    print(
        "| controller | one by one (float path) | batch of 1 | batch of 100 | ratio @100 | batch "
        "of 300 | ratio @300 | vehicle-steps/s per core @300 |"
    )
    print("|---|---|---|---|---|---|---|---|")
    compile_s = warm_up()
    for mode in ("io", "fo", "smc"):
        problem = thesis_step_problem(mode, duration=DURATION, step_time=1.0)
        steps = round(DURATION / problem.plant.dt)
        names, swarm = particles(mode, 300)
        problem.evaluate(names, swarm[:1])  # the loop's schedule, built once a problem
        single = (
            seconds(lambda: [problem.evaluate_one(names, p) for p in swarm[:SINGLES]]) / SINGLES
        )
        batch_of_one = seconds(lambda: problem.evaluate(names, swarm[:1]))
        per = {}
        for n in (100, 300):
            per[n] = seconds(lambda: problem.evaluate(names, swarm[:n])) / n
        print(
            f"| {mode.upper()} ({len(names)} gains) | {single * 1e3:.0f} ms | "
            f"{batch_of_one * 1e3:.0f} ms | "
            f"{per[100] * 1e3:.1f} ms | {single / per[100]:.1f}x | {per[300] * 1e3:.1f} ms | "
            f"{single / per[300]:.1f}x | {steps / per[300] / 1e3:.0f}k |"
        )

    print(
        f"\nnumba's compilation of the batch kernels (once per process, before the table): "
        f"{compile_s:.1f} s"
    )
    design()


def warm_up() -> float:
    """Fly a short batch of each controller once, so that the table holds no compilation."""
    start = time.perf_counter()
    for mode in ("io", "fo", "smc"):
        names, swarm = particles(mode, 2)
        thesis_step_problem(mode, duration=0.1, step_time=0.05).evaluate(names, swarm)
    return time.perf_counter() - start


def design() -> None:
    """Time the FO swarm's operator design: scipy's chain per order, the closed form at once."""
    spec = OperatorSpec()
    alphas = np.random.default_rng(1).uniform(-1.9, 1.9, 900)  # nine operators x 100 particles
    chain = seconds(
        lambda: [discretize(continuous_zpk(a, spec), spec.dt, spec.discretization) for a in alphas]
    )
    closed = min(seconds(lambda: oustaloup_tustin_sos(alphas, spec)) for _ in range(5))
    print(
        f"\nOustaloup + Tustin design of 900 orders (an FO swarm of 100): scipy bilinear_zpk + "
        f"zpk2sos one by one {chain * 1e3:.1f} ms, closed form at once {closed * 1e3:.2f} ms "
        f"({chain / closed:.0f}x)"
    )


if __name__ == "__main__":
    main()
