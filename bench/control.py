#!/usr/bin/env python3
"""Benchmark (not a test): controller (IO, FO) and mixer steps against the 1 ms period.

One controller step (IO and FO) and one mixer step, as a ratio to the 1 ms control period. The
tuner's swarm runs the same laws compiled inside its loop: ``bench/batch_floor.py`` times them.

Run: ``make bench`` or ``source tools/env.sh && python bench/control.py``.
"""

from __future__ import annotations

import numpy as np
from timing import best_of

from slung_control.core.controller import CascadeController, ControllerConfig
from slung_control.core.gains import TABLE_6_1
from slung_control.core.mixer import Mixer

PERIOD = 1e-3


def main() -> None:
    print("| what | per call | share of the 1 ms period |")
    print("|---|---|---|")
    for mode in ("io", "fo"):
        c = CascadeController(ControllerConfig(mode=mode, gains=TABLE_6_1[mode]))
        t = best_of(
            lambda: c.step((0.0, 0.0, 1.3), [0.0, 0.0, 1.1], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        )
        print(
            f"| controller step, {mode.upper()} (Oustaloup N=5 for FO) | {t * 1e6:.1f} µs | "
            f"{t / PERIOD:.1%} |"
        )
    m = Mixer()
    w = np.array([12.5, 0.01, -0.01, 0.0])
    t = best_of(lambda: m.mix(w), number=2000)
    print(f"| mixer | {t * 1e6:.1f} µs | {t / PERIOD:.1%} |")


if __name__ == "__main__":
    main()
