"""pp's default projection, boundary tracing, gives the exact polygon that cdd gives.

Specs:
- on 500 seeded stances (1-6 contact points, 3-64 generators, emax 0-5 N, normals tilted
  up to 120 degrees, per-point friction) tracing and cdd's double description agree: the
  same emptiness, boundedness and rays, and a Hausdorff distance <= 1e-8 m;
- hand-derived regions: a flat biped (the hull of its feet), two points on flat ground
  (their segment), one point (itself), facing walls (a line, by hand in stances.py),
  stances that cannot hold gravity (empty), an unbounded wedge and the whole plane checked
  by an independent LP;
- margins equal a brute-force distance to the polygon's edges;
- vertices are counter-clockwise without duplicates, robust (emax > 0) cases included.
"""
from __future__ import annotations

import numpy as np
import pytest

from robust_equilibrium_ros import ContactSet, EquilibriumError, build_model
import robust_equilibrium_ros.kernel as kernel_module
import robust_equilibrium_ros.methods.pp as pp_module
import robust_equilibrium_ros.methods.direct as direct_module
from stances import (ReferenceLP, Stance, facing_point_contacts, flat_biped,
                     polygon_hausdorff, signed_distance_to_hull,
                     sloped_stances_that_cannot_hold_gravity)

STANCES = 500
CHUNK = 50
GENERATOR_CHOICES = (3, 4, 5, 6, 8, 12, 16, 32, 64)


def random_point_stance(rng: np.random.Generator) -> Stance:
    """1-6 contact points in a 1 x 1 x 0.5 m box, normals tilted 0-120 degrees from +z
    in a random azimuth, friction 0.2-1.0 per point, random tangents."""
    k = int(rng.integers(1, 7))
    points = rng.uniform([-0.5, -0.5, -0.2], [0.5, 0.5, 0.3], size=(k, 3))
    tilt = rng.uniform(0.0, np.radians(120), size=k)
    azimuth = rng.uniform(0.0, 2 * np.pi, size=k)
    normals = np.column_stack([np.sin(tilt) * np.cos(azimuth), np.sin(tilt) * np.sin(azimuth),
                               np.cos(tilt)])
    tangents = np.cross(normals, rng.standard_normal((k, 3)))
    return Stance(points, normals, tangents, rng.uniform(0.2, 1.0, size=k))


def distance_to_set(points: np.ndarray, polygon) -> np.ndarray:
    """Distance [m] from points to a region (0 inside), from its vertices and rays only:
    brute force over the boundary's segments and rays, inside by every edge's side."""
    vertices, rays = polygon.vertices, polygon.unbounded_directions
    if polygon.bounded:
        if vertices.shape[0] >= 3:
            return np.maximum(-signed_distance_to_hull(vertices, points), 0.0)
        segments = [(vertices[0], vertices[-1])]
        return _to_segments(points, segments, [])
    # unbounded with vertices: ray_in - chain - ray_out (ccw); the rays are the two
    # boundary rays, the one leaving the last vertex being the one to its right
    ray_in, ray_out = _boundary_rays(vertices, rays)
    segments = list(zip(vertices[:-1], vertices[1:]))
    distance = _to_segments(points, segments, [(vertices[0], ray_in), (vertices[-1], ray_out)])
    inside = _inside_open(points, vertices, ray_in, ray_out)
    return np.where(inside, 0.0, distance)


def _boundary_rays(vertices, rays):
    if rays.shape[0] == 1:
        return rays[0], rays[0]
    # the outgoing ray turns left (ccw) from the last edge, the incoming one arrives
    # turning left into the first edge: try both assignments, keep the convex one
    for ray_in, ray_out in ((rays[0], rays[1]), (rays[1], rays[0])):
        chain = np.vstack([vertices[0] + ray_in, vertices, vertices[-1] + ray_out])
        edges = np.diff(chain, axis=0)
        turns = edges[:-1, 0] * edges[1:, 1] - edges[:-1, 1] * edges[1:, 0]
        if np.all(turns >= -1e-9):
            return ray_in, ray_out
    raise AssertionError("rays and vertices do not bound a convex region")


