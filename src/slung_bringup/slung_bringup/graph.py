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
import functools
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

from slung_bringup.container import RUNNER_NODES, node_class
from slung_bringup.core.configuration import configuration_yaml, resolve_run
from slung_bringup.core.scenario import CLOCK_READERS, NODES, Scenario, ScenarioError, check_known
from slung_bringup.core.scene import scene_model
from slung_ros.executors import (
    make_executor,
    resolve_executable,
    single_threaded_blas,
    spin_until_done,
    watching_signals,
    wind_down,
)

#: The lockstep path (plant → controller → mixer → plant) and the setpoints it follows.
LOOP_NODES = ("plant", "controller", "mixer", "trajectory")
#: the nodes a lockstep step passes through: isolated, their processes share the loop's core (the
#: trajectory, which only follows /clock, goes with the others: isolated 25.4-28.5 s → 25.1 s)
LOCKSTEP_PATH = ("plant", "controller", "mixer")
LAYOUTS = ("composed", "split", "isolated")


#: How long each child may take to stop once the run has failed [s] (it may wait on the dead)
FAILED_PATIENCE_S = 3.0


class RunFailed(RuntimeError):
    """A process or a hosted node of the run failed; ``detail`` names it and its last error."""

    def __init__(self, detail: str, log: str = ""):
        super().__init__(f"{detail}\n{log}".rstrip())
        self.detail = detail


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
    runners = {"composed": run_composed, "split": run_split, "isolated": run_isolated}
    return runners[layout](scenario, bag, domain_id, configuration, live)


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
    children = _Children(domain_id)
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
    children: _Children | None = None,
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


def _failure_of(nodes, children: _Children | None) -> str | None:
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


def core_sets() -> tuple[set[int], set[int]]:
    """Return (the lockstep loop's core, the other cores) of the cores this process may use.

    The loop's hops are sequential, so its processes share one core: a hop's wake-up then stays
    on that core instead of crossing to another (on this 2-vCPU VM a cross-core wake-up is what
    made the isolated loop 1.4 ms a step; pinned: 1.0 ms). The sensing chain, the estimator and
    the recorder take the others. With one core, both are that core.
    """
    cores = sorted(os.sched_getaffinity(0))
    return ({cores[0]}, set(cores[1:]) or {cores[0]})


def as_child_process(cores: set[int] | None = None) -> None:
    """Prepare a node process before exec: its own process group, SIGINT when the runner dies.

    A terminal's Ctrl-C then reaches the runner only, which stops the children in order; a runner
    killed outright still takes its children with it (Linux's PR_SET_PDEATHSIG). ``cores``: the
    CPUs it may run on (``core_sets``).
    """
    os.setpgid(0, 0)
    if cores:
        os.sched_setaffinity(0, cores)
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGINT)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: children outlive a killed runner
        pass


class _PlainDumper(yaml.SafeDumper):
    """YAML without anchors and aliases: rcl's params-file parser refuses them."""

    def ignore_aliases(self, data) -> bool:
        return True


class _Children:
    """The node processes of a run: started from the ament index, stopped together."""

    def __init__(self, domain_id: int, pin: bool = True):
        self.env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), PYTHONUNBUFFERED="1")
        self.cores = core_sets() if pin else None
        self.workdir = pathlib.Path(tempfile.mkdtemp(prefix="slung-run-"))
        self.procs: list[tuple[str, subprocess.Popen]] = []
        self.expected: set[str] = set()  # the node names the children bring up
        self._stopped = False
        self._logs: list = []

    def start(self, name: str, params: dict, package_executable=None) -> subprocess.Popen:
        """Start node ``name`` (``NODES``) with ``params`` in a params file."""
        package, executable = package_executable or NODES[name][:2]
        return self._popen(name, [resolve_executable(package, executable)], {name: params})

    def start_container(self, sections: dict[str, dict]) -> subprocess.Popen:
        """Start one ``container`` process with the nodes of ``sections`` (name → params)."""
        executable = resolve_executable("slung_bringup", "container")
        return self._popen("container", [executable, *sections], sections)

    def _popen(self, label: str, command: list[str], sections: dict) -> subprocess.Popen:
        params_file = self.workdir / f"{label}.yaml"
        sections = {name: {"ros__parameters": p} for name, p in sections.items()}
        params_file.write_text(yaml.dump(sections, Dumper=_PlainDumper))
        log = open(self.workdir / f"{label}.log", "w")
        self._logs.append(log)
        cmd = [*command, "--ros-args", "--params-file", str(params_file)]
        cores = None if self.cores is None else self.cores[label not in LOCKSTEP_PATH]
        proc = subprocess.Popen(
            cmd,
            env=self.env,
            stdout=log,
            stderr=subprocess.STDOUT,
            preexec_fn=functools.partial(as_child_process, cores),
        )
        self.procs.append((label, proc))
        self.expected |= set(sections)
        return proc

    def check(self) -> None:
        """Raise ``RunFailed`` if a node died; the plant ending with 0 is the end of the run."""
        _check_alive(self.procs, self.workdir, self._stopped)

    def death(self) -> str | None:
        """Return what ``check`` would raise for, as one line, or None while all live."""
        try:
            self.check()
        except RunFailed as exc:
            return exc.detail
        return None

    def stop(self) -> None:
        """SIGINT to every child (the plant first), each waited for."""
        _stop_children(self.procs)
        self._stopped = True

    def close(self, failed: bool = False) -> None:
        """Stop every child, close the logs, remove the work directory.

        After a failure (``failed``) all at once with ``FAILED_PATIENCE_S`` each: the others may
        wait on the dead one.
        """
        if failed:
            _stop_children(self.procs, FAILED_PATIENCE_S, at_once=True)
        else:
            _stop_children(self.procs)
        for log in self._logs:
            log.close()
        shutil.rmtree(self.workdir, ignore_errors=True)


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
    children = _Children(domain_id)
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


