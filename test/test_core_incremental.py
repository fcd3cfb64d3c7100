"""The incremental methods ip (Section II-F) and ipr (Section III), issue 3 item 5.

Both must answer exactly like lp and pp away from the boundary, keep their state across
check() calls (a repeated query solves no LP), give margins that never claim more room
than pp's exact ones, and converge to pp's polygon. Parametrized over whichever of ip and
ipr are registered; skipped with a reason when neither is.
"""
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import ConvexHull

import robust_equilibrium_ros
from robust_equilibrium_ros import ContactSet, available_methods, build_model
from robust_equilibrium_ros.methods import METHODS as REGISTRY
from robust_equilibrium_ros.methods.incremental import IncrementalModel

import stances as S

FAR = 1e-6                 # [m] CoMs closer than this to pp's boundary are not compared
CONSERVATIVE = 1e-7        # [m] ip/ipr margin may exceed pp's exact one by this much
PP_ACCURACY = 1e-7         # [m] how far an inner vertex may seem outside pp (float noise)
GENERATORS = (4, 8)

INCREMENTAL = [m for m in available_methods() if issubclass(REGISTRY[m], IncrementalModel)]
METHODS = INCREMENTAL or [pytest.param(None, marks=pytest.mark.skip(
    reason="no incremental method (ip, ipr) is in available_methods() yet"))]

# robust bounds [N] per contact count: 16 points at mu 0.3 leave no flat region at 5.8 N
ROBUST_EMAX = {2: 4.0, 4: 2.0}


def run_protocol(model, coms):
    """The paper's protocol: CoMs one at a time (first half), then the rest as a batch."""
    half = coms.shape[0] // 2
    singles = [model.check(c[None]) for c in coms[:half]]
    batch = model.check(coms[half:])
    equilibrium = np.concatenate([r.equilibrium for r in singles] + [batch.equilibrium])
    margin = np.concatenate([r.margin for r in singles] + [batch.margin])
    return equilibrium, margin


def compare_suite(method, contacts, generators, emax=0.0, count=S.SUITE_STANCES):
    suite = S.random_suite(contacts)[:count]
    answers = S.suite_answers(contacts, generators, emax, count=count)
    pp_eq, pp_margin = answers["pp"]
    lp_eq, _ = answers["lp"]
    problems = []
    positives = 0
    for index, (stance, coms) in enumerate(suite):
        model = build_model(stance.contact_set(), method, generators, emax)
        eq, margin = run_protocol(model, coms)
        far = np.abs(pp_margin[index]) > FAR
        for other, name in ((pp_eq[index], "pp"), (lp_eq[index], "lp")):
            wrong = np.flatnonzero(far & (eq != other))
            if wrong.size:
                problems.append(f"stance {index}: differs from {name} at CoMs "
                                f"{coms[wrong[:3], :2].tolist()} ({method} says "
                                f"{eq[wrong[:3]].tolist()})")
        known = ~np.isnan(margin)
        too_big = np.flatnonzero(known & (margin > pp_margin[index] + CONSERVATIVE))
        if too_big.size:
            problems.append(f"stance {index}: margin {margin[too_big[:3]].tolist()} > pp's "
                            f"{pp_margin[index][too_big[:3]].tolist()}")
        wrong_sign = np.flatnonzero(known & (((margin > 0) & ~eq) | ((margin < 0) & eq)))
        if wrong_sign.size:
            problems.append(f"stance {index}: margin sign contradicts verdict at "
                            f"{coms[wrong_sign[:3], :2].tolist()}")
        positives += int(eq[far].sum())
    return problems, positives


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("generators", GENERATORS)
@pytest.mark.parametrize("contacts", [2, 4])
def test_agrees_with_lp_and_pp_on_random_stances(method, contacts, generators):
    problems, positives = compare_suite(method, contacts, generators)
    assert not problems, "\n".join(problems[:10])
    assert positives > 1000


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("generators", GENERATORS)
@pytest.mark.parametrize("contacts", [2, 4])
def test_robust_agrees_with_robust_lp_and_pp(method, contacts, generators):
    count = 60 if contacts == 2 else 40
    problems, positives = compare_suite(method, contacts, generators,
                                        ROBUST_EMAX[contacts], count)
    assert not problems, "\n".join(problems[:10])
    assert positives > 60


# ----------------------------------------------------------------------- converge

CONVERGE_TOL = 1e-4


