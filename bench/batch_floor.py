#!/usr/bin/env python3
"""Benchmark (not a test): how much of the tuner's batched step is compiled arithmetic.

A swarm's control period runs the compiled kernels (plant RK4, the controller's operators and
law, the IMU, the objective's sample) with Python between them (the closed loop's bookkeeping,
the kernels' wrappers, the mixer in numpy). This flies ``thesis_step`` swarms of IO, FO and SMC
through ``TuningProblem.evaluate`` with every kernel's call timed, and reports per vehicle-step
(one vehicle's 1 ms control period): the whole step, the kernels alone, and what a loop with no
Python between the kernels could reach at best with today's kernels (their time alone), in
vehicle-steps per second of one core. ``slung tune --controller fo --swarm 100 --iterations 2``
flies 9000 s of flight (3 evaluations of 100 particles × 30 s), 9M vehicle-steps: at 3000x real
time, 3 s on 2 cores, 1.5M vehicle-steps/s a core.

Run: ``source tools/env.sh && python bench/batch_floor.py [duration] [particles]``.
"""

from __future__ import annotations

import sys
import time

from slung_sim.core import compiled as sim_kernels
from slung_tuning import compiled as objective_kernels
from slung_tuning import control_kernels

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from tune import particles, warm_up  # noqa: E402

from slung_tuning.testing import thesis_step_problem  # noqa: E402

DURATION = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
COUNT = int(sys.argv[2]) if len(sys.argv) > 2 else 100
PARTS = ("plant", "controller", "IMU", "objective")
TUNE_FLIGHT_S = 3 * 100 * 30.0  # the start swarm and 2 iterations of 100 particles, 30 s each
TUNE_STEPS = TUNE_FLIGHT_S / 1e-3  # vehicle-steps of 1 ms
CORES = 2  # the embedded LocalCluster's workers here
KERNELS = (
    (sim_kernels, "_batch_kernel", "plant"),
    (sim_kernels, "_imu_kernel", "IMU"),
    (control_kernels, "_controller_kernel", "controller"),
    (control_kernels, "_law_kernel", "controller"),
    (control_kernels, "_smc_kernel", "controller"),
    (control_kernels, "_level_kernel", "controller"),
    (control_kernels, "_cascade_kernel", "controller"),
    (objective_kernels, "_observe_kernel", "objective"),
)


class KernelClock:
    """Replace each kernel by a wrapper that adds its call's time to its part's total."""

    def __init__(self):
        self.seconds: dict[str, float] = {}
        self._saved = []

    def __enter__(self) -> "KernelClock":
        for module, name, part in KERNELS:
            kernel = getattr(module, name)
            self._saved.append((module, name, kernel))
            setattr(module, name, self._timed(kernel, part))
        return self

    def _timed(self, kernel, part: str):
        def call(*args):
            start = time.perf_counter()
            result = kernel(*args)
            self.seconds[part] = self.seconds.get(part, 0.0) + time.perf_counter() - start
            return result

        return call

    def __exit__(self, *exc) -> None:
        for module, name, kernel in self._saved:
            setattr(module, name, kernel)


def main() -> None:
    warm_up()
    print(
        f"{DURATION:g} s flights of thesis_step, {COUNT} particles in one process "
        "(per vehicle-step: one vehicle's 1 ms control period)"
    )
    print(
        "| controller | whole step | kernels | plant | controller | IMU | objective | "
        "whole: vehicle-steps/s | kernels alone: vehicle-steps/s |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    rates = {}
    for mode in ("io", "fo", "smc"):
        problem = thesis_step_problem(mode, duration=DURATION, step_time=1.0)
        names, swarm = particles(mode, COUNT)
        steps = round(DURATION / problem.plant.dt) * COUNT
        start = time.perf_counter()
        problem.evaluate(names, swarm)
        whole = time.perf_counter() - start
        with KernelClock() as clock:
            problem.evaluate(names, swarm)
        kernels = sum(clock.seconds.values())

        def ns(seconds: float) -> str:
            return f"{seconds / steps * 1e9:.0f} ns"

        parts = [ns(clock.seconds.get(p, 0.0)) for p in PARTS]
        print(
            f"| {mode.upper()} | {ns(whole)} | {ns(kernels)} | " + " | ".join(parts) + " | "
            f"{steps / whole / 1e6:.2f}M | {steps / kernels / 1e6:.2f}M |"
        )
        rates[mode] = (steps / whole, steps / kernels)
    whole, kernels = rates["fo"]
    print(
        f"\nslung tune --controller fo --swarm 100 --iterations 2: {TUNE_STEPS / 1e6:.0f}M "
        f"vehicle-steps on {CORES} cores take at these rates {TUNE_STEPS / CORES / whole:.1f} s "
        f"(the whole step), {TUNE_STEPS / CORES / kernels:.1f} s (the kernels alone); 3000x real "
        f"time is {TUNE_FLIGHT_S / 3000:.0f} s"
    )


if __name__ == "__main__":
    main()
