"""How every slung executable starts, spins and stops; executables found as ``ros2 run`` does."""

from __future__ import annotations

import os
import sys
from typing import Callable, Sequence

from ament_index_python.packages import PackageNotFoundError, get_package_prefix
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from slung_model.parameters import ParameterRangeError


def make_executor(context):
    """Return rclpy's EventsExecutor (lowest cost per message), else SingleThreadedExecutor."""
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:  # pragma: no cover - older rclpy
        from rclpy.executors import SingleThreadedExecutor

        return SingleThreadedExecutor(context=context)
    # EventsExecutor calls faulthandler.enable(), which needs a real stderr (not a captured one)
    captured, sys.stderr = sys.stderr, sys.__stderr__
    try:
        return EventsExecutor(context=context)
    finally:
        sys.stderr = captured


def run_node(factory: Callable[..., Node], args: Sequence[str] | None = None) -> int:
    """Entry point body of every executable: init, build the node, spin, shut down cleanly.

    A ``ParameterRangeError`` while building the node stops it at start with the message and
    exit code 2. Ctrl-C and external shutdown end it with exit code 0.
    """
    rclpy.init(args=args)
    node = None
    try:
        node = factory()
        # the standard executor: it ends cleanly on SIGINT/SIGTERM (the EventsExecutor of this
        # rclpy does not, so it is only used by the composed runner, which owns its loop)
        rclpy.spin(node)
    except ParameterRangeError as exc:
        print(
            f"[ERROR] [{getattr(factory, 'NODE_NAME', factory.__name__)}]: {exc}", file=sys.stderr
        )
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        try:
            rclpy.try_shutdown()
        except Exception:  # noqa: BLE001 - the signal handler may have shut the context down meanwhile
            pass
    return 0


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
