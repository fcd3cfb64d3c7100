"""The C kernel refuses what it cannot use and agrees with its Python twins.

Specs:
- every bad input (shape, dtype, NaN, inf, non-contiguous, read-only output, wrong
  lengths, objects that are no arrays) raises ValueError from the raw C functions as well
  as from their wrappers, and never crashes or writes out of bounds;
- random and hostile arrays (huge values, zero columns, all-equal columns) give a status
  or an error, never a crash;
- trace(): a hand-made system (a square) and a random one against scipy's LP;
- signed_distance(): against a brute-force numpy distance on random convex polygons;
- kernel.py is the package's one way into C: no other package module imports _kernel;
- the kernel's calls run in parallel threads (the GIL let go around the tracer and the
  distance loop) and answer exactly as one after the other.
"""
from __future__ import annotations

import ast
import threading
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

from robust_equilibrium_ros import _kernel, kernel
from robust_equilibrium_ros.kernel import TraceStatus

SQUARE_M = np.array([[1.0, 1.0, 1.0, 1.0]])           # convex combinations ...
SQUARE_L = np.array([[1.0, -1.0, -1.0, 1.0], [1.0, 1.0, -1.0, -1.0]])   # ... of 4 corners
SQUARE_B = np.array([1.0])


def test_a_square_is_traced_counter_clockwise():
    trace = kernel.trace(SQUARE_M, SQUARE_L, SQUARE_B, (1.0, 0.2))
    assert trace.status == TraceStatus.CLOSED
    np.testing.assert_allclose(trace.vertices, [[1, 1], [-1, 1], [-1, -1], [1, -1]])


def test_no_solution_is_empty_and_a_free_column_is_a_ray():
    assert kernel.trace(SQUARE_M, SQUARE_L, [-1.0]).status == TraceStatus.EMPTY
    # a column with M = 0 can grow forever: a ray along its L column
    M = np.array([[1.0, 1.0, 0.0]])
    L = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    trace = kernel.trace(M, L, [1.0], (1.0, 0.0))
    assert trace.status == TraceStatus.RAY_AT_START
    np.testing.assert_allclose(trace.ray / np.hypot(*trace.ray), [1.0, 0.0])


@pytest.mark.parametrize("seed", range(10))
def test_traced_support_values_match_scipy(seed):
    """Each traced vertex v and edge normal a: max a . L beta (scipy) equals a . v."""
    rng = np.random.default_rng(seed)
    p, n = 4, int(rng.integers(8, 40))
    M = rng.standard_normal((p, n))
    M[0] = np.abs(M[0]) + 0.1                     # a bounded polytope in beta
    beta = rng.uniform(0.1, 1.0, n)
    b = M @ beta
    L = rng.standard_normal((2, n))
    trace = kernel.trace(M, L, b, (1.0, 0.0))
    assert trace.status == TraceStatus.CLOSED
    vertices = trace.vertices
    for angle in np.linspace(0, 2 * np.pi, 24, endpoint=False):
        a = np.array([np.cos(angle), np.sin(angle)])
        res = linprog(-(a @ L), A_eq=M, b_eq=b, bounds=(0, None), method="highs")
        assert res.status == 0
        assert abs(-res.fun - (vertices @ a).max()) <= 1e-9 * (1 + abs(res.fun))


def _square_distance_inputs():
    vertices = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    edges = np.roll(vertices, -1, axis=0) - vertices
    units = edges / np.hypot(*edges.T)[:, None]
    normals = np.column_stack([units[:, 1], -units[:, 0]])
    rows = np.column_stack([normals, -np.einsum("ij,ij->i", normals, vertices)])
    pieces = np.column_stack([vertices, units, np.zeros(4), np.full(4, 2.0)])
    return rows, pieces


