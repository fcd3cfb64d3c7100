"""HiGHS backend (highspy): a persistent model, dual simplex, warm starts, no presolve."""
from __future__ import annotations

import os
import sys

import numpy as np
import highspy

from .solution import LPSolution, LPStatus

_INF = highspy.kHighsInf
_STATUS = {
    highspy.HighsModelStatus.kOptimal: LPStatus.OPTIMAL,
    highspy.HighsModelStatus.kInfeasible: LPStatus.INFEASIBLE,
    highspy.HighsModelStatus.kUnbounded: LPStatus.UNBOUNDED,
}


def _silence_banner() -> None:
    """HiGHS prints a copyright banner on stdout when the first instance is created; a
    node's or a demo's output should not start with it."""
    try:
        sys.stdout.flush()
        saved = os.dup(1)
    except (OSError, ValueError):
        highspy.Highs()
        return
    with open(os.devnull, "w") as devnull:
        os.dup2(devnull.fileno(), 1)
        try:
            highspy.Highs()
        finally:
            os.dup2(saved, 1)
            os.close(saved)


_silence_banner()


#: Option sets tried in turn when a solve ends without a definite status
#: (test/test_core_regressions.py: dual simplex "Unknown", primal simplex answers).
_RETRIES = ({}, {"simplex_strategy": 4}, {"simplex_scale_strategy": 0})


def _finite(values: np.ndarray) -> np.ndarray:
    return np.clip(values, -_INF, _INF)


class HighsModel:
    """Holds one highspy.Highs instance; small LPs, so presolve is off."""

    def __init__(self, cost, A, row_lower, row_upper, lower, upper):
        self._highs = highspy.Highs()
        # tight tolerances: a maximizer of LP (7) is a vertex of IP's inner polygon and
        # must not lie 1e-7 m outside the true region (the default tolerance)
        for option, value in (("output_flag", False), ("presolve", "off"),
                              ("threads", 1), ("simplex_iteration_limit", 100000),
                              ("primal_feasibility_tolerance", 1e-9),
                              ("dual_feasibility_tolerance", 1e-9)):
            self._highs.setOptionValue(option, value)
        lp = highspy.HighsLp()
        lp.num_col_, lp.num_row_ = A.shape[1], A.shape[0]
        lp.col_cost_ = cost
        lp.col_lower_, lp.col_upper_ = _finite(lower), _finite(upper)
        lp.row_lower_, lp.row_upper_ = _finite(row_lower), _finite(row_upper)
        columns = np.asfortranarray(A)
        nonzero = columns != 0
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_ = np.concatenate([[0], np.cumsum(nonzero.sum(axis=0))]).astype(np.int32)
        lp.a_matrix_.index_ = np.nonzero(nonzero.T)[1].astype(np.int32)
        lp.a_matrix_.value_ = A.T[nonzero.T]
        self._highs.passModel(lp)
        self._num_col = A.shape[1]

    def set_row_bounds(self, rows, row_lower, row_upper) -> None:
        rows = np.asarray(rows, dtype=np.int32)
        self._highs.changeRowsBounds(rows.size, rows, _finite(np.asarray(row_lower, float)),
                                     _finite(np.asarray(row_upper, float)))

    def set_coefficients(self, rows, column: int, values) -> None:
        """A[rows, column] = values (the rest of the column unchanged)."""
        for row, value in zip(rows, values):
            self._highs.changeCoeff(int(row), int(column), float(value))

    def set_tolerances(self, feasibility: float) -> None:
        for option in ("primal_feasibility_tolerance", "dual_feasibility_tolerance"):
            self._highs.setOptionValue(option, float(feasibility))

    def basic_columns(self) -> np.ndarray:
        """Indices of the columns basic in the last solve's basis (empty when none)."""
        basis = self._highs.getBasis()
        if not basis.valid:
            return np.zeros(0, dtype=np.intp)
        return np.flatnonzero([status == highspy.HighsBasisStatus.kBasic
                               for status in basis.col_status])

    def row_duals(self) -> np.ndarray:
        """The last solve's row duals lambda (cost - A^T lambda = the reduced costs)."""
        return np.array(self._highs.getSolution().row_dual)

    def set_cost(self, columns, cost) -> None:
        columns = np.asarray(columns, dtype=np.int32)
        self._highs.changeColsCost(columns.size, columns, np.asarray(cost, float))

    def solve(self) -> LPSolution:
        status = self._highs.run()
        model_status = self._highs.getModelStatus()
        for strategy in _RETRIES:
            if _STATUS.get(model_status) is not None and status != highspy.HighsStatus.kError:
                break
            # the dual simplex can end in "unknown" on degenerate problems (warm or cold):
            # retry from scratch, then with the primal simplex, then without scaling
            status, model_status = self._retry(strategy)
        if model_status == highspy.HighsModelStatus.kUnboundedOrInfeasible:
            return self._disambiguate()
        mapped = _STATUS.get(model_status)
        if mapped is None or status == highspy.HighsStatus.kError:
            return LPSolution(LPStatus.ERROR,
                              message=self._highs.modelStatusToString(model_status))
        if mapped is not LPStatus.OPTIMAL:
            return LPSolution(mapped)
        x = np.array(self._highs.getSolution().col_value)
        objective = float(self._highs.getInfo().objective_function_value)
        return LPSolution(LPStatus.OPTIMAL, x, objective)

    def _retry(self, options: dict):
        self._highs.clearSolver()
        saved = {option: self._highs.getOptionValue(option)[1] for option in options}
        for option, value in options.items():
            self._highs.setOptionValue(option, value)
        try:
            status = self._highs.run()
            return status, self._highs.getModelStatus()
        finally:
            for option, value in saved.items():
                self._highs.setOptionValue(option, value)

    def _disambiguate(self) -> LPSolution:
        """Feasible with a zero cost? Then the LP was unbounded, else infeasible."""
        lp = self._highs.getLp()
        cost = np.array(lp.col_cost_)
        columns = np.arange(self._num_col, dtype=np.int32)
        self._highs.changeColsCost(columns.size, columns, np.zeros(self._num_col))
        self._highs.run()
        feasible = self._highs.getModelStatus() == highspy.HighsModelStatus.kOptimal
        self._highs.changeColsCost(columns.size, columns, cost)
        return LPSolution(LPStatus.UNBOUNDED if feasible else LPStatus.INFEASIBLE)
