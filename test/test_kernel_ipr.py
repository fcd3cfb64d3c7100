"""_ipr_kernel.c (IPR's LP (9) and bookkeeping in C) against its numpy twins.

Spec: each C function gives what its numpy twin in test/ipr_twins.py gives (the code that
methods/incremental.py, methods/ipr.py and solvers/dual_simplex4.py ran before) on the
inputs the models produce and on random ones: same statuses, cases, bases, pivots and
kinds, the same numbers up to rounding. Hostile inputs (shapes, dtypes, NaN, inf, huge
values, row indices out of range, too small output arrays) raise ValueError naming the
argument, never crash.
"""
from __future__ import annotations

import numpy as np
import pytest

import ipr_twins as twin
from robust_equilibrium_ros import _kernel, build_model, kernel
from robust_equilibrium_ros.examples import random_coms, random_stance
from robust_equilibrium_ros.methods.ipr import _FREE
from robust_equilibrium_ros.solvers import LPStatus
from robust_equilibrium_ros.solvers.dual_simplex4 import BOX, WarmDualSimplex


def _lp9_family(rng, contacts=4, generators=8):
    """G, q of one stance's LP (9) in the dense form of ipr.py, and V_3, V_4."""
    stance = random_stance(rng, contacts)
    model = build_model(stance, "ipr", generators)
    V = model.wrench.wrench_generators
    d = model.wrench.d / model.wrench.weight
    return V[_FREE].T, d[_FREE], V[[3, 4]]


def _assert_same_lp_answer(got, want, G, r):
    """Same status and optimum; the pivot path may differ where rounding breaks a tie
    between equally violated rows (the C sums in another order than numpy's BLAS)."""
    assert int(got[0]) == want[0]
    if want[0] == twin.OPTIMAL:
        scale = max(1.0, abs(want[2]))
        assert got[2] == pytest.approx(want[2], rel=1e-9, abs=1e-9 * scale)
        assert got[6] == want[6]
        assert np.all(G @ got[1] <= r + 1e-8 * max(1.0, np.abs(r).max()))
    return bool(np.array_equal(got[3], want[3]) and got[5] == want[5])


@pytest.mark.parametrize("seed", range(12))
def test_dual_simplex_matches_its_twin_on_lp9(seed):
    rng = np.random.default_rng(seed)
    G, q, torque = _lp9_family(rng, contacts=2 + seed % 3, generators=(4, 8)[seed % 2])
    solver = WarmDualSimplex(G, q)
    m = G.shape[0]
    starts = [solver._start]
    same_path = 0
    for _ in range(30):
        angle = rng.uniform(0, 2 * np.pi)
        ax, ay = np.cos(angle), np.sin(angle)
        r = np.concatenate([ax * torque[1] - ay * torque[0], np.full(2 * G.shape[1], BOX)])
        basis, inverse = starts[rng.integers(len(starts))]
        got = kernel.dual_simplex(solver.G, solver.q, r, solver._row_scale, m, basis,
                                  inverse, 80)
        want = twin.dual_simplex(solver.G, solver.q, r, solver._row_scale, m, basis,
                                 inverse, 80)
        same_path += _assert_same_lp_answer(got, want, solver.G, r)
        if want[0] == twin.OPTIMAL:
            starts.append((got[3], got[4]))
    assert same_path >= 20          # most pivot paths are the very same


@pytest.mark.parametrize("seed", range(20))
def test_dual_simplex_matches_its_twin_on_random_lps(seed):
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(1, 6))
    G = rng.standard_normal((int(rng.integers(n, 30)), n))
    q = rng.standard_normal(n)
    solver = WarmDualSimplex(G, q)
    for _ in range(10):
        r = np.concatenate([rng.standard_normal(G.shape[0]) + rng.uniform(-1, 2),
                            np.full(2 * n, BOX)])
        basis, inverse = solver._start
        got = kernel.dual_simplex(solver.G, solver.q, r, solver._row_scale, G.shape[0],
                                  basis, inverse, 80)
        want = twin.dual_simplex(solver.G, solver.q, r, solver._row_scale, G.shape[0],
                                 basis, inverse, 80)
        if want[0] != twin.GAVE_UP and got[0] != twin.GAVE_UP:
            _assert_same_lp_answer(got, want, solver.G, r)


