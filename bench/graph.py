#!/usr/bin/env python3
"""Benchmark (not a test): the lockstep graph against its transport floor, in one run.

1. The floor: the isolated graph's ring with no work in it. Three processes pass the graph's own
   messages round as plant → controller → mixer do (MotorCommand → Imu → WrenchStamped →
   MotorCommand), each publishing the next message the moment it takes one, on the
   EventsExecutor, reliable, with a fourth process subscribing to all three topics as the
   recorder does (raw, nothing written). Per step: the wall time of one round.
2. The graph: ``slung run thesis_step`` composed, split (the default) and, without the LiDAR
   chain, isolated; the wall time of 30 s of sim from each summary (the plant's first step to
   its last, in every layout), and the whole command's time beside it (the processes' start-up,
   discovery, the bag's close, the report and its figures).

Prints one Markdown table: wall time, real-time factor, per-step cost, and the ratio to the
floor of the same shape (the ring with recorder for isolated; in-process rounds for composed
and split, whose loop runs in one process).

Usage: python bench/graph.py [steps]   (from the repository root; `make build` first)
"""

from __future__ import annotations

import json
import multiprocessing
import pathlib
import subprocess
import sys
import tempfile
import time

STEPS = int(sys.argv[1]) if len(sys.argv) > 1 else 5000
WARM_UP = 200
DOMAIN = 88
ROOT = pathlib.Path(__file__).resolve().parents[1]
#: (input topic, input type, output topic, output type) of each ring member
RING = (
    ("motor", "slung_msgs.msg:MotorCommand", "imu", "sensor_msgs.msg:Imu"),
    ("imu", "sensor_msgs.msg:Imu", "wrench", "geometry_msgs.msg:WrenchStamped"),
    ("wrench", "geometry_msgs.msg:WrenchStamped", "motor", "slung_msgs.msg:MotorCommand"),
)


def _cls(spec: str):
    import importlib

    module, name = spec.split(":")
    return getattr(importlib.import_module(module), name)


def _qos():
    from slung_ros.qos import LOCKSTEP_QOS

    return LOCKSTEP_QOS


def _spin(executor, stop) -> None:
    from rclpy.task import Future

    never = Future()
    while not stop.is_set():
        executor.spin_until_future_complete(never, timeout_sec=0.2)


def member(index: int, ready, stop) -> None:
    """Child process: ring member ``index`` (1 or 2), or the recorder (-1).

    On the cores ``slung run`` gives the node it stands for (``core_sets``).
    """
    import os

    import rclpy

    from slung_bringup.children import core_sets

    os.sched_setaffinity(0, core_sets()[index < 0])
    from rclpy.context import Context

    from slung_ros.executors import make_executor, single_threaded_blas

    single_threaded_blas()
    context = Context()
    rclpy.init(context=context, domain_id=DOMAIN)
    node = rclpy.create_node(f"member{index}" if index >= 0 else "recorder", context=context)
    if index < 0:
        for topic, spec, _, _ in RING:
            node.create_subscription(_cls(spec), topic, lambda _data: None, _qos(), raw=True)
    else:
        topic_in, spec_in, topic_out, spec_out = RING[index]
        out = _cls(spec_out)()
        pub = node.create_publisher(_cls(spec_out), topic_out, _qos())
        node.create_subscription(_cls(spec_in), topic_in, lambda _msg: pub.publish(out), _qos())
    executor = make_executor(context)
    executor.add_node(node)
    ready.set()
    _spin(executor, stop)
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=context)


