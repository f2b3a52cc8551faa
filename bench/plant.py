#!/usr/bin/env python3
"""Benchmark (not a test): cost of one 1 ms plant step, as a ratio to real time and to RotorPy.

Measures, in the same run on the same machine:
  * slung's plant core, one vehicle (``SlungPlant.step``, RK4 at 1 ms, drone + payload + attitude);
  * slung's plant core, a batch of 100 vehicles stepped together (``BatchPlant``, the tuner's);
  * RotorPy's ``Multirotor.step`` (PyPI ``rotorpy``; no payload; its default solve_ivp integrator)
    advancing the same 1 ms, as the peer.
Run: ``make bench`` (installs rotorpy into the venv first) or ``python bench/plant.py``.
"""

from __future__ import annotations

import numpy as np
from timing import best_of

from slung_model import dynamics
from slung_model.actuation import QDroneActuation
from slung_sim.core.batch import BatchPlant
from slung_sim.core.plant import PlantConfig, SlungPlant

DT = 1e-3


def slung_single() -> float:
    plant = SlungPlant(PlantConfig(), dynamics.initial_state(payload_offset=(0.1, -0.05)))
    u = np.full(4, QDroneActuation().hover_throttle(1.275))
    return best_of(lambda: plant.step(u), number=1000)


def slung_batch(n: int = 100) -> float:
    plant = BatchPlant(PlantConfig(), dynamics.initial_state(payload_offset=(0.1, -0.05), batch=n))
    u = np.full((4, n), QDroneActuation().hover_throttle(1.275))
    return best_of(lambda: plant.step(u), number=200)


def rotorpy_single() -> float | None:
    try:
        from rotorpy.vehicles.hummingbird_params import quad_params
        from rotorpy.vehicles.multirotor import Multirotor
    except ImportError:
        return None
    vehicle = Multirotor(quad_params)
    state = {
        "x": np.zeros(3),
        "v": np.zeros(3),
        "q": np.array([0, 0, 0, 1.0]),
        "w": np.zeros(3),
        "wind": np.zeros(3),
        "rotor_speeds": np.full(4, 1788.53),
    }
    control = {"cmd_motor_speeds": np.full(4, 1788.53)}
    holder = [state]

    def step():
        holder[0] = vehicle.step(holder[0], control, DT)

    return best_of(step, number=200)


def main() -> None:
    single = slung_single()
    batch = slung_batch()
    peer = rotorpy_single()
    print("| what | per 1 ms step | real-time factor | vs RotorPy Multirotor.step |")
    print("|---|---|---|---|")
    peer_note = lambda t: f"{peer / t:.1f}x faster" if peer else "rotorpy not installed"  # noqa: E731
    print(
        f"| slung plant, 1 vehicle | {single * 1e6:.1f} µs | {DT / single:.1f}x | "
        f"{peer_note(single)} |"
    )
    print(
        f"| slung plant, batch of 100 | {batch * 1e6:.1f} µs | {DT / batch:.1f}x (all 100) | "
        f"{peer_note(batch / 100)} per vehicle |"
    )
    if peer:
        print(
            f"| RotorPy Multirotor.step, 1 vehicle (no payload) | {peer * 1e6:.1f} µs | "
            f"{DT / peer:.1f}x | 1.0x |"
        )
    print(
        f"\ntargets: one plant >= 20x real time -> {'met' if DT / single >= 20 else 'NOT met'}; "
        f"batch of 100 in <= 0.5 ms -> {'met' if batch <= 0.5e-3 else 'NOT met'}"
    )


if __name__ == "__main__":
    main()