def converge_cases():
    """(label, stance) pairs with a bounded non-empty pp region, for convergence."""
    cases = [("flat_biped", S.flat_biped())]
    for contacts, count in ((2, 30), (4, 15)):
        for index, (stance, _) in enumerate(S.random_suite(contacts)[:count]):
            cases.append((f"{contacts}c#{index}", stance))
    return cases


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("generators", GENERATORS)
def test_converged_polygon_equals_pp(method, generators):
    checked = 0
    for label, stance in converge_cases():
        pp = S.shared_model(stance, "pp", generators)
        exact = pp.support_polygon()
        model = build_model(stance.contact_set(), method, generators)
        assert model.converge(CONVERGE_TOL), f"{label}: did not converge"
        polygon = model.support_polygon()
        if exact.empty:
            assert polygon.empty, f"{label}: pp is empty, {method} is not"
            continue
        assert not polygon.empty and polygon.bounded, label
        checked += 1
        # inner approximation: inside the exact region (an ip maximizer at 2.6e-7 m
        # 'outside' pp, random_suite(4)[3] with 8 generators, was an error of pp's
        # exterior distance, not of cdd: the reference LP puts pp's edge within 1e-7 m)
        assert np.all(exact.signed_distance(polygon.vertices) >= -PP_ACCURACY), label
        # ... and within tol of it (Hausdorff distance of the boundaries)
        distance = S.polygon_hausdorff(polygon.vertices, exact.vertices)
        assert distance <= CONVERGE_TOL + 1e-9, f"{label}: Hausdorff {distance}"
        assert polygon.area <= exact.area + 1e-9
        # after convergence the margins are pp's within tol, never above
        coms = S.com_box(stance.points, 50, np.random.default_rng(checked))
        margin = model.check(coms).margin
        reference = pp.check(coms).margin
        assert np.all(margin <= reference + CONSERVATIVE), label
        assert np.all(margin >= reference - CONVERGE_TOL - 1e-9), label
    assert checked > 20


@pytest.mark.parametrize("method", METHODS)
def test_converged_flat_polygon_is_the_hull(method):
    stance = S.flat_biped()
    model = build_model(stance.contact_set(), method, 8)
    assert model.converge(1e-6)
    vertices = stance.points[ConvexHull(stance.points[:, :2]).vertices, :2]
    assert S.polygon_hausdorff(model.support_polygon().vertices, vertices) <= 1e-6 + 1e-9


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("tolerance", [1e-4, 1e-6])
def test_converging_on_an_axis_aligned_rectangle_takes_few_lps(method, tolerance):
    """Two flat feet side by side, edges along x and y: the region is a rectangle, found
    exactly after a few LPs. Its Y_out then has coincident vertices whose chords repeat
    the same edge lines (one across the angle -pi / +pi); ipr once failed to intersect
    them and spent 500 LPs in converge(), with 0 / -inf margins. The margins after
    convergence are the exact distances to the hull of the contact points."""
    eye = np.eye(3)
    stance = S.rectangles_stance([[0.0, 0.1, 0.0], [0.0, -0.1, 0.0]], [eye, eye], 0.5,
                                 half_sizes=(0.11, 0.06))
    model = build_model(stance.contact_set(), method, 8)
    assert model.converge(tolerance)
    assert model.stats.lps <= 40
    hull = stance.points[ConvexHull(stance.points[:, :2]).vertices, :2]
    coms = S.com_box(stance.points, 200, np.random.default_rng(4))
    expected = S.signed_distance_to_hull(hull, coms[:, :2])
    assert np.allclose(model.check(coms).margin, expected, atol=tolerance + 1e-9)


# ------------------------------------------------------------------- state reuse

@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("generators", GENERATORS)
def test_second_check_of_the_same_coms_solves_no_lp(method, generators):
    solved = 0
    for index, (stance, coms) in enumerate(S.random_suite(2)[:30] + S.random_suite(4)[:10]):
        model = build_model(stance.contact_set(), method, generators)
        first = [model.check(c[None]) for c in coms[:20]]
        first_batch = model.check(coms[20:])
        lps = model.stats.lps
        solved += lps
        again = [model.check(c[None]) for c in coms[:20]]
        again_batch = model.check(coms[20:])
        assert model.stats.lps == lps, f"stance {index}: repeated queries solved LPs"
        for a, b in zip(first + [first_batch], again + [again_batch]):
            np.testing.assert_array_equal(a.equilibrium, b.equilibrium)
            # margins only move towards pp's as Y_in grows (inside: up; outside: up to
            # -dist(c, Y)); the single checks came before the model saw the batch
            assert np.all(b.margin >= a.margin - 1e-12) or np.isnan(a.margin).any()
        # the whole batch once more, in one call
        model.check(coms)
        assert model.stats.lps == lps
    assert solved > 0