def ring_floor(with_recorder: bool, in_process: bool) -> float:
    """Return the mean wall time of one ring round [s] over STEPS rounds after a warm-up.

    The ring's processes share the loop's core, the recorder has the others, as in a run.
    """
    import os

    import rclpy
    from rclpy.context import Context
    from rclpy.task import Future

    from slung_bringup.children import core_sets
    from slung_ros.executors import make_executor

    before = os.sched_getaffinity(0)
    os.sched_setaffinity(0, core_sets()[0])
    context = Context()
    rclpy.init(context=context, domain_id=DOMAIN)
    node = rclpy.create_node("member0", context=context)
    executor = make_executor(context)
    executor.add_node(node)
    ctx = multiprocessing.get_context("spawn")
    stop = ctx.Event()
    children = []
    others = ([-1] if with_recorder else []) + ([] if in_process else [1, 2])
    for index in others:
        ready = ctx.Event()
        child = ctx.Process(target=member, args=(index, ready, stop))
        child.start()
        ready.wait(60)
        children.append(child)
    if in_process:
        for index in (1, 2):
            other = rclpy.create_node(f"member{index}", context=context)
            topic_in, spec_in, topic_out, spec_out = RING[index]
            out = _cls(spec_out)()
            pub = other.create_publisher(_cls(spec_out), topic_out, _qos())
            other.create_subscription(
                _cls(spec_in), topic_in, lambda _m, pub=pub, out=out: pub.publish(out), _qos()
            )
            executor.add_node(other)
    topic_in, spec_in, topic_out, spec_out = RING[0]
    pub = node.create_publisher(_cls(spec_out), topic_out, _qos())
    first = _cls(spec_out)()
    rounds: list[float] = []
    done = Future()

    def on_motor(_msg) -> None:
        rounds.append(time.perf_counter())
        if len(rounds) >= STEPS + WARM_UP:
            done.set_result(True)
            return
        pub.publish(first)

    node.create_subscription(_cls(spec_in), topic_in, on_motor, _qos())
    readers = 1 + with_recorder  # of every ring topic: the next member, and the recorder

    def matched() -> bool:
        return all(
            node.count_subscribers(t) >= readers and node.count_publishers(t) >= 1
            for t in ("motor", "imu", "wrench")
        )

    deadline = time.monotonic() + 30
    while not matched() and time.monotonic() < deadline:
        executor.spin_until_future_complete(Future(), timeout_sec=0.05)
    time.sleep(1.0)  # the endpoints match each other after the graph shows them
    # a first message lost before that would stall the ring: sent again if none came round
    kick = node.create_timer(2.0, lambda: None if rounds else pub.publish(first))
    pub.publish(first)
    while not done.done():
        executor.spin_until_future_complete(done, timeout_sec=1.0)
    node.destroy_timer(kick)
    stop.set()
    for child in children:
        child.join(10)
    executor.shutdown()
    rclpy.try_shutdown(context=context)
    os.sched_setaffinity(0, before)
    return (rounds[-1] - rounds[WARM_UP]) / (len(rounds) - 1 - WARM_UP)


def run_graph(layout: str, *extra: str) -> tuple[dict, float]:
    """Run ``slung run thesis_step`` in ``layout``; return its summary and the command's time."""
    out = pathlib.Path(tempfile.mkdtemp(prefix=f"bench-{layout}-"))
    cmd = [str(ROOT / "slung"), "run", "thesis_step", f"--{layout}", "--out", str(out), "--force"]
    started = time.perf_counter()
    subprocess.run(
        [*cmd, *extra], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    return json.loads((out / "summary.json").read_text()), time.perf_counter() - started


def main() -> int:
    from slung_cli.testing import WITHOUT_SENSING

    floors = {
        "in-process ring": ring_floor(with_recorder=False, in_process=True),
        "ring of processes": ring_floor(with_recorder=False, in_process=False),
        "ring of processes + recorder process": ring_floor(with_recorder=True, in_process=False),
    }
    print(f"| floor ({STEPS} rounds, EventsExecutor) | per step | 30 s of sim |")
    print("|---|---|---|")
    for name, per_step in floors.items():
        print(f"| {name} | {per_step * 1e6:.0f} µs | {per_step * 30000:.1f} s |")
    rows = (
        ("composed (whole graph)", run_graph("composed"), "in-process ring"),
        ("split (whole graph; the default)", run_graph("split"), "in-process ring"),
        (
            "isolated, without the LiDAR chain",
            run_graph("isolated", *WITHOUT_SENSING),
            "ring of processes + recorder process",
        ),
    )
    header = "| `./slung run thesis_step` | wall for 30 s | real-time factor | per step | floor |"
    print(f"\n{header} ratio | whole command |")
    print("|---|---|---|---|---|---|---|")
    for name, (summary, command_s), floor_name in rows:
        wall = summary["wall_time_s"]
        per_step = wall / (summary["sim_time_s"] * 1000)
        floor = floors[floor_name]
        print(
            f"| {name} | {wall:.1f} s | {summary['real_time_factor']:.2f} | "
            f"{per_step * 1e6:.0f} µs | {floor * 1e6:.0f} µs ({floor_name}) | "
            f"{per_step / floor:.2f}× | {command_s:.1f} s |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
