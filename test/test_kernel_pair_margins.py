"""The C pair margins (_dynamic.c, kernel.pair_margins: one region per (CoM, acceleration)
pair, the margin measured on its vertex chain) against their numpy twin below, the former
Python implementation of dynamic.PairMargins (the same IEEE operations; the C path now
computes each vertex afresh from its basis, so to rounding), and the fallback flags where
the chain cannot be used. The warm chains (_pair_chain.c: a nearby pair's chain of bases
confirmed by LP duality instead of a trace) against the cold path (every region traced) in
any order of the pairs, and a chain library shared by many calls (whatever it holds)
against the cold path too, and against HiGHS on the equations
(test/dynamic_reference.py)."""
from __future__ import annotations

import numpy as np
import pytest

from types import SimpleNamespace

from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.dynamic import FREE_FALL_TOLERANCE
from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.kernel import TraceStatus, pair_library, pair_margins, trace_chain
from robust_equilibrium_ros.polygon import BOUNDARY_TOLERANCE, MIN_EDGE_LENGTH
from robust_equilibrium_ros.tracing import MAX_VERTEX_DISTANCE, PIVOTS_PER_COLUMN

from dynamic_reference import DynamicReference
from stances import random_rectangles_stance


def numpy_twin(w, xy, keys):
    """(margins, fallback) as dynamic.PairMargins computed them in numpy."""
    V = w.V
    L = {True: np.ascontiguousarray(np.vstack([-V[4], V[3]])),
         False: np.ascontiguousarray(np.vstack([V[4], -V[3]]))}
    max_pivots = PIVOTS_PER_COLUMN * (V.shape[1] + 4) + 1000
    n = xy.shape[0]
    F = w.mass * keys[:, :3]
    F[:, 2] += w.weight
    fz = F[:, 2]
    usable = np.abs(fz) > FREE_FALL_TOLERANCE * w.weight
    fz = np.where(usable, fz, 1.0)
    arm_z = keys[:, 3] - w.origin[2]
    r = np.tile(w.robust, (n, 1))
    r[:, :3] += F
    r[:, 3] -= arm_z * F[:, 1]
    r[:, 4] += arm_z * F[:, 0]
    scale = np.abs(fz)
    systems = np.empty((n, 4, V.shape[1]))
    systems[:, :3] = V[:3]
    systems[:, 3] = V[5] + (F[:, 1] / fz)[:, None] * V[4] + (F[:, 0] / fz)[:, None] * V[3]
    b = np.empty((n, 4))
    b[:, :3] = r[:, :3]
    b[:, 3] = r[:, 5] + (F[:, 1] * r[:, 4] + F[:, 0] * r[:, 3]) / fz
    b /= scale[:, None]
    points = xy - w.origin[:2]
    points[:, 0] -= r[:, 4] / fz
    points[:, 1] += r[:, 3] / fz
    out, fallback = np.full(n, np.nan), np.zeros(n, dtype=bool)
    for i in range(n):
        if not usable[i]:
            fallback[i] = True
            continue
        status, chain = trace_chain(systems[i], L[bool(fz[i] > 0)], b[i], max_pivots)
        if status == TraceStatus.EMPTY:
            out[i] = -np.inf
            continue
        if (status != TraceStatus.CLOSED or chain.shape[0] < 3
                or np.abs(chain).max() > MAX_VERTEX_DISTANCE):
            fallback[i] = True
            continue
        value = chain_distance(chain, points[i])
        fallback[i] = value is None
        out[i] = np.nan if value is None else value
    return out, fallback


def chain_distance(vertices, point):
    edges = np.concatenate([vertices[1:], vertices[:1]]) - vertices
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    if lengths.min() <= MIN_EDGE_LENGTH:
        return None
    units = edges / lengths[:, None]
    relative = point - vertices
    violation = relative[:, 0] * units[:, 1] - relative[:, 1] * units[:, 0]
    worst = float(violation.max())
    if worst <= 0.0:
        return -worst
    along = np.clip(relative[:, 0] * units[:, 0] + relative[:, 1] * units[:, 1], 0.0, lengths)
    gaps = relative - along[:, None] * units
    return -float(np.hypot(gaps[:, 0], gaps[:, 1]).min())


