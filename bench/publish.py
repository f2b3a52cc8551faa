#!/usr/bin/env python3
"""Benchmark (not a test): what one publish costs as a message and as serialized bytes.

An ``Imu`` published 5000 times to a subscriber in another process (reliable, the lockstep QoS),
once as a message object (rclpy converts it from Python to C, then serializes it) and once as the
bytes ``slung_ros.serialized.FixedLayout`` builds (published as they are), with the cost of
``serialize_message`` and of a ``FixedLayout`` encode and read beside them. The reason the
lockstep loop's 1 kHz messages travel as bytes.

Usage: python bench/publish.py [publishes]
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import time
import timeit

PUBLISHES = int(sys.argv[1]) if len(sys.argv) > 1 else 5000
DOMAIN = "86"


def subscriber(ready, stop) -> None:
    """Take every Imu in this child process until ``stop``."""
    import rclpy
    from sensor_msgs.msg import Imu

    from slung_ros.executors import make_executor
    from slung_ros.qos import LOCKSTEP_QOS

    rclpy.init()
    node = rclpy.create_node("bench_reader")
    node.create_subscription(Imu, "bench/imu", lambda _data: None, LOCKSTEP_QOS, raw=True)
    executor = make_executor(None)
    executor.add_node(node)
    ready.set()
    while not stop.is_set():
        executor.spin_once(timeout_sec=0.05)
    rclpy.shutdown()


def per_publish(pub, payload, message) -> float:
    """Seconds per publish of ``payload`` (the stamp changed each time, as in the loop)."""
    start = time.perf_counter()
    pauses = 0
    for i in range(PUBLISHES):
        message.header.stamp.nanosec = i
        pub.publish(payload(i))
        if i % 50 == 0:  # let the reader keep up
            time.sleep(0.001)
            pauses += 1
    return (time.perf_counter() - start - pauses * 0.001) / PUBLISHES


def main() -> int:
    os.environ["ROS_DOMAIN_ID"] = DOMAIN
    import rclpy
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import Imu

    from slung_ros.qos import LOCKSTEP_QOS
    from slung_ros.serialized import IMU_FIELDS, FixedLayout

    context = multiprocessing.get_context("spawn")
    ready, stop = context.Event(), context.Event()
    child = context.Process(target=subscriber, args=(ready, stop))
    child.start()
    rclpy.init()
    node = rclpy.create_node("bench_writer")
    pub = node.create_publisher(Imu, "bench/imu", LOCKSTEP_QOS)
    ready.wait()
    while pub.get_subscription_count() < 1:
        time.sleep(0.01)
    time.sleep(0.5)
    message = Imu()
    message.header.frame_id = "base_link"
    layout = FixedLayout(message, IMU_FIELDS)
    values = [1.0, 0.0, 0.0, 0.0] + [0.1] * 6
    rows = []
    for round_ in (1, 2):
        as_message = per_publish(pub, lambda i: message, message)
        as_bytes = per_publish(pub, lambda i: layout.encode(i, *values), message)
        rows.append((round_, as_message, as_bytes))
    stop.set()
    child.join(10)
    rclpy.shutdown()
    data = layout.encode(1, *values)
    n = 20000
    print(f"| Imu, {PUBLISHES} publishes to a reader in another process | per publish |")
    print("|---|---|")
    for round_, as_message, as_bytes in rows:
        print(f"| round {round_}: as a message | {as_message * 1e6:.1f} µs |")
        label = f"round {round_}: as bytes (FixedLayout.encode included)"
        print(f"| {label} | {as_bytes * 1e6:.1f} µs |")
    t = timeit.timeit(lambda: serialize_message(message), number=n) / n
    print(f"| serialize_message(Imu) alone | {t * 1e6:.1f} µs |")
    t = timeit.timeit(lambda: layout.encode(1, *values), number=n) / n
    print(f"| FixedLayout.encode alone | {t * 1e6:.1f} µs |")
    t = timeit.timeit(lambda: layout.read(data), number=n) / n
    print(f"| FixedLayout.read alone | {t * 1e6:.1f} µs |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
