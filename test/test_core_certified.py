"""linearization="certified" against the true Coulomb cones (issue 9, item 4).

The reference is test/conic_reference.py: the paper's equilibrium conditions with circular
cones (robust per Section V), solved with Clarabel, every answer verified (a checked
solution or a checked Farkas certificate) or counted as unclear, never taken as feasible.

Claims tested (certified.py's docstring; H = the tolerance when ``tolerance_met``):
- an accepted CoM is feasible for the true cones;
- a rejected feasible CoM c is within H of the true boundary. Rigorous and cheap: q the
  nearest point of the answer (inner) polygon to c, a = (c - q) / |c - q|; then
  c + (H + 1e-6) a is infeasible (were it feasible, it would be in the outer polygon
  farther than H from the inner one). For an empty answer with a non-empty outer polygon
  (half-diameter <= H), a is the outer polygon's nearest edge normal. With a non-empty
  answer the probe holds for any rejected CoM (if c is infeasible, so is every point
  beyond it along a), so it is also run where the conic answer for c is unclear;
- the answer's support function h_in(a) lies in [h_true(a) - H, h_true(a)] (+ 1e-7 for
  the solver), within the REACH square for unbounded regions.

The suite: 300 seeded stances (2, 3 and 4 rectangles, tilts up to 30 deg, mu = 0.3 or
varied per rectangle, plain and emax = 2 N), tolerance 1 mm (0.1 mm for one in ten); per
stance 16 CoMs sampled in a band around the true boundary (from 2 H + 0.5 mm inside the
inner polygon to as far outside the outer one), 16 in the gap between the two polygons
(0.1 H either side), 6 uniform CoMs, 12 directions.
"""
from __future__ import annotations

import functools
import math

import clarabel
import numpy as np
import pytest
from conic_reference import FEASIBLE, INFEASIBLE, UNCLEAR, ConicEquilibrium
from scipy import sparse
from scipy.optimize import linprog
from stances import (ReferenceLP, com_box, facing_point_contacts, facing_walls, flat_biped,
                     polygon_hausdorff, random_rectangles_stance, rectangles_stance,
                     signed_distance_to_hull, sloped_stances_that_cannot_hold_gravity,
                     varied_friction)

from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.certified import REACH, certify
from robust_equilibrium_ros.examples import rotation_about

SEED = 9
PER_CONTACTS = 100                  # stances per contact count (2, 3, 4): 300 in all
BAND_COMS, GAP_COMS, UNIFORM_COMS, DIRECTIONS = 16, 16, 6, 12
PROBE = 1e-6                        # [m] beyond the claimed bound
SOLVER = 1e-7                       # [m] slack for the conic solver's own tolerance


def case_parameters(contacts: int, index: int):
    """(emax, tolerance, varied friction) of suite stance (contacts, index)."""
    return (2.0 if index % 2 else 0.0, 1e-4 if index % 10 == 9 else 1e-3, index % 4 >= 2)


def case_stance(contacts: int, index: int):
    _, _, varied = case_parameters(contacts, index)
    rng = np.random.default_rng([SEED, contacts, index])
    return random_rectangles_stance(rng, contacts, np.radians(30),
                                    friction=varied_friction if varied else 0.3), rng


# ------------------------------------------------------------------ geometry helpers

def nearest_point(polygon, xy) -> np.ndarray:
    """Nearest point of a non-empty answer polygon to xy: segments of its vertex ring
    when bounded, else a small QP over its half-planes (Clarabel)."""
    xy = np.asarray(xy, float)
    if polygon.bounded and polygon.vertices.shape[0] >= 1:
        v = polygon.vertices
        w = np.roll(v, -1, axis=0)
        ab = w - v
        denom = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
        t = np.clip(np.einsum("ij,ij->i", xy - v, ab) / denom, 0.0, 1.0)
        candidates = v + t[:, None] * ab
        return candidates[np.argmin(np.linalg.norm(candidates - xy, axis=1))]
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-12
    solver = clarabel.DefaultSolver(sparse.identity(2, format="csc"), -xy,
                                    sparse.csc_matrix(polygon.normals), polygon.offsets,
                                    [clarabel.NonnegativeConeT(polygon.normals.shape[0])],
                                    settings)
    solution = solver.solve()
    assert str(solution.status).endswith("Solved"), solution.status
    return np.asarray(solution.x)


