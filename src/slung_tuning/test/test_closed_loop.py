"""The IO and FO cascades fly the plant: climb, and carry the payload to the step."""

from __future__ import annotations

import numpy as np
import pytest

from slung_control.core.controller import CascadeController, ControllerConfig
from slung_control.core.gains import TABLE_6_1
from slung_control.core.mixer import Mixer
from slung_control.core.trajectory import StepTrajectory, Waypoint
from slung_model import dynamics
from slung_sim.core.plant import PlantConfig
from slung_sim.core.simulation import SensorConfig, VehicleSimulation
from slung_tuning.closed_loop import ClosedLoop


def fly(mode: str, seconds: float, trajectory: StepTrajectory):
    sim = VehicleSimulation(
        PlantConfig(), dynamics.initial_state((0.0, 0.0, 1.1)), SensorConfig(seed=4)
    )
    loop = ClosedLoop(
        sim,
        CascadeController(ControllerConfig(mode=mode, gains=TABLE_6_1[mode])),
        Mixer(),
        trajectory,
    )
    return loop.run(seconds)[0].arrays()


@pytest.mark.parametrize("mode", ["io", "fo"])
def test_closed_loop_climbs_and_moves_the_payload_to_the_step(mode):
    rec = fly(mode, 15.0, StepTrajectory([Waypoint(0, 0, 0, 1.3), Waypoint(2.0, 1.0, 1.0, 1.3)]))
    final = rec["payload"][-100:].mean(axis=0)
    assert final[:2] == pytest.approx([1.0, 1.0], abs=0.03)
    assert rec["drone"][-1][2] == pytest.approx(1.3, abs=0.01)
    assert np.degrees(rec["swing"]).max() < 25.0
