#!/usr/bin/env python3
"""Benchmark (not a test): what the LQI's wind feed-forward can do, and what its forces allow.

1. The linear model (``hover.AxisModel`` with the LQI's default gains, 1 m cable): the payload's
   displacement per newton of force on it at 0.3, 1 and 3 rad/s, closed loop, with no
   feed-forward, with the static equilibrium (``disturbance_bandwidth`` 0) and with the force's
   rates (``disturbance.hold_shift`` through the 10 rad/s filter), the force known at once and
   0.1 s late.
2. The core loop (``ClosedLoop``, no ROS) in the comparison's gusts, the LQI fed the truth's
   payload offset and the truth's drag forces (0.1 s late, as ``estimate_delay``): the payload's
   hold drift over the last 10 s of a 20 s ``thesis_step`` for gust draws 11, 12, 13, at
   bandwidth 0 and 10 rad/s.
3. With a run's folder: the EKF's estimate of the payload's force against the force
   reconstructed from the truth (``outdoor_survey.payload_drag``): the lag that fits best and
   the RMS error at it, beside the truth's spread.

Usage: python bench/wind_feedforward.py [RUN]   e.g. a 4 m/s run:
  ./slung run gpr_terrain --set "plant.wind_mean=[2.83,2.83,0]" \
      --set plant.wind_sigma_horizontal=1.0 --no-figures --out bags/wind4
  python bench/wind_feedforward.py bags/wind4
"""

from __future__ import annotations

import dataclasses
import sys

import numpy as np
from outdoor_survey import payload_drag

from slung_analysis.core.metrics import hold_drift
from slung_analysis.core.series import load_series
from slung_bringup.core.bagio import find_bag, read_bag
from slung_bringup.core.scenario import load_scenario
from slung_control.core.config import build_config, controller_parameters
from slung_control.core.controller import make_controller
from slung_control.core.disturbance import hold_shift
from slung_control.core.lqi import LqiController
from slung_control.core.mixer import Mixer
from slung_experiments.compare import GUST
from slung_experiments.tune import tuning_problem
from slung_model.parameters import resolve_parameters
from slung_sim.core.simulation import VehicleSimulation
from slung_tuning.closed_loop import ClosedLoop, LoopRecord, truth_estimate

BANDWIDTH = 10.0


def response(model, gain, s: complex, feed: str, delay: float) -> complex:
    """Return x_p / F_p at ``s`` of one axis, closed loop, the force fed forward as ``feed``."""
    A, B = model.matrices(payload=True)
    E = np.zeros(7)
    E[3] = 1.0 / model.payload_mass  # r̈ gets F_p / m
    closed = A - B @ gain[None, :]
    u = 0.0
    reference = np.zeros(7, dtype=complex)
    if feed != "none":
        known = np.exp(-s * delay)
        lag = BANDWIDTH**2 / (s + BANDWIDTH) ** 2 if feed == "rates" else 1.0
        force = known * lag
        rates = (s * force, s * s * force) if feed == "rates" else (0.0, 0.0)
        shift = hold_shift(model, (force, *rates), (0.0, 0.0))  # linear: complex amplitudes
        reference[[0, 1, 2, 3, 4, 5]] = (
            -shift.swing,
            -shift.swing_rate,
            shift.swing,
            shift.swing_rate,
            shift.tilt,
            shift.tilt_rate,
        )
        u = shift.force
    state = np.linalg.solve(s * np.eye(7) - closed, B[:, 0] * (u + gain @ reference) + E)
    return state[0] + state[2]


def linear_model() -> None:
    """Print part 1."""
    p = resolve_parameters(controller_parameters("lqi"), {}, "controller")
    p["mode"] = "lqi"
    lqi = LqiController(build_config(p))
    model, (gain, _) = lqi.models[0], lqi.gains[0]
    print("1. linear model, |x_p / F_p| [m/N] at 0.3 / 1 / 3 rad/s:")
    for feed, delay in (("none", 0.0), ("static", 0.0), ("rates", 0.0), ("static", 0.1),
                        ("rates", 0.1)):  # fmt: skip
        values = [abs(response(model, gain, 1j * w, feed, delay)) for w in (0.3, 1.0, 3.0)]
        label = f"{feed}, force {'at once' if delay == 0 else f'{delay:g} s late'}"
        print(f"   {label:24s}" + "".join(f"{v:8.3f}" for v in values))


def with_forces(loop: ClosedLoop, stamp_ns: int, count: int):
    """Return the truth's payload offset and drag forces, as the EKF's estimate would carry."""
    estimate = truth_estimate(loop, stamp_ns, count)
    plant = loop.sim.plant
    drone, payload = loop.sim.wind.forces(plant.drone_velocity, plant.payload_velocity)
    return dataclasses.replace(estimate, disturbance=(*drone, payload[0], payload[1]))


def hold(seed: int, bandwidth: float) -> float:
    """Return the payload's hold drift [m] of one gust draw on the truth's forces."""
    scenario = load_scenario(
        "thesis_step",
        ["duration=20", "controller.mode=lqi", f"controller.disturbance_bandwidth={bandwidth}"],
    )
    problem = tuning_problem(scenario, "lqi", wind=dataclasses.replace(GUST, seed=seed))
    sim = VehicleSimulation(
        problem.plant, problem.initial_state, problem.sensors, wind=problem.wind
    )
    loop = ClosedLoop(
        sim,
        make_controller(problem.controller),
        Mixer(problem.plant.actuation),
        problem.trajectory,
        with_forces,
    )
    (record,) = loop.run(problem.duration, [LoopRecord(every=10)])
    a = record.arrays()
    return hold_drift(a["time"], a["payload"][:, :2], a["setpoint"][-1, :2])


def core_loop() -> None:
    """Print part 2."""
    print("2. core loop, compare's gusts, the truth's forces 0.1 s late: hold drift [cm]")
    for bandwidth in (0.0, BANDWIDTH):
        drifts = [100.0 * hold(seed, bandwidth) for seed in (11, 12, 13)]
        print(f"   bandwidth {bandwidth:4.0f} rad/s: " + " / ".join(f"{d:.1f}" for d in drifts))


def estimate_against_truth(run: str) -> None:
    """Print part 3 for the payload's x force."""
    series = load_series(find_bag(run))
    truth, _ = payload_drag(series)
    rows = [
        (m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, m.disturbance[3])
        for m in (item.msg for item in read_bag(find_bag(run), ["/slung/estimate"]))
        if m.has_disturbance
    ]
    t, estimated = np.array(rows).T
    keep = t > 2.0
    errors = {}
    for lag in np.arange(0.0, 0.81, 0.05):
        late = estimated - np.interp(t - lag, series.t, truth[:, 0])
        errors[lag] = float(np.sqrt(np.mean(late[keep] ** 2)))
    best = min(errors, key=errors.get)
    spread = float(np.std(np.interp(t, series.t, truth[:, 0])[keep]))
    print(
        f"3. {run}: the EKF's payload x force fits the truth best {best:.2f} s late, "
        f"{errors[best]:.3f} N RMS off (at once {errors[0.0]:.3f} N); "
        f"the truth's std {spread:.3f} N"
    )


def main() -> None:
    """Print the parts of the module docstring."""
    linear_model()
    core_loop()
    if len(sys.argv) > 1:
        estimate_against_truth(sys.argv[1])


if __name__ == "__main__":
    main()
