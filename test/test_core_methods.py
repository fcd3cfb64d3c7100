"""The equilibrium methods lp, pp, qf (and every registered method on flat ground).

Specifications, each checked against an independent computation: the convex hull of the
contact points (flat ground, hand-derived robust shrink), a scipy linprog formulation of
eq. (5) written in stances.py, the LP support function of the region, or the other
method. Random stances are seeded (stances.random_suite).
"""
import numpy as np
import pytest
from scipy.spatial import ConvexHull

from robust_equilibrium_ros import ContactSet, available_methods, build_model

import stances as S

FAR = 1e-6          # [m] CoMs closer than this to the pp boundary are not compared
GENERATORS = (4, 8)
POLYGON_METHODS = ("pp", "qf")


def disagreement_report(mask, suite, label):
    rows, cols = np.nonzero(mask)
    lines = [f"{label}: {rows.size} disagreements"]
    for r, c in list(zip(rows, cols))[:5]:
        stance, coms = suite[r]
        lines.append(f"  stance {r} com {c} = {coms[c, :2].tolist()}; points="
                     f"{stance.points.tolist()} normals={stance.normals.tolist()} "
                     f"friction={stance.friction.tolist()}")
    return "\n".join(lines)


# ---------------------------------------------------------------------- API basics

def test_build_model_rejects_bad_arguments():
    cs = S.flat_biped().contact_set()
    with pytest.raises(ValueError, match="method"):
        build_model(cs, "magic")
    for method in ("lp", "pp"):
        with pytest.raises(ValueError, match="generators"):
            build_model(cs, method, generators=2)
        with pytest.raises(ValueError, match="emax"):
            build_model(cs, method, emax=-1.0)
        with pytest.raises(ValueError, match="emax"):
            build_model(cs, method, emax=np.nan)


def test_registry_lists_the_core_methods():
    assert {"lp", "pp", "qf"} <= set(available_methods())


@pytest.mark.parametrize("method", ["lp", "pp", "qf"])
def test_check_accepts_xy_or_xyz_and_validates_coms(method):
    model = build_model(S.flat_biped().contact_set(), method, 4)
    xy = np.array([[0.07, 0.0], [1.0, 1.0], [0.0, 0.12]])
    a = model.check(xy)
    b = model.check(np.column_stack([xy, [0.3, 1.0, 7.0]]))   # c_z is irrelevant (eq. 3)
    np.testing.assert_array_equal(a.equilibrium, b.equilibrium)
    np.testing.assert_array_equal(np.isnan(a.margin), np.isnan(b.margin))
    assert a.equilibrium.tolist() == [True, False, True]
    assert a.equilibrium.dtype == bool and a.margin.shape == (3,)
    empty = model.check(np.zeros((0, 3)))
    assert empty.equilibrium.shape == (0,) and empty.margin.shape == (0,)
    for bad in ([[np.nan, 0, 0]], [[0, np.inf]], np.zeros((2, 4)), "x"):
        with pytest.raises(ValueError, match="coms"):
            model.check(bad)


def test_lp_gives_no_margin():
    result = build_model(S.flat_biped().contact_set(), "lp", 4).check([[0.07, 0.0], [2, 2]])
    assert np.all(np.isnan(result.margin))


# ------------------------------------------------------------------- flat ground

def flat_stances():
    """Flat-ground stances (all points at one height, vertical normals)."""
    out = {"biped": S.flat_biped(), "biped_high_mu": S.flat_biped(z=0.0, friction=1.0)}
    yaw = [S.rotation_about([0, 0, 1], a) for a in (0.0, 0.5, -0.8, 1.9)]
    out["four_feet_z0.3"] = S.rectangles_stance(
        [[0.3, 0.2, 0.3], [-0.25, 0.3, 0.3], [-0.3, -0.2, 0.3], [0.25, -0.3, 0.3]], yaw,
        friction=[0.3] * 8 + [0.6] * 8)
    tri = np.array([[0.0, 0.0, 0.1], [0.5, 0.1, 0.1], [0.2, 0.4, 0.1]])
    out["three_points"] = S.Stance(tri, np.tile([0, 0, 1.0], (3, 1)),
                                   np.tile([1.0, 0, 0], (3, 1)), np.full(3, 0.5))
    return out


FLAT = flat_stances()


