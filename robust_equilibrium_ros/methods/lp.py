"""LP: the feasibility linear program (5), one LP per CoM, no preparation.

Contact forces are written in span form f = V_f beta, beta >= 0 (Section II-E), so (5)
becomes: find beta >= 0 with V_w beta = D_xy c_xy + d, where d already holds the robust
shift d - A l (Section V-C). Rows are divided by the weight m|g| and the unknowns are
beta / (m|g|), so that both the rows and the forces are O(1) and the solver's tolerances
are relative to the load, whatever the mass (beta in newtons made HiGHS call a 1e7 kg
robot on a flat square unbalanced).
"""
from __future__ import annotations

import numpy as np

from ..solvers import LinearProgram, feasible
from ..wrench import WrenchModel, newton_euler_wrench
from .base import NO_MARGIN, CheckResult, EquilibriumModel


class FeasibilityLP:
    """LP (5) for one stance, kept as a persistent HiGHS model; a CoM changes only the
    right-hand side, so each solve warm-starts from the previous basis."""

    def __init__(self, wrench: WrenchModel):
        weight = wrench.weight
        generators = wrench.wrench_generators            # unknowns beta / weight
        self._D = wrench.D_xy / weight
        self._d = wrench.d / weight
        self._lp = LinearProgram(np.zeros(generators.shape[1]), generators, self._d, self._d)
        self._rows = np.arange(6)

    def feasible(self, com_xy: np.ndarray) -> bool:
        """True iff (5) has a solution at ``com_xy`` (2,) [m]; EquilibriumError on failure."""
        return self.feasible_wrench(self._D @ com_xy + self._d)

    def feasible_wrench(self, rhs: np.ndarray) -> bool:
        """True iff V_w beta' = rhs (6,) [per unit weight] has a solution beta' >= 0:
        (5) for any right-hand side, e.g. the Newton-Euler wrench of a CoM acceleration
        (dynamic.py) divided by m|g|."""
        self._lp.set_row_bounds(self._rows, rhs, rhs)
        return feasible(self._lp.solve(), "feasibility LP (5)")


class LPModel(EquilibriumModel):
    """Solves (5) for every CoM of every query; keeps no region (margin is NaN)."""

    name = "lp"
    margin_kind = NO_MARGIN
    has_region = False
    answers_accelerations = True

    def _build(self) -> None:
        self._lp = FeasibilityLP(self.wrench)

    def _check_xy(self, xy: np.ndarray) -> CheckResult:
        verdict = np.fromiter((self._lp.feasible(c) for c in xy), dtype=bool, count=xy.shape[0])
        self.stats.lps += xy.shape[0]
        return CheckResult(verdict, np.full(xy.shape[0], np.nan))

    def _check_dynamic(self, xy, keys) -> CheckResult:
        """LP (5) with the Newton-Euler wrench of each pair (dynamic.py):
        V_w beta' = ((F, (c - o) x F) - A l) / (m|g|), beta' >= 0, F = m (a - g)."""
        wrench = self.dynamic_wrench
        coms = np.column_stack([xy, keys[:, 3]])
        rhs = newton_euler_wrench(coms, keys[:, :3], wrench.mass, wrench.gravity, wrench.origin)
        rhs = (rhs + wrench.robust) / wrench.weight
        verdict = np.fromiter((self._lp.feasible_wrench(row) for row in rhs), dtype=bool,
                              count=xy.shape[0])
        self.stats.lps += xy.shape[0]
        return CheckResult(verdict, np.full(xy.shape[0], np.nan))

    def support_polygon(self, acceleration=None, height=None):
        raise NotImplementedError("lp keeps no region; use pp, ipr or qf for a polygon")
