"""Wind drag on the payload against the statics of a pendulum in a steady wind (closed form)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slung_model.parameters import resolve_parameters
from slung_sim.core.config import PLANT_PARAMETERS, build_simulation


def hanging_in_wind(**overrides) -> tuple[float, dict]:
    """Fly the rig (drone held fixed) 30 s in a steady x wind; return the last swing angle."""
    p = resolve_parameters(
        PLANT_PARAMETERS,
        {"fixed_drone": True, "initial_drone_position": [0.0, 0.0, 5.0], **overrides},
        "plant",
    )
    sim = build_simulation(p)
    for _ in range(30_000):
        sim.step(np.zeros(4))
    relative = sim.plant.payload_position - sim.plant.drone_position
    return math.degrees(math.atan2(relative[0], -relative[2])), p


@pytest.mark.parametrize(
    "speed, linear, area",
    [(3.0, 0.0, 0.0315), (5.0, 0.0, 0.0315), (3.0, 0.05, 0.0)],
)
def test_a_steady_wind_holds_the_payload_at_tan_theta_drag_over_weight(speed, linear, area):
    angle, p = hanging_in_wind(
        wind_mean=[speed, 0.0, 0.0],
        wind_payload_drag=linear,
        wind_payload_drag_area=area,
        damping=0.2,
    )
    # at rest the relative air velocity is the wind itself: F = c w + ½ ρ C_d A w²
    drag = linear * speed + 0.5 * p["wind_air_density"] * area * speed**2
    expected = math.degrees(math.atan2(drag, p["payload_mass"] * p["gravity"]))
    assert angle == pytest.approx(expected, abs=0.05)
    assert expected > 3.0  # a swing the sensor sees, not a rounding
