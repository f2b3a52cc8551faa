#!/usr/bin/env python3
"""Benchmark (not a test): the ROS 2 transport floor on this machine, as a lockstep step sees it.

A ping-pong between two nodes, each echoing what it receives at once: cross-process (the other
node in a child process) and in-process (both nodes on one executor), with rclpy's
SingleThreadedExecutor and its EventsExecutor, for a ``std_msgs/Header``, a ``sensor_msgs/Imu``
and a 306 KiB ``PointCloud2`` (one VLP-16 scan). Reliable, depth 10, the first round trips
discarded as warm-up. Prints median and mean round trips, and the floor of a lockstep step of the
isolated graph: three hops (plant → controller → mixer → plant), a hop being half a round trip.

Usage: python bench/transport.py [round_trips]
"""

from __future__ import annotations

import multiprocessing
import statistics
import sys
import time

ROUND_TRIPS = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
WARM_UP = 100
DOMAIN = 87


def message(kind: str):
    """Return a message of ``kind`` (header | imu | cloud) and its class."""
    from sensor_msgs.msg import Imu, PointCloud2, PointField
    from std_msgs.msg import Header

    if kind == "header":
        return Header(), Header
    if kind == "imu":
        return Imu(), Imu
    fields = [PointField(name=n, offset=4 * i, datatype=7, count=1) for i, n in enumerate("xyz")]
    cloud = PointCloud2(
        height=1,
        width=14368,
        point_step=22,
        row_step=22 * 14368,
        fields=fields,
        data=bytes(22 * 14368),
    )
    return cloud, PointCloud2


def executor_of(kind: str, context):
    from rclpy.executors import SingleThreadedExecutor

    from slung_ros.executors import make_executor

    return make_executor(context) if kind == "events" else SingleThreadedExecutor(context=context)


def qos():
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE
    )


def echo(kind: str, executor_kind: str, ready, stop) -> None:
    """Child process: echo /ping on /pong until told to stop."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context, domain_id=DOMAIN)
    _, cls = message(kind)
    node = rclpy.create_node("pong", context=context)
    pub = node.create_publisher(cls, "/pong", qos())
    node.create_subscription(cls, "/ping", pub.publish, qos())
    executor = executor_of(executor_kind, context)
    executor.add_node(node)
    ready.set()
    from rclpy.task import Future

    never = Future()
    while not stop.is_set():
        executor.spin_until_future_complete(never, timeout_sec=0.2)
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=context)


def ping(kind: str, executor_kind: str, in_process: bool) -> list[float]:
    """Return the round trips [s] of ROUND_TRIPS pings after the warm-up."""
    import rclpy
    from rclpy.context import Context
    from rclpy.task import Future

    context = Context()
    rclpy.init(context=context, domain_id=DOMAIN)
    msg, cls = message(kind)
    node = rclpy.create_node("ping", context=context)
    executor = executor_of(executor_kind, context)
    executor.add_node(node)
    child = ready = stop = None
    if in_process:
        other = rclpy.create_node("pong", context=context)
        echo_pub = other.create_publisher(cls, "/pong", qos())
        other.create_subscription(cls, "/ping", echo_pub.publish, qos())
        executor.add_node(other)
    else:
        ctx = multiprocessing.get_context("spawn")
        ready, stop = ctx.Event(), ctx.Event()
        child = ctx.Process(target=echo, args=(kind, executor_kind, ready, stop))
        child.start()
        ready.wait(60)
    pub = node.create_publisher(cls, "/ping", qos())
    times: list[float] = []
    done = Future()
    sent = [0.0]

    def on_pong(_msg) -> None:
        times.append(time.perf_counter() - sent[0])
        if len(times) >= ROUND_TRIPS + WARM_UP:
            done.set_result(True)
            return
        sent[0] = time.perf_counter()
        pub.publish(msg)

    node.create_subscription(cls, "/pong", on_pong, qos())
    deadline = time.monotonic() + 30
    while (pub.get_subscription_count() < 1 or node.count_publishers("/pong") < 1) and (
        time.monotonic() < deadline
    ):
        executor.spin_until_future_complete(Future(), timeout_sec=0.05)
    time.sleep(0.5)
    sent[0] = time.perf_counter()
    pub.publish(msg)
    while not done.done():
        executor.spin_until_future_complete(done, timeout_sec=1.0)
    executor.shutdown()
    node.destroy_node()
    if stop is not None:
        stop.set()
        child.join(10)
    rclpy.try_shutdown(context=context)
    return times[WARM_UP:]


def main() -> int:
    rows = []
    floors = {}
    for in_process in (False, True):
        for executor_kind in ("single", "events"):
            for kind in ("header", "imu", "cloud"):
                rt = ping(kind, executor_kind, in_process)
                median, mean = statistics.median(rt), statistics.fmean(rt)
                where = "in-process" if in_process else "cross-process"
                rows.append((where, executor_kind, kind, median, mean))
                floors[(where, executor_kind, kind)] = median
    print(f"| ping-pong ({ROUND_TRIPS} round trips) | executor | message | median | mean |")
    print("|---|---|---|---|---|")
    for where, executor_kind, kind, median, mean in rows:
        print(
            f"| {where} | {executor_kind} | {kind} | {median * 1e6:.0f} µs | {mean * 1e6:.0f} µs |"
        )
    for executor_kind in ("single", "events"):
        hop = 0.5 * floors[("cross-process", executor_kind, "imu")]
        print(
            f"\nlockstep floor, isolated, {executor_kind}: 3 hops × {hop * 1e6:.0f} µs = "
            f"{3 * hop * 1e3:.3f} ms a step -> {30000 * 3 * hop:.1f} s for 30 s of sim"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
