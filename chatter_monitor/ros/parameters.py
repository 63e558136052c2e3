"""The node's ROS parameter declarations, from :data:`chatter_monitor.node_config.PARAMETERS`."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

from chatter_monitor.node_config import PARAMETERS, NodeConfigError, ParameterSpec

if TYPE_CHECKING:
    from rclpy.node import Node

__all__ = ["PARAMETER_NAMES", "declare_parameters", "descriptor", "is_read_only"]

PARAMETER_NAMES = frozenset(spec.name for spec in PARAMETERS)
"""The node's own parameters (rclpy adds ``use_sim_time``)."""


def is_read_only(name: str) -> bool:
    """Whether parameter ``name`` is fixed once the node runs (docs/node.md says why)."""
    if name == "executor" or name.startswith(("qos.", "estimator.", "observed_mode.")):
        return True
    return name.startswith("inputs.") and name.endswith((".topic", ".type"))


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def descriptor(spec: ParameterSpec) -> ParameterDescriptor:
    """The ROS descriptor of one parameter: description, range, choices, read-only."""
    d = ParameterDescriptor(description=spec.description, read_only=is_read_only(spec.name))
    if spec.lo is not None and spec.hi is not None:
        if _is_int(spec.default):
            d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi),
                                            step=1)]
        else:
            d.floating_point_range = [FloatingPointRange(
                from_value=float(spec.lo), to_value=float(spec.hi), step=0.0)]
    constraints = []
    if spec.choices:
        constraints.append("one of: " + ", ".join(spec.choices))
    if d.read_only:
        constraints.append("read-only: set it at start (--ros-args -p or --params-file)")
    d.additional_constraints = "; ".join(constraints)
    return d


def _type_name(value: Any) -> str:
    if isinstance(value, str):
        return "a string"
    return "an integer" if _is_int(value) else "a floating-point number (write 50.0, not 50)"


def declare_parameters(node: Node) -> dict[str, Any]:
    """Declare every parameter on ``node``: name -> value, or NodeConfigError naming a bad one."""
    values: dict[str, Any] = {}
    for spec in PARAMETERS:
        try:
            param = node.declare_parameter(spec.name, spec.default, descriptor(spec))
        except InvalidParameterTypeException as err:
            raise NodeConfigError(f"parameter '{spec.name}' must be {_type_name(spec.default)}"
                                  f" ({err})") from err
        except InvalidParameterValueException as err:
            raise NodeConfigError(f"parameter '{spec.name}': {err}") from err
        values[spec.name] = param.value
    return values
