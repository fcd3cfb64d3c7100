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
"""
from __future__ import annotations

import numpy as np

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
        self.q = np.asarray(q, dtype=float)
        m, n = G.shape
        self._m, self._n = m, n
        self.G = np.vstack([G, np.eye(n), -np.eye(n)])          # real rows first
        self._box_r = np.full(2 * n, BOX)
        self._row_scale = np.maximum(np.abs(self.G).max(axis=1), 1e-300)
        start = np.where(self.q >= 0, m + np.arange(n), m + n + np.arange(n))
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
        problem's optimal basis is the warm start.
        """
        r = np.concatenate([np.asarray(r, dtype=float), self._box_r])
        basis, inverse = self._start
        if hint is not None and self._hinted:
            basis, inverse = self._hinted[int(np.argmax(self._hints @ hint))]
        result = self._dual_simplex(r, basis, inverse)
        if result is None:
            return self._solve_with_highs(r[:self._m])
        solution, basis, inverse, on_box = result
        if on_box:
            return self._solve_with_highs(r[:self._m])
        if solution.status == LPStatus.OPTIMAL and hint is not None:
            hint = np.asarray(hint, dtype=float)[None, :]
            self._hints = hint if self._hints is None else np.vstack([self._hints, hint])
            self._hinted.append((basis, inverse))
        return solution

    def _dual_simplex(self, r, basis, inverse):
        """Pivot from a dual feasible basis; None when it gives up (use HiGHS)."""
        G = self.G
        basis = basis.copy()
        multipliers = inverse.T @ self.q
        tolerance = 1e-9 * max(1.0, float(np.abs(r[:self._m]).max(initial=0.0)))
        for _ in range(MAX_PIVOTS):
            z = inverse @ r[basis]
            slack = (r - G @ z) / self._row_scale
            entering = int(np.argmin(slack))
            if slack[entering] >= -tolerance:
                on_box = bool(np.any((basis >= self._m) & (multipliers > 1e-12)))
                return (LPSolution(LPStatus.OPTIMAL, z, float(self.q @ z)), basis, inverse,
                        on_box)
            alpha = inverse.T @ G[entering]
            candidates = np.flatnonzero(alpha > 1e-12)
            if candidates.size == 0:
                return LPSolution(LPStatus.INFEASIBLE), basis, inverse, False
            ratios = multipliers[candidates] / alpha[candidates]
            leaving = int(candidates[np.argmin(ratios)])
            if abs(alpha[leaving]) < 1e-9 * np.abs(alpha).max():
                return None                        # near-singular pivot
            step = float(ratios.min())
            multipliers = multipliers - step * alpha
            multipliers[leaving] = step
            # row `leaving` of G_B becomes G[entering]: Sherman-Morrison update
            column = inverse[:, leaving] / alpha[leaving]
            alpha[leaving] -= 1.0
            inverse = inverse - column[:, None] * alpha[None, :]
            basis[leaving] = entering
            self.pivots += 1
        return None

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

