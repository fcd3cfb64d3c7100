"""Odd stance and CoM inputs to the core: each gets a ValueError naming the field or a
correct answer, never a crash, a hang or a wrong verdict (issue 5, item 1, core part).
The ContactSet's own refusals (every stance field named) are test_core_contacts.py's.

Expected values are hand-derived (flat contacts: the region is the contacts' hull,
whatever the mass, gravity and friction; a single vertical-normal point holds the weight
only above itself; a cone leaning more than atan(mu) cannot hold it) or come from the
independent scipy LP of test/stances.py, or from a transformation of the stance
(translation: same verdicts for translated CoMs). Numerical failure in the LP or in cdd
must surface as EquilibriumError, never as a guessed verdict.
"""
import numpy as np
import pytest

import robust_equilibrium_ros.methods.pp_cdd as pp_module
from robust_equilibrium_ros import ContactSet, EquilibriumError, build_model
from robust_equilibrium_ros.solvers import LPSolution, LPStatus
from robust_equilibrium_ros.solvers.problem import LinearProgram

import stances as S

ALL = ("lp", "pp", "ip", "ipr", "qf")
GENERAL = ("lp", "pp", "ip", "ipr")          # qf refuses non-quasi-flat stances, emax > 0
UP = np.array([0.0, 0.0, 1.0])
EX = np.array([1.0, 0.0, 0.0])
SQUARE = np.array([[0.1, 0.1, 0.0], [-0.1, 0.1, 0.0], [-0.1, -0.1, 0.0], [0.1, -0.1, 0.0]])
# (xy, inside the 0.2 m square?) all at least 1 mm from its boundary
SQUARE_COMS = np.array([[0.0, 0.0], [0.05, 0.02], [0.099, -0.099], [-0.098, 0.0],
                        [0.3, 0.0], [0.101, 0.0], [0.0, -0.2], [0.15, 0.15]])
SQUARE_TRUTH = np.array([True, True, True, True, False, False, False, False])


def flat_square(**kwargs):
    return ContactSet(SQUARE, np.tile(UP, (4, 1)), tangents=np.tile(EX, (4, 1)), **kwargs)


def verdicts(stance, method, coms, **kwargs):
    result = build_model(stance, method, **kwargs).check(coms)
    assert result.equilibrium.dtype == bool and result.equilibrium.shape == (len(coms),)
    assert result.margin.shape == (len(coms),)
    return result


def raises_naming(field):
    return pytest.raises(ValueError, match=rf"\b{field}\b")


# ------------------------------------------------------------- NaN / inf anywhere

@pytest.mark.parametrize("method", ALL)
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_coms_name_coms_and_leave_the_model_usable(method, bad):
    model = build_model(flat_square(), method)
    coms = np.array([[0.0, 0.0, 1.0], [0.01, bad, 1.0]])
    with raises_naming("coms"):
        model.check(coms)
    # the model still answers, and correctly
    np.testing.assert_array_equal(model.check(SQUARE_COMS).equilibrium, SQUARE_TRUTH)


@pytest.mark.parametrize("method", ALL)
def test_a_non_finite_com_z_is_refused_or_ignored_never_answered_wrongly(method):
    """Equilibrium does not depend on c_z (eq. 3): a NaN height may be refused, but an
    answer, if given, must be the right one."""
    model = build_model(flat_square(), method)
    try:
        result = model.check(np.array([[0.0, 0.0, np.nan], [0.3, 0.0, np.inf]]))
    except ValueError as error:
        assert "coms" in str(error)
    else:
        np.testing.assert_array_equal(result.equilibrium, [True, False])


@pytest.mark.parametrize("bad", [np.nan, np.inf, -1.0])
@pytest.mark.parametrize("method", GENERAL)
def test_bad_emax_names_emax(method, bad):
    with raises_naming("emax"):
        build_model(flat_square(), method, emax=bad)


@pytest.mark.parametrize("bad", [2, 0, -4, 2.5, np.nan, np.inf])
@pytest.mark.parametrize("method", ALL)
def test_bad_generator_counts_name_generators(method, bad):
    with raises_naming("generators"):
        build_model(flat_square(), method, generators=bad)


