"""PP: the exact support polygon of the linearized cones (Section II-E), built once.

Two projections give the same polygon:

- ``projection="trace"`` (default): boundary tracing, one simplex pivot per vertex of
  the region, in the C kernel (tracing.py): microseconds per stance;
- ``projection="cdd"``: the paper's double description of the GIW cone, eq. (6)
  (pp_cdd.py): milliseconds to seconds, kept as the cross-check.

A check is then a batch signed distance to the polygon (C kernel): exact margins.

With CoM accelerations (dynamic.py) the region of each distinct (acceleration, height) is
traced the same way and cached (``RegionCache``), so a batch at one acceleration costs one
trace (and two C calls: kernel.batch_acceleration finds the batch's one acceleration,
kernel.dynamic_region traces its region and measures the CoMs on its tables); certified
cones certify each such region, and cdd models trace them too.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from time import perf_counter

import numpy as np

from ..certified import certify
from ..cones import CERTIFIED, INNER, OUTER
from ..dynamic import (MAX_ACCELERATION, DynamicWrench, PairMargins, RegionCache, grouped,
                       region_margins)
from ..kernel import STANCE_MAX_GENERATORS, StanceCode, StanceMode, batch_acceleration, \
    stance_polygon_framed
from ..polygon import BOUNDARY_TOLERANCE, SupportPolygon
from ..tracing import trace_stance
from ..wrench import build_wrench_model, check_emax_against_weight
from .base import CheckResult, PolygonModel
from .pp_cdd import cdd_support_polygon
from .stats import ModelStats

PROJECTIONS = ("trace", "cdd")


# the C call's modes and codes as plain ints (an Enum comparison costs ~1 us a build)
_MODES = {INNER: int(StanceMode.PP_INNER), OUTER: int(StanceMode.PP_OUTER)}
_POLYGON, _EMPTY = int(StanceCode.POLYGON), int(StanceCode.EMPTY)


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
    dynamic_regions: int = 0
    dynamic_cache_hits: int = 0
    generators_used: int = 0
    bound_achieved: float = 0.0
    tolerance_met: bool = True
    certify_rounds: int = 0


class PPModel(PolygonModel):
    """The exact polygon, by boundary tracing or by cdd; checks touch only its edges.

    Args (besides the base model's):
        projection: ``"trace"`` or ``"cdd"`` (checked by build_model).
        tolerance: [m], for ``linearization="certified"`` (certified.py).
    """

    name = "pp"
    options = ("projection", "tolerance")
    answers_accelerations = True
    stats_class = PPStats
    linearizations = (INNER, OUTER, CERTIFIED)
    # the traced model's options, which __init__ sets on every other model
    projection = "trace"
    tolerance = 1e-3
    certified = None

    def __init__(self, stance, generators: int = 8, emax: float = 0.0,
                 linearization: str = "inner", projection: str = "trace",
                 tolerance: float = 1e-3):
        # projection is one of PROJECTIONS: build_model checks it, once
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
        if self._build_in_one_call():
            return
        traced = trace_stance(self.stance, self.generators, self.emax, self.linearization)
        self._polygon = traced.polygon
        self.stats.pivots = traced.pivots
        self.stats.traces = traced.traces

    def _build_in_one_call(self) -> bool:
        """trace_stance's polygon and counters in one C call (kernel.stance_polygon_framed:
        the same system from the same frames, the same trace from (1, 0), the polygon's
        tables with polygon.py's operations), when that trace closes or finds the region
        empty; False (nothing set) otherwise: an unbounded region, numerical trouble, a
        segment or point, or sizes beyond the call's, which trace_stance handles.
        (build_model of a ContactSet takes methods/direct.py's model_of_stance, the same
        call without this model's own set-up; this is the way of PPModel(...).)"""
        stance, generators = self.stance, self.generators
        if generators > STANCE_MAX_GENERATORS:
            return False
        weight = stance.mass * stance.gravity
        check_emax_against_weight(self.emax, weight)   # its message
        answer = stance_polygon_framed(stance._frames, stance._k, weight, generators,
                                       self.emax, _MODES[self.linearization])
        if answer is None or answer[0] not in (_POLYGON, _EMPTY):
            return False
        code, buffer, k, v, _, pivots = answer
        self._polygon = (SupportPolygon._tabled(buffer, 13 * k, v) if code == _POLYGON
                         else SupportPolygon.empty_region())
        self.stats.pivots = pivots
        self.stats.traces = 1
        return True

    @classmethod
    def _traced_around(cls, stance, generators: int, emax: float, linearization: str,
                       polygon: SupportPolygon, started: float, pivots: int,
                       traces: int, tolerance: float = 1e-3) -> PPModel:
        """The traced (inner or outer) model whose build would have made ``polygon`` with
        these counters (methods/direct.py's C calls): PolygonModel._around with pp's own
        attributes, in one dict."""
        model = object.__new__(cls)
        state = model.__dict__        # item stores: the cheapest way in (~0.1 us each)
        state["stance"] = stance
        state["_generators"] = generators
        state["_emax"] = emax
        state["linearization"] = linearization
        state["_polygon"] = polygon
        state["_counters"] = {"pivots": pivots, "traces": traces,
                              "generators_used": generators}
        if tolerance != 1e-3:         # else the class's (projection, certified: too)
            state["tolerance"] = tolerance
        state["_build_seconds"] = perf_counter() - started
        return model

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

    # ------------------------------------------------------------------ dynamics
    @cached_property
    def _regions(self) -> RegionCache:
        return RegionCache()

    @cached_property
    def _pair_margins(self) -> PairMargins:
        return PairMargins(self.dynamic_wrench)

    def _check_with_accelerations(self, coms, accelerations) -> CheckResult:
        """A batch at one acceleration (the common case: kernel.batch_acceleration finds
        it, validates it and takes its xy in one C pass) is measured on that
        acceleration's cached region; anything else (and every input to refuse) goes the
        general way, which gives such a batch the same answer."""
        if self.linearization != CERTIFIED and type(coms) is np.ndarray and coms.ndim == 2:
            xy = np.empty((coms.shape[0], 2))
            found = batch_acceleration(coms, accelerations, MAX_ACCELERATION, xy)
            if found is not None:
                return self._check_one_region(xy, *found)
        return super()._check_with_accelerations(coms, accelerations)

    def _check_one_region(self, xy: np.ndarray, tag: bytes, ax: float, ay: float, az: float,
                          height: float) -> CheckResult:
        """CoMs xy (n, 2), n >= 2, against the region of (ax, ay, az) [m/s^2] at
        ``height`` [m], whose key's bytes are ``tag``: the cached one, or traced and
        measured in one C call where it can be (DynamicWrench.measured_region), and
        cached."""
        self.stats.checks += 1
        self.stats.coms_checked += xy.shape[0]
        cache = self._regions
        region = cache.lookup(tag)
        if region is not None:
            margin = region_margins(region, xy)
        else:
            cache.misses += 1
            margin, region = self.dynamic_wrench.measured_region(ax, ay, az, height, xy)
            cache.store(tag, region)
        self.stats.dynamic_regions, self.stats.dynamic_cache_hits = cache.misses, cache.hits
        return CheckResult(margin >= -BOUNDARY_TOLERANCE, margin)

    def _check_dynamic(self, xy, keys) -> CheckResult:
        """Each pair's signed distance to the region of its (acceleration, height).

        A region shared by several CoMs of the batch (or already cached) is traced once
        into a SupportPolygon and cached; a region of one pair alone (a trajectory's
        points) is traced and measured straight on its vertex chain (dynamic.PairMargins),
        which costs less than building its polygon."""
        cache = self._regions
        if xy.shape[0] == 1 and self.linearization != CERTIFIED and keys[0] not in cache:
            margin = self._pair_margins.margins(xy, keys, self._dynamic_region)
            return CheckResult(margin >= -BOUNDARY_TOLERANCE, margin)
        if xy.shape[0] > 1 and (keys == keys[0]).all():     # one region for the batch
            margin = cache.get(keys[0], self._dynamic_region).signed_distance(xy)
            self.stats.dynamic_regions, self.stats.dynamic_cache_hits = cache.misses, cache.hits
            return CheckResult(margin >= -BOUNDARY_TOLERANCE, margin)
        if self.linearization != CERTIFIED and cache.all_new_and_distinct(keys):
            # every pair its own region, none cached (a trajectory): one C call
            margin = self._pair_margins.margins(xy, keys, self._dynamic_region)
            return CheckResult(margin >= -BOUNDARY_TOLERANCE, margin)
        margin = np.empty(xy.shape[0])
        alone = []
        for key, rows in grouped(keys):
            if rows.shape[0] == 1 and self.linearization != CERTIFIED and key not in cache:
                alone.append(rows[0])
                continue
            region = cache.get(key, self._dynamic_region)
            margin[rows] = region.signed_distance(xy[rows])
        if alone:
            alone = np.array(alone)
            margin[alone] = self._pair_margins.margins(xy[alone], keys[alone],
                                                       self._dynamic_region)
        self.stats.dynamic_regions = cache.misses
        self.stats.dynamic_cache_hits = cache.hits
        return CheckResult(margin >= -BOUNDARY_TOLERANCE, margin)

    def _dynamic_region(self, key) -> SupportPolygon:
        """The CoMs at height key[3] that balance acceleration key[:3] (dynamic.py)."""
        acceleration, height = np.array(key[:3]), float(key[3])
        if self.linearization != CERTIFIED:
            return self.dynamic_wrench.region(acceleration, height)
        if self._certified_wrench(self.generators_used, INNER).region_system(
                acceleration, height) is None:
            # free fall: a strip of the inner pyramids (not refined further)
            return self._certified_wrench(self.generators_used, INNER).free_fall_region(
                acceleration, height)
        region = certify(self.stance, self.emax, self.tolerance, self.generators_used,
                         systems=lambda m, lin: self._certified_wrench(m, lin).region_system(
                             acceleration, height))
        return region.polygon

    @property
    def generators_used(self) -> int:
        return self.stats.generators_used

    @cached_property
    def dynamic_wrench(self) -> DynamicWrench:
        if self.linearization == CERTIFIED:
            return self._certified_wrench(self.generators_used, INNER)
        return DynamicWrench.of(self.wrench)

    def _certified_wrench(self, m: int, linearization: str) -> DynamicWrench:
        """The inner or outer pyramids of m generators, cached (certified only)."""
        cache = self.__dict__.setdefault("_pyramids", {})
        key = (m, linearization)
        if key not in cache:
            cache[key] = DynamicWrench.of(build_wrench_model(self.stance, m, self.emax,
                                                             linearization))
        return cache[key]

    def _acceleration_polygon(self, com, vertical) -> SupportPolygon:
        """Certified: the bracket of the acceleration polygon refined like the CoM
        region's (certified.py), within ``tolerance`` [m/s^2]; else traced once."""
        if self.linearization != CERTIFIED:
            return self.dynamic_wrench.acceleration_polygon(com, vertical)
        region = certify(self.stance, self.emax, self.tolerance, self.generators_used,
                         systems=lambda m, lin: self._certified_wrench(m, lin)
                         .acceleration_system(com, vertical), centre=np.zeros(2))
        return region.polygon
