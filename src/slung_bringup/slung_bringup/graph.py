"""Run a scenario's node graph in lockstep and record it.

Composed (one process, one executor) or isolated (one process per node, each resolved through the
ament index as ``ros2 run`` does).
"""

from __future__ import annotations

from dataclasses import dataclass
import importlib
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import rclpy
import rclpy.clock
from rclpy.context import Context
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
import yaml

from slung_ros.executors import make_executor, resolve_executable

from .core.scenario import NODES, Scenario, ScenarioError, check_known
from .nodes.recorder import RecorderNode


@dataclass
class RunOutcome:
    """What a graph run produced."""

    bag: pathlib.Path
    wall_time_s: float
    sim_time_s: float
    interrupted: bool = False


def _node_class(name: str):
    module, cls = NODES[name][2].split(":")
    return getattr(importlib.import_module(module), cls)


def _overrides(params: dict) -> list[Parameter]:
    return [Parameter(k, value=v) for k, v in params.items()]


def _progress(sim: float, total: float, wall: float) -> None:
    if sys.stderr.isatty():
        done = int(30 * min(sim / total, 1.0))
        sys.stderr.write(
            f"\r[{'#' * done}{'.' * (30 - done)}] {sim:6.2f}/{total:.1f} s sim, {wall:6.1f} s wall"
        )
        sys.stderr.flush()


def annotate_bag(bag: pathlib.Path, data: dict) -> None:
    """Add ``data`` to the bag's metadata.yaml ``custom_data`` (scenario, controller, ...)."""
    path = bag / "metadata.yaml"
    meta = yaml.safe_load(path.read_text())
    info = meta["rosbag2_bagfile_information"]
    custom = dict(info.get("custom_data") or {})
    custom.update({k: str(v) for k, v in data.items()})
    info["custom_data"] = custom
    path.write_text(yaml.safe_dump(meta, sort_keys=False))


def _checked_node(name: str, scenario: Scenario, context):
    """Return the scenario's node ``name``; ``ScenarioError`` for parameters it lacks."""
    params = scenario.node_parameters(name)
    node = _node_class(name)(context=context, parameter_overrides=_overrides(params))
    try:
        check_known(name, params, {k for k in params if node.has_parameter(k)})
    except ScenarioError:
        node.destroy_node()
        raise
    return node


def run_composed(scenario: Scenario, bag: pathlib.Path, domain_id: int) -> RunOutcome:
    """All nodes in this process on one executor; returns when the plant reached the duration."""
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    # The experimental EventsExecutor stalls a free-running plant's 1 ms wall timer (seen with this
    # rclpy: the timer stops after a few ticks); lockstep is driven by messages and is fine with
    # it.
    if scenario.lockstep:
        executor = make_executor(context)
    else:
        from rclpy.executors import SingleThreadedExecutor

        executor = SingleThreadedExecutor(context=context)
    nodes = []
    interrupted = False
    try:
        recorder = RecorderNode(
            context=context,
            parameter_overrides=_overrides(
                {"output": str(bag), "use_sim_time": True, "reliable": scenario.lockstep}
            ),
        )
        nodes.append(recorder)
        for name in scenario.nodes:
            if name != "plant":
                nodes.append(_checked_node(name, scenario, context))
        for node in nodes:
            executor.add_node(node)
        _spin_for(executor, 0.3)  # let subscriptions match before the plant's first step
        plant = _checked_node("plant", scenario, context)
        nodes.append(plant)
        executor.add_node(plant)
        start = time.monotonic()
        progress = plant.create_timer(
            0.5,
            lambda: _progress(plant.sim.plant.time, scenario.duration, time.monotonic() - start),
            clock=rclpy.clock.Clock(clock_type=rclpy.clock.ClockType.STEADY_TIME),
        )
        try:
            executor.spin_until_future_complete(plant.done)
        except KeyboardInterrupt:
            interrupted = True
        plant.destroy_timer(progress)
        wall = time.monotonic() - start
        sim = plant.sim.plant.time
        _spin_for(executor, 0.3)  # drain what is in flight to the recorder
    finally:
        for node in reversed(nodes):
            node.destroy_node()  # the recorder closes its bag here
        executor.shutdown()
        rclpy.try_shutdown(context=context)
    if sys.stderr.isatty():
        sys.stderr.write("\n")
    return RunOutcome(bag, wall, sim, interrupted)


