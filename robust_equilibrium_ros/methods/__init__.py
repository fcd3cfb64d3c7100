"""The registry: method name -> model class, and :func:`build_model`."""
from __future__ import annotations

from ..cones import INNER
from ..contacts import ContactSet
from ..errors import EquilibriumError
from .base import CheckResult, EquilibriumModel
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
        method: one of :func:`available_methods` (``lp``, ``pp``, ``ip``, ``ipr``, ``qf``).
        generators: m >= 3 generators per friction cone.
        emax: force-tracking error bound [N] of Section V, >= 0.
        linearization: ``"inner"`` (pyramid inscribed in the true cone), ``"outer"``, or
            ``"certified"`` (pp only: answers for the true circular cones, see pp.py).
        projection: pp only, ``"trace"`` (boundary tracing, default) or ``"cdd"`` (the
            paper's double description).
        tolerance: ``"certified"`` only, the guaranteed bound [m] (> 0) between the
            certified polygon and the true-cone region.
    Raises:
        ValueError for an unknown method or bad arguments; EquilibriumError when the model
        cannot be built reliably (cdd failure).
    """
    try:
        model_class = METHODS[method]
    except (KeyError, TypeError):
        raise ValueError(f"method: unknown {method!r}; expected one of "
                         f"{', '.join(METHODS)}") from None
    if projection not in PROJECTIONS:
        raise ValueError(f"projection: expected one of {', '.join(PROJECTIONS)}, "
                         f"got {projection!r}")
    options = {}
    if getattr(model_class, "accepts_projection", False):
        options = {"projection": projection, "tolerance": tolerance}
    return model_class(stance, generators=generators, emax=emax, linearization=linearization,
                       **options)


__all__ = ["METHODS", "PROJECTIONS", "CheckResult", "EquilibriumError", "EquilibriumModel",
           "available_methods", "build_model"]
