"""The node's parameters as rclpy sees them: descriptors, declaration, validation callback.

The table and its checks are plain data in params.py (the engine imports them without
rclpy); this module turns them into what rclpy needs: a ``ParameterDescriptor`` per
:class:`~robust_equilibrium_ros.ros.params.ParamSpec` (type, range, choices, read-only, so
that ``ros2 param describe`` shows what is accepted and rclpy refuses values outside the
range), :func:`declare` and :func:`read` for the node, and :func:`validate`, its
``on_set_parameters`` callback.
"""
from __future__ import annotations

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
from rclpy.exceptions import InvalidParameterValueException

from .params import SPECS, NodeConfig, ParamSpec, check_config, check_value, refusals

_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
          float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING}


def parameter_type(spec: ParamSpec) -> int:
    """The ROS ``ParameterType`` of ``spec`` (the Python type of its default)."""
    return _TYPES[type(spec.default)]


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """What ``ros2 param describe`` shows for ``spec``, and the range rclpy enforces."""
    result = ParameterDescriptor(name=spec.name, type=parameter_type(spec),
                                 description=spec.description, read_only=spec.read_only)
    if spec.low is not None and isinstance(spec.default, int):
        result.integer_range = [IntegerRange(from_value=int(spec.low),
                                             to_value=int(spec.high), step=1)]
    elif spec.low is not None:
        result.floating_point_range = [FloatingPointRange(
            from_value=float(spec.low), to_value=float(spec.high), step=0.0)]
    if spec.allowed():
        result.additional_constraints = "one of: " + ", ".join(spec.allowed())
    return result


def validate(parameters, current: NodeConfig) -> SetParametersResult:
    """``on_set_parameters`` body: all of ``parameters`` accepted on top of the ``current``
    :class:`NodeConfig`, or none of them and the reasons (params.refusals)."""
    reasons = refusals(((p.name, p.value) for p in parameters), current)
    return SetParametersResult(successful=not reasons, reason="; ".join(reasons))


def declare(node) -> NodeConfig:
    """Declare every parameter on ``node``; returns the :class:`NodeConfig`.

    Overrides (--params-file, -p) are range-checked by rclpy while declaring, then checked
    here like a run-time set.

    Raises:
        InvalidParameterValueException with the reason for a refused start-up value.
    """
    node.declare_parameters("", [(spec.name, spec.default, descriptor(spec))
                                 for spec in SPECS])
    config = read(node)
    for spec in SPECS:
        reason = check_value(spec.name, getattr(config, spec.name))
        if reason:
            raise InvalidParameterValueException(spec.name, getattr(config, spec.name),
                                                 reason)
    reason = check_config(config)
    if reason:
        raise InvalidParameterValueException("method", config.method, reason)
    return config


def read(node) -> NodeConfig:
    """The current parameter values as a :class:`NodeConfig`."""
    return NodeConfig(**{spec.name: node.get_parameter(spec.name).value for spec in SPECS})
