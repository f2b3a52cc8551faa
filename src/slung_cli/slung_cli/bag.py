"""``slung bag info | play | reindex | recover``: the bag tools."""

from __future__ import annotations

import argparse
import pathlib
import sys


def cmd_bag_reindex(args: argparse.Namespace) -> int:
    """Make a bag whose recorder was killed readable again (complete MCAP, metadata.yaml)."""
    from slung_bringup.core.reindex import reindex
    from slung_bringup.core.topics import CUSTOM_DATA_KEY, PARAMETERS_TOPIC

    bag = pathlib.Path(args.bag)  # the parser found it (``existing_bag``)
    if not bag.is_dir():
        print(f"slung bag reindex: {bag} is a file; name the bag's directory", file=sys.stderr)
        return 2
    try:
        counts = reindex(bag, CUSTOM_DATA_KEY, PARAMETERS_TOPIC)
    except (OSError, ValueError, KeyError) as exc:
        print(f"slung bag reindex: {exc}", file=sys.stderr)
        return 2
    print(f"slung bag reindex: {counts} ({bag}, metadata.yaml rebuilt)")
    return 0


def cmd_bag_recover(args: argparse.Namespace) -> int:
    """Reindex the run a hard kill left beside DIR, mark it interrupted, move it into DIR."""
    from slung_analysis.report import step_time_of, write_outputs
    from slung_bringup.outputs import RunDirectory
    from slung_bringup.recover import RecoverError, recover

    directory = pathlib.Path(args.dir)
    try:
        recovered, staging = recover(directory, args.force)
    except (RecoverError, FileNotFoundError, ValueError, OSError) as exc:
        print(f"slung bag recover: {exc}", file=sys.stderr)
        return 2
    print(f"slung bag recover: {recovered.messages} (from {recovered.staging})")
    try:
        write_outputs(
            staging / "bag",
            staging,
            step_time_of(None, staging / "bag"),
            animate=args.animation,
            figures=args.figures,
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
    from slung_bringup.core.bagio import BagDamaged, bag_claims, read_raw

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

    from slung_bringup.nodes.player import PlayerNode
    from slung_model.parameters import ParameterRangeError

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