@pytest.mark.parametrize("seed", range(5))
def test_distances_match_brute_force(seed):
    rng = np.random.default_rng(seed)
    hull = ConvexHull(rng.standard_normal((12, 2)))
    vertices = hull.points[hull.vertices]
    edges = np.roll(vertices, -1, axis=0) - vertices
    lengths = np.hypot(*edges.T)
    units = edges / lengths[:, None]
    normals = np.column_stack([units[:, 1], -units[:, 0]])
    rows = np.column_stack([normals, -np.einsum("ij,ij->i", normals, vertices)])
    pieces = np.column_stack([vertices, units, np.zeros(len(lengths)), lengths])
    points = rng.uniform(-4, 4, (2000, 2))
    got = kernel.signed_distance(rows, pieces, points, aligned=True)
    # brute force: to every segment, sign from the half-planes
    rel = points[:, None, :] - vertices[None]
    t = np.clip(np.einsum("nej,ej->ne", rel, edges) / lengths ** 2, 0, 1)
    nearest = np.hypot(*(rel - t[..., None] * edges[None]).transpose(2, 0, 1)).min(axis=1)
    inside = np.all(points @ normals.T + rows[:, 2] <= 0, axis=1)
    np.testing.assert_allclose(got, np.where(inside, nearest, -nearest), atol=1e-12)
    np.testing.assert_allclose(kernel.signed_distance(rows, pieces, points, aligned=False),
                               got, atol=1e-12)


def _brute_force_signed_distance(vertices, points):
    """numpy twin of signed_distance for a convex polygon: distance to every edge segment,
    sign from every edge's half-plane."""
    edges = np.roll(vertices, -1, axis=0) - vertices
    lengths = np.hypot(*edges.T)
    normals = np.column_stack([edges[:, 1], -edges[:, 0]]) / lengths[:, None]
    rel = points[:, None, :] - vertices[None]
    t = np.clip(np.einsum("nej,ej->ne", rel, edges) / lengths ** 2, 0, 1)
    nearest = np.hypot(*(rel - t[..., None] * edges[None]).transpose(2, 0, 1)).min(axis=1)
    inside = np.all(np.einsum("nej,ej->ne", rel, normals) <= 0, axis=1)
    return np.where(inside, nearest, -nearest)


@pytest.mark.parametrize("edges", [3, 4, 5, 6, 8, 16, 34, 64, 128, 200])
def test_blocked_distances_match_brute_force_at_every_size(edges):
    """The check measures CoMs in blocks (32 side by side): every batch size (a partial
    block, one block, several), points near vertices, on edges and far away, on polygons
    of 3..200 edges (regular with jitter: nearly parallel neighbours), to 1e-12 m."""
    from robust_equilibrium_ros.polygon import SupportPolygon
    rng = np.random.default_rng(edges)
    angles = np.sort(rng.uniform(0, 2 * np.pi / edges, edges) + 2 * np.pi * np.arange(edges)
                     / edges)
    vertices = rng.uniform(0.1, 0.4) * np.column_stack([np.cos(angles), np.sin(angles)])
    polygon = SupportPolygon.from_chain(vertices + rng.uniform(-1, 1, 2))
    vertices = polygon.vertices
    near = vertices[rng.integers(0, len(vertices), 300)] + rng.normal(0, 1e-3, (300, 2))
    middle = 0.5 * (vertices + np.roll(vertices, -1, axis=0))
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    spread = rng.uniform(low - (high - low), high + (high - low), (700, 2))
    points = np.vstack([near, middle, vertices, spread, [[1e6, -1e6]]])
    for count in (1, 31, 32, 33, 64, 100, len(points)):
        got = polygon.signed_distance(points[:count])
        np.testing.assert_allclose(got, _brute_force_signed_distance(vertices, points[:count]),
                                   rtol=0, atol=1e-12 * max(1.0, np.abs(points[:count]).max()))
    rows, pieces, _, _ = polygon.distance_tables()
    np.testing.assert_allclose(kernel.signed_distance(rows, pieces, points, aligned=False),
                               polygon.signed_distance(points), rtol=0, atol=1e-12)