def c_margins(w, xy, keys, warm=False, library=None):
    """(margins, fallback) of the C call; (checked, repaired, traced) kept in
    c_margins.counts, the traces' pivots in c_margins.pivots."""
    out, fallback, (*c_margins.counts, c_margins.pivots) = pair_margins(
        w.V, w.robust, w.origin, w.mass, w.weight, xy, keys,
        PIVOTS_PER_COLUMN * (w.V.shape[1] + 4) + 1000, FREE_FALL_TOLERANCE,
        MAX_VERTEX_DISTANCE, MIN_EDGE_LENGTH, warm, library)
    c_margins.counts = tuple(c_margins.counts)
    return out, fallback


@pytest.mark.parametrize("seed", range(12))
def test_c_pair_margins_equal_the_numpy_twin(seed):
    rng = np.random.default_rng(1600 + seed)
    contacts = 2 + seed % 5
    stance = random_rectangles_stance(rng, contacts)
    emax = float(rng.uniform(0, 5)) if seed % 2 else 0.0
    model = build_model(stance.contact_set(), "pp", (4, 8, 16)[seed % 3], emax)
    w = model.dynamic_wrench
    count = 200
    centre = model.stance.points[:, :2].mean(axis=0)
    xy = centre + rng.normal(0, 0.2, (count, 2))
    keys = np.column_stack([rng.uniform(-2, 2, (count, 2)), rng.uniform(-3, 3, count),
                            rng.uniform(0.5, 1.5, count)])
    keys[:3, 2] = -model.stance.gravity          # free fall: the caller's strip
    keys[3:6] = [-40.0, 0.0, -9.0, 1.0]          # far out of reach: often empty
    twin, twin_fallback = numpy_twin(w, xy, keys)
    out, fallback = c_margins(w, xy, keys)
    np.testing.assert_array_equal(fallback, twin_fallback)
    assert fallback[:3].all()
    kept = ~fallback
    np.testing.assert_array_equal(np.isinf(out[kept]), np.isinf(twin[kept]))   # empty
    finite = kept & np.isfinite(out)
    # the vertices from a fresh factorization of their bases, the twin's from the
    # tracer's updated basis inverse: the same points to rounding
    np.testing.assert_allclose(out[finite], twin[finite], atol=1e-12, rtol=0)
    assert finite.sum() > count // 4                          # finite margins compared


def test_pair_margins_refuse_bad_arrays_naming_them():
    model = build_model(random_rectangles_stance(np.random.default_rng(3), 2).contact_set(),
                        "pp", 8)
    w = model.dynamic_wrench
    xy, keys = np.zeros((2, 2)), np.array([[0.0, 0.0, 0.0, 1.0]] * 2)
    with pytest.raises(ValueError, match="keys"):
        c_margins(w, xy, keys[:1])
    with pytest.raises(ValueError, match="xy"):
        c_margins(w, np.full((2, 2), np.nan), keys)
    with pytest.raises(ValueError, match="V"):
        pair_margins(w.V[:5], w.robust, w.origin, w.mass, w.weight, xy, keys, 100, 1e-9,
                     1e4, 1e-10)
    with pytest.raises(ValueError, match="mass"):
        pair_margins(w.V, w.robust, w.origin, -1.0, w.weight, xy, keys, 100, 1e-9, 1e4, 1e-10)
    for library in (np.zeros(10, dtype=np.int64), pair_library().astype(float),
                    pair_library()[::2], np.zeros((2, pair_library().size), dtype=np.int64)):
        with pytest.raises(ValueError, match="library"):
            c_margins(w, xy, keys, warm=True, library=library)
    frozen = pair_library()
    frozen.flags.writeable = False
    with pytest.raises(ValueError, match="library"):
        c_margins(w, xy, keys, warm=True, library=frozen)
    raw = np.zeros(8 * pair_library().size + 4, dtype=np.uint8)    # int64s at an odd address
    odd = np.frombuffer(raw.data, dtype=np.int64, count=pair_library().size,
                        offset=4 if raw.ctypes.data % 8 == 0 else 0)
    assert odd.ctypes.data % 8 != 0
    with pytest.raises(ValueError, match="library: must be 8-byte aligned"):
        c_margins(w, xy, keys, warm=True, library=odd)


