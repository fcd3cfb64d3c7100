"""LP solver wrappers: one problem object, one solution object, one file per backend.

The equilibrium methods talk to :class:`LinearProgram` only. HiGHS is the default backend
(see benchmarks/README.md, "LP backend": a persistent HiGHS model re-solved with a warm
start after changing only bounds or costs is the fastest option measured here);
proxsuite is kept as the alternative for feasibility problems.
"""
from .problem import LinearProgram, LPSolution, LPStatus, solve_lp

__all__ = ["LinearProgram", "LPSolution", "LPStatus", "solve_lp"]