def grid_over(points, n=25, grow=0.1):
    low, high = points[:, :2].min(0) - grow, points[:, :2].max(0) + grow
    gx, gy = np.meshgrid(np.linspace(low[0], high[0], n), np.linspace(low[1], high[1], n))
    return np.column_stack([gx.ravel(), gy.ravel()])


@pytest.mark.parametrize("name", sorted(FLAT))
@pytest.mark.parametrize("generators", GENERATORS)
@pytest.mark.parametrize("method", available_methods())
def test_flat_ground_region_is_the_convex_hull(name, generators, method):
    stance = FLAT[name]
    grid = grid_over(stance.points)
    truth = S.signed_distance_to_hull(stance.points[:, :2], grid)
    model = build_model(stance.contact_set(), method, generators)
    result = model.check(grid)
    far = np.abs(truth) > FAR
    assert far.sum() > 0.9 * grid.shape[0]
    wrong = far & (result.equilibrium != (truth > 0))
    assert not wrong.any(), f"{method} wrong at {grid[wrong][:5].tolist()}"
    if method in POLYGON_METHODS:
        np.testing.assert_allclose(result.margin, truth, atol=1e-9)
        polygon = model.support_polygon()
        hull = ConvexHull(stance.points[:, :2])
        assert not polygon.empty and polygon.bounded
        assert polygon.unbounded_directions.shape[0] == 0
        assert S.hausdorff(polygon.vertices, stance.points[hull.vertices, :2]) < 1e-9
        assert polygon.area == pytest.approx(hull.volume, rel=1e-9)


def test_flat_ground_two_points_region_is_the_segment():
    # two point contacts: the hull degenerates to the segment between them
    pts = np.array([[0.0, 0.0, 0.0], [0.4, 0.3, 0.0]])
    stance = S.Stance(pts, np.tile([0, 0, 1.0], (2, 1)), np.tile([1.0, 0, 0], (2, 1)),
                      np.full(2, 0.5))
    coms = np.array([[0.2, 0.15], [0.1, 0.075], [0.2, 0.25], [0.8, 0.6], [-0.3, 0.4]])
    off = [0.0, 0.0, 0.08, 0.5, 0.5]         # distances to the segment, by hand
    for method in ("lp", "pp", "qf"):
        result = build_model(stance.contact_set(), method, 4).check(coms)
        assert result.equilibrium.tolist() == [True, True, False, False, False], method
        if method != "lp":
            np.testing.assert_allclose(result.margin, -np.array(off), atol=1e-9)
            assert build_model(stance.contact_set(), method, 4).support_polygon().area \
                == pytest.approx(0.0, abs=1e-12)


def robust_flat_region(stance, emax):
    """Hand-derived robust region on flat ground (Section V-B): f_i - l_i in the cone
    forces f_iz >= l_i = emax (sqrt 2 + mu_i) / mu_i, and (tangential forces summing to
    zero at one height) c = sum_i f_iz p_i / W. So the region is
    sum_i l_i p_i / W + (1 - sum_i l_i / W) Hull(p), empty when sum_i l_i > W."""
    W = stance.mass * S.GRAVITY
    l = emax * (np.sqrt(2) + stance.friction) / stance.friction
    ratio = 1 - l.sum() / W
    centre = (l[:, None] * stance.points[:, :2]).sum(0) / W
    return centre, ratio


@pytest.mark.parametrize("name", ["biped", "four_feet_z0.3"])
@pytest.mark.parametrize("generators", GENERATORS)
def test_flat_ground_robust_region_is_the_shrunk_hull(name, generators):
    stance = FLAT[name]
    W = stance.mass * S.GRAVITY
    emax_empty = W / np.sum((np.sqrt(2) + stance.friction) / stance.friction)
    grid = grid_over(stance.points, n=15)
    for emax in (0.1 * emax_empty, 0.5 * emax_empty, 0.9 * emax_empty):
        centre, ratio = robust_flat_region(stance, emax)
        corners = centre + ratio * stance.points[:, :2]
        truth = S.signed_distance_to_hull(corners, grid)
        far = np.abs(truth) > FAR
        pp = build_model(stance.contact_set(), "pp", generators, emax)
        lp = build_model(stance.contact_set(), "lp", generators, emax)
        polygon = pp.support_polygon()
        hull = ConvexHull(corners)
        assert S.hausdorff(polygon.vertices, corners[hull.vertices]) < 1e-8
        assert polygon.area == pytest.approx(hull.volume, rel=1e-7)
        for model in (pp, lp):
            verdict = model.check(grid).equilibrium
            assert np.array_equal(verdict[far], truth[far] > 0), (model.name, emax)
    # beyond the threshold no CoM is robustly balanced
    pp = build_model(stance.contact_set(), "pp", generators, 1.05 * emax_empty)
    assert pp.support_polygon().empty
    assert not pp.check(grid).equilibrium.any()
    assert not build_model(stance.contact_set(), "lp", generators,
                           1.05 * emax_empty).check(grid[::10]).equilibrium.any()


