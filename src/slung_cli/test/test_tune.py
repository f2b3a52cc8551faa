"""``slung tune`` / ``compare`` on short flights: the scenario's problem, outputs load back."""

from __future__ import annotations

from dataclasses import replace
import json

import matplotlib.image
import numpy as np
import pytest

from slung_analysis.core.metrics import step_metrics
from slung_bringup.core.scenario import load_scenario
from slung_cli.main import main
from slung_cli.testing import SHORT_STEP, set_arguments
from slung_control.core.gains import DEFAULT_GAINS, TABLE_6_1
from slung_experiments.compare import condition_problem
from slung_experiments.compare_graph import condition_settings, row_settings
from slung_experiments.compare_markdown import swing_limited_time
from slung_experiments.compare_stats import aggregate, better_beyond_spread
from slung_experiments.tune import load_bounds, read_gains_yaml, tuning_problem

SHORT = SHORT_STEP


def test_the_problem_is_the_scenario_the_graph_flies():
    problem = tuning_problem(
        load_scenario("thesis_step", ["plant.cable_length=1.4", "controller.x_kp=1.5"]), "fo"
    )
    assert problem.plant.params.cable_length == 1.4
    assert problem.controller.mode == "fo" and problem.controller.gains.x.kp == 1.5
    assert problem.controller.gains.y == TABLE_6_1["fo"].y
    assert problem.targets.step_time == (5.0, 5.0, 0.0)
    assert problem.targets.target == pytest.approx((1.0, 1.0, 1.3 - 1.4))
    assert problem.duration == 30.0


def test_online_settling_time_equals_the_reports_step_metrics():
    problem = tuning_problem(load_scenario("thesis_step", ["duration=15"]), "io")
    record, objective = problem.simulate(record_every=1)
    a = record.arrays()
    t = problem.targets
    for i in range(3):
        m = step_metrics(a["time"], a["payload"][:, i], t.initial[i], t.target[i], t.step_time[i])
        online = objective.settling_times()[i]
        if m.settling_time_s is None:
            assert np.isnan(online)
        else:
            assert online == pytest.approx(m.settling_time_s, abs=1e-9)
    assert np.isfinite(
        objective.settling_times()[:2]
    ).all()  # x and y settle within 10 s of the step


def test_bounds_cover_the_tunable_gains_and_hold_the_start_gains():
    for mode, count in (("io", 15), ("fo", 24), ("smc", 20)):
        names, lower, upper = load_bounds(mode)
        assert names == DEFAULT_GAINS[mode].tunable_names(mode) and len(names) == count
        start = DEFAULT_GAINS[mode].to_flat()
        assert all(lo <= start[n] <= hi for n, lo, hi in zip(names, lower, upper)), mode


def tune_smc(out, *cluster: str) -> int:
    """Run ``slung tune`` for the SMC on the SHORT flight: 6 particles, 2 iterations."""
    overrides = set_arguments(SHORT)
    return main(
        [
            "tune",
            "--controller",
            "smc",
            "--swarm",
            "6",
            "--iterations",
            "2",
            *cluster,
            *overrides,
            "--out",
            str(out),
        ]
    )


def test_tune_writes_the_gains_of_its_best_cost(tmp_path):
    out = tmp_path / "gains.yaml"
    code = tune_smc(out, "--workers", "2")
    assert code == 0
    info = json.loads((tmp_path / "tune.json").read_text())
    assert info["iterations"] == 2 and info["swarm_size"] == 6
    mode, gains = read_gains_yaml(out)
    assert mode == "smc" and set(gains) == set(DEFAULT_GAINS["smc"].to_flat())
    # the written gains, flown again on their own, cost what the tuner reported for its best
    problem = tuning_problem(load_scenario("thesis_step", SHORT), "smc")
    names = sorted(gains)
    flown = problem.evaluate_one(names, np.array([gains[n] for n in names]))
    assert flown == pytest.approx(info["best_cost"], rel=1e-9)
    assert info["history"][-1] == pytest.approx(info["best_cost"], rel=1e-12)
    assert info["best_cost"] < info["initial_cost"]  # this seed improves on the start in 2 steps
    image = matplotlib.image.imread(tmp_path / "convergence.png")
    assert (image[..., :3].std(axis=(0, 1)) > 0.01).all()
    resumed = tune_smc(out, "--workers", "1")
    assert (
        resumed == 0
        and json.loads((tmp_path / "tune.json").read_text())["history"] == info["history"]
    )


