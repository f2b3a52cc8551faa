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
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock as ClockMessage
import yaml

from slung_ros.executors import (
    make_executor,
    resolve_executable,
    spin_until_done,
    watching_signals,
)

from .core.configuration import configuration_yaml, resolve_run
from .core.scenario import NODES, Scenario, ScenarioError, check_known
from .nodes.recorder import RecorderNode


@dataclass
class RunOutcome:
    """What a graph run produced; ``signal`` is the signal that ended it early, if one did."""

    bag: pathlib.Path
    wall_time_s: float
    sim_time_s: float
    signal: int | None = None

    @property
    def interrupted(self) -> bool:
        """Whether a signal ended the run before its duration."""
        return self.signal is not None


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


def node_parameters(configuration: dict, name: str) -> dict:
    """Return the values node ``name`` is started with: the resolved ones, and its clock."""
    return {**configuration["nodes"][name], "use_sim_time": name != "plant"}


def _checked_node(name: str, configuration: dict, context):
    """Return node ``name`` of the run; ``ScenarioError`` for parameters it lacks."""
    params = node_parameters(configuration, name)
    node = _node_class(name)(context=context, parameter_overrides=_overrides(params))
    try:
        check_known(name, params, {k for k in params if node.has_parameter(k)})
    except ScenarioError:
        node.destroy_node()
        raise
    return node


def run_composed(
    scenario: Scenario, bag: pathlib.Path, domain_id: int, configuration: dict | None = None
) -> RunOutcome:
    """All nodes in this process on one executor; returns when the plant reached the duration.

    SIGINT, SIGTERM and SIGHUP stop the plant; what is in flight still reaches the recorder,
    which then closes the bag. ``configuration`` (``resolve_run``'s, resolved here if None) is
    what the nodes are started with, and it is recorded with the run.
    """
    configuration = configuration or resolve_run(scenario)
    context = Context()
    rclpy.init(
        context=context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO
    )
    # The experimental EventsExecutor stalls a free-running plant's 1 ms wall timer (seen with this
    # rclpy: the timer stops after a few ticks); lockstep is driven by messages and is fine with
    # it.
    if scenario.lockstep:
        executor = make_executor(context)
    else:
        executor = SingleThreadedExecutor(context=context)
    nodes = []
    with watching_signals() as watch:
        try:
            recorder = RecorderNode(
                context=context,
                parameter_overrides=_overrides(
                    {
                        "output": str(bag),
                        "use_sim_time": True,
                        "reliable": scenario.lockstep,
                        "configuration": configuration_yaml(configuration),
                    }
                ),
            )
            nodes.append(recorder)
            for name in scenario.nodes:
                if name != "plant":
                    nodes.append(_checked_node(name, configuration, context))
            for node in nodes:
                executor.add_node(node)
            _spin_for(executor, 0.3)  # let subscriptions match before the plant's first step
            plant = _checked_node("plant", configuration, context)
            nodes.append(plant)
            executor.add_node(plant)
            start = time.monotonic()

            spin_until_done(
                executor,
                plant,
                plant.done,
                watch,
                on_signal=lambda: plant.stop(
                    "interrupted", f"by {signal.Signals(watch.signum).name}"
                ),
                on_tick=lambda: _progress(
                    plant.sim.plant.time, scenario.duration, time.monotonic() - start
                ),
            )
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
    return RunOutcome(bag, wall, sim, watch.signum)


def _spin_for(executor, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)


class _Children:
    """The node processes of an isolated run: started from the ament index, stopped together."""

    def __init__(self, domain_id: int):
        self.env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), PYTHONUNBUFFERED="1")
        self.workdir = pathlib.Path(tempfile.mkdtemp(prefix="slung-run-"))
        self.procs: list[tuple[str, subprocess.Popen]] = []
        self._logs: list = []

    def start(self, name: str, params: dict, package_executable=None) -> subprocess.Popen:
        """Start node ``name`` (``NODES``) with ``params`` in a params file."""
        package, executable = package_executable or NODES[name][:2]
        params_file = self.workdir / f"{name}.yaml"
        params_file.write_text(yaml.safe_dump({name: {"ros__parameters": params}}))
        log = open(self.workdir / f"{name}.log", "w")
        self._logs.append(log)
        cmd = [
            resolve_executable(package, executable),
            "--ros-args",
            "--params-file",
            str(params_file),
        ]
        proc = subprocess.Popen(cmd, env=self.env, stdout=log, stderr=subprocess.STDOUT)
        self.procs.append((name, proc))
        return proc

    def check(self) -> None:
        """Raise if a node died; the plant ending with exit code 0 is the end of the run."""
        _check_alive(self.procs, self.workdir)

    def close(self) -> None:
        """Stop every child, close the logs, remove the work directory."""
        _stop_children(self.procs)
        for log in self._logs:
            log.close()
        shutil.rmtree(self.workdir, ignore_errors=True)


