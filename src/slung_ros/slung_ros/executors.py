"""How every slung executable starts, spins and stops; executables found as ``ros2 run`` does."""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import time
from typing import Callable, Iterator, Sequence

from ament_index_python.packages import PackageNotFoundError, get_package_prefix
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from threadpoolctl import threadpool_limits

from slung_model.parameters import ParameterRangeError


def make_executor(context):
    """Return rclpy's EventsExecutor (lowest cost per message), else SingleThreadedExecutor."""
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:  # pragma: no cover - older rclpy
        return SingleThreadedExecutor(context=context)
    # EventsExecutor calls faulthandler.enable(), which needs a real stderr (not a captured one)
    captured, sys.stderr = sys.stderr, sys.__stderr__
    try:
        return EventsExecutor(context=context)
    finally:
        sys.stderr = captured


def single_threaded_blas() -> None:
    """Limit BLAS/LAPACK to one thread in this process (a node process; the graph runner).

    A node's linear algebra is small (the EKF's 20 × 20 exponential): OpenBLAS's worker threads
    gain nothing on it and, spinning while they wait for work, take the core the rest of the graph
    needs (measured: ``slung run thesis_step`` split 27.2 s wall with them, 16.2 s without).
    """
    threadpool_limits(limits=1, user_api="blas")


#: The signals that end a run cleanly, as Ctrl-C does.
ENDING_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class SignalWatch:
    """The ending signals received while ``watching_signals`` is active, first one first."""

    def __init__(self) -> None:
        self.received: list[int] = []
        self.first_at: float | None = None  # time.monotonic() of the first signal

    @property
    def signum(self) -> int | None:
        """The first signal received, or None."""
        return self.received[0] if self.received else None

    @property
    def exit_code(self) -> int:
        """The shell's convention for a process ended by that signal: 128 + its number."""
        return 128 + (self.signum or 0)

    def __bool__(self) -> bool:
        return bool(self.received)


@contextlib.contextmanager
def watching_signals() -> Iterator[SignalWatch]:
    """Note SIGINT, SIGTERM and SIGHUP instead of dying; the code that spins checks the watch.

    rclpy's own handlers must be off (``SignalHandlerOptions.NO``). The handler only records the
    signal: raising from it could land inside a callback the C++ executor is running. The code
    that owns the executor returns to Python at least every ``poll_s`` (``spin_until_done``),
    sees the signal and ends the run its own way (stop the plant, close the bag, summarize).
    """
    watch = SignalWatch()

    def handler(signum, _frame) -> None:
        if watch.first_at is None:
            watch.first_at = time.monotonic()
        watch.received.append(signum)

    previous = {s: signal.signal(s, handler) for s in ENDING_SIGNALS}
    try:
        yield watch
    finally:
        for signum, old in previous.items():
            signal.signal(signum, old)


def spin_until_done(
    executor,
    node: Node,
    done: Future | None,
    watch: SignalWatch,
    on_signal: Callable[[], None] | None = None,
    on_tick: Callable[[], None] | None = None,
    poll_s: float = 0.2,
) -> None:
    """Spin until ``done`` completes (forever if None) or a signal is watched.

    A steady-clock timer on ``node`` looks at the watch every ``poll_s`` from inside the
    executor (a busy EventsExecutor does not return on a timeout, so Python could not look
    between spins); on a signal it calls ``on_signal`` once (e.g. stop the plant) and ends the
    spin. ``on_tick`` runs at every look (progress).
    """
    stop = Future()

    def look() -> None:
        if on_tick is not None:
            on_tick()
        if watch and not stop.done():
            if on_signal is not None:
                on_signal()
            stop.set_result(watch.signum)

    def finish(_future=None) -> None:
        if not stop.done():
            stop.set_result(None)

    if done is not None:
        done.add_done_callback(finish)
    timer = node.create_timer(poll_s, look, clock=Clock(clock_type=ClockType.STEADY_TIME))
    try:
        while not (watch or stop.done()):
            # with a finite timeout: this EventsExecutor never dispatches on an unbounded one
            executor.spin_until_future_complete(stop, timeout_sec=1.0)
    finally:
        node.destroy_timer(timer)


def run_node(factory: Callable[..., Node], args: Sequence[str] | None = None) -> int:
    """Entry point body of every executable: init, build the node, spin, shut down cleanly.

    The node spins on ``make_executor``'s executor (``wall_timers`` nodes on the standard one).
    A ``ParameterRangeError`` while building the node stops it at start with the message and
    exit code 2. SIGINT, SIGTERM and SIGHUP end it cleanly (its ``destroy_node`` runs) with exit
    code 0, and so does a node whose ``done`` future completes while ``exit_when_done`` is set
    (the plant at the end of its duration).
    """
    return run_nodes([factory], args)


