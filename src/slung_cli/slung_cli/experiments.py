"""``slung tune | compare | study | sweep | robustness | tune-ekf | approx``: the studies."""

from __future__ import annotations

import argparse
import pathlib
import sys

from slung_cli.common import cluster_study, default_domain_id, node_overrides, scenario_or_none


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run the cable-length study: qdrone_tracking per length, RMS error against L."""
    from slung_experiments.sweep import run_sweep

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"slung sweep: cable lengths {args.lengths} m, {args.duration} s each -> {out}")
    code = cluster_study(
        args, "sweep", lambda c, d: run_sweep(args.lengths, out, args.duration, c, d)
    )
    if code == 0:
        print(f"  wrote {out / 'sweep.json'} and {out / 'sweep.png'}")
    return code


def cmd_study_plants(args: argparse.Namespace) -> int:
    """Tune IO and FO on every plant of a grid, fly them three ways, write study.md (resumable)."""
    from slung_experiments.study import run_study

    if args.seeds < 1:
        print("slung study plants: --seeds must be >= 1", file=sys.stderr)
        return 2
    out = pathlib.Path(args.out)
    seeds = list(range(args.seed, args.seed + args.seeds))
    print(f"slung study plants: grid {args.grid} on {args.scenario}, seeds {seeds} -> {out}")

    def study(client, _domain) -> None:
        run_study(
            args.scenario, args.grid, out, args.iterations, args.swarm, seeds, client, args.set
        )

    code = cluster_study(args, "study plants", study)
    if code == 0:
        print(f"  wrote {out / 'study.md'}, {out / 'study.json'} and {out / 'study.png'}")
    return code


def cmd_robustness(args: argparse.Namespace) -> int:
    """Fly the EKF over the envelope of model error and wind, thesis filter and ours."""
    from slung_experiments.robustness import run_robustness

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"slung robustness: thesis_step, {args.duration:g} s per case and filter -> {out}")
    code = cluster_study(
        args,
        "robustness",
        lambda c, d: run_robustness(
            out, args.duration, c, d, seed=args.seed, presets=args.presets
        ),
    )
    if code == 0:
        print((out / "robustness.md").read_text())
    return code


def cmd_tune(args: argparse.Namespace) -> int:
    """Tune one controller by PSO on a scenario; write gains YAML, convergence plot, tune.json."""
    import json

    from slung_experiments.tune import (
        convergence_plot,
        default_config,
        tune,
        tuning_problem,
        write_gains_yaml,
    )
    from slung_tuning.cluster import dask_client, describe

    scenario = scenario_or_none(args, "tune")
    if scenario is None:
        return 2
    try:
        problem = tuning_problem(scenario, args.controller)
    except ValueError as exc:
        print(f"slung tune: {exc}", file=sys.stderr)
        return 2
    out = pathlib.Path(args.out or f"bags/tune/{args.controller}/gains.yaml")
    out.parent.mkdir(parents=True, exist_ok=True)
    checkpoint = (
        pathlib.Path(args.checkpoint) if args.checkpoint else out.with_suffix(".checkpoint.json")
    )
    config = default_config(args.iterations, args.swarm, args.seed)
    print(
        f"slung tune: {args.controller} on {scenario.name} ({scenario.duration:g} s), seed "
        f"{args.seed}, "
        f"checkpoint {checkpoint}" + (" (resuming)" if checkpoint.exists() else "")
    )
    try:
        with dask_client(args.scheduler, args.workers) as client:
            outcome = tune(problem, args.controller, config, client, checkpoint, args.bounds)
            cluster = describe(client)
    except (ValueError, OSError) as exc:
        print(f"slung tune: {exc}", file=sys.stderr)
        return 2
    r = outcome.result
    write_gains_yaml(
        out,
        args.controller,
        outcome.gains,
        f"slung tune --controller {args.controller} --seed {args.seed} on {scenario.name}: "
        f"cost {r.best_cost:.4f} (start {outcome.initial_cost:.4f}), {r.iterations} iterations, "
        f"{r.reason}",
    )
    convergence_plot({args.controller: r.history}, out.with_name("convergence.png"))
    info = {
        "controller": args.controller,
        "scenario": scenario.name,
        "seed": args.seed,
        "swarm_size": config.size_for(len(outcome.names)),
        "tuned": outcome.names,
        "iterations": r.iterations,
        "stop_reason": r.reason,
        "initial_cost": outcome.initial_cost,
        "best_cost": r.best_cost,
        "history": r.history,
        "wall_time_s": outcome.wall_time_s,
        "evaluations": outcome.evaluations,
        "cluster": cluster,
        "gains": outcome.gains,
    }
    out.with_name("tune.json").write_text(json.dumps(info, indent=2))
    print(
        f"  cost {outcome.initial_cost:.4f} -> {r.best_cost:.4f} in {r.iterations} iterations "
        f"({r.reason}), "
        f"{outcome.wall_time_s:.0f} s\n  wrote {out}, {out.with_name('convergence.png')}, "
        f"{out.with_name('tune.json')}"
    )
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    """Tune IO, FO and SMC with one objective and seed, fly them three ways, write compare.md."""
    from slung_experiments.compare import run_compare
    from slung_tuning.cluster import dask_client

    scenario = scenario_or_none(args, "compare")
    if scenario is None:
        return 2
    if args.seeds < 1:
        print("slung compare: --seeds must be >= 1", file=sys.stderr)
        return 2
    out = pathlib.Path(args.out)
    try:
        with dask_client(args.scheduler, args.workers) as client:
            run_compare(
                scenario,
                out,
                args.iterations,
                args.swarm,
                list(range(args.seed, args.seed + args.seeds)),
                client,
                graph=not args.no_graph,
                modes=tuple(args.controllers),
                base_domain=args.domain_id or default_domain_id(),
                overrides=tuple(args.set),
                rows=tuple(args.rows),
                tunings=None if args.tunings is None else pathlib.Path(args.tunings),
            )
    except (ValueError, OSError) as exc:
        print(f"slung compare: {exc}", file=sys.stderr)
        return 1
    print(f"slung compare: wrote {out / 'compare.md'}, {out / 'compare.json'} and figures")
    return 0


def cmd_tune_ekf(args: argparse.Namespace) -> int:
    """Fit the EKF's input noise W to bags by NEES consistency; write a params file and JSON."""
    import json

    from slung_experiments.tune_ekf import TARGET_PCT, tune_ekf

    overrides = node_overrides(args.set, ("ekf",), "tune-ekf")
    if overrides is None:
        return 2
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        report = tune_ekf(
            [pathlib.Path(b) for b in args.bags],
            [pathlib.Path(b) for b in args.test],
            out,
            overrides=overrides["ekf"],
            ring=args.ring_quantization,
            accelerometer=args.accelerometer,
        )
    except (ValueError, KeyError) as exc:
        print(f"slung tune-ekf: {exc}", file=sys.stderr)
        return 1
    out.with_suffix(".json").write_text(json.dumps(report, indent=2))
    print(
        f"slung tune-ekf: W = {report['scale']:.4g} x the bags' W "
        f"({', '.join(f'{w:.3g}' for w in report['input_noise'])} N^2), NEES target "
        f"{TARGET_PCT:g} %"
    )
    which = "held-out" if report["held_out"] else "training (no --test given)"
    for r in report["runs"]:
        b, f = r["base"], r["fitted"]
        print(
            f"  {which} {r['bag']}: NEES in 95 % bound {b['nees_in_95_pct']:.1f} % -> "
            f"{f['nees_in_95_pct']:.1f} %; payload x RMS {f['rms_m']['x'] * 100:.2f} cm, mean "
            f"sigma {b['mean_sigma_m']['x'] * 100:.2f} -> {f['mean_sigma_m']['x'] * 100:.2f} cm"
        )
    print(f"  wrote {out} (ekf --params-file) and {out.with_suffix('.json')}")
    return 0


def cmd_approx(args: argparse.Namespace) -> int:
    """Bode comparison of Oustaloup, CFE and Matsuda for s^0.5 (thesis figs. 5.4 / 5.5)."""
    from slung_experiments.approx import write_approx_report

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(write_approx_report(out, alpha=args.alpha))
    return 0