@pytest.mark.parametrize("method", METHODS)
def test_state_grows_monotonically_and_margins_stay_conservative(method):
    stance, coms = S.random_suite(4)[3]
    pp_margin = S.shared_model(stance, "pp", 8).check(coms).margin
    model = build_model(stance.contact_set(), method, 8)
    previous = -1
    for c in coms:
        model.check(c[None])
        assert model.stats.lps >= previous
        previous = model.stats.lps
        margin = model.check(coms).margin
        known = ~np.isnan(margin)
        assert np.all(margin[known] <= pp_margin[known] + CONSERVATIVE)


# ---------------------------------------------------------- empty and unbounded

@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("generators", GENERATORS)
@pytest.mark.parametrize("name", ["one_45deg", "two_45deg", "one_wall"])
def test_empty_region(method, generators, name):
    stance = S.sloped_stances_that_cannot_hold_gravity()[name]
    assert not S.ReferenceLP.of(stance, generators).forces_only_feasible()
    coms = np.random.default_rng(0).uniform(-1, 1, size=(20, 3))
    model = build_model(stance.contact_set(), method, generators)
    singles = [model.check(c[None]) for c in coms[:5]]
    batch = model.check(coms)
    assert not batch.equilibrium.any() and not any(r.equilibrium[0] for r in singles)
    assert np.all(batch.margin < 0)
    assert model.converge(CONVERGE_TOL)
    assert model.support_polygon().empty
    lps = model.stats.lps
    model.check(coms)
    assert model.stats.lps == lps


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("generators", GENERATORS)
@pytest.mark.parametrize("emax", [0.0, 1.05])
def test_flat_ground_robust_threshold(method, generators, emax):
    """Flat biped (8 points, mu 0.3): the robust region is empty beyond
    emax* = W mu / (8 (sqrt 2 + mu)) (test_core_methods.robust_flat_region)."""
    stance = S.flat_biped()
    W = stance.mass * S.GRAVITY
    threshold = W / np.sum((np.sqrt(2) + stance.friction) / stance.friction)
    model = build_model(stance.contact_set(), method, generators, emax * threshold)
    coms = np.column_stack([np.linspace(-0.1, 0.25, 15), np.linspace(0.15, -0.15, 15)])
    result = model.check(coms)
    pp = build_model(stance.contact_set(), "pp", generators, emax * threshold).check(coms)
    far = np.abs(pp.margin) > FAR
    assert np.array_equal(result.equilibrium[far], pp.equilibrium[far])
    if emax > 1:
        assert not result.equilibrium.any() and model.support_polygon().empty


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("generators", GENERATORS)
def test_unbounded_region_of_two_facing_walls(method, generators):
    stance = S.facing_walls(1.0)
    reference = S.ReferenceLP.of(stance, generators)
    far = np.array([[30.0, -40.0], [-100.0, 5.0], [0.0, 0.0], [1.5, 60.0], [500.0, 500.0]])
    assert reference.feasible_many(far).all()
    model = build_model(stance.contact_set(), method, generators)
    singles = np.array([model.check(c[None]).equilibrium[0] for c in far])
    batch = model.check(far)
    assert singles.all() and batch.equilibrium.all()
    assert np.all(batch.margin[~np.isnan(batch.margin)] >= 0)
    lps = model.stats.lps
    model.check(far)
    assert model.stats.lps == lps


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("generators", GENERATORS)
def test_unbounded_line_region(method, generators):
    """Two facing point contacts: the region is the line c_y = 0 (stances.py derives it);
    every CoM off the line is refused."""
    stance = S.facing_point_contacts()
    coms = np.array([[0.0, 0.01], [5.0, -0.2], [-3.0, 0.5], [40.0, -1e-3]])
    model = build_model(stance.contact_set(), method, generators)
    result = model.check(coms)
    assert not result.equilibrium.any()
    assert np.all(result.margin[~np.isnan(result.margin)] <= 0)