# ---------------------------------------------------- random sloped, non-coplanar

@pytest.mark.parametrize("generators", GENERATORS)
@pytest.mark.parametrize("contacts", [2, 4])
def test_lp_and_pp_agree_on_random_stances(contacts, generators):
    suite = S.random_suite(contacts)
    answers = S.suite_answers(contacts, generators)
    pp_eq, pp_margin = answers["pp"]
    lp_eq, _ = answers["lp"]
    assert pp_eq.shape == (S.SUITE_STANCES, S.SUITE_COMS)
    far = np.abs(pp_margin) > FAR
    wrong = far & (pp_eq != lp_eq)
    assert not wrong.any(), disagreement_report(wrong, suite, f"lp vs pp, m={generators}")
    # the suite is not trivial: many balanced and many unbalanced CoMs, few near-boundary
    assert pp_eq[far].sum() > 1000 and (~pp_eq[far]).sum() > 1000
    assert far.mean() > 0.99
    # varied geometry: non-coplanar, sloped, and (bipeds) some stances with no region
    empty = [shared_model(s, "pp", generators).support_polygon().empty for s, _ in suite]
    assert sum(empty) < len(suite) // 2
    if contacts == 2:
        assert sum(empty) > 0


def shared_model(stance, method, generators, emax=0.0):
    return S.shared_model(stance, method, generators, emax)


@pytest.mark.parametrize("generators", GENERATORS)
@pytest.mark.parametrize("emax", [0.0, 4.0])
def test_pp_matches_an_independent_lp(generators, emax):
    """pp verdicts equal those of scipy's linprog on eq. (5) (robust per Section V)."""
    suite = S.random_suite(2)[:25]
    compared = positives = 0
    for index, (stance, coms) in enumerate(suite):
        coms = coms[:20]
        result = shared_model(stance, "pp", generators, emax).check(coms)
        reference = S.ReferenceLP.of(stance, generators, emax)
        far = np.abs(result.margin) > FAR
        truth = reference.feasible_many(coms[far])
        assert np.array_equal(result.equilibrium[far], truth), \
            f"stance {index}: pp {result.equilibrium[far]} vs reference {truth}"
        compared += far.sum()
        positives += truth.sum()
    assert compared > 450 and positives > (30 if emax == 0 else 10)


@pytest.mark.parametrize("generators", GENERATORS)
@pytest.mark.parametrize("emax", [0.0, 4.0])
def test_pp_polygon_is_the_region_by_its_support_function(generators, emax):
    """For every direction a, max over the region of a.c (an LP in forces and c, written
    independently) equals max over pp's vertices of a.c; empty iff that LP is infeasible."""
    directions = np.column_stack([np.cos(np.linspace(0, 2 * np.pi, 12, endpoint=False)),
                                  np.sin(np.linspace(0, 2 * np.pi, 12, endpoint=False))])
    seen_nonempty = 0
    for index, (stance, _) in enumerate(S.random_suite(2)[:20]):
        polygon = shared_model(stance, "pp", generators, emax).support_polygon()
        reference = S.ReferenceLP.of(stance, generators, emax)
        values = np.array([reference.support(a) for a in directions])
        if polygon.empty:
            assert np.all(values == -np.inf), f"stance {index}: pp empty, LP finds a CoM"
            continue
        assert np.all(np.isfinite(values)), f"stance {index}: LP finds no CoM, pp does"
        assert polygon.bounded and np.all(values < 1e3 - 1)
        seen_nonempty += 1
        expected = (polygon.vertices @ directions.T).max(axis=0)
        np.testing.assert_allclose(values, expected, atol=1e-6, err_msg=f"stance {index}")
    assert seen_nonempty >= 10


