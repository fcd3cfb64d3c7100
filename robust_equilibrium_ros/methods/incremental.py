"""The decision loop of the incremental methods IP (Section II-F) and IPR (Section III).

Both keep an outer approximation Y_out (half-planes a . c <= b from LPs that bound the
support region Y in a direction a) and an inner one Y_in (approximations.py), and refine
them only where a query CoM is undecided: c in Y_in -> equilibrium, c outside Y_out -> not,
else solve one more LP in a direction chosen to separate c. State persists across
``check()`` calls. The LPs are the subclasses': LP (7) for IP (support_point_lp.py),
LP (9) for IPR.
"""
from __future__ import annotations

import enum
from dataclasses import replace

import numpy as np

from ..kernel import EdgeKind, settle_into, signed_distance_into
from ..polygon import BOUNDARY_TOLERANCE, SupportPolygon
from ..tracing import trace_stance
from .approximations import Bound, BoundStatus, InnerRegion, OuterApproximation, hull_polygon
from .base import CONSERVATIVE, CheckResult, EquilibriumModel
from .lp import FeasibilityLP

#: LPs spent on one CoM before it is decided by the feasibility LP (5) directly.
MAX_REFINEMENTS_PER_COM = 12
#: How many CoMs settled by LP (5) are remembered, so a repeated query costs no LP.
MAX_REMEMBERED_COMS = 4096


class Verdict(enum.IntEnum):
    """A CoM's standing against the approximations (numpy arrays hold these values)."""

    OUT = -1          # beyond a tight bound of Y_out (or Y empty): not in equilibrium
    UNDECIDED = 0     # in Y_out but not in Y_in
    IN = 1            # in Y_in: in equilibrium


# Plain ints for numpy arrays: numpy compares an array with an IntEnum member through its
# slow object path (~3 us against ~1 us for an int), and the decision loop does it per LP.
_OUT, _UNDECIDED, _IN = int(Verdict.OUT), int(Verdict.UNDECIDED), int(Verdict.IN)


