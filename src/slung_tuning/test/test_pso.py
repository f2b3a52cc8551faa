"""The PSO core against pyswarms on Rosenbrock and Rastrigin, its seeding, checkpoint resume."""

from __future__ import annotations

import numpy as np
import pyswarms  # a test dependency (requirements/test.txt), installed by every set-up
import pytest

from slung_tuning.pso import ParticleSwarm, PsoConfig, SwarmState

DIM, SWARM, ITERATIONS, SEEDS = 10, 100, 500, range(12)
#: Clerc-Kennedy coefficients for both libraries, and pyswarms' default (periodic) boundary
#: handling.
W, C = 0.7298, 1.49618


def rosenbrock(x):
    return np.sum(100.0 * (x[:, 1:] - x[:, :-1] ** 2) ** 2 + (1.0 - x[:, :-1]) ** 2, axis=1)


def rastrigin(x):
    return 10.0 * x.shape[1] + np.sum(x**2 - 10.0 * np.cos(2.0 * np.pi * x), axis=1)


def ours(f, bound, seed, boundary="periodic"):
    config = PsoConfig(
        swarm_size=SWARM,
        max_iterations=ITERATIONS,
        stall_iterations=ITERATIONS,
        seed=seed,
        boundary=boundary,
    )
    return ParticleSwarm(-bound * np.ones(DIM), bound * np.ones(DIM), config).run(f).best_cost


def theirs(f, bound, seed):
    np.random.seed(seed)  # pyswarms has no seed argument
    optimizer = pyswarms.single.GlobalBestPSO(
        n_particles=SWARM,
        dimensions=DIM,
        options={"c1": C, "c2": C, "w": W},
        bounds=(-bound * np.ones(DIM), bound * np.ones(DIM)),
    )
    cost, _ = optimizer.optimize(f, iters=ITERATIONS, verbose=False)
    return cost


@pytest.mark.parametrize(
    "f, bound", [(rosenbrock, 5.0), (rastrigin, 5.12)], ids=["rosenbrock", "rastrigin"]
)
def test_reaches_the_known_minimum_as_close_as_pyswarms_with_the_same_budget(f, bound):
    mine = np.median([ours(f, bound, s) for s in SEEDS])
    reference = np.median([theirs(f, bound, s) for s in SEEDS])
    # both minima are 0: the median best cost is the distance to it. Rastrigin's local minima lie
    # ~1 apart, so "as close" allows one basin; Rosenbrock's valley is continuous: 25 %.
    slack = 1.0 if f is rastrigin else 0.25 * reference
    assert mine <= reference + slack, (mine, reference)
    assert mine < (3.0 if f is rastrigin else 5.0)  # far below a random point's cost (~1e2 .. 1e5)


def test_reflecting_bounds_stay_inside_and_still_minimize():
    lower, upper = np.array([1.0, -3.0]), np.array([4.0, 2.0])
    seen = []

    def shifted_sphere(x):
        seen.append(x.copy())
        return np.sum((x - np.array([1.0, 0.5])) ** 2, axis=1)  # minimum on the lower x bound

    result = ParticleSwarm(lower, upper, PsoConfig(swarm_size=20, max_iterations=80, seed=2)).run(
        shifted_sphere
    )
    everything = np.concatenate(seen)
    assert np.all(everything >= lower) and np.all(everything <= upper)
    np.testing.assert_allclose(
        result.best, [1.0, 0.5], atol=1e-2
    )  # the stall rule stops at 1e-3 in cost