@pytest.mark.parametrize("generators", GENERATORS)
def test_pp_margin_is_the_exact_signed_distance(generators):
    suite = S.random_suite(2)
    _, pp_margin = S.suite_answers(2, generators)["pp"]
    checked = 0
    for index, (stance, coms) in enumerate(suite):
        polygon = shared_model(stance, "pp", generators).support_polygon()
        if polygon.empty:
            assert np.all(pp_margin[index] == -np.inf)
            continue
        assert polygon.bounded and polygon.vertices.shape[0] >= 3
        truth = S.signed_distance_to_hull(polygon.vertices, coms)
        np.testing.assert_allclose(pp_margin[index], truth, atol=1e-9,
                                   err_msg=f"stance {index}")
        checked += 1
    assert checked > 100


@pytest.mark.parametrize("generators", GENERATORS)
@pytest.mark.parametrize("contacts", [2, 4])
def test_pp_margin_is_exact_on_and_next_to_the_boundary(contacts, generators):
    """CoMs on pp's own boundary (vertices, points along edges) have margin ~0, and the
    same pushed 1e-8 m out or in have margin -/+1e-8, as an independent hull distance
    says; near-parallel edges must not confuse the exterior distance."""
    checked = 0
    for index, (stance, _) in enumerate(S.random_suite(contacts)[:100]):
        model = shared_model(stance, "pp", generators)
        polygon = model.support_polygon()
        if polygon.empty or polygon.vertices.shape[0] < 3:
            continue
        v = polygon.vertices
        w = np.roll(v, -1, axis=0)
        edge = w - v
        length = np.linalg.norm(edge, axis=1)
        use = length > 1e-6
        outward = np.column_stack([edge[:, 1], -edge[:, 0]])[use] / length[use, None]
        # along each edge: its middle, and 1e-7 .. 1e-6 m from either end (where two
        # nearly parallel edges meet, rounding decides which one is 'most violated')
        unit = edge[use] / length[use, None]
        along = np.vstack([v[use] + 0.5 * edge[use]]
                          + [v[use] + d * unit for d in (1e-7, 3e-7, 1e-6)]
                          + [w[use] - d * unit for d in (1e-7, 3e-7, 1e-6)])
        normal = np.vstack([outward] * 7)
        on = np.vstack([v, along])
        out = along + 1e-8 * normal
        inward = along - 1e-8 * normal
        coms = np.vstack([on, out, inward])
        margin = model.check(coms).margin
        truth = S.signed_distance_to_hull(v, coms)
        np.testing.assert_allclose(margin, truth, atol=1e-9, rtol=0, err_msg=f"stance {index}")
        assert np.all(np.abs(margin[:len(on)]) <= 1e-9)
        checked += 1
    assert checked > 30


@pytest.mark.parametrize("generators", GENERATORS)
def test_support_polygon_vertices_are_convex_and_counter_clockwise(generators):
    for index, (stance, _) in enumerate(S.random_suite(2)):
        polygon = shared_model(stance, "pp", generators).support_polygon()
        if polygon.empty:
            assert polygon.vertices.shape[0] == 0 and polygon.area == 0.0
            continue
        v = polygon.vertices
        edges = np.roll(v, -1, axis=0) - v
        turn = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
        assert np.all(turn > -1e-12), f"stance {index}: not convex/CCW"
        assert S.polygon_area(v) > 0
        hull = ConvexHull(v)
        assert len(hull.vertices) == len(v), f"stance {index}: duplicate or inner vertices"
        assert polygon.area == pytest.approx(hull.volume, rel=1e-9)
        # every edge row of the face form is tight on the boundary, none cuts a vertex
        assert np.all(v @ polygon.normals.T <= polygon.offsets + 1e-9)


# ------------------------------------------------------------------------ robust

EMAX_STEPS = (0.0, 4.0, 8.0)   # [N]; 8 points at mu 0.3 empty a flat region at 11.6 N
ROBUST_STANCES = 60


@pytest.mark.parametrize("generators", GENERATORS)
def test_robust_lp_and_pp_agree(generators):
    suite = S.random_suite(2)[:ROBUST_STANCES]
    answers = S.suite_answers(2, generators, 4.0, count=ROBUST_STANCES)
    pp_eq, pp_margin = answers["pp"]
    far = np.abs(pp_margin) > FAR
    wrong = far & (pp_eq != answers["lp"][0])
    assert not wrong.any(), disagreement_report(wrong, suite, "robust lp vs pp")
    assert pp_eq.sum() > 200


