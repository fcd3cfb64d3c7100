"""The node's parameters: one table, :data:`SPECS`, and everything derived from it.

Each :class:`ParamSpec` gives a parameter's default, its description (with unit), what is
accepted (a range or a list of choices), whether it is read-only, and what it feeds:

- ``affects_model``: a change can change an answer, so the active stance is prepared
  again (and its cache key differs: a change never mixes models);
- ``setting``: the field of :class:`ModelSettings` it fills (the model cache key);
  ``core``: the argument of the ROS-free core that receives it (``build_model(x=)`` for
  every setting: that is how the settings reach the core).

From the table come :class:`NodeConfig` (a frozen dataclass, one field per parameter),
:class:`ModelSettings` (one field per ``setting``, with its key and build_model's
keywords), ``NodeConfig.model_settings``, :data:`MODEL_PARAMETERS`, the descriptors the
node declares (param_descriptors.py, the only part that needs rclpy), and
config/params.yaml's and the README's parameter tables (tests keep them in sync). What a
method accepts is read from its model class (``robust``, ``linearizations``), so a new
model parameter is its entry here, the model, params.yaml and the README. This module is
plain data: the engine imports it without rclpy.

The node's names are those a ROS user reads in ``ros2 param list``; the core keeps the
paper's shorter ones. The mapping (the ``setting`` / ``core`` columns) is appended at
the end of this docstring, made from the table.

Ranges go into the ``ParameterDescriptor`` (param_descriptors.py) so that ``ros2 param
describe`` shows what is accepted and rclpy refuses values outside it; :func:`refusals`
adds what a range cannot say (a method must be registered, two values that cannot work
together). A refused value changes nothing and returns the reason.
"""
from __future__ import annotations

import dataclasses
import functools
import re
from collections.abc import Callable
from dataclasses import dataclass

from ..cones import CERTIFIED, INNER, OUTER
from ..methods import METHODS, PROJECTIONS, available_methods

LINEARIZATIONS = (INNER, OUTER, CERTIFIED)
EXECUTORS = ("single_threaded", "events")
#: The smallest value of a parameter that must be > 0: descriptor ranges are inclusive,
#: so ``describe`` shows this instead of a 0 that would be refused.
TINY = 1e-9


@dataclass(frozen=True)
class ParamSpec:
    """One node parameter.

    Attributes:
        name: the ROS parameter name.
        default: default value; its Python type is the parameter's type.
        description: meaning and unit, shown by ``ros2 param describe``.
        low, high: inclusive range of a number.
        choices: the accepted strings (or a function that lists them).
        read_only: fixed at start-up.
        affects_model: a change can change an answer (the active stance is re-prepared).
        setting: the ModelSettings field it fills, if any.
        core: the core argument that receives it (the vocabulary mapping), if any.
    """

    name: str
    default: bool | int | float | str
    description: str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | Callable[[], tuple[str, ...]] | None = None
    read_only: bool = False
    affects_model: bool = False
    setting: str | None = None
    core: str | None = None

    def allowed(self) -> tuple[str, ...] | None:
        return self.choices() if callable(self.choices) else self.choices


SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("method", "pp", "Equilibrium test: pp (polytope projection, exact polygon), "
              "ipr (incremental projection revisited), ip, qf (quasi-flat contacts only), "
              "lp (one LP per CoM, keeps no polygon)", choices=available_methods,
              affects_model=True, setting="method", core="build_model(method=)"),
    ParamSpec("pp_projection", "trace", "How pp computes its polygon: trace (boundary "
              "tracing) or cdd (the paper's double description)", choices=PROJECTIONS,
              affects_model=True, setting="projection", core="build_model(projection=)"),
    ParamSpec("friction_coefficient", 0.3, "Coulomb friction coefficient mu of every "
              "contact [-], > 0", TINY, 10.0, affects_model=True,
              core="ContactSet(friction=)"),
    ParamSpec("generators_per_contact", 8, "Generators of each linearized friction cone",
              3, 64, affects_model=True, setting="generators", core="build_model(generators=)"),
    ParamSpec("cone_linearization", INNER, "Friction cones: inner (inscribed pyramid, "
              "safe), outer (circumscribed), certified (pp only: true circular cones, "
              "within cone_tolerance)", choices=LINEARIZATIONS, affects_model=True,
              setting="linearization", core="build_model(linearization=)"),
    ParamSpec("cone_tolerance", 1e-3, "certified only: guaranteed distance [m] between the "
              "certified polygon and the true-cone region, > 0", TINY, 1.0,
              affects_model=True, setting="tolerance", core="build_model(tolerance=)"),
    ParamSpec("mass", 54.0, "Robot mass m [kg], > 0", TINY, 1.0e5, affects_model=True,
              core="ContactSet(mass=)"),
    ParamSpec("force_error_bound", 0.0, "Force-tracking error bound emax [N] of the robust "
              "test (0 = plain equilibrium; qf needs 0)", 0.0, 1.0e6, affects_model=True,
              setting="force_error_bound", core="build_model(emax=)"),
    ParamSpec("gravity", 9.81, "Gravity magnitude [m/s^2], acting along -z of frame_id, > 0",
              TINY, 100.0, affects_model=True, core="ContactSet(gravity=)"),
    ParamSpec("frame_id", "world", "Gravity-aligned (z up) frame the contacts must be "
              "expressed in; empty accepts any frame. Queries must use the stance's frame",
              affects_model=True),
    ParamSpec("max_batch_size", 10000, "Largest CoM batch computed; larger queries get "
              "status 6 on every point", 1, 10_000_000),
    ParamSpec("cache_size", 32, "Models kept, least recently used evicted", 1, 100_000),
    ParamSpec("qos_depth", 1000, "History depth of the query/result/contacts topics "
              "(reliable); covers a stall of depth/rate seconds without loss", 1, 100_000,
              read_only=True),
    ParamSpec("polygon_update_period", 0.1, "Minimum time [s] between republications of a "
              "polygon that queries refined (ip/ipr); 0 = only on stance change",
              0.0, 3600.0),
    ParamSpec("report_force_margin", False, "Add a force_margin float64 field [N] to every "
              "result point: the largest emax at which that CoM is still balanced "
              "(negative: not balanced even at emax 0; NaN where the point has no answer); "
              "the other fields keep their offsets"),
    ParamSpec("markers", False, "Publish ~/markers (visualization_msgs/MarkerArray) for "
              "RViz: the polygon and the last query's CoMs, at most 10 Hz"),
    ParamSpec("executor", "events", "rclpy executor of equilibrium_node: "
              "single_threaded or events (rclpy.experimental EventsExecutor)",
              choices=EXECUTORS, read_only=True),
    ParamSpec("diagnostics_period", 1.0, "Period [s] of /diagnostics", 0.01, 3600.0,
              read_only=True),
)
SPEC_BY_NAME = {spec.name: spec for spec in SPECS}

#: Parameters whose change can change an answer (each one is in the cache key: the
#: ModelSettings ones directly, friction, mass and gravity through ContactSet.key).
MODEL_PARAMETERS = frozenset(spec.name for spec in SPECS if spec.affects_model)


#: The rows that are model settings (build_model arguments), in table order.
MODEL_SPECS = tuple(spec for spec in SPECS if spec.setting)


def build_keyword(spec: ParamSpec) -> str:
    """The build_model keyword a setting feeds (its ``core`` column, ``build_model(x=)``)."""
    match = re.fullmatch(r"build_model\((\w+)=\)", spec.core or "")
    if match is None:
        raise ValueError(f"{spec.name}: a setting needs core='build_model(<keyword>=)'")
    return match.group(1)


def _settings_key(settings) -> tuple:
    """Every setting in table order, as its parameter's type (generators 8, not 8.0): the
    model part of the cache key."""
    return tuple(type(spec.default)(getattr(settings, spec.setting)) for spec in MODEL_SPECS)


#: setting -> build_model keyword (made at import: a setting without one fails there)
BUILD_KEYWORDS = {spec.setting: build_keyword(spec) for spec in MODEL_SPECS}


def _build_arguments(settings) -> dict:
    """The settings as build_model's keywords (``force_error_bound`` -> ``emax``...)."""
    return {keyword: getattr(settings, setting) for setting, keyword in BUILD_KEYWORDS.items()}


ModelSettings = dataclasses.make_dataclass(
    "ModelSettings", [(spec.setting, type(spec.default), dataclasses.field(
        default=spec.default)) for spec in MODEL_SPECS],
    frozen=True, namespace={
        "__doc__": "The model parameters besides the stance, one field per ``setting`` of "
                   "params.SPECS (meanings, units and defaults there); ``key()`` is their "
                   "part of the cache key, ``build_arguments()`` build_model's keywords "
                   "(``build_model(stance, settings)``).",
        "key": _settings_key, "build_arguments": _build_arguments})