def _inside_open(points, vertices, ray_in, ray_out):
    pieces = [(vertices[0] + ray_in, vertices[0])] + list(zip(vertices[:-1], vertices[1:])) \
        + [(vertices[-1], vertices[-1] + ray_out)]
    inside = np.ones(points.shape[0], dtype=bool)
    for a, b in pieces:
        edge = b - a
        cross = edge[0] * (points[:, 1] - a[1]) - edge[1] * (points[:, 0] - a[0])
        inside &= cross >= -1e-12 * np.hypot(*edge)
    return inside


def _to_segments(points, segments, rays):
    best = np.full(points.shape[0], np.inf)
    for a, b in segments:
        ab = b - a
        t = np.clip(((points - a) @ ab) / max(float(ab @ ab), 1e-300), 0.0, 1.0)
        best = np.minimum(best, np.hypot(*(points - a - t[:, None] * ab).T))
    for a, u in rays:
        t = np.maximum((points - a) @ u / float(u @ u), 0.0)
        best = np.minimum(best, np.hypot(*(points - a - t[:, None] * u).T))
    return best


def vertex_hausdorff(p, q) -> float:
    """Hausdorff distance of two regions with the same recession cone: attained at a
    vertex, since distance-to-a-set does not grow along the cone's directions."""
    return float(max(distance_to_set(p.vertices, q).max(initial=0.0),
                     distance_to_set(q.vertices, p).max(initial=0.0)))


def same_directions(a: np.ndarray, b: np.ndarray, tolerance: float = 1e-6) -> bool:
    if a.shape != b.shape:
        return False
    return all(np.min(np.hypot(*(b - u).T)) <= tolerance for u in a)


def assert_edges_touch_the_region(polygon, raw: Stance, generators: int, emax: float):
    """Each edge a . c <= b is tight: the independent LP's support value in a is b."""
    reference = ReferenceLP.of(raw, generators, emax)
    for normal, offset in zip(polygon.normals, polygon.offsets):
        assert abs(reference.support(normal, cap=1e4) - offset) <= 1e-9 * max(1.0, abs(offset))