@pytest.mark.parametrize("generators", GENERATORS)
def test_robust_region_shrinks_with_emax(generators):
    """Nested regions: larger emax never accepts more, and every signed distance drops."""
    previous = None
    for emax in EMAX_STEPS:
        eq, margin = S.suite_answers(2, generators, emax, count=ROBUST_STANCES,
                                     methods=("pp",))["pp"]
        if previous is not None:
            assert not (eq & ~previous[0]).any(), f"emax={emax} accepts more"
            assert np.all(margin <= previous[1] + 1e-9), f"emax={emax} margin grows"
        previous = (eq, margin)
    # and strictly: robustness removes CoMs that were balanced
    plain = S.suite_answers(2, generators, 0.0)["pp"][0][:ROBUST_STANCES]
    assert previous[0].sum() < 0.9 * plain.sum()
    # polygon inclusion: every robust vertex lies in the plain polygon
    for stance, _ in S.random_suite(2)[:ROBUST_STANCES]:
        robust = shared_model(stance, "pp", generators, EMAX_STEPS[-1]).support_polygon()
        plain_polygon = shared_model(stance, "pp", generators).support_polygon()
        if not robust.empty:
            assert np.all(plain_polygon.signed_distance(robust.vertices) >= -1e-9)


@pytest.mark.parametrize("generators", GENERATORS)
@pytest.mark.parametrize("emax", [0.0, 4.0])
def test_more_friction_never_shrinks_the_region(generators, emax):
    suite = S.random_suite(2)[:ROBUST_STANCES]
    grew = 0
    for index, (stance, coms) in enumerate(suite):
        base = shared_model(stance, "pp", generators, emax).check(coms)
        for friction in ((stance.friction * 1.5) if index % 2 else (stance.friction + 0.2),):
            more = build_model(stance.contact_set(friction=friction), "pp", generators, emax)
            result = more.check(coms)
            assert not (base.equilibrium & ~result.equilibrium).any(), f"stance {index}"
            assert np.all(result.margin >= base.margin - 1e-9), f"stance {index}"
            grew += int((result.margin > base.margin + 1e-6).any())
    assert grew > ROBUST_STANCES // 2


# ---------------------------------------------------------------------------- qf

def test_qf_accepted_coms_are_in_equilibrium_with_64_generators():
    """Section IV-B: on quasi-flat stances, c_xy in Hull(p_xy) is sufficient. Checked
    with an independent linprog of eq. (5) with 64-sided inner pyramids."""
    accepted = 0
    for index, (stance, coms) in enumerate(S.quasi_flat_suite()[:30]):
        assert stance.contact_set().is_quasi_flat()
        result = build_model(stance.contact_set(), "qf", 8).check(coms)
        take = np.flatnonzero(result.equilibrium)[:12]
        reference = S.ReferenceLP.of(stance, 64)
        ok = reference.feasible_many(coms[take])
        assert ok.all(), f"stance {index}: qf accepts {coms[take][~ok][:3].tolist()}"
        accepted += take.size
    assert accepted > 250


def test_qf_margin_is_the_signed_distance_to_the_hull():
    for stance, coms in S.quasi_flat_suite():
        result = build_model(stance.contact_set(), "qf", 4).check(coms)
        truth = S.signed_distance_to_hull(stance.points[:, :2], coms)
        np.testing.assert_allclose(result.margin, truth, atol=1e-9)
        clear = np.abs(truth) > 1e-9
        assert np.array_equal(result.equilibrium[clear], truth[clear] > 0)


def test_qf_refuses_non_quasi_flat_stances():
    # one foot tilted 20 degrees, mu = 0.3 (atan 0.3 = 16.7 degrees)
    tilt = S.rotation_about([1, 0, 0], np.radians(20))
    stance = S.rectangles_stance([[0, 0.1, 0], [0, -0.1, 0]], [np.eye(3), tilt], 0.3)
    with pytest.raises(ValueError, match="quasi-flat"):
        build_model(stance.contact_set(), "qf", 8)
    # with mu = 0.5 (26.6 degrees) the same stance is quasi-flat
    build_model(stance.contact_set(friction=0.5), "qf", 8)
    refused = 0
    for stance, _ in S.random_suite(2)[:40]:
        if not stance.contact_set().is_quasi_flat():
            with pytest.raises(ValueError):
                build_model(stance.contact_set(), "qf", 4)
            refused += 1
    assert refused > 5


