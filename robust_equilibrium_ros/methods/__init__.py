"""The registry: method name -> model class, and :func:`build_model`."""
from __future__ import annotations

from ..cones import INNER
from ..contacts import ContactSet
from ..errors import EquilibriumError
from .base import CheckResult, EquilibriumModel
from .direct import model_of_stance
from .ip import IPModel
from .ipr import IPRModel
from .lp import LPModel
from .pp import PROJECTIONS, PPModel
from .qf import QFModel

METHODS: dict[str, type[EquilibriumModel]] = {
    "lp": LPModel, "pp": PPModel, "ip": IPModel, "ipr": IPRModel, "qf": QFModel}


def available_methods() -> tuple[str, ...]:
    return tuple(METHODS)


def build_model(stance: ContactSet, method: str = "pp", generators: int = 8,
                emax: float = 0.0, linearization: str = INNER, *, projection: str = "trace",
                tolerance: float = 1e-3) -> EquilibriumModel:
    """Build the per-stance equilibrium model of ``method``.

    Args:
        stance: the contacts (:class:`ContactSet`).
        method: one of :func:`available_methods` (``lp``, ``pp``, ``ip``, ``ipr``, ``qf``);
            or a settings object whose ``build_arguments()`` gives every argument below by
            keyword (the node's ``ModelSettings``, ros/params.py): ``build_model(stance,
            settings)``; the other arguments are then not used.
        generators: m >= 3 generators per friction cone.
        emax: force-tracking error bound [N] of Section V, >= 0.
        linearization: ``"inner"`` (pyramid inscribed in the true cone), ``"outer"``, or
            ``"certified"`` (pp only: answers for the true circular cones, see pp.py).
        projection: pp only, ``"trace"`` (boundary tracing, default) or ``"cdd"`` (the
            paper's double description); checked here whatever the method.
        tolerance: ``"certified"`` only, the guaranteed bound [m] (> 0) between the
            certified polygon and the true-cone region.
    Raises:
        ValueError for an unknown method or bad arguments; EquilibriumError when the model
        cannot be built reliably (cdd failure).
    """
    if not isinstance(method, str) and hasattr(method, "build_arguments"):
        return _build(stance, **method.build_arguments())
    return _build(stance, method, generators, emax, linearization, projection=projection,
                  tolerance=tolerance)


def _build(stance: ContactSet, method: str = "pp", generators: int = 8, emax: float = 0.0,
           linearization: str = INNER, **options) -> EquilibriumModel:
    """The model of ``method``; of ``options`` it gets those its class names in
    ``options`` (a method's own keywords, e.g. pp's projection and tolerance). pp traced
    (inner, outer) and qf are built in one C call on the stance's frames where the
    arguments are the plain ones it takes (methods/direct.py: the same model)."""
    model = model_of_stance(stance, method, generators, emax, linearization,
                            options.get("projection", "trace"),
                            options.get("tolerance", 1e-3))
    if model is not None:
        return model
    try:
        model_class = METHODS[method]
    except (KeyError, TypeError):
        raise ValueError(f"method: unknown {method!r}; expected one of "
                         f"{', '.join(METHODS)}") from None
    projection = options.get("projection", "trace")
    if projection not in PROJECTIONS:  # the one check (pp's model trusts it)
        raise ValueError(f"projection: expected one of {', '.join(PROJECTIONS)}, "
                         f"got {projection!r}")
    own = {name: value for name, value in options.items() if name in model_class.options}
    return model_class(stance, generators=generators, emax=emax, linearization=linearization,
                       **own)


__all__ = ["METHODS", "PROJECTIONS", "CheckResult", "EquilibriumError", "EquilibriumModel",
           "available_methods", "build_model"]