@pytest.mark.parametrize("bad", ["qhull", "", None, 1])
@pytest.mark.parametrize("method", ALL)
def test_bad_projections_name_projection_whatever_the_method(method, bad):
    """build_model checks projection once, for every method (pp takes it, the others
    ignore a good one)."""
    with raises_naming("projection"):
        build_model(flat_square(), method, projection=bad)


# ------------------------------------------------------------------ one point

@pytest.mark.parametrize("method", ALL)
def test_one_vertical_contact_point_holds_the_robot_only_right_above_it(method):
    """Moments about the point: W (c - p) x e_z = 0, so c_xy = p_xy exactly."""
    p = np.array([0.3, -0.2, 0.1])
    stance = ContactSet([p], [UP], tangents=[EX])
    coms = np.array([[0.3, -0.2, 1.0], [0.301, -0.2, 1.0], [0.3, -0.19, 0.5], [0.0, 0.0, 1.0]])
    result = verdicts(stance, method, coms)
    np.testing.assert_array_equal(result.equilibrium, [True, False, False, False])
    assert np.all(result.margin[1:] < 0) or method == "lp"


@pytest.mark.parametrize("method", GENERAL)
def test_one_contact_point_leaning_beyond_its_friction_cone_holds_nothing(method):
    """The single force must be vertical; a normal 45 deg off vertical with mu = 0.3
    (cone half-angle 16.7 deg) cannot give it: the region is empty."""
    normal = np.array([np.sin(np.pi / 4), 0.0, np.cos(np.pi / 4)])
    stance = ContactSet([[0.0, 0.0, 0.0]], [normal], friction=0.3, tangents=[[0, 1.0, 0]])
    result = verdicts(stance, method, np.array([[0.0, 0.0], [0.1, 0.0], [5.0, -3.0]]))
    assert not result.equilibrium.any()
    if method == "pp":
        assert build_model(stance, method).support_polygon().empty


@pytest.mark.parametrize("method", GENERAL)
def test_one_tilted_contact_point_inside_its_cone_holds_the_robot_above_it(method):
    """A normal 10 deg off vertical, mu = 0.5 (26.6 deg): the vertical force is inside
    the 8-sided inner pyramid (its inscribed half-angle is atan(0.5 cos(pi/8)) = 24.8
    deg), so the region is the point itself."""
    normal = np.array([np.sin(np.radians(10)), 0.0, np.cos(np.radians(10))])
    p = np.array([0.5, 0.5, 0.0])
    stance = ContactSet([p], [normal], friction=0.5, tangents=[[0, 1.0, 0]])
    result = verdicts(stance, method, np.array([[0.5, 0.5], [0.5, 0.52], [0.48, 0.5]]))
    np.testing.assert_array_equal(result.equilibrium, [True, False, False])


# ----------------------------------------------------------- duplicated points

@pytest.mark.parametrize("method", ALL)
def test_duplicated_points_change_nothing(method):
    doubled = ContactSet(np.vstack([SQUARE, SQUARE[[0, 2]]]), np.tile(UP, (6, 1)),
                         tangents=np.tile(EX, (6, 1)))
    result = verdicts(doubled, method, SQUARE_COMS)
    np.testing.assert_array_equal(result.equilibrium, SQUARE_TRUTH)
    if method in ("pp", "qf"):
        polygon = build_model(doubled, method).support_polygon()
        assert polygon.area == pytest.approx(0.04, abs=1e-9)


@pytest.mark.parametrize("method", ALL)
def test_all_points_coincident_is_a_single_point_region(method):
    stance = ContactSet(np.zeros((3, 3)), np.tile(UP, (3, 1)), tangents=np.tile(EX, (3, 1)))
    result = verdicts(stance, method, np.array([[0.0, 0.0], [1e-3, 0.0], [0.0, -0.1]]))
    np.testing.assert_array_equal(result.equilibrium, [True, False, False])


# ------------------------------------------------------------- collinear points

