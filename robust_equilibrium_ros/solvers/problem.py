"""The LP problem and solution objects shared by every backend."""
from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np


class LPStatus(str, Enum):
    OPTIMAL = "optimal"
    INFEASIBLE = "infeasible"
    UNBOUNDED = "unbounded"
    ERROR = "error"      # solver failure, iteration limit, numerical trouble


@dataclass
class LPSolution:
    """Result of ``minimize cost @ x`` subject to the problem's constraints."""

    status: LPStatus
    x: np.ndarray | None = None
    objective: float = float("nan")
    message: str = ""


class LinearProgram:
    """minimize cost @ x  s.t.  row_lower <= A x <= row_upper, lower <= x <= upper.

    The model is kept between solves: change bounds or costs and re-solve, and the
    backend warm-starts from the previous basis.
    """

    def __init__(self, cost, A, row_lower, row_upper, lower=None, upper=None,
                 backend: str = "highs"):
        from . import highs

        if backend != "highs":
            raise ValueError(f"backend: only 'highs' supports persistent LPs, got {backend!r}")
        A = np.asarray(A, dtype=float)
        n = A.shape[1]
        lower = np.zeros(n) if lower is None else np.asarray(lower, dtype=float)
        upper = np.full(n, np.inf) if upper is None else np.asarray(upper, dtype=float)
        self._impl = highs.HighsModel(np.asarray(cost, dtype=float), A,
                                      np.asarray(row_lower, dtype=float),
                                      np.asarray(row_upper, dtype=float), lower, upper)
        self.solves = 0

    def set_row_bounds(self, rows, row_lower, row_upper) -> None:
        self._impl.set_row_bounds(rows, row_lower, row_upper)

    def set_cost(self, columns, cost) -> None:
        self._impl.set_cost(columns, cost)

    def solve(self) -> LPSolution:
        self.solves += 1
        return self._impl.solve()


def solve_lp(cost, A_ub=None, b_ub=None, A_eq=None, b_eq=None, lower=None, upper=None,
             backend: str = "highs") -> LPSolution:
    """One-shot LP: minimize cost @ x s.t. A_ub x <= b_ub, A_eq x = b_eq, bounds."""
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
    if backend == "proxsuite":
        from . import proxsuite_backend
        return proxsuite_backend.solve(cost, A_ub, b_ub, A_eq, b_eq, lower, upper)
    A = np.vstack(blocks) if blocks else np.zeros((0, n))
    row_lower = np.concatenate(lo) if lo else np.zeros(0)
    row_upper = np.concatenate(hi) if hi else np.zeros(0)
    return LinearProgram(cost, A, row_lower, row_upper, lower, upper).solve()