def polygon_support(polygon, direction, centre, cap: float = 1e3) -> float:
    """max a.c over an answer polygon: its vertices when bounded, else an LP over its
    half-planes within a box of half-side ``cap`` around ``centre``."""
    a = np.asarray(direction, float)
    if polygon.empty:
        return -np.inf
    if polygon.bounded:
        return float((polygon.vertices @ a).max())
    normals = polygon.normals.reshape(-1, 2)
    res = linprog(-a, A_ub=normals if normals.shape[0] else None,
                  b_ub=polygon.offsets if normals.shape[0] else None,
                  bounds=[(centre[0] - cap, centre[0] + cap), (centre[1] - cap, centre[1] + cap)],
                  method="highs")
    assert res.status == 0, res.message
    return -res.fun


def band_coms(model, rng, count: int, band: float) -> np.ndarray:
    """CoMs uniform in {c : at most ``band`` inside the inner polygon and at most ``band``
    outside the outer one} (the polygons only pick where to sample)."""
    inner, outer = model.support_polygon(), model.certified.outer
    if outer.empty:
        return np.zeros((0, 2))
    if outer.bounded:
        low = outer.vertices.min(axis=0) - 2 * band
        high = outer.vertices.max(axis=0) + 2 * band
    else:
        points = model.stance.points[:, :2]
        low, high = points.min(axis=0) - 1.0, points.max(axis=0) + 1.0
    candidates = rng.uniform(low, high, size=(20000, 2))
    keep = outer.signed_distance(candidates) >= -band
    if not inner.empty:
        keep &= inner.signed_distance(candidates) <= band
    return candidates[keep][:count]


# ------------------------------------------------------------------ the suite

@functools.lru_cache(maxsize=None)
def evaluate(contacts: int, index: int) -> dict:
    """Everything the suite tests assert on, for one stance (computed once)."""
    emax, tolerance, _ = case_parameters(contacts, index)
    stance, rng = case_stance(contacts, index)
    model = build_model(stance.contact_set(), "pp", 8, emax, linearization="certified",
                        tolerance=tolerance)
    ref = ConicEquilibrium.of(stance, emax)
    inner, outer = model.support_polygon(), model.certified.outer
    stats = model.stats
    claim = tolerance if stats.tolerance_met else stats.bound_achieved
    record = {"case": (contacts, index), "emax": emax, "tolerance": tolerance,
              "met": stats.tolerance_met, "bound": stats.bound_achieved,
              "generators": stats.generators_used, "empty": inner.empty,
              "bounded": inner.bounded, "accepted_infeasible": [], "probe_feasible": [],
              "support_low": [], "support_high": [], "unclear": [], "accepted": 0,
              "rejected_feasible": 0, "supports": 0, "coms": 0}
    band = 2 * tolerance + 0.5e-3
    coms = np.vstack([band_coms(model, rng, BAND_COMS, band),
                      band_coms(model, rng, GAP_COMS, 0.1 * tolerance),
                      com_box(stance.points, UNIFORM_COMS, rng)[:, :2]])
    record["coms"] = coms.shape[0]
    verdicts = model.check(np.column_stack([coms, np.ones(len(coms))])).equilibrium
    for c, accepted in zip(coms, verdicts):
        answer = ref.check(c).verdict
        if answer == UNCLEAR:
            record["unclear"].append(("com", c.tolist(), bool(accepted)))
            if accepted:
                continue
        elif accepted:
            record["accepted"] += 1
            if answer == INFEASIBLE:
                record["accepted_infeasible"].append(
                    (c.tolist(), float(inner.signed_distance(c[None])[0])))
            continue
        if answer == INFEASIBLE or (answer == UNCLEAR and inner.empty):
            continue
        record["rejected_feasible"] += answer == FEASIBLE
        if outer.empty:
            record["probe_feasible"].append((c.tolist(), "outer polygon empty"))
            continue
        if not inner.empty:
            q = nearest_point(inner, c)
            gap = float(np.linalg.norm(c - q))
            a = (c - q) / gap
        else:
            slack = outer.offsets - outer.normals @ c
            a, gap = outer.normals[int(np.argmin(slack))], float("nan")
        probe = c + (claim + PROBE) * a
        verdict = ref.check(probe).verdict
        if verdict == UNCLEAR:
            record["unclear"].append(("probe", probe.tolist(), False))
        elif verdict == FEASIBLE or (answer == FEASIBLE and gap > claim + 1e-9):
            record["probe_feasible"].append((c.tolist(), gap, probe.tolist(), verdict))
    centre = stance.points[:, :2].mean(axis=0)
    for theta in rng.uniform(0, 2 * np.pi) + 2 * np.pi * np.arange(DIRECTIONS) / DIRECTIONS:
        a = np.array([np.cos(theta), np.sin(theta)])
        truth = ref.support(a)
        if truth.verdict == UNCLEAR:
            record["unclear"].append(("support", a.tolist(), None))
            continue
        h_true = truth.value
        h_in = polygon_support(inner, a, ref.origin)
        if truth.verdict == INFEASIBLE:
            if not inner.empty:
                record["support_high"].append((a.tolist(), h_in, h_true))
            continue
        if h_true >= a @ ref.origin + 1e3 - 1.0:
            continue                        # unbounded that way: nothing finite to compare
        record["supports"] += 1
        slack = SOLVER * max(1.0, abs(h_true))
        if h_in > h_true + slack:
            record["support_high"].append((a.tolist(), h_in, h_true))
        if inner.empty:
            # empty answer: the true region is thinner than 2 H in every direction
            other = ref.support(-a)
            if other.verdict == FEASIBLE and h_true + other.value > 2 * claim + slack:
                record["support_low"].append((a.tolist(), h_true, -other.value))
            continue
        within = np.all(np.abs(truth.com - centre) <= REACH)
        if within and h_in < h_true - claim - slack:
            record["support_low"].append((a.tolist(), h_in, h_true))
    return record