class IncrementalModel(EquilibriumModel):
    """The decision loop of IP and IPR; subclasses give the LP and the inner region.

    Subclasses implement:
        ``_prepare_lp()``: per-stance LP set-up;
        ``_bound(direction) -> Bound``: what one LP says about Y in a unit direction;
        ``_inner_region() -> InnerRegion``: Y_in from the current Y_out and
        ``known_points`` (the base caches it per refinement).
    """

    initial_directions = 6
    margin_kind = CONSERVATIVE

    @property
    def revision(self) -> int:
        """Counts the LPs solved, every refinement of Y_out or Y_in among them (the engine
        republishes the polygon when it changes)."""
        return int(self.stats.lps)

    def _build(self) -> None:
        points = self.stance.points[:, :2]
        self._centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        self._radius = 1e3 * self._scale
        self.outer = OuterApproximation(self._centre, self._radius, 1e-12 * self._scale)
        self.empty = False
        self._inner_cache: tuple = (None, InnerRegion.nothing())
        self._feasibility: FeasibilityLP | None = None
        self._decided_exactly: dict[bytes, bool] = {}   # CoMs settled by LP (5)
        self._exact_polygon: SupportPolygon | None = None  # zero-area regions only
        self.known_points: list[np.ndarray] = []   # points of Y found so far (maximizers...)
        self._prepare_lp()

    # --- to implement -------------------------------------------------------------
    def _prepare_lp(self) -> None:
        raise NotImplementedError

    def _bound(self, direction: np.ndarray) -> Bound:
        raise NotImplementedError

    def _inner_region(self) -> InnerRegion:
        raise NotImplementedError

    # --- the loop -----------------------------------------------------------------
    def _solve_direction(self, direction: np.ndarray) -> None:
        """One LP: shrink Y_out (and grow Y_in) in ``direction`` (unit)."""
        bound = self._bound(direction)
        self.stats.lps += 1
        if bound.status is BoundStatus.EMPTY:
            self.empty = True
            return
        if bound.status is BoundStatus.UNBOUNDED:
            offset = bound.offset
            if offset is None:
                offset = float(direction @ self._centre) + 0.5 * self._radius
            self.outer.add(direction, offset, EdgeKind.TOUCHED)
        else:
            self.outer.add(direction, bound.offset, EdgeKind.REAL)
        self._on_support_point(bound.point)

    def _on_support_point(self, point) -> None:
        """Keep a point known to be in Y (an LP (7) maximizer, a CoM that LP (5) accepted)."""
        if point is not None:
            self.known_points.append(np.array(point, dtype=float))

    def _decide(self, c: np.ndarray) -> bool:
        """Refine until c (undecided: in Y_out, not in Y_in) is decided; its verdict."""
        if self.stats.lps == 0:
            toward = c - self._centre
            angle0 = np.arctan2(toward[1], toward[0]) if np.any(toward) else 0.0
            for k in range(self.initial_directions):
                angle = angle0 + 2 * np.pi * k / self.initial_directions
                direction = np.array([np.cos(angle), np.sin(angle)])
                self._solve_direction(direction)
                verdict, _ = self._after_cut(c, direction)
                if verdict is not Verdict.UNDECIDED:
                    return verdict is Verdict.IN
        direction = None
        for _ in range(MAX_REFINEMENTS_PER_COM):
            verdict, direction = self._after_cut(c, direction)
            if verdict is not Verdict.UNDECIDED:
                return verdict is Verdict.IN
            self._solve_direction(direction)
        verdict, _ = self._after_cut(c, direction)
        if verdict is not Verdict.UNDECIDED:
            return verdict is Verdict.IN
        return self._feasible(c)

    def _after_cut(self, c: np.ndarray, direction) -> tuple[Verdict, np.ndarray | None]:
        """(verdict, next direction) for an undecided c after one more LP in ``direction``.

        Only the newest bound can have cut c off (it was inside all earlier ones)."""
        if self.empty:
            return Verdict.OUT, None
        if direction is not None and self.outer.last_real_cuts(c):
            return Verdict.OUT, None
        untouched = self.outer.untouched_edge_normal()
        inner = self._inner()
        if inner.is_empty:
            return Verdict.UNDECIDED, (untouched if untouched is not None
                                       else self._fallback_direction())
        violation = inner.normals @ c - inner.offsets
        worst = int(np.argmax(violation))
        if violation[worst] <= BOUNDARY_TOLERANCE:
            return Verdict.IN, None
        return Verdict.UNDECIDED, untouched if untouched is not None else inner.normals[worst]

    def _fallback_direction(self) -> np.ndarray:
        """While Y_in is empty (too few Y_out vertices): cut the Y_out corner farthest
        from the vertices' centroid, in its direction, which adds a vertex."""
        vertices = self.outer.vertices
        centre = vertices.mean(axis=0)
        far = vertices[int(np.argmax(np.linalg.norm(vertices - centre, axis=1)))] - centre
        norm = np.linalg.norm(far)
        return far / norm if norm > 0 else np.array([1.0, 0.0])

    def _classify(self, xy: np.ndarray) -> np.ndarray:
        """(n,) int :class:`Verdict` values against the current approximations."""
        if self.empty:
            return np.full(xy.shape[0], _OUT)
        verdict = np.full(xy.shape[0], _UNDECIDED)
        inner = self._inner()
        if not inner.is_empty:
            inside = np.all(xy @ inner.normals.T - inner.offsets <= BOUNDARY_TOLERANCE, axis=1)
            verdict[inside] = _IN
        verdict[self.outer.outside_real(xy)] = _OUT
        return verdict

    def _feasible(self, c: np.ndarray) -> bool:
        """Decide c by the feasibility LP (5) (near the boundary, or beyond far bounds)."""
        if self._feasibility is None:
            self._feasibility = FeasibilityLP(self.wrench)
        verdict = self._feasibility.feasible(c)
        self.stats.lps += 1
        if verdict and len(self.known_points) < MAX_REMEMBERED_COMS:
            self._on_support_point(c)    # bounded: a long run meets ever new CoMs
        if len(self._decided_exactly) >= MAX_REMEMBERED_COMS:
            self._decided_exactly.pop(next(iter(self._decided_exactly)))
        self._decided_exactly[c.tobytes()] = verdict
        return verdict

    def _check_xy(self, xy: np.ndarray) -> CheckResult:
        """Verdicts and conservative margins; LPs only for the undecided CoMs.

        A CoM that needs no LP costs one signed distance to Y_in and one test against the
        tight bounds of Y_out, both in C (``signed_distance`` of _kernel.c, ``settle`` of
        _ipr_kernel.c): in Y_in (distance >= -BOUNDARY_TOLERANCE) it is in equilibrium
        with margin max(distance, 0); beyond a tight bound it is not, with margin
        min(distance, 0); the rest are refined one at a time (:meth:`_decide`).
        """
        n = xy.shape[0]
        if self.empty:
            return CheckResult(np.zeros(n, dtype=bool), np.full(n, -np.inf))
        distance = self._inner_distance(xy)
        equilibrium, margin = np.empty(n, dtype=bool), np.empty(n)
        undecided = np.empty(n, dtype=bool)
        # the arrays are this model's own C-contiguous float64 ones (xy from com_xy);
        # the C function checks them again
        if not settle_into(distance, self.outer.real_normals, self.outer.real_offsets, xy,
                           BOUNDARY_TOLERANCE, equilibrium, margin, undecided):
            return CheckResult(equilibrium, margin)
        for index in np.flatnonzero(undecided):
            # earlier refinements may have decided this one already
            current = int(self._classify(xy[index:index + 1])[0])
            if current == _UNDECIDED:
                known = self._decided_exactly.get(xy[index].tobytes())
                equilibrium[index] = self._decide(xy[index]) if known is None else known
            else:
                equilibrium[index] = current == _IN
        return CheckResult(equilibrium, self._margins(xy, equilibrium))

    def _inner_distance(self, xy: np.ndarray) -> np.ndarray:
        """(n,) signed distance [m] to Y_in (-inf while it has no polygon)."""
        inner = self.inner_polygon()
        if inner is None:
            return np.full(xy.shape[0], -np.inf)
        rows, pieces, aligned, code = inner.distance_tables()
        if code != SupportPolygon.REGION:
            return inner.signed_distance(xy)
        distance = np.empty(xy.shape[0])
        signed_distance_into(rows, pieces, xy, aligned, distance)
        return distance

    @staticmethod
    def _clip_margins(distance, equilibrium: np.ndarray) -> np.ndarray:
        """Make the conservative margin agree in sign with the verdict."""
        if distance is None:
            return np.where(equilibrium, 0.0, -np.inf)
        return np.where(equilibrium, np.maximum(distance, 0.0), np.minimum(distance, 0.0))

    # --- the inner region, margins and polygons -----------------------------------
    def _inner(self) -> InnerRegion:
        """Y_in now: the subclass's ``_inner_region``, computed once per refinement."""
        version, region = self._inner_cache
        current = self._state_version()
        if version != current:
            region = InnerRegion.nothing() if self.empty else self._inner_region()
            self._inner_cache = (current, region)
        return region

    def _hull_region(self) -> InnerRegion:
        """Y_in as the hull of the points of Y found so far (IP's rule, IPR's fallback)."""
        return InnerRegion.of_polygon(hull_polygon(self.known_points, self._scale))

    def inner_polygon(self) -> SupportPolygon | None:
        """Y_in now as a polygon (cached per refinement), None while it has no area."""
        return self._inner().polygon

    def _state_version(self) -> tuple[int, int, bool]:
        """Changes whenever Y_out, the known points or emptiness do."""
        return self.outer.version, len(self.known_points), self.empty

    def _margins(self, xy: np.ndarray, equilibrium: np.ndarray) -> np.ndarray:
        """Conservative signed distance: to Y_in (a subset of Y), clipped to the verdict.

        Inside Y_in it is a lower bound of the true margin; outside Y_in,
        -dist(c, Y_in) <= -dist(c, Y). A CoM in equilibrium but not (yet) in Y_in gets 0.
        """
        if self.empty:
            return np.full(xy.shape[0], -np.inf)
        inner = self.inner_polygon()
        return self._clip_margins(None if inner is None else inner.signed_distance(xy),
                                  equilibrium)

    def converge(self, tolerance: float = 1e-4, max_lps: int = 500) -> bool:
        """Refine until every Y_out vertex is within ``tolerance`` [m] of Y_in.

        Then Y_in (what :meth:`support_polygon` returns) is within ``tolerance`` of the
        exact (linearized) support region. Returns True when converged; an unbounded
        region converges only inside the far virtual bounds.
        """
        if self.stats.lps == 0:
            for k in range(self.initial_directions):
                angle = 2 * np.pi * k / self.initial_directions
                self._solve_direction(np.array([np.cos(angle), np.sin(angle)]))
        for _ in range(max_lps):
            if self.empty:
                return True
            untouched = self.outer.untouched_edge_normal()
            if untouched is not None:
                self._solve_direction(untouched)
                continue
            inner = self.inner_polygon()
            vertices = self.outer.vertices
            if inner is None:
                self._solve_direction(self._fallback_direction())
                continue
            gap = -inner.signed_distance(vertices)
            worst = int(np.argmax(gap))
            if gap[worst] <= tolerance:
                return True
            self._solve_direction(self._direction_to_cut(worst))
        return False

    def _direction_to_cut(self, vertex: int) -> np.ndarray:
        """Normal of the inner half-plane most violated by Y_out vertex ``vertex``."""
        inner = self._inner()
        c = self.outer.vertices[vertex]
        return inner.normals[int(np.argmax(inner.normals @ c - inner.offsets))]

    def support_polygon(self, acceleration=None, height=None) -> SupportPolygon:
        """Y_in: the part of the support region proven so far (see :meth:`converge`).

        A model that has not solved enough LPs for a non-empty Y_in solves them first.
        Where Y is unbounded, Y_in reaches out to the far virtual bounds, and the polygon
        says ``bounded=False`` with those directions. A non-empty region of zero area (a
        point, a segment: one contact point, collinear contacts on flat ground) has no
        inner polygon; it is then computed exactly by polytope projection, once.
        A non-zero ``acceleration`` is refused (ip and ipr are static).
        """
        self._dynamic_support_polygon(acceleration, height)
        if not self.empty and self.inner_polygon() is None:
            self.converge(tolerance=np.inf, max_lps=64)
        inner = self.inner_polygon()
        if self.empty:
            return SupportPolygon.empty_region()
        if inner is None:
            return self._degenerate_polygon()
        unbounded = self.outer.unbounded_normals
        if unbounded.shape[0]:
            return replace(inner, bounded=False, unbounded_directions=unbounded.copy())
        return inner

    def _degenerate_polygon(self) -> SupportPolygon:
        if self._exact_polygon is None:
            self._exact_polygon = trace_stance(self.stance, self.generators, self.emax,
                                               self.wrench.linearization).polygon
        return self._exact_polygon