def _spin_for(executor, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)


def run_isolated(scenario: Scenario, bag: pathlib.Path, domain_id: int) -> RunOutcome:
    """Run one process per node, from its ament-index executable, with a params file."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), PYTHONUNBUFFERED="1")
    workdir = pathlib.Path(tempfile.mkdtemp(prefix="slung-run-"))
    procs: list[tuple[str, subprocess.Popen]] = []
    logs = []

    def start(name: str, package: str, executable: str, params: dict) -> None:
        params_file = workdir / f"{name}.yaml"
        params_file.write_text(yaml.safe_dump({name: {"ros__parameters": params}}))
        log = open(workdir / f"{name}.log", "w")
        logs.append(log)
        cmd = [
            resolve_executable(package, executable),
            "--ros-args",
            "--params-file",
            str(params_file),
        ]
        procs.append((name, subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)))

    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    probe = rclpy.create_node("slung_run_probe", context=context)
    from rclpy.executors import SingleThreadedExecutor

    probe_executor = SingleThreadedExecutor(context=context)
    probe_executor.add_node(probe)
    clock = {"t": 0.0}
    probe.create_subscription(
        Clock, "/clock", lambda m: clock.__setitem__("t", m.clock.sec + m.clock.nanosec * 1e-9), 10
    )
    interrupted = False
    start_wall = time.monotonic()
    try:
        start(
            "recorder",
            "slung_bringup",
            "recorder",
            {"output": str(bag.resolve()), "use_sim_time": True, "reliable": scenario.lockstep},
        )
        others = [n for n in scenario.nodes if n != "plant"]
        for name in others:
            package, executable, _ = NODES[name]
            start(name, package, executable, scenario.node_parameters(name))
        expected = {"recorder", *others}
        deadline = time.monotonic() + 60.0
        while not expected <= set(probe.get_node_names()):
            probe_executor.spin_once(timeout_sec=0.1)
            _check_alive(procs, workdir)
            if time.monotonic() > deadline:
                raise RuntimeError(
                    f"nodes did not come up: missing {expected - set(probe.get_node_names())}"
                )
        time.sleep(1.0)  # discovery of every endpoint between them
        package, executable, _ = NODES["plant"]
        start("plant", package, executable, scenario.node_parameters("plant"))
        start_wall = time.monotonic()
        try:
            while clock["t"] < scenario.duration - 1e-9:
                probe_executor.spin_once(timeout_sec=0.1)
                _check_alive(procs, workdir)
                _progress(clock["t"], scenario.duration, time.monotonic() - start_wall)
        except KeyboardInterrupt:
            interrupted = True
        wall = time.monotonic() - start_wall
        time.sleep(0.5)
    finally:
        for _name, proc in reversed(procs):
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        for _name, proc in procs:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
        for log in logs:
            log.close()
        probe_executor.shutdown()
        probe.destroy_node()
        rclpy.try_shutdown(context=context)
    if sys.stderr.isatty():
        sys.stderr.write("\n")
    shutil.rmtree(workdir, ignore_errors=True)
    return RunOutcome(bag, wall, clock["t"], interrupted)


def _check_alive(procs, workdir: pathlib.Path) -> None:
    for name, proc in procs:
        if proc.poll() is not None:
            log = (workdir / f"{name}.log").read_text()[-2000:]
            raise RuntimeError(f"node '{name}' exited with code {proc.returncode}:\n{log}")