@pytest.mark.parametrize("method", ALL)
def test_collinear_flat_points_give_a_segment(method):
    """Flat contacts on the x axis from -0.1 to 0.1: the region is that segment (the
    y-moment balance needs c on the line; the x-range is the hull). CoMs on the line
    beyond the ends are out: they are 0.1 and 0.4 m from the segment."""
    points = np.array([[-0.1, 0.0, 0.0], [0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    stance = ContactSet(points, np.tile(UP, (3, 1)), tangents=np.tile(EX, (3, 1)))
    coms = np.array([[0.0, 0.0], [0.05, 0.0], [-0.09, 0.0], [0.2, 0.0], [-0.5, 0.0],
                     [0.05, 1e-3], [0.0, -0.2]])
    result = verdicts(stance, method, coms)
    np.testing.assert_array_equal(result.equilibrium, [True, True, True] + [False] * 4)
    if method in ("pp", "qf"):
        # exact distances: 0.1 and 0.4 beyond the ends, 1 mm and 0.2 m off the line
        np.testing.assert_allclose(result.margin[3:], [-0.1, -0.4, -1e-3, -0.2], atol=1e-9)


@pytest.mark.parametrize("method", ALL)
def test_collinear_points_along_a_diagonal(method):
    t = np.array([-1.0, 0.0, 0.5, 1.0])[:, None]
    direction = np.array([0.6, 0.8, 0.0])
    points = t * direction
    stance = ContactSet(points, np.tile(UP, (4, 1)), tangents=np.tile(EX, (4, 1)))
    coms = np.array([0.2 * direction, -0.9 * direction, 1.2 * direction, -1.5 * direction,
                     0.2 * direction + [0.8 * 0.01, -0.6 * 0.01, 0]])
    result = verdicts(stance, method, coms)
    np.testing.assert_array_equal(result.equilibrium, [True, True, False, False, False])


# ---------------------------------------------------------------- far away

@pytest.mark.parametrize("offset", [1e3, 1e5, 9e5])
@pytest.mark.parametrize("method", GENERAL)
def test_a_far_stance_answers_like_the_same_stance_at_the_origin(method, offset):
    """Translation invariance with an independent truth: scipy's LP on the stance at the
    origin, CoMs at least 1 mm inside or outside (pp margin at the origin)."""
    rng = np.random.default_rng(7)
    shift = np.array([offset, -0.7 * offset, 0.3 * offset / 1e3])
    for contacts in (2, 4):
        stance = S.random_rectangles_stance(rng, contacts)
        coms = S.com_box(stance.points, 30, rng)
        margin = build_model(stance.contact_set(), "pp").check(coms).margin
        coms = coms[np.abs(margin) > 1e-3]
        truth = S.ReferenceLP.of(stance, 8).feasible_many(coms)
        far = ContactSet(stance.points + shift, stance.normals, stance.friction,
                         tangents=stance.tangents)
        np.testing.assert_array_equal(verdicts(far, method, coms + shift).equilibrium, truth)


@pytest.mark.parametrize("method", ALL)
def test_far_coms_are_out_with_a_negative_margin(method):
    model = build_model(flat_square(), method)
    coms = np.array([[1e9, 0.0], [0.0, -1e12], [1e300, 1e300], [-1e308, 0.0], [0.0, 0.0]])
    with np.errstate(over="ignore", invalid="ignore"):
        result = model.check(coms)
    np.testing.assert_array_equal(result.equilibrium, [False] * 4 + [True])
    if method != "lp":
        assert np.all(result.margin[:4] < 0)
        assert not np.any(np.isnan(result.margin))
    # the model is not damaged by them
    np.testing.assert_array_equal(model.check(SQUARE_COMS).equilibrium, SQUARE_TRUTH)


# -------------------------------------------------------------- friction limits

@pytest.mark.parametrize("friction", [1e-6, 1e-3, 1e3, 1e6])
@pytest.mark.parametrize("method", ALL)
def test_flat_contacts_give_their_hull_at_any_friction(method, friction):
    """Coplanar horizontal contacts: the region is the hull of the points whatever mu
    (with vertical forces only the moments give the hull; tangential forces add no
    moment about a vertical-free axis... and cannot move the region: Section IV)."""
    np.testing.assert_array_equal(
        verdicts(flat_square(friction=friction), method, SQUARE_COMS).equilibrium,
        SQUARE_TRUTH)


def sloped_truth(stance, coms, generators=8, clearance=2e-4):
    """Independent verdicts of CoMs that keep theirs when moved by ``clearance`` in x or
    y (so away from the boundary); None where scipy's LP itself gives up."""
    reference = S.ReferenceLP.of(stance, generators)
    try:
        truth = reference.feasible_many(coms[:, :2])
        moved = [reference.feasible_many(coms[:, :2] + d) for d in
                 ([clearance, 0], [-clearance, 0], [0, clearance], [0, -clearance])]
    except RuntimeError:
        return None, None
    keep = np.all([m == truth for m in moved], axis=0)
    return coms[keep], truth[keep]


@pytest.mark.parametrize("friction", [1e-6, 1e-3, 0.02, 5.0, 50.0])
@pytest.mark.parametrize("method", GENERAL)
def test_extreme_friction_on_sloped_stances_is_right_or_an_equilibrium_error(method, friction):
    """Near-ray cones (mu 1e-6) make LP (5) degenerate; scipy's HiGHS itself returns
    status Unknown there. The model may raise EquilibriumError (the node answers status
    5), but any verdict it gives must be the right one. mu = 5 and 50 give unbounded
    wedge regions (ipr once answered 9/30 of them wrongly, margin ~100 m)."""
    rng = np.random.default_rng(11)
    checked = 0
    for contacts in (2, 3, 4):
        stance = S.random_rectangles_stance(rng, contacts, friction=friction)
        coms, truth = sloped_truth(stance, S.com_box(stance.points, 30, rng))
        if coms is None:
            continue
        try:
            result = verdicts(stance.contact_set(), method, coms)
        except EquilibriumError:
            continue
        np.testing.assert_array_equal(result.equilibrium, truth)
        checked += len(coms)
    if friction >= 1e-3:
        assert checked > 30


# ------------------------------------------------------ mass and gravity extremes

@pytest.mark.parametrize("mass, gravity", [(1e-6, 9.81), (1e9, 9.81), (54.0, 1e-6),
                                           (54.0, 1e3), (1e-3, 1e-3), (1e6, 1e3)])
@pytest.mark.parametrize("method", ALL)
def test_plain_region_does_not_depend_on_mass_or_gravity(method, mass, gravity):
    np.testing.assert_array_equal(
        verdicts(flat_square(mass=mass, gravity=gravity), method, SQUARE_COMS).equilibrium,
        SQUARE_TRUTH)


@pytest.mark.parametrize("mass", [1e-3, 1e7])
@pytest.mark.parametrize("method", GENERAL)
def test_extreme_mass_on_a_sloped_stance_answers_like_the_standard_mass(method, mass):
    """Every equation of (5) is homogeneous in W = m g when emax = 0: the truth is the
    reference LP at 54 kg (the reference's own columns are per unit W, so it is not
    trusted at extreme masses)."""
    rng = np.random.default_rng(5)
    stance = S.random_rectangles_stance(rng, 2)
    coms, truth = sloped_truth(stance, S.com_box(stance.points, 40, rng))
    heavy = stance.contact_set(mass=mass)
    np.testing.assert_array_equal(verdicts(heavy, method, coms).equilibrium, truth)


# -------------------------------------------------------------------- emax

@pytest.mark.parametrize("emax", [1e4, 1e7])
@pytest.mark.parametrize("method", GENERAL)
def test_huge_emax_leaves_an_empty_region(method, emax):
    """l_i = emax (sqrt 2 + mu)/mu n_i: for emax >> m g the shifted apexes alone carry
    more vertical force than the weight, so no force set balances: empty region."""
    model = build_model(flat_square(), method, emax=emax)
    result = model.check(SQUARE_COMS)
    assert not result.equilibrium.any()
    if method != "lp":
        assert np.all(result.margin < 0)
    if method == "pp":
        assert model.support_polygon().empty


@pytest.mark.parametrize("emax", [1e9, 1e300])
@pytest.mark.parametrize("method", GENERAL)
def test_emax_beyond_a_million_weights_is_refused_naming_emax(method, emax):
    """54 kg: 1e6 W = 5.3e8 N. Beyond it d - A l loses every digit (1e300 gave HiGHS
    status 'Empty' instead of an answer)."""
    with raises_naming("emax"):
        build_model(flat_square(), method, emax=emax)


@pytest.mark.parametrize("emax", [1e-12, 1e-9, 1e-6])
@pytest.mark.parametrize("method", GENERAL)
def test_tiny_emax_answers_like_plain_equilibrium(method, emax):
    np.testing.assert_array_equal(
        verdicts(flat_square(), method, SQUARE_COMS, emax=emax).equilibrium, SQUARE_TRUTH)


def test_emax_on_a_flat_square_shrinks_it_by_the_hand_derived_amount():
    """Flat square, all l_i = L e_z with L = emax (sqrt 2 + mu)/mu. Robust feasibility:
    f_i = L e_z + f_i', f_i' in the cones: the f_i' carry W - 4L and their moments must
    balance W c - L sum p_i = W c (sum p_i = 0). So c in (W - 4L)/W x square."""
    emax, mu, mass = 5.0, 0.3, 54.0
    L = emax * (np.sqrt(2) + mu) / mu
    W = mass * 9.81
    half = 0.1 * (W - 4 * L) / W
    model = build_model(flat_square(friction=mu, mass=mass), "pp", emax=emax)
    polygon = model.support_polygon()
    assert polygon.area == pytest.approx((2 * half) ** 2, rel=1e-6)
    for method in GENERAL:
        coms = np.array([[half - 1e-4, 0.0], [half + 1e-4, 0.0], [0.0, -half - 1e-4]])
        np.testing.assert_array_equal(verdicts(flat_square(friction=mu, mass=mass), method,
                                               coms, emax=emax).equilibrium,
                                      [True, False, False], err_msg=method)


# ---------------------------------------------------------------- generators

@pytest.mark.parametrize("method, generators", [(m, 3) for m in GENERAL]
                         + [("lp", 64), ("ip", 64), ("ipr", 64), ("pp", 32)])
def test_extreme_generator_counts_match_the_reference(method, generators):
    """(pp's cdd needs ~25 s for 8 points x 64 generators: 32 keeps make test short.)"""
    rng = np.random.default_rng(generators)
    checked = 0
    for contacts in ((2, 3) if generators < 16 else (2,)):
        stance = S.random_rectangles_stance(rng, contacts, friction=0.6)
        coms = S.com_box(stance.points, 25, rng)
        reference = S.ReferenceLP.of(stance, generators)
        # keep CoMs well away from the boundary: the support LP bounds the region
        truth = reference.feasible_many(coms)
        shifted = [reference.feasible_many(coms[:, :2] + d)
                   for d in ([2e-4, 0], [-2e-4, 0], [0, 2e-4], [0, -2e-4])]
        keep = np.all([s == truth for s in shifted], axis=0)
        result = verdicts(stance.contact_set(), method, coms[keep], generators=generators)
        np.testing.assert_array_equal(result.equilibrium, truth[keep])
        checked += keep.sum()
        assert truth[keep].any() and not truth[keep].all()
    assert checked > 15


# ------------------------------------------------------------ numerical failure

@pytest.mark.parametrize("method", ["lp", "ip", "ipr"])
def test_lp_failure_raises_equilibrium_error_never_a_verdict(method, monkeypatch):
    """Every LP solve ends in ERROR (iteration limit, numerical trouble): the model must
    raise EquilibriumError, not answer."""
    import robust_equilibrium_ros.solvers.dual_simplex4 as ds4

    def failing(self):
        return LPSolution(LPStatus.ERROR, message="iteration limit (injected)")

    monkeypatch.setattr(LinearProgram, "solve", failing)
    monkeypatch.setattr(ds4.WarmDualSimplex, "_dual_simplex", lambda self, *a: None)
    model = build_model(flat_square(), method)
    with pytest.raises(EquilibriumError):
        model.check(SQUARE_COMS)


@pytest.mark.parametrize("method", ["lp", "ip", "ipr"])
def test_an_lp_failure_mid_stream_does_not_poison_the_model(method, monkeypatch):
    model = build_model(flat_square(), method)
    original = LinearProgram.solve
    import robust_equilibrium_ros.solvers.dual_simplex4 as ds4

    with monkeypatch.context() as patch:
        patch.setattr(LinearProgram, "solve",
                      lambda self: LPSolution(LPStatus.ERROR, message="injected"))
        patch.setattr(ds4.WarmDualSimplex, "_dual_simplex", lambda self, *a: None)
        with pytest.raises(EquilibriumError):
            model.check(SQUARE_COMS)
    assert LinearProgram.solve is original
    np.testing.assert_array_equal(model.check(SQUARE_COMS).equilibrium, SQUARE_TRUTH)


def test_cdd_failure_raises_equilibrium_error(monkeypatch):
    def failing(*args, **kwargs):
        raise RuntimeError("numerical inconsistency (injected)")

    monkeypatch.setattr(pp_module, "_face_matrix", failing)
    with pytest.raises(EquilibriumError):
        build_model(flat_square(), "pp", projection="cdd")


def test_an_incomplete_cdd_face_list_on_retry_is_not_accepted(monkeypatch):
    """The first cdd attempt fails, every retry returns too few faces (a too large
    region): pp must refuse rather than answer from the wrong polygon."""
    real = pp_module._face_matrix
    calls = []

    def flaky(generators, order=None):
        calls.append(order)
        if len(calls) == 1:
            raise RuntimeError("numerical inconsistency (injected)")
        return real(generators, order)[:2]

    monkeypatch.setattr(pp_module, "_face_matrix", flaky)
    with pytest.raises(EquilibriumError):
        build_model(flat_square(), "pp", projection="cdd")
    assert len(calls) > 2


# ------------------------------------------------- wrong types: ValueError, not TypeError

@pytest.mark.parametrize("bad", [None, "lots", [1.0, 2.0], 1j])
@pytest.mark.parametrize("method", GENERAL)
def test_non_numeric_emax_names_emax(method, bad):
    with raises_naming("emax"):
        build_model(flat_square(), method, emax=bad)


@pytest.mark.parametrize("method", ALL)
@pytest.mark.parametrize("coms", [np.array([[0.01j, 0.0]]), [[0.0, 0.0], [1.0]], None, "0 0 1",
                                  np.zeros((2, 4)), np.zeros((2, 2, 3)), 0.5, [[0.0]]])
def test_malformed_coms_name_coms(method, coms):
    model = build_model(flat_square(), method)
    with raises_naming("coms"):
        model.check(coms)


@pytest.mark.parametrize("method", ALL)
def test_benign_com_layouts_are_accepted(method):
    """Empty batches, a single CoM as a flat vector, integer and float32 arrays."""
    model = build_model(flat_square(), method)
    assert len(model.check(np.zeros((0, 3)))) == 0 and len(model.check(np.zeros((0, 2)))) == 0
    assert model.check([0.0, 0.0, 1.0]).equilibrium.tolist() == [True]
    assert model.check([0.3, 0.0]).equilibrium.tolist() == [False]
    assert model.check(np.array([[0, 0, 1]])).equilibrium.tolist() == [True]
    np.testing.assert_array_equal(model.check(SQUARE_COMS.astype(np.float32)).equilibrium,
                                  SQUARE_TRUTH)


def test_a_failed_chebyshev_lp_is_an_equilibrium_error_not_an_empty_region(monkeypatch):
    """pp finds an interior point of its polygon by an LP when no contact-based
    candidate is inside; that LP failing once made pp report an empty region (every
    CoM unbalanced) on 6 of the first 60 suite stances."""
    import robust_equilibrium_ros.solvers as solvers

    calls = []

    def failing(*args, **kwargs):
        calls.append(1)
        return LPSolution(LPStatus.ERROR, message="injected")

    monkeypatch.setattr(solvers, "solve_lp", failing)
    used = 0
    for stance, _ in S.random_suite(2)[:60]:
        calls.clear()
        try:
            model = build_model(stance.contact_set(), "pp", projection="cdd")
        except EquilibriumError:
            assert calls
            used += 1
            continue
        assert not calls, "an LP failure was turned into an answer"
        assert not model.support_polygon().empty or not S.ReferenceLP.of(
            stance, 8).forces_only_feasible()
    assert used > 0
