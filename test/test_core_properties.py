"""Property-based tests of the core (issue 5, item 2), with hypothesis.

Each example is a random stance of test/stances.py (rectangular contacts, the paper's
Section VI protocol) drawn from a hypothesis integer seed, so failures shrink to a seed
and the stance parameters. Truths are independent of the method under test: another
method, scipy's LP (test/stances.py) or a rigid transformation of the same stance.
Settings are derandomized and bounded so the file runs in well under a minute.
"""
import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robust_equilibrium_ros import ContactSet, build_model

import stances as S

FAR = 1e-6          # [m] CoMs closer than this to the pp boundary are not compared
SETTINGS = settings(derandomize=True, deadline=None, max_examples=30, database=None,
                    suppress_health_check=[HealthCheck.too_slow])

seeds = st.integers(0, 2 ** 32 - 1)
contact_counts = st.sampled_from([2, 3, 4])
generator_counts = st.sampled_from([4, 8])
frictions = st.sampled_from([0.3, 0.5, 0.8, 1.2])


def draw_stance(seed, contacts, friction):
    rng = np.random.default_rng(seed)
    stance = S.random_rectangles_stance(rng, contacts, S.SUITE_MAX_TILT, friction=friction)
    return stance, S.com_box(stance.points, 40, rng), rng


def contact_set(stance, points=None, normals=None, tangents=None, friction=None):
    return ContactSet(stance.points if points is None else points,
                      stance.normals if normals is None else normals,
                      stance.friction if friction is None else friction,
                      stance.mass,
                      tangents=stance.tangents if tangents is None else tangents)


