"""PP: the exact support polygon of the linearized cones (Section II-E), built once.

Two projections give the same polygon:

- ``projection="trace"`` (default): boundary tracing, one simplex pivot per vertex of
  the region, in the C kernel (tracing.py): microseconds per stance;
- ``projection="cdd"``: the paper's double description of the GIW cone, eq. (6)
  (pp_cdd.py): milliseconds to seconds, kept as the cross-check.

A check is then a batch signed distance to the polygon (C kernel): exact margins.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..certified import certify
from ..cones import CERTIFIED, INNER, OUTER, outer_friction
from ..tracing import SupportSystem, trace_system
from .base import PolygonModel
from .pp_cdd import cdd_support_polygon
from .stats import ModelStats

PROJECTIONS = ("trace", "cdd")


@dataclass
class PPStats(ModelStats):
    """pp's counters: the cost of the projection.

    Attributes:
        pivots: simplex pivots of boundary tracing (0 for cdd).
        traces: kernel traces (1 for a bounded region, 2 for an unbounded one, a few
            more when the region has no bounded direction from the start).
        generators_used: generators per cone of the polygon answered from.
        bound_achieved: [m] certified only: the Hausdorff distance between the inner and
            outer polygons, the guaranteed bound on the answer's error (certified.py).
        tolerance_met: certified only: False when the generator cap came first (then
            the answers are still safe, but bound_achieved > tolerance).
        certify_rounds: certified only: refinement rounds.
    """

    pivots: int = 0
    traces: int = 0
    generators_used: int = 0
    bound_achieved: float = 0.0
    tolerance_met: bool = True
    certify_rounds: int = 0


class PPModel(PolygonModel):
    """The exact polygon, by boundary tracing or by cdd; checks touch only its edges.

    Args (besides the base model's):
        projection: ``"trace"`` or ``"cdd"``.
        tolerance: [m], for ``linearization="certified"`` (certified.py).
    """

    name = "pp"
    accepts_projection = True
    stats_class = PPStats
    linearizations = (INNER, OUTER, CERTIFIED)

    def __init__(self, stance, generators: int = 8, emax: float = 0.0,
                 linearization: str = "inner", projection: str = "trace",
                 tolerance: float = 1e-3):
        if projection not in PROJECTIONS:
            raise ValueError(f"projection: expected one of {', '.join(PROJECTIONS)}, "
                             f"got {projection!r}")
        if linearization == CERTIFIED and projection != "trace":
            raise ValueError("projection: linearization 'certified' traces its polygons; "
                             f"{projection!r} is not available for it")
        self.projection = projection
        self.tolerance = tolerance
        self.certified = None
        super().__init__(stance, generators, emax, linearization)

    def _build(self) -> None:
        self.stats.generators_used = self.generators
        if self.linearization == CERTIFIED:
            self._build_certified()
            return
        if self.projection == "cdd":
            self._polygon = cdd_support_polygon(self.wrench, self._scale)
            return
        friction = self.stance.friction
        if self.linearization == OUTER:
            friction = outer_friction(friction, self.generators)
        traced = trace_system(SupportSystem.of_stance(self.stance, self.generators, self.emax,
                                                      friction))
        self._polygon = traced.polygon
        self.stats.pivots = traced.pivots
        self.stats.traces = traced.traces

    def _build_certified(self) -> None:
        """Inner and outer pyramids refined until they bracket the true cones to within
        ``tolerance`` (certified.py); the answers come from the inner polygon."""
        region = certify(self.stance, self.emax, self.tolerance, self.generators)
        self.certified = region
        self._polygon = region.polygon
        self.stats.pivots = region.pivots
        self.stats.traces = 2 * region.rounds
        self.stats.generators_used = region.generators
        self.stats.bound_achieved = region.bound
        self.stats.tolerance_met = region.tolerance_met
        self.stats.certify_rounds = region.rounds
