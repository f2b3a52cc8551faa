"""Plant core against independent physics: conservation, exact period, equilibria, signs."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import ellipk

from slung_model import dynamics
from slung_model.actuation import QDroneActuation
from slung_model.dynamics import SlungParams
from slung_sim.core import dynamics_kernels
from slung_sim.core.batch import BatchPlant
from slung_sim.core.cable import Ground
from slung_sim.core.plant import PlantConfig, PlantModelError, SlungPlant

RIG = SlungParams(
    payload_mass=0.65, cable_length=1.71, damping=0.0, fixed_drone=True
)  # thesis eq. 4.16


def run(plant: SlungPlant, seconds: float, throttle, record=None):
    """Step ``plant`` for ``seconds``; optionally record ``record(plant)`` after every step."""
    out = []
    for _ in range(int(round(seconds / plant.config.dt))):
        plant.step(throttle)
        if record is not None:
            out.append(record(plant))
    return np.array(out)


def upward_crossings(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Return the times where y crosses zero upward, linearly interpolated."""
    idx = np.nonzero((y[:-1] < 0.0) & (y[1:] >= 0.0))[0]
    return t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])


def test_energy_is_conserved_in_the_fixed_drone_rig_without_damping():
    plant = SlungPlant(
        PlantConfig(RIG),
        dynamics.initial_state(
            (0, 0, 2.0), payload_offset=(0.3, 0.65), payload_relative_velocity=(0.4, 0.0)
        ),
    )
    e0 = plant.energy
    energy = run(plant, 10.0, np.zeros(4), lambda p: p.energy)
    swing_energy = (
        RIG.payload_mass * RIG.gravity * RIG.cable_length
    )  # scale of the exchanged energy
    assert np.max(np.abs(energy - e0)) / swing_energy < 1e-6


def test_energy_is_conserved_in_free_fall_with_swing_and_zero_thrust():
    params = SlungParams(damping=0.0)
    # In free fall the payload circles the drone on a great circle at constant relative speed; slow
    # enough that in 10 s it swings from 30° through the bottom to 27° on the other side (it cannot
    # pass the horizontal, where the rigid-cable coordinates end).
    state = dynamics.initial_state(
        (0, 0, 100.0),
        payload_offset=(0.4, -0.3),
        drone_velocity=(0.5, 0.0, 0.0),
        payload_relative_velocity=(-0.08, 0.06),
        angular_velocity=(0.3, -0.2, 0.5),
    )
    plant = SlungPlant(PlantConfig(params, ground=Ground(enabled=False)), state)  # 490 m fall
    e0 = plant.energy
    energy = run(plant, 10.0, np.zeros(4), lambda p: p.energy)
    # relative to the energy of the swing itself (the part a wrong model would distort), not to the
    # fall
    relative_speed_sq = 0.08**2 + 0.06**2
    swing_scale = 0.5 * params.payload_mass * relative_speed_sq
    assert np.max(np.abs(energy - e0)) / swing_scale < 1e-6
    assert plant.drone_position[2] < 100.0 - 0.5 * 9.81 * 10.0**2 * 0.99  # it really fell


def test_rig_swings_with_the_exact_large_amplitude_period():
    plant = SlungPlant(
        PlantConfig(RIG), dynamics.initial_state((0, 0, 2.0), payload_offset=(0.0, 0.65))
    )
    trace = run(plant, 22.0, np.zeros(4), lambda p: (p.time, p.state[4]))
    crossings = upward_crossings(trace[:, 0], trace[:, 1])
    measured = np.mean(np.diff(crossings))
    theta0 = math.asin(0.65 / 1.71)
    exact = 4.0 * math.sqrt(1.71 / 9.81) * ellipk(math.sin(theta0 / 2.0) ** 2)
    assert len(crossings) >= 7
    assert abs(measured - exact) / exact < 0.002
    # and it is measurably longer than the small-angle period the wrong model would give
    assert measured > 2.0 * math.pi * math.sqrt(1.71 / 9.81) * 1.005


def test_small_amplitude_period_matches_the_linear_pendulum():
    plant = SlungPlant(
        PlantConfig(RIG), dynamics.initial_state((0, 0, 2.0), payload_offset=(0.01, 0.0))
    )
    trace = run(plant, 12.0, np.zeros(4), lambda p: (p.time, p.state[3]))
    measured = np.mean(np.diff(upward_crossings(trace[:, 0], trace[:, 1])))
    assert measured == pytest.approx(2.0 * math.pi * math.sqrt(1.71 / 9.81), rel=1e-4)