def test_qf_refuses_robust_requests():
    with pytest.raises(ValueError, match="emax"):
        build_model(S.flat_biped().contact_set(), "qf", 8, emax=1.0)


# ----------------------------------------------------------- empty and unbounded

@pytest.mark.parametrize("name", ["one_45deg", "two_45deg", "one_wall"])
@pytest.mark.parametrize("generators", GENERATORS)
def test_stance_that_cannot_hold_gravity_has_an_empty_region(name, generators):
    stance = S.sloped_stances_that_cannot_hold_gravity()[name]
    # independent: even the force rows of eq. (5) alone are infeasible
    assert not S.ReferenceLP.of(stance, generators).forces_only_feasible()
    coms = grid_over(stance.points, n=7, grow=0.5)
    pp = build_model(stance.contact_set(), "pp", generators)
    polygon = pp.support_polygon()
    assert polygon.empty and polygon.vertices.shape[0] == 0
    result = pp.check(coms)
    assert not result.equilibrium.any()
    assert np.all(result.margin < 0)
    assert not build_model(stance.contact_set(), "lp", generators).check(coms).equilibrium.any()
    with pytest.raises(ValueError):
        build_model(stance.contact_set(), "qf", generators)


@pytest.mark.parametrize("friction", [0.5, 1.0, 1.5])
@pytest.mark.parametrize("generators", GENERATORS)
def test_squeezing_two_facing_walls_balances_every_com(friction, generators):
    """By squeezing harder, friction on the two rectangles can carry any weight and any
    moment: the region is the whole plane (the LP support is at its cap everywhere)."""
    stance = S.facing_walls(friction)
    reference = S.ReferenceLP.of(stance, generators)
    for a in ([1, 0], [-1, 0], [0, 1], [0, -1]):
        assert reference.support(a, cap=1e3) == pytest.approx(1e3)
    far = np.array([[30.0, -40.0], [-100.0, 5.0], [0.0, 0.0], [1.5, 60.0]])
    assert reference.feasible_many(far).all()
    pp = build_model(stance.contact_set(), "pp", generators)
    polygon = pp.support_polygon()
    assert not polygon.empty and not polygon.bounded
    assert polygon.unbounded_directions.shape[0] > 0
    assert polygon.area == np.inf
    result = pp.check(far)
    assert result.equilibrium.all() and np.all(result.margin > 0)
    assert build_model(stance.contact_set(), "lp", generators).check(far).equilibrium.all()


@pytest.mark.parametrize("generators", GENERATORS)
def test_facing_point_contacts_give_an_unbounded_line(generators):
    stance = S.facing_point_contacts()
    reference = S.ReferenceLP.of(stance, generators)
    assert reference.support([1, 0]) == pytest.approx(1e3)
    assert reference.support([-1, 0]) == pytest.approx(1e3)
    assert reference.support([0, 1]) == pytest.approx(0.0, abs=1e-9)
    assert reference.support([0, -1]) == pytest.approx(0.0, abs=1e-9)
    coms = np.array([[0.0, 0.0], [3.0, 0.0], [-40.0, 0.0], [0.0, 0.01], [5.0, -0.2]])
    pp = build_model(stance.contact_set(), "pp", generators)
    polygon = pp.support_polygon()
    assert not polygon.empty and not polygon.bounded
    directions = polygon.unbounded_directions
    assert directions.shape == (2, 2)
    np.testing.assert_allclose(sorted(directions[:, 0]), [-1.0, 1.0], atol=1e-9)
    result = pp.check(coms)
    assert result.equilibrium.tolist() == [True, True, True, False, False]
    np.testing.assert_allclose(result.margin[3:], [-0.01, -0.2], atol=1e-9)
    lp = build_model(stance.contact_set(), "lp", generators).check(coms)
    assert lp.equilibrium.tolist() == [True, True, True, False, False]


# ------------------------------------------------------------------- regressions