@pytest.mark.parametrize("edges", [4, 7, 8, 9, 12, 16, 17])
def test_inside_margin_is_the_smallest_slack_of_any_rows(edges):
    """Inside, the margin is the smallest slack -max_i (a_i . c + r_i) over the rows, in
    rows of unit normals (measured eight rows at a time) and of longer ones (row by row),
    including a point whose largest violations tie; a numpy max over the rows is the
    twin."""
    from robust_equilibrium_ros.polygon import SupportPolygon
    angles = 2 * np.pi * np.arange(edges) / edges
    polygon = SupportPolygon.from_chain(np.column_stack([np.cos(angles), np.sin(angles)]))
    rows, pieces, _, _ = polygon.distance_tables()
    rng = np.random.default_rng(edges)
    points = np.vstack([rng.uniform(-0.3, 0.3, (40, 2)), [[0.0, 0.0], [0.1, 0.0]]])
    for scale in (1.0, 3.0):
        scaled = np.ascontiguousarray(rows * scale)
        twin = -np.max(points @ scaled[:, :2].T + scaled[:, 2], axis=1)
        np.testing.assert_allclose(kernel.signed_distance(scaled, pieces, points, True), twin,
                                   rtol=0, atol=1e-15)


def test_huge_coordinates_do_not_overflow():
    rows, pieces = _square_distance_inputs()
    got = kernel.signed_distance(rows, pieces, np.array([[1e200, 1e200], [-1e300, 0.0]]), True)
    assert np.all(np.isfinite(got)) and np.all(got < -1e199)


# ------------------------------------------------------------------ hostile input

BAD_ARRAYS = {
    "nan": np.array([[np.nan, 1.0, 1.0, 1.0]]),
    "inf": np.array([[np.inf, 1.0, 1.0, 1.0]]),
    "int": np.array([[1, 1, 1, 1]], dtype=np.int64),
    "float32": np.ones((1, 4), dtype=np.float32),
    "complex": np.ones((1, 4), dtype=complex),
    "3-d": np.ones((1, 1, 4)),
    "1-d": np.ones(4),
    "too many rows": np.ones((7, 4)),
    "no columns": np.ones((1, 0)),
    "text": "abcd",
    "none": None,
}


@pytest.mark.parametrize("name", sorted(BAD_ARRAYS))
def test_raw_trace_refuses_bad_matrices(name):
    with pytest.raises((ValueError, TypeError)):
        _kernel.trace(BAD_ARRAYS[name], SQUARE_L, SQUARE_B, 1.0, 0.0, 100)


def test_raw_trace_refuses_mismatched_and_non_contiguous_arrays():
    with pytest.raises(ValueError):
        _kernel.trace(SQUARE_M, SQUARE_L[:, :3], SQUARE_B, 1.0, 0.0, 100)   # L too short
    with pytest.raises(ValueError):
        _kernel.trace(SQUARE_M, SQUARE_L, np.ones(2), 1.0, 0.0, 100)        # b too long
    wide = np.ones((2, 8))
    with pytest.raises(ValueError):
        _kernel.trace(SQUARE_M, wide[:, ::2], SQUARE_B, 1.0, 0.0, 100)      # strided view
    with pytest.raises(ValueError):
        _kernel.trace(SQUARE_M, SQUARE_L, SQUARE_B, np.nan, 0.0, 100)
    with pytest.raises(ValueError):
        _kernel.trace(SQUARE_M, SQUARE_L, SQUARE_B, 0.0, 0.0, 100)
    with pytest.raises(ValueError):
        _kernel.trace(SQUARE_M, SQUARE_L, SQUARE_B, 1.0, 0.0, 0)
    with pytest.raises(TypeError):
        _kernel.trace(SQUARE_M, SQUARE_L)


def test_wrapped_trace_names_the_bad_argument():
    with pytest.raises(ValueError, match="^M:"):
        kernel.trace(np.full((1, 4), np.nan), SQUARE_L, SQUARE_B)
    with pytest.raises(ValueError, match="^L:"):
        kernel.trace(SQUARE_M, np.ones((3, 4)), SQUARE_B)
    with pytest.raises(ValueError, match="^b:"):
        kernel.trace(SQUARE_M, SQUARE_L, [np.inf])
    with pytest.raises(ValueError, match="^direction:"):
        kernel.trace(SQUARE_M, SQUARE_L, SQUARE_B, (0.0, 0.0))
    # non-contiguous and integer arrays are converted by the wrapper
    trace = kernel.trace(np.ones((1, 8), dtype=int)[:, ::2], SQUARE_L, SQUARE_B, (1.0, 0.2))
    assert trace.status == TraceStatus.CLOSED