def suite_records() -> list[dict]:
    return [evaluate(contacts, index) for contacts in (2, 3, 4) for index in range(PER_CONTACTS)]


def _failures(key: str) -> list:
    return [(r["case"], r["emax"], r["tolerance"], r["bound"], r[key])
            for r in suite_records() if r[key]]


def test_suite_covers_the_protocol():
    records = suite_records()
    assert len(records) >= 200
    assert sum(r["emax"] > 0 for r in records) >= 100
    assert sum(r["tolerance"] < 1e-3 for r in records) >= 20
    assert sum(r["coms"] for r in records) >= 200 * 20
    rejected_feasible = sum(r["rejected_feasible"] for r in records)
    accepted = sum(r["accepted"] for r in records)
    assert accepted >= 1000 and rejected_feasible >= 300, (accepted, rejected_feasible)
    # every suite stance reached its tolerance (the cap is tested on its own below)
    assert all(r["met"] and r["bound"] <= r["tolerance"] for r in records), \
        [(r["case"], r["bound"]) for r in records if not r["met"]]


def test_no_accepted_com_is_infeasible_for_the_true_cones():
    assert _failures("accepted_infeasible") == []


def test_rejected_feasible_coms_are_within_tolerance_of_the_true_boundary():
    assert _failures("probe_feasible") == []


def test_support_function_within_tolerance_below_the_true_one():
    assert _failures("support_high") == []
    assert _failures("support_low") == []
    assert sum(r["supports"] for r in suite_records()) >= 200 * 10


def test_unclear_conic_answers_are_rare_and_never_on_accepted_coms():
    unclear = [(r["case"], u) for r in suite_records() for u in r["unclear"]]
    answers = sum(r["coms"] + DIRECTIONS for r in suite_records())
    assert not [u for u in unclear if u[1][0] == "com" and u[1][2]], unclear
    assert not [u for u in unclear if u[1][0] == "probe"], unclear
    assert len(unclear) <= 0.002 * answers, unclear


# ------------------------------------------------------------------ the reference itself