def _model_outer_sequences(seed):
    """(vertices, kinds) of Y_out and the half-planes an IPR model added, in order."""
    rng = np.random.default_rng(seed)
    stance = random_stance(rng, 1 + seed % 4)
    model = build_model(stance, "ipr", (4, 8)[seed % 2], emax=(0.0, 2.0)[seed % 3 == 0])
    added = []
    outer_add = model.outer.add

    def recording(normal, offset, kind):
        added.append((model.outer.vertices.copy(), model.outer.kinds.copy(),
                      np.array(normal, dtype=float), float(offset), int(kind)))
        outer_add(normal, offset, kind)

    model.outer.add = recording
    model.check(random_coms(rng, stance, 60))
    model.converge(1e-4, max_lps=60)
    added.append((model.outer.vertices.copy(), model.outer.kinds.copy(), None, None, None))
    return model, added


@pytest.mark.parametrize("seed", range(16))
def test_clip_and_chords_match_their_twins_along_a_model_run(seed):
    model, added = _model_outer_sequences(seed)
    tolerance = model.outer.tolerance
    scale = model._scale
    for vertices, kinds, normal, offset, kind in added:
        got = kernel.chord_region(vertices, kinds, 1e-7 * scale, 1e-9 * scale)
        want = twin.chord_region(vertices, kinds, 1e-7 * scale, 1e-9 * scale)
        np.testing.assert_allclose(got[0], want[0], rtol=0, atol=1e-13)
        np.testing.assert_allclose(got[1], want[1], rtol=0, atol=1e-12 * scale)
        assert (got[2] is None) == (want[2] is None)
        if want[2] is not None:
            np.testing.assert_allclose(got[2], want[2], rtol=1e-9, atol=1e-9 * scale)
        if normal is None:
            continue
        got = kernel.clip_outer(vertices, kinds, normal, offset, kind, tolerance)
        want = twin.clip_outer(vertices, kinds, normal, offset, kind, tolerance)
        assert int(got[2]) == want[2]
        np.testing.assert_array_equal(got[1], want[1])
        np.testing.assert_allclose(got[0], want[0], rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("seed", range(30))
def test_clip_matches_its_twin_on_random_polygons(seed):
    """Random cuts of a square, with lines through vertices and along edges."""
    rng = np.random.default_rng(200 + seed)
    vertices = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    kinds = np.full(4, 2, dtype=np.int64)
    for _ in range(25):
        angle = rng.uniform(0, 2 * np.pi)
        normal = np.array([np.cos(angle), np.sin(angle)])
        values = vertices @ normal
        pick = rng.integers(4)
        if pick == 0:       # through the farthest vertex
            offset = float(values.max())
        elif pick == 1 and vertices.shape[0] > 1:    # along an edge
            i = int(rng.integers(vertices.shape[0]))
            edge = vertices[(i + 1) % vertices.shape[0]] - vertices[i]
            if np.hypot(*edge) > 0:
                normal = np.array([edge[1], -edge[0]]) / np.hypot(*edge)
            offset = float(normal @ vertices[i])
        elif pick == 2 and rng.uniform() < 0.1:      # beyond everything (noise case)
            offset = float(values.min()) - 1.0
        else:
            offset = float(rng.uniform(values.min(), values.max()))
        kind = int(rng.integers(3))
        got = kernel.clip_outer(vertices, kinds, normal, offset, kind, 1e-12)
        want = twin.clip_outer(vertices, kinds, normal, offset, kind, 1e-12)
        assert int(got[2]) == want[2]
        np.testing.assert_array_equal(got[1], want[1])
        np.testing.assert_allclose(got[0], want[0], rtol=0, atol=1e-12)
        vertices, kinds = got[0], got[1]


@pytest.mark.parametrize("seed", range(30))
def test_chords_match_their_twin_with_coincident_vertices_and_kinds(seed):
    rng = np.random.default_rng(300 + seed)
    count = int(rng.integers(3, 14))
    angles = np.sort(rng.uniform(0, 2 * np.pi, count))
    vertices = np.column_stack([np.cos(angles), np.sin(angles)])
    repeat = rng.uniform(size=count) < 0.3                    # coincident vertices
    vertices = np.repeat(vertices, np.where(repeat, 2, 1), axis=0)
    noisy = rng.uniform(size=vertices.shape) < 0.2         # nearly coincident ones
    vertices = vertices + np.where(noisy, rng.normal(scale=1e-8, size=vertices.shape), 0.0)
    kinds = rng.choice([0, 0, 0, 1, 2], size=vertices.shape[0]).astype(np.int64)
    if rng.uniform() < 0.5:
        kinds[kinds == 2] = 0
    got = kernel.chord_region(vertices, kinds, 1e-7, 1e-9)
    want = twin.chord_region(vertices, kinds, 1e-7, 1e-9)
    np.testing.assert_allclose(got[0], want[0], rtol=0, atol=1e-13)
    np.testing.assert_allclose(got[1], want[1], rtol=0, atol=1e-13)
    assert (got[2] is None) == (want[2] is None)
    if want[2] is not None:
        np.testing.assert_allclose(got[2], want[2], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("seed", range(10))
def test_beyond_bounds_and_settle_match_their_twins(seed):
    rng = np.random.default_rng(400 + seed)
    k, n = int(rng.integers(0, 12)), int(rng.integers(0, 50))
    angles = rng.uniform(0, 2 * np.pi, k)
    normals = np.column_stack([np.cos(angles), np.sin(angles)])
    offsets = rng.uniform(0.2, 1.0, k)
    points = rng.uniform(-1.5, 1.5, (n, 2))
    np.testing.assert_array_equal(kernel.beyond_bounds(normals, offsets, points, 1e-9),
                                  twin.beyond_bounds(normals, offsets, points, 1e-9))
    distance = rng.uniform(-0.5, 0.5, n)
    distance[rng.uniform(size=n) < 0.2] = -np.inf          # Y_in empty
    distance[rng.uniform(size=n) < 0.1] = -1e-12            # on the boundary
    equilibrium, margin, undecided = (np.empty(n, dtype=bool), np.empty(n),
                                      np.empty(n, dtype=bool))
    count = _kernel.settle(distance, normals, offsets, points, 1e-9, equilibrium, margin,
                           undecided)
    want = twin.settle(distance, normals, offsets, points, 1e-9)
    np.testing.assert_array_equal(equilibrium, want[0])
    np.testing.assert_array_equal(margin, want[1])
    np.testing.assert_array_equal(undecided, want[2])
    assert count == int(want[2].sum())
    # the converting wrapper (lists in, new arrays out) and the in-place one agree
    wrapped = kernel.settle(distance.tolist(), normals.tolist(), offsets.tolist(),
                            points.tolist(), 1e-9)
    for got, expected in zip(wrapped, want):
        np.testing.assert_array_equal(got, expected)
    again = np.empty(n, dtype=bool), np.empty(n), np.empty(n, dtype=bool)
    assert kernel.settle_into(distance, normals, offsets, points, 1e-9, *again) == count
    for got, expected in zip(again, want):
        np.testing.assert_array_equal(got, expected)


# ---------------------------------------------------------------- hostile inputs
def _simplex_arguments():
    G = np.vstack([np.eye(4), -np.eye(4)])
    return [G, np.ones(4), np.ones(8), np.ones(8), 8, np.arange(4, dtype=np.int64),
            np.eye(4), np.empty(4), 80]


@pytest.mark.parametrize("index, bad", [
    (0, np.ones((8, 0))), (0, np.ones((8, 17))), (0, np.ones(8)), (0, np.ones((3, 4))),
    (0, np.ones((8, 4), dtype=np.float32)), (0, np.asfortranarray(np.ones((8, 4)))),
    (1, np.ones(3)), (1, np.array([1, np.nan, 1, 1])), (2, np.ones(7)),
    (2, np.array([1, 1, 1, 1, 1, 1, 1, np.inf])), (3, np.zeros(8)), (3, -np.ones(8)),
    (4, 9), (4, -1), (5, np.array([0, 1, 2, 8])), (5, np.array([0, 1, 2, -1])),
    (5, np.arange(4, dtype=np.int32)), (5, np.arange(3)), (6, np.ones((4, 3))),
    (6, np.full((4, 4), np.nan)), (7, np.empty(3)), (7, "abcd"), (8, -1), (8, 10 ** 7),
    (5, np.arange(4, dtype=np.int64)[None, :]), (5, np.arange(8, dtype=np.int64)[::2]),
])
def test_dual_simplex_refuses_bad_arguments(index, bad):
    arguments = _simplex_arguments()
    arguments[index] = bad
    with pytest.raises((ValueError, TypeError)):
        _kernel.dual_simplex(*arguments)


def test_dual_simplex_read_only_outputs_are_refused():
    arguments = _simplex_arguments()
    inverse = np.eye(4)
    inverse.flags.writeable = False
    arguments[6] = inverse
    with pytest.raises(ValueError, match="inverse"):
        _kernel.dual_simplex(*arguments)


@pytest.mark.parametrize("seed", range(20))
def test_dual_simplex_on_hostile_values_never_crashes(seed):
    """Huge, tiny and degenerate rows: a status, never a crash or a non-finite optimum."""
    rng = np.random.default_rng(500 + seed)
    n = int(rng.integers(1, 5))
    G = rng.standard_normal((int(rng.integers(n, 12)), n)) * 10.0 ** rng.integers(-150, 150)
    G[rng.uniform(size=G.shape) < 0.3] = 0.0
    q = rng.standard_normal(n) * 10.0 ** rng.integers(-100, 100)
    solver = WarmDualSimplex(G, q)
    r = np.concatenate([rng.standard_normal(G.shape[0]) * 1e300, np.full(2 * n, BOX)])
    result = kernel.dual_simplex(solver.G, solver.q, r, solver._row_scale, G.shape[0],
                                 *solver._start, 80)
    assert result[0] in tuple(kernel.SimplexStatus)
    if result[0] == kernel.SimplexStatus.OPTIMAL:
        assert np.isfinite(result[2]) and np.isfinite(result[1]).all()
    # the solver takes the kernel's answer where it decided (the same start, the same
    # pivots), and HiGHS's where it gave up or a box row is tight (HiGHS may then answer
    # ERROR: it refuses coefficients beyond 1e20)
    m = G.shape[0]
    solution = solver.solve(r[:m])
    status, z, _, _, _, _, on_box = result
    if status == kernel.SimplexStatus.INFEASIBLE:
        assert solution.status is LPStatus.INFEASIBLE
    elif status == kernel.SimplexStatus.OPTIMAL and not on_box:
        assert solution.status is LPStatus.OPTIMAL
        np.testing.assert_array_equal(solution.x, z)
    if solution.status is LPStatus.OPTIMAL:
        # an optimum is a point of G x <= r (to the kernel's scaled feasibility
        # tolerance) whose objective is q . x
        assert np.isfinite(solution.objective) and np.isfinite(solution.x).all()
        slack = (r[:m] - G @ solution.x) / solver._row_scale[:m]
        assert slack.min() >= -1e-8 * max(1.0, np.abs(r[:m]).max())
        assert solution.objective == pytest.approx(float(q @ solution.x), rel=1e-9)


def _clip_arguments():
    vertices = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    return [vertices, np.full(4, 2, dtype=np.int64), 1.0, 0.0, 0.5, 0, 1e-12,
            np.empty((6, 2)), np.empty(6, dtype=np.int64)]


@pytest.mark.parametrize("index, bad", [
    (0, np.ones((4, 3))), (0, np.zeros((0, 2))), (0, np.array([[np.nan, 0.0]] * 4)),
    (1, np.full(3, 2, dtype=np.int64)), (1, np.full(4, 3, dtype=np.int64)),
    (1, np.full(4, -1, dtype=np.int64)), (1, np.full(4, 2.0)), (2, np.nan), (4, np.inf),
    (5, 3), (6, -1.0), (6, np.nan), (7, np.empty((5, 2))), (8, np.empty(5, dtype=np.int64)),
    (7, np.empty((6, 2), dtype=np.float32)),
])
def test_clip_refuses_bad_arguments(index, bad):
    arguments = _clip_arguments()
    arguments[index] = bad
    with pytest.raises((ValueError, TypeError)):
        _kernel.clip_outer(*arguments)


def test_clip_and_chords_take_huge_coordinates():
    vertices = 1e300 * np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0], [1.0, 0.0]])
    kinds = np.zeros(5, dtype=np.int64)
    got = kernel.clip_outer(vertices, kinds, [1.0, 0.0], 0.0, 0, 1e-12)
    assert got[0].shape[0] >= 3
    normals, offsets, _ = kernel.chord_region(vertices, kinds, 1e-7, 1e-9)
    assert normals.shape[0] == offsets.shape[0] <= 5


