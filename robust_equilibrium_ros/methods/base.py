"""What every method shares: the result object, CoM validation, the model interface."""
from __future__ import annotations

import time
from dataclasses import dataclass
from enum import Enum
from functools import cached_property

import numpy as np

from ..cones import INNER, OUTER, force_error_bound, generator_count
from ..contacts import ContactSet, as_float_array
from ..polygon import BOUNDARY_TOLERANCE, SupportPolygon
from ..wrench import WrenchModel, build_wrench_model
from .stats import ModelStats


class MarginKind(str, Enum):
    """What ``CheckResult.margin`` means for a method (its ``margin_kind``)."""

    EXACT = "exact"                  # signed distance to the exact region
    CONSERVATIVE = "conservative"    # never more room than there is (ip, ipr)
    NO_MARGIN = "none"               # NaN: the method keeps no region (lp)


#: the short names the methods and their users compare with
EXACT, CONSERVATIVE, NO_MARGIN = MarginKind.EXACT, MarginKind.CONSERVATIVE, MarginKind.NO_MARGIN


@dataclass(frozen=True)
class CheckResult:
    """Verdicts for a batch of CoMs.

    Attributes:
        equilibrium: (n,) bool, the CoM's xy lies in the (robust) support region.
        margin: (n,) float [m], signed distance to the region's boundary as the model
            knows it (+ inside); NaN where the method gives none (lp).
    """

    equilibrium: np.ndarray
    margin: np.ndarray

    def __len__(self) -> int:
        return self.equilibrium.shape[0]


def com_xy(coms) -> np.ndarray:
    """(n, 3) or (n, 2) CoM positions [m] -> (n, 2) float xy; ValueError naming ``coms``."""
    coms = as_float_array(coms, "coms", copy=False, finite=False)  # z may be anything
    if coms.ndim == 1 and coms.shape[0] in (2, 3):
        coms = coms[None, :]
    if coms.ndim != 2 or coms.shape[1] not in (2, 3):
        raise ValueError(f"coms: expected shape (n, 3) or (n, 2), got {coms.shape}")
    xy = coms[:, :2]
    if not np.all(np.isfinite(xy)):
        raise ValueError("coms: contains NaN or inf")
    return np.ascontiguousarray(xy)


class EquilibriumModel:
    """A per-stance equilibrium test. Subclasses implement ``_check_xy``.

    Args:
        stance: the contacts.
        generators: m >= 3 friction-cone generators per contact point.
        emax: force-tracking error bound [N] (Section V); 0 for plain equilibrium.
        linearization: ``"inner"`` (default) or ``"outer"`` friction pyramids.
    """

    name = "base"
    #: what the margins of ``check()`` mean
    margin_kind: MarginKind = EXACT
    #: False when the method keeps no region: support_polygon() then raises
    has_region = True
    #: the type of ``self.stats`` (a method with counters of its own subclasses it)
    stats_class: type[ModelStats] = ModelStats
    #: the cone linearizations the method accepts
    linearizations: tuple[str, ...] = (INNER, OUTER)

    def __init__(self, stance: ContactSet, generators: int = 8, emax: float = 0.0,
                 linearization: str = INNER):
        if not isinstance(stance, ContactSet):
            raise ValueError("stance: expected a ContactSet")
        started = time.perf_counter()
        self.stance = stance
        self._generators = generator_count(generators)
        self._emax = force_error_bound(emax)
        if linearization not in self.linearizations:
            raise ValueError(f"linearization: {self.name} takes one of "
                             f"{', '.join(self.linearizations)}, got {linearization!r}")
        self.linearization = linearization
        self.stats = self.stats_class()
        self._build()
        self.stats.build_seconds = time.perf_counter() - started

    @property
    def revision(self) -> int:
        """Changes whenever the model's region (and so its polygon) changes; a fixed
        model (pp, qf) keeps 0, an incremental one (ip, ipr) counts its refinements."""
        return 0

    @cached_property
    def _scale(self) -> float:
        """A length [m] typical of the stance (its xy extent, at least 0.1 m) for the
        tolerances of LP-based methods and of cdd's polygon."""
        return max(float(np.ptp(self.stance.points[:, :2], axis=0).max()), 0.1)

    @cached_property
    def wrench(self) -> WrenchModel:
        """The GIW matrices of eqs. (2)-(3), built when a method first needs them (qf's
        hull never does)."""
        return build_wrench_model(self.stance, self._generators, self._emax,
                                  self.linearization)

    @property
    def generators(self) -> int:
        """m, generators per friction cone."""
        return self._generators

    @property
    def emax(self) -> float:
        """The force-tracking error bound [N] (Section V)."""
        return self._emax

    def _build(self) -> None:
        """Per-stance preparation (override)."""

    def check(self, coms) -> CheckResult:
        """Test a batch of CoM positions.

        Args:
            coms: (n, 3) or (n, 2) CoM positions [m] in the stance's frame; z is ignored
                (equilibrium does not depend on c_z, eq. 3).
        """
        xy = com_xy(coms)
        self.stats.checks += 1
        self.stats.coms_checked += xy.shape[0]
        if xy.shape[0] == 0:
            return CheckResult(np.zeros(0, dtype=bool), np.zeros(0))
        return self._check_xy(xy)

    def _check_xy(self, xy: np.ndarray) -> CheckResult:
        raise NotImplementedError

    def support_polygon(self) -> SupportPolygon:
        """The (robust) support region as the model knows it now."""
        raise NotImplementedError


class PolygonModel(EquilibriumModel):
    """A model whose region is an explicit polygon once built (pp, qf)."""

    _polygon: SupportPolygon

    @classmethod
    def _around(cls, stance: ContactSet, generators: int, emax: float, linearization: str,
                polygon: SupportPolygon, started: float, **attributes) -> PolygonModel:
        """The model whose ``_build`` would have made ``polygon`` (computed in one C call
        by methods/direct.py), without running it; ``attributes`` are the method's own
        (pp: projection, tolerance, certified)."""
        model = object.__new__(cls)
        model.stance = stance
        model._generators = generators
        model._emax = emax
        model.linearization = linearization
        model.stats = cls.stats_class()
        model._polygon = polygon
        for name, value in attributes.items():
            setattr(model, name, value)
        model.stats.build_seconds = time.perf_counter() - started
        return model

    def _check_xy(self, xy: np.ndarray) -> CheckResult:
        margin = self._polygon.signed_distance(xy)
        return CheckResult(margin >= -BOUNDARY_TOLERANCE, margin)

    def support_polygon(self) -> SupportPolygon:
        return self._polygon
