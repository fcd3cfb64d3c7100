"""A tiny dense dual simplex for ``maximize q . z s.t. G z <= r`` with z free in R^n, n small.

Written for IPR's 4-variable LP (Section III-A), where G and q are fixed per stance and
only r changes with the direction a. A basis B (n rows, G_B invertible) with multipliers
lambda_B = G_B^-T q >= 0 is dual feasible for *every* r, so the optimal basis of an earlier
direction is a valid warm start; dual simplex pivots then restore primal feasibility,
usually in one or two steps.

The very first basis needs no phase 1: the rows are extended with a far box
|z_k| <= BOX, and the box rows sign(q_k) e_k form a dual feasible basis (lambda = |q|).
At an optimum, a box row with a positive multiplier means that the true LP is unbounded
(confirmed by HiGHS). HiGHS also takes over whenever the pivoting runs into trouble
(iteration limit, a singular basis), so no answer rests on this solver alone.

The pivots run in C (``dual_simplex`` of _dual_simplex.c, ~2 us per solve against ~100 us in
numpy); test/ipr_twins.py keeps the numpy pivots as its twin.
"""
from __future__ import annotations

import numpy as np

from ..kernel import SimplexStatus, dual_simplex_into
from .problem import LinearProgram
from .solution import LPSolution, LPStatus

MAX_PIVOTS = 80
BOX = 1e6


class WarmDualSimplex:
    """Persistent solver for a family of LPs that differ only in r.

    Args:
        G: (m, n) constraint matrix; q: (n,) objective to maximize.
    """

    def __init__(self, G: np.ndarray, q: np.ndarray):
        G = np.asarray(G, dtype=float)
        self.q = np.ascontiguousarray(q, dtype=float)
        m, n = G.shape
        self._m, self._n = m, n
        self.G = np.ascontiguousarray(np.vstack([G, np.eye(n), -np.eye(n)]))  # real rows first
        self._box_r = np.full(2 * n, BOX)
        self._row_scale = np.maximum(np.abs(self.G).max(axis=1), 1e-300)
        start = np.where(self.q >= 0, m + np.arange(n), m + n + np.arange(n)).astype(np.int64)
        self._start = (start, np.linalg.inv(self.G[start]))
        self._fallback: LinearProgram | None = None
        # optimal bases seen so far, keyed by a caller's hint (IPR: the direction a)
        self._hints: np.ndarray | None = None
        self._hinted: list[tuple[np.ndarray, np.ndarray]] = []
        self.fallbacks = 0
        self.pivots = 0

    def solve(self, r: np.ndarray, hint: np.ndarray | None = None) -> LPSolution:
        """maximize q . z s.t. G z <= r. Status OPTIMAL, INFEASIBLE, UNBOUNDED or ERROR.

        ``objective`` is the maximum q . z* (not its negative). ``hint``: a unit vector
        saying which earlier problem this one resembles (largest dot product wins); that
        problem's optimal basis is the warm start. The pivots run in C
        (``dual_simplex`` of _dual_simplex.c; its numpy twin is test/ipr_twins.py).
        """
        r = np.concatenate([np.asarray(r, dtype=float), self._box_r])
        basis, inverse = self._start
        if hint is not None and self._hinted:
            basis, inverse = self._hinted[int(np.argmax(self._hints[:len(self._hinted)] @ hint))]
        result = self._dual_simplex(r, basis, inverse)
        if result is None:
            return self._solve_with_highs(r[:self._m])
        solution, basis, inverse, on_box = result
        if on_box:
            return self._solve_with_highs(r[:self._m])
        if solution.status == LPStatus.OPTIMAL and hint is not None:
            count = len(self._hinted)
            if self._hints is None or count == self._hints.shape[0]:
                grown = np.empty((max(16, 2 * count), len(hint)))
                if count:
                    grown[:count] = self._hints[:count]
                self._hints = grown
            self._hints[count] = hint
            self._hinted.append((basis, inverse))
        return solution

    def _dual_simplex(self, r, basis, inverse):
        """Pivot from a dual feasible basis (in C); None when it gives up (use HiGHS).

        Returns (solution, final basis, its inverse, on_box): OPTIMAL or INFEASIBLE;
        on_box: a far-box row carries a positive multiplier (the LP may be unbounded).
        """
        basis, inverse = basis.copy(), inverse.copy()         # pivoted in place
        z = np.empty(self._n)
        # the solver's own C-contiguous float64 / int64 arrays: the C function checks
        # them again (shapes, finiteness, row indices)
        status, objective, pivots, on_box = dual_simplex_into(
            self.G, self.q, r, self._row_scale, self._m, basis, inverse, z, MAX_PIVOTS)
        self.pivots += pivots
        if status == SimplexStatus.GAVE_UP:
            return None
        if status == SimplexStatus.INFEASIBLE:
            return LPSolution(LPStatus.INFEASIBLE), basis, inverse, False
        return LPSolution(LPStatus.OPTIMAL, z, objective), basis, inverse, on_box

    def _solve_with_highs(self, r: np.ndarray) -> LPSolution:
        self.fallbacks += 1
        m, n = self._m, self._n
        if self._fallback is None:
            self._fallback = LinearProgram(-self.q, self.G[:m], np.full(m, -np.inf),
                                           np.zeros(m), np.full(n, -np.inf), np.full(n, np.inf))
        self._fallback.set_row_bounds(np.arange(m), np.full(m, -np.inf), r)
        solution = self._fallback.solve()
        if solution.status == LPStatus.OPTIMAL:
            return LPSolution(LPStatus.OPTIMAL, solution.x, -solution.objective)
        return solution