def test_damping_makes_the_swing_decay_and_the_cable_length_holds():
    params = SlungParams(
        payload_mass=0.65, cable_length=1.71, damping=0.0073 * 20, fixed_drone=True
    )
    plant = SlungPlant(
        PlantConfig(params), dynamics.initial_state((0, 0, 2.0), payload_offset=(0.0, 0.65))
    )
    record = run(
        plant,
        20.0,
        np.zeros(4),
        lambda p: (p.energy, np.linalg.norm(p.payload_position - p.drone_position), p.swing_angle),
    )
    energy, length, angle = record.T
    assert np.all(np.diff(energy) <= 1e-12)  # dissipation never adds energy
    assert np.max(np.abs(angle[-2000:])) < 0.8 * np.max(np.abs(angle[:2000]))
    assert np.max(np.abs(length - 1.71)) < 1e-9


def test_matches_an_independent_cartesian_constraint_model():
    """Same system written as two Cartesian bodies with an explicit tension (index-reduced DAE)."""
    params = SlungParams(damping=0.05)
    big_m, m, length, b, g = 1.1, 0.175, 1.0, 0.05, 9.81
    force = np.array([0.8, -0.5, 13.0])

    def cartesian(_t, y):
        rd, vd, rp, vp = y[0:3], y[3:6], y[6:9], y[9:12]
        d, dv = rp - rd, vp - vd
        gvec = np.array([0, 0, -g])
        fd = force + b * dv + big_m * gvec
        fp = -b * dv + m * gvec
        # d·(ap - ad) + |dv|² = 0 with ap = (fp - T n)/m, ad = (fd + T n)/M, n = d/L
        n = d / length
        rel_free = fp / m - fd / big_m
        tension = (d @ rel_free + dv @ dv) / ((1 / m + 1 / big_m) * (d @ n))
        return np.concatenate([vd, (fd + tension * n) / big_m, vp, (fp - tension * n) / m])

    offset = np.array([0.3, -0.2])
    h = math.sqrt(length**2 - offset @ offset)
    rd0, rp0 = np.array([0, 0, 2.0]), np.array([offset[0], offset[1], 2.0 - h])
    vp0 = np.array([0.2, 0.1, (offset @ np.array([0.2, 0.1])) / h])
    sol = solve_ivp(
        cartesian, (0, 3.0), np.concatenate([rd0, np.zeros(3), rp0, vp0]), rtol=1e-11, atol=1e-12
    )

    state = dynamics.initial_state(
        (0, 0, 2.0), payload_offset=offset, payload_relative_velocity=(0.2, 0.1)
    )
    plant = SlungPlant(PlantConfig(params), state)
    for _ in range(3000):
        plant.step(np.zeros(4), drone_force=force)
    assert np.allclose(plant.drone_position, sol.y[0:3, -1], atol=1e-8)
    assert np.allclose(plant.payload_position, sol.y[6:9, -1], atol=1e-8)


def test_tension_at_rest_is_the_payload_weight_and_the_constraint_force_is_along_the_cable():
    plant = SlungPlant(PlantConfig(), dynamics.initial_state())
    plant.step(np.full(4, QDroneActuation().hover_throttle(1.275)))
    assert plant.tension == pytest.approx(0.175 * 9.81, rel=1e-12)
    swinging = SlungPlant(
        PlantConfig(RIG), dynamics.initial_state((0, 0, 2.0), payload_offset=(0.0, 0.65))
    )
    # released from rest at angle θ0: T = m g cos θ0
    assert swinging.tension == pytest.approx(
        0.65 * 9.81 * math.cos(math.asin(0.65 / 1.71)), rel=1e-12
    )


def test_hover_throttle_holds_the_drone_within_a_millimetre():
    act = QDroneActuation()
    plant = SlungPlant(PlantConfig(), dynamics.initial_state((0.0, 0.0, 1.1)))
    u = np.full(4, act.hover_throttle(1.1 + 0.175))
    positions = run(plant, 5.0, u, lambda p: p.drone_position.copy())
    assert u[0] == pytest.approx(0.612, abs=1e-3)
    assert np.max(np.abs(positions - [0.0, 0.0, 1.1])) < 1e-3


