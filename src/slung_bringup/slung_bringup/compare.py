"""``slung compare``: tune IO, FO and SMC with one objective and seed, fly, report (thesis ch. 6).

For each controller: PSO on the scenario (``slung tune``'s code, checkpointed), then flights of the
start gains (Table 6.1; our hand-set SMC) and of the tuned gains through the core closed loop
under three conditions — nominal, a 10 ms feedback delay on top of the motion capture's own
10 ms (thesis §6.3: the flight tests' delay), and Dryden gusts on drone and payload — and,
unless ``graph=False``, the tuned gains through the ROS graph (``slung run``) for bags and the
per-run reports. Everything lands in one directory with ``compare.md`` and ``compare.json``.
"""

from __future__ import annotations

from dataclasses import replace
import json
import pathlib
import subprocess
import sys
from typing import Any

import numpy as np

from slung_control.core.gains import TABLE_6_1
from slung_sim.core.wind import WindConfig
from slung_tuning.objective import chattering
from slung_tuning.tuning import TuningProblem

from .core.metrics import step_metrics
from .core.scenario import Scenario
from .core.thesis import TABLE_7_1
from .tune import (
    TuneOutcome,
    convergence_plot,
    default_config,
    read_gains_yaml,
    tune,
    tuning_problem,
    write_gains_yaml,
)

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
FEEDBACK_DELAY_STEPS = 10
CONDITIONS = ("nominal", "delay_10ms", "gust")
HOLD_WINDOW_S = 10.0  # drift is measured over the last 10 s (the hold after the step)


def condition_problem(problem: TuningProblem, condition: str) -> TuningProblem:
    """``problem`` under one robustness condition."""
    if condition == "nominal":
        return problem
    if condition == "delay_10ms":
        return replace(
            problem, feedback_delay_steps=problem.feedback_delay_steps + FEEDBACK_DELAY_STEPS
        )
    if condition == "gust":
        return replace(problem, wind=GUST)
    raise ValueError(f"unknown condition '{condition}', expected one of {CONDITIONS}")


