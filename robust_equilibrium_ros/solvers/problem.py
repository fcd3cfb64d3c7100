"""The LP interface the equilibrium methods use: a persistent :class:`LinearProgram` and
the one-shot :func:`solve_lp`.

Imports go one way: this module -> highs.py (the backend) -> solution.py (the result
types, a leaf); no backend imports this module.
"""
from __future__ import annotations

import numpy as np

from .highs import HighsModel
from .solution import LPSolution

# HiGHS is the one LP backend. proxsuite is no LP verdict solver: its dense proxqp with
# H = 0 gave 3-5 % wrong verdicts on LP (5) at its default tolerances and its warm start
# crashed after an infeasible solve (benchmarks/README.md, "LP backend").


class LinearProgram:
    """minimize cost @ x  s.t.  row_lower <= A x <= row_upper, lower <= x <= upper.

    The model is kept between solves: change bounds or costs and re-solve, and the
    backend warm-starts from the previous basis. ``lower`` defaults to 0 and ``upper``
    to +inf; infinite row or column bounds mean "no bound".
    """

    def __init__(self, cost, A, row_lower, row_upper, lower=None, upper=None):
        A = np.asarray(A, dtype=float)
        n = A.shape[1]
        lower = np.zeros(n) if lower is None else np.asarray(lower, dtype=float)
        upper = np.full(n, np.inf) if upper is None else np.asarray(upper, dtype=float)
        self._impl = HighsModel(np.asarray(cost, dtype=float), A,
                                np.asarray(row_lower, dtype=float),
                                np.asarray(row_upper, dtype=float), lower, upper)
        self.solves = 0

    def set_row_bounds(self, rows, row_lower, row_upper) -> None:
        self._impl.set_row_bounds(rows, row_lower, row_upper)

    def set_cost(self, columns, cost) -> None:
        self._impl.set_cost(columns, cost)

    def set_coefficients(self, rows, column: int, values) -> None:
        """Change A[rows, column]; the model stays warm for the next solve."""
        self._impl.set_coefficients(rows, column, values)

    def basic_columns(self) -> np.ndarray:
        """The columns of the last solve's optimal basis (a warm start for other solvers)."""
        return self._impl.basic_columns()

    def row_duals(self) -> np.ndarray:
        """The last solve's row duals lambda: cost - A^T lambda are the reduced costs."""
        return self._impl.row_duals()

    def set_tolerances(self, feasibility: float) -> None:
        """Primal and dual feasibility tolerances (default 1e-9, HiGHS's floor 1e-10)."""
        self._impl.set_tolerances(feasibility)

    def solve(self) -> LPSolution:
        self.solves += 1
        return self._impl.solve()


def solve_lp(cost, A_ub=None, b_ub=None, A_eq=None, b_eq=None, lower=None,
             upper=None) -> LPSolution:
    """One-shot LP: minimize cost @ x s.t. A_ub x <= b_ub, A_eq x = b_eq, bounds.

    The rows are stacked into :class:`LinearProgram`'s two-sided form, inequalities
    first: A_ub x in [-inf, b_ub], A_eq x in [b_eq, b_eq].
    """
    cost = np.asarray(cost, dtype=float)
    n = cost.shape[0]
    blocks, lo, hi = [], [], []
    if A_ub is not None:
        blocks.append(np.asarray(A_ub, dtype=float).reshape(-1, n))
        hi.append(np.asarray(b_ub, dtype=float))
        lo.append(np.full(hi[-1].shape, -np.inf))
    if A_eq is not None:
        blocks.append(np.asarray(A_eq, dtype=float).reshape(-1, n))
        lo.append(np.asarray(b_eq, dtype=float))
        hi.append(lo[-1])
    A = np.vstack(blocks) if blocks else np.zeros((0, n))
    row_lower = np.concatenate(lo) if lo else np.zeros(0)
    row_upper = np.concatenate(hi) if hi else np.zeros(0)
    return LinearProgram(cost, A, row_lower, row_upper, lower, upper).solve()
