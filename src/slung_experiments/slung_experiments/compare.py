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
import math
import pathlib
import threading
import time
from typing import Any

import numpy as np

from slung_analysis.core.metrics import hold_drift, step_metrics
from slung_analysis.core.thesis import TABLE_7_1
from slung_bringup.core.scenario import Scenario
from slung_control.core.gains import TABLE_6_1
from slung_experiments.compare_graph import (
    FEEDBACK_DELAY_S,
    GRAPH_ROWS,
    TRUTH_CONDITIONS,
    delayed,
    fly_graph_rows,
    truth_scenario,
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
CONDITIONS = ("nominal", "delay_10ms", "gust")
HOLD_WINDOW_S = 10.0  # drift is measured over the last 10 s (the hold after the step)
_PLOTTING = threading.Lock()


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


#: The per-run figures ``compare.md`` aggregates over seeds (all: lower is better).
HEADLINE = (
    "cost",
    "settling_x_s",
    "settling_y_s",
    "overshoot_x_pct",
    "overshoot_y_pct",
    "max_swing_deg",
    "attitude_sse",
    "payload_drift_m",
)


def headline(metrics: dict[str, Any]) -> dict[str, float | None]:
    """Return the ``HEADLINE`` figures of one flight (settling None: never in the 2 % band)."""
    return {
        "cost": metrics["cost"],
        "settling_x_s": metrics["x"]["settling_time_s"],
        "settling_y_s": metrics["y"]["settling_time_s"],
        "overshoot_x_pct": metrics["x"]["overshoot_pct"],
        "overshoot_y_pct": metrics["y"]["overshoot_pct"],
        "max_swing_deg": metrics["max_swing_deg"],
        "attitude_sse": float(sum(metrics["attitude_sse"])),
        "payload_drift_m": metrics["payload_drift_m"],
    }


def spread(values: list[float | None]) -> dict[str, float | None]:
    """Median, min and max over seeds; a never-settled run (None) counts as the worst."""
    finite = [math.inf if v is None else float(v) for v in values]
    stats = {
        "median": float(np.median(finite)),
        "min": min(finite),
        "max": max(finite),
        "n": len(finite),
    }
    return {k: (None if isinstance(v, float) and math.isinf(v) else v) for k, v in stats.items()}


def aggregate(runs: list[dict[str, Any]], modes) -> dict[str, Any]:
    """Per controller and condition, the ``spread`` of every ``HEADLINE`` figure over seeds.

    A controller's conditions are those its runs were flown under; a figure none of its flights
    has (the graph rows have no objective) is left out; a failed flight counts as the worst.
    """
    table: dict[str, Any] = {}
    for mode in modes:
        own = [r["conditions"] for r in runs if r["controller"] == mode]
        table[mode] = {
            condition: {
                key: spread([f[condition].get(key) for f in own])
                for key in HEADLINE
                if any(key in f[condition] for f in own)
            }
            for condition in own[0]
        }
    return table


def better_beyond_spread(a: list[float | None], b: list[float | None]) -> str:
    """Return ``"a"`` if every seed of a beats every seed of b, ``"b"`` if reversed, or overlap."""
    worst = [math.inf if v is None else v for v in a], [math.inf if v is None else v for v in b]
    if max(worst[0]) < min(worst[1]):
        return "a"
    if max(worst[1]) < min(worst[0]):
        return "b"
    return "overlap"


def fo_versus_io(runs: list[dict[str, Any]]) -> dict[str, dict[str, str]]:
    """Per condition and figure: ``"FO"``, ``"IO"`` (better on every seed) or ``"overlap"``."""
    labels = {"a": "FO", "b": "IO", "overlap": "overlap"}
    verdict = {}
    for condition in CONDITIONS:
        values = {
            m: [r["conditions"][condition] for r in runs if r["controller"] == m]
            for m in ("fo", "io")
        }
        verdict[condition] = {
            key: labels[
                better_beyond_spread(
                    [v[key] for v in values["fo"]], [v[key] for v in values["io"]]
                )
            ]
            for key in HEADLINE
        }
    return verdict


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


def plot_compare(series, out: pathlib.Path, modes, problems) -> None:
    """Thesis figs. 6.9-6.12 and 6.17-6.19 for the tuned controllers, and the robustness runs.

    One figure set at a time (pyplot's state is the process's; ``slung study`` compares several
    plants at once).
    """
    with _PLOTTING:
        _plot_compare(series, out, modes, problems)


def _plot_compare(series, out: pathlib.Path, modes, problems) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def nominal(mode):
        return series[(mode, "tuned", "nominal")]

    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for i, axis in enumerate(("x", "y", "z")):
        for mode in modes:
            a = nominal(mode)
            axes[i].plot(a["time"], a["drone"][:, i], label=mode.upper())
        axes[i].plot(a["time"], a["setpoint"][:, i], "k--", lw=1, label="setpoint")
        (
            axes[i].set_ylabel(f"drone {axis} [m]" + (" (ENU, up)" if axis == "z" else "")),
            axes[i].grid(True),
        )
    axes[0].legend(loc="lower right")
    axes[-1].set_xlabel("sim time [s]")
    fig.suptitle("Drone position, tuned controllers (cf. thesis figs. 6.9, 6.17)")
    _save(fig, out / "drone_position.png", plt)
    for i, axis in enumerate(("x", "y")):
        fig, ax = plt.subplots(figsize=(8, 4))
        for mode in modes:
            a = nominal(mode)
            ax.plot(a["time"], a["payload"][:, i], label=mode.upper())
        t = problems[modes[0]].targets
        band = 0.02 * abs(t.target[i] - t.initial[i])
        ax.axhspan(t.target[i] - band, t.target[i] + band, color="g", alpha=0.2, label="2 % band")
        (
            ax.set_xlabel("sim time [s]"),
            ax.set_ylabel(f"payload {axis} [m]"),
            ax.grid(True),
            ax.legend(),
        )
        figs = "6.10, 6.18" if axis == "x" else "6.11, 6.19"
        ax.set_title(f"Payload {axis}, tuned controllers (cf. thesis figs. {figs})")
        _save(fig, out / f"payload_{axis}.png", plt)
    fig, ax = plt.subplots(figsize=(8, 4))
    for mode in modes:
        a = nominal(mode)
        ax.plot(a["time"], np.degrees(a["swing"]), label=mode.upper())
    ax.set_xlabel("sim time [s]"), ax.set_ylabel("swing [deg]"), ax.grid(True), ax.legend()
    ax.set_title("Payload swing, tuned controllers (cf. thesis fig. 6.12)")
    _save(fig, out / "swing_angle.png", plt)
    fig, axes = plt.subplots(
        len(modes), 1, figsize=(8, 2.6 * len(modes)), sharex=True, squeeze=False
    )
    for row, mode in enumerate(modes):
        ax = axes[row, 0]
        for condition in CONDITIONS:
            a = series[(mode, "tuned", condition)]
            ax.plot(a["time"], a["drone"][:, 0] - a["setpoint"][:, 0], label=condition, lw=0.8)
        ax.set_ylabel(f"{mode.upper()} x error [m]"), ax.grid(True)
    axes[0, 0].legend(loc="upper right")
    axes[-1, 0].set_xlabel("sim time [s]")
    fig.suptitle("Drone x drift under delay and gusts (cf. thesis §6.3)")
    _save(fig, out / "robustness_x.png", plt)
    fig, axes = plt.subplots(
        len(modes), 1, figsize=(8, 2.6 * len(modes)), sharex=True, squeeze=False
    )
    for row, mode in enumerate(modes):
        a = series[(mode, "tuned", "nominal")]
        axes[row, 0].plot(a["time"], np.asarray(a["torque"])[:, 0], lw=0.5, label="roll torque")
        axes[row, 0].set_ylabel(f"{mode.upper()} τx [N m]"), axes[row, 0].grid(True)
    axes[-1, 0].set_xlabel("sim time [s]")
    fig.suptitle("Roll torque commands (cf. thesis fig. 6.23, chattering)")
    _save(fig, out / "torque_roll.png", plt)


def _save(fig, path: pathlib.Path, plt) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _fmt(v, digits=2, unit=""):
    return "—" if v is None else f"{v:.{digits}f}{unit}"


def _spread_cell(stats: dict[str, Any] | None, digits: int, scale: float = 1.0) -> str:
    """``median [min–max]``; a never-settled value shows as ``never``, a figure not flown ``—``."""
    if stats is None:
        return "—"

    def one(v):
        return "never" if v is None else f"{v * scale:.{digits}f}"

    if stats["n"] == 1:
        return one(stats["median"])
    return f"{one(stats['median'])} [{one(stats['min'])}–{one(stats['max'])}]"


HEADLINE_LABELS = {
    "cost": ("cost", 2),
    "settling_x_s": ("settling x [s]", 2),
    "settling_y_s": ("settling y [s]", 2),
    "overshoot_x_pct": ("overshoot x [%]", 1),
    "overshoot_y_pct": ("overshoot y [%]", 1),
    "max_swing_deg": ("max swing [°]", 1),
    "attitude_sse": ("attitude SSE", 2),
    "payload_drift_m": ("payload drift [cm]", 1),
}


def compare_markdown(summary: dict[str, Any], modes) -> str:
    """Return the comparison report (Markdown)."""
    sections = (
        _header_section,
        _tuning_section,
        _spread_section,
        _payload_section,
        _verdict_section,
        _gains_section,
        _table_7_1_section,
        _robustness_section,
        _chattering_section,
        _graph_section,
    )
    lines: list[str] = []
    for section in sections:
        lines += section(summary, modes)
    lines += [
        "Figures (representative seed per controller): `convergence.png` (every tuning), "
        "`drone_position.png` (figs. 6.9/6.17), `payload_x.png` (6.10/6.18), `payload_y.png` "
        "(6.11/6.19), `swing_angle.png` (6.12), `robustness_x.png`, `torque_roll.png` (6.23).",
        "",
    ]
    return "\n".join(lines)


def _representative(summary, mode) -> dict[str, Any]:
    seed = summary["representative_seed"][mode]
    return next(r for r in summary["runs"] if r["controller"] == mode and r["seed"] == seed)


def _header_section(summary, modes) -> list[str]:
    c, stall = summary["cluster"], summary["stall_rule"]
    return [
        f"# Controller comparison on `{summary['scenario']}`, seeds "
        f"{', '.join(map(str, summary['seeds']))}",
        "",
        "Produced by `slung compare` (see README); every number below comes from that run. "
        f"Each controller is tuned once per seed until the thesis's stall rule (best cost "
        f"changed < {stall['tolerance']:g} relative over {stall['iterations']} iterations) or "
        f"the safety cap of {summary['iterations_cap']} iterations. Wall time of this run "
        f"{summary['wall_time_s'] / 60:.1f} min on {c['workers']} Dask worker(s), "
        f"{c['threads']} thread(s) ({c['machine']}); a tuning's own wall time below includes the "
        "earlier runs its checkpoint was resumed from."
        + (
            f" This run tuned nothing: it flew the tunings of `{summary['tunings_from']}`."
            if summary.get("tunings_from")
            else ""
        ),
        "",
    ]


def _tuning_section(summary, modes) -> list[str]:
    lines = [
        "## Tuning runs (PSO, objective eq. 6.46)",
        "",
        "| controller | seed | iterations | stopped by | start cost | tuned cost | wall time |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in summary["runs"]:
        lines.append(
            f"| {r['controller'].upper()} | {r['seed']} | {r['iterations']} | {r['stopped_by']} "
            f"| {r['initial_cost']:.3f} | {r['cost']:.3f} | {r['wall_time_s'] / 60:.1f} min |"
        )
    return lines + [
        "",
        "The start gains (Table 6.1 for IO/FO, slung's hand-set SMC gains) are one particle of "
        "every initial swarm, so a tuned cost is never above its start cost.",
        "",
    ]


def _spread_section(summary, modes) -> list[str]:
    n = len(summary["seeds"])
    lines = [
        f"## Tuned controllers over {n} seed(s): median [min–max]",
        "",
        "| controller | condition | " + " | ".join(v[0] for v in HEADLINE_LABELS.values()) + " |",
        "|---|---|" + "---|" * len(HEADLINE_LABELS),
    ]
    for mode, conditions in summary["aggregate"].items():
        for condition, stats in conditions.items():
            cells = [
                _spread_cell(stats.get(k), d, 100.0 if k.endswith("_m") else 1.0)
                for k, (_, d) in HEADLINE_LABELS.items()
            ]
            lines.append(f"| {mode.upper()} | {condition} | " + " | ".join(cells) + " |")
    return lines + [
        "",
        "IO, FO, SMC and LQI (TRUTH) fly the core closed loop, LQI and IO+ZVD the ROS graph "
        "with the EKF (no tuner objective: cost —). The blackout touches only the graph rows: "
        "the core loop does not read the LiDAR. Payload drift: the payload's largest "
        f"horizontal distance from its target over the last {HOLD_WINDOW_S:.0f} s.",
        "",
    ]


def _payload_section(summary, modes) -> list[str]:
    """Return the LQI's targets against the tuned controllers, the truth and the physical bound."""
    agg = summary["aggregate"]
    if "lqi" not in agg or "lqi (truth)" not in agg:
        return []

    def med(mode, condition, key):
        stats = agg.get(mode, {}).get(condition, {}).get(key)
        return None if stats is None else stats["median"]

    lqi = {k: med("lqi", "nominal", k) for k in HEADLINE}
    tuned = [m for m in modes if m in agg]
    best = {
        k: min((med(m, "nominal", k) for m in tuned), key=lambda v: math.inf if v is None else v)
        for k in ("max_swing_deg", *SETTLING)
    }
    label = {k: HEADLINE_LABELS[k][0] for k in HEADLINE}
    rows = [  # (target, LQI's figure, limit, strictly below)
        ("nominal max swing ≤ 2.5°", lqi["max_swing_deg"], 2.5, False),
        *((f"nominal {label[k]} ≤ 4.0", lqi[k], 4.0, False) for k in SETTLING),
        *(
            (f"nominal {label[k]} below the best tuned controller's", lqi[k], best[k], True)
            for k in best
        ),
    ]
    reference = "smc (graph)" if "smc (graph)" in agg else "smc"
    smc_drift = med(reference, "gust", "payload_drift_m")
    if smc_drift is not None:
        gust_drift = med("lqi", "gust", "payload_drift_m")
        text = f"gust payload drift ≤ ½ {reference.upper()}'s [m]"
        rows.append((text, gust_drift, smc_drift / 2, False))
    blackout = med("lqi", "blackout", "max_swing_deg")
    if lqi["max_swing_deg"] is not None:
        limit = 2 * lqi["max_swing_deg"]
        rows.append(("blackout max swing ≤ 2 × nominal", blackout, limit, False))
    lines = [
        "## The payload LQI against its targets (medians over the seeds)",
        "",
        "| target | LQI | limit | holds |",
        "|---|---|---|---|",
    ]
    for text, value, limit, strict in rows:
        holds = target_holds(value, limit, strict)
        cells = ["never" if v is None else f"{v:.2f}" for v in (value, limit)]
        lines.append(f"| {text} | {cells[0]} | {cells[1]} | {'yes' if holds else 'no'} |")
    trips = [
        f["conditions"]["blackout"].get("failsafe_status_msgs")
        for f in summary["graph_rows"]
        if f["controller"] == "lqi"
    ]
    lines += ["", f"Failsafe statuses through the blackout, per seed: {trips}.", ""]
    lines += _truth_lines(med)
    rest = swing_limited_time(math.hypot(1.0, 1.0), 2.5)
    return lines + [
        f"Physics' bound: moving the payload 1.41 m with its swing under 2.5° takes at least "
        f"2√(d / (g tan θ)) = {rest:.2f} s rest to rest.",
        "",
    ]


def _truth_lines(med) -> list[str]:
    """Return the LQI on the estimate against the LQI on the truth, per figure."""
    lines = [
        "Fed the EKF's estimate (graph) against fed the truth (core loop): relative difference "
        "of the medians.",
        "",
        "| condition | " + " | ".join(HEADLINE_LABELS[k][0] for k in TRUTH_FIGURES) + " |",
        "|---|" + "---|" * len(TRUTH_FIGURES),
    ]
    for condition in ("nominal", "gust"):
        cells = []
        for k in TRUTH_FIGURES:
            a, b = med("lqi", condition, k), med("lqi (truth)", condition, k)
            known = a is not None and b is not None and b != 0
            cells.append(f"{(a - b) / b * 100:+.0f} %" if known else "—")
        lines.append(f"| {condition} | " + " | ".join(cells) + " |")
    return lines + [""]


SETTLING = ("settling_x_s", "settling_y_s")


def target_holds(value: float | None, limit: float | None, strict: bool) -> bool:
    """Say whether ``value`` meets ``limit`` (None: never settled; it meets nothing)."""
    if value is None:
        return False
    if limit is None:
        return True
    return value < limit if strict else value <= limit


TRUTH_FIGURES = ("max_swing_deg", "settling_x_s", "settling_y_s", "payload_drift_m")


def swing_limited_time(distance: float, max_swing_deg: float, g: float = 9.81) -> float:
    """Return the least rest-to-rest time of a move with the swing under ``max_swing_deg`` [s].

    The cable's angle follows the payload's acceleration (tan θ = a / g): bang-bang at
    a = g tan θ covers ``distance`` in 2√(d / a).
    """
    return 2.0 * math.sqrt(distance / (g * math.tan(math.radians(max_swing_deg))))


def _verdict_section(summary, modes) -> list[str]:
    verdict = summary.get("fo_versus_io")
    if not verdict:
        return []
    lines = [
        "## Does FO beat IO?",
        "",
        "A controller is called better on a figure only when its worst seed beats the other's "
        "best seed; otherwise the spread over seeds overlaps and there is no verdict.",
        "",
        "| condition | " + " | ".join(v[0] for v in HEADLINE_LABELS.values()) + " |",
        "|---|" + "---|" * len(HEADLINE_LABELS),
    ]
    for condition in CONDITIONS:
        cells = [verdict[condition][k] for k in HEADLINE_LABELS]
        lines.append(f"| {condition} | " + " | ".join(cells) + " |")
    cost = [verdict[c]["cost"] for c in CONDITIONS]
    if all(v == "FO" for v in cost):
        text = "FO beats IO on the objective under every condition, beyond the seeds' spread."
    elif all(v == "IO" for v in cost):
        text = "IO beats FO on the objective under every condition, beyond the seeds' spread."
    else:
        text = (
            "On the objective: "
            + ", ".join(f"{c} {v}" for c, v in zip(CONDITIONS, cost))
            + " (overlap: the seeds' spread does not separate them)."
        )
    return lines + ["", text, ""]


def _gains_section(summary, modes) -> list[str]:
    lines = [
        "## Table 6.1 beside the tuned gains (representative seed: the lowest cost)",
        "",
        "| gain | IO thesis | IO tuned | FO thesis | FO tuned |",
        "|---|---|---|---|---|",
    ]
    tables = {m: TABLE_6_1[m].to_flat() for m in ("io", "fo")}
    tuned = {m: _representative(summary, m)["gains"] if m in modes else {} for m in ("io", "fo")}
    for name in tables["fo"]:
        cells = []
        for m in ("io", "fo"):
            value = tuned[m].get(name)
            cells += [f"{tables[m][name]:.4f}", "—" if value is None else f"{value:.4f}"]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    if "smc" in modes:
        gains = _representative(summary, "smc")["gains"]
        lines += [
            "",
            "SMC gains (thesis gives none): "
            + ", ".join(f"{k} {v:.3f}" for k, v in gains.items()),
        ]
    return lines + [""]


def _table_7_1_section(summary, modes) -> list[str]:
    lines = [
        "## Table 7.1 beside slung's (payload, core closed loop, nominal, representative seed)",
        "",
        "| controller | gains | settling x | overshoot x | settling y | overshoot y | SSE x / y | "
        "max swing |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for m in modes:
        ref = TABLE_7_1[m]
        lines.append(
            f"| {m.upper()} | thesis | {ref['x']['settling_time_s']:.2f} s | "
            f"{ref['x']['overshoot_pct']:.2f} % | "
            f"{ref['y']['settling_time_s']:.2f} s | {ref['y']['overshoot_pct']:.2f} % | 0 m | "
            f"{_fmt(ref['max_swing_deg'], 1, '°')} |"
        )
        flights = {
            "start": summary["start_flights"][m]["nominal"],
            "tuned": _representative(summary, m)["flights"]["nominal"],
        }
        for label, f in flights.items():
            lines.append(
                f"| {m.upper()} | {label} | {_fmt(f['x']['settling_time_s'], 2, ' s')} | "
                f"{f['x']['overshoot_pct']:.2f} % | {_fmt(f['y']['settling_time_s'], 2, ' s')} | "
                f"{f['y']['overshoot_pct']:.2f} % | {f['x']['steady_state_error_m'] * 1000:.1f} / "
                f"{f['y']['steady_state_error_m'] * 1000:.1f} mm | {f['max_swing_deg']:.1f}° |"
            )
    return lines + [""]


def _robustness_section(summary, modes) -> list[str]:
    lines = [
        "## Robustness (representative seed; thesis §6.3: flight-test drift IO ±20 cm, FO ±10 cm)",
        "",
        f"Drift: largest |drone − setpoint| in x / y over the last {HOLD_WINDOW_S:.0f} s (the "
        "hold). `delay_10ms`: "
        + summary["conditions"]["delay_10ms"]
        + "; `gust`: Dryden turbulence (σ 1.0 / 0.5 m/s, L 5 m, V 2 m/s) with drag 0.3 / 0.2 "
        "N s/m on drone / payload, seed 11.",
        "",
        "| controller | condition | cost | settling x / y | drift x / y | max swing "
        "| hold swing |",
        "|---|---|---|---|---|---|---|",
    ]
    for m in modes:
        for condition in CONDITIONS:
            f = _representative(summary, m)["flights"][condition]
            lines.append(
                f"| {m.upper()} | {condition} | {f['cost']:.2f} | "
                f"{_fmt(f['x']['settling_time_s'], 2)} / "
                f"{_fmt(f['y']['settling_time_s'], 2)} s | ±{f['drift_m']['x'] * 100:.1f} / "
                f"±{f['drift_m']['y'] * 100:.1f} cm | {f['max_swing_deg']:.1f}° | "
                f"{f['hold_swing_deg']:.1f}° |"
            )
    return lines + [""]


def _chattering_section(summary, modes) -> list[str]:
    lines = [
        "## Chattering (nominal, representative seed; total variation of τ per second, share at "
        "the torque limit)",
        "",
        "| controller | TV τx / τy / τz [N m/s] | at limit |",
        "|---|---|---|",
    ]
    for m in modes:
        c = _representative(summary, m)["flights"]["nominal"]["chattering"]
        tv = " / ".join(f"{v:.2f}" for v in c["torque_total_variation_per_s"])
        lim = " / ".join(f"{v * 100:.1f} %" for v in c["torque_at_limit_share"])
        lines.append(f"| {m.upper()} | {tv} | {lim} |")
    return lines + [""]


def _graph_section(summary, modes) -> list[str]:
    if not summary.get("graph_runs"):
        return []
    lines = [
        "## The representative gains through the ROS graph (`slung run`, bags in `run-<mode>/`)",
        "",
        "| controller | settling x | settling y | overshoot x / y | max swing | missed steps |",
        "|---|---|---|---|---|---|",
    ]
    for m, s in summary["graph_runs"].items():
        if "error" in s:
            lines.append(f"| {m.upper()} | {s['error']} | | | | |")
            continue
        p = s["payload"]
        lines.append(
            f"| {m.upper()} | {_fmt(p['x']['settling_time_s'], 2, ' s')} | "
            f"{_fmt(p['y']['settling_time_s'], 2, ' s')} | {_fmt(p['x']['overshoot_pct'], 2)} / "
            f"{_fmt(p['y']['overshoot_pct'], 2)} % | {s['max_swing_deg']:.1f}° | "
            f"{s['missed_steps']} |"
        )
    return lines + [""]
