"""Run a scenario's node graph in lockstep and record it, in one of three layouts.

- ``composed``: every node and the recorder in this process, on one executor;
- ``split``: the lockstep loop (``LOOP_NODES``) here, the sensing chain, the estimator and the
  recorder in one ``container`` process beside it, so that two cores work;
- ``isolated``: one process per node, each resolved through the ament index as ``ros2 run`` does.

Lockstep makes the layout invisible in the results: the same seed gives the same summary.
"""

from __future__ import annotations

import contextlib
import dataclasses
from dataclasses import dataclass
import os
import pathlib
import signal
import sys
import time

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock as ClockMessage

from slung_bringup.children import Children, RunFailed
from slung_bringup.container import RUNNER_NODES, node_class
from slung_bringup.core.configuration import configuration_yaml, resolve_run
from slung_bringup.core.scenario import (
    CLOCK_READERS,
    Scenario,
    ScenarioError,
    check_known,
    share_dirs,
)
from slung_bringup.core.scene import scene_model
from slung_ros.executors import (
    make_executor,
    single_threaded_blas,
    spin_until_done,
    watching_signals,
    wind_down,
)

#: The lockstep path (plant → controller → mixer → plant) and the setpoints it follows.
LOOP_NODES = ("plant", "controller", "mixer", "trajectory")
LAYOUTS = ("composed", "split", "isolated")
#: Where Fast DDS (2.x, Jazzy's) reads its default profiles from.
DDS_PROFILES_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"


def default_layout(scenario: Scenario) -> str:
    """``split`` when the scenario has nodes off the lockstep path, else ``composed``."""
    return "split" if any(n not in LOOP_NODES for n in scenario.nodes) else "composed"


@dataclass
class RunOutcome:
    """What a graph run produced; ``signal`` is the signal that ended it early, if one did."""

    bag: pathlib.Path
    wall_time_s: float
    sim_time_s: float
    signal: int | None = None
    signal_at: float | None = None  # time.monotonic() when it came

    @property
    def interrupted(self) -> bool:
        """Whether a signal ended the run before its duration."""
        return self.signal is not None

    def at(self, bag: pathlib.Path) -> RunOutcome:
        """Return this outcome, recorded into ``bag``."""
        return dataclasses.replace(self, bag=bag)


def _overrides(params: dict) -> list[Parameter]:
    return [Parameter(k, value=v) for k, v in params.items()]


def _progress(sim: float, total: float, wall: float) -> None:
    if sys.stderr.isatty():
        done = int(30 * min(sim / total, 1.0))
        sys.stderr.write(
            f"\r[{'#' * done}{'.' * (30 - done)}] {sim:6.2f}/{total:.1f} s sim, {wall:6.1f} s wall"
        )
        sys.stderr.flush()


def node_parameters(configuration: dict, name: str) -> dict:
    """Return the values node ``name`` is started with: the resolved ones, and its clock."""
    return {**configuration["nodes"][name], "use_sim_time": name in CLOCK_READERS}


def _checked_node(name: str, configuration: dict, context):
    """Return node ``name`` of the run; ``ScenarioError`` for parameters it lacks."""
    params = node_parameters(configuration, name)
    node = node_class(name)(context=context, parameter_overrides=_overrides(params))
    try:
        check_known(name, params, {k for k in params if node.has_parameter(k)})
    except ScenarioError:
        node.destroy_node()
        raise
    return node


def runner_nodes(
    scenario: Scenario, bag: pathlib.Path, configuration: dict, live: dict | None = None
) -> dict[str, dict]:
    """Return the runner's own nodes and their parameters: the recorder, and the live view.

    ``live`` (host, port) adds the Foxglove live view (``nodes.live``).
    """
    nodes = {
        "recorder": {
            "output": str(bag.resolve()),
            "use_sim_time": True,
            "reliable": scenario.lockstep,
            "configuration": configuration_yaml(configuration),
            **scene_model(configuration),
        }
    }
    if live is not None:
        nodes["live"] = {**live, **scene_model(configuration)}
    return nodes


def run_graph(
    layout: str,
    scenario: Scenario,
    bag: pathlib.Path,
    domain_id: int,
    configuration: dict | None = None,
    live: dict | None = None,
) -> RunOutcome:
    """Run ``scenario`` in ``layout`` (``LAYOUTS``) into ``bag`` (``live``: see runner_nodes)."""
    use_run_dds_profile()
    runners = {"composed": run_composed, "split": run_split, "isolated": run_isolated}
    return runners[layout](scenario, bag, domain_id, configuration, live)


