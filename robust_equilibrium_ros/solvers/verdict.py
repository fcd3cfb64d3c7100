"""The verdict of a feasibility LP from its solve's status, written once.

A feasibility LP (zero cost, e.g. the paper's LP (5): V beta = rhs, beta >= 0) ends
OPTIMAL when its constraints have a solution and INFEASIBLE when they have none; any
other end (ERROR: iteration limit, numerical trouble; UNBOUNDED cannot happen with a zero
cost) is a solver failure and never a verdict: EquilibriumError, so that a model refuses
to answer rather than report a CoM unbalanced (test_core_hardening).
"""
from __future__ import annotations

from ..errors import EquilibriumError
from .solution import LPSolution, LPStatus


def feasible(solution: LPSolution, what: str) -> bool:
    """True for OPTIMAL, False for INFEASIBLE; EquilibriumError
    ``"{what} failed ({status}: {backend's message})"`` otherwise."""
    if solution.status == LPStatus.OPTIMAL:
        return True
    if solution.status == LPStatus.INFEASIBLE:
        return False
    raise EquilibriumError(f"{what} failed ({solution.status.value}: {solution.message})")