def yaw(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# ------------------------------------------------------------ method agreement

@SETTINGS
@given(seed=seeds, contacts=contact_counts, generators=generator_counts, friction=frictions,
       emax=st.sampled_from([0.0, 0.0, 3.0]))
def test_methods_agree_away_from_the_boundary(seed, contacts, generators, friction, emax):
    stance, coms, _ = draw_stance(seed, contacts, friction)
    cs = stance.contact_set()
    pp = build_model(cs, "pp", generators, emax).check(coms)
    far = np.abs(pp.margin) > FAR
    for method in ("lp", "ip", "ipr"):
        other = build_model(cs, method, generators, emax).check(coms)
        np.testing.assert_array_equal(other.equilibrium[far], pp.equilibrium[far],
                                      err_msg=method)
        if method != "lp":
            # conservative margins (README, "Use: the library"): never more room than pp's exact one
            assert np.all(other.margin <= pp.margin + 1e-9), method
    # and pp against an independent LP, on a few CoMs
    reference = S.ReferenceLP.of(stance, generators, emax)
    sample = np.flatnonzero(far)[:8]
    np.testing.assert_array_equal(pp.equilibrium[sample], reference.feasible_many(coms[sample]))


# --------------------------------------------------------- robust inside plain

@SETTINGS
@given(seed=seeds, contacts=st.sampled_from([2, 3]), generators=generator_counts,
       friction=frictions, emax=st.floats(0.5, 30.0))
def test_robust_region_is_inside_the_plain_one(seed, contacts, generators, friction, emax):
    stance, coms, _ = draw_stance(seed, contacts, friction)
    cs = stance.contact_set()
    plain_model = build_model(cs, "pp", generators)
    robust_model = build_model(cs, "pp", generators, emax)
    plain, robust = plain_model.check(coms), robust_model.check(coms)
    assert not (robust.equilibrium & ~plain.equilibrium).any()
    assert np.all(robust.margin <= plain.margin + 1e-9)
    polygon = robust_model.support_polygon()
    if not polygon.empty and polygon.vertices.shape[0]:
        assert np.all(plain_model.support_polygon().signed_distance(polygon.vertices) >= -1e-7)
    # ipr's robust verdicts, where decided away from the boundary, obey the same inclusion
    ipr = build_model(cs, "ipr", generators, emax).check(coms)
    far = np.abs(robust.margin) > FAR
    assert not (ipr.equilibrium[far] & ~plain.equilibrium[far]).any()


# ------------------------------------------------------- friction monotonicity

@SETTINGS
@given(seed=seeds, contacts=st.sampled_from([2, 3]), generators=generator_counts,
       friction=frictions, factor=st.floats(1.05, 3.0), emax=st.sampled_from([0.0, 4.0]))
def test_more_friction_never_shrinks_the_region(seed, contacts, generators, friction, factor,
                                                emax):
    stance, coms, _ = draw_stance(seed, contacts, friction)
    less = build_model(stance.contact_set(), "pp", generators, emax)
    more = build_model(stance.contact_set(friction=stance.friction * factor), "pp", generators,
                       emax)
    a, b = less.check(coms), more.check(coms)
    assert not (a.equilibrium & ~b.equilibrium).any()
    assert np.all(b.margin >= a.margin - 1e-9)
    polygon = less.support_polygon()
    if not polygon.empty and polygon.vertices.shape[0]:
        assert np.all(more.support_polygon().signed_distance(polygon.vertices) >= -1e-7)


# ------------------------------------------------------------ order invariance

@SETTINGS
@given(seed=seeds, contacts=contact_counts, generators=generator_counts, friction=frictions,
       data=st.data())
def test_contact_order_does_not_matter(seed, contacts, generators, friction, data):
    stance, coms, _ = draw_stance(seed, contacts, friction)
    k = stance.points.shape[0]
    order = np.array(data.draw(st.permutations(range(k))))
    permuted = contact_set(stance, stance.points[order], stance.normals[order],
                           stance.tangents[order], stance.friction[order])
    a = build_model(stance.contact_set(), "pp", generators)
    b = build_model(permuted, "pp", generators)
    ra, rb = a.check(coms), b.check(coms)
    np.testing.assert_allclose(rb.margin, ra.margin, atol=1e-7)
    far = np.abs(ra.margin) > FAR
    np.testing.assert_array_equal(rb.equilibrium[far], ra.equilibrium[far])
    pa, pb = a.support_polygon(), b.support_polygon()
    assert pa.empty == pb.empty and pa.bounded == pb.bounded
    if pa.bounded and not pa.empty:
        assert abs(pa.area - pb.area) <= 1e-7 * max(1.0, pa.area)
    for method in ("ipr", "lp"):
        np.testing.assert_array_equal(
            build_model(permuted, method, generators).check(coms).equilibrium[far],
            ra.equilibrium[far], err_msg=method)


# ---------------------------------------------- translation and yaw invariance

@SETTINGS
@given(seed=seeds, contacts=contact_counts, generators=generator_counts, friction=frictions,
       angle=st.floats(-np.pi, np.pi), dx=st.floats(-1e3, 1e3), dy=st.floats(-1e3, 1e3),
       dz=st.floats(-5.0, 5.0), emax=st.sampled_from([0.0, 3.0]))
def test_the_polygon_moves_with_a_translated_and_yawed_stance(seed, contacts, generators,
                                                              friction, angle, dx, dy, dz,
                                                              emax):
    """Rotate the whole stance (points, normals and tangents) about z and translate it:
    the support polygon is the image of the original (vertices, area, boundedness), and
    the image of every CoM keeps its verdict."""
    stance, coms, _ = draw_stance(seed, contacts, friction)
    R, t = yaw(angle), np.array([dx, dy, dz])
    moved = contact_set(stance, stance.points @ R.T + t, stance.normals @ R.T,
                        stance.tangents @ R.T)
    original = build_model(stance.contact_set(), "pp", generators, emax)
    image = build_model(moved, "pp", generators, emax)
    moved_coms = coms @ R.T + t
    ro, ri = original.check(coms), image.check(moved_coms)
    np.testing.assert_allclose(ri.margin, ro.margin, atol=1e-6)
    far = np.abs(ro.margin) > 1e-5
    np.testing.assert_array_equal(ri.equilibrium[far], ro.equilibrium[far])
    po, pi = original.support_polygon(), image.support_polygon()
    assert po.empty == pi.empty and po.bounded == pi.bounded
    if po.bounded and not po.empty and po.vertices.shape[0] >= 3:
        assert abs(po.area - pi.area) <= 1e-6 * max(1.0, po.area)
        expected = po.vertices @ R[:2, :2].T + t[:2]
        assert S.polygon_hausdorff(expected, pi.vertices) <= 1e-6
        # still counter-clockwise
        assert S.polygon_area(pi.vertices) > 0
    for method in ("ipr", "ip", "lp"):
        got = build_model(moved, method, generators, emax).check(moved_coms)
        np.testing.assert_array_equal(got.equilibrium[far], ro.equilibrium[far],
                                      err_msg=method)


@settings(SETTINGS, max_examples=12)
@given(seed=seeds, contacts=st.sampled_from([2, 3]), friction=st.sampled_from([2.0, 5.0, 50.0]))
def test_incremental_methods_agree_on_unbounded_high_friction_regions(seed, contacts,
                                                                     friction):
    """High friction often gives unbounded (wedge, half-plane) regions, where Y_out has
    virtual edges; ipr once built its inner polygon from them and accepted CoMs ~100 m
    outside Y."""
    stance, coms, _ = draw_stance(seed, contacts, friction)
    cs = stance.contact_set()
    pp = build_model(cs, "pp", 8).check(coms)
    far = np.abs(pp.margin) > FAR
    for method in ("ipr", "ip"):
        got = build_model(cs, method, 8).check(coms)
        np.testing.assert_array_equal(got.equilibrium[far], pp.equilibrium[far], err_msg=method)
        inside = got.equilibrium & far
        assert np.all(got.margin[inside] <= pp.margin[inside] + 1e-9), method


@settings(derandomize=True, deadline=None, max_examples=25, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=seeds, k=st.integers(1, 8), log_scale=st.floats(-3, 1), flat=st.booleans(),
       upward=st.booleans(), per_point=st.booleans(), generators=st.sampled_from([3, 4, 6, 8]),
       emax=st.sampled_from([0.0, 0.0, 0.5, 20.0, 300.0]))
def test_arbitrary_point_stances_never_crash_and_agree_with_the_reference(
        seed, k, log_scale, flat, upward, per_point, generators, emax):
    """Unstructured stances (any normals, 1-8 points from 1 mm to 10 m apart, friction
    1e-2..30, per point or not): every method answers or raises EquilibriumError, and
    every answer away from pp's boundary equals scipy's LP."""
    from robust_equilibrium_ros import EquilibriumError

    rng = np.random.default_rng(seed)
    scale = 10.0 ** log_scale
    points = rng.normal(size=(k, 3)) * scale
    if flat:
        points[:, 2] = 0.0
    normals = rng.normal(size=(k, 3))
    if upward:
        normals[:, 2] = np.abs(normals[:, 2]) + rng.uniform(0, 3)
    tangents = rng.normal(size=(k, 3))
    mu = 10 ** rng.uniform(-2, 1.5, size=k) if per_point else float(10 ** rng.uniform(-2, 1.5))
    coms = rng.normal(size=(30, 2)) * 1.5 * scale + points[:, :2].mean(axis=0)
    cs = ContactSet(points, normals, friction=mu, tangents=tangents)
    answers = {}
    for method in ("pp", "lp", "ip", "ipr"):
        try:
            answers[method] = build_model(cs, method, generators, emax).check(coms)
        except EquilibriumError:
            pass
    if "pp" not in answers:
        return
    far = np.abs(answers["pp"].margin) > 1e-6 * max(1.0, scale)
    try:
        truth = S.ReferenceLP(points, normals, tangents, mu, generators,
                              emax=emax).feasible_many(coms[far])
    except RuntimeError:      # scipy's HiGHS gave up: no independent truth
        return
    for method, result in answers.items():
        np.testing.assert_array_equal(result.equilibrium[far], truth, err_msg=method)