@pytest.mark.parametrize("method", METHODS)
def test_whole_plane_region_is_decided_with_few_lps(method):
    """Six contacts around a sphere, normals inwards (a grasp): squeezing gives any
    moment, so every CoM is in equilibrium (the reference LP says so). The incremental
    methods must learn that once: a bounded number of LPs, none on later queries, and an
    unbounded support polygon with no edge."""
    from robust_equilibrium_ros.contacts import default_tangents
    points = 0.2 * np.vstack([np.eye(3), -np.eye(3)])
    normals = -points / 0.2
    stance = S.Stance(points, normals, default_tangents(normals), np.full(6, 0.3))
    rng = np.random.default_rng(3)
    coms = rng.uniform(-0.6, 0.6, (300, 2))
    assert S.ReferenceLP.of(stance, 4).feasible_many(coms).all()
    model = build_model(stance.contact_set(), method, 4)
    for batch in np.split(coms, 3):
        assert model.check(batch).equilibrium.all()
    lps = model.stats.lps
    assert lps <= 20
    assert model.check(rng.uniform(-0.6, 0.6, (100, 2))).equilibrium.all()
    assert model.stats.lps == lps
    polygon = model.support_polygon()
    assert not polygon.bounded and not polygon.empty


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("points", [[[0.1, 0.2, 0.0]], [[0.0, 0.0, 0.0], [0.3, 0.1, 0.0]]],
                         ids=["one point", "two points"])
@pytest.mark.parametrize("queried", [False, True], ids=["fresh", "after check and converge"])
def test_a_zero_area_region_is_the_contacts_point_or_segment(method, points, queried):
    """Point contacts on flat ground hold the weight only above their hull (by hand: the
    forces are upward, the moment about the CoM must vanish), here a point or a segment.
    The polygon is never empty (fresh, or after a check of the first contact, which is in
    equilibrium, and converge()), always inside that hull (it is Y_in), and the exact hull
    where Y_in has no area to grow (one point; ip's maximizers on a segment): then it is
    computed exactly, once. ipr's chord rule on a segment gives a sub-segment."""
    stance = ContactSet(points, [[0.0, 0.0, 1.0]] * len(points))
    model = build_model(stance, method)
    ends = np.array(points)[:, :2]
    if queried:
        assert model.check(ends[:1]).equilibrium[0]
        model.converge()
    polygon = model.support_polygon()
    assert not polygon.empty and polygon.bounded
    along = ends[-1] - ends[0]
    for vertex in polygon.vertices:                  # inside the hull (point or segment)
        t = 0.0 if not along.any() else np.clip((vertex - ends[0]) @ along / (along @ along),
                                                0.0, 1.0)
        assert np.linalg.norm(vertex - (ends[0] + t * along)) < 1e-9
    if method == "ip" or len(points) == 1:           # the exact hull, vertex for vertex
        assert polygon.vertices.shape == ends.shape
        for end in ends:
            assert np.min(np.linalg.norm(polygon.vertices - end, axis=1)) < 1e-9


def _sibling_imports(path):
    """The package modules that ``path`` imports (relative imports), package __init__
    facades left out: those import every method to register it."""
    import ast
    package = Path(robust_equilibrium_ros.__file__).parent
    here = path.relative_to(package).parent.parts
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if not (isinstance(node, ast.ImportFrom) and node.level):
            continue
        base = list(here[:len(here) - node.level + 1])
        target = base + (node.module.split(".") if node.module else [])
        for parts in [target] + [target + [alias.name] for alias in node.names]:
            module = package.joinpath(*parts).with_suffix(".py")
            if module.exists():
                found.add(module)
    return found


@pytest.mark.parametrize("method", ["ip", "ipr"])
def test_ip_and_ipr_do_not_depend_on_pp(method):
    """ip and ipr share the incremental machinery, not pp's module: nothing they import,
    directly or through another module, is methods/pp.py or methods/pp_cdd.py."""
    package = Path(robust_equilibrium_ros.__file__).parent
    seen, todo = set(), [package / "methods" / f"{method}.py"]
    while todo:
        module = todo.pop()
        if module not in seen:
            seen.add(module)
            todo.extend(_sibling_imports(module))
    names = {str(module.relative_to(package)) for module in seen}
    assert "methods/incremental.py" in names          # the walk does follow the imports
    assert not names & {"methods/pp.py", "methods/pp_cdd.py"}, sorted(names)
