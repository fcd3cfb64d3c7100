"""IP: incremental projection of Bretl and Lall (Section II-F), LP (7).

LP (7) in span form: maximize a . c over (c, beta), beta >= 0, subject to
V_w beta - D_xy c = d (rows scaled by 1/(m|g|); d robust as in Section V-C). Its
maximizer c* is a point of Y on the boundary: Y_out gains a . c <= a . c*, Y_in (a vertex
list) gains c*. c is boxed to a far square so that the LP is never unbounded; a maximizer
on that box marks a direction in which Y is unbounded.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from ..polygon import SupportPolygon, polygon_from_ccw_vertices
from ..solvers import LinearProgram, LPStatus
from .base import EquilibriumError
from .incremental import IncrementalModel


class IPModel(IncrementalModel):
    name = "ip"
    initial_directions = 3

    def _prepare_lp(self) -> None:
        weight = self.wrench.weight
        generators = self.wrench.wrench_generators     # unknowns beta / weight (lp.py)
        d = self.wrench.d / weight
        A = np.hstack([-self.wrench.D_xy / weight, generators])
        n = A.shape[1]
        lower = np.concatenate([self._centre - self._radius, np.zeros(n - 2)])
        upper = np.concatenate([self._centre + self._radius, np.full(n - 2, np.inf)])
        self._lp = LinearProgram(np.zeros(n), A, d, d, lower, upper)
        self._support_points: list[np.ndarray] = []
        self._hull_cache: tuple[int, np.ndarray | None] = (-1, None)

    def _bound(self, direction: np.ndarray):
        self._lp.set_cost(np.arange(2), -direction)
        solution = self._lp.solve()
        if solution.status == LPStatus.INFEASIBLE:
            return "empty", None, None
        if solution.status != LPStatus.OPTIMAL:
            raise EquilibriumError(f"ip: LP (7) failed ({solution.status.value})")
        point = solution.x[:2]
        on_box = np.max(np.abs(point - self._centre)) >= self._radius * (1 - 1e-9)
        return ("unbounded" if on_box else "bounded"), float(direction @ point), point

    def _on_support_point(self, point) -> None:
        if point is not None:
            self._support_points.append(point)

    def _hull(self) -> np.ndarray | None:
        """CCW vertices of conv(support points), None while degenerate."""
        version, vertices = self._hull_cache
        if version == self.outer.version:
            return vertices
        vertices = None
        if len(self._support_points) >= 3:
            points = np.array(self._support_points)
            try:
                hull = ConvexHull(points)
                if hull.volume > 1e-14 * self._scale ** 2:
                    vertices = points[hull.vertices]
            except QhullError:
                vertices = None
        self._hull_cache = (self.outer.version, vertices)
        return vertices

    def _inner_halfplanes(self):
        polygon = self.inner_polygon()
        if polygon is None:
            return np.zeros((0, 2)), np.zeros(0)
        return polygon.normals, polygon.offsets

    def _inner_polygon_uncached(self) -> SupportPolygon | None:
        vertices = self._hull()
        return None if vertices is None else polygon_from_ccw_vertices(vertices)
