"""A tiny dense dual simplex for ``maximize q . z s.t. G z <= r`` with z free in R^n, n small.

Written for IPR's 4-variable LP (Section III-A): G and q are fixed per stance and only r
changes with the direction a. A basis B (n rows of G, G_B invertible) with multipliers
lambda_B = G_B^-T q >= 0 is dual feasible for *every* r, so the optimal basis of the
previous direction is a valid warm start: dual simplex pivots restore primal feasibility,
usually in a handful of steps. The first basis comes from a HiGHS solve; any trouble
(singular basis, iteration limit) falls back to HiGHS, so the answer never depends on this
solver alone. Tested against HiGHS on random, infeasible, unbounded and degenerate LPs.
"""
from __future__ import annotations

import numpy as np
import highspy

from .problem import LinearProgram, LPSolution, LPStatus

MAX_PIVOTS = 60


class WarmDualSimplex:
    """Persistent solver for a family of LPs that differ only in r.

    Args:
        G: (m, n) constraint matrix; q: (n,) objective to maximize.
    """

    def __init__(self, G: np.ndarray, q: np.ndarray):
        self.G = np.ascontiguousarray(G, dtype=float)
        self.q = np.asarray(q, dtype=float)
        m, n = self.G.shape
        self._n = n
        self._fallback = LinearProgram(-self.q, self.G, np.full(m, -np.inf), np.zeros(m),
                                       np.full(n, -np.inf), np.full(n, np.inf))
        self._basis: np.ndarray | None = None
        self._inverse: np.ndarray | None = None
        # optimal bases seen so far, keyed by a caller's hint (IPR: the direction a)
        self._hints = np.zeros((0, 0))
        self._hinted: list[tuple[np.ndarray, np.ndarray]] = []
        self._row_scale = np.maximum(np.abs(self.G).max(axis=1), 1e-300)
        self.fallbacks = 0
        self.pivots = 0

    def solve(self, r: np.ndarray, hint: np.ndarray | None = None) -> LPSolution:
        """maximize q . z s.t. G z <= r. Status OPTIMAL, INFEASIBLE, UNBOUNDED or ERROR.

        ``objective`` is the maximum q . z* (not its negative). ``hint``: a unit vector
        that says which earlier problem this one resembles (largest dot product wins);
        its optimal basis is the warm start, which saves pivots.
        """
        r = np.asarray(r, dtype=float)
        if hint is not None and self._hinted:
            self._basis, self._inverse = self._hinted[int(np.argmax(self._hints @ hint))]
        if self._basis is not None:
            solution = self._dual_simplex(r)
            if solution is not None:
                self._remember(hint, solution)
                return solution
        solution = self._solve_with_highs(r)
        self._remember(hint, solution)
        return solution

    def _remember(self, hint, solution: LPSolution) -> None:
        if hint is None or solution.status != LPStatus.OPTIMAL or self._basis is None:
            return
        hint = np.asarray(hint, dtype=float)
        self._hints = hint[None, :] if not self._hinted else np.vstack([self._hints, hint])
        self._hinted.append((self._basis, self._inverse))

    # --- the pivoting ---------------------------------------------------------------
    def _dual_simplex(self, r: np.ndarray) -> LPSolution | None:
        G, basis, inverse = self.G, self._basis.copy(), self._inverse.copy()
        multipliers = inverse.T @ self.q
        tolerance = 1e-9 * max(1.0, float(np.abs(r).max()))
        for _ in range(MAX_PIVOTS):
            z = inverse @ r[basis]
            slack = (r - G @ z) / self._row_scale
            entering = int(np.argmin(slack))
            if slack[entering] >= -tolerance:
                self._basis, self._inverse = basis, inverse
                return LPSolution(LPStatus.OPTIMAL, z, float(self.q @ z))
            alpha = inverse.T @ G[entering]
            candidates = np.flatnonzero(alpha > 1e-12)
            if candidates.size == 0:
                self._basis, self._inverse = basis, inverse
                return LPSolution(LPStatus.INFEASIBLE)
            ratios = multipliers[candidates] / alpha[candidates]
            leaving = int(candidates[np.argmin(ratios)])
            step = float(ratios.min())
            multipliers = multipliers - step * alpha
            multipliers[leaving] = step
            column = inverse[:, leaving] / alpha[leaving]
            alpha[leaving] -= 1.0          # B' = B + e_i (g - B_i)^T, Sherman-Morrison
            inverse = inverse - column[:, None] * alpha[None, :]
            basis[leaving] = entering
            self.pivots += 1
        return None

    def _solve_with_highs(self, r: np.ndarray) -> LPSolution:
        self.fallbacks += 1
        m = r.shape[0]
        lp = self._fallback
        lp.set_row_bounds(np.arange(m), np.full(m, -np.inf), r)
        solution = lp.solve()
        if solution.status == LPStatus.OPTIMAL:
            self._adopt_basis(lp)
            return LPSolution(LPStatus.OPTIMAL, solution.x, -solution.objective)
        return solution

    def _adopt_basis(self, lp: LinearProgram) -> None:
        """Take HiGHS's active rows as the warm-start basis when it is a proper one."""
        basis = lp._impl._highs.getBasis()
        at_bound = np.array([status != highspy.HighsBasisStatus.kBasic
                             for status in basis.row_status])
        rows = np.flatnonzero(at_bound)
        columns_basic = all(status == highspy.HighsBasisStatus.kBasic
                            for status in basis.col_status)
        if rows.size != self._n or not columns_basic:
            self._basis = None
            return
        G_B = self.G[rows]
        if np.linalg.cond(G_B) > 1e10:
            self._basis = None
            return
        self._basis, self._inverse = rows, np.linalg.inv(G_B)