def test_raw_distance_refuses_bad_arrays():
    rows, pieces = _square_distance_inputs()
    points = np.zeros((3, 2))
    out = np.empty(3)
    _kernel.signed_distance(rows, pieces, points, True, out)
    np.testing.assert_allclose(out, 1.0)
    cases = [
        (rows[:, :2].copy(), pieces, points, True, out),             # rows not (e, 3)
        (rows, pieces[:, :5].copy(), points, True, out),             # pieces not (q, 6)
        (rows, pieces[:3], points, True, out),                       # aligned, q != e
        (rows, pieces, points, True, np.empty(2)),                   # out too short
        (rows, pieces, points, True, np.empty(4)),                   # out too long
        (rows, pieces, np.full((3, 2), np.nan), True, out),          # NaN points
        (np.where(rows > 0, np.inf, rows), pieces, points, True, out),
        (rows, pieces, points.astype(np.float32), True, out),
        (rows, pieces, points, True, np.empty(3, dtype=np.float32)),
        (rows[:0], pieces, points, True, out),                       # no rows
        (rows, pieces, np.zeros((6, 2))[::2], True, out),            # strided points
        (rows, pieces, points, True, "out"),
    ]
    for args in cases:
        with pytest.raises(ValueError):
            _kernel.signed_distance(*args)
    frozen = np.empty(3)
    frozen.setflags(write=False)
    with pytest.raises(ValueError):
        _kernel.signed_distance(rows, pieces, points, True, frozen)
    reversed_piece = pieces.copy()
    reversed_piece[0, 4:] = [1.0, 0.0]                               # t_low > t_high
    with pytest.raises(ValueError):
        _kernel.signed_distance(rows, reversed_piece, points, True, out)


@pytest.mark.parametrize("seed", range(20))
def test_random_hostile_systems_never_crash(seed):
    """Random shapes and magnitudes (1e-300 .. 1e300, zero and repeated columns), every
    argument valid: the raw call returns (never raises) one of the statuses the C module
    exports, finite vertices only for a chain (none for EMPTY or a failure), at most
    max_pivots pivots; the wrapper returns the same trace."""
    known = {int(status) for status in TraceStatus}
    rng = np.random.default_rng(seed)
    for _ in range(20):
        p, n = int(rng.integers(1, 7)), int(rng.integers(1, 30))
        scale = 10.0 ** rng.integers(-300, 300)
        M = rng.standard_normal((p, n)) * scale
        if rng.random() < 0.3:
            M[:, : n // 2] = 0.0
        if rng.random() < 0.3:
            M[:] = M[:, :1]
        L = rng.standard_normal((2, n)) * 10.0 ** rng.integers(-10, 10)
        b = rng.standard_normal(p) * scale
        direction = rng.standard_normal(2)
        status, raw, ray, pivots, _ = _kernel.trace(M, L, b, float(direction[0]),
                                                    float(direction[1]), 2000)
        assert status in known
        vertices = np.frombuffer(raw).reshape(-1, 2)
        assert np.all(np.isfinite(vertices)) and np.all(np.isfinite(ray))
        if status == TraceStatus.EMPTY or status < 0:
            assert vertices.shape[0] == 0
        assert 0 <= pivots <= 2000
        wrapped = kernel.trace(M, L, b, direction, max_pivots=2000)
        assert wrapped.status == status
        np.testing.assert_array_equal(wrapped.vertices, vertices)


@pytest.mark.parametrize("seed", range(6))
def test_the_c_support_system_equals_the_wrench_models(seed):
    """kernel.support_system (one C call) against its twin, the system read off the
    numpy wrench model of eqs. (2)-(3), inner and outer pyramids, robust or not."""
    from robust_equilibrium_ros.cones import OUTER, outer_friction
    from robust_equilibrium_ros.examples import random_stance
    from robust_equilibrium_ros.tracing import SupportSystem
    from robust_equilibrium_ros.wrench import build_wrench_model

    rng = np.random.default_rng(seed)
    stance = random_stance(rng, contacts=int(rng.integers(1, 5)))
    for generators, emax, outer in ((3, 0.0, False), (8, 2.0, False), (16, 5.0, True)):
        friction = outer_friction(stance.friction, generators) if outer else stance.friction
        fast = SupportSystem.of_stance(stance, generators, emax, friction)
        slow = SupportSystem.of(build_wrench_model(stance, generators, emax,
                                                   OUTER if outer else "inner"))
        for got, expected in zip((fast.M, fast.L, fast.b, fast.offset),
                                 (slow.M, slow.L, slow.b, slow.offset)):
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-14)