def test_reference_flat_biped_is_the_hull_of_the_points():
    stance = flat_biped()
    ref = ConicEquilibrium.of(stance)
    xy = stance.points[:, :2]
    rng = np.random.default_rng(1)
    coms = com_box(stance.points, 60, rng, grow=0.05)[:, :2]
    depth = signed_distance_to_hull(xy, coms)
    coms, depth = coms[np.abs(depth) > 1e-4], depth[np.abs(depth) > 1e-4]
    verdicts = ref.verdicts(coms)
    assert np.all(verdicts[depth > 0] == FEASIBLE)
    assert np.all(verdicts[depth < 0] == INFEASIBLE)
    for theta in np.linspace(0, 2 * np.pi, 16, endpoint=False):
        a = np.array([np.cos(theta), np.sin(theta)])
        assert ref.support(a).value == pytest.approx((xy @ a).max(), abs=1e-9)
    # and 1e-6 m outside a hull edge midpoint is infeasible, 1e-6 m inside feasible
    from scipy.spatial import ConvexHull
    hull = ConvexHull(xy)
    for (nx, ny, offset), simplex in zip(hull.equations, hull.simplices):
        mid = xy[simplex].mean(axis=0)
        normal = np.array([nx, ny])
        assert ref.check(mid + 1e-6 * normal).verdict == INFEASIBLE
        assert ref.check(mid - 1e-6 * normal).verdict == FEASIBLE


def test_reference_facing_point_contacts_is_a_line():
    ref = ConicEquilibrium.of(facing_point_contacts())
    for x in (-5.0, -0.3, 0.0, 0.7, 20.0):
        assert ref.check((x, 0.0)).verdict == FEASIBLE
        assert ref.check((x, 1e-5)).verdict == INFEASIBLE
        assert ref.check((x, -1e-5)).verdict == INFEASIBLE
    assert abs(ref.support((0.0, 1.0)).value) < 1e-9
    assert abs(ref.support((0.0, -1.0)).value) < 1e-9
    assert ref.support((1.0, 0.0)).value > 1e3 - 1e-6        # at the cap: unbounded


def test_reference_stances_that_cannot_hold_gravity_are_empty():
    for name, stance in sloped_stances_that_cannot_hold_gravity().items():
        ref = ConicEquilibrium.of(stance)
        assert ref.check(stance.points[:, :2].mean(axis=0)).verdict == INFEASIBLE, name
        assert ref.support((1.0, 0.0)).verdict == INFEASIBLE, name


def test_reference_lies_between_the_independent_pyramid_lps():
    """h(inner 64-pyramid) <= h_true <= h(outer 64-pyramid), with stances.ReferenceLP
    (scipy, span form): two independent codes of the same equations agree."""
    m = 64
    for index in range(8):
        emax = 2.0 if index % 2 else 0.0
        stance, rng = case_stance(2 + index % 3, 1000 + index)
        ref = ConicEquilibrium.of(stance, emax)
        inner = ReferenceLP.of(stance, m, emax)
        outer = ReferenceLP.of(stance, m, emax, friction=stance.friction / math.cos(math.pi / m))
        for theta in np.linspace(0, 2 * np.pi, 6, endpoint=False):
            a = np.array([np.cos(theta), np.sin(theta)])
            truth = ref.support(a)
            low, high = inner.support(a), outer.support(a)
            if not np.isfinite(high):
                assert truth.verdict == INFEASIBLE
                continue
            assert truth.verdict != UNCLEAR
            if truth.verdict == INFEASIBLE:
                assert not np.isfinite(low)
                continue
            assert low - 1e-7 <= truth.value <= high + 1e-7, (index, theta, low, truth, high)
            assert high - low < 0.05


# ------------------------------------------------------------------ API contract

def _capped_stance():
    stance, _ = case_stance(4, 3)
    return stance


def test_cap_reached_says_so_and_the_bound_is_honest():
    stance = _capped_stance()
    region = certify(stance.contact_set(), 0.0, 1e-3, generators=8, max_generators=8)
    assert not region.tolerance_met
    assert region.generators == 8
    assert region.bound > 1e-3
    # the bound is the Hausdorff distance of the two polygons, measured independently
    hausdorff = polygon_hausdorff(region.polygon.vertices, region.outer.vertices)
    assert region.bound == pytest.approx(hausdorff, abs=1e-9)
    # and it is a true bound on the answer's error (support function, conic reference)
    ref = ConicEquilibrium.of(stance)
    for theta in np.linspace(0, 2 * np.pi, 12, endpoint=False):
        a = np.array([np.cos(theta), np.sin(theta)])
        h_true = ref.support(a).value
        h_in = (region.polygon.vertices @ a).max()
        assert h_true - region.bound - SOLVER <= h_in <= h_true + SOLVER
    # uncapped, the same stance meets the tolerance
    model = build_model(stance.contact_set(), "pp", 8, linearization="certified",
                        tolerance=1e-3)
    assert model.stats.tolerance_met and model.stats.bound_achieved <= 1e-3
    assert model.stats.generators_used > 8 and model.stats.certify_rounds >= 2


