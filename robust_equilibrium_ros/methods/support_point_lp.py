"""LP (7): the point of the support region Y farthest in a direction (Section II-F).

IP refines with it in every direction; IPR needs it where Y is unbounded (LP (9)
infeasible), to get a real point of Y far along that direction.
"""
from __future__ import annotations

import numpy as np

from ..errors import EquilibriumError
from ..solvers import LinearProgram, LPStatus
from ..wrench import WrenchModel
from .approximations import Bound, BoundStatus


class SupportPointLP:
    """LP (7): the point of Y farthest in a direction a, with c boxed to a far square.

    In span form (f = V_f beta, Section II-E) and divided by the weight W = m|g| (the
    unknowns are beta' = beta / W, as in LP (5)):

        maximize over (c, beta')   a . c
        subject to                 V_w beta' - (D_xy / W) c = d / W    (A f = D_xy c + d)
                                   beta' >= 0                          (B f <= 0)
                                   centre - radius <= c <= centre + radius

    d is the robust d - A l of Section V-C when emax > 0. The box keeps the LP bounded; a
    maximizer on it means Y is unbounded in direction a.

    Args:
        wrench: the stance's GIW matrices; centre (2,), radius: the box [m].
    """

    def __init__(self, wrench: WrenchModel, centre: np.ndarray, radius: float):
        weight = wrench.weight
        generators = wrench.wrench_generators      # columns of V_w, unknowns beta'
        d = wrench.d / weight
        A = np.hstack([-wrench.D_xy / weight, generators])     # unknowns (c, beta')
        n = A.shape[1]
        lower = np.concatenate([centre - radius, np.zeros(n - 2)])
        upper = np.concatenate([centre + radius, np.full(n - 2, np.inf)])
        self._lp = LinearProgram(np.zeros(n), A, d, d, lower, upper)
        self._centre, self._radius = centre, radius

    def maximize(self, direction: np.ndarray) -> tuple[BoundStatus, np.ndarray | None]:
        """(EMPTY, None) if Y is empty, else (BOUNDED or UNBOUNDED, maximizer c* (2,) [m]);
        UNBOUNDED when the maximizer lies on the far box."""
        self._lp.set_cost(np.arange(2), -direction)      # the backend minimizes
        solution = self._lp.solve()
        if solution.status == LPStatus.INFEASIBLE:
            return BoundStatus.EMPTY, None
        if solution.status != LPStatus.OPTIMAL:
            raise EquilibriumError(f"LP (7) failed ({solution.status.value})")
        point = solution.x[:2]
        on_box = np.max(np.abs(point - self._centre)) >= self._radius * (1 - 1e-9)
        return (BoundStatus.UNBOUNDED if on_box else BoundStatus.BOUNDED), point

    def bound(self, direction: np.ndarray) -> Bound:
        """The incremental methods' ``_bound``: offset a . c* and the maximizer c*."""
        status, point = self.maximize(direction)
        if status is BoundStatus.EMPTY:
            return Bound(BoundStatus.EMPTY)
        return Bound(status, float(direction @ point), point)