@pytest.mark.parametrize("chunk", range(STANCES // CHUNK))
def test_trace_matches_cdd_on_seeded_stances(chunk):
    rng = np.random.default_rng(8000 + chunk)
    kinds = {"empty": 0, "bounded": 0, "unbounded": 0}
    for _ in range(CHUNK):
        raw = random_point_stance(rng)
        stance = raw.contact_set()
        generators = int(rng.choice(GENERATOR_CHOICES))
        if stance.size > 3 and generators > 16:
            generators = 16     # cdd takes seconds there; tracing is tested at 64 below
        emax = float(rng.choice([0.0, 0.0, 0.5, 2.0, 5.0]))
        try:
            reference = build_model(stance, "pp", generators, emax, projection="cdd")
        except EquilibriumError:
            continue            # cdd's own failure (rare): nothing to compare with
        traced = build_model(stance, "pp", generators, emax).support_polygon()
        expected = reference.support_polygon()
        assert traced.empty == expected.empty
        if expected.empty:
            kinds["empty"] += 1
            continue
        assert traced.bounded == expected.bounded
        assert same_directions(traced.unbounded_directions, expected.unbounded_directions)
        assert traced.vertices.shape == expected.vertices.shape
        kinds["bounded" if expected.bounded else "unbounded"] += 1
        if expected.vertices.shape[0] and expected.bounded:
            assert vertex_hausdorff(traced, expected) <= 1e-8
        elif expected.vertices.shape[0]:
            # cdd's polygon of an unbounded region comes from clipping a 1e6 m box, which
            # moves its far vertices by up to ~3e-8 m (measured on these seeds, where the
            # traced edges match the independent LP to 1e-13): the traced edges are held
            # to the LP, the distance to cdd's polygon to 1e-7 m
            assert vertex_hausdorff(traced, expected) <= 1e-7
            assert_edges_touch_the_region(traced, raw, generators, emax)
        else:                   # half-planes, strips, lines, the whole plane: no vertex
            np.testing.assert_allclose(traced.normals @ traced.normals.T,
                                       expected.normals @ expected.normals.T, atol=1e-9)
    assert min(kinds.values()) >= 5, kinds   # every kind of region is exercised


def test_trace_handles_256_generators_per_point():
    """The cone count the node allows at most; cross-checked with the independent LP."""
    stance = flat_biped()
    model = build_model(stance.contact_set(), "pp", 256)
    reference = ReferenceLP.of(stance, 256)
    vertices = model.support_polygon().vertices
    centre = vertices.mean(axis=0)
    assert reference.feasible_many(centre + 0.999 * (vertices - centre)).all()
    assert not reference.feasible_many(centre + 1.001 * (vertices - centre)).any()


# ------------------------------------------------------------------ hand-derived cases

def test_flat_biped_is_the_hull_of_its_feet():
    """On flat ground the support region is the hull of the contact points (Section IV)."""
    stance = flat_biped()
    for generators in (3, 4, 8, 64):
        polygon = build_model(stance.contact_set(), "pp", generators).support_polygon()
        assert polygon.bounded and not polygon.empty
        assert polygon_hausdorff(polygon.vertices, _hull(stance.points[:, :2])) <= 1e-9


def _hull(points_xy):
    from scipy.spatial import ConvexHull
    return points_xy[ConvexHull(points_xy).vertices]


def test_two_points_on_flat_ground_give_their_segment():
    points = np.array([[0.0, 0.0, 0.0], [0.4, 0.3, 0.0]])
    stance = ContactSet(points, np.tile([0.0, 0.0, 1.0], (2, 1)), 0.5)
    polygon = build_model(stance, "pp", 8).support_polygon()
    assert polygon.bounded and not polygon.empty and polygon.area == 0.0
    assert polygon.vertices.shape == (2, 2)
    np.testing.assert_allclose(np.sort(polygon.vertices, axis=0), np.sort(points[:, :2], axis=0),
                               atol=1e-12)
    result = build_model(stance, "pp", 8).check([[0.2, 0.15], [0.2, 0.16], [0.5, 0.375]])
    np.testing.assert_array_equal(result.equilibrium, [True, False, False])
    np.testing.assert_allclose(result.margin, [0.0, -0.008, -0.125], atol=1e-12)


def test_one_point_on_flat_ground_gives_that_point():
    stance = ContactSet([[0.3, -0.2, 0.1]], [[0.0, 0.0, 1.0]], 0.5)
    polygon = build_model(stance, "pp", 6).support_polygon()
    np.testing.assert_allclose(polygon.vertices, [[0.3, -0.2]], atol=1e-12)
    margin = build_model(stance, "pp", 6).check([[0.3, -0.2], [0.6, 0.2]]).margin
    np.testing.assert_allclose(margin, [0.0, -0.5], atol=1e-12)


def test_facing_point_contacts_give_the_hand_derived_line():
    """stances.facing_point_contacts: by hand, the line c_y = 0 (every c_x)."""
    polygon = build_model(facing_point_contacts().contact_set(), "pp", 8).support_polygon()
    assert not polygon.empty and not polygon.bounded
    assert polygon.vertices.shape[0] == 0
    assert same_directions(polygon.unbounded_directions, np.array([[1.0, 0.0], [-1.0, 0.0]]))
    distance = polygon.signed_distance(np.array([[5.0, 0.0], [-40.0, 0.3], [0.0, -0.2]]))
    np.testing.assert_allclose(distance, [0.0, -0.3, -0.2], atol=1e-9)


@pytest.mark.parametrize("name", sorted(sloped_stances_that_cannot_hold_gravity()))
def test_stances_that_cannot_hold_gravity_are_empty(name):
    stance = sloped_stances_that_cannot_hold_gravity()[name].contact_set()
    polygon = build_model(stance, "pp", 8).support_polygon()
    assert polygon.empty
    assert not build_model(stance, "pp", 8).check([[0.0, 0.0]]).equilibrium[0]


def test_an_unbounded_region_agrees_with_the_independent_lp():
    """A seeded stance whose region is unbounded with vertices (a wedge or a half-strip):
    points just inside along its rays are in equilibrium, points just outside are not."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        raw = random_point_stance(rng)
        model = build_model(raw.contact_set(), "pp", 8)
        polygon = model.support_polygon()
        if not polygon.empty and not polygon.bounded and polygon.vertices.shape[0] >= 2:
            break
    else:
        pytest.fail("no unbounded region with vertices among 200 seeded stances")
    reference = ReferenceLP.of(raw, 8)
    centre = polygon.vertices.mean(axis=0)
    probes = [centre + 3.0 * u for u in polygon.unbounded_directions]
    probes += list(polygon.vertices)
    for probe in probes:
        inward = centre - probe
        inward /= max(np.hypot(*inward), 1e-12)
        assert reference.feasible(probe + 1e-4 * inward)
    outside = polygon.vertices - 1e-3 * (centre - polygon.vertices) / np.hypot(
        *(centre - polygon.vertices).T)[:, None]
    margins = model.check(outside).margin
    assert np.all(margins < 0)
    assert not reference.feasible_many(outside[margins < -1e-6]).any()


def test_two_facing_walls_with_friction_balance_everything():
    """Two hands on facing walls pressing hard (mu = 1): any CoM can be held, by hand
    (opposite normal forces as large as needed, friction holds any moment)."""
    from stances import facing_walls

    stance = facing_walls(1.0)
    polygon = build_model(stance.contact_set(), "pp", 8).support_polygon()
    reference = ReferenceLP.of(stance, 8)
    if polygon.bounded:
        pytest.fail("a region that holds any CoM was called bounded")
    far = np.array([[30.0, 20.0], [-50.0, 10.0], [5.0, -80.0]])
    np.testing.assert_array_equal(build_model(stance.contact_set(), "pp", 8).check(far)
                                  .equilibrium, reference.feasible_many(far))


# ------------------------------------------------------------------ margins and vertices

@pytest.mark.parametrize("seed", range(5))
def test_margins_equal_a_brute_force_distance(seed):
    rng = np.random.default_rng(seed)
    checked = 0
    while checked < 4:
        raw = random_point_stance(rng)
        model = build_model(raw.contact_set(), "pp", int(rng.choice([4, 8, 16])))
        polygon = model.support_polygon()
        if polygon.empty or not polygon.bounded or polygon.vertices.shape[0] < 3:
            continue
        low, high = polygon.vertices.min(axis=0), polygon.vertices.max(axis=0)
        coms = rng.uniform(low - 0.3 * (high - low), high + 0.3 * (high - low), (400, 2))
        expected = signed_distance_to_hull(polygon.vertices, coms)
        np.testing.assert_allclose(model.check(coms).margin, expected, atol=1e-12, rtol=1e-9)
        checked += 1


@pytest.mark.parametrize("emax", [0.0, 5.0, 10.0])
def test_vertices_are_counter_clockwise_without_duplicates(emax):
    """The demo's robust step printed repeated vertices with cdd (22 vertices at 10 N)."""
    from robust_equilibrium_ros.examples import sloped_biped

    stance = sloped_biped(left_tilt=(0.0, 0.35), step=0.25)
    polygon = build_model(stance, "pp", 8, emax).support_polygon()
    vertices = polygon.vertices
    assert vertices.shape[0] >= 6
    edges = np.roll(vertices, -1, axis=0) - vertices
    assert np.hypot(*edges.T).min() > 1e-9
    turns = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - \
        edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
    assert np.all(turns > 0)


def test_tracing_failure_raises_equilibrium_error(monkeypatch):
    """A numerical failure of the kernel is an error, never a guessed polygon."""
    real = kernel_module._kernel.trace

    def failing(M, L, b, dx, dy, max_pivots):
        status, vertices, ray, pivots, passes = real(M, L, b, dx, dy, max_pivots)
        return -2, vertices, ray, pivots, passes

    monkeypatch.setattr(kernel_module._kernel, "trace", failing)
    # the one C call (build_model's, methods/direct.py, and PPModel's own, methods/pp.py)
    # answers "trace in Python" on numerical trouble
    def trouble(*args):
        return int(kernel_module.StanceCode.TRACE), b"", 0, 0, 0, 0
    monkeypatch.setattr(pp_module, "stance_polygon_framed", trouble)
    monkeypatch.setattr(direct_module, "stance_polygon_framed", trouble)
    monkeypatch.setattr(direct_module, "stance_model_framed", trouble)
    with pytest.raises(EquilibriumError, match="tracing failed"):
        build_model(flat_biped().contact_set(), "pp", 8)
    with pytest.raises(EquilibriumError, match="tracing failed"):
        pp_module.PPModel(flat_biped().contact_set(), 8)


# ------------------------------------------------------------------ qf's hull

@pytest.mark.parametrize("seed", range(20))
def test_the_hull_of_points_matches_scipy(seed):
    """hull.convex_hull (Andrew's monotone chain) against scipy's Qhull, duplicates and
    collinear points included."""
    from scipy.spatial import ConvexHull

    from robust_equilibrium_ros.hull import convex_hull

    rng = np.random.default_rng(seed)
    points = rng.uniform(-1, 1, (int(rng.integers(3, 40)), 2))
    points = np.vstack([points, points[:3], 0.5 * (points[0] + points[1])])
    expected = points[ConvexHull(points).vertices]
    got = convex_hull(points)
    assert got.shape == expected.shape
    start = int(np.argmin(np.hypot(*(expected - got[0]).T)))
    np.testing.assert_allclose(np.roll(expected, -start, axis=0), got, atol=0)


def test_collinear_points_give_a_segment_and_one_point_a_point():
    from robust_equilibrium_ros.hull import polygon_from_points

    segment = polygon_from_points([[0, 0], [1, 1], [0.5, 0.5], [2, 2]])
    np.testing.assert_allclose(np.sort(segment.vertices, axis=0), [[0, 0], [2, 2]])
    assert segment.area == 0.0 and segment.bounded
    point = polygon_from_points([[0.3, 0.4]] * 3)
    np.testing.assert_allclose(point.vertices, [[0.3, 0.4]])


def test_vertices_too_far_to_trust_are_an_error_and_certified_says_so():
    """Hands on two facing walls (normals tilted up 17 deg, mu 0.3): the region runs off
    along +x, and its far vertex moves out with the generators (86 m at 64, ~5 km at 512).
    At ~1000 generators a pivot can no longer be told from a ray: pp refuses to answer
    rather than calling the region bounded (it did, with a vertex at 1.3e5 m), and the
    certified model answers from its last good bracket without claiming the tolerance."""
    points = np.array([(-0.5, 0, 1), (-0.5, 0.1, 1.1), (0.5, 0, 1.2), (0.5, 0.2, 1.0)])
    normals = np.array([(1, 0, 0.3), (1, 0, 0.3), (-1, 0, 0.3), (-1, 0, 0.3)])
    stance = ContactSet(points, normals, 0.3)
    polygon = build_model(stance, "pp", 64).support_polygon()
    assert not polygon.bounded and same_directions(polygon.unbounded_directions,
                                                   np.array([[1.0, 0.0]]))
    with pytest.raises(EquilibriumError, match="too far"):
        build_model(stance, "pp", 1013)
    certified = build_model(stance, "pp", linearization="certified", tolerance=1e-3)
    assert not certified.stats.tolerance_met
    assert certified.stats.bound_achieved > 1e-3
    # its answers still come from an inner polygon: accepted CoMs hold for the true cones
    from conic_reference import FEASIBLE, ConicEquilibrium

    probes = np.array([[0.0, 0.05], [2.0, 0.05], [6.0, 0.1], [0.0, 0.5]])
    accepted = probes[certified.check(probes).equilibrium]
    assert accepted.shape[0] >= 1
    assert all(verdict == FEASIBLE for verdict in
               ConicEquilibrium.of(stance).verdicts(accepted))