def use_run_dds_profile() -> None:
    """Give this process and the run's children ``config/fastdds.xml``, unless one is set.

    Its short heartbeat lets the end of a run learn at once that every sample arrived
    (``wait_for_acks``) instead of after Fast DDS's default 3 s period. A profile of the user's
    own (the variable set already) is left as it is.
    """
    if os.environ.get(DDS_PROFILES_VARIABLE):
        return
    for directory in share_dirs("slung_bringup", "config"):
        if (directory / "fastdds.xml").is_file():
            os.environ[DDS_PROFILES_VARIABLE] = str(directory / "fastdds.xml")
            return


def run_composed(
    scenario: Scenario,
    bag: pathlib.Path,
    domain_id: int,
    configuration: dict | None = None,
    live: dict | None = None,
) -> RunOutcome:
    """All nodes in this process on one executor; returns when the plant reached the duration.

    SIGINT, SIGTERM and SIGHUP stop the plant; what is in flight still reaches the recorder,
    which then closes the bag. ``configuration`` (``resolve_run``'s, resolved here if None) is
    what the nodes are started with, and it is recorded with the run.
    """
    configuration = configuration or resolve_run(scenario)
    return _run_here(
        scenario,
        configuration,
        domain_id,
        list(scenario.nodes),
        runner_nodes(scenario, bag, configuration, live),
    ).at(bag)


def run_split(
    scenario: Scenario,
    bag: pathlib.Path,
    domain_id: int,
    configuration: dict | None = None,
    live: dict | None = None,
) -> RunOutcome:
    """Run the lockstep loop in this process, the other nodes and the recorder in a container.

    The container starts first and the plant only once its nodes are up; at the end the plant
    stops first, then the container drains what is in flight into the bag and closes it.
    """
    configuration = configuration or resolve_run(scenario)
    there = [n for n in scenario.nodes if n not in LOOP_NODES]
    sections = {n: node_parameters(configuration, n) for n in there}
    sections.update(runner_nodes(scenario, bag, configuration, live))
    children = Children(domain_id)
    try:
        children.start_container(sections)
        with _on_cores(children.cores[0]):  # the loop's threads, DDS's included, on its core
            outcome = _run_here(
                scenario,
                configuration,
                domain_id,
                [n for n in scenario.nodes if n in LOOP_NODES],
                {},
                children,
            )
        children.stop()
        children.check()
    finally:
        children.close()
    return outcome.at(bag)


@contextlib.contextmanager
def _on_cores(cores: set[int]):
    """Run this process (and the threads it starts meanwhile) on ``cores``, then as before."""
    before = os.sched_getaffinity(0)
    os.sched_setaffinity(0, cores)
    try:
        yield
    finally:
        os.sched_setaffinity(0, before)


def _run_here(
    scenario: Scenario,
    configuration: dict,
    domain_id: int,
    names: list[str],
    extras: dict[str, dict],
    children: Children | None = None,
) -> RunOutcome:
    """Spin ``names`` (the plant last) in this process until the plant is done or a signal.

    ``extras``: runner nodes to spin here too, with their parameters (``runner_nodes``). With
    ``children``, their nodes must be up before the plant starts.
    """
    single_threaded_blas()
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
            probe = rclpy.create_node("slung_run", context=context)
            nodes.append(probe)
            executor.add_node(probe)
            for name, params in extras.items():
                nodes.append(
                    node_class(name)(context=context, parameter_overrides=_overrides(params))
                )
            # the plant is built now, while the other processes start (its kernels take
            # seconds to load), and spun only once they are up: its first step waits till then
            plant = _checked_node("plant", configuration, context)
            try:
                nodes.extend(
                    _checked_node(n, configuration, context) for n in names if n != "plant"
                )
            except BaseException:
                plant.destroy_node()
                raise
            for node in nodes[1:]:
                executor.add_node(node)
            if children is not None:
                _wait_for_nodes(probe, executor, children.expected, children, watch)
                _settle_discovery(probe, executor)  # every endpoint between the processes
            else:
                _spin_for(executor, 0.3)  # let subscriptions match before the plant's first step
            if watch:
                nodes.append(plant)  # destroyed with the others
                return RunOutcome(pathlib.Path(), 0.0, 0.0, watch.signum, watch.first_at)
            nodes.append(plant)
            executor.add_node(plant)
            start = time.monotonic()
            failures: list[str] = []

            def tick() -> None:
                _progress(plant.sim.plant.time, scenario.duration, time.monotonic() - start)
                failure = _failure_of(nodes, children)
                if failure and not failures:  # stop the plant: the others wind down after it
                    failures.append(failure)
                    plant.stop("failed", failure)

            spin_until_done(
                executor,
                plant,
                plant.done,
                watch,
                on_signal=lambda: plant.stop(
                    "interrupted", f"by {signal.Signals(watch.signum).name}"
                ),
                on_tick=tick,
            )
            wall = time.monotonic() - start
            sim = plant.sim.plant.time
            _spin_for(executor, 0.3)  # what is in flight reaches the nodes here
            wind_down(executor, nodes)
        finally:
            for node in reversed(nodes):
                node.destroy_node()  # a recorder closes its bag here
            executor.shutdown()
            rclpy.try_shutdown(context=context)
    if sys.stderr.isatty():
        sys.stderr.write("\n")
    if failures and children is None:
        raise RunFailed(failures[0])
    return RunOutcome(pathlib.Path(), wall, sim, watch.signum, watch.first_at)


