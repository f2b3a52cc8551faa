"""The tuner's batched closed loop against single runs; SMC chattering, gusts, delay."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from slung_control.core.gains import DEFAULT_GAINS
from slung_control.core.smc import saturation
from slung_sim.core.wind import DrydenWind, WindConfig
from slung_tuning.closed_loop import LoopRecord
from slung_tuning.objective import FAILED_COST, chattering
from slung_tuning.testing import thesis_step_problem


def start_vector(mode):
    names = DEFAULT_GAINS[mode].tunable_names(mode)
    flat = DEFAULT_GAINS[mode].to_flat()
    return names, np.array([flat[n] for n in names])


def fly_batch_and_singles(problem, names, particles):
    flat = {n: particles[:, j].copy() for j, n in enumerate(names)}
    batch_record = LoopRecord(every=1)
    batch = problem.loop(flat, batch=len(particles))
    batch.run(problem.duration, [batch_record])
    singles = []
    for row in particles:
        record = LoopRecord(every=1)
        problem.loop({n: float(v) for n, v in zip(names, row)}).run(problem.duration, [record])
        singles.append(np.asarray(record.payload))
    return np.asarray(batch_record.payload), singles, batch


@pytest.mark.parametrize("mode", ["io", "fo", "smc"])
def test_batched_swarm_equals_single_runs(mode):
    problem = thesis_step_problem(mode, duration=2.0, step_time=0.5)
    names, start = start_vector(mode)
    rng = np.random.default_rng(5)
    particles = start * rng.uniform(0.8, 1.2, (3, len(names)))
    if mode == "fo":  # orders across integer boundaries: different section counts per column
        particles[1, names.index("x_xi")] = 1.3
        particles[2, names.index("z_zeta")] = 0.45
    batch, singles, _ = fly_batch_and_singles(problem, names, particles)
    for i, single in enumerate(singles):
        np.testing.assert_allclose(batch[:, :, i], single, rtol=0, atol=1e-9)
        assert np.abs(single[-1] - single[0]).max() > 0.05  # the vehicle really moved
    costs = problem.evaluate(names, particles)
    np.testing.assert_allclose(
        costs, [problem.evaluate_one(names, p) for p in particles], rtol=1e-9
    )


def test_a_batch_in_gusts_with_drag_equals_single_runs():
    """Each column's own drag (its own velocities) through the batch's compiled plant step."""
    gusts = WindConfig(
        mean=(1.5, -0.5, 0.0),
        sigma_horizontal=0.8,
        sigma_vertical=0.3,
        drone_drag=0.2,
        payload_drag_area=0.02,
        seed=3,
    )
    problem = replace(thesis_step_problem("io", duration=1.5, step_time=0.5), wind=gusts)
    names, start = start_vector("io")
    particles = start * np.random.default_rng(6).uniform(0.8, 1.2, (3, len(names)))
    batch, singles, loop = fly_batch_and_singles(problem, names, particles)
    for i, single in enumerate(singles):
        np.testing.assert_allclose(batch[:, :, i], single, rtol=0, atol=1e-9)
    assert not loop.sim.plant.failed.any()
    assert np.ptp(batch[:, 0, 0] - batch[:, 0, 1]) > 1e-4  # the columns fly apart


def test_a_diverging_particle_is_flagged_and_leaves_the_others_alone():
    problem = thesis_step_problem("io", duration=3.0, step_time=0.5)
    names, start = start_vector("io")
    particles = np.stack([start, start.copy()])
    particles[1, names.index("roll_kp")] = -5.0  # positive attitude feedback: it tumbles
    particles[1, names.index("pitch_kp")] = -5.0
    batch, singles, loop = fly_batch_and_singles_allow_failure(problem, names, particles)
    assert loop.sim.plant.failed.tolist() == [False, True]
    np.testing.assert_allclose(batch[:, :, 0], singles, rtol=0, atol=1e-9)
    costs = problem.evaluate(names, particles)
    assert costs[1] == FAILED_COST and costs[0] < 100.0
    assert problem.evaluate_one(names, particles[1]) == FAILED_COST


def fly_batch_and_singles_allow_failure(problem, names, particles):
    flat = {n: particles[:, j].copy() for j, n in enumerate(names)}
    record = LoopRecord(every=1)
    loop = problem.loop(flat, batch=len(particles))
    loop.run(problem.duration, [record])
    single = LoopRecord(every=1)
    problem.loop({n: float(v) for n, v in zip(names, particles[0])}).run(
        problem.duration, [single]
    )
    return np.asarray(record.payload), np.asarray(single.payload), loop


def test_smc_sign_law_chatters_and_the_boundary_layer_removes_it():
    problem = thesis_step_problem("smc", duration=12.0, step_time=2.0)
    base = DEFAULT_GAINS["smc"].to_flat()
    variation = {}
    for label, widths in (
        ("sign", {"position_boundary": 0.0, "attitude_boundary": 0.0}),
        ("layer", {}),
    ):
        record, objective = problem.simulate(dict(base, **widths), record_every=1)
        c = chattering(
            np.asarray(record.torque), problem.plant.dt, problem.controller.torque_limit
        )
        variation[label] = np.asarray(c["torque_total_variation_per_s"])
        if label == "layer":
            assert np.all(np.isfinite(objective.settling_times()[:2]))  # x and y settle
    assert variation["sign"].sum() > 3.0 * variation["layer"].sum()
    assert (
        variation["sign"][2] > 10.0 * variation["layer"][2]
    )  # yaw: the surface is reached and held


def test_saturation_with_zero_width_is_the_sign_function():
    assert (
        saturation(0.3, 0.0) == 1.0
        and saturation(-1e-9, 0.0) == -1.0
        and saturation(0.0, 0.0) == 0.0
    )
    assert saturation(0.05, 0.1) == 0.5 and saturation(-2.0, 1.0) == -1.0


def test_dryden_turbulence_has_the_stationary_sigma_and_correlation_time():
    config = WindConfig(
        sigma_horizontal=1.5,
        sigma_vertical=0.5,
        length_scale=4.0,
        airspeed=2.0,
        drone_drag=0.1,
        seed=3,
    )
    wind = DrydenWind(config, dt=0.05)
    samples = []
    for _ in range(400_000):  # 10 000 correlation times: σ to ~1 %
        samples.append(wind.turbulence.copy())
        wind.advance()
    w = np.asarray(samples)
    np.testing.assert_allclose(w.std(axis=0), [1.5, 1.5, 0.5], rtol=0.04)
    lag = int(round(config.length_scale / config.airspeed / 0.05))  # one time constant L/V
    correlation = np.mean(w[:-lag, 0] * w[lag:, 0]) / np.mean(w[:, 0] ** 2)
    assert correlation == pytest.approx(np.exp(-1.0), abs=0.05)
    drone_f, payload_f = wind.forces(np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(drone_f, 0.1 * wind.air_velocity)
    np.testing.assert_array_equal(payload_f, 0.0)


def test_feedback_delay_shows_the_controller_data_that_many_steps_old():
    problem = thesis_step_problem("io", duration=0.1, step_time=0.05)
    delayed = replace(problem, feedback_delay_steps=10).loop({})
    seen = []
    for _ in range(30):
        out = delayed.sim.outputs
        feedback = delayed._feedback(out)
        seen.append(None if feedback is None else feedback.time_ns)
        delayed.sim.step(np.full(4, 0.3))
    assert seen[:10] == [None] * 10
    assert seen[10:] == [k * 1_000_000 for k in range(20)]


def test_io_mode_checks_array_orders_too():
    problem = thesis_step_problem("io", duration=0.01)
    problem.config_for({"x_zeta": np.ones(3)}).validate()
    with pytest.raises(ValueError, match="x_zeta"):
        problem.config_for({"x_zeta": np.array([1.0, 0.9, 1.0])}).validate()


def test_the_objective_of_a_batch_through_slack_cables_equals_each_vehicle_s():
    """The compiled objective reads slack columns' payload from the plant's free states."""
    from types import SimpleNamespace

    from slung_model import dynamics
    from slung_sim.core.batch import BatchPlant
    from slung_sim.core.plant import PlantConfig, SlungPlant
    from slung_tuning.compiled import BatchStepObjective
    from slung_tuning.objective import StepObjective, StepTargets

    starts = [
        ((0.0, 0.0, 0.5), (0.3, 0.0)),
        ((0.0, 0.0, 1.1), (0.0, 0.0)),
        ((0.0, 0.0, 0.6), (0.0, 0.2)),
    ]
    states = [dynamics.initial_state(d, payload_offset=o) for d, o in starts]
    throttles = np.array([0.8, 0.612, 0.7])
    batch = BatchPlant(PlantConfig(), np.stack(states, axis=1))
    singles = [SlungPlant(PlantConfig(), s) for s in states]
    targets = StepTargets((0.0, 0.0, 0.0), (0.05, 0.05, 1.0), (0.0, 0.0, 0.0))
    objectives = [BatchStepObjective(targets, 1.5)] + [
        StepObjective(targets, 1.5) for _ in range(3)
    ]
    saw_slack = False
    for _ in range(1500):
        batch.step(np.tile(throttles, (4, 1)))
        objectives[0].observe(SimpleNamespace(sim=SimpleNamespace(plant=batch)), None, None)
        saw_slack |= bool(batch.slack.any())
        for i, plant in enumerate(singles):
            plant.step(np.full(4, throttles[i]))
            objectives[i + 1].observe(
                SimpleNamespace(sim=SimpleNamespace(plant=plant)), None, None
            )
    assert saw_slack
    for i, single in enumerate(objectives[1:]):
        np.testing.assert_allclose(objectives[0].max_swing[i], single.max_swing, atol=1e-12)
        np.testing.assert_allclose(
            objectives[0].attitude_sse[:, i], single.attitude_sse, atol=1e-12
        )
        np.testing.assert_array_equal(objectives[0].last_outside[:, i], single.last_outside)
