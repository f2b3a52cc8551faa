"""The node processes of a run: started from the ament index, watched, stopped in order.

What ``graph``'s split and isolated layouts run as children: each process's params file, its
log, its cores (``core_sets``), its process group and death signal (``as_child_process``), and
the stop in waves along the data flow (``STOP_ORDER``).
"""

from __future__ import annotations

import functools
import os
import pathlib
import shutil
import signal
import subprocess
import tempfile
import time

import yaml

from slung_bringup.core.scenario import NODES
from slung_ros.executors import resolve_executable

#: the nodes a lockstep step passes through: isolated, their processes share the loop's core (the
#: trajectory, which only follows /clock, goes with the others: isolated 25.4-28.5 s → 25.1 s)
LOCKSTEP_PATH = ("plant", "controller", "mixer")


#: How long each child may take to stop once the run has failed [s] (it may wait on the dead)
FAILED_PATIENCE_S = 3.0


class RunFailed(RuntimeError):
    """A process or a hosted node of the run failed; ``detail`` names it and its last error."""

    def __init__(self, detail: str, log: str = ""):
        super().__init__(f"{detail}\n{log}".rstrip())
        self.detail = detail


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


class Children:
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
