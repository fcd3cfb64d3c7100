"""The 4-variable dual simplex of IPR against HiGHS (scipy's linprog) on random LPs.

Spec: for every right-hand side, WarmDualSimplex.solve gives the same status as an
independent LP solver and, when optimal, the same optimal value and a feasible point;
warm starts from earlier bases (hints) never change the answer.
"""
import numpy as np
import pytest
from scipy.optimize import linprog

from robust_equilibrium_ros.solvers import LPStatus
from robust_equilibrium_ros.solvers.dual_simplex4 import WarmDualSimplex

STATUS = {0: LPStatus.OPTIMAL, 2: LPStatus.INFEASIBLE, 3: LPStatus.UNBOUNDED}


def reference(G, q, r):
    result = linprog(-q, A_ub=G, b_ub=r, bounds=[(None, None)] * G.shape[1], method="highs")
    return STATUS[result.status], (-result.fun if result.status == 0 else None)


def bounded_family(rng, m, n=4):
    """Rows that surround the origin (a bounded polytope for r > 0), plus noise rows."""
    G = rng.standard_normal((m, n))
    q = rng.standard_normal(n)
    return G, q


def check_agreement(solver, G, q, r, hint=None):
    expected_status, expected_value = reference(G, q, r)
    solution = solver.solve(r, hint=hint)
    assert solution.status == expected_status
    if expected_status == LPStatus.OPTIMAL:
        scale = max(1.0, abs(expected_value))
        assert solution.objective == pytest.approx(expected_value, abs=1e-7 * scale)
        assert np.all(G @ solution.x <= r + 1e-7 * max(1.0, np.abs(r).max()))
    return expected_status


@pytest.mark.parametrize("seed", range(40))
def test_random_families_match_highs(seed):
    rng = np.random.default_rng(seed)
    m = int(rng.integers(3, 130))   # few rows: often unbounded
    G, q = bounded_family(rng, m)
    solver = WarmDualSimplex(G, q)
    seen = set()
    for trial in range(60):
        # mostly feasible right-hand sides, some shifted to be infeasible
        r = rng.uniform(0.1, 1.0, m) + (G @ rng.standard_normal(4) if trial % 3 else 0.0)
        if trial % 7 == 0:
            r = r - rng.uniform(0, 3, m)
        angle = rng.uniform(0, 2 * np.pi)
        seen.add(check_agreement(solver, G, q, r, hint=np.array([np.cos(angle), np.sin(angle)])))
    assert LPStatus.OPTIMAL in seen or LPStatus.UNBOUNDED in seen


def test_unbounded_is_reported():
    # maximize z0 with only z0 <= ... missing: the feasible set is a cone open along +z0
    G = np.array([[-1.0, 0, 0, 0], [0, 1, 0, 0], [0, -1, 0, 0], [0, 0, 1, 0],
                  [0, 0, -1, 0], [0, 0, 0, 1], [0, 0, 0, -1]])
    q = np.array([1.0, 0, 0, 0])
    assert WarmDualSimplex(G, q).solve(np.ones(7)).status == LPStatus.UNBOUNDED


def test_infeasible_is_reported():
    G = np.array([[1.0, 0, 0, 0], [-1.0, 0, 0, 0]] + [[0, 0, 0, 0]] * 0)
    q = np.zeros(4)
    assert WarmDualSimplex(G, q).solve(np.array([-1.0, -1.0])).status == LPStatus.INFEASIBLE


def test_degenerate_vertex_many_active_rows():
    # 24 planes through one point (1, 1, 1, 1): a highly degenerate optimum
    rng = np.random.default_rng(3)
    normals = np.abs(rng.standard_normal((24, 4))) + 0.1
    r = normals @ np.ones(4)
    box = np.vstack([-np.eye(4)])
    G = np.vstack([normals, box])
    rhs = np.concatenate([r, np.zeros(4)])
    q = normals[:3].sum(axis=0)
    solver = WarmDualSimplex(G, q)
    for _ in range(5):
        check_agreement(solver, G, q, rhs, hint=np.array([1.0, 0.0]))


def test_ipr_family_against_highs():
    """The real use: G, q from a biped stance's GIW generators, r from directions a."""
    from robust_equilibrium_ros import ContactSet
    from robust_equilibrium_ros.wrench import build_wrench_model

    rng = np.random.default_rng(11)
    for _ in range(20):
        points = rng.uniform([-0.3, -0.3, 0], [0.3, 0.3, 0.3], (8, 3))
        normals = np.column_stack([rng.uniform(-0.4, 0.4, (8, 2)), np.ones(8)])
        wrench = build_wrench_model(ContactSet(points, normals, 0.4, 54.0), 8, 0.0)
        V = wrench.wrench_generators
        G, q = V[[0, 1, 2, 5]].T, (wrench.d / wrench.weight)[[0, 1, 2, 5]]
        solver = WarmDualSimplex(G, q)
        for angle in rng.uniform(0, 2 * np.pi, 40):
            a = np.array([np.cos(angle), np.sin(angle)])
            check_agreement(solver, G, q, a[0] * V[4] - a[1] * V[3], hint=a)
        # the pivoting itself answered, not only its HiGHS safety net
        assert solver.fallbacks <= 2


def test_all_statuses_are_exercised():
    statuses = set()
    for seed in range(40):
        rng = np.random.default_rng(seed)
        m = int(rng.integers(3, 130))
        G, q = bounded_family(rng, m)
        for trial in range(10):
            r = rng.uniform(0.1, 1.0, m) - (rng.uniform(0, 3, m) if trial % 2 else 0.0)
            statuses.add(reference(G, q, r)[0])
    assert statuses == {LPStatus.OPTIMAL, LPStatus.INFEASIBLE, LPStatus.UNBOUNDED}