def test_lp_warm_start_regression():
    """HiGHS once ended a warm-started solve in status 'Unknown' on this sequence and lp
    raised EquilibriumError; a fresh model answers every CoM (all infeasible here)."""
    points = np.array([
        [0.40468688278249754, 0.18668622733767526, 0.1842469759382111],
        [0.23149760246228665, 0.28649002562639253, 0.17756303777927734],
        [0.18156005145802678, 0.19985189481007803, 0.17783742500953464],
        [0.3547493317782377, 0.10004809652136078, 0.1845213631684684],
        [-0.24345123920091635, -0.4878750312866258, 0.29961418529150763],
        [-0.05658917724212095, -0.5576239694163732, 0.3143673351341683],
        [-0.02130267554692758, -0.46420554789390556, 0.3090889529610312],
        [-0.20816473750572298, -0.39445660976415825, 0.29433580311837054]])
    n1 = [-0.027584951040013, 0.01906502148291955, 0.9994376395913733]
    n2 = [-0.05050272095832496, 0.075345821180572, 0.9958777447088728]
    t1 = [0.8659464016010544, -0.4990189914435863, 0.0334196907946688]
    t2 = [-0.9343103097939769, 0.3487446906487366, -0.07376574921330346]
    stance = ContactSet(points, [n1] * 4 + [n2] * 4, 0.3, 54.0, [t1] * 4 + [t2] * 4)
    coms = np.array([[-0.02523808616162831, -0.3856668086263509],
                     [-0.10709053619229059, -0.6331759647089793],
                     [0.3501201696152715, -0.5310929858859794],
                     [0.32050655523390836, 0.37145641474229285],
                     [-0.3301190739196221, -0.2778838301255453]])
    model = build_model(stance, "lp", 4)
    verdicts = [bool(model.check(c[None]).equilibrium[0]) for c in coms]
    reference = S.ReferenceLP(points, [n1] * 4 + [n2] * 4, [t1] * 4 + [t2] * 4, 0.3, 4)
    assert verdicts == reference.feasible_many(coms).tolist()


def test_pp_near_degenerate_polygon_regression():
    """Clipping nearly parallel edges left a 1e-9 m backward piece whose line once cut
    the whole region off (pp accepted 0 of the 28 balanced CoMs)."""
    stance, coms = S.random_suite(2)[96]
    friction = stance.friction + 0.2
    result = build_model(stance.contact_set(friction=friction), "pp", 8).check(coms)
    truth = S.ReferenceLP.of(stance, 8, friction=friction).feasible_many(coms)
    far = np.abs(result.margin) > FAR
    assert truth.sum() > 20
    assert np.array_equal(result.equilibrium[far], truth[far])


def test_pp_cdd_retry_regression():
    """cdd (floating point) fails on this 4-rectangle stance with 8 generators; the first
    retry (generators perturbed by 1e-9) then 'succeeded' with 251 of 1263 facets, a
    region 5 cm too large on one side, and pp accepted CoMs that lp refuses."""
    stance, coms = S.random_suite(4)[17]
    result = build_model(stance.contact_set(), "pp", 8).check(coms)
    truth = S.ReferenceLP.of(stance, 8).feasible_many(coms)
    far = np.abs(result.margin) > FAR
    assert np.array_equal(result.equilibrium[far], truth[far])


# ------------------------------------------------------- outer pyramids, counters

@pytest.mark.parametrize("generators", GENERATORS)
def test_outer_linearization_contains_the_inner_one(generators):
    """inner pyramid <= true cone <= outer pyramid, so the regions nest the same way;
    lp and pp agree with the outer pyramids too."""
    grew = 0
    for index, (stance, coms) in enumerate(S.random_suite(2)[:30]):
        inner = shared_model(stance, "pp", generators).check(coms)
        outer_pp = build_model(stance.contact_set(), "pp", generators, linearization="outer")
        outer = outer_pp.check(coms)
        assert np.all(outer.margin >= inner.margin - 1e-9), f"stance {index}"
        grew += int(np.any(outer.margin > inner.margin + 1e-6))
        lp = build_model(stance.contact_set(), "lp", generators, linearization="outer")
        far = np.abs(outer.margin) > FAR
        assert np.array_equal(lp.check(coms[far]).equilibrium, outer.equilibrium[far])
    assert grew > 10


def test_lp_counts_one_lp_per_com_and_pp_none():
    stance, coms = S.random_suite(2)[0]
    lp = build_model(stance.contact_set(), "lp", 4)
    before = lp.stats.lps
    lp.check(coms[:7])
    assert lp.stats.lps - before == 7
    pp = build_model(stance.contact_set(), "pp", 4)
    assert pp.stats.build_seconds > 0
    before = pp.stats.lps
    pp.check(coms)
    assert pp.stats.lps == before