@pytest.mark.parametrize(
    "axis, motors_faster, moves_towards",
    [
        ("roll", (2, 3), (1, -1.0)),  # thesis §6.1.2.3: motors 3, 4 faster -> +roll -> towards -y
        ("pitch", (0, 2), (0, +1.0)),  # motors 1, 3 faster -> +pitch -> towards +x
    ],
)
def test_torque_signs_move_the_drone_as_the_thesis_says(axis, motors_faster, moves_towards):
    act = QDroneActuation()
    hover = act.hover_throttle(1.275)
    u = np.full(4, hover)
    u[list(motors_faster)] += 0.002
    others = [i for i in range(4) if i not in motors_faster]
    u[others] -= 0.002
    wrench = act.wrench_from_throttle(u)
    index = 1 if axis == "roll" else 2
    assert wrench[index] > 0.0  # it is a positive torque about that axis
    plant = SlungPlant(PlantConfig(), dynamics.initial_state())
    run(plant, 0.3, u)
    axis_index, sign = moves_towards
    assert sign * plant.drone_position[axis_index] > 1e-4
    rate = plant.angular_velocity[index - 1]
    assert rate > 0.0  # positive body rate about that axis


def test_positive_yaw_torque_turns_the_drone_counter_clockwise():
    act = QDroneActuation()
    u = np.full(4, act.hover_throttle(1.275))
    u[[0, 3]] += 0.01
    u[[1, 2]] -= 0.01
    plant = SlungPlant(PlantConfig(), dynamics.initial_state())
    run(plant, 0.2, u)
    assert plant.angular_velocity[2] > 0.0


def test_thrust_pushing_the_drone_down_faster_than_g_slackens_the_cable():
    upside_down = (0.0, 1.0, 0.0, 0.0)  # 180° about x: thrust points down
    plant = SlungPlant(PlantConfig(), dynamics.initial_state((0, 0, 3.0), quaternion=upside_down))
    assert not plant.slack
    plant.step(np.full(4, 0.3))
    assert plant.slack and plant.tension == 0.0  # the cable carries nothing now
    assert plant.drone_acceleration[2] < -9.81
    run(plant, 0.01, np.full(4, 0.3))
    assert plant.slack_count == 11


def test_zero_thrust_free_fall_keeps_the_cable_taut_only_through_the_swing():
    plant = SlungPlant(PlantConfig(SlungParams(damping=0.0)), dynamics.initial_state())
    plant.step(np.zeros(4))
    assert abs(plant.tension) < 1e-9  # free fall, no swing: no tension, not flagged slack
    assert not plant.slack


def test_a_batch_steps_exactly_like_single_plants():
    rng = np.random.default_rng(4)
    n = 6
    states = [
        dynamics.initial_state(
            payload_offset=rng.uniform(-0.3, 0.3, 2),
            payload_relative_velocity=rng.uniform(-0.5, 0.5, 2),
            angular_velocity=rng.uniform(-0.5, 0.5, 3),
        )
        for _ in range(n)
    ]
    throttles = rng.uniform(0.55, 0.68, (4, n))
    batch = BatchPlant(PlantConfig(), np.stack(states, axis=1))
    singles = [SlungPlant(PlantConfig(), s) for s in states]
    for _ in range(300):
        batch.step(throttles)
        for i, plant in enumerate(singles):
            plant.step(throttles[:, i])
    for i, plant in enumerate(singles):
        assert np.allclose(batch.state[:, i], plant.state, rtol=0, atol=1e-12)
        assert batch.tension[i] == pytest.approx(plant.tension, abs=1e-12)
        assert batch.drone_acceleration[:, i] == pytest.approx(plant.drone_acceleration, abs=1e-9)


