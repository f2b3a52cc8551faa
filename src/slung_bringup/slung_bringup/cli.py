"""``slung``: the command line of the workspace (docs/architecture.md, "Command line").

slung run SCENARIO [--out DIR] [--set key=value ...] [--composed | --split | --isolated]
slung report BAG [--out DIR]
slung bag info BAG
slung approx [--out DIR]
"""

from __future__ import annotations

import argparse
import functools
import itertools
import os
import pathlib
import sys

from slung_ros import domains

from .core.scenario import ScenarioError, load_scenario

_RUNS_STARTED = itertools.count()


def _default_domain_id() -> int:
    """Return a ROS domain for the next run: from the pid, and another for each further run.

    Runs started one after the other by one process (tests, scripts calling ``main``) then do
    not share a domain with what the previous run left in discovery.
    """
    return domains.domain_at(os.getpid() + next(_RUNS_STARTED))


def _scenario_or_none(args: argparse.Namespace, command: str):
    """Return the scenario of ``args`` (name and --set overrides), or None after saying why."""
    try:
        return load_scenario(args.scenario, args.set)
    except ScenarioError as exc:
        print(f"slung {command}: {exc}", file=sys.stderr)
        return None


def cmd_run(args: argparse.Namespace) -> int:
    """Run a scenario, record it, write summary.json, report.md and figures.

    Everything is validated before anything is written; the run is recorded into a staging
    directory beside ``--out`` and moved there only when it has ended, so a refused or failed run
    leaves an earlier run in ``--out`` as it was, and an earlier run is replaced only with
    ``--force``. SIGINT, SIGTERM and SIGHUP end the run cleanly: the bag is finished, the summary
    says ``interrupted``, and the exit code is 128 + the signal's number.
    """
    from slung_model.parameters import ParameterRangeError

    from .core.bagio import annotate_bag
    from .core.configuration import resolve_run
    from .core.thesis import DIFFERENCES_NOTE
    from .finish import finish_failed, finish_interrupted
    from .graph import default_layout, run_graph
    from .outputs import RunDirectory

    scenario = _scenario_or_none(args, "run")
    if scenario is None:
        return 2
    try:
        configuration = resolve_run(scenario)
    except (ParameterRangeError, ScenarioError) as exc:
        print(f"slung run: {exc}", file=sys.stderr)
        return 2
    target = RunDirectory(
        pathlib.Path(args.out or f"bags/{scenario.name}-{scenario.controller_mode}")
    )
    if target.holds_run() and not args.force:
        print(
            f"slung run: {target.path} holds a run already; pass --force to replace it",
            file=sys.stderr,
        )
        return 2
    mode = args.layout or default_layout(scenario)
    print(
        f"slung run: {scenario.name} ({scenario.description}), controller "
        f"{scenario.controller_mode}, {scenario.duration:.1f} s, {mode}, seed {scenario.seed} "
        f"-> {target.path}"
    )
    _name_leftovers(target, "run")
    staging = target.staging()
    print(f"  recording into {staging} (moved into {target.path} when the run ends)")
    annotation = {
        "scenario": scenario.name,
        "controller": scenario.controller_mode,
        "seed": scenario.seed,
        "bag": str(target.path / "bag"),
        "graph": mode,
    }
    notes = DIFFERENCES_NOTE if scenario.name == "thesis_step" else ""
    outputs = functools.partial(write_outputs, step_time=scenario.step_time, notes=notes)
    try:
        outcome = run_graph(
            mode,
            scenario,
            staging / "bag",
            args.domain_id or _default_domain_id(),
            configuration,
            {"host": args.live_host, "port": args.live_port} if args.live else None,
        )
    except (RuntimeError, ParameterRangeError, ScenarioError, LookupError) as exc:
        detail = getattr(exc, "detail", str(exc).splitlines()[0] if str(exc) else repr(exc))
        print(f"slung run: failed: {exc}", file=sys.stderr)
        finish_failed(target, staging, {**annotation, "interrupted": "false"}, detail, outputs)
        return 1
    annotation.update(
        wall_time_s=f"{outcome.wall_time_s:.3f}", interrupted=str(outcome.interrupted).lower()
    )
    if outcome.interrupted:
        finish_interrupted(target, staging, annotation, outcome.signal_at, outputs)
        print(
            f"slung run: interrupted by signal {outcome.signal}; {target.path / 'bag'} holds "
            "everything up to the interruption",
            file=sys.stderr,
        )
        return 128 + outcome.signal
    annotate_bag(staging / "bag", annotation)
    code = outputs(staging / "bag", staging, animate=args.animation, final=target.path)
    target.replace_with(staging)
    return code