def run_nodes(factories: Sequence[Callable[..., Node]], args: Sequence[str] | None = None) -> int:
    """``run_node`` for several nodes composed on one executor (a component container).

    Each node takes its own section of a ``--params-file`` by its name. After a signal the
    nodes are wound down by ``wind_down``, so what was in flight when the run ended is kept.
    A node that sets ``failure`` (a one-line reason) and completes its ``done`` future ends the
    process with exit code 1 and the reason as its last line (the recorder on a full disk).
    """
    single_threaded_blas()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    nodes: list[Node] = []
    executor = None
    with watching_signals() as watch:
        try:
            nodes.extend(factory() for factory in factories)
            if any(getattr(node, "wall_timers", False) for node in nodes):
                executor = SingleThreadedExecutor(context=nodes[0].context)
            else:
                executor = make_executor(nodes[0].context)
            for node in nodes:
                executor.add_node(node)
            done = _first_done(nodes)
            spin_until_done(executor, nodes[0], done, watch)
            wind_down(executor, nodes)
        except ParameterRangeError as exc:
            name = getattr(factories[len(nodes)], "NODE_NAME", "node")
            print(f"[ERROR] [{name}]: {exc}", file=sys.stderr)
            return 2
        except (KeyboardInterrupt, ExternalShutdownException):  # e.g. rclpy.shutdown() elsewhere
            pass
        finally:
            failed = [
                f"[{n.get_name()}] {n.failure}" for n in nodes if getattr(n, "failure", None)
            ]
            if executor is not None:
                executor.shutdown()
            for node in reversed(nodes):
                node.destroy_node()
            rclpy.try_shutdown()
    if failed:
        print(f"[ERROR] failed: {'; '.join(failed)}", file=sys.stderr, flush=True)
        return 1
    return 0


def _first_done(nodes: Sequence[Node]) -> Future | None:
    """Return a future that completes when the first ``exit_when_done`` node is done."""
    ending = [n.done for n in nodes if getattr(n, "exit_when_done", False)]
    if len(ending) <= 1:
        return ending[0] if ending else None
    first = Future()
    for done in ending:
        done.add_done_callback(lambda f: first.done() or first.set_result(f.result()))
    return first


class QuietClock:
    """When a node last got a message: the runner drains such a node until it has been quiet.

    A node that passes data on (VLP-16, tracker, EKF, recorder) keeps one as ``quiet`` and
    ``tick()``s it in its callbacks.
    """

    def __init__(self) -> None:
        self._last = time.monotonic()

    def tick(self) -> None:
        """Note that a message came in now."""
        self._last = time.monotonic()

    @property
    def quiet_s(self) -> float:
        """Wall seconds since the last message."""
        return time.monotonic() - self._last


#: How long a draining node must have seen no message, and the longest a drain may take [s].
DRAIN_QUIET_S = 0.3
DRAIN_MAX_S = 10.0
#: The quiet that ends the drain after ``finish()``: what it published goes to readers in this
#: process, delivered within milliseconds, not across processes [s].
FINISH_QUIET_S = 0.1


def wind_down(executor, nodes: Sequence[Node]) -> None:
    """End a run without losing what is in flight: drain, ``finish()``, drain, wait for acks.

    Nodes with a ``quiet`` clock (``QuietClock``) first take every message still coming; nodes
    with a ``finish()`` then publish what they still hold (the EKF its queued measurements); that
    reaches the readers in this process (the second drain) and in others (every reliable sample
    acknowledged) before the nodes go.
    """
    drain(executor, nodes)
    finishing = [n for n in nodes if hasattr(n, "finish")]
    for node in finishing:
        node.finish()
    if finishing:
        drain(executor, nodes, FINISH_QUIET_S)
    wait_for_acks(nodes)


def wait_for_acks(nodes: Sequence[Node], timeout_s: float = 10.0) -> None:
    """Wait until every reliable sample the ``nodes`` published is acknowledged by its readers."""
    deadline = time.monotonic() + timeout_s
    for node in nodes:
        for publisher in node.publishers:
            left = max(0.0, deadline - time.monotonic())
            publisher.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))


def drain(executor, nodes: Sequence[Node], quiet_s: float = DRAIN_QUIET_S) -> None:
    """Spin until every node with a ``quiet`` clock has been quiet for ``quiet_s``.

    Quiet since the drain began, too: what was published just before it is taken.
    """
    draining = [n.quiet for n in nodes if isinstance(getattr(n, "quiet", None), QuietClock)]
    if not draining:
        return
    never = Future()
    start = time.monotonic()
    while time.monotonic() < start + DRAIN_MAX_S:
        quiet = min(min(n.quiet_s for n in draining), time.monotonic() - start)
        if quiet >= quiet_s:  # nothing came for that long, counted from the start too
            return
        executor.spin_until_future_complete(never, timeout_sec=0.05)


def resolve_executable(package: str, executable: str) -> str:
    """Path of ``executable`` of ``package`` found through the ament index, as ``ros2 run`` does.

    ``ros2 run`` looks up the package prefix in the ament index and takes the file
    ``<prefix>/lib/<package>/<executable>``; a missing package or file raises ``LookupError``.
    """
    try:
        prefix = get_package_prefix(package)
    except PackageNotFoundError as exc:
        raise LookupError(f"package '{package}' not found in the ament index") from exc
    path = os.path.join(prefix, "lib", package, executable)
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        raise LookupError(f"no executable '{executable}' in {os.path.dirname(path)}")
    return path
