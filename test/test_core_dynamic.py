"""Dynamic equilibrium (CoM accelerations, zero angular-momentum rate): the contract's API
against an independent reference written from the Newton-Euler equations
(test/dynamic_reference.py: HiGHS per pair, scipy linprog for support functions, Clarabel
for the true cones), hand-derived cases, the static path, and hostile inputs."""
from __future__ import annotations

import numpy as np
import pytest

from dynamic_reference import DynamicConic, DynamicReference
from stances import (GRAVITY, MASS, facing_walls, random_rectangles_stance,
                     rectangles_stance, signed_distance_to_hull, varied_friction)

from robust_equilibrium_ros import build_model
from robust_equilibrium_ros.examples import rotation_about
from robust_equilibrium_ros.wrench import newton_euler_wrench

#: CoMs closer than this [m] to the boundary are not compared (either verdict is right to
#: the solvers' tolerances)
NEAR = 1e-6
SEED = 180_18
GENERATORS = (4, 6, 8, 16, 32, 64)


def random_pairs(rng, stance, count: int, shared: int = 5):
    """``count`` (CoM, acceleration) pairs: |a_xy| <= 5 m/s^2, a_z in [-5, 5], CoMs in the
    contacts' box grown by 0.3 m at 0.5-1.2 m above the highest contact; the second half
    shares accelerations in groups of ``shared`` (a batch at one acceleration), a few are
    zero (the static path inside a dynamic batch)."""
    low = stance.points[:, :2].min(axis=0) - 0.3
    high = stance.points[:, :2].max(axis=0) + 0.3
    top = stance.points[:, 2].max()
    coms = np.column_stack([rng.uniform(low, high, (count, 2)),
                            rng.uniform(top + 0.5, top + 1.2, count)])
    radius = 5.0 * np.sqrt(rng.uniform(0, 1, count))
    angle = rng.uniform(0, 2 * np.pi, count)
    accelerations = np.column_stack([radius * np.cos(angle), radius * np.sin(angle),
                                     rng.uniform(-5, 5, count)])
    # every other CoM near where flat feet would balance it (the contacts' centroid
    # shifted by z a_xy / (g + a_z)), so that both verdicts are common
    near = slice(0, count, 2)
    shift = (coms[near, 2:3] - stance.points[:, 2].mean()) * accelerations[near, :2] \
        / (GRAVITY + accelerations[near, 2:3])
    coms[near, :2] = stance.points[:, :2].mean(axis=0) + shift \
        + rng.normal(0, 0.1, (len(range(count)[near]), 2))
    half = count // 2
    groups = np.repeat(np.arange(half, count, shared), shared)[:count - half]
    accelerations[half:] = accelerations[groups]
    coms[half:, 2] = coms[groups, 2]          # same height: one region per group
    accelerations[:2] = 0.0
    return coms, accelerations


def _suite(stances: int, pairs: int, seed: int):
    rng = np.random.default_rng(seed)
    for index in range(stances):
        contacts = 2 + index % 5                                   # 2..6
        m = GENERATORS[index % len(GENERATORS)] if contacts <= 4 else (4, 8)[index % 2]
        emax = float(rng.uniform(0, 5)) if index % 3 else 0.0
        stance = random_rectangles_stance(rng, contacts, friction=lambda r: float(
            r.choice([0.3, 0.5, 0.8, 1.2])))
        yield stance, m, emax, *random_pairs(rng, stance, pairs)


def _compare_verdicts(stances: int, pairs: int, seed: int):
    compared = feasible = near = 0
    for stance, m, emax, coms, accelerations in _suite(stances, pairs, seed):
        contacts = stance.contact_set()
        reference = DynamicReference(stance, m, emax)
        expected = np.array([reference.feasible(c, a) for c, a in zip(coms, accelerations)])
        pp = build_model(contacts, "pp", m, emax).check(coms, accelerations=accelerations)
        lp = build_model(contacts, "lp", m, emax).check(coms, accelerations=accelerations)
        clear = np.abs(pp.margin) > NEAR
        assert np.array_equal(pp.equilibrium[clear], expected[clear]), (m, emax)
        assert np.array_equal(lp.equilibrium[clear], expected[clear]), (m, emax)
        assert np.array_equal(pp.equilibrium, pp.margin >= -1e-9)
        compared += int(clear.sum())
        near += int((~clear).sum())
        feasible += int(expected[clear].sum())
    return compared, feasible, near


