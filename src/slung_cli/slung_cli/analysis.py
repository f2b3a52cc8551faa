"""``slung report`` and ``slung replay``: a bag's summary, report and figures; a bag replayed."""

from __future__ import annotations

import argparse
import pathlib
import sys

from slung_cli.common import node_overrides


def cmd_report(args: argparse.Namespace) -> int:
    """Rebuild summary.json, report.md and figures from a recorded bag."""
    from slung_analysis.report import step_time_of, write_outputs

    bag = pathlib.Path(args.bag)  # the parser found it (``existing_bag``)
    out = pathlib.Path(args.out) if args.out else bag.parent
    held = [name for name in ("summary.json", "report.md") if (out / name).exists()]
    if held and not args.force:
        print(
            f"slung report: {out} holds {' and '.join(held)} already; pass --force to replace "
            "them, or --out DIR",
            file=sys.stderr,
        )
        return 2
    out.mkdir(parents=True, exist_ok=True)
    try:
        return write_outputs(
            bag,
            out,
            step_time_of(args.step_time, bag),
            animate=args.animation,
            figures=args.figures,
        )
    except (ValueError, OSError) as exc:  # a damaged bag (BagDamaged), a full disk
        print(f"slung report: {exc}", file=sys.stderr)
        return 2


def cmd_replay(args: argparse.Namespace) -> int:
    """Replay a bag's sensor topics through the estimator core; new bag + summary.

    The estimator is configured as the recorded run was (the bag's configuration), ``--set`` on
    top; ``--remap FROM:=TO`` renames the bag's topics as they are read.
    """
    from slung_analysis.replay import parse_remap, replay
    from slung_analysis.report import step_time_of, write_outputs
    from slung_bringup.core.bagio import annotate_bag
    from slung_bringup.outputs import RunDirectory

    bag = pathlib.Path(args.bag)  # the parser found it (``existing_bag``)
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
    annotate_bag(staging / "bag", {"bag": target.path / "bag"})
    try:
        code = write_outputs(
            staging / "bag",
            staging,
            step_time_of(args.step_time, bag),
            animate=args.animation,
            figures=args.figures,
            final=target.path,
        )
    except (ValueError, OSError) as exc:  # e.g. a damaged bag whose states were lost
        print(f"slung replay: {bag}: no summary of the replay: {exc}", file=sys.stderr)
        target.discard(staging)
        return 2
    target.replace_with(staging)
    return code