def trajectory_pairs(rng, stance, count: int, smooth: bool):
    """A CoM trajectory's (xy, keys): smooth (a planner's knots, consecutive accelerations
    close, |a_xy| <= ~3, a_z in [-2, 2] m/s^2) or every point drawn on its own."""
    centre = stance.points[:, :2].mean(axis=0)
    height = stance.points[:, 2].max() + 0.9
    if smooth:
        t = np.linspace(0.0, 1.0, count)
        phase = rng.uniform(0, 2 * np.pi, 3)
        accelerations = np.column_stack([2.0 * np.sin(2 * np.pi * t + phase[0]),
                                         2.0 * np.cos(2 * np.pi * t + phase[1]),
                                         2.0 * np.sin(4 * np.pi * t + phase[2])])
        xy = centre + 0.15 * np.column_stack([np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)])
        z = height + 0.05 * np.sin(2 * np.pi * t)
    else:
        accelerations = np.column_stack([rng.uniform(-2, 2, (count, 2)),
                                         rng.uniform(-2, 2, count)])
        xy = centre + rng.normal(0, 0.15, (count, 2))
        z = np.full(count, height)
    return xy, np.column_stack([accelerations, z])


def warm_case(seed: int):
    rng = np.random.default_rng(1800 + seed)
    stance = random_rectangles_stance(rng, 2 + seed % 5, friction=0.4 + 0.1 * (seed % 3))
    emax = float(rng.uniform(0, 5)) if seed % 2 else 0.0
    model = build_model(stance.contact_set(), "pp", (4, 8, 16)[seed % 3], emax)
    return rng, stance, model, emax


@pytest.mark.parametrize("seed", range(10))
def test_warm_chains_give_the_cold_margins_in_any_order(seed):
    """Verdicts exact and margins to 1e-9 of every region traced, for smooth and random
    trajectories, in order, reversed and shuffled; the flat biped (degenerate vertices:
    several bases at one point) included."""
    rng, stance, model, _ = warm_case(seed)
    w = model.dynamic_wrench
    for smooth in (True, False):
        xy, keys = trajectory_pairs(rng, stance, 120, smooth)
        cold, cold_fallback = c_margins(w, xy, keys)
        assert c_margins.counts == (0, 0, 120)
        orders = {"forward": np.arange(120), "reversed": np.arange(120)[::-1],
                  "shuffled": rng.permutation(120)}
        for name, order in orders.items():
            out, fallback = c_margins(w, xy[order], keys[order], warm=True)
            checked, repaired, traced = c_margins.counts
            assert checked + repaired + traced == 120
            if smooth and name == "forward":
                assert checked + repaired > 0, c_margins.counts  # some chains confirmed
            np.testing.assert_array_equal(fallback, cold_fallback[order])
            kept = ~fallback
            np.testing.assert_array_equal(out[kept] >= -BOUNDARY_TOLERANCE,
                                          cold[order][kept] >= -BOUNDARY_TOLERANCE)
            np.testing.assert_allclose(out[kept], cold[order][kept], atol=1e-9, rtol=0)


def test_warm_chains_on_the_flat_biped_keep_the_cold_margins():
    """The node's demo stance: most regions of a smooth trajectory are confirmed warm
    chains (and some of a random one), with the cold margins to rounding."""
    points, normals, tangents = biped_stance(step_length=0.1)
    model = build_model(ContactSet(points, normals, tangents=tangents), "pp", 8)
    w = model.dynamic_wrench
    rng = np.random.default_rng(7)
    flat = SimpleNamespace(points=points)
    for smooth in (True, False):
        xy, keys = trajectory_pairs(rng, flat, 100, smooth)
        cold, cold_fallback = c_margins(w, xy, keys)
        out, fallback = c_margins(w, xy, keys, warm=True)
        assert c_margins.counts[0] + c_margins.counts[1] > (60 if smooth else 10)
        np.testing.assert_array_equal(fallback, cold_fallback)
        np.testing.assert_array_equal(out >= -BOUNDARY_TOLERANCE, cold >= -BOUNDARY_TOLERANCE)
        np.testing.assert_allclose(out, cold, atol=1e-12, rtol=0)


def assert_cold_margins(w, xy, keys, out, fallback):
    """The margins of every region traced: the same fallbacks and verdicts, margins to
    1e-9 m."""
    cold, cold_fallback = c_margins(w, xy, keys)
    np.testing.assert_array_equal(fallback, cold_fallback)
    kept = ~fallback
    np.testing.assert_array_equal(out[kept] >= -BOUNDARY_TOLERANCE,
                                  cold[kept] >= -BOUNDARY_TOLERANCE)
    np.testing.assert_allclose(out[kept], cold[kept], atol=1e-9, rtol=0)


