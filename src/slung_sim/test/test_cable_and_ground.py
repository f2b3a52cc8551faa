"""The slack cable and the ground against independent facts.

While slack, both bodies follow the ballistic parabola; when the cable jerks taut, momentum is
conserved and the energy lost is ½ μ v_n² (1 − e²); the distance never exceeds L by more than
2 mm; the payload never sinks more than a millimetre into the ground, slides to a stop in the
distance v²/(2 μ g) Coulomb friction allows, and lifts off when the cable pulls; the drone on the
ground is a crash; the batch plant equals single plants through all of it. On uneven ground the
payload rests on a slope that friction holds and slides down a frictionless one at g sin α, and
the drone crashes on a mound's top.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from slung_model import dynamics
from slung_model.dynamics import SlungParams
from slung_model.terrain import Terrain
from slung_sim.core import cable
from slung_sim.core.batch import BatchPlant
from slung_sim.core.cable import Ground
from slung_sim.core.plant import PlantConfig, PlantCrash, SlungPlant

G = 9.81


def slack_start(params: SlungParams, drone=(0.0, 0.0, 50.0), drop=0.4, vp=(0.0, 0.0, 0.0)):
    """Return a plant whose payload is ``drop`` closer to the drone than L, straight below."""
    plant = SlungPlant(
        PlantConfig(params, ground=Ground(enabled=False)), dynamics.initial_state(drone)
    )
    free = cable.free_state(plant.state.tolist(), params)
    free[cable.ZP] += drop
    free[8], free[9], free[cable.VZP] = vp
    plant._free[None] = free  # noqa: SLF001 - set up a slack cable directly
    plant.state = np.array(cable.taut_state(free))
    return plant


def test_while_slack_both_bodies_fly_the_ballistic_parabola():
    params = SlungParams(damping=0.0, fixed_drone=True)
    plant = slack_start(params, drop=0.5, vp=(0.3, -0.2, 1.0))
    p0 = plant.payload_position.copy()
    for _ in range(200):
        plant.step(np.zeros(4))
        assert plant.slack and plant.tension == 0.0
    t = 0.2
    expected = p0 + np.array([0.3, -0.2, 1.0]) * t + np.array([0.0, 0.0, -0.5 * G * t * t])
    assert plant.payload_position == pytest.approx(expected, abs=1e-12)
    assert plant.payload_velocity == pytest.approx([0.3, -0.2, 1.0 - G * t], abs=1e-12)


def test_the_jerk_conserves_momentum_and_loses_half_mu_vn_squared_times_1_minus_e2():
    params = SlungParams(damping=0.0, drone_mass=1.1, payload_mass=0.175, cable_length=1.0)
    rng = np.random.default_rng(3)
    for restitution in (0.0, 0.4, 1.0):
        n = rng.normal(size=3)
        n[2] = -abs(n[2]) - 1.0
        n /= np.linalg.norm(n)
        drone = np.array([0.0, 0.0, 10.0])
        s = [0.0] * cable.FREE_SIZE
        s[0:3] = drone.tolist()
        s[10] = 1.0
        s[3], s[4], s[cable.ZP] = (drone + 1.001 * n).tolist()  # just past L
        vd, vp = rng.normal(size=3), rng.normal(size=3)
        vp = vp + (abs(n @ (vp - vd)) + 0.5 - n @ (vp - vd)) * n  # separating at v_n ≥ 0.5
        s[5:8], (s[8], s[9], s[cable.VZP]) = vd.tolist(), vp.tolist()
        vn = n @ (vp - vd)
        momentum = params.drone_mass * vd + params.payload_mass * vp
        kinetic = 0.5 * (params.drone_mass * vd @ vd + params.payload_mass * vp @ vp)
        after = cable.jerk(s, params, restitution)
        vd2, vp2 = np.array(s[5:8]), np.array([s[8], s[9], s[cable.VZP]])
        kinetic2 = 0.5 * (params.drone_mass * vd2 @ vd2 + params.payload_mass * vp2 @ vp2)
        mu = params.drone_mass * params.payload_mass / (params.drone_mass + params.payload_mass)
        assert params.drone_mass * vd2 + params.payload_mass * vp2 == pytest.approx(momentum)
        assert after == pytest.approx(-restitution * vn)
        lost = kinetic - kinetic2
        assert lost == pytest.approx(0.5 * mu * vn**2 * (1.0 - restitution**2), abs=1e-12)
        assert math.dist(s[0:3], (s[3], s[4], s[cable.ZP])) == pytest.approx(1.0, abs=1e-12)


def test_a_dropped_payload_jerks_taut_and_hangs_again_within_2_mm_of_l():
    params = SlungParams()
    plant = slack_start(params, drop=0.3)
    hover = np.full(4, (params.drone_mass + params.payload_mass) * G / (4 * 5.11))
    distances, slack = [], []
    for _ in range(3000):
        plant.step(hover)
        distances.append(np.linalg.norm(plant.payload_position - plant.drone_position))
        slack.append(bool(plant.slack))
    assert slack[0] and not slack[-1]  # it fell, jerked taut and stays taut
    assert max(distances) <= params.cable_length + 0.002
    assert distances[-1] == pytest.approx(params.cable_length, abs=1e-9)


def test_the_payload_rests_on_the_ground_and_slides_to_a_stop_by_coulomb_friction():
    ground = Ground(height=0.0, contact_height=0.075, friction=0.4)
    params = SlungParams(fixed_drone=True)
    config = PlantConfig(params, ground=ground)
    state = dynamics.initial_state((0.0, 0.0, 0.5), payload_offset=(0.3, 0.0))
    plant = SlungPlant(config, state)  # hanging would be below ground: it rests, slack
    assert plant.slack and plant.payload_position[2] == pytest.approx(0.075)
    free = plant._free[None]  # noqa: SLF001 - give the resting payload a push along -x
    free[8] = -0.4
    lowest = []
    for _ in range(1000):
        plant.step(np.zeros(4))
        lowest.append(plant.payload_position[2])
    assert min(lowest) >= 0.075 - 1e-3
    slid = 0.3 - plant.payload_position[0]
    assert slid == pytest.approx(0.4**2 / (2 * 0.4 * G), rel=0.01)
    assert plant.payload_velocity[0] == 0.0


def test_the_payload_stays_put_until_the_cable_pulls_then_lifts_off():
    ground = Ground(height=0.0, contact_height=0.075)
    params = SlungParams()
    plant = SlungPlant(
        PlantConfig(params, ground=ground),
        dynamics.initial_state((0.0, 0.0, 0.5), payload_offset=(0.3, 0.0)),
    )
    start = plant.payload_position.copy()
    climb = np.full(4, 0.8)  # more than hover: the drone climbs
    heights = []
    while plant.drone_position[2] < 2.0:
        plant.step(climb)
        if plant.slack:
            assert plant.payload_position == pytest.approx(start, abs=1e-9)  # stays put
        heights.append(plant.payload_position[2])
    assert not plant.slack and max(heights) > 0.5  # lifted off, hanging from the cable


def test_the_drone_reaching_the_ground_is_a_crash():
    plant = SlungPlant(PlantConfig(), dynamics.initial_state((0.0, 0.0, 1.1)))
    with pytest.raises(PlantCrash, match="reached the ground"):
        for _ in range(2000):
            plant.step(np.zeros(4))
    assert plant.drone_position[2] > 0.0  # the last state before the crash is kept


def test_a_payload_that_would_hang_below_the_ground_starts_resting_on_it():
    plant = SlungPlant(PlantConfig(), dynamics.initial_state((0.2, 0.0, 0.5), (0.3, -0.1)))
    assert plant.slack and plant.tension == 0.0
    assert plant.payload_position == pytest.approx([0.5, -0.1, 0.075])
    assert plant.payload_velocity == pytest.approx([0.0, 0.0, 0.0])


def test_a_drone_starting_on_the_ground_is_refused():
    with pytest.raises(ValueError, match="initial_drone_position"):
        SlungPlant(PlantConfig(), dynamics.initial_state((0.0, 0.0, 0.0)))


def test_a_batch_equals_single_plants_through_slack_jerk_and_ground():
    params = SlungParams()
    starts = [
        ((0.0, 0.0, 0.5), (0.3, 0.0)),
        ((0.0, 0.0, 1.1), (0.0, 0.0)),
        ((0.0, 0.0, 0.6), (0.0, 0.2)),
    ]
    throttles = np.array([0.8, 0.612, 0.7])
    singles = [
        SlungPlant(PlantConfig(params), dynamics.initial_state(d, payload_offset=o))
        for d, o in starts
    ]
    batch = BatchPlant(
        PlantConfig(params),
        np.stack([dynamics.initial_state(d, payload_offset=o) for d, o in starts], axis=1),
    )
    saw_slack = set()
    for _ in range(1500):
        batch.step(np.tile(throttles, (4, 1)))
        for i, plant in enumerate(singles):
            plant.step(np.full(4, throttles[i]))
            if plant.slack:
                saw_slack.add(i)
            assert batch.state[:, i] == pytest.approx(plant.state, abs=1e-12)
            assert batch.payload_position[:, i] == pytest.approx(plant.payload_position, abs=1e-12)
            assert bool(batch.slack[i]) == bool(plant.slack)
    assert saw_slack == {0, 2}
    assert not np.any(batch.failed)


SLOPE = 0.1  # a 10 % slope along x


def resting_on_slope(friction: float) -> SlungPlant:
    """Return a fixed drone whose payload rests, slack, on the slope z = 0.1 x, 0.3 m along x."""
    ground = Ground(friction=friction, terrain=Terrain(slope=(SLOPE, 0.0)))
    config = PlantConfig(SlungParams(fixed_drone=True), ground=ground)
    return SlungPlant(config, dynamics.initial_state((0.0, 0.0, 0.5), payload_offset=(0.3, 0.0)))


def test_a_payload_resting_on_a_slope_sits_on_it_and_friction_above_the_slope_holds_it():
    plant = resting_on_slope(friction=0.5)  # μ = 0.5 > tan α = 0.1: static
    assert plant.slack and plant.payload_position[2] == pytest.approx(0.3 * SLOPE + 0.075)
    start = plant.payload_position.copy()
    for _ in range(500):
        plant.step(np.zeros(4))
    assert plant.payload_position == pytest.approx(start, abs=1e-9)


def test_a_payload_on_a_frictionless_slope_slides_down_it_at_g_sin_alpha():
    plant = resting_on_slope(friction=0.0)
    start = plant.payload_position.copy()
    t = 0.5
    for _ in range(int(t * 1000)):
        plant.step(np.zeros(4))
    alpha = math.atan(SLOPE)
    along = 0.5 * G * math.sin(alpha) * t**2  # down the incline, from rest
    moved = plant.payload_position - start
    assert moved[0] == pytest.approx(-along * math.cos(alpha), rel=0.01)
    assert moved[2] == pytest.approx(-along * math.sin(alpha), rel=0.01)
    floor = SLOPE * plant.payload_position[0] + 0.075
    assert plant.payload_position[2] == pytest.approx(floor, abs=1e-9)  # on the ground


def test_the_drone_crashes_on_a_mound_at_the_mound_height_not_the_base():
    mound = Terrain(mounds=((0.0, 0.0, 0.5, 1.0),))
    config = PlantConfig(ground=Ground(terrain=mound))
    plant = SlungPlant(config, dynamics.initial_state((0.0, 0.0, 1.6)))
    with pytest.raises(PlantCrash, match="under it"):
        for _ in range(2000):
            plant.step(np.zeros(4))
    assert 0.5 < plant.drone_position[2] < 0.55  # the last state before it hit the top
    with pytest.raises(ValueError, match="below the ground"):
        SlungPlant(config, dynamics.initial_state((0.0, 0.0, 0.45)))


def test_the_tuners_batch_refuses_uneven_ground():
    config = PlantConfig(ground=Ground(terrain=Terrain(slope=(SLOPE, 0.0))))
    state = np.tile(dynamics.initial_state((0.0, 0.0, 1.5))[:, None], (1, 3))
    with pytest.raises(ValueError, match="flat ground"):
        BatchPlant(config, state)


def test_a_slack_batch_column_that_crashes_is_held_where_one_plant_raises():
    """A drone falling on the payload that rests on the ground: the crash of a slack column."""
    starts = [dynamics.initial_state((0.0, 0.0, 0.6)), dynamics.initial_state((0.0, 0.0, 1.1))]
    throttles = np.array([[0.0, 0.612]] * 4)  # column 0 falls; column 1 about hovers
    batch = BatchPlant(PlantConfig(), np.stack(starts, axis=1))
    falling, hovering = (SlungPlant(PlantConfig(), s) for s in starts)
    assert batch.slack.tolist() == [True, False] and falling.slack
    held = None
    for _ in range(2000):
        before = falling.state.copy()
        try:
            falling.step(throttles[:, 0])
        except PlantCrash:
            held = before
            break
        batch.step(throttles)
        hovering.step(throttles[:, 1])
        assert not batch.failed[0]
    assert held is not None, "the falling drone never reached the ground"
    batch.step(throttles)  # the step that crashes column 0
    hovering.step(throttles[:, 1])
    assert batch.failed.tolist() == [True, False]
    assert not batch.slack[0]  # held as failed, no longer flown
    np.testing.assert_allclose(batch.state[:, 0], held, rtol=0, atol=1e-12)
    np.testing.assert_allclose(batch.state[:, 1], hovering.state, rtol=0, atol=1e-12)