def _name_leftovers(target, command: str) -> None:
    """Say where runs into ``target`` that were killed outright left their recordings."""
    for leftover in target.leftovers():
        print(
            f"slung {command}: {leftover} holds a run into {target.path} that was killed before "
            f"it ended; `slung bag recover {target.path}` moves it in",
            file=sys.stderr,
        )


def write_outputs(
    bag: pathlib.Path,
    out: pathlib.Path,
    step_time: float,
    notes: str = "",
    animate: bool = True,
    final: pathlib.Path | None = None,
    figures: bool = True,
) -> int:
    """summary.json, report.md, figures and (``animate``) animation.gif of a bag into ``out``.

    ``final``: where ``out`` will be moved (a staging directory's destination), for the paths
    printed. ``figures=False``: summary and report only (what fits after a signal).
    """
    from .core.animation import animate_run
    from .core.figures import plot_run
    from .core.markdown import report_markdown
    from .core.series import load_series
    from .core.summary import summarize, write_summary

    series = load_series(bag)
    summary = summarize(series, step_time)
    write_summary(out / "summary.json", summary)
    title = f"{summary.get('scenario')}, {summary.get('controller')}"
    drawn = plot_run(series, out, title, step_time) if figures else []
    movie = out / "animation.gif"
    if figures and animate and animate_run(bag, series, movie, title):
        drawn = [movie, *drawn]
    (out / "report.md").write_text(report_markdown(summary, drawn, notes))
    p = summary["payload"]
    print(
        f"  sim {summary['sim_time_s']:.2f} s in {summary['wall_time_s'] or float('nan'):.2f} s "
        "wall "
        f"(real-time factor {summary['real_time_factor'] or float('nan'):.2f}), missed steps "
        f"{summary['missed_steps']}"
    )
    for axis in ("x", "y"):
        m = p[axis]
        if m["settling_time_s"] is not None or m["overshoot_pct"] is not None:
            print(
                f"  payload {axis}: settling {m['settling_time_s']} s, overshoot "
                f"{m['overshoot_pct']:.2f} %, "
                f"steady-state error {m['steady_state_error_m']:.4f} m"
            )
    shown = final or out
    print(
        f"  max swing {summary['max_swing_deg']:.1f} deg; bag {shown / bag.name}; "
        f"report {shown / 'report.md'}"
    )
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    """Rebuild summary.json, report.md and figures from a recorded bag."""
    bag = pathlib.Path(args.bag)
    if not (bag.is_dir() and any(bag.glob("*.mcap"))):
        print(f"slung report: {bag} is not a rosbag2 MCAP directory", file=sys.stderr)
        return 2
    out = pathlib.Path(args.out) if args.out else bag.parent
    out.mkdir(parents=True, exist_ok=True)
    try:
        return write_outputs(bag, out, _step_time(args.step_time, bag), animate=args.animation)
    except (ValueError, OSError) as exc:  # a damaged bag (BagDamaged), a full disk
        print(f"slung report: {exc}", file=sys.stderr)
        return 2


def node_overrides(sets: list[str], nodes: tuple[str, ...], who: str) -> dict | None:
    """Return ``--set NODE.NAME=VALUE`` per node of ``nodes``; None (message printed) if bad."""
    from .core.scenario import parse_override

    overrides: dict[str, dict] = {node: {} for node in nodes}
    for text in sets:
        key, value = parse_override(text)
        node, _, name = key.partition(".")
        if node not in overrides or not name:
            names = " or ".join(f"{n}.<parameter>" for n in nodes)
            print(f"slung {who}: override '{text}' must name {names}", file=sys.stderr)
            return None
        overrides[node][name] = value
    return overrides


