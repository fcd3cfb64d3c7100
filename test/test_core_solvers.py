"""The LP wrappers (solvers/): result types in a leaf module, no import cycle between the
interface and its backend, and the one-shot solve_lp's three outcomes."""
import ast
from pathlib import Path

import numpy as np
import pytest

from robust_equilibrium_ros import EquilibriumError
from robust_equilibrium_ros.solvers import LPSolution, LPStatus, feasible, solve_lp

SOLVERS = Path(__file__).resolve().parents[1] / "robust_equilibrium_ros" / "solvers"


def package_imports(module: str) -> set[str]:
    """The sibling modules that solvers/<module>.py imports (relative imports)."""
    tree = ast.parse((SOLVERS / f"{module}.py").read_text())
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            found.add(node.module or "")
    return found


def test_result_types_are_a_leaf_and_the_backend_does_not_import_the_interface():
    assert package_imports("solution") == set()
    assert package_imports("highs") == {"solution"}
    assert "problem" not in package_imports("highs")


def test_solve_lp_optimal_infeasible_unbounded():
    # minimize x + y s.t. x + y >= 1, x, y >= 0
    solution = solve_lp([1.0, 1.0], A_ub=[[-1.0, -1.0]], b_ub=[-1.0])
    assert solution.status == LPStatus.OPTIMAL and solution.objective == pytest.approx(1.0)
    assert solution.x.sum() == pytest.approx(1.0)
    assert solve_lp([1.0], A_eq=[[1.0]], b_eq=[-1.0]).status == LPStatus.INFEASIBLE
    assert solve_lp([-1.0], A_ub=[[-1.0]], b_ub=[0.0]).status == LPStatus.UNBOUNDED


def test_free_variables_and_equalities():
    # minimize x s.t. x - y = -2, y in [0, 1], x free: x = -2
    solution = solve_lp([1.0, 0.0], A_eq=[[1.0, -1.0]], b_eq=[-2.0],
                        lower=[-np.inf, 0.0], upper=[np.inf, 1.0])
    assert solution.status == LPStatus.OPTIMAL and solution.x[0] == pytest.approx(-2.0)


def test_a_feasibility_lp_verdict_is_its_status_and_a_failure_is_never_a_verdict():
    """feasible(): x + y = 1, x, y >= 0 has solutions (True); x + y = -1 has none (False);
    an ERROR (or an UNBOUNDED, impossible at zero cost) raises EquilibriumError naming
    the LP and carrying the backend's words."""
    assert feasible(solve_lp([0.0, 0.0], A_eq=[[1.0, 1.0]], b_eq=[1.0]), "LP (5)") is True
    assert feasible(solve_lp([0.0, 0.0], A_eq=[[1.0, 1.0]], b_eq=[-1.0]), "LP (5)") is False
    for status in (LPStatus.ERROR, LPStatus.UNBOUNDED):
        with pytest.raises(EquilibriumError, match=r"robust LP \(5\) failed .*iteration"):
            feasible(LPSolution(status, message="iteration limit"), "robust LP (5)")