def test_verdicts_of_pp_and_lp_match_the_reference_lp_on_10000_pairs():
    """200 seeded stances (2-6 rectangles, 4-64 generators, emax 0-5 N) x 50 pairs: pp's
    and lp's verdicts are the reference LP's on every pair not within 1e-6 m of the
    boundary; both verdicts are well represented."""
    compared, feasible, near = _compare_verdicts(200, 50, SEED)
    assert compared + near == 10_000
    assert near < 50
    assert 0.1 < feasible / compared < 0.9


@pytest.mark.long
def test_verdicts_on_50000_more_pairs():
    compared, feasible, near = _compare_verdicts(1000, 50, SEED + 1)
    assert near < 250 and 0.1 < feasible / compared < 0.9


# ---------------------------------------------------------------- regions and margins

def _bounded_cases(count: int, seed: int):
    """(stance, m, emax, acceleration, height) with a bounded non-empty region."""
    rng = np.random.default_rng(seed)
    found = []
    while len(found) < count:
        contacts = int(rng.integers(2, 5))
        m = int(rng.choice([4, 8, 16]))
        emax = float(rng.uniform(0, 5)) if rng.random() < 0.5 else 0.0
        stance = random_rectangles_stance(rng, contacts, max_tilt=np.radians(20),
                                          friction=varied_friction)
        acceleration = np.array([*rng.uniform(-2.5, 2.5, 2), rng.uniform(-4, 4)])
        height = float(stance.points[:, 2].max() + rng.uniform(0.6, 1.1))
        polygon = build_model(stance.contact_set(), "pp", m, emax).support_polygon(
            acceleration=acceleration, height=height)
        if not polygon.empty and polygon.bounded and polygon.vertices.shape[0] >= 3:
            found.append((stance, m, emax, acceleration, height, polygon))
    return found