def cmd_replay(args: argparse.Namespace) -> int:
    """Replay a bag's sensor topics through the estimator core; new bag + summary.

    The estimator is configured as the recorded run was (the bag's configuration), ``--set`` on
    top; ``--remap FROM:=TO`` renames the bag's topics as they are read.
    """
    from .outputs import RunDirectory
    from .replay import parse_remap, replay

    bag = pathlib.Path(args.bag)
    if not bag.exists():
        print(f"slung replay: {bag} does not exist", file=sys.stderr)
        return 2
    overrides = node_overrides(args.set, ("ekf", "tracker"), "replay")
    if overrides is None:
        return 2
    try:
        remap = parse_remap(args.remap)
    except ValueError as exc:
        print(f"slung replay: {exc}", file=sys.stderr)
        return 2
    target = RunDirectory(pathlib.Path(args.out or f"{bag.parent}/replay"))
    if target.holds_run() and not args.force:
        print(
            f"slung replay: {target.path} holds a run already; pass --force to replace it",
            file=sys.stderr,
        )
        return 2
    staging = target.staging()
    try:
        counts = replay(bag, staging / "bag", overrides["ekf"], remap, overrides["tracker"])
    except (ValueError, FileNotFoundError) as exc:
        print(f"slung replay: {exc}", file=sys.stderr)
        target.discard(staging)
        return 2
    print(
        f"slung replay: {counts['in']} messages in, {counts['estimates']} estimates out -> "
        f"{target.path / 'bag'}"
    )
    try:
        code = write_outputs(
            staging / "bag",
            staging,
            _step_time(args.step_time, bag),
            animate=args.animation,
            final=target.path,
        )
    except (ValueError, OSError) as exc:  # e.g. a damaged bag whose states were lost
        print(f"slung replay: {bag}: no summary of the replay: {exc}", file=sys.stderr)
        target.discard(staging)
        return 2
    target.replace_with(staging)
    return code


def _step_time(given: float | None, bag: pathlib.Path) -> float:
    """Return the x/y step time: ``given``, else the recorded scenario's, else 5 s."""
    from .core.configuration import bag_configuration

    if given is not None:
        return given
    recorded = bag_configuration(bag) or {}
    return float(recorded.get("scenario", {}).get("step_time", 5.0))