@pytest.mark.parametrize("seed", range(10))
def test_a_library_kept_across_calls_gives_the_cold_margins(seed):
    """One chain library through many calls (smooth and random trajectories, single
    pairs, another acceleration range): every call's margins are those of every region
    traced."""
    rng, stance, model, _ = warm_case(seed)
    w = model.dynamic_wrench
    library = pair_library()
    for call in range(8):
        xy, keys = trajectory_pairs(rng, stance, (60, 1, 60, 7)[call % 4], call % 2 == 0)
        if call == 5:
            keys[:, :3] *= 2.0                   # regions the library has not seen
        out, fallback = c_margins(w, xy, keys, warm=True, library=library)
        assert sum(c_margins.counts) == xy.shape[0]
        assert_cold_margins(w, xy, keys, out, fallback)


def test_the_library_finds_the_flat_bipeds_regions_for_fresh_random_accelerations():
    """The node's demo stance, every batch's accelerations drawn anew: after a few calls
    most regions are a library chain confirmed for the pair (not traced), with the cold
    margins to 1e-9 m."""
    points, normals, tangents = biped_stance(step_length=0.1)
    model = build_model(ContactSet(points, normals, tangents=tangents), "pp", 8)
    w = model.dynamic_wrench
    rng = np.random.default_rng(11)
    flat = SimpleNamespace(points=points)
    library, traced = pair_library(), []
    for _ in range(12):
        xy, keys = trajectory_pairs(rng, flat, 100, smooth=False)
        out, fallback = c_margins(w, xy, keys, warm=True, library=library)
        traced.append(c_margins.counts[2])
        assert_cold_margins(w, xy, keys, out, fallback)
    # (~5 per call of 100; with only the call's own chains ~22)
    assert sum(traced[-4:]) < 40, traced


def test_any_library_content_gives_the_cold_margins():
    """The library is the caller's buffer: random words, hostile counts, bases out of
    range or of another stance's regions change no answer and crash nothing."""
    rng = np.random.default_rng(5)
    stance = random_rectangles_stance(rng, 3)
    model = build_model(stance.contact_set(), "pp", 8)
    other = build_model(random_rectangles_stance(rng, 4).contact_set(), "pp", 16)
    w = model.dynamic_wrench
    xy, keys = trajectory_pairs(rng, stance, 50, smooth=True)
    size = pair_library().size
    foreign = pair_library()
    c_margins(other.dynamic_wrench, xy, keys, warm=True, library=foreign)
    words = rng.integers(np.iinfo(np.int64).min, np.iinfo(np.int64).max, size, dtype=np.int64)
    small = rng.integers(-3, 70, size).astype(np.int64)   # counts and bases near valid ones
    nan = np.full(size, np.float64(np.nan).view(np.int64))
    for library in (foreign, words, small, nan, np.full(size, 3, dtype=np.int64)):
        out, fallback = c_margins(w, xy, keys, warm=True, library=library.copy())
        assert_cold_margins(w, xy, keys, out, fallback)


@pytest.mark.parametrize("seed", range(6))
def test_warm_chains_agree_with_highs(seed):
    """Per pair, HiGHS on the equations: the verdict (away from the boundary), and for a
    CoM inside, the disc of its margin: points at margin - 1e-7 in 8 directions balance,
    the point at margin + 1e-7 towards the nearest edge does not."""
    rng, stance, model, emax = warm_case(seed)
    w = model.dynamic_wrench
    m = (4, 8, 16)[seed % 3]
    reference = DynamicReference(stance.contact_set(), m, emax)
    library = pair_library()                   # filled by earlier calls
    for _ in range(3):
        c_margins(w, *trajectory_pairs(rng, stance, 60, smooth=False), warm=True,
                  library=library)
    xy, keys = trajectory_pairs(rng, stance, 80, smooth=True)
    # half the CoMs where flat feet would balance them (the centroid shifted by
    # z a_xy / (g + a_z)), so that both verdicts are common
    arm = keys[:, 3] - stance.points[:, 2].mean()
    shifted = stance.points[:, :2].mean(axis=0) + (arm / (reference.gravity + keys[:, 2]))[
        :, None] * keys[:, :2]
    xy[::2] = shifted[::2] + 0.3 * (xy[::2] - stance.points[:, :2].mean(axis=0))
    out, fallback = c_margins(w, xy, keys, warm=True, library=library)
    insiders = 0
    for i in np.flatnonzero(~fallback):
        com = np.array([*xy[i], keys[i, 3]])
        acceleration = keys[i, :3]
        if abs(out[i]) > 1e-6:
            assert reference.feasible(com, acceleration) == (out[i] > 0), i
        if out[i] > 1e-4 and insiders < 12:
            insiders += 1
            polygon = model.support_polygon(acceleration=acceleration, height=keys[i, 3])
            for angle in np.linspace(0, 2 * np.pi, 8, endpoint=False):
                u = np.array([np.cos(angle), np.sin(angle), 0.0])
                assert reference.feasible(com + (out[i] - 1e-7) * u, acceleration)
            vertices = polygon.vertices
            edges = np.roll(vertices, -1, axis=0) - vertices
            normals = np.column_stack([edges[:, 1], -edges[:, 0]])
            normals /= np.linalg.norm(normals, axis=1)[:, None]
            slack = np.einsum("ij,ij->i", vertices - xy[i], normals)
            nearest = normals[np.argmin(slack)]
            beyond = com + (out[i] + 1e-7) * np.array([*nearest, 0.0])
            assert not reference.feasible(beyond, acceleration)
    assert insiders > 0