ModelSettings.__module__ = __name__


def _model_settings(config) -> ModelSettings:
    """The model settings (cache key part) of a :class:`NodeConfig`."""
    return ModelSettings(**{spec.setting: getattr(config, spec.name) for spec in MODEL_SPECS})


def _model_inputs(config) -> tuple:
    """The values of every parameter that affects the model, in table order."""
    return tuple(getattr(config, spec.name) for spec in SPECS if spec.affects_model)


NodeConfig = dataclasses.make_dataclass(
    "NodeConfig", [(spec.name, type(spec.default), dataclasses.field(default=spec.default))
                   for spec in SPECS],
    frozen=True, namespace={
        "__doc__": "A consistent snapshot of the node's parameters, one field per entry "
                   "of params.SPECS (see there for meanings and units).",
        # computed once per snapshot (a frozen dataclass keeps them in its __dict__): the
        # engine reads them for every new stance
        "model_settings": functools.cached_property(_model_settings),
        "model_inputs": functools.cached_property(_model_inputs)})
NodeConfig.__module__ = __name__


def check_value(name: str, value) -> str | None:
    """Why ``value`` is refused for parameter ``name``, or None when it is accepted."""
    spec = SPEC_BY_NAME.get(name)
    if spec is None:
        return None  # not ours (e.g. use_sim_time)
    allowed = spec.allowed()
    if allowed is not None and value not in allowed:
        return f"{name}: {value!r} is not one of {', '.join(allowed)}"
    if spec.low is not None and isinstance(value, (int, float)):
        if not spec.low <= value <= spec.high:
            return f"{name}: {value} is outside [{spec.low:g}, {spec.high:g}]"
    return None


def check_config(config) -> str | None:
    """Why a combination of values cannot work together, or None.

    What a method takes is read from its model class: ``robust`` (emax > 0 allowed) and
    ``linearizations``. Checked on the whole configuration, so the order in which values
    are set does not matter: ``method qf`` is refused while ``force_error_bound`` > 0, and
    the other way round.
    """
    model = METHODS.get(config.method)
    if model is None:
        return None  # check_value refuses it
    if config.force_error_bound > 0 and not model.robust:
        robust = "/".join(name for name, other in METHODS.items() if other.robust)
        return (f"method {config.method} cannot use force_error_bound "
                f"{config.force_error_bound} N ({config.method} has no robust variant): "
                f"set force_error_bound to 0 or use {robust}")
    if config.cone_linearization not in model.linearizations:
        takers = ", ".join(name for name, other in METHODS.items()
                           if config.cone_linearization in other.linearizations)
        return (f"cone_linearization {config.cone_linearization} is implemented for "
                f"method {takers} only, not {config.method}")
    return None


def refusals(changes, current) -> list[str]:
    """Why the ``changes`` ((name, value) pairs, in the order they were set) cannot be
    applied together on top of the ``current`` :class:`NodeConfig`: [] when they can
    (then all of them are), else the reasons (and none of them is)."""
    changes = list(changes)
    reasons = [reason for name, value in changes
               if (reason := check_value(name, value)) is not None]
    if not reasons:
        reason = check_config(dataclasses.replace(current, **{
            name: value for name, value in changes if name in SPEC_BY_NAME}))
        reasons += [reason] if reason else []
    return reasons


def _mapping_table() -> str:
    """The node-name -> ModelSettings -> core-argument table, for this docstring."""
    rows = [(spec.name, spec.setting or "(the stance)", spec.core)
            for spec in SPECS if spec.core]
    widths = [max(len(row[i]) for row in rows + [("node parameter", "ModelSettings",
                                                   "core argument")]) for i in range(3)]
    rule = "  ".join("=" * width for width in widths)
    lines = [rule, "  ".join(f"{title:<{w}}" for title, w in zip(
        ("node parameter", "ModelSettings", "core argument"), widths)).rstrip(), rule]
    lines += ["  ".join(f"{cell:<{w}}" for cell, w in zip(row, widths)).rstrip()
              for row in rows]
    return "\n".join(lines + [rule])


if __doc__:  # python -OO strips docstrings
    __doc__ += "\n" + _mapping_table() + "\n"
