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

from ..tracing import trace_support_polygon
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
    """

    pivots: int = 0
    traces: int = 0


class PPModel(PolygonModel):
    """The exact polygon, by boundary tracing or by cdd; checks touch only its edges.

    Args (besides the base model's):
        projection: ``"trace"`` or ``"cdd"``.
        tolerance: [m], for ``linearization="certified"`` (certified.py).
    """

    name = "pp"
    accepts_projection = True
    stats_class = PPStats

    def __init__(self, stance, generators: int = 8, emax: float = 0.0,
                 linearization: str = "inner", projection: str = "trace",
                 tolerance: float = 1e-3):
        if projection not in PROJECTIONS:
            raise ValueError(f"projection: expected one of {', '.join(PROJECTIONS)}, "
                             f"got {projection!r}")
        self.projection = projection
        self.tolerance = tolerance
        super().__init__(stance, generators, emax, linearization)

    def _build(self) -> None:
        if self.projection == "cdd":
            self._polygon = cdd_support_polygon(self.wrench, self._scale)
            return
        traced = trace_support_polygon(self.wrench)
        self._polygon = traced.polygon
        self.stats.pivots = traced.pivots
        self.stats.traces = traced.traces
