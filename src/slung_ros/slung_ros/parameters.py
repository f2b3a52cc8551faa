"""ROS parameters of ``slung_model.parameters.ParamSpec``: ranged descriptors, declaration."""

from __future__ import annotations

from typing import Any, Iterable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import ParameterException
from rclpy.node import Node

from slung_model.parameters import ParameterRangeError, ParamSpec


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """Return a ``ParameterDescriptor`` carrying the description and the numeric range."""
    text = spec.description
    # dynamic typing: a YAML 2 for a float parameter is accepted and converted in ``check``
    result = ParameterDescriptor(description=text, dynamic_typing=True)
    if spec.choices is not None:
        result.additional_constraints = f"one of: {', '.join(spec.choices)}"
    if isinstance(spec.default, bool) or spec.low is None or spec.high is None:
        return result
    if isinstance(spec.default, int):
        result.integer_range = [
            IntegerRange(from_value=int(spec.low), to_value=int(spec.high), step=0)
        ]
    elif isinstance(spec.default, float):
        result.floating_point_range = [
            FloatingPointRange(from_value=float(spec.low), to_value=float(spec.high), step=0.0)
        ]
    return result


def declare_parameters(node: Node, specs: Iterable[ParamSpec]) -> dict[str, Any]:
    """Declare every spec on ``node``, return the values; ``ParameterRangeError`` on a bad one."""
    values: dict[str, Any] = {}
    for spec in specs:
        try:
            param = node.declare_parameter(spec.name, spec.default, descriptor(spec))
        except ParameterException as exc:
            raise ParameterRangeError(
                f"parameter '{spec.name}' rejected: {exc} (range [{spec.low}, {spec.high}]: "
                f"{spec.description})"
            ) from exc
        value = spec.coerce(param.value)
        spec.check(value)
        values[spec.name] = value
    return values
