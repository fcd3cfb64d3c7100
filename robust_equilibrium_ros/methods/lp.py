"""LP: the feasibility linear program (5), one LP per CoM, no preparation.

Contact forces are written in span form f = V_f beta, beta >= 0 (Section II-E), so (5)
becomes: find beta >= 0 with V_w beta = D_xy c_xy + d, where d already holds the robust
shift d - A l (Section V-C). Rows are divided by the weight m|g| so that the solver's
tolerances are relative to the load.
"""
from __future__ import annotations

import numpy as np

from ..solvers import LinearProgram, LPStatus
from .base import CheckResult, EquilibriumError, EquilibriumModel


class LPModel(EquilibriumModel):
    """One persistent HiGHS model per stance; each CoM changes only the right-hand side."""

    name = "lp"

    def _build(self) -> None:
        weight = self.wrench.weight
        self._V = self.wrench.wrench_generators / weight
        self._D = self.wrench.D_xy / weight
        self._d = self.wrench.d / weight
        self._lp = self._new_program()
        self._rows = np.arange(6)

    def _new_program(self) -> LinearProgram:
        rhs = self._d
        return LinearProgram(np.zeros(self._V.shape[1]), self._V, rhs, rhs)

    def _solve(self, row):
        self._lp.set_row_bounds(self._rows, row, row)
        solution = self._lp.solve()
        self.stats["lps"] += 1
        if solution.status in (LPStatus.OPTIMAL, LPStatus.INFEASIBLE):
            return solution
        # A warm start from an earlier CoM's basis can leave HiGHS in an "Unknown" model
        # status on an ordinary (infeasible) instance; a cold model answers it. Retry once.
        self._lp = self._new_program()
        self._lp.set_row_bounds(self._rows, row, row)
        solution = self._lp.solve()
        self.stats["lps"] += 1
        return solution

    def _check_xy(self, xy: np.ndarray) -> CheckResult:
        rhs = xy @ self._D.T + self._d
        verdict = np.zeros(xy.shape[0], dtype=bool)
        for index, row in enumerate(rhs):
            solution = self._solve(row)
            if solution.status == LPStatus.OPTIMAL:
                verdict[index] = True
            elif solution.status != LPStatus.INFEASIBLE:
                raise EquilibriumError(f"lp: solver failed ({solution.status.value}: "
                                       f"{solution.message})")
        return CheckResult(verdict, np.full(xy.shape[0], np.nan))

    def support_polygon(self):
        raise NotImplementedError("lp keeps no region; use pp, ipr or qf for a polygon")