@pytest.mark.parametrize("substeps", [1, 3])
def test_one_vehicle_compiled_step_equals_the_python_float_path(substeps):
    """The plant's compiled one-vehicle step against ``dynamics.rk4_rows`` run by Python."""
    rng = np.random.default_rng(8)
    params = SlungParams()
    for _ in range(40):
        state = dynamics.initial_state(
            drone_position=rng.uniform(-1.0, 1.0, 3) + (0.0, 0.0, 2.0),
            payload_offset=rng.uniform(-0.4, 0.4, 2),
            drone_velocity=rng.uniform(-1.0, 1.0, 3),
            payload_relative_velocity=rng.uniform(-0.8, 0.8, 2),
            quaternion=rng.normal((1.0, 0.0, 0.0, 0.0), 0.1),
            angular_velocity=rng.uniform(-1.0, 1.0, 3),
        )
        thrust = float(rng.uniform(5.0, 20.0))
        torque, drone_f, payload_f = (tuple(rng.normal(0.0, 0.3, 3).tolist()) for _ in "abc")
        h = 1e-3 / substeps
        rows = state.tolist()
        for _ in range(substeps):
            rows, _ = dynamics.rk4_rows(
                rows, h, thrust, torque, drone_f, payload_f, params, math.sqrt
            )
        qdd, tension = dynamics.drone_driven_acceleration(
            rows, thrust, drone_f, payload_f, params, math.sqrt
        )
        out = dynamics_kernels.vehicle_step(
            state,
            h,
            substeps,
            thrust,
            torque,
            drone_f,
            payload_f,
            dynamics_kernels.params_tuple(params),
        )
        assert out[:17].tolist() == rows
        assert out[17:20].tolist() == list(qdd[:3]) and out[20] == tension


def test_a_batch_column_that_leaves_the_model_is_held_and_the_others_fly_on():
    """The compiled step gives NaN (it cannot raise) for a cable past horizontal: held, flagged."""
    states = [
        dynamics.initial_state(payload_offset=(0.1, 0.0)),
        dynamics.initial_state(payload_offset=(0.999, 0.0), payload_relative_velocity=(30.0, 0)),
        dynamics.initial_state(payload_offset=(0.0, -0.2)),
    ]
    batch = BatchPlant(PlantConfig(), np.stack(states, axis=1))
    singles = [SlungPlant(PlantConfig(), states[i]) for i in (0, 2)]
    throttle = np.full((4, 3), 0.6)
    held = batch.state[:, 1].copy()
    for _ in range(50):
        batch.step(throttle)
        for plant in singles:
            plant.step(throttle[:, 0])
    assert batch.failed.tolist() == [False, True, False]
    assert np.array_equal(batch.state[:, 1], held)  # its last valid state (the start)
    for column, plant in zip((0, 2), singles):
        assert np.allclose(batch.state[:, column], plant.state, rtol=0, atol=1e-12)
    with pytest.raises(PlantModelError):  # one vehicle on the float path raises instead
        single = SlungPlant(PlantConfig(), states[1])
        single.step(throttle[:, 1])


def test_the_kernel_cache_moves_when_any_of_its_sources_changes(tmp_path):
    """A stale kernel is never loaded: the cache directory is keyed by every source's bytes."""
    import numba

    from slung_sim.core.dynamics_kernels import cache_options

    first, second = tmp_path / "kernels.py", tmp_path / "law.py"
    first.write_text("KERNEL = 1\n")
    second.write_text("LAW = 1\n")
    previous = numba.config.CACHE_DIR
    try:
        assert cache_options([first, second])["cache"] is True
        before = numba.config.CACHE_DIR
        second.write_text("LAW = 2\n")  # an edit in a source other than the kernels' own file
        cache_options([first, second])
        after = numba.config.CACHE_DIR
    finally:
        numba.config.CACHE_DIR = previous
    assert before != after
    assert {pathlib.Path(d).parent for d in (before, after)} == {tmp_path / "__pycache__"}


def test_bad_inputs_are_rejected_without_touching_the_state():
    plant = SlungPlant(PlantConfig(), dynamics.initial_state())
    before = plant.state.copy()
    with pytest.raises(ValueError):
        plant.step([0.6, float("nan"), 0.6, 0.6])
    assert np.array_equal(plant.state, before) and plant.step_count == 0


@pytest.mark.parametrize(
    "field, value",
    [
        ("cable_length", 0.0),
        ("cable_length", -1.0),
        ("drone_mass", -0.1),
        ("payload_mass", 0.0),
        ("damping", -0.01),
        ("inertia_x", float("nan")),
    ],
)
def test_out_of_range_parameters_are_named(field, value):
    with pytest.raises(ValueError, match=field):
        SlungParams(**{field: value}).validate()
