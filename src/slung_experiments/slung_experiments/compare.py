"""``slung compare``: tune IO, FO and SMC with one objective over several seeds, fly, report.

Thesis ch. 6. For each controller and seed: PSO on the scenario (``slung tune``'s code,
checkpointed) until the thesis's stall rule, the iteration cap only as a safety. Then, as Dask
tasks, flights of the start gains (Table 6.1; the hand-set SMC gains) and of every tuned gain set
through the core closed loop under three conditions — nominal, a 10 ms feedback delay on the motion
capture on top of its own 10 ms (``compare_graph.delayed``; thesis §6.1.1: the flight tests' delay,
the IMU not delayed), and Dryden gusts on drone and payload — and, unless ``graph=False``, each
controller's representative gains (its seed of lowest cost) through the ROS graph (``slung run``)
for bags and the per-run reports. Beside them, the rows of ``compare_graph`` — the payload LQI on
the EKF's estimate and IO with a ZVD shaper — flown through the graph for every seed under the same
conditions and a LiDAR blackout, and the LQI fed the payload's truth in the core loop. The report
gives the median and spread over seeds, and calls one controller better than another only when the
spread separates them. Everything lands in one directory with ``compare.md`` and ``compare.json``
(``runs``: one entry per tuning; ``graph_rows`` and ``truth_rows``: one per row and seed).
``tunings`` (an earlier ``compare.json``) flies that file's tuned gains instead of tuning again.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
import json
import pathlib
import time
from typing import Any

import numpy as np

from slung_analysis.core.metrics import hold_drift, step_metrics
from slung_bringup.core.scenario import Scenario
from slung_experiments.compare_figures import plot_compare
from slung_experiments.compare_graph import (
    FEEDBACK_DELAY_S,
    GRAPH_ROWS,
    TRUTH_CONDITIONS,
    delayed,
    fly_graph_rows,
    truth_scenario,
)
from slung_experiments.compare_markdown import compare_markdown
from slung_experiments.compare_stats import (
    CONDITIONS,
    HOLD_WINDOW_S,
    aggregate,
    fo_versus_io,
    headline,
)
from slung_experiments.graph_tasks import GraphJob, run_graph_jobs
from slung_experiments.tune import (
    TuneOutcome,
    convergence_plot,
    default_config,
    read_gains_yaml,
    tune,
    tuning_problem,
    write_gains_yaml,
)
from slung_sim.core.wind import WindConfig
from slung_tuning.cluster import cluster_threads, describe
from slung_tuning.objective import chattering
from slung_tuning.pso import PsoConfig, PsoResult
from slung_tuning.tuning import TuningProblem

MODES = ("io", "fo", "smc")


#: The robustness gusts: zero-mean Dryden turbulence, σ 1 m/s horizontal / 0.5 m/s vertical,
#: L = 5 m at V = 2 m/s (τ = 2.5 s), linear drag 0.3 N s/m on the drone and 0.2 N s/m on the
#: payload.
GUST = WindConfig(
    sigma_horizontal=1.0,
    sigma_vertical=0.5,
    length_scale=5.0,
    airspeed=2.0,
    drone_drag=0.3,
    payload_drag=0.2,
    seed=11,
)


def condition_definitions() -> dict[str, Any]:
    """Return what each robustness condition changes (``compare.json``; in a study's key)."""
    return {
        "delay_10ms": f"+{FEEDBACK_DELAY_S * 1e3:g} ms on the motion capture's transport "
        "delay (the IMU is on board and not delayed)",
        "gust": dict(GUST.__dict__),
        "blackout": "no LiDAR return for 2 s from 0.5 s after the step (graph rows only: "
        "the core loop of IO, FO and SMC does not read the LiDAR)",
    }


def condition_problem(problem: TuningProblem, condition: str) -> TuningProblem:
    """``problem`` under one robustness condition."""
    if condition == "nominal":
        return problem
    if condition == "delay_10ms":
        return delayed(problem)
    if condition == "gust":
        return replace(problem, wind=GUST)
    raise ValueError(f"unknown condition '{condition}', expected one of {CONDITIONS}")


def flight_metrics(
    problem: TuningProblem, gains: dict[str, float], with_series: bool = True
) -> tuple[dict[str, Any], dict[str, np.ndarray] | None]:
    """Fly ``gains`` once; return step metrics, swing, drift, objective, chattering, series.

    A Dask task of ``run_compare``; ``with_series=False`` leaves the time series on the worker.
    """
    record, objective = problem.simulate(gains, record_every=1)
    a = record.arrays()
    t, payload, drone, setpoint = a["time"], a["payload"], a["drone"], a["setpoint"]
    targets = problem.targets
    metrics: dict[str, Any] = {
        "cost": float(objective.cost()),
        "settling_time_s": [None if np.isnan(v) else float(v) for v in objective.settling_times()],
    }
    for i, axis in enumerate(("x", "y")):
        m = step_metrics(
            t, payload[:, i], targets.initial[i], targets.target[i], targets.step_time[i]
        )
        metrics[axis] = m.as_dict()
    hold = t >= t[-1] - HOLD_WINDOW_S
    error = drone[hold, :2] - setpoint[hold, :2]
    metrics["drift_m"] = {
        axis: float(np.max(np.abs(error[:, i]))) for i, axis in enumerate(("x", "y"))
    }
    metrics["payload_drift_m"] = hold_drift(t, payload[:, :2], targets.target[:2], HOLD_WINDOW_S)
    metrics["max_swing_deg"] = float(np.degrees(np.max(a["swing"])))
    metrics["hold_swing_deg"] = float(np.degrees(np.max(a["swing"][hold])))
    metrics["attitude_sse"] = [float(v) for v in objective.attitude_sse]
    metrics["chattering"] = chattering(
        a["torque"], problem.plant.dt, problem.controller.torque_limit
    )
    return metrics, (a if with_series else None)


def run_compare(
    scenario: Scenario,
    out: pathlib.Path,
    iterations: int,
    swarm: int | None,
    seeds: list[int],
    client,
    graph: bool = True,
    modes: tuple[str, ...] = MODES,
    base_domain: int = 1,
    overrides: tuple[str, ...] = (),
    rows: tuple[str, ...] = GRAPH_ROWS,
    tunings: pathlib.Path | None = None,
    threads: int | None = None,
) -> dict[str, Any]:
    """Tune every controller for every seed, fly, report; returns the ``compare.json`` mapping.

    ``rows``: the graph rows to fly (none without ``graph``); ``tunings``: an earlier
    ``compare.json`` whose tunings are taken instead of running PSO; ``threads``: the cluster's
    threads this comparison may fill (default: all of them).
    """
    started = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    problems = {mode: tuning_problem(scenario, mode) for mode in modes}
    if tunings is None:
        outcomes = tune_all(problems, out, iterations, swarm, seeds, client, threads)
    else:
        outcomes = read_tunings(tunings, modes, seeds)
    chosen = {m: min(seeds, key=lambda s: outcomes[(m, s)].result.best_cost) for m in modes}
    for mode in modes:
        write_gains_yaml(
            out / f"gains-{mode}.yaml",
            mode,
            outcomes[(mode, chosen[mode])].gains,
            gains_comment(outcomes[(mode, chosen[mode])], chosen[mode]),
        )
    convergence_plot(
        {f"{m.upper()} seed {s}": o.result.history for (m, s), o in outcomes.items()},
        out / "convergence.png",
    )
    flights, series = fly_all(problems, outcomes, chosen, client)
    runs = [
        run_entry(mode, seed, outcomes[(mode, seed)], flights[(mode, seed)])
        for mode in modes
        for seed in seeds
    ]
    rows = rows if graph else ()
    if "lqi" in rows and "smc" in modes:
        rows = (*rows, "smc (graph)")  # the LQI's drift target, in the same gusts
    tuned: dict[str, dict[int, dict[str, float]]] = {}
    for (m, s), outcome in outcomes.items():
        tuned.setdefault(m, {})[s] = outcome.gains
    graph_rows = (
        fly_graph_rows(
            scenario,
            out,
            rows,
            seeds,
            tuned,
            GUST,
            client,
            base_domain + len(modes),
            overrides,
        )
        if rows
        else []
    )
    truth_rows = fly_truth_rows(scenario, seeds, client, overrides) if "lqi" in rows else []
    row_names = tuple(dict.fromkeys(r["controller"] for r in graph_rows + truth_rows))
    summary = {
        "scenario": scenario.name,
        "seeds": list(seeds),
        "iterations_cap": iterations,
        "stall_rule": {
            "iterations": PsoConfig().stall_iterations,
            "tolerance": PsoConfig().tolerance,
        },
        "cluster": describe(client),
        "tunings_from": None if tunings is None else str(tunings),
        "runs": runs,
        "graph_rows": graph_rows,
        "truth_rows": truth_rows,
        "aggregate": aggregate(runs + graph_rows + truth_rows, modes + row_names),
        "fo_versus_io": fo_versus_io(runs) if {"io", "fo"} <= set(modes) else None,
        "representative_seed": chosen,
        "start_flights": {m: flights[(m, None)] for m in modes},
        "graph_runs": graph_check(scenario, out, modes, client, base_domain, overrides)
        if graph
        else {},
        "conditions": condition_definitions(),
    }
    summary["wall_time_s"] = time.perf_counter() - started
    (out / "compare.json").write_text(json.dumps(summary, indent=2, default=float))
    plot_compare(series, out, modes, problems)
    (out / "compare.md").write_text(compare_markdown(summary, modes))
    return summary


def tune_all(
    problems: dict[str, TuningProblem],
    out: pathlib.Path,
    iterations: int,
    swarm: int | None,
    seeds: list[int],
    client,
    threads: int | None = None,
) -> dict[tuple[str, int], TuneOutcome]:
    """PSO for every (controller, seed), side by side, each checkpointed (a stopped run resumes).

    Separate tunings use the cluster's ``threads`` (default: all) better than a split swarm
    (the Python between the compiled kernels costs a swarm step the same for 50 particles as
    for 100), so they go to separate tunings first, and only the threads left over split a
    swarm.
    """
    jobs = [(mode, seed) for mode in problems for seed in seeds]
    threads = threads or cluster_threads(client)
    side_by_side = min(threads, len(jobs))
    blocks = max(1, threads // side_by_side)

    def one(job: tuple[str, int]) -> TuneOutcome:
        mode, seed = job
        return tune(
            problems[mode],
            mode,
            default_config(iterations, swarm, seed),
            client,
            out / f"tune-{mode}-seed{seed}.checkpoint.json",
            blocks=blocks,
            label=f"{mode} seed {seed}",
        )

    print(f"slung compare: {len(jobs)} tunings, {side_by_side} at a time", flush=True)
    with ThreadPoolExecutor(side_by_side) as pool:
        return dict(zip(jobs, pool.map(one, jobs)))


def read_tunings(
    path: pathlib.Path, modes: tuple[str, ...], seeds: list[int]
) -> dict[tuple[str, int], TuneOutcome]:
    """Return an earlier ``compare.json``'s tunings, as ``tune_all`` would have returned them."""
    runs = {(r["controller"], r["seed"]): r for r in json.loads(path.read_text())["runs"]}
    missing = [(m, s) for m in modes for s in seeds if (m, s) not in runs]
    if missing:
        raise ValueError(f"{path} has no tuning of {missing}")
    outcomes = {}
    for m in modes:
        for s in seeds:
            r = runs[(m, s)]
            result = PsoResult(
                best=np.array(list(r["gains"].values())),
                best_cost=r["history"][-1],
                iterations=r["iterations"],
                reason=r["stop_reason"],
                history=r["history"],
                stopped_by=r["stopped_by"],
                elapsed_s=r["wall_time_s"],
            )
            outcomes[(m, s)] = TuneOutcome(
                m,
                list(r["gains"]),
                result,
                r["initial_cost"],
                r["gains"],
                r["wall_time_s"],
                r["evaluations"],
            )
    return outcomes


def fly_truth_rows(
    scenario: Scenario, seeds: list[int], client, overrides: tuple[str, ...]
) -> list[dict[str, Any]]:
    """Row ``lqi (truth)``: the LQI fed the payload's true offset, core loop, as the graph's."""
    jobs = {}
    for seed in seeds:
        for condition in TRUTH_CONDITIONS:
            problem = tuning_problem(
                truth_scenario(scenario, seed, condition, GUST, overrides), "lqi"
            )
            gains = problem.controller.gains.to_flat()
            jobs[(seed, condition)] = client.submit(
                flight_metrics, problem, gains, False, pure=False
            )
    done = dict(zip(jobs, client.gather(list(jobs.values()))))
    return [
        {
            "controller": "lqi (truth)",
            "seed": seed,
            "conditions": {c: headline(done[(seed, c)][0]) for c in TRUTH_CONDITIONS},
        }
        for seed in seeds
    ]


def gains_comment(outcome: TuneOutcome, seed: int) -> str:
    """Return the header of a compare's gains file: where the gains come from."""
    r = outcome.result
    return (
        f"slung compare, seed {seed} (the best of the compare's seeds): cost {r.best_cost:.4f} "
        f"(start {outcome.initial_cost:.4f}), {r.iterations} iterations, {r.reason}"
    )


def fly_all(problems, outcomes, chosen, client):
    """Fly start and tuned gains under every condition as Dask tasks.

    Returns the metrics per (controller, seed) — seed None: the start gains — and the time
    series of the representative (best) seed's flights, for the figures (the others' stay on
    the workers).
    """
    jobs = {}
    for mode, problem in problems.items():
        seeds = [None] + [s for (m, s) in outcomes if m == mode]
        for seed in seeds:
            gains = (
                problem.controller.gains.to_flat()
                if seed is None
                else outcomes[(mode, seed)].gains
            )
            for condition in CONDITIONS:
                keep = seed == chosen[mode]
                jobs[(mode, seed, condition)] = client.submit(
                    flight_metrics, condition_problem(problem, condition), gains, keep, pure=False
                )
    done = dict(zip(jobs, client.gather(list(jobs.values()))))
    flights: dict[tuple[str, int | None], dict[str, Any]] = {}
    series = {}
    for (mode, seed, condition), (metrics, arrays) in done.items():
        flights.setdefault((mode, seed), {})[condition] = metrics
        if arrays is not None:
            series[(mode, "tuned", condition)] = arrays
    return flights, series


def run_entry(mode: str, seed: int, outcome: TuneOutcome, flights: dict[str, Any]) -> dict:
    """One tuning of ``compare.json``'s ``runs``: how it stopped and what its gains fly."""
    r = outcome.result
    return {
        "controller": mode,
        "seed": seed,
        "iterations": r.iterations,
        "stopped_by": r.stopped_by,
        "stop_reason": r.reason,
        "initial_cost": outcome.initial_cost,
        **headline(flights["nominal"]),
        "wall_time_s": outcome.wall_time_s,
        "evaluations": outcome.evaluations,
        "history": r.history,
        "gains": outcome.gains,
        "conditions": {c: headline(flights[c]) for c in CONDITIONS},
        "flights": flights,
    }


def graph_check(
    scenario: Scenario,
    out: pathlib.Path,
    modes: tuple[str, ...],
    client,
    base_domain: int,
    overrides: tuple[str, ...] = (),
) -> dict[str, Any]:
    """``slung run`` with each controller's representative gains, as Dask tasks (own domains)."""
    jobs = []
    for mode in modes:
        _, gains = read_gains_yaml(out / f"gains-{mode}.yaml")
        sets = [*overrides, f"controller.mode={mode}"]
        sets += [f"controller.{k}={v!r}" for k, v in gains.items()]
        jobs.append(GraphJob(scenario.name, str(out / f"run-{mode}"), tuple(sets)))
        print(f"slung compare: slung run {scenario.name} with the {mode} gains -> run-{mode}")
    return dict(zip(modes, run_graph_jobs(client, jobs, base_domain)))
