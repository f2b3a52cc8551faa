#!/usr/bin/env python3
"""Benchmark (not a test): the tuner's compiled swarm loop per vehicle-step, and its plant's share.

``TuningProblem.evaluate`` flies a swarm as one compiled closed loop (``slung_tuning.batch_loop``):
sensors, controller, mixer, objective and plant, every column of every step in one call. This
flies ``thesis_step`` swarms of IO, FO and SMC particles (the default gains ±20 %) and reports per
vehicle-step (one vehicle's 1 ms control period) the whole loop, and the plant's period alone
(``plant_kernels.batch_period`` on the same number of hovering columns: the RK4 and the slack and
domain logic, the largest part), in this process on one core. ``slung tune --controller fo
--swarm 100 --iterations 2`` flies 9000 s of flight (3 evaluations of 100 particles × 30 s), 9M
vehicle-steps: at 3000x real time, 3 s on 2 cores, i.e. 667 ns a vehicle-step on each. A particle
whose plant fails stops there, so a swarm with failures runs fewer steps than it counts.

Run: ``source tools/env.sh && python bench/batch_floor.py [duration] [particles]``.
"""

from __future__ import annotations

import math
import sys
import time

import numba
import numpy as np

from slung_control.core.mixer import Mixer
from slung_sim.core import plant_kernels
from slung_sim.core.batch import BatchPlant

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from tune import particles, warm_up  # noqa: E402

from slung_tuning.testing import thesis_step_problem  # noqa: E402

DURATION = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
COUNT = int(sys.argv[2]) if len(sys.argv) > 2 else 100
TUNE_FLIGHT_S = 3 * 100 * 30.0  # the start swarm and 2 iterations of 100 particles, 30 s each
TUNE_STEPS = TUNE_FLIGHT_S / 1e-3  # vehicle-steps of 1 ms
CORES = 2  # the embedded LocalCluster's workers here
REPEATS = 3


@numba.njit
def _hover(state, u, mix, force, inputs, plant_state, out, steps):
    for _ in range(steps):
        plant_kernels.batch_period(state, u, mix, force, force, inputs, plant_state, out)
        state[:] = out[0]


def plant_period_ns(count: int, steps: int) -> float:
    """Return the best ns per column of ``batch_period`` on ``count`` hovering columns."""
    problem = thesis_step_problem("io")
    plant = BatchPlant(problem.plant, np.repeat(problem.initial_state[:, None], count, axis=1))
    mix, inputs, plant_state = plant.kernel_arrays()
    wrench = np.array([problem.controller.hover_thrust, 0.0, 0.0, 0.0])
    hover = Mixer(problem.plant.actuation).mix(wrench).throttle
    u = np.ascontiguousarray(np.repeat(hover[:, None], count, axis=1))
    out = (
        np.empty_like(plant.state),
        np.empty((4, count)),
        np.empty((4, count)),
        plant.drone_acceleration,
        plant.tension,
    )
    force = np.zeros((3, 1))
    args = (plant.state, u, mix, force, inputs, plant_state, out)
    _hover(*args, 2)
    best = math.inf
    for _ in range(REPEATS):
        start = time.perf_counter()
        _hover(*args, steps)
        best = min(best, time.perf_counter() - start)
    assert not plant.failed.any()
    return best / (steps * count) * 1e9


def loop_ns(mode: str, count: int) -> tuple[float, int]:
    """Return the best ns per vehicle-step of the whole compiled loop, and the failed particles."""
    problem = thesis_step_problem(mode, duration=DURATION, step_time=1.0)
    names, swarm = particles(mode, count)
    best = math.inf
    for _ in range(REPEATS):
        start = time.perf_counter()
        costs = problem.evaluate(names, swarm)
        best = min(best, time.perf_counter() - start)
    steps = round(DURATION / problem.plant.dt) * count
    return best / steps * 1e9, int(np.sum(costs >= 1e4))


def main() -> None:
    warm_up()
    print(
        f"{DURATION:g} s flights of thesis_step, {COUNT} particles in one process, best of "
        f"{REPEATS} (per vehicle-step: one vehicle's 1 ms control period)\n"
    )
    print("| controller | whole loop | vehicle-steps/s (one core) | particles failed |")
    print("|---|---|---|---|")
    rates = {}
    for mode in ("io", "fo", "smc"):
        ns, failed = loop_ns(mode, COUNT)
        rates[mode] = ns
        print(f"| {mode.upper()} | {ns:.0f} ns | {1e3 / ns:.2f}M | {failed} of {COUNT} |")
    plant = plant_period_ns(COUNT, 2000)
    print(
        f"\nThe plant's period alone (batch_period, {COUNT} hovering columns): {plant:.0f} ns a "
        f"column, {plant / rates['fo']:.0%} of the FO loop."
    )
    print(
        f"slung tune --controller fo --swarm 100 --iterations 2: {TUNE_STEPS / 1e6:.0f}M "
        f"vehicle-steps on {CORES} cores take at the FO rate "
        f"{TUNE_STEPS / CORES * rates['fo'] * 1e-9:.1f} s of flying; 3000x real time is "
        f"{TUNE_FLIGHT_S / 3000:.0f} s ({TUNE_FLIGHT_S / 3000 * CORES / TUNE_STEPS * 1e9:.0f} ns "
        "a vehicle-step)"
    )


if __name__ == "__main__":
    main()