def test_stats_of_a_certified_model():
    stance = _capped_stance()
    for tolerance in (1e-3, 1e-4):
        model = build_model(stance.contact_set(), "pp", 8, 2.0, linearization="certified",
                            tolerance=tolerance)
        stats = model.stats
        assert stats.tolerance_met and 0.0 <= stats.bound_achieved <= tolerance
        assert stats.pivots > 0 and stats.certify_rounds >= 1 and stats.generators_used >= 8
        hausdorff = polygon_hausdorff(model.support_polygon().vertices,
                                      model.certified.outer.vertices)
        assert stats.bound_achieved == pytest.approx(hausdorff, abs=1e-9)


def test_per_point_friction():
    """Every point its own mu (0.2 ... 0.9) on tilted feet: the certified answer against
    the conic reference with the same per-point friction."""
    tilt = rotation_about([1, 0, 0], np.radians(20))
    stance = rectangles_stance([[0.0, 0.15, 0.0], [0.2, -0.15, 0.1]], [tilt, tilt.T],
                               friction=np.linspace(0.2, 0.9, 8))
    rng = np.random.default_rng(4)
    for emax in (0.0, 2.0):
        model = build_model(stance.contact_set(), "pp", 8, emax, linearization="certified",
                            tolerance=1e-3)
        assert model.stats.tolerance_met
        scalar = build_model(stance.contact_set(friction=0.2), "pp", 8, emax,
                             linearization="certified", tolerance=1e-3)
        assert model.support_polygon().area > scalar.support_polygon().area + 1e-3
        ref = ConicEquilibrium.of(stance, emax)
        coms = np.vstack([band_coms(model, rng, 60, 2.5e-3),
                          com_box(stance.points, 20, rng)[:, :2]])
        accepted = model.check(np.column_stack([coms, np.zeros(len(coms))])).equilibrium
        verdicts = ref.verdicts(coms)
        assert accepted.sum() >= 10
        assert np.all(verdicts[accepted] == FEASIBLE)
        inner = model.support_polygon()
        for theta in np.linspace(0, 2 * np.pi, 12, endpoint=False):
            a = np.array([np.cos(theta), np.sin(theta)])
            h_true, h_in = ref.support(a).value, (inner.vertices @ a).max()
            assert h_true - 1e-3 - SOLVER <= h_in <= h_true + SOLVER


@pytest.mark.parametrize("name", ["one_45deg", "two_45deg", "one_wall"])
def test_empty_stances(name):
    stance = sloped_stances_that_cannot_hold_gravity()[name]
    for emax in (0.0, 2.0):
        model = build_model(stance.contact_set(), "pp", 8, emax, linearization="certified",
                            tolerance=1e-3)
        assert model.support_polygon().empty and model.certified.outer.empty
        assert model.stats.tolerance_met
        assert not model.check(np.array([[0.0, 0.0, 1.0]])).equilibrium[0]
        assert ConicEquilibrium.of(stance, emax).support((1.0, 0.0)).verdict == INFEASIBLE


def test_robust_shift_too_large_is_empty():
    """emax so large that the shifted apexes alone outweigh the robot: no CoM."""
    stance = flat_biped()
    model = build_model(stance.contact_set(), "pp", 8, 60.0, linearization="certified",
                        tolerance=1e-3)
    assert model.support_polygon().empty and model.stats.tolerance_met
    assert ConicEquilibrium.of(stance, 60.0).support((1.0, 0.0)).verdict == INFEASIBLE


def _accepted_are_feasible(model, ref, coms):
    accepted = model.check(np.column_stack([coms, np.ones(len(coms))])).equilibrium
    verdicts = ref.verdicts(coms)
    assert np.all(verdicts[accepted] == FEASIBLE)
    return accepted, verdicts