@pytest.mark.parametrize("index, bad", [
    (0, np.ones((5, 3))), (0, np.array([[np.inf, 0.0]] * 5)), (1, np.zeros(4, dtype=np.int64)),
    (1, np.full(5, 7, dtype=np.int64)), (2, np.nan), (3, -1.0), (4, np.empty((4, 2))),
    (5, np.empty(4)), (6, np.empty((5, 3))),
])
def test_chords_refuse_bad_arguments(index, bad):
    vertices = np.column_stack([np.cos(np.arange(5)), np.sin(np.arange(5))])
    arguments = [vertices, np.zeros(5, dtype=np.int64), 1e-7, 1e-9, np.empty((5, 2)),
                 np.empty(5), np.empty((5, 2))]
    arguments[index] = bad
    with pytest.raises((ValueError, TypeError)):
        _kernel.chord_region(*arguments)


@pytest.mark.parametrize("index, bad", [
    (0, np.array([np.nan])), (1, np.ones((2, 3))), (2, np.ones(2)), (3, np.ones((2, 2))),
    (3, np.array([[np.nan, 0.0]])), (4, np.nan), (5, np.empty(1)), (6, np.empty(2)),
    (7, np.empty(1, dtype=np.uint8)),
])
def test_settle_refuses_bad_arguments(index, bad):
    arguments = [np.array([-1.0]), np.array([[1.0, 0.0]]), np.array([0.5]),
                 np.array([[1.0, 0.0]]), 1e-9, np.empty(1, dtype=bool), np.empty(1),
                 np.empty(1, dtype=bool)]
    arguments[index] = bad
    with pytest.raises((ValueError, TypeError)):
        _kernel.settle(*arguments)


def test_wrapped_settle_names_the_bad_argument():
    with pytest.raises(ValueError, match="^distance:"):
        kernel.settle([np.nan], [[1.0, 0.0]], [0.5], [[0.0, 0.0]], 1e-9)
    with pytest.raises(ValueError, match="^points:"):
        kernel.settle([0.0], [[1.0, 0.0]], [0.5], [[0.0, 0.0], [1.0, 1.0]], 1e-9)
    with pytest.raises(ValueError, match="^tolerance:"):
        kernel.settle([0.0], [[1.0, 0.0]], [0.5], [[0.0, 0.0]], -1.0)


def test_beyond_bounds_refuses_bad_arguments():
    with pytest.raises(ValueError, match="points"):
        kernel.beyond_bounds(np.ones((1, 2)), np.ones(1), np.array([[np.nan, 0.0]]), 0.0)
    with pytest.raises(ValueError, match="offsets"):
        kernel.beyond_bounds(np.ones((2, 2)), np.ones(1), np.zeros((1, 2)), 0.0)
    with pytest.raises(ValueError, match="normals"):
        kernel.beyond_bounds(np.ones((2, 3)), np.ones(2), np.zeros((1, 2)), 0.0)