def random_pairs(rng, count: int):
    """(coms (count, 3) over the flat biped's feet at 0.9 m, accelerations (count, 3): each
    point its own, |a_xy| <= 2, a_z in [-2, 2] m/s^2)."""
    coms = np.c_[rng.uniform(-0.15, 0.25, (count, 1)), rng.uniform(-0.2, 0.2, (count, 1)),
                 np.full((count, 1), 0.9)]
    return coms, rng.uniform(-2.0, 2.0, (count, 3))


def flat_biped_model():
    points, normals, tangents = biped_stance(step_length=0.1)
    return build_model(ContactSet(points, normals, tangents=tangents), "pp", 8)


def test_threads_sharing_a_model_get_a_fresh_models_answers():
    """Four threads checking distinct-acceleration batches on one model at once (big enough
    that the C loop runs without the GIL): every answer is a fresh model's, verdicts
    exact and margins to 1e-9 m, and nothing crashes (any library content gives these
    answers: that the library is used by one call at a time is the next test's)."""
    import threading

    rng = np.random.default_rng(3)
    batches = [random_pairs(rng, 200) for _ in range(16)]
    expected = [flat_biped_model().check(coms, accelerations=accs) for coms, accs in batches]
    shared, answers, errors = flat_biped_model(), {}, []

    def work(first: int) -> None:
        try:
            for i in range(first, len(batches), 4):
                answers[i] = shared.check(batches[i][0], accelerations=batches[i][1])
        except Exception as error:  # noqa: BLE001 - reported by the assertion below
            errors.append(error)

    threads = [threading.Thread(target=work, args=(first,)) for first in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors and len(answers) == len(batches)
    for i, want in enumerate(expected):
        np.testing.assert_array_equal(answers[i].equilibrium, want.equilibrium)
        np.testing.assert_allclose(answers[i].margin, want.margin, atol=1e-9, rtol=0)


def test_a_model_that_answered_accelerations_pickles_and_answers_the_same():
    import pickle

    rng = np.random.default_rng(4)
    model = flat_biped_model()
    coms, accs = random_pairs(rng, 100)
    before = model.check(coms, accelerations=accs)
    copy = pickle.loads(pickle.dumps(model))
    after = copy.check(coms, accelerations=accs)
    np.testing.assert_array_equal(after.equilibrium, before.equilibrium)
    np.testing.assert_allclose(after.margin, before.margin, atol=1e-9, rtol=0)


def test_a_call_that_finds_the_chain_library_in_use_goes_with_its_own(monkeypatch):
    """While one call holds the model's chain library, another gets none (its own, empty)
    and the same answers; once free, calls share it again."""
    import robust_equilibrium_ros.dynamic as dynamic

    rng = np.random.default_rng(6)
    model = flat_biped_model()
    coms, accs = random_pairs(rng, 60)
    expected = model.check(coms, accelerations=accs)
    pairs = model._pair_margins
    given = []
    real = dynamic.pair_margins
    monkeypatch.setattr(dynamic, "pair_margins",
                        lambda *args: given.append(args[-1]) or real(*args))
    with pairs._library_lock:                    # another call is in the C loop
        during = model.check(coms, accelerations=accs)
    after = model.check(coms, accelerations=accs)
    assert given[0] is None and given[-1] is pairs.library
    for answer in (during, after):
        np.testing.assert_array_equal(answer.equilibrium, expected.equilibrium)
        np.testing.assert_allclose(answer.margin, expected.margin, atol=1e-9, rtol=0)