def run_isolated(
    scenario: Scenario, bag: pathlib.Path, domain_id: int, configuration: dict | None = None
) -> RunOutcome:
    """Run one process per node, from its ament-index executable, with a params file.

    The run ends when the plant process exits (it does at its duration) or on SIGINT, SIGTERM
    or SIGHUP, which reach every child as SIGINT; no child outlives the run.
    """
    configuration = configuration or resolve_run(scenario)
    context = Context()
    rclpy.init(
        context=context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO
    )
    probe = rclpy.create_node("slung_run_probe", context=context)
    probe_executor = SingleThreadedExecutor(context=context)
    probe_executor.add_node(probe)
    clock = {"t": 0.0}
    probe.create_subscription(
        ClockMessage,
        "/clock",
        lambda m: clock.__setitem__("t", m.clock.sec + m.clock.nanosec * 1e-9),
        10,
    )
    children = _Children(domain_id)
    start_wall = time.monotonic()
    with watching_signals() as watch:
        try:
            recorder = {
                "output": str(bag.resolve()),
                "use_sim_time": True,
                "reliable": scenario.lockstep,
                "configuration": configuration_yaml(configuration),
            }
            children.start("recorder", recorder, ("slung_bringup", "recorder"))
            others = [n for n in scenario.nodes if n != "plant"]
            for name in others:
                children.start(name, node_parameters(configuration, name))
            _wait_for_nodes(probe, probe_executor, {"recorder", *others}, children, watch)
            _spin_for(probe_executor, 1.0)  # discovery of every endpoint between them
            if not watch:
                plant = children.start("plant", node_parameters(configuration, "plant"))
                start_wall = time.monotonic()
                while plant.poll() is None and not watch:
                    probe_executor.spin_once(timeout_sec=0.1)
                    children.check()
                    _progress(clock["t"], scenario.duration, time.monotonic() - start_wall)
                children.check()
                _spin_for(probe_executor, 0.5)  # the last messages reach the recorder
        finally:
            wall = time.monotonic() - start_wall
            children.close()
            probe_executor.shutdown()
            probe.destroy_node()
            rclpy.try_shutdown(context=context)
    if sys.stderr.isatty():
        sys.stderr.write("\n")
    return RunOutcome(bag, wall, clock["t"], watch.signum)


def _wait_for_nodes(probe, executor, expected: set[str], children: _Children, watch) -> None:
    deadline = time.monotonic() + 60.0
    while not expected <= set(probe.get_node_names()) and not watch:
        executor.spin_once(timeout_sec=0.1)
        children.check()
        if time.monotonic() > deadline:
            missing = expected - set(probe.get_node_names())
            raise RuntimeError(f"nodes did not come up: missing {missing}")


def _stop_children(procs: list[tuple[str, subprocess.Popen]]) -> None:
    """SIGINT to the plant first (its last diagnostics reach the recorder), then to the rest.

    Each is waited for; one that hangs for 20 s is killed.
    """
    plant_first = sorted(procs, key=lambda item: item[0] != "plant")
    for i, (name, proc) in enumerate(plant_first):
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
        if name == "plant" or i == len(plant_first) - 1:
            for _, waited in plant_first[: i + 1]:
                _wait_or_kill(waited)


def _wait_or_kill(proc: subprocess.Popen) -> None:
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def _check_alive(procs, workdir: pathlib.Path) -> None:
    """Raise if a node died; the plant ending with exit code 0 is the end of the run."""
    for name, proc in procs:
        code = proc.poll()
        if code is not None and not (name == "plant" and code == 0):
            log = (workdir / f"{name}.log").read_text()[-2000:]
            raise RuntimeError(f"node '{name}' exited with code {code}:\n{log}")
