"""Shared machinery of the incremental methods IP (Section II-F) and IPR (Section III).

Both keep an outer approximation Y_out (half-planes a . c <= b from LPs that bound the
support region Y in a direction a) and an inner one Y_in, and refine them only where a
query CoM is undecided: c in Y_in -> equilibrium, c outside Y_out -> not, else solve one
more LP in a direction chosen to separate c. State persists across ``check()`` calls.

Y_out is stored as a counter-clockwise polygon whose every edge carries the kind of the
half-plane it lies on: ``REAL`` (a tight LP bound: Y touches that edge), ``TOUCHED`` (a
virtual bound placed far out in a direction where Y is unbounded: Y still crosses it) and
``BOX`` (the initial far-away box, not yet replaced by an LP bound). Zero-length edges are
kept on purpose: they are the "coincident vertices" of Section III-B.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..polygon import (BOUNDARY_TOLERANCE, SupportPolygon, _empty_polygon, cyclic_shift,
                       polygon_from_ccw_vertices)
from .base import CONSERVATIVE, CheckResult, EquilibriumModel
from .lp import FeasibilityLP

REAL, TOUCHED, BOX = 0, 1, 2
#: LPs spent on one CoM before it is decided by the feasibility LP (5) directly.
MAX_REFINEMENTS_PER_COM = 12
#: How many CoMs settled by LP (5) are remembered, so a repeated query costs no LP.
MAX_REMEMBERED_COMS = 4096


class OuterApproximation:
    """Y_out as a CCW polygon with labelled edges, clipped one half-plane at a time."""

    def __init__(self, centre: np.ndarray, radius: float, tolerance: float):
        corners = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
        self.vertices = centre + radius * corners
        self.kinds = np.full(4, BOX)
        self.tolerance = tolerance
        self.real_normals = np.zeros((0, 2))
        self.real_offsets = np.zeros(0)
        # directions an LP proved Y unbounded in; their edge may have zero length (a
        # boxed LP (7) maximizer in a corner of the far box)
        self.unbounded_normals = np.zeros((0, 2))
        self._last_kind = BOX
        self.version = 0

    def add(self, normal: np.ndarray, offset: float, kind: int) -> None:
        """Intersect with {c : normal . c <= offset}; ``normal`` is a unit vector."""
        self._last_kind = kind
        if kind == REAL:
            self.real_normals = np.vstack([self.real_normals, normal])
            self.real_offsets = np.append(self.real_offsets, offset)
        elif kind == TOUCHED:
            self.unbounded_normals = np.vstack([self.unbounded_normals, normal])
        self.version += 1
        values = self.vertices @ normal - offset
        outside = values > self.tolerance
        if not np.any(outside):
            on_line = np.abs(values) <= self.tolerance
            along = np.flatnonzero(on_line & cyclic_shift(on_line, 1))
            if along.size:
                # the bound runs along existing edges (IP's maximizer on the far box):
                # they now carry the better-known kind
                self.kinds[along] = np.minimum(self.kinds[along], kind)
            else:
                self._touch(int(np.argmax(values)), kind)
        elif np.all(outside):
            # only numerical noise can do this: Y (non-empty) lies inside every bound
            best = int(np.argmin(values))
            self.vertices = self.vertices[[best, best, best]]
            self.kinds = np.array([self.kinds[best], kind, self.kinds[best - 1]])
        else:
            self._cut(values, outside, kind)

    def _touch(self, vertex: int, kind: int) -> None:
        """The bound passes through a vertex: keep it as a zero-length edge."""
        self.vertices = np.insert(self.vertices, vertex + 1, self.vertices[vertex], axis=0)
        self.kinds = np.insert(self.kinds, vertex, kind)

    def _cut(self, values: np.ndarray, outside: np.ndarray, kind: int) -> None:
        n = self.vertices.shape[0]
        previous_out = cyclic_shift(outside, -1)
        next_out = cyclic_shift(outside, 1)
        first = int(np.flatnonzero(outside & ~previous_out)[0])   # run of outside vertices
        last = int(np.flatnonzero(outside & ~next_out)[0])
        before, after = (first - 1) % n, (last + 1) % n
        v = self.vertices
        entry = v[before] + values[before] / (values[before] - values[first]) * (v[first] - v[before])
        leave = v[last] + values[last] / (values[last] - values[after]) * (v[after] - v[last])
        keep = (after + np.arange((before - after) % n + 1)) % n   # after .. before, cyclic
        self.vertices = np.vstack([v[keep], entry, leave])
        kinds = self.kinds
        self.kinds = np.concatenate([kinds[keep[:-1]], [kinds[before], kind, kinds[last]]])

    def untouched_edge_normal(self) -> np.ndarray | None:
        """Outward normal of a remaining BOX edge, or None."""
        box_edges = np.flatnonzero(self.kinds == BOX)
        if box_edges.size == 0:
            return None
        i = int(box_edges[0])
        edge = self.vertices[(i + 1) % self.vertices.shape[0]] - self.vertices[i]
        normal = np.array([edge[1], -edge[0]])
        norm = np.linalg.norm(normal)
        if norm == 0.0:
            centre = self.vertices.mean(axis=0)
            normal, norm = self.vertices[i] - centre, np.linalg.norm(self.vertices[i] - centre)
        return normal / norm

    def last_real_cuts(self, c: np.ndarray) -> bool:
        """The most recent bound is a tight one and c lies beyond it."""
        if self._last_kind != REAL:
            return False
        return float(self.real_normals[-1] @ c - self.real_offsets[-1]) > BOUNDARY_TOLERANCE

    def outside_real(self, xy: np.ndarray) -> np.ndarray:
        """(n,) bool: beyond some tight LP bound, hence certainly not in Y."""
        if self.real_offsets.size == 0:
            return np.zeros(xy.shape[0], dtype=bool)
        return np.any(xy @ self.real_normals.T - self.real_offsets > BOUNDARY_TOLERANCE, axis=1)

    def polygon(self) -> SupportPolygon:
        return polygon_from_ccw_vertices(self.vertices)


class IncrementalModel(EquilibriumModel):
    """The decision loop of IP and IPR; subclasses give the LP and the inner region.

    Subclasses implement:
        ``_prepare_lp()``: per-stance LP set-up;
        ``_bound(direction) -> (status, offset, point)``: status "bounded" (offset =
        sup of direction . c over Y), "unbounded" (Y has no bound that way; offset may
        give a far virtual one) or "empty" (Y is empty); ``point`` a maximizer when the
        method knows one;
        ``_inner_halfplanes() -> (normals, offsets)``: Y_in as half-planes (empty arrays
        while Y_in is empty);
        ``_inner_polygon_uncached()``: Y_in as a SupportPolygon, or None while empty.
    """

    initial_directions = 6
    margin_kind = CONSERVATIVE

    @property
    def revision(self) -> int:
        """Counts the LPs that refined Y_out or Y_in (the engine republishes on change)."""
        return int(self.stats.lps)

    def _build(self) -> None:
        points = self.stance.points[:, :2]
        self._centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        self._radius = 1e3 * self._scale
        self.outer = OuterApproximation(self._centre, self._radius, 1e-12 * self._scale)
        self.empty = False
        self._inner_cache: tuple = (None, None)
        self._feasibility: FeasibilityLP | None = None
        self._decided_exactly: dict[bytes, bool] = {}   # CoMs settled by LP (5)
        self._exact_polygon: SupportPolygon | None = None  # zero-area regions only
        self.known_points: list[np.ndarray] = []   # points of Y found so far (maximizers...)
        self._prepare_lp()

    # --- to implement -------------------------------------------------------------
    def _prepare_lp(self) -> None:
        raise NotImplementedError

    def _bound(self, direction: np.ndarray):
        raise NotImplementedError

    def _inner_halfplanes(self) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def _inner_polygon_uncached(self) -> SupportPolygon | None:
        raise NotImplementedError

    # --- the loop -----------------------------------------------------------------
    def _solve_direction(self, direction: np.ndarray) -> None:
        """One LP: shrink Y_out (and grow Y_in) in ``direction`` (unit)."""
        status, offset, point = self._bound(direction)
        self.stats.lps += 1
        if status == "empty":
            self.empty = True
            return
        if status == "unbounded":
            if offset is None:
                offset = float(direction @ self._centre) + 0.5 * self._radius
            self.outer.add(direction, offset, TOUCHED)
        else:
            self.outer.add(direction, offset, REAL)
        self._on_support_point(point)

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
                if verdict != 0:
                    return verdict > 0
        direction = None
        for _ in range(MAX_REFINEMENTS_PER_COM):
            verdict, direction = self._after_cut(c, direction)
            if verdict != 0:
                return verdict > 0
            self._solve_direction(direction)
        verdict, _ = self._after_cut(c, direction)
        if verdict != 0:
            return verdict > 0
        return self._feasible(c)

    def _after_cut(self, c: np.ndarray, direction):
        """(verdict, next direction) for an undecided c after one more LP in ``direction``.

        Only the newest bound can have cut c off (it was inside all earlier ones)."""
        if self.empty:
            return -1, None
        if direction is not None and self.outer.last_real_cuts(c):
            return -1, None
        untouched = self.outer.untouched_edge_normal()
        normals, offsets = self._inner_halfplanes()
        if offsets.size == 0:
            return 0, untouched if untouched is not None else self._fallback_direction()
        violation = normals @ c - offsets
        worst = int(np.argmax(violation))
        if violation[worst] <= BOUNDARY_TOLERANCE:
            return 1, None
        return 0, untouched if untouched is not None else normals[worst]

    def _fallback_direction(self) -> np.ndarray:
        """While Y_in is empty (too few Y_out vertices): cut the Y_out corner farthest
        from the vertices' centroid, in its direction, which adds a vertex."""
        vertices = self.outer.vertices
        centre = vertices.mean(axis=0)
        far = vertices[int(np.argmax(np.linalg.norm(vertices - centre, axis=1)))] - centre
        norm = np.linalg.norm(far)
        return far / norm if norm > 0 else np.array([1.0, 0.0])

    def _classify(self, xy: np.ndarray) -> np.ndarray:
        """(n,) int: +1 in Y_in, -1 outside a tight bound (or Y empty), 0 undecided."""
        if self.empty:
            return -np.ones(xy.shape[0], dtype=int)
        verdict = np.zeros(xy.shape[0], dtype=int)
        normals, offsets = self._inner_halfplanes()
        if offsets.size:
            inside = np.all(xy @ normals.T - offsets <= BOUNDARY_TOLERANCE, axis=1)
            verdict[inside] = 1
        verdict[self.outer.outside_real(xy)] = -1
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
        if self.empty:
            return CheckResult(np.zeros(xy.shape[0], dtype=bool), np.full(xy.shape[0], -np.inf))
        inner = self.inner_polygon()
        if inner is not None:
            distance = inner.signed_distance(xy)
            inside = distance >= -BOUNDARY_TOLERANCE
            if inside.all():                      # the common case once Y_in has grown
                return CheckResult(inside, np.maximum(distance, 0.0))
            verdict = inside.astype(int)
        else:
            distance, verdict = None, np.zeros(xy.shape[0], dtype=int)
        verdict[self.outer.outside_real(xy)] = -1
        undecided = np.flatnonzero(verdict == 0)
        if undecided.size == 0:
            return CheckResult(verdict > 0, self._clip_margins(distance, verdict > 0))
        for index in undecided:
            # earlier refinements may have decided this one already
            current = self._classify(xy[index:index + 1])[0]
            if current == 0:
                known = self._decided_exactly.get(xy[index].tobytes())
                decided = self._decide(xy[index]) if known is None else known
                current = 1 if decided else -1
            verdict[index] = current
        equilibrium = verdict > 0
        return CheckResult(equilibrium, self._margins(xy, equilibrium))

    @staticmethod
    def _clip_margins(distance, equilibrium: np.ndarray) -> np.ndarray:
        """Make the conservative margin agree in sign with the verdict."""
        if distance is None:
            return np.where(equilibrium, 0.0, -np.inf)
        return np.where(equilibrium, np.maximum(distance, 0.0), np.minimum(distance, 0.0))

    # --- margins and polygons -----------------------------------------------------
    def inner_polygon(self) -> SupportPolygon | None:
        """Y_in now (cached per refinement), None while empty."""
        version, polygon = self._inner_cache
        current = self._state_version()
        if version != current:
            polygon = None if self.empty else self._inner_polygon_uncached()
            self._inner_cache = (current, polygon)
        return polygon

    def _state_version(self) -> tuple[int, int]:
        """Changes whenever Y_out or the known points do."""
        return self.outer.version, len(self.known_points)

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
        normals, offsets = self._inner_halfplanes()
        c = self.outer.vertices[vertex]
        return normals[int(np.argmax(normals @ c - offsets))]

    def support_polygon(self) -> SupportPolygon:
        """Y_in: the part of the support region proven so far (see :meth:`converge`).

        A model that has not solved enough LPs for a non-empty Y_in solves them first.
        Where Y is unbounded, Y_in reaches out to the far virtual bounds, and the polygon
        says ``bounded=False`` with those directions. A non-empty region of zero area (a
        point, a segment: one contact point, collinear contacts on flat ground) has no
        inner polygon; it is then computed exactly by polytope projection, once.
        """
        if not self.empty and self.inner_polygon() is None:
            self.converge(tolerance=np.inf, max_lps=64)
        inner = self.inner_polygon()
        if self.empty:
            return _empty_polygon()
        if inner is None:
            return self._degenerate_polygon()
        unbounded = self.outer.unbounded_normals
        if unbounded.shape[0]:
            return replace(inner, bounded=False, unbounded_directions=unbounded.copy())
        return inner

    def _degenerate_polygon(self) -> SupportPolygon:
        if self._exact_polygon is None:
            from .pp import PPModel

            self._exact_polygon = PPModel(self.stance, self.generators, self.emax,
                                          self.wrench.linearization).support_polygon()
        return self._exact_polygon
