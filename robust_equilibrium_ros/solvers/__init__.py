"""LP solver wrappers: the result types, one problem interface, one file per backend.

    solution.py       LPStatus, LPSolution (a leaf)
    verdict.py        feasible: a feasibility LP's status -> True / False / EquilibriumError
    problem.py        LinearProgram (persistent, warm-started) and solve_lp (one shot)
    highs.py          the HiGHS backend (highspy)
    dual_simplex4.py  a dense dual simplex for IPR's 4-variable LP (9), HiGHS as backup

The equilibrium methods talk to :class:`LinearProgram` only. HiGHS is the only backend
(see benchmarks/README.md, "LP backend": a persistent HiGHS model re-solved with a warm
start after changing only bounds or costs is the fastest option measured here, and
proxsuite's proxqp gave wrong verdicts on LP (5) at its default tolerances).
"""
from .problem import LinearProgram, solve_lp
from .solution import LPSolution, LPStatus
from .verdict import feasible

__all__ = ["LinearProgram", "LPSolution", "LPStatus", "feasible", "solve_lp"]