def _failure_of(nodes, children: Children | None) -> str | None:
    """Return what failed among the hosted ``nodes`` (their ``failure``) and the children."""
    for node in nodes:
        failure = getattr(node, "failure", None)
        if failure:
            return f"node '{node.get_name()}' failed: {failure}"
    return children.death() if children is not None else None


def _settle_discovery(probe, executor, quiet: float = 1.0, cap: float = 15.0) -> None:
    """Spin until the graph's endpoints have not changed for ``quiet`` s (at most ``cap`` s).

    The processes discover each other's publishers and subscriptions pairwise after their nodes
    are up; a reliable, volatile reader matched late misses what was sent before (seen: an
    isolated run's recorder without the first three LiDAR detections while the EKF had them,
    on a loaded machine). A fixed wait is too short under load, so this waits for the endpoint
    counts of every topic, as ``probe`` sees them, to stop changing.
    """

    def endpoints() -> list[tuple[str, int, int]]:
        return sorted(
            (topic, probe.count_publishers(topic), probe.count_subscribers(topic))
            for topic, _ in probe.get_topic_names_and_types()
        )

    deadline = time.monotonic() + cap
    seen, since = endpoints(), time.monotonic()
    while time.monotonic() < deadline and time.monotonic() - since < quiet:
        _spin_for(executor, 0.1)
        now = endpoints()
        if now != seen:
            seen, since = now, time.monotonic()


def _spin_for(executor, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)


def run_isolated(
    scenario: Scenario,
    bag: pathlib.Path,
    domain_id: int,
    configuration: dict | None = None,
    live: dict | None = None,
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
    clock = _ClockWatch()
    probe.create_subscription(ClockMessage, "/clock", clock.on_clock, 10)
    children = Children(domain_id)
    failed = False
    with watching_signals() as watch:
        try:
            for name, params in runner_nodes(scenario, bag, configuration, live).items():
                children.start(name, params, RUNNER_NODES[name][:2])
            others = [n for n in scenario.nodes if n != "plant"]
            for name in others:
                children.start(name, node_parameters(configuration, name))
            _wait_for_nodes(probe, probe_executor, children.expected, children, watch)
            _settle_discovery(probe, probe_executor)  # every endpoint between them
            if not watch:
                plant = children.start("plant", node_parameters(configuration, "plant"))
                while plant.poll() is None and not watch:
                    probe_executor.spin_once(timeout_sec=0.1)
                    children.check()
                    _progress(clock.t, scenario.duration, clock.stepping_s())
                children.check()
                _spin_for(probe_executor, 0.5)  # the last messages reach the recorder
        except RunFailed:
            failed = True
            raise
        finally:
            wall = clock.stepping_s()
            # after a death the others may wait on the dead one: a short grace, then a kill
            children.close(failed)
            probe_executor.shutdown()
            probe.destroy_node()
            rclpy.try_shutdown(context=context)
    if sys.stderr.isatty():
        sys.stderr.write("\n")
    return RunOutcome(bag, wall, clock.t, watch.signum, watch.first_at)


class _ClockWatch:
    """The plant's ``/clock`` as the runner's probe sees it: sim time, and when it stepped.

    The plant publishes ``/clock`` with its first outputs and at its last step, so the wall
    time between the first and the last message seen is the time it took to step: the same span
    a run in one process measures (its plant is built before its clock starts), without the
    plant process's start-up.
    """

    def __init__(self) -> None:
        self.t = 0.0
        self._first: float | None = None
        self._last: float | None = None

    def on_clock(self, msg: ClockMessage) -> None:
        self._last = time.monotonic()
        if self._first is None:
            self._first = self._last
        self.t = msg.clock.sec + msg.clock.nanosec * 1e-9

    def stepping_s(self) -> float:
        """Wall seconds from the first ``/clock`` to the last (0 before the first)."""
        if self._first is None:
            return 0.0
        return self._last - self._first


def _wait_for_nodes(probe, executor, expected: set[str], children: Children, watch) -> None:
    deadline = time.monotonic() + 60.0
    while not expected <= set(probe.get_node_names()) and not watch:
        executor.spin_once(timeout_sec=0.1)
        children.check()
        if time.monotonic() > deadline:
            missing = expected - set(probe.get_node_names())
            raise RuntimeError(f"nodes did not come up: missing {missing}")