def test_unbounded_whole_plane_and_lines():
    rng = np.random.default_rng(5)
    grid = rng.uniform(-REACH, REACH, size=(40, 2))
    # facing walls: every CoM (the whole plane)
    walls = facing_walls()
    model = build_model(walls.contact_set(), "pp", 8, 2.0, linearization="certified",
                        tolerance=1e-3)
    assert not model.support_polygon().bounded and model.stats.tolerance_met
    accepted, verdicts = _accepted_are_feasible(model, ConicEquilibrium.of(walls, 2.0), grid)
    assert accepted.all()
    # facing point contacts: the line c_y = 0
    points = facing_point_contacts()
    model = build_model(points.contact_set(), "pp", 8, linearization="certified",
                        tolerance=1e-3)
    region = model.support_polygon()
    assert not region.bounded and not region.empty and model.stats.tolerance_met
    on_line = np.column_stack([grid[:, 0], np.zeros(len(grid))])
    off_line = on_line + [0.0, 2e-3]
    assert model.check(np.column_stack([on_line, np.ones(len(grid))])).equilibrium.all()
    assert not model.check(np.column_stack([off_line, np.ones(len(grid))])).equilibrium.any()
    ref = ConicEquilibrium.of(points)
    assert np.all(ref.verdicts(on_line) == FEASIBLE)
    assert np.all(ref.verdicts(off_line) == INFEASIBLE)


HANDS_AND_FOOT = (
    np.array([[-0.5, 0.0, 1.0], [0.5, 0.0, 1.2], [0.0, 0.1, 0.0], [0.1, 0.1, 0.0],
              [0.0, 0.2, 0.0], [0.1, 0.2, 0.0]]),
    np.array([[1.0, 0.0, 0.3], [-1.0, 0.0, 0.3]] + [[0.0, 0.0, 1.0]] * 4))


@pytest.mark.parametrize("tolerance", [1e-2, 1e-3])
def test_unbounded_region_with_vertices_and_rays(tolerance):
    """Two hands on facing tilted walls and a foot: a region with vertices and two rays,
    certified within the REACH square. At 1 mm it takes the cap (1024 generators), whose
    outer trace hit the kernel's pivot limit before 38fdf21."""
    points, normals = HANDS_AND_FOOT
    stance = ContactSet(points, normals, friction=0.5)
    model = build_model(stance, "pp", 8, linearization="certified", tolerance=tolerance)
    region = model.support_polygon()
    assert not region.bounded and region.vertices.shape[0] >= 3
    assert model.stats.tolerance_met and model.stats.bound_achieved <= tolerance
    ref = ConicEquilibrium.of(stance)
    rng = np.random.default_rng(6)
    coms = np.vstack([band_coms(model, rng, 40, 2e-2), rng.uniform(-3, 3, size=(20, 2))])
    accepted, verdicts = _accepted_are_feasible(model, ref, coms)
    assert accepted.sum() >= 10
    centre = points[:, :2].mean(axis=0)
    compared = 0
    for theta in np.linspace(0, 2 * np.pi, 48, endpoint=False):
        a = np.array([np.cos(theta), np.sin(theta)])
        truth = ref.support(a)
        if truth.verdict != FEASIBLE or truth.value >= a @ ref.origin + 1e3 - 1.0:
            continue
        h_in = polygon_support(region, a, ref.origin)
        assert h_in <= truth.value + SOLVER * max(1.0, abs(truth.value))
        if np.all(np.abs(truth.com - centre) <= REACH):
            compared += 1
            assert h_in >= truth.value - tolerance - SOLVER * max(1.0, abs(truth.value))
    assert compared >= 6


@pytest.mark.parametrize("tolerance", [0, 0.0, -1, -1e-3, float("nan"), float("inf"), "x", None])
def test_bad_tolerance_raises_value_error_naming_it(tolerance):
    stance = flat_biped().contact_set()
    with pytest.raises(ValueError, match="tolerance"):
        build_model(stance, "pp", 8, linearization="certified", tolerance=tolerance)


@pytest.mark.parametrize("method", ["lp", "ip", "ipr", "qf"])
def test_certified_is_pp_only(method):
    with pytest.raises(ValueError, match="linearization"):
        build_model(flat_biped().contact_set(), method, 8, linearization="certified")


def test_certified_refuses_cdd():
    with pytest.raises(ValueError, match="projection"):
        build_model(flat_biped().contact_set(), "pp", 8, linearization="certified",
                    projection="cdd")