def test_tune_rejects_an_unknown_override(capsys):
    assert main(["tune", "--controller", "io", "--set", "controller.no_such_gain=1"]) == 2
    assert "no_such_gain" in capsys.readouterr().err


def test_better_beyond_spread_needs_every_seed_to_win():
    assert better_beyond_spread([1.0, 2.0], [3.0, 4.0]) == "a"
    assert better_beyond_spread([3.0, 4.0], [1.0, 2.0]) == "b"
    assert better_beyond_spread([1.0, 3.0], [2.0, 4.0]) == "overlap"
    assert better_beyond_spread([1.0, None], [2.0, 3.0]) == "overlap"  # never settled: worst
    assert better_beyond_spread([2.0, 3.0], [None, None]) == "a"


def test_compare_over_seeds_lists_every_tuning_and_flies_what_it_reports(tmp_path):
    overrides = set_arguments(SHORT)
    code = main(
        [
            "compare",
            "--controllers",
            "io",
            "fo",
            "--seeds",
            "2",
            "--seed",
            "4",
            "--swarm",
            "3",
            "--iterations",
            "1",
            "--no-graph",
            "--workers",
            "2",
            *overrides,
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 0
    summary = json.loads((tmp_path / "compare.json").read_text())
    runs = summary["runs"]
    assert [(r["controller"], r["seed"]) for r in runs] == [
        ("io", 4),
        ("io", 5),
        ("fo", 4),
        ("fo", 5),
    ]
    for r in runs:
        assert r["stopped_by"] == "cap" and r["iterations"] == 1  # 1 < the 20-iteration stall
        assert r["cost"] == pytest.approx(min(r["history"]), rel=1e-9)  # float path vs batch
        assert r["cost"] <= r["initial_cost"]
        problem = tuning_problem(load_scenario("thesis_step", SHORT), r["controller"])
        names = sorted(r["gains"])
        flown = problem.evaluate_one(names, np.array([r["gains"][n] for n in names]))
        assert flown == pytest.approx(r["cost"], rel=1e-9)
        assert r["settling_x_s"] == r["flights"]["nominal"]["x"]["settling_time_s"]
    for mode in ("io", "fo"):
        costs = [r["cost"] for r in runs if r["controller"] == mode]
        stats = summary["aggregate"][mode]["nominal"]["cost"]
        assert (stats["min"], stats["max"]) == (min(costs), max(costs))
        best = min((r for r in runs if r["controller"] == mode), key=lambda r: r["cost"])
        assert summary["representative_seed"][mode] == best["seed"]
        assert read_gains_yaml(tmp_path / f"gains-{mode}.yaml")[1] == pytest.approx(best["gains"])
    io_costs = [r["cost"] for r in runs if r["controller"] == "io"]
    fo_costs = [r["cost"] for r in runs if r["controller"] == "fo"]
    expected = (
        "FO"
        if max(fo_costs) < min(io_costs)
        else "IO"
        if max(io_costs) < min(fo_costs)
        else "overlap"
    )
    assert summary["fo_versus_io"]["nominal"]["cost"] == expected
    assert "seeds 4, 5" in (tmp_path / "compare.md").read_text()
    again = tmp_path / "again"
    code = main(
        [
            "compare",
            "--controllers",
            "io",
            "--seeds",
            "2",
            "--seed",
            "4",
            "--no-graph",
            "--tunings",
            str(tmp_path / "compare.json"),
            *overrides,
            "--out",
            str(again),
        ]
    )
    assert code == 0
    reflown = json.loads((again / "compare.json").read_text())
    for old, new in zip(runs[:2], reflown["runs"]):
        assert (new["controller"], new["seed"]) == (old["controller"], old["seed"])
        assert new["gains"] == old["gains"] and new["history"] == old["history"]
        assert new["cost"] == pytest.approx(old["cost"], rel=1e-9)  # the gains fly the same cost


def test_compare_reads_no_tuning_it_does_not_have(tmp_path):
    (tmp_path / "compare.json").write_text(json.dumps({"runs": []}))
    code = main(
        ["compare", "--controllers", "io", "--seeds", "1", "--no-graph", "--out", str(tmp_path)]
        + ["--tunings", str(tmp_path / "compare.json"), *set_arguments(SHORT)]
    )
    assert code == 1


def test_the_swing_limited_bound_is_bang_bang_at_g_tan_theta():
    a = 9.81 * np.tan(np.radians(2.5))
    t = swing_limited_time(np.sqrt(2.0), 2.5)
    assert 2 * 0.5 * a * (t / 2) ** 2 == pytest.approx(np.sqrt(2.0))  # two halves of the move
    assert t == pytest.approx(3.63, abs=0.005)  # 1.41 m at 2.5°: 3.6 s


def test_the_delay_condition_is_the_same_in_the_core_loop_and_the_graph():
    """10 ms more on the motion capture (thesis §6.1.1) in both; nothing else changes."""
    scenario = load_scenario("thesis_step", SHORT)
    problem = tuning_problem(scenario, "lqi")
    core = condition_problem(problem, "delay_10ms")
    graph = tuning_problem(
        load_scenario("thesis_step", SHORT + condition_settings("delay_10ms", scenario, None)),
        "lqi",
    )
    assert core.sensors == graph.sensors and core.controller == graph.controller
    assert core.sensors.mocap_delay == pytest.approx(0.02)  # the simulator's 10 ms + 10 ms
    assert core.controller.pose_wait == pytest.approx(problem.controller.pose_wait + 0.01)
    unchanged = replace(core.sensors, mocap_delay=problem.sensors.mocap_delay)
    assert unchanged == problem.sensors  # the IMU's timing and every noise as nominal


def test_graph_conditions_and_rows_are_what_they_say():
    scenario = load_scenario("thesis_step", ["step_time=3.0"])
    assert condition_settings("blackout", scenario, None) == ["vlp16.blackout=[3.5,5.5]"]
    assert condition_settings("nominal", scenario, None) == []
    with pytest.raises(ValueError, match="unknown condition"):
        condition_settings("fog", scenario, None)
    with pytest.raises(ValueError, match="tune io"):
        row_settings("io+zvd", None)
    assert "trajectory.shaper=zvd" in row_settings("io+zvd", {"x_kp": 1.0})
    load_scenario("thesis_step", row_settings("io+zvd", {"x_kp": 1.0}))  # every key is known
    load_scenario("thesis_step", row_settings("lqi", None))


def test_aggregate_leaves_out_figures_a_row_lacks_and_counts_a_failed_flight_worst():
    runs = [
        {"controller": "lqi", "conditions": {"nominal": {"max_swing_deg": 2.0}}},
        {"controller": "lqi", "conditions": {"nominal": {"max_swing_deg": 3.0}}},
        {"controller": "lqi", "conditions": {"nominal": {"error": "slung run exited with 1"}}},
    ]
    stats = aggregate(runs, ("lqi",))["lqi"]["nominal"]
    assert set(stats) == {"max_swing_deg"}  # no cost: the graph rows have no objective
    assert stats["max_swing_deg"]["median"] == 3.0 and stats["max_swing_deg"]["max"] is None