def _cluster_study(args: argparse.Namespace, command: str, study) -> int:
    """Run ``study(client, first_domain)`` on the Dask cluster of ``args``; 1 after an error."""
    from slung_tuning.cluster import dask_client

    try:
        with dask_client(args.scheduler, args.workers) as client:
            study(client, args.domain_id or _default_domain_id())
    except (ValueError, RuntimeError, OSError) as exc:
        print(f"slung {command}: {exc}", file=sys.stderr)
        return 1
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run the cable-length study: qdrone_tracking per length, RMS error against L."""
    from .sweep import run_sweep

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"slung sweep: cable lengths {args.lengths} m, {args.duration} s each -> {out}")
    code = _cluster_study(
        args, "sweep", lambda c, d: run_sweep(args.lengths, out, args.duration, c, d)
    )
    if code == 0:
        print(f"  wrote {out / 'sweep.json'} and {out / 'sweep.png'}")
    return code


def cmd_study_plants(args: argparse.Namespace) -> int:
    """Tune IO and FO on every plant of a grid, fly them three ways, write study.md (resumable)."""
    from .study import run_study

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

    code = _cluster_study(args, "study plants", study)
    if code == 0:
        print(f"  wrote {out / 'study.md'}, {out / 'study.json'} and {out / 'study.png'}")
    return code


def cmd_robustness(args: argparse.Namespace) -> int:
    """Fly the EKF over the envelope of model error and wind, thesis filter and ours."""
    from .robustness import run_robustness

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"slung robustness: thesis_step, {args.duration:g} s per case and filter -> {out}")
    code = _cluster_study(
        args,
        "robustness",
        lambda c, d: run_robustness(
            out, args.duration, c, d, seed=args.seed, presets=args.presets
        ),
    )
    if code == 0:
        print((out / "robustness.md").read_text())
    return code


def cmd_bag_reindex(args: argparse.Namespace) -> int:
    """Make a bag whose recorder was killed readable again (complete MCAP, metadata.yaml)."""
    from .core.bagio import reindex
    from .core.topics import CUSTOM_DATA_KEY, PARAMETERS_TOPIC

    bag = pathlib.Path(args.bag)
    if not bag.is_dir():
        print(f"slung bag reindex: {bag} is not a bag directory", file=sys.stderr)
        return 2
    try:
        count = reindex(bag, CUSTOM_DATA_KEY, PARAMETERS_TOPIC)
    except (OSError, ValueError, KeyError) as exc:
        print(f"slung bag reindex: {exc}", file=sys.stderr)
        return 2
    print(f"slung bag reindex: {count} messages recovered into {bag} (metadata.yaml rebuilt)")
    return 0


def cmd_bag_recover(args: argparse.Namespace) -> int:
    """Reindex the run a hard kill left beside DIR, mark it interrupted, move it into DIR."""
    from .outputs import RunDirectory
    from .recover import RecoverError, recover

    directory = pathlib.Path(args.dir)
    try:
        recovered, staging = recover(directory, args.force)
    except (RecoverError, FileNotFoundError, ValueError, OSError) as exc:
        print(f"slung bag recover: {exc}", file=sys.stderr)
        return 2
    print(f"slung bag recover: {recovered.messages} messages recovered from {recovered.staging}")
    try:
        write_outputs(
            staging / "bag",
            staging,
            _step_time(None, staging / "bag"),
            animate=args.animation,
            final=directory,
        )
    except ValueError as exc:  # a bag with no state yet: kept, without a summary
        print(f"slung bag recover: no summary ({exc})", file=sys.stderr)
    RunDirectory(directory).replace_with(staging)
    print(f"  -> {directory / 'bag'}, {directory / 'summary.json'} (status: interrupted)")
    for other in recovered.others:
        print(f"slung bag recover: an older leftover remains: {other}", file=sys.stderr)
    return 0


def cmd_bag_info(args: argparse.Namespace) -> int:
    """Topics, types, counts and duration of a bag, counted from what is readable in it."""
    from .core.bagio import BagDamaged, bag_claims, read_raw

    bag = pathlib.Path(args.bag)
    counts: dict[tuple[str, str], int] = {}
    first = last = None
    try:
        for topic, msgtype, stamp, _ in read_raw(bag):
            counts[topic, msgtype] = counts.get((topic, msgtype), 0) + 1
            first = stamp if first is None else min(first, stamp)
            last = stamp if last is None else max(last, stamp)
    except (BagDamaged, OSError) as exc:
        print(f"slung bag info: {exc}", file=sys.stderr)
        return 2
    duration = (last - first) * 1e-9 if counts else 0.0
    total = sum(counts.values())
    print(f"bag: {bag}\nduration: {duration:.3f} s\nmessages: {total}")
    for (topic, msgtype), n in counts.items():
        print(f"  {topic:32s} {msgtype:40s} {n:8d}")
    claimed = bag_claims(bag)
    if claimed is not None and claimed > total:
        print(
            f"slung bag info: {bag} is damaged: {total} of the {claimed} messages its index "
            f"lists are readable, {claimed - total} lost",
            file=sys.stderr,
        )
    return 0


def cmd_bag_play(args: argparse.Namespace) -> int:
    """Publish a bag on its topics with /clock (the player node, in this process)."""
    import rclpy
    from rclpy.parameter import Parameter

    from slung_model.parameters import ParameterRangeError

    from .nodes.player import PlayerNode

    rclpy.init()
    try:
        node = PlayerNode(
            parameter_overrides=[
                Parameter("bag", value=args.bag),
                Parameter("rate", value=args.rate),
                Parameter("exclude", value=args.exclude or [""]),
            ]
        )
    except (ParameterRangeError, ValueError, OSError) as exc:  # ValueError: BagDamaged
        print(f"slung bag play: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    try:
        rclpy.spin_until_future_complete(node, node.done)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def cmd_tune(args: argparse.Namespace) -> int:
    """Tune one controller by PSO on a scenario; write gains YAML, convergence plot, tune.json."""
    import json

    from slung_tuning.cluster import dask_client, describe

    from .tune import convergence_plot, default_config, tune, tuning_problem, write_gains_yaml

    scenario = _scenario_or_none(args, "tune")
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
    from slung_tuning.cluster import dask_client

    from .compare import run_compare

    scenario = _scenario_or_none(args, "compare")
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
                base_domain=args.domain_id or _default_domain_id(),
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

    from .tune_ekf import TARGET_PCT, tune_ekf

    bags = [pathlib.Path(b) for b in args.bags + args.test]
    missing = [str(b) for b in bags if not b.is_dir()]
    if missing:
        print(f"slung tune-ekf: not a bag directory: {', '.join(missing)}", file=sys.stderr)
        return 2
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
    from slung_bringup.approx import write_approx_report

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(write_approx_report(out, alpha=args.alpha))
    return 0


def _cluster_options(parser: argparse.ArgumentParser) -> None:
    """``--workers`` / ``--scheduler``: where the study's Dask tasks run."""
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        help="worker processes of the embedded Dask LocalCluster (default: one per core)",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:PORT",
        help="run on this Dask cluster (dask scheduler + dask worker) instead of a local one",
    )


