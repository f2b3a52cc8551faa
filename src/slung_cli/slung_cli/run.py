"""``slung run``: a scenario through the graph, recorded, then summarized (``slung_analysis``)."""

from __future__ import annotations

import argparse
import importlib
import pathlib
import sys

from slung_bringup.core.scenario import ScenarioError
from slung_cli.common import default_domain_id, import_meanwhile, scenario_or_none

#: What writes a run's summary, report and figures: imported while the graph starts.
OUTPUTS_MODULE = "slung_analysis.report"


def cmd_run(args: argparse.Namespace) -> int:
    """Run a scenario, record it, write summary.json, report.md and figures.

    Everything is validated before anything is written; the run is recorded into a staging
    directory beside ``--out`` and moved there only when it has ended, so a refused or failed run
    leaves an earlier run in ``--out`` as it was, and an earlier run is replaced only with
    ``--force``. SIGINT, SIGTERM and SIGHUP end the run cleanly: the bag is finished, the summary
    says ``interrupted``, and the exit code is 128 + the signal's number.
    """
    from slung_bringup.core.bagio import annotate_bag
    from slung_bringup.core.configuration import resolve_run
    from slung_bringup.finish import finish_failed, finish_interrupted
    from slung_bringup.graph import default_layout, run_graph
    from slung_bringup.outputs import RunDirectory
    from slung_model.parameters import ParameterRangeError

    scenario = scenario_or_none(args, "run")
    if scenario is None:
        return 2
    if args.live_wait:
        if not args.live:
            print("slung run: --live-wait needs --live", file=sys.stderr)
            return 2
        # the live node takes slung/state once a viewer is there: one more subscriber to wait for
        waited = scenario.node_parameters("plant")["wait_for_subscribers"]
        scenario.nodes.setdefault("plant", {})["wait_for_subscribers"] = waited + 1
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
    if args.live:
        port = args.live_port or "a free port (the live node logs it)"
        waits = "; the flight starts when a viewer subscribes" if args.live_wait else ""
        print(f"  live view: ws://{args.live_host}:{port} (open it in Foxglove){waits}")
    annotation = {
        "scenario": scenario.name,
        "controller": scenario.controller_mode,
        "seed": scenario.seed,
        "bag": str(target.path / "bag"),
        "graph": mode,
    }
    import_meanwhile(OUTPUTS_MODULE)

    def outputs(*args, **kwargs) -> int:
        write_outputs = importlib.import_module(OUTPUTS_MODULE).write_outputs
        return write_outputs(*args, step_time=scenario.step_time, **kwargs)

    try:
        outcome = run_graph(
            mode,
            scenario,
            staging / "bag",
            args.domain_id or default_domain_id(),
            configuration,
            {"host": args.live_host, "port": args.live_port, "wait_for_viewer": args.live_wait}
            if args.live
            else None,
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
    code = outputs(
        staging / "bag", staging, animate=args.animation, figures=args.figures, final=target.path
    )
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