def test_same_seed_same_run_and_a_resumed_run_equals_the_uninterrupted_one(tmp_path):
    bounds = (-5.0 * np.ones(4), 5.0 * np.ones(4))
    config = PsoConfig(swarm_size=12, max_iterations=15, stall_iterations=100, seed=7)
    full = ParticleSwarm(*bounds, config).run(rosenbrock)
    again = ParticleSwarm(*bounds, config).run(rosenbrock)
    assert full.history == again.history and np.array_equal(full.best, again.best)
    checkpoint = tmp_path / "swarm.json"
    interrupted = PsoConfig(swarm_size=12, max_iterations=6, stall_iterations=100, seed=7)
    ParticleSwarm(*bounds, interrupted).run(rosenbrock, checkpoint)
    assert SwarmState.load(checkpoint).iteration == 6
    resumed = ParticleSwarm(*bounds, config).run(rosenbrock, checkpoint)
    assert resumed.history == full.history and np.array_equal(resumed.best, full.best)
    other = ParticleSwarm(*bounds, PsoConfig(swarm_size=12, max_iterations=15, seed=8)).run(
        rosenbrock
    )
    assert other.history != full.history


def test_thesis_stop_rule_and_the_start_particle():
    calls = []

    def flat(x):
        calls.append(len(x))
        return np.ones(len(x))

    result = ParticleSwarm(np.zeros(3), np.ones(3), PsoConfig(max_iterations=100)).run(flat)
    assert result.iterations == 20 and "20 iterations" in result.reason
    assert result.stopped_by == "stall"
    assert calls[0] == 30  # min(100, 10 * 3)
    start = np.array([0.2, 0.4, 0.6])
    result = ParticleSwarm(
        np.zeros(3), np.ones(3), PsoConfig(max_iterations=1), initial=start
    ).run(lambda x: np.sum((x - start) ** 2, axis=1))
    assert result.best_cost == 0.0 and np.array_equal(result.best, start)
    assert result.stopped_by == "cap" and result.iterations == 1


def test_bad_configuration_is_rejected_with_its_name():
    with pytest.raises(ValueError, match="boundary"):
        PsoConfig(boundary="bounce")
    with pytest.raises(ValueError, match="upper"):
        ParticleSwarm(np.zeros(2), np.array([1.0, 0.0]))
    with pytest.raises(ValueError, match="swarm_size"):
        PsoConfig(swarm_size=1)


def test_a_resumed_search_reports_the_time_of_every_run_that_made_it(tmp_path):
    # a clock that advances one second per reading: the search's time is then a count
    ticks = iter(range(10_000))

    def clock() -> float:
        return float(next(ticks))

    bounds = (-5.0 * np.ones(2), 5.0 * np.ones(2))
    checkpoint = tmp_path / "swarm.json"
    first = PsoConfig(swarm_size=6, max_iterations=3, stall_iterations=100, seed=1)
    interrupted = ParticleSwarm(*bounds, first).run(rosenbrock, checkpoint, clock=clock)
    assert SwarmState.load(checkpoint).elapsed_s == interrupted.elapsed_s > 0.0
    more = PsoConfig(swarm_size=6, max_iterations=6, stall_iterations=100, seed=1)
    resumed = ParticleSwarm(*bounds, more).run(rosenbrock, checkpoint, clock=clock)
    # the resumed run's own readings: one at its start, one after each of its 3 iterations
    assert resumed.elapsed_s == interrupted.elapsed_s + 4.0 - 1.0


def test_the_start_costs_of_the_given_rows_survive_a_resume(tmp_path):
    """The given particles' costs at the start (the tuner's default-gains cost) are kept."""
    start = np.array([[0.2, 0.4, 0.6], [0.9, 0.1, 0.5]])

    def distance(x):
        return np.sum((x - 0.5) ** 2, axis=1)

    checkpoint = tmp_path / "swarm.json"
    first = ParticleSwarm(np.zeros(3), np.ones(3), PsoConfig(max_iterations=2), initial=start)
    result = first.run(distance, checkpoint)
    np.testing.assert_allclose(result.start_costs, distance(start), rtol=0, atol=1e-15)
    more = ParticleSwarm(np.zeros(3), np.ones(3), PsoConfig(max_iterations=4), initial=start)
    assert more.run(distance, checkpoint).start_costs == result.start_costs