def _rotated(normal, angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([c * normal[0] - s * normal[1], s * normal[0] + c * normal[1]])


def test_dynamic_region_support_values_and_margins_match_brute_force():
    """On 12 bounded dynamic regions: the polygon's support value equals the reference
    LP's in 96 directions, and the margins of 200 CoMs equal the signed distance to the
    hull of the reference LP's maximizers (96 directions plus both sides of each edge
    normal, so every vertex is among them)."""
    rng = np.random.default_rng(7)
    for stance, m, emax, acceleration, height, polygon in _bounded_cases(12, 3):
        reference = DynamicReference(stance, m, emax)
        directions = [np.array([np.cos(t), np.sin(t)])
                      for t in np.linspace(0, 2 * np.pi, 96, endpoint=False)]
        scale = max(1.0, float(np.abs(polygon.vertices).max()))
        maximizers = []
        for d in directions:
            value, point = reference.region_support(d, acceleration, height)
            assert abs(value - (polygon.vertices @ d).max()) <= 1e-7 * scale
            maximizers.append(point)
        for normal in polygon.normals:
            for side in (-1e-4, 1e-4):
                maximizers.append(reference.region_support(_rotated(normal, side),
                                                           acceleration, height)[1])
        low, high = polygon.vertices.min(axis=0) - 0.2, polygon.vertices.max(axis=0) + 0.2
        coms = np.column_stack([rng.uniform(low, high, (200, 2)), np.full(200, height)])
        model = build_model(stance.contact_set(), "pp", m, emax)
        margin = model.check(coms, accelerations=np.tile(acceleration, (200, 1))).margin
        brute = signed_distance_to_hull(np.array(maximizers), coms[:, :2])
        np.testing.assert_allclose(margin, brute, atol=1e-6 * scale)
        # each pair alone (its own region, measured on the traced chain) agrees too
        alone = build_model(stance.contact_set(), "pp", m, emax).check(
            coms[:20], accelerations=np.tile(acceleration, (20, 1))
            + np.arange(20)[:, None] * [0.0, 0.0, 1e-13])
        np.testing.assert_allclose(alone.margin, brute[:20], atol=1e-6 * scale)


def test_lone_pairs_and_shared_regions_give_the_same_margins():
    """A batch of distinct accelerations (one trace per pair, measured on the chain) and
    the same pairs twice each (cached polygons) give the same margins."""
    rng = np.random.default_rng(11)
    stance = random_rectangles_stance(rng, 3, friction=0.5)
    coms, accelerations = random_pairs(rng, stance, 300)
    accelerations[150:] += rng.uniform(-1e-3, 1e-3, (150, 3))     # all distinct
    accelerations[:2] = rng.uniform(-1, 1, (2, 3))
    once = build_model(stance.contact_set(), "pp", 16).check(coms, accelerations=accelerations)
    twice = build_model(stance.contact_set(), "pp", 16).check(
        np.repeat(coms, 2, axis=0), accelerations=np.repeat(accelerations, 2, axis=0))
    np.testing.assert_allclose(once.margin, twice.margin[::2], atol=1e-9, rtol=0)
    assert np.array_equal(once.equilibrium, twice.equilibrium[::2])


def test_flat_feet_region_is_the_zmp_shift_of_the_static_region():
    """Hand-derived: on flat ground with ample friction, the CoMs at height z that balance
    a (|a_xy| < mu (g + a_z)) are the static region shifted by z a_xy / (g + a_z)."""
    yaw = rotation_about([0, 0, 1], 0.2)
    stance = rectangles_stance([[0.0, 0.12, 0.0], [0.1, -0.12, 0.0]], [yaw, yaw.T], 1.0)
    model = build_model(stance.contact_set(), "pp", 16)
    static = model.support_polygon()
    for acceleration, z in (((1.0, -0.5, 0.0), 0.9), ((-2.0, 1.0, 3.0), 1.1),
                            ((0.5, 0.5, -4.0), 0.7)):
        shift = z * np.array(acceleration[:2]) / (GRAVITY + acceleration[2])
        region = model.support_polygon(acceleration=acceleration, height=z)
        np.testing.assert_allclose(np.sort(region.vertices, axis=0),
                                   np.sort(static.vertices + shift, axis=0), atol=1e-9)


def test_margin_is_measured_at_the_coms_height():
    """The same xy and horizontal acceleration at two heights: different regions
    (the shift grows with z), each pair measured against its own."""
    stance = rectangles_stance([[0.0, 0.12, 0.0], [0.0, -0.12, 0.0]],
                               [np.eye(3), np.eye(3)], 1.0)
    model = build_model(stance.contact_set(), "pp", 8)
    coms = np.array([[0.2, 0.0, 0.5], [0.2, 0.0, 2.0]])
    accelerations = np.tile([4.0, 0.0, 0.0], (2, 1))
    result = model.check(coms, accelerations=accelerations)
    # region: x in [-0.1, 0.1] + z * 4 / g (|y| <= 0.17 is farther), signed distance in x
    shifts = np.array([0.5, 2.0]) * 4 / GRAVITY
    expected = np.minimum(0.2 - (-0.1 + shifts), 0.1 + shifts - 0.2)
    np.testing.assert_allclose(result.margin, expected, atol=1e-9)


# ---------------------------------------------------------------- acceleration polygons

def _random_stances_and_coms(rng, count: int, max_tilt_degrees: float, emax_high: float,
                             spread: float):
    """``count`` times (stance, m, emax, com): 2, 3, 4 random rectangles (tilted up to
    ``max_tilt_degrees``, varied friction), m = 4, 8, 16 in turn, emax uniform in
    [0, emax_high] [N m], the CoM 0.9 m above the contacts' mean, shifted up to
    ``spread`` [m] in x and y. Drawn from ``rng`` lazily, so a caller's own draws
    between two cases keep their place in the sequence."""
    for index in range(count):
        stance = random_rectangles_stance(rng, 2 + index % 3,
                                          max_tilt=np.radians(max_tilt_degrees),
                                          friction=varied_friction)
        m, emax = (4, 8, 16)[index % 3], float(rng.uniform(0, emax_high))
        centre = stance.points.mean(axis=0)
        yield stance, m, emax, centre + [*rng.uniform(-spread, spread, 2), 0.9]


def test_acceleration_polygons_match_the_reference_support_lps():
    """At 10 CoMs of random stances, the acceleration polygon's support value equals the
    reference LP's in 48 directions (and both agree on empty)."""
    rng = np.random.default_rng(5)
    checked = 0
    for stance, m, emax, com in _random_stances_and_coms(rng, 10, 20, 5, 0.1):
        model = build_model(stance.contact_set(), "pp", m, emax)
        reference = DynamicReference(stance, m, emax)
        vertical = float(rng.uniform(-3, 3))
        polygon = model.acceleration_polygon(com, vertical_acceleration=vertical)
        for t in np.linspace(0, 2 * np.pi, 48, endpoint=False):
            d = np.array([np.cos(t), np.sin(t)])
            value, _ = reference.acceleration_support(d, com, vertical)
            if polygon.empty:
                assert value == -np.inf
                continue
            mine = (polygon.vertices @ d).max() if polygon.bounded else None
            if value >= 0.999 * 1e3 or mine is None:
                continue
            assert abs(value - mine) <= 1e-6 * max(1.0, abs(value))
            checked += 1
    assert checked > 200


def test_acceleration_polygon_by_hand_on_flat_feet():
    """Flat feet, CoM at height h above (x0, 0): a_x in g/h [x0 - x_max... ] reversed:
    the ZMP x0 - h a_x / g must stay in the feet's x range [-0.1, 0.1]."""
    stance = rectangles_stance([[0.0, 0.12, 0.0], [0.0, -0.12, 0.0]],
                               [np.eye(3), np.eye(3)], 2.0)
    model = build_model(stance.contact_set(), "pp", 8)
    polygon = model.acceleration_polygon([0.05, 0.0, 1.0])
    x = polygon.vertices[:, 0]
    np.testing.assert_allclose([x.min(), x.max()], [(0.05 - 0.1) * GRAVITY,
                                                    (0.05 + 0.1) * GRAVITY], atol=1e-9)
    y = polygon.vertices[:, 1]
    np.testing.assert_allclose([y.min(), y.max()], [-(0.12 + 0.05) * GRAVITY,
                                                    (0.12 + 0.05) * GRAVITY], atol=1e-9)


def test_max_acceleration_matches_the_reference_lp():
    rng = np.random.default_rng(9)
    answered = 0
    for stance, m, emax, com in _random_stances_and_coms(rng, 30, 25, 3, 0.15):
        direction = rng.normal(size=3)
        for method in ("pp", "lp"):
            model = build_model(stance.contact_set(), method, m, emax)
            expected = DynamicReference(stance, m, emax).max_acceleration(com, direction)
            value = model.max_acceleration(com, direction)
            if expected == -1.0 or not np.isfinite(expected):
                assert value == expected
            else:
                assert value == pytest.approx(expected, abs=1e-6, rel=1e-6)
                answered += 1
    assert answered > 20


def test_max_acceleration_special_values():
    """Flat feet: straight up is unbounded (inf), straight down stops at g (free fall),
    a CoM off the feet is infeasible at rest (-1); a horizontal direction stops where
    the acceleration polygon does."""
    stance = rectangles_stance([[0.0, 0.12, 0.0], [0.0, -0.12, 0.0]],
                               [np.eye(3), np.eye(3)], 2.0)
    model = build_model(stance.contact_set(), "pp", 8)
    assert model.max_acceleration([0, 0, 1], [0, 0, 1]) == np.inf
    assert model.max_acceleration([0, 0, 1], [0, 0, -1]) == pytest.approx(GRAVITY, rel=1e-9)
    assert model.max_acceleration([0.5, 0, 1], [1, 0, 0]) == -1.0
    assert model.max_acceleration([0.05, 0, 1], [2, 0, 0]) == pytest.approx(
        (0.05 + 0.1) * GRAVITY / 2, rel=1e-9)


# ---------------------------------------------------------------- certified cones

def test_certified_dynamic_answers_are_safe_for_the_true_cones():
    """Certified pp with accelerations: an accepted pair is feasible for the true cones
    (Clarabel); a rejected pair that the cones allow lies within the tolerance."""
    rng = np.random.default_rng(13)
    tolerance = 1e-3
    decided = 0
    for index in range(4):
        stance = random_rectangles_stance(rng, 2 + index % 2, max_tilt=np.radians(20),
                                          friction=0.5)
        emax = 1.0 if index % 2 else 0.0
        model = build_model(stance.contact_set(), "pp", 8, emax, linearization="certified",
                            tolerance=tolerance)
        conic = DynamicConic.of(stance, emax)
        coms, accelerations = random_pairs(rng, stance, 30, shared=3)
        accelerations *= 0.5
        result = model.check(coms, accelerations=accelerations)
        for com, acceleration, inside, margin in zip(coms, accelerations, result.equilibrium,
                                                     result.margin):
            verdict = conic.check_pair(com, acceleration).verdict
            if inside:
                assert verdict != "infeasible"
            elif verdict == "feasible":
                assert margin >= -tolerance - 1e-9
            decided += verdict != "unclear"
    assert decided > 100


def test_certified_acceleration_polygon_brackets_the_true_cones():
    stance = random_rectangles_stance(np.random.default_rng(17), 2, max_tilt=np.radians(15),
                                      friction=0.6)
    model = build_model(stance.contact_set(), "pp", 8, linearization="certified",
                        tolerance=1e-3)
    com = stance.points.mean(axis=0) + [0.0, 0.0, 0.9]
    polygon = model.acceleration_polygon(com)
    conic = DynamicConic.of(stance)
    # every vertex of the certified polygon is a feasible acceleration for the true cones
    for ax, ay in polygon.vertices:
        assert conic.check_pair(com, [ax * 0.999999, ay * 0.999999, 0.0]).verdict != "infeasible"


# ---------------------------------------------------------------- the static path

STATIC_METHODS = [("pp", {}), ("pp", {"projection": "cdd"}),
                  ("pp", {"linearization": "certified"}), ("lp", {}), ("ip", {}),
                  ("ipr", {}), ("qf", {})]


@pytest.mark.parametrize("method, options", STATIC_METHODS)
def test_zero_accelerations_give_the_static_answer_bit_for_bit(method, options):
    stance = rectangles_stance([[0.0, 0.12, 0.0], [0.1, -0.12, 0.02]],
                               [np.eye(3), rotation_about([1, 0, 0], 0.05)], 0.5)
    rng = np.random.default_rng(3)
    coms = np.column_stack([rng.uniform(-0.3, 0.3, (200, 2)), np.full(200, 0.9)])
    static = build_model(stance.contact_set(), method, 8, **options).check(coms)
    moving = build_model(stance.contact_set(), method, 8, **options).check(
        coms, accelerations=np.zeros((200, 3)))
    assert np.array_equal(static.equilibrium, moving.equilibrium)
    assert np.array_equal(static.margin, moving.margin, equal_nan=True)
    if method != "lp":
        model = build_model(stance.contact_set(), method, 8, **options)
        assert model.support_polygon(acceleration=(0.0, 0.0, 0.0)) is model.support_polygon()


def test_zero_rows_of_a_mixed_batch_get_the_static_answer():
    stance = rectangles_stance([[0.0, 0.12, 0.0], [0.1, -0.12, 0.0]],
                               [np.eye(3), np.eye(3)], 0.5)
    model = build_model(stance.contact_set(), "pp", 8)
    rng = np.random.default_rng(4)
    coms = np.column_stack([rng.uniform(-0.3, 0.3, (100, 2)), np.full(100, 0.9)])
    accelerations = np.zeros((100, 3))
    accelerations[::2] = rng.uniform(-2, 2, (50, 3))
    mixed = model.check(coms, accelerations=accelerations)
    static = model.check(coms[1::2])
    assert np.array_equal(mixed.margin[1::2], static.margin)


@pytest.mark.parametrize("method", ["ip", "ipr", "qf"])
def test_static_methods_refuse_accelerations_naming_the_method(method):
    stance = rectangles_stance([[0.0, 0.12, 0.0], [0.1, -0.12, 0.0]],
                               [np.eye(3), np.eye(3)], 0.5)
    model = build_model(stance.contact_set(), method, 8)
    coms = np.array([[0.0, 0.0, 0.9], [0.1, 0.0, 0.9]])
    with pytest.raises(ValueError, match=f"'{method}'.*'pp' or 'lp'"):
        model.check(coms, accelerations=[[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    with pytest.raises(ValueError, match=f"'{method}'"):
        model.support_polygon(acceleration=(0.0, 0.0, 1.0))
    with pytest.raises(ValueError, match=f"'{method}'"):
        model.acceleration_polygon([0, 0, 0.9])
    with pytest.raises(ValueError, match=f"'{method}'"):
        model.max_acceleration([0, 0, 0.9], [1, 0, 0])


# ---------------------------------------------------------------- edge cases

def test_free_fall_and_faster_downward_are_answers():
    """F_z <= 0 on flat ground: with a = -g exactly and emax = 0 every CoM balances (no
    force needed); with a horizontal part, or emax > 0, or faster downward, none does."""
    stance = rectangles_stance([[0.0, 0.12, 0.0], [0.1, -0.12, 0.0]],
                               [np.eye(3), np.eye(3)], 0.5).contact_set()
    coms = np.array([[0.0, 0.0, 0.9], [5.0, -3.0, 0.9]])
    model = build_model(stance, "pp", 8)
    assert model.check(coms, accelerations=np.tile([0, 0, -GRAVITY], (2, 1))).equilibrium.all()
    assert model.support_polygon(acceleration=(0, 0, -GRAVITY)).normals.shape[0] == 0
    for acceleration in ((1.0, 0.0, -GRAVITY), (0.0, 0.0, -12.0), (2.0, 1.0, -30.0)):
        result = model.check(coms, accelerations=np.tile(acceleration, (2, 1)))
        assert not result.equilibrium.any()
        assert model.support_polygon(acceleration=acceleration, height=0.9).empty
    robust = build_model(stance, "pp", 8, emax=2.0)
    assert robust.support_polygon(acceleration=(0, 0, -GRAVITY)).empty
    lp = build_model(stance, "lp", 8)
    assert lp.check(coms, accelerations=np.tile([0, 0, -GRAVITY], (2, 1))).equilibrium.all()


def test_free_fall_between_facing_walls_is_a_strip_that_matches_the_reference():
    """Hands on facing walls can pull the CoM sideways in free fall: with a = (0.5, 0, -g)
    the region is a strip (F_z = 0, module docstring of dynamic.py); verdicts agree with
    the reference LP at random CoMs."""
    stance = facing_walls(friction=1.0)
    rng = np.random.default_rng(21)
    for acceleration in ((0.5, 0.0, -GRAVITY), (0.3, 0.4, -GRAVITY), (0.0, 1.0, -12.0)):
        model = build_model(stance.contact_set(), "pp", 8)
        reference = DynamicReference(stance, 8)
        coms = np.column_stack([rng.uniform(-1, 1, (80, 2)), np.full(80, 1.0)])
        result = model.check(coms, accelerations=np.tile(acceleration, (80, 1)))
        expected = np.array([reference.feasible(c, acceleration) for c in coms])
        clear = np.abs(result.margin) > NEAR
        assert np.array_equal(result.equilibrium[clear], expected[clear])


@pytest.mark.parametrize("acceleration", [(0.0, 0.0, -GRAVITY), (0.5, 0.0, -GRAVITY)])
def test_a_failed_free_fall_lp_is_an_error_not_a_region(monkeypatch, acceleration):
    """The free-fall LPs' statuses (solvers/verdict.py): a solver failure raises
    EquilibriumError naming the LP and the backend's words, never a plane, strip or
    empty region."""
    from robust_equilibrium_ros import EquilibriumError
    from robust_equilibrium_ros import dynamic
    from robust_equilibrium_ros.solvers import LPSolution, LPStatus

    model = build_model(facing_walls(friction=1.0).contact_set(), "pp", 8)
    monkeypatch.setattr(dynamic, "solve_lp", lambda *args, **kwargs: LPSolution(
        LPStatus.ERROR, message="iteration limit"))
    with pytest.raises(EquilibriumError, match="free-fall LP failed.*iteration limit"):
        model.support_polygon(acceleration=acceleration, height=1.0)


def test_newton_euler_wrench_by_hand():
    """m = 2 kg, a = (1, 0, 0), c = (0, 0, 1), g = 10: F = (2, 0, 20), c x F = (0, 2, 0);
    about o = (1, 0, 0): (c - o) x F = (-1, 0, 1) x (2, 0, 20) = (0, 22, 0)."""
    np.testing.assert_allclose(newton_euler_wrench([0, 0, 1], [1, 0, 0], 2.0, 10.0),
                               [2, 0, 20, 0, 2, 0])
    np.testing.assert_allclose(newton_euler_wrench([[0, 0, 1]] * 2, [[1, 0, 0]] * 2, 2.0, 10.0,
                                                   origin=[1, 0, 0]),
                               [[2, 0, 20, 0, 22, 0]] * 2)


HOSTILE_ACCELERATIONS = [np.full((2, 3), np.nan), [[0, 0, np.inf], [0, 0, 0]],
                         np.zeros((2, 2)), np.zeros((3, 3)), np.zeros(6), "fast",
                         [[1j, 0, 0], [0, 0, 0]], [[1e9, 0, 0], [0, 0, 0]], [[None] * 3] * 2]


@pytest.mark.parametrize("method", ["pp", "lp", "ipr"])
@pytest.mark.parametrize("accelerations", HOSTILE_ACCELERATIONS)
def test_bad_accelerations_raise_value_error_naming_the_field(method, accelerations):
    stance = rectangles_stance([[0.0, 0.12, 0.0], [0.1, -0.12, 0.0]],
                               [np.eye(3), np.eye(3)], 0.5)
    model = build_model(stance.contact_set(), method, 8)
    with pytest.raises(ValueError, match="accelerations"):
        model.check(np.array([[0.0, 0.0, 0.9], [0.1, 0.0, 0.9]]), accelerations=accelerations)


def test_other_bad_dynamic_inputs_name_their_field():
    stance = rectangles_stance([[0.0, 0.12, 0.0], [0.1, -0.12, 0.0]],
                               [np.eye(3), np.eye(3)], 0.5)
    model = build_model(stance.contact_set(), "pp", 8)
    with pytest.raises(ValueError, match="coms"):          # height needed, not given
        model.check([[0.0, 0.0]], accelerations=[[1.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="coms"):
        model.check([[0.0, 0.0, np.nan]], accelerations=[[1.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="height"):
        model.support_polygon(acceleration=(1.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="height"):
        model.support_polygon(acceleration=(1.0, 0.0, 0.0), height=np.inf)
    with pytest.raises(ValueError, match="acceleration"):
        model.support_polygon(acceleration=(1.0, 0.0))
    with pytest.raises(ValueError, match="com"):
        model.acceleration_polygon([0.0, np.nan, 1.0])
    with pytest.raises(ValueError, match="vertical_acceleration"):
        model.acceleration_polygon([0.0, 0.0, 1.0], vertical_acceleration=np.nan)
    with pytest.raises(ValueError, match="direction"):
        model.max_acceleration([0.0, 0.0, 1.0], [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="direction"):
        model.max_acceleration([0.0, 0.0, 1.0], [np.inf, 0.0, 0.0])
    # a vertical acceleration needs no height: (n, 2) CoMs are answered
    result = model.check([[0.0, 0.0], [2.0, 0.0]], accelerations=[[0, 0, 1.0], [0, 0, 1.0]])
    assert result.equilibrium.tolist() == [True, False]
    assert model.check(np.zeros((0, 3)), accelerations=np.zeros((0, 3))).equilibrium.size == 0


def test_support_polygon_of_an_acceleration_agrees_with_check():
    stance = random_rectangles_stance(np.random.default_rng(23), 3, friction=0.6)
    model = build_model(stance.contact_set(), "pp", 8, 1.0)
    acceleration, height = np.array([0.8, -0.4, 1.5]), 1.2
    polygon = model.support_polygon(acceleration=acceleration, height=height)
    rng = np.random.default_rng(1)
    coms = np.column_stack([rng.uniform(-1, 1, (100, 2)), np.full(100, height)])
    result = model.check(coms, accelerations=np.tile(acceleration, (100, 1)))
    assert np.array_equal(result.margin, polygon.signed_distance(coms[:, :2]))
    assert MASS == stance.mass


def test_one_pair_per_call_equals_the_batch_and_cdd_models_answer_accelerations():
    """A controller's one-pair calls (the scalar path) give the batch's margins; a pp model
    built by cdd answers accelerations with the traced regions (the same answers)."""
    rng = np.random.default_rng(29)
    stance = random_rectangles_stance(rng, 2, friction=0.6)
    coms, accelerations = random_pairs(rng, stance, 40)
    accelerations[:2] = [[0.5, 0.2, 0.1], [0.0, 0.0, 2.0]]
    batch = build_model(stance.contact_set(), "pp", 8).check(coms, accelerations=accelerations)
    model = build_model(stance.contact_set(), "pp", 8)
    alone = np.array([model.check(c[None], accelerations=a[None]).margin[0]
                      for c, a in zip(coms, accelerations)])
    np.testing.assert_allclose(alone, batch.margin, atol=1e-12, rtol=0)
    cdd = build_model(stance.contact_set(), "pp", 8, projection="cdd").check(
        coms, accelerations=accelerations)
    np.testing.assert_allclose(cdd.margin, batch.margin, atol=1e-12, rtol=0)