def flight_metrics(
    problem: TuningProblem, gains: dict[str, float]
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Fly ``gains`` once; return step metrics, swing, drift, objective, chattering, series."""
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
    metrics["max_swing_deg"] = float(np.degrees(np.max(a["swing"])))
    metrics["hold_swing_deg"] = float(np.degrees(np.max(a["swing"][hold])))
    metrics["attitude_sse"] = [float(v) for v in objective.attitude_sse]
    metrics["chattering"] = chattering(
        a["torque"], problem.plant.dt, problem.controller.torque_limit
    )
    return metrics, a


def run_compare(
    scenario: Scenario,
    out: pathlib.Path,
    iterations: int,
    swarm: int | None,
    seed: int,
    workers: int,
    graph: bool = True,
    modes: tuple[str, ...] = MODES,
) -> dict[str, Any]:
    """Tune, fly and report; returns the ``compare.json`` mapping."""
    out.mkdir(parents=True, exist_ok=True)
    outcomes: dict[str, TuneOutcome] = {}
    problems: dict[str, TuningProblem] = {}
    for mode in modes:
        problems[mode] = tuning_problem(scenario, mode)
        print(f"slung compare: tuning {mode} ...", flush=True)
        outcomes[mode] = tune(
            problems[mode],
            mode,
            default_config(iterations, swarm, seed),
            workers,
            out / f"tune-{mode}.checkpoint.json",
        )
        o = outcomes[mode]
        write_gains_yaml(
            out / f"gains-{mode}.yaml",
            mode,
            o.gains,
            f"slung compare --seed {seed}: cost {o.result.best_cost:.4f} (start "
            f"{o.initial_cost:.4f}), "
            f"{o.result.iterations} iterations, {o.result.reason}",
        )
    convergence_plot({m: o.result.history for m, o in outcomes.items()}, out / "convergence.png")
    flights: dict[str, Any] = {}
    series: dict[tuple[str, str, str], dict[str, np.ndarray]] = {}
    for mode in modes:
        start = problems[mode].controller.gains.to_flat()
        flights[mode] = {}
        for label, gains in (("start", start), ("tuned", outcomes[mode].gains)):
            flights[mode][label] = {}
            for condition in CONDITIONS:
                metrics, a = flight_metrics(condition_problem(problems[mode], condition), gains)
                flights[mode][label][condition] = metrics
                series[(mode, label, condition)] = a
    graph_runs = run_graph(scenario, out, modes) if graph else {}
    summary = {
        "scenario": scenario.name,
        "seed": seed,
        "iterations_cap": iterations,
        "tuning": {
            m: {
                "names": o.names,
                "initial_cost": o.initial_cost,
                "best_cost": o.result.best_cost,
                "iterations": o.result.iterations,
                "stop_reason": o.result.reason,
                "wall_time_s": o.wall_time_s,
                "evaluations": o.evaluations,
                "gains": o.gains,
                "history": o.result.history,
            }
            for m, o in outcomes.items()
        },
        "flights": flights,
        "graph_runs": graph_runs,
        "conditions": {
            "delay_10ms": f"+{FEEDBACK_DELAY_STEPS} ms on every sensor (pose and IMU), on top "
            "of the motion capture's 10 ms",
            "gust": GUST.__dict__,
        },
    }
    (out / "compare.json").write_text(json.dumps(summary, indent=2, default=float))
    plot_compare(series, out, modes, problems)
    (out / "compare.md").write_text(compare_markdown(summary, modes))
    return summary


def run_graph(scenario: Scenario, out: pathlib.Path, modes: tuple[str, ...]) -> dict[str, Any]:
    """Run ``slung run`` with each tuned gain set (bags, summaries, per-run reports)."""
    runs = {}
    for mode in modes:
        _, gains = read_gains_yaml(out / f"gains-{mode}.yaml")
        run_dir = out / f"run-{mode}"
        sets = [f"controller.mode={mode}"] + [f"controller.{k}={v!r}" for k, v in gains.items()]
        cmd = [
            sys.executable,
            "-m",
            "slung_bringup.cli",
            "run",
            scenario.name,
            "--out",
            str(run_dir),
            "--force",
        ]
        for s in sets:
            cmd += ["--set", s]
        print(
            f"slung compare: slung run {scenario.name} with the tuned {mode} gains -> {run_dir}",
            flush=True,
        )
        done = subprocess.run(cmd, check=False)
        summary_file = run_dir / "summary.json"
        runs[mode] = (
            json.loads(summary_file.read_text())
            if done.returncode == 0 and summary_file.exists()
            else {"error": f"slung run exited with {done.returncode}"}
        )
    return runs


def plot_compare(series, out: pathlib.Path, modes, problems) -> None:
    """Thesis figs. 6.9-6.12 and 6.17-6.19 for the tuned controllers, and the robustness runs."""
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


def compare_markdown(summary: dict[str, Any], modes) -> str:
    """Return the comparison report (Markdown)."""
    lines = [
        f"# Controller comparison on `{summary['scenario']}` (seed {summary['seed']})",
        "",
        "Produced by `slung compare` (see README); every number below comes from that run.",
        "",
        "## Tuning (PSO, objective eq. 6.46)",
        "",
        "| controller | variables | start cost | tuned cost | iterations | stop | wall time |",
        "|---|---|---|---|---|---|---|",
    ]
    for m in modes:
        t = summary["tuning"][m]
        lines.append(
            f"| {m.upper()} | {len(t['names'])} | {t['initial_cost']:.3f} | {t['best_cost']:.3f} "
            "| "
            f"{t['iterations']} | {t['stop_reason']} | {t['wall_time_s'] / 60:.1f} min |"
        )
    lines += [
        "",
        "The start gains (Table 6.1 for IO/FO, our hand-set SMC gains) are one particle of the "
        "initial "
        "swarm, so the tuned cost can only be lower or equal.",
        "",
        "## Table 6.1 beside our tuned gains",
        "",
        "| gain | IO thesis | IO tuned | FO thesis | FO tuned |",
        "|---|---|---|---|---|",
    ]
    tables = {m: TABLE_6_1[m].to_flat() for m in ("io", "fo")}
    for name in tables["fo"]:
        cells = []
        for m in ("io", "fo"):
            tuned = summary["tuning"].get(m, {}).get("gains", {})
            cells += [f"{tables[m][name]:.4f}", f"{tuned[name]:.4f}" if name in tuned else "—"]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    if "smc" in summary["tuning"]:
        lines += [
            "",
            "SMC gains (thesis gives none): "
            + ", ".join(f"{k} {v:.3f}" for k, v in summary["tuning"]["smc"]["gains"].items()),
            "",
        ]
    lines += [
        "## Table 7.1 beside ours (payload, core closed loop, nominal)",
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
        for label in ("start", "tuned"):
            f = summary["flights"][m][label]["nominal"]
            lines.append(
                f"| {m.upper()} | {label} | {_fmt(f['x']['settling_time_s'], 2, ' s')} | "
                f"{f['x']['overshoot_pct']:.2f} % | {_fmt(f['y']['settling_time_s'], 2, ' s')} | "
                f"{f['y']['overshoot_pct']:.2f} % | {f['x']['steady_state_error_m'] * 1000:.1f} / "
                f"{f['y']['steady_state_error_m'] * 1000:.1f} mm | {f['max_swing_deg']:.1f}° |"
            )
    lines += [
        "",
        "## Robustness (tuned gains; thesis §6.3: flight-test drift IO ±20 cm, FO ±10 cm)",
        "",
        f"Drift: largest |drone − setpoint| in x / y over the last {HOLD_WINDOW_S:.0f} s (the "
        "hold). "
        "`delay_10ms`: "
        + summary["conditions"]["delay_10ms"]
        + "; `gust`: Dryden turbulence (σ 1.0 / 0.5 m/s, "
        "L 5 m, V 2 m/s) with drag 0.3 / 0.2 N s/m on drone / payload, seed 11.",
        "",
        "| controller | condition | cost | settling x / y | drift x / y | max swing | hold swing "
        "|",
        "|---|---|---|---|---|---|---|",
    ]
    for m in modes:
        for condition in CONDITIONS:
            f = summary["flights"][m]["tuned"][condition]
            lines.append(
                f"| {m.upper()} | {condition} | {f['cost']:.2f} | "
                f"{_fmt(f['x']['settling_time_s'], 2)} / "
                f"{_fmt(f['y']['settling_time_s'], 2)} s | ±{f['drift_m']['x'] * 100:.1f} / "
                f"±{f['drift_m']['y'] * 100:.1f} cm | {f['max_swing_deg']:.1f}° | "
                f"{f['hold_swing_deg']:.1f}° |"
            )
    lines += [
        "",
        "## Chattering (nominal, tuned; total variation of τ per second, share at the torque "
        "limit)",
        "",
        "| controller | TV τx / τy / τz [N m/s] | at limit |",
        "|---|---|---|",
    ]
    for m in modes:
        c = summary["flights"][m]["tuned"]["nominal"]["chattering"]
        tv = " / ".join(f"{v:.2f}" for v in c["torque_total_variation_per_s"])
        lim = " / ".join(f"{v * 100:.1f} %" for v in c["torque_at_limit_share"])
        lines.append(f"| {m.upper()} | {tv} | {lim} |")
    if summary.get("graph_runs"):
        lines += [
            "",
            "## The tuned gains through the ROS graph (`slung run`, bags in `run-<mode>/`)",
            "",
            "| controller | settling x | settling y | overshoot x / y | max swing | missed steps "
            "|",
            "|---|---|---|---|---|---|",
        ]
        for m, s in summary["graph_runs"].items():
            if "error" in s:
                lines.append(f"| {m.upper()} | {s['error']} | | | | |")
                continue
            p = s["payload"]
            lines.append(
                f"| {m.upper()} | {_fmt(p['x']['settling_time_s'], 2, ' s')} | "
                f"{_fmt(p['y']['settling_time_s'], 2, ' s')} | {_fmt(p['x']['overshoot_pct'], 2)} "
                "/ "
                f"{_fmt(p['y']['overshoot_pct'], 2)} % | {s['max_swing_deg']:.1f}° | "
                f"{s['missed_steps']} |"
            )
    lines += [
        "",
        "Figures: `convergence.png`, `drone_position.png` (figs. 6.9/6.17), `payload_x.png` "
        "(6.10/6.18), "
        "`payload_y.png` (6.11/6.19), `swing_angle.png` (6.12), `robustness_x.png`, "
        "`torque_roll.png` (6.23).",
        "",
    ]
    return "\n".join(lines)
