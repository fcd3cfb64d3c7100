"""The node's parameters: one table, :data:`SPECS`, and everything derived from it.

Each :class:`ParamSpec` gives a parameter's default, its description (with unit), what is
accepted (a range or a list of choices), whether it is read-only, and what it feeds:

- ``affects_model``: a change can change an answer, so the active stance is prepared
  again (and its cache key differs: a change never mixes models);
- ``setting``: the field of :class:`~robust_equilibrium_ros.cache.ModelSettings` it fills
  (the model cache key); ``core``: the argument of the ROS-free core that receives it.

From the table come :class:`NodeConfig` (a frozen dataclass, one field per parameter),
``NodeConfig.model_settings``, :data:`MODEL_PARAMETERS`, the descriptors the node declares
(param_descriptors.py, the only part that needs rclpy), and config/params.yaml's content
(a test keeps the file in sync). This module is plain data: the engine imports it without
rclpy.

The node's names are those a ROS user reads in ``ros2 param list``; the core keeps the
paper's shorter ones. The mapping, which is the ``setting`` / ``core`` columns below:

=======================  ==================  ==============================
node parameter           ModelSettings       core argument
=======================  ==================  ==============================
method                   method              build_model(method=)
generators_per_contact   generators          build_model(generators=)
force_error_bound        force_error_bound   build_model(emax=)
cone_linearization       linearization       build_model(linearization=)
pp_projection            projection          build_model(projection=)
cone_tolerance           tolerance           build_model(tolerance=)
friction_coefficient     (the stance)        ContactSet(friction=)
mass                     (the stance)        ContactSet(mass=)
gravity                  (the stance)        ContactSet(gravity=)
=======================  ==================  ==============================

Ranges go into the ``ParameterDescriptor`` (param_descriptors.py) so that ``ros2 param
describe`` shows what is accepted and rclpy refuses values outside it; :func:`refusals`
adds what a range cannot say (a method must be registered, two values that cannot work
together). A refused value changes nothing and returns the reason.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

from ..cache import ModelSettings
from ..cones import CERTIFIED, INNER, OUTER
from ..methods import PROJECTIONS, available_methods

LINEARIZATIONS = (INNER, OUTER, CERTIFIED)
EXECUTORS = ("single_threaded", "events")
#: Methods the core certifies for the true circular cones (``cone_linearization certified``).
CERTIFIED_METHODS = ("pp",)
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


def _model_settings(config) -> ModelSettings:
    """The model settings (cache key part) of a :class:`NodeConfig`."""
    return ModelSettings(**{spec.setting: getattr(config, spec.name)
                            for spec in SPECS if spec.setting})


def _model_inputs(config) -> tuple:
    """The values of every parameter that affects the model, in table order."""
    return tuple(getattr(config, spec.name) for spec in SPECS if spec.affects_model)


NodeConfig = dataclasses.make_dataclass(
    "NodeConfig", [(spec.name, type(spec.default), dataclasses.field(default=spec.default))
                   for spec in SPECS],
    frozen=True, namespace={
        "__doc__": "A consistent snapshot of the node's parameters, one field per entry "
                   "of params.SPECS (see there for meanings and units).",
        "model_settings": property(_model_settings),
        "model_inputs": property(_model_inputs)})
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

    Checked on the whole configuration, so the order in which values are set does not
    matter: ``method qf`` is refused while ``force_error_bound`` > 0, and the other way
    round.
    """
    if config.method == "qf" and config.force_error_bound > 0:
        return (f"method qf cannot use force_error_bound {config.force_error_bound} N "
                "(qf has no robust variant): set force_error_bound to 0 or use pp/ipr")
    if config.cone_linearization == CERTIFIED and config.method not in CERTIFIED_METHODS:
        return (f"cone_linearization certified is implemented for method "
                f"{', '.join(CERTIFIED_METHODS)} only, not {config.method}")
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
