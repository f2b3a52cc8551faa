#!/usr/bin/env python3
"""Compile the tuner's batch kernels and the plant's vehicle kernel into numba's on-disk cache.

``make build`` runs it after colcon, so that no first ``slung tune``, ``slung compare`` or run
pays for compiling: each kernel is compiled for the argument types the tuner and the plant give
it (a two-particle swarm of every batched controller flies 20 ms of ``thesis_step``, one vehicle
too) and kept beside its sources (``__pycache__/numba-<digest>``). Loading them later takes a
fraction of a second; an edit of a kernel's sources changes its digest and compiles afresh.

Usage: python tools/warm_kernels.py   (after `source tools/env.sh`)
"""

from __future__ import annotations

import sys
import time

import numpy as np


def main() -> int:
    """Fly the tiny swarms and one vehicle; print how long the compiling took."""
    from slung_control.core.gains import DEFAULT_GAINS
    from slung_tuning.testing import thesis_step_problem

    started = time.perf_counter()
    for mode in ("io", "fo", "smc"):  # every law with a batch (lqi flies one vehicle at a time)
        names = DEFAULT_GAINS[mode].tunable_names(mode)
        start = DEFAULT_GAINS[mode].to_flat()
        particles = np.array([[start[n] for n in names]] * 2)
        problem = thesis_step_problem(mode, duration=0.02, step_time=0.01)
        problem.evaluate(names, particles)  # the batch kernels
        problem.evaluate_one(names, particles[0])  # the one vehicle's
    print(f"numba kernels ready in {time.perf_counter() - started:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