def _animation_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--no-animation",
        dest="animation",
        action="store_false",
        help="skip animation.gif (quicker for short runs)",
    )


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``slung``."""
    from slung_estimation.core.config import PRESET_PARAMETER, PRESETS

    presets_help = f"ekf.preset: {PRESET_PARAMETER.description}"
    parser = argparse.ArgumentParser(
        prog="slung", description="slung: drone + slung-payload ROS 2 workspace CLI"
    )
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser(
        "run", help="run a scenario in lockstep, record a bag, write summary and report"
    )
    run.add_argument("scenario", help="scenario name (thesis_step, ...) or a YAML path")
    run.add_argument("--out", help="output directory (default bags/<scenario>-<controller>)")
    run.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override: <node>.<parameter>=v, a shared quantity (cable_length=...), seed=N, "
        f"duration=S; {presets_help}",
    )
    group = run.add_mutually_exclusive_group()
    group.add_argument(
        "--composed",
        dest="layout",
        action="store_const",
        const="composed",
        help="all nodes in one process, one executor (default without sensing nodes)",
    )
    group.add_argument(
        "--split",
        dest="layout",
        action="store_const",
        const="split",
        help="the lockstep loop in one process, sensing, estimation and recording in another "
        "(default with sensing nodes)",
    )
    group.add_argument(
        "--isolated",
        dest="layout",
        action="store_const",
        const="isolated",
        help="one process per node, resolved like ros2 run",
    )
    run.add_argument(
        "--domain-id",
        type=int,
        default=None,
        help="ROS_DOMAIN_ID for the run (default: from the pid)",
    )
    run.add_argument(
        "--force", action="store_true", help="replace a run already in --out (default: refuse)"
    )
    _animation_flag(run)
    run.add_argument(
        "--live",
        action="store_true",
        help="serve the run over the Foxglove WebSocket protocol (open it in Foxglove)",
    )
    run.add_argument("--live-host", default="127.0.0.1", help="address of the live view")
    run.add_argument("--live-port", type=int, default=8765, help="port of the live view")
    run.set_defaults(func=cmd_run)
    report = sub.add_parser(
        "report", help="rebuild summary.json, report.md and figures from a bag"
    )
    report.add_argument("bag")
    report.add_argument("--out", help="output directory (default: the bag's parent)")
    report.add_argument(
        "--step-time",
        type=float,
        default=None,
        help="time of the x/y step [s] (default: the recorded scenario's)",
    )
    _animation_flag(report)
    report.set_defaults(func=cmd_report)
    rep = sub.add_parser(
        "replay", help="replay a bag's sensors through the estimator core (offline)"
    )
    rep.add_argument("bag")
    rep.add_argument("--out", help="output directory (default: <bag's parent>/replay)")
    rep.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="ekf.NAME=VALUE",
        help=f"estimator parameter on top of the recorded ones; {presets_help}",
    )
    rep.add_argument(
        "--step-time",
        type=float,
        default=None,
        help="time of the x/y step [s] (default: the recorded scenario's)",
    )
    rep.add_argument(
        "--remap",
        action="append",
        default=[],
        metavar="FROM:=TO",
        help="rename a topic of the bag (e.g. /velodyne_points:=/slung/lidar/points)",
    )
    rep.add_argument("--force", action="store_true", help="replace a run already in --out")
    _animation_flag(rep)
    rep.set_defaults(func=cmd_replay)
    sweep = sub.add_parser(
        "sweep", help="cable-length study: qdrone_tracking for several L, error against L"
    )
    sweep.add_argument(
        "--lengths", type=float, nargs="+", default=[0.6, 0.8, 1.0, 1.5, 2.0, 2.5, 3.0]
    )
    sweep.add_argument("--duration", type=float, default=40.0, help="sim seconds per run")
    sweep.add_argument("--out", default="bags/sweep", help="output directory")
    sweep.add_argument(
        "--domain-id", type=int, default=None, help="first ROS domain (one per run)"
    )
    _cluster_options(sweep)
    sweep.set_defaults(func=cmd_sweep)
    study = sub.add_parser("study", help="studies over many tunings")
    study_sub = study.add_subparsers(dest="study_command", required=True)
    plants = study_sub.add_parser(
        "plants", help="IO against FO, each tuned, on every plant of a grid (resumable)"
    )
    plants.add_argument(
        "--grid",
        default="reduced",
        help="grid name (reduced, full) or a grid YAML with 'axes' or 'plants'",
    )
    plants.add_argument("--scenario", default="thesis_step")
    plants.add_argument(
        "--iterations", type=int, default=300, help="safety cap on PSO iterations per tuning"
    )
    plants.add_argument(
        "--swarm", type=int, default=None, help="swarm size (default min(100, 10 * variables))"
    )
    plants.add_argument("--seed", type=int, default=0, help="first seed")
    plants.add_argument("--seeds", type=int, default=3, help="tunings per controller and plant")
    plants.add_argument("--out", default="bags/study-plants")
    plants.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="scenario override"
    )
    _cluster_options(plants)
    plants.set_defaults(func=cmd_study_plants, domain_id=None)
    bag = sub.add_parser("bag", help="bag tools")
    bag_sub = bag.add_subparsers(dest="bag_command", required=True)
    reindex = bag_sub.add_parser(
        "reindex", help="rebuild a bag whose recorder was killed (as ros2 bag reindex)"
    )
    reindex.add_argument("bag")
    reindex.set_defaults(func=cmd_bag_reindex)
    recover_p = bag_sub.add_parser(
        "recover",
        help="move the run a hard kill left beside DIR into DIR (reindexed, marked interrupted)",
    )
    recover_p.add_argument("dir", help="the --out directory of the killed run")
    recover_p.add_argument("--force", action="store_true", help="replace a run already in DIR")
    _animation_flag(recover_p)
    recover_p.set_defaults(func=cmd_bag_recover)
    info = bag_sub.add_parser("info", help="topics, types and counts of a bag")
    info.add_argument("bag")
    info.set_defaults(func=cmd_bag_info)
    play = bag_sub.add_parser(
        "play", help="publish a bag on its topics with /clock (feeds e.g. the ekf node)"
    )
    play.add_argument("bag")
    play.add_argument("--rate", type=float, default=1.0, help="speed relative to the recording")
    play.add_argument(
        "--exclude", action="append", default=[], metavar="TOPIC", help="topic not to publish"
    )
    play.set_defaults(func=cmd_bag_play)
    tune = sub.add_parser(
        "tune", help="PSO tuning of a controller (thesis 6.2.2); writes a gains YAML"
    )
    tune.add_argument("--controller", choices=("io", "fo", "smc", "lqi"), default="io")
    tune.add_argument("--scenario", default="thesis_step", help="scenario to tune on")
    tune.add_argument(
        "--swarm", type=int, default=None, help="swarm size (default min(100, 10 * variables))"
    )
    tune.add_argument(
        "--iterations",
        type=int,
        default=30,
        help="iteration cap (the thesis's stall rule may stop earlier)",
    )
    tune.add_argument("--seed", type=int, default=0)
    tune.add_argument("--out", help="gains YAML (default bags/tune/<controller>/gains.yaml)")
    tune.add_argument(
        "--checkpoint", help="checkpoint file, resumed if present (default next to --out)"
    )
    _cluster_options(tune)
    tune.add_argument(
        "--bounds", help="bounds YAML (default: slung_tuning's config/tuning_bounds.yaml)"
    )
    tune.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="scenario override"
    )
    tune.set_defaults(func=cmd_tune)
    compare = sub.add_parser(
        "compare",
        help="tune IO, FO, SMC alike, fly them and the payload rows, write compare.md",
    )
    compare.add_argument("--scenario", default="thesis_step")
    compare.add_argument(
        "--controllers", nargs="+", choices=("io", "fo", "smc"), default=["io", "fo", "smc"]
    )
    compare.add_argument(
        "--iterations",
        type=int,
        default=300,
        help="safety cap on PSO iterations per tuning (the stall rule stops them)",
    )
    compare.add_argument(
        "--swarm", type=int, default=None, help="swarm size (default min(100, 10 * variables))"
    )
    compare.add_argument("--seed", type=int, default=0, help="first seed")
    compare.add_argument(
        "--seeds", type=int, default=3, help="tunings per controller: seeds --seed, --seed+1, ..."
    )
    compare.add_argument(
        "--domain-id", type=int, default=None, help="first ROS domain of the graph runs"
    )
    _cluster_options(compare)
    compare.add_argument("--out", default="bags/compare")
    compare.add_argument(
        "--no-graph",
        action="store_true",
        help="skip every slung run flight (the tuned gains' and the graph rows')",
    )
    compare.add_argument(
        "--rows",
        nargs="*",
        choices=("lqi", "io+zvd"),
        default=["lqi", "io+zvd"],
        help="rows flown through the graph with the EKF for every seed (none: --rows)",
    )
    compare.add_argument(
        "--tunings",
        default=None,
        metavar="COMPARE_JSON",
        help="fly the tuned gains of an earlier compare.json instead of tuning again",
    )
    compare.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="scenario override"
    )
    compare.set_defaults(func=cmd_compare)
    robust = sub.add_parser(
        "robustness", help="the EKF over mass, damping and wind errors: thesis filter and ours"
    )
    robust.add_argument("--duration", type=float, default=10.0, help="sim seconds per run")
    robust.add_argument("--out", default="bags/robustness", help="output directory")
    robust.add_argument(
        "--seed", type=int, default=None, help="seed of every run (default: the scenario's)"
    )
    robust.add_argument(
        "--domain-id", type=int, default=None, help="first ROS domain (one per run)"
    )
    robust.add_argument(
        "--presets",
        nargs="+",
        default=list(PRESETS),
        choices=list(PRESETS),
        help="the EKF presets to fly on every case (default: all)",
    )
    _cluster_options(robust)
    robust.set_defaults(func=cmd_robustness)
    tune_ekf = sub.add_parser(
        "tune-ekf",
        help="fit the EKF's noise to recorded runs: R measured, W by NEES consistency",
    )
    tune_ekf.add_argument("bags", nargs="+", help="training bags (runs with truth)")
    tune_ekf.add_argument(
        "--test", action="append", default=[], metavar="BAG", help="held-out bag to report on"
    )
    tune_ekf.add_argument(
        "--out", default="bags/tune-ekf/ekf_noise.yaml", help="ekf parameters file to write"
    )
    tune_ekf.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="ekf.NAME=VALUE",
        help="the filter to fit (e.g. ekf.model=disturbance); kept in the parameters file",
    )
    tune_ekf.add_argument(
        "--ring-quantization",
        action="store_true",
        help="also fit the VLP-16 ring quantization of the detections (ekf.ring_error) and "
        "measure their R on what it leaves",
    )
    tune_ekf.add_argument(
        "--accelerometer",
        action="store_true",
        help="also measure the accelerometer's R (ekf.accel_noise) and fit the filter with it",
    )
    tune_ekf.set_defaults(func=cmd_tune_ekf)
    _survey_commands(sub)
    approx = sub.add_parser(
        "approx", help="Bode comparison of the fractional approximations (figs. 5.4/5.5)"
    )
    approx.add_argument("--out", default="bags/approx", help="output directory")
    approx.add_argument("--alpha", type=float, default=0.5, help="order of s^alpha")
    approx.set_defaults(func=cmd_approx)
    return parser


def _survey_commands(sub) -> None:
    """``slung survey plan`` and ``slung survey export``."""
    survey = sub.add_parser("survey", help="plan a GPR survey, export its traces")
    survey_sub = survey.add_subparsers(dest="survey_command", required=True)
    plan = survey_sub.add_parser(
        "plan", help="write the scenario of a lawnmower over an area (slung run flies it)"
    )
    plan.add_argument("--rect", help="X0,Y0,X1,Y1: a rectangle in map [m]")
    plan.add_argument("--area", help="'x,y x,y x,y ...': a polygon in map [m]")
    plan.add_argument(
        "--area-geodetic", help="'lat,lon lat,lon ...': a polygon in WGS-84 (needs --datum)"
    )
    plan.add_argument("--datum", help="LAT,LON,ALT of map's origin (WGS-84, deg and m)")
    plan.add_argument("--spacing", type=float, default=1.0, help="between the lines [m]")
    plan.add_argument("--speed", type=float, default=1.0, help="on the lines [m/s]")
    plan.add_argument(
        "--antenna-height", type=float, default=0.5, help="of the payload's bottom [m]"
    )
    plan.add_argument("--lead-in", type=float, default=1.0, help="straight before a line [m]")
    plan.add_argument(
        "--turn-radius", type=float, help="of the turns' quarter circles [m] (spacing / 2)"
    )
    plan.add_argument(
        "--max-acceleration", type=float, default=0.5, help="along and across the path [m/s^2]"
    )
    plan.add_argument("--heading", type=float, default=0.0, help="lines' direction from x [deg]")
    plan.add_argument("--base", default="gpr_terrain", help="scenario whose nodes fly it")
    plan.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override in the base (plant.ground_slope=[0,0], cable_length=1.5, ...)",
    )
    plan.add_argument("--out", required=True, help="the scenario YAML to write")
    plan.set_defaults(func=_survey("cmd_survey_plan"))
    export = survey_sub.add_parser("export", help="a survey bag's traces for GPR software")
    export.add_argument("bag")
    export.add_argument("--out", required=True, help="directory for the trace files")
    export.add_argument("--datum", help="LAT,LON,ALT of map's origin (needed but for csv)")
    export.add_argument(
        "--format",
        action="append",
        choices=("csv", "dzg", "cor", "impdar"),
        help="csv | dzg (GSSI) | cor (MALA) | impdar (kinematic csv); repeatable (default: all "
        "with --datum, else csv)",
    )
    trigger = export.add_mutually_exclusive_group()
    trigger.add_argument("--trace-rate", type=float, help="traces per second (default 20)")
    trigger.add_argument("--trace-distance", type=float, help="a trace every this many m")
    export.add_argument(
        "--utc-start", default="2026-06-01T12:00:00", help="UTC of sim time 0 (ISO 8601)"
    )
    export.add_argument(
        "--all", action="store_true", help="traces in the turns too (line -1), not the lines only"
    )
    export.set_defaults(func=_survey("cmd_survey_export"))


def _survey(name: str):
    def run(args: argparse.Namespace) -> int:
        from . import survey

        return getattr(survey, name)(args)

    return run


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``slung`` console script."""
    args = build_parser().parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())
