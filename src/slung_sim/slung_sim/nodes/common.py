"""rclpy helpers shared by every slung node: ranged parameters, diagnostics, QoS, entry points.

The other packages' nodes import these too, so that every node declares its parameters, reports
its health and starts/stops the same way.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Sequence

import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

#: Lockstep streams: nothing may be dropped, so reliable with a generous queue.
LOCKSTEP_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=200,
                          reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
#: Subscribers that must see every sample of a 1 kHz stream even when they fall behind for a while
#: (the EKF's inputs, the recorder): 10 s of history before anything is lost.
DEEP_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
#: Latest-value streams (setpoints, status) where a late joiner wants the last sample.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: /clock: reliable publisher, compatible with rclpy's best-effort time-source subscription.
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE)
DIAGNOSTICS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE)


def stream_qos(lockstep: bool) -> QoSProfile:
    """QoS of a sensor stream: reliable in lockstep, sensor-data (best effort) when free-running."""
    return LOCKSTEP_QOS if lockstep else qos_profile_sensor_data


class ParameterRangeError(ValueError):
    """A parameter is out of its documented range; the message names it."""


@dataclass(frozen=True)
class ParamSpec:
    """One ROS parameter: name, default (its type is the parameter's type), range and meaning."""

    name: str
    default: Any
    description: str
    low: float | None = None
    high: float | None = None
    length: int | None = None   # for array parameters: required number of elements

    def descriptor(self) -> ParameterDescriptor:
        """A ``ParameterDescriptor`` carrying the description and the numeric range."""
        text = self.description
        # dynamic typing: a YAML 2 for a float parameter is accepted and converted in ``check``
        descriptor = ParameterDescriptor(description=text, dynamic_typing=True)
        if isinstance(self.default, bool) or self.low is None or self.high is None:
            return descriptor
        if isinstance(self.default, int):
            descriptor.integer_range = [IntegerRange(from_value=int(self.low), to_value=int(self.high), step=0)]
        elif isinstance(self.default, float):
            descriptor.floating_point_range = [FloatingPointRange(from_value=float(self.low),
                                                                  to_value=float(self.high), step=0.0)]
        return descriptor

    def coerce(self, value: Any) -> Any:
        """``value`` converted to the default's type (int → float), or ``ParameterRangeError``."""
        expected = type(self.default)
        if isinstance(self.default, float) and isinstance(value, int) and not isinstance(value, bool):
            return float(value)
        if isinstance(self.default, (list, tuple)):
            if not isinstance(value, (list, tuple)) and not hasattr(value, "__len__"):
                raise ParameterRangeError(f"parameter '{self.name}' must be a list, got {value!r}")
            value = list(value)
            if self.default and isinstance(self.default[0], float):
                value = [float(v) if isinstance(v, int) and not isinstance(v, bool) else v for v in value]
            return value
        if not isinstance(value, expected) or (isinstance(value, bool) != isinstance(self.default, bool)):
            raise ParameterRangeError(f"parameter '{self.name}' must be of type {expected.__name__}, got {value!r}")
        return value

    def check(self, value: Any) -> None:
        """Raise ``ParameterRangeError`` if ``value`` breaks what the descriptor cannot express."""
        if isinstance(self.default, (list, tuple)):
            if self.length is not None and len(value) != self.length:
                raise ParameterRangeError(
                    f"parameter '{self.name}' must have {self.length} elements, got {len(value)}")
            for item in value:
                if isinstance(item, float) and not math.isfinite(item):
                    raise ParameterRangeError(f"parameter '{self.name}' must be finite, got {list(value)}")
                self._check_bounds(item, list(value))
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            if isinstance(value, float) and not math.isfinite(value):
                raise ParameterRangeError(f"parameter '{self.name}' must be finite, got {value}")
            self._check_bounds(value, value)

    def _check_bounds(self, item: float, shown: Any) -> None:
        if (self.low is not None and item < self.low) or (self.high is not None and item > self.high):
            raise ParameterRangeError(
                f"parameter '{self.name}' = {shown} is out of range [{self.low}, {self.high}]: {self.description}")


#: Physical quantities several nodes model: one name, one meaning, one range everywhere
#: (DESIGN.md §6: the plant's value is the one the controller, tracker and EKF use too).
PHYSICAL_PARAMETERS = {spec.name: spec for spec in (
    ParamSpec("drone_mass", 1.1, "drone mass M [kg]", 0.01, 100.0),
    ParamSpec("payload_mass", 0.175, "payload mass m [kg]", 0.001, 100.0),
    ParamSpec("cable_length", 1.0, "cable length L [m]", 0.05, 20.0),
    ParamSpec("damping", 0.0073, "Rayleigh dissipation b on the drone-payload relative velocity [N s/m]", 0.0, 10.0),
    ParamSpec("gravity", 9.81, "gravitational acceleration g [m/s^2]", 0.1, 30.0),
    ParamSpec("kf", 5.11, "maximum thrust per motor Kf [N]", 0.01, 100.0),
    ParamSpec("kt", 0.0487, "torque per propeller Kt [N m]", 1e-5, 10.0),
    ParamSpec("l_roll", 0.2, "motor centre distance along body y L_roll [m] (assumed)", 0.01, 5.0),
    ParamSpec("l_pitch", 0.2, "motor centre distance along body x L_pitch [m] (assumed)", 0.01, 5.0),
    ParamSpec("inertia_x", 0.01, "drone inertia Ix [kg m^2]", 1e-5, 10.0),
    ParamSpec("inertia_y", 0.0082, "drone inertia Iy [kg m^2]", 1e-5, 10.0),
    ParamSpec("inertia_z", 0.0148, "drone inertia Iz [kg m^2]", 1e-5, 10.0),
)}


def physical(*names: str) -> tuple[ParamSpec, ...]:
    """The shared specs of the named physical quantities."""
    return tuple(PHYSICAL_PARAMETERS[name] for name in names)


def resolve_parameters(specs: Iterable[ParamSpec], overrides: dict[str, Any], who: str) -> dict[str, Any]:
    """A node's parameter values without a node: defaults, then ``overrides`` (coerced, range-checked).

    What the offline tools (replay, tuner) use to configure the same core objects as the node.
    Unknown names raise ``ParameterRangeError`` naming them.
    """
    overrides = dict(overrides)
    values = {}
    for spec in specs:
        value = spec.coerce(overrides.pop(spec.name)) if spec.name in overrides else spec.default
        spec.check(value)
        values[spec.name] = list(value) if isinstance(value, (list, tuple)) else value
    overrides.pop("use_sim_time", None)
    if overrides:
        raise ParameterRangeError(f"unknown {who} parameter(s): {', '.join(sorted(overrides))}")
    return values


def declare_parameters(node: Node, specs: Iterable[ParamSpec]) -> dict[str, Any]:
    """Declare every spec on ``node`` and return the values; raise ``ParameterRangeError`` on a bad one."""
    values: dict[str, Any] = {}
    for spec in specs:
        try:
            param = node.declare_parameter(spec.name, spec.default, spec.descriptor())
        except ParameterException as exc:
            raise ParameterRangeError(
                f"parameter '{spec.name}' rejected: {exc} (range [{spec.low}, {spec.high}]: {spec.description})"
            ) from exc
        value = spec.coerce(param.value)
        spec.check(value)
        values[spec.name] = value
    return values


def to_time_msg(time_ns: int) -> Time:
    """``builtin_interfaces/Time`` from integer nanoseconds."""
    return Time(sec=int(time_ns // 1_000_000_000), nanosec=int(time_ns % 1_000_000_000))


def from_time_msg(stamp: Time) -> int:
    """Integer nanoseconds from ``builtin_interfaces/Time``."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


class Diagnostics:
    """Publishes one ``DiagnosticStatus`` of this node on ``/diagnostics``."""

    OK = DiagnosticStatus.OK
    WARN = DiagnosticStatus.WARN
    ERROR = DiagnosticStatus.ERROR

    def __init__(self, node: Node, hardware_id: str = "slung"):
        self._node = node
        self._pub = node.create_publisher(DiagnosticArray, "/diagnostics", DIAGNOSTICS_QOS)
        self._name = f"{node.get_namespace().rstrip('/')}/{node.get_name()}".lstrip("/")
        self._hardware_id = hardware_id

    def publish(self, stamp_ns: int, level: bytes, message: str, values: dict[str, Any]) -> None:
        """Publish ``level`` (OK/WARN/ERROR), a one-line ``message`` and key/value counters."""
        status = DiagnosticStatus(level=level, name=self._name, message=message,
                                  hardware_id=self._hardware_id,
                                  values=[KeyValue(key=str(k), value=str(v)) for k, v in values.items()])
        array = DiagnosticArray(status=[status])
        array.header.stamp = to_time_msg(stamp_ns)
        self._pub.publish(array)


def make_executor(context):
    """rclpy's EventsExecutor (lowest per-message cost) when present, else SingleThreadedExecutor."""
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
        print(f"[ERROR] [{getattr(factory, 'NODE_NAME', factory.__name__)}]: {exc}", file=sys.stderr)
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
    import os

    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        prefix = get_package_prefix(package)
    except PackageNotFoundError as exc:
        raise LookupError(f"package '{package}' not found in the ament index") from exc
    path = os.path.join(prefix, "lib", package, executable)
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        raise LookupError(f"no executable '{executable}' in {os.path.dirname(path)}")
    return path
