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
from ..errors import EquilibriumError
from .incremental import IncrementalModel


class SupportPointLP:
    """LP (7): the point of Y farthest in a direction, with c boxed to a far square.

    Args:
        wrench: the stance's GIW matrices; centre (2,), radius: the box [m].
    """

    def __init__(self, wrench, centre: np.ndarray, radius: float):
        weight = wrench.weight
        generators = wrench.wrench_generators      # unknowns beta / weight (lp.py)
        d = wrench.d / weight
        A = np.hstack([-wrench.D_xy / weight, generators])
        n = A.shape[1]
        lower = np.concatenate([centre - radius, np.zeros(n - 2)])
        upper = np.concatenate([centre + radius, np.full(n - 2, np.inf)])
        self._lp = LinearProgram(np.zeros(n), A, d, d, lower, upper)
        self._centre, self._radius = centre, radius

    def maximize(self, direction: np.ndarray):
        """("empty", None) if Y is empty, else ("bounded" | "unbounded", maximizer (2,));
        "unbounded" when the maximizer lies on the far box."""
        self._lp.set_cost(np.arange(2), -direction)
        solution = self._lp.solve()
        if solution.status == LPStatus.INFEASIBLE:
            return "empty", None
        if solution.status != LPStatus.OPTIMAL:
            raise EquilibriumError(f"LP (7) failed ({solution.status.value})")
        point = solution.x[:2]
        on_box = np.max(np.abs(point - self._centre)) >= self._radius * (1 - 1e-9)
        return ("unbounded" if on_box else "bounded"), point

    def bound(self, direction: np.ndarray):
        """The incremental methods' ``_bound``: (status, offset a . c*, maximizer c*)."""
        status, point = self.maximize(direction)
        if status == "empty":
            return "empty", None, None
        return status, float(direction @ point), point


def hull_polygon(points: list[np.ndarray], scale: float) -> SupportPolygon | None:
    """conv(points) as a polygon, None while it has (almost) no area."""
    if len(points) < 3:
        return None
    points = np.array(points)
    try:
        hull = ConvexHull(points)
    except QhullError:
        return None
    if hull.volume <= 1e-14 * scale ** 2:
        return None
    return polygon_from_ccw_vertices(points[hull.vertices])


class IPModel(IncrementalModel):
    name = "ip"
    initial_directions = 3

    def _prepare_lp(self) -> None:
        self._support_lp = SupportPointLP(self.wrench, self._centre, self._radius)

    def _bound(self, direction: np.ndarray):
        return self._support_lp.bound(direction)

    def _inner_halfplanes(self):
        polygon = self.inner_polygon()
        if polygon is None:
            return np.zeros((0, 2)), np.zeros(0)
        return polygon.normals, polygon.offsets

    def _inner_polygon_uncached(self) -> SupportPolygon | None:
        return hull_polygon(self.known_points, self._scale)
