"""The node's parameters: one table with defaults, units, ranges and validation.

config/params.yaml mirrors this table (a test keeps them in sync). Ranges go into the
``ParameterDescriptor`` so that tools show them and rclpy refuses out-of-range values;
:func:`validate` adds the checks a range cannot express (a method must be registered,
friction must be > 0 ...). A refused value changes nothing and returns the reason.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)

from ..cache import ModelSettings
from ..cones import INNER, OUTER
from ..methods import available_methods

LINEARIZATIONS = (INNER, OUTER)
EXECUTORS = ("single_threaded", "events")


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: default value, description (with unit), range, run-time settable."""

    name: str
    default: object
    description: str
    low: float | None = None
    high: float | None = None
    read_only: bool = False
    positive: bool = False  # strictly > low (descriptor ranges are inclusive)

    @property
    def type(self) -> int:
        return {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
                float: ParameterType.PARAMETER_DOUBLE,
                str: ParameterType.PARAMETER_STRING}[type(self.default)]

    def descriptor(self) -> ParameterDescriptor:
        descriptor = ParameterDescriptor(name=self.name, type=self.type,
                                         description=self.description,
                                         read_only=self.read_only)
        if self.low is not None and isinstance(self.default, int):
            descriptor.integer_range = [IntegerRange(from_value=int(self.low),
                                                     to_value=int(self.high), step=1)]
        elif self.low is not None:
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=float(self.low), to_value=float(self.high), step=0.0)]
        return descriptor


SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("method", "ipr", "Equilibrium test: ipr (incremental projection revisited), "
              "ip, pp (polytope projection), qf (quasi-flat), lp (one LP per CoM)"),
    ParamSpec("friction_coefficient", 0.3, "Coulomb friction coefficient mu of every "
              "contact [-]", 0.0, 10.0, positive=True),
    ParamSpec("generators_per_contact", 8, "Generators of each linearized friction cone",
              3, 64),
    ParamSpec("cone_linearization", INNER, "Friction pyramid: inner (inscribed, safe) or "
              "outer (circumscribed)"),
    ParamSpec("mass", 54.0, "Robot mass m [kg]", 0.0, 1.0e5, positive=True),
    ParamSpec("force_error_bound", 0.0, "Force-tracking error bound emax [N] of the robust "
              "test (0 = plain equilibrium)", 0.0, 1.0e6),
    ParamSpec("gravity", 9.81, "Gravity magnitude [m/s^2], acting along -z of frame_id",
              0.0, 100.0, positive=True),
    ParamSpec("frame_id", "world", "Gravity-aligned (z up) frame the contacts must be "
              "expressed in; empty accepts any frame. Queries must use the stance's frame"),
    ParamSpec("max_batch_size", 10000, "Largest CoM batch computed; larger queries get "
              "status 5 on every point", 1, 10_000_000),
    ParamSpec("cache_size", 32, "Models kept, least recently used evicted", 1, 100_000),
    ParamSpec("qos_depth", 1000, "History depth of the query/result/contacts topics "
              "(reliable); covers a stall of depth/rate seconds without loss", 1, 100_000,
              read_only=True),
    ParamSpec("polygon_update_period", 0.1, "Minimum time [s] between republications of a "
              "polygon that queries refined (ip/ipr); 0 = only on stance change",
              0.0, 3600.0),
    ParamSpec("executor", "events", "rclpy executor of equilibrium_node: "
              "single_threaded or events (rclpy.experimental EventsExecutor)",
              read_only=True),
    ParamSpec("diagnostics_period", 1.0, "Period [s] of /diagnostics", 0.01, 3600.0,
              read_only=True),
)
SPEC_BY_NAME = {spec.name: spec for spec in SPECS}

#: Parameters whose change can change an answer (the cache key holds each of them).
MODEL_PARAMETERS = frozenset({"method", "friction_coefficient", "generators_per_contact",
                              "cone_linearization", "mass", "force_error_bound", "gravity"})


@dataclass(frozen=True)
class NodeConfig:
    """A consistent snapshot of the parameters (see :data:`SPECS` for meanings)."""

    method: str = "ipr"
    friction_coefficient: float = 0.3
    generators_per_contact: int = 8
    cone_linearization: str = INNER
    mass: float = 54.0
    force_error_bound: float = 0.0
    gravity: float = 9.81
    frame_id: str = "world"
    max_batch_size: int = 10000
    cache_size: int = 32
    qos_depth: int = 1000
    polygon_update_period: float = 0.1
    executor: str = "events"
    diagnostics_period: float = 1.0

    @property
    def model_settings(self) -> ModelSettings:
        return ModelSettings(self.method, self.generators_per_contact,
                             self.force_error_bound, self.cone_linearization)

    def replace(self, values: dict) -> "NodeConfig":
        current = {f.name: getattr(self, f.name) for f in fields(self)}
        current.update(values)
        return NodeConfig(**current)


def check_value(name: str, value) -> str | None:
    """Why ``value`` is refused for parameter ``name``, or None when it is accepted."""
    spec = SPEC_BY_NAME.get(name)
    if spec is None:
        return None  # not ours (e.g. use_sim_time)
    if name == "method" and value not in available_methods():
        return f"method: {value!r} is not one of {', '.join(available_methods())}"
    if name == "cone_linearization" and value not in LINEARIZATIONS:
        return f"cone_linearization: {value!r} is not one of {', '.join(LINEARIZATIONS)}"
    if name == "executor" and value not in EXECUTORS:
        return f"executor: {value!r} is not one of {', '.join(EXECUTORS)}"
    if spec.low is not None and isinstance(value, (int, float)):
        if not spec.low <= value <= spec.high or (spec.positive and value <= spec.low):
            bound = ">" if spec.positive else ">="
            return f"{name}: {value} is outside {bound} {spec.low} and <= {spec.high}"
    return None


def validate(parameters) -> SetParametersResult:
    """``on_set_parameters`` callback body: all accepted, or nothing and the reasons."""
    reasons = [reason for parameter in parameters
               if (reason := check_value(parameter.name, parameter.value)) is not None]
    return SetParametersResult(successful=not reasons, reason="; ".join(reasons))


def declare(node) -> NodeConfig:
    """Declare every parameter on ``node`` (overrides from --params-file apply)."""
    node.declare_parameters("", [(spec.name, spec.default, spec.descriptor())
                                 for spec in SPECS])
    return read(node)


def read(node) -> NodeConfig:
    """The current parameter values as a :class:`NodeConfig`."""
    return NodeConfig(**{spec.name: node.get_parameter(spec.name).value for spec in SPECS})