def _wait_for_nodes(probe, executor, expected: set[str], children: _Children, watch) -> None:
    deadline = time.monotonic() + 60.0
    while not expected <= set(probe.get_node_names()) and not watch:
        executor.spin_once(timeout_sec=0.1)
        children.check()
        if time.monotonic() > deadline:
            missing = expected - set(probe.get_node_names())
            raise RuntimeError(f"nodes did not come up: missing {missing}")


#: The order in which an isolated run's processes stop: along the data flow, so that each one
#: has taken and passed on all it got before the next one is told to stop.
STOP_ORDER = (
    ("plant",),
    ("controller", "mixer", "trajectory"),
    ("vlp16",),
    ("tracker",),
    ("ekf",),
    ("live",),
    ("recorder", "container"),
)


def _stop_children(
    procs: list[tuple[str, subprocess.Popen]], patience_s: float = 20.0, at_once: bool = False
) -> None:
    """SIGINT in waves along ``STOP_ORDER``, each waited for (the recorder last).

    One that hangs for ``patience_s`` is killed; a process of a name not in the order stops
    with the second wave. ``at_once`` (a failed run): all of them get SIGINT together and share
    one ``patience_s``, after which those still running are killed: nothing is left to pass on
    in order, and a node waiting on the dead one would hold up each wave in turn.
    """
    known = {name for wave in STOP_ORDER for name in wave}
    if at_once:
        running = [proc for _, proc in procs if proc.poll() is None]
        for proc in running:
            proc.send_signal(signal.SIGINT)
        deadline = time.monotonic() + patience_s
        for proc in running:
            _wait_or_kill(proc, max(0.0, deadline - time.monotonic()))
        return
    for i, wave in enumerate(STOP_ORDER):
        procs_now = [p for n, p in procs if n in wave or (i == 1 and n not in known)]
        for proc in procs_now:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        for proc in procs_now:
            _wait_or_kill(proc, patience_s)


def _wait_or_kill(proc: subprocess.Popen, patience_s: float) -> None:
    try:
        proc.wait(timeout=patience_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def _check_alive(procs, workdir: pathlib.Path, stopped: bool = False) -> None:
    """Raise ``RunFailed`` if a node died; the plant ending with 0 is the end of the run.

    Once ``stopped``, only a non-zero exit code is a failure.
    """
    for name, proc in procs:
        code = proc.poll()
        if code is not None and (code != 0 or not (stopped or name == "plant")):
            log = (workdir / f"{name}.log").read_text(errors="replace")[-2000:]
            how = f"killed by {signal.Signals(-code).name}" if code < 0 else f"exit code {code}"
            raise RunFailed(f"process '{name}' ended ({how}); {last_error(log)}", log)


def last_error(log: str) -> str:
    """Return the last error line of a node's log (the last line if none says error)."""
    lines = [line.strip() for line in log.splitlines() if line.strip()]
    for line in reversed(lines):
        if "ERROR" in line or "Error" in line or "error:" in line:
            return f"last error: {line[-300:]}"
    return f"last line: {lines[-1][-300:]}" if lines else "no output"