def test_the_c_support_system_refuses_bad_arrays():
    from robust_equilibrium_ros import ContactSet

    stance = ContactSet([[0.0, 0.0, 0.0], [0.2, 0.0, 0.0]], [[0, 0, 1.0]] * 2)
    good = [stance.points, stance.normals, stance.tangents, stance.bitangents,
            stance.friction, 4, np.zeros((2, 3)), 529.74, np.zeros(3),
            np.empty((4, 8)), np.empty((2, 8)), np.empty(4), np.empty(2)]
    _kernel.support_system(*good)
    for index, bad in ((0, np.zeros((2, 2))), (1, np.zeros((3, 3))), (4, -stance.friction),
                       (4, np.full(2, np.nan)), (5, 2), (7, -1.0), (9, np.empty((4, 7))),
                       (10, np.empty((3, 8))), (11, np.empty(5)), (12, np.empty(2, np.float32))):
        broken = list(good)
        broken[index] = bad
        with pytest.raises(ValueError):
            _kernel.support_system(*broken)
    frozen = np.empty((4, 8))
    frozen.setflags(write=False)
    with pytest.raises(ValueError):
        _kernel.support_system(*good[:9], frozen, *good[10:])


def test_kernel_py_is_the_only_module_that_imports_the_c_extension():
    package = Path(kernel.__file__).parent
    importers = []
    for path in sorted(package.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = []
            if isinstance(node, ast.ImportFrom):
                names = [node.module or ""] + [alias.name for alias in node.names]
            elif isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            if any(name.split(".")[-1] == "_kernel" for name in names):
                importers.append(str(path.relative_to(package)))
    assert importers == ["kernel.py"]


def test_parallel_threads_get_the_answers_of_one_call_after_the_other():
    rng = np.random.default_rng(42)
    hull = ConvexHull(rng.standard_normal((40, 2)))
    vertices = hull.points[hull.vertices]
    edges = np.roll(vertices, -1, axis=0) - vertices
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    units = edges / lengths[:, None]
    normals = np.column_stack([units[:, 1], -units[:, 0]])
    rows = np.column_stack([normals, -np.einsum("ij,ij->i", normals, vertices)])
    pieces = np.column_stack([vertices, units, np.zeros(len(lengths)), lengths])
    points = rng.uniform(-3.0, 3.0, (20_000, 2))      # enough work to let the GIL go
    systems = [(rng.uniform(0.1, 1.0, (4, 200)), rng.standard_normal((2, 200)),
                rng.uniform(0.5, 1.0, 4)) for _ in range(8)]   # big enough to let it go

    def work():
        distances = kernel.signed_distance(rows, pieces, points, True)
        traces = [kernel.trace(M, L, b) for M, L, b in systems]
        return distances, [(t.status, t.vertices.tobytes(), t.pivots) for t in traces]

    alone = work()
    answers = [None] * 4

    def run(index):
        answers[index] = [work() for _ in range(3)]

    threads = [threading.Thread(target=run, args=(i,)) for i in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    for runs in answers:
        for distances, traces in runs:
            np.testing.assert_array_equal(distances, alone[0])
            assert traces == alone[1]
