"""Mode lqi in the ROS-free closed loop: the planned swing, the physical bound, the estimate's use.

The payload's acceleration sets the cable's angle (tan θ = a/g), so with the swing under θ its
acceleration is under A = g tan θ: a move rest to rest over D takes at least 2 √(D/A), and the
payload enters a band d_in..d_out around the target for good no sooner than
2 √(d_out/A) − √(2 (d_out − d_in)/A) (full acceleration, then full braking to stop at d_out).
The controller's settling cannot beat that.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from slung_control.core.feedback import PayloadEstimate
from slung_control.core.lqi import LqiController
from slung_tuning.closed_loop import LoopRecord, truth_estimate
from slung_tuning.testing import thesis_step_problem

STEP_TIME = 1.0


class Weights:
    """Observer: the payload feedback's share and whether the command failed safe, per step."""

    def __init__(self):
        self.weight, self.failsafe = [], []

    def observe(self, loop, command, throttle):
        self.weight.append(command.payload_weight)
        self.failsafe.append(command.failsafe)


def fly(duration: float, estimates=truth_estimate, every: int = 1):
    problem = thesis_step_problem("lqi", duration=duration, step_time=STEP_TIME)
    loop = problem.loop({})
    loop.payload_estimates = estimates
    record, weights = LoopRecord(every=every), Weights()
    loop.run(duration, [record, weights])
    return loop, record.arrays(), weights


def settling(t, y, target, band=0.02):
    outside = np.nonzero(np.abs(y - target) > band)[0]
    return t[outside[-1] + 1] - STEP_TIME


@pytest.fixture(scope="module")
def truth_flight():
    return fly(7.0)


def test_on_the_truth_the_swing_stays_as_planned_and_settling_meets_the_physical_bound(
    truth_flight,
):
    loop, a, _ = truth_flight
    law: LqiController = loop.controller
    planned = law.config.max_swing
    assert np.max(a["swing"]) <= planned + math.radians(0.25)
    limit = 9.81 * math.tan(np.max(a["swing"]))
    far, near = math.sqrt(2.0) * 1.02, math.sqrt(2.0) * 0.98  # the 2 % band, along the diagonal
    bound = 2.0 * math.sqrt(far / limit) - math.sqrt(2.0 * (far - near) / limit)
    for axis in (0, 1):
        settle = settling(a["time"], a["payload"][:, axis], 1.0)
        assert bound <= settle <= bound + 0.8
    assert law.counters["estimate"] > 0.9 * len(a["time"])  # flown on the estimates


def test_a_run_whose_estimates_are_held_constant_flies_other_commands(truth_flight):
    _, truth, _ = truth_flight

    def frozen(loop, stamp_ns, count):  # accepted, fresh, but never moving
        return PayloadEstimate(stamp_ns, (0.0, 0.0), (0.0, 0.0), count, 0, True)

    _, held, _ = fly(7.0, frozen)
    moving = truth["time"] > STEP_TIME
    assert np.max(np.abs(held["torque"][moving] - truth["torque"][moving])) > 1e-3
    assert np.max(held["swing"]) > np.max(truth["swing"]) + math.radians(0.2)


def test_stale_estimates_hand_over_to_drone_only_control_and_back_smoothly():
    def dropout(loop, stamp_ns, count):  # no accepted detection from 1.5 s to 3 s
        e = truth_estimate(loop, stamp_ns, count)
        frozen = min(count, 150) if stamp_ns < 3e9 else count
        return PayloadEstimate(e.stamp_ns, e.offset, e.rate, frozen, 0, True)

    loop, a, w = fly(5.0, dropout)
    weight = np.array(w.weight)
    dt = loop.controller.dt
    assert np.max(np.abs(np.diff(weight))) <= dt / loop.controller.config.handover_time + 1e-12
    t = np.arange(len(weight)) * dt
    assert weight[(t > 1.2) & (t < 1.5)].min() == 1.0
    assert weight[(t > 2.5) & (t < 3.0)].max() == 0.0  # stale after the timeout: drone-only
    assert weight[-1] == 1.0  # and back
    assert loop.controller.counters["handovers"] == 2
    assert loop.controller.counters["stale"] > 0
    assert not any(w.failsafe[100:])


def test_a_rejected_payload_update_hands_over_until_the_next_accepted_one():
    def gated(loop, stamp_ns, count):  # the updates of 2-2.5 s fail the NIS gate
        e = truth_estimate(loop, stamp_ns, count)
        rejected = max(0, min(count, 250) - 200)
        accepted = count - rejected
        return PayloadEstimate(e.stamp_ns, e.offset, e.rate, accepted, rejected, True)

    loop, _, w = fly(4.0, gated)
    weight = np.array(w.weight)
    t = np.arange(len(weight)) * loop.controller.dt
    assert loop.controller.counters["rejected"] > 0
    assert weight[(t > 2.3) & (t < 2.6)].min() < 0.6
    assert weight[-1] == 1.0


def test_the_tuner_scores_lqi_weights_and_prefers_the_stiffer_ones():
    problem = thesis_step_problem("lqi", duration=6.0, step_time=STEP_TIME)
    names = ["lqi_position", "lqi_force"]
    costs = problem.evaluate(names, np.array([[40.0, 1.0], [40.0, 1000.0]]))
    assert np.all(np.isfinite(costs))
    assert costs[0] < costs[1]
