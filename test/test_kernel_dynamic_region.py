"""The C region of one acceleration and the one-acceleration batch (_dynamic_region.c:
kernel.dynamic_region, kernel.batch_acceleration) against their numpy twins, bit for bit:
DynamicWrench.traced_region (region_system, tracing.trace_system, polygon.py's
from_chain) and its signed distances, and model.check's general path (dynamic.region_keys)
on the same batch given as lists. And the cases the C calls leave to Python, and their
hostile inputs."""
from __future__ import annotations

import numpy as np
import pytest

from stances import facing_walls, random_rectangles_stance, varied_friction

from robust_equilibrium_ros import build_model
from robust_equilibrium_ros.dynamic import (FREE_FALL_TOLERANCE, MAX_ACCELERATION,
                                            region_keys)
from robust_equilibrium_ros.kernel import (REGION_EMPTY, REGION_POLYGON, batch_acceleration,
                                           dynamic_region)
from robust_equilibrium_ros.tracing import MAX_VERTEX_DISTANCE

TABLES = ("normals", "offsets", "vertices", "pieces", "unbounded_directions", "_rows")


def same_polygon(a, b) -> bool:
    """Every table of two SupportPolygons equal bit for bit, and their flags."""
    return (all(getattr(a, name).dtype == getattr(b, name).dtype
                and np.array_equal(getattr(a, name), getattr(b, name)) for name in TABLES)
            and (a.empty, a.bounded, a.aligned) == (b.empty, b.bounded, b.aligned))


def c_region(w, acceleration, height, xy=None, out=None):
    return dynamic_region(w.V, w.robust, w.origin, w.mass, w.weight, *map(float, acceleration),
                          float(height), FREE_FALL_TOLERANCE, MAX_VERTEX_DISTANCE, xy, out)


@pytest.mark.parametrize("seed", range(10))
def test_c_region_and_its_distances_equal_the_numpy_path_bit_for_bit(seed):
    """Random stances of 1-6 rectangles x 3-64 generators, emax 0-5 N, |a_xy| <= 5, a_z in
    [-5, 5] m/s^2 (some purely vertical, so height 0): the C call's polygon is the one
    traced_region builds, table for table, and its distances of 300 CoMs are those of
    traced_region's polygon."""
    rng = np.random.default_rng(1800 + seed)
    contacts = 1 + seed % 6
    m = (3, 4, 8, 16, 64)[seed % 5] if contacts <= 4 else (4, 8)[seed % 2]
    emax = float(rng.uniform(0, 5)) if seed % 2 else 0.0
    stance = random_rectangles_stance(rng, contacts, friction=varied_friction)
    model = build_model(stance.contact_set(), "pp", m, emax)
    w = model.dynamic_wrench
    centre = model.stance.points[:, :2].mean(axis=0)
    xy = np.ascontiguousarray(centre + rng.normal(0, 0.25, (300, 2)))
    found = {REGION_POLYGON: 0, REGION_EMPTY: 0, None: 0}
    for trial in range(30):
        radius = 5.0 * np.sqrt(rng.uniform())
        angle = rng.uniform(0, 2 * np.pi)
        acceleration = np.array([radius * np.cos(angle), radius * np.sin(angle),
                                 rng.uniform(-5, 5)])
        if trial % 5 == 0:
            acceleration[:2] = 0.0
        height = 0.0 if trial % 5 == 0 else float(model.stance.points[:, 2].max()
                                                  + rng.uniform(0.5, 1.2))
        twin = w.traced_region(acceleration, height)
        assert same_polygon(w.region(acceleration, height), twin)
        out = np.full(300, np.nan)
        answer = c_region(w, acceleration, height, xy, out)
        found[None if answer is None else answer[0]] += 1
        if answer is not None and answer[0] == REGION_POLYGON:
            np.testing.assert_array_equal(out, twin.signed_distance(xy))     # bits
        margins, region = w.measured_region(*map(float, acceleration), height, xy)
        np.testing.assert_array_equal(margins, twin.signed_distance(xy))
    assert found[REGION_POLYGON] >= 1


def test_regions_the_c_call_leaves_to_python_are_still_the_numpy_paths():
    """Free fall (a_z = -g: a strip), an unbounded region (facing walls), the whole plane
    (F = 0) and an empty one: None or EMPTY from the C call, and region() is
    traced_region()'s answer either way."""
    walls = build_model(facing_walls().contact_set(), "pp", 8)
    flat = build_model(random_rectangles_stance(np.random.default_rng(4), 2).contact_set(),
                       "pp", 8)
    g = flat.stance.gravity
    cases = [(flat, [1.0, 0.5, -g], 0.9, None), (flat, [0.0, 0.0, -g], 0.0, None),
             (walls, [0.0, 0.0, 0.0 + 0.5], 0.0, None), (flat, [-40.0, 0.0, -9.0], 1.0,
                                                         REGION_EMPTY)]
    for model, acceleration, height, expected in cases:
        w = model.dynamic_wrench
        acceleration = np.array(acceleration)
        answer = c_region(w, acceleration, height)
        assert (answer if answer is None else answer[0]) == expected
        twin = w.traced_region(acceleration, height)
        assert same_polygon(w.region(acceleration, height), twin)
        if expected is None:
            assert twin.empty or not twin.bounded       # a strip, a wedge, the plane


def test_dynamic_region_refuses_bad_arrays_naming_them():
    w = build_model(random_rectangles_stance(np.random.default_rng(3), 2).contact_set(),
                    "pp", 8).dynamic_wrench
    args = (w.robust, w.origin, w.mass, w.weight, 0.5, 0.0, 1.0, 0.9, FREE_FALL_TOLERANCE,
            MAX_VERTEX_DISTANCE)
    xy, out = np.zeros((4, 2)), np.zeros(4)
    for bad in (w.V[:5], w.V[:, ::2], w.V.astype(np.float32), np.full_like(w.V, np.nan),
                w.V.tolist()):
        with pytest.raises(ValueError, match="V"):
            dynamic_region(bad, *args)
    with pytest.raises(ValueError, match="robust"):
        dynamic_region(w.V, np.full(6, np.inf), *args[1:])
    with pytest.raises(ValueError, match="origin"):
        dynamic_region(w.V, w.robust, w.origin[:2], *args[2:])
    with pytest.raises(ValueError, match="mass"):
        dynamic_region(w.V, w.robust, w.origin, -1.0, *args[3:])
    with pytest.raises(ValueError, match="height"):
        dynamic_region(w.V, w.robust, w.origin, w.mass, w.weight, 0.5, 0.0, np.nan, 0.9,
                       FREE_FALL_TOLERANCE, MAX_VERTEX_DISTANCE)
    with pytest.raises(ValueError, match="xy"):
        dynamic_region(w.V, *args, None, out)
    with pytest.raises(ValueError, match="xy"):
        dynamic_region(w.V, *args, np.full((4, 2), np.nan), out)
    with pytest.raises(ValueError, match="out"):
        dynamic_region(w.V, *args, xy, out[:3])
    with pytest.raises(ValueError, match="out"):
        dynamic_region(w.V, *args, xy, None)
    readonly = np.zeros(4)
    readonly.flags.writeable = False
    with pytest.raises(ValueError, match="out"):
        dynamic_region(w.V, *args, xy, readonly)


# ---------------------------------------------------------------- the batch's one acceleration

def _batch(n=5, acceleration=(0.5, -0.25, 1.0), height=0.9):
    coms = np.column_stack([np.linspace(-0.1, 0.1, n), np.linspace(0.2, -0.2, n),
                            np.full(n, height)])
    return coms, np.tile(np.array(acceleration, dtype=float), (n, 1))


def test_batch_acceleration_finds_one_acceleration_and_its_region_key():
    """The key is the bytes of dynamic.region_keys' row (height 0 without a horizontal
    acceleration), the xy are the CoMs', -0.0 rows equal 0.0 rows as == says."""
    for acceleration in ((0.5, -0.25, 1.0), (0.0, 0.0, 2.0), (0.0, 1e-300, 0.0)):
        coms, accelerations = _batch(acceleration=acceleration)
        xy = np.full((5, 2), np.nan)
        key, ax, ay, az, height = batch_acceleration(coms, accelerations, MAX_ACCELERATION, xy)
        expected = region_keys(coms, accelerations)[0]
        assert key == expected.tobytes()
        assert (ax, ay, az, height) == tuple(expected)
        np.testing.assert_array_equal(xy, coms[:, :2])
    coms, accelerations = _batch(acceleration=(0.0, 0.0, 2.0))
    accelerations[1:, 0] = -0.0                          # == 0.0: one acceleration
    found = batch_acceleration(coms[:, :2].copy(), accelerations, MAX_ACCELERATION,
                               np.empty((5, 2)))
    assert found is not None and found[0] == np.array([0.0, 0.0, 2.0, 0.0]).tobytes()


def test_batch_acceleration_leaves_every_other_batch_to_the_general_path():
    """None (the general path answers or names the field) for: one CoM, shapes that
    differ, other dtypes or layouts, NaN/inf CoMs or accelerations, one beyond
    MAX_ACCELERATION, distinct accelerations, a = 0, a horizontal one without heights or
    with distinct or NaN heights."""
    coms, accelerations = _batch()
    xy = np.empty((5, 2))

    def changed(array, index, value):
        array = array.copy()
        array[index] = value
        return array

    cases = [
        (coms[:1], accelerations[:1], np.empty((1, 2))),
        (coms, accelerations[:4], xy), (coms, accelerations[:, :2].copy(), xy),
        (coms.astype(np.float32), accelerations, xy), (coms, accelerations.tolist(), xy),
        (coms.tolist(), accelerations, xy), (np.asfortranarray(coms), accelerations, xy),
        (coms, np.asfortranarray(accelerations), xy), (coms.reshape(-1), accelerations, xy),
        (changed(coms, (2, 0), np.nan), accelerations, xy),
        (changed(coms, (4, 1), np.inf), accelerations, xy),
        (coms, changed(accelerations, (3, 2), np.nan), xy),
        (coms, np.tile([np.nan, 0.0, 1.0], (5, 1)), xy),
        (coms, np.tile([2 * MAX_ACCELERATION, 0.0, 1.0], (5, 1)), xy),
        (coms, changed(accelerations, (3, 2), 1.5), xy),
        (coms, np.zeros((5, 3)), xy),
        (coms[:, :2].copy(), accelerations, xy),
        (changed(coms, (1, 2), 1.0), accelerations, xy),
        (changed(coms, (0, 2), np.nan), accelerations, xy),
        (changed(coms, (3, 2), np.inf), accelerations, xy),
    ]
    for case_coms, case_accelerations, out in cases:
        assert batch_acceleration(case_coms, case_accelerations, MAX_ACCELERATION, out) is None
    # a purely vertical acceleration needs no height: NaN heights are fine then
    vertical = np.tile([0.0, 0.0, 1.0], (5, 1))
    assert batch_acceleration(changed(coms, (2, 2), np.nan), vertical, MAX_ACCELERATION,
                              xy) is not None
    with pytest.raises(ValueError, match="xy"):
        batch_acceleration(coms, accelerations, MAX_ACCELERATION, np.empty((4, 2)))


def counters(model) -> dict:
    """The model's counters but its build time."""
    return {k: v for k, v in model.stats.as_dict().items() if k != "build_seconds"}


def _as_lists(coms, accelerations):
    """The same batch as lists: model.check's general path (no C batch test)."""
    return coms.tolist(), accelerations.tolist()


@pytest.mark.parametrize("options", [dict(generators=8), dict(generators=16, emax=3.0),
                                     dict(generators=6, linearization="outer"),
                                     dict(generators=4, projection="cdd")])
def test_one_acceleration_batch_equals_the_general_path_bit_for_bit(options):
    """model.check on a batch at one acceleration (the C batch path, a cache miss, then a
    hit, then that region inside a batch of several accelerations) gives the general
    path's verdicts, margins (bits) and counters."""
    rng = np.random.default_rng(18)
    stance = random_rectangles_stance(rng, 2, friction=0.6).contact_set()
    fast, general = build_model(stance, "pp", **options), build_model(stance, "pp", **options)
    for acceleration in ([0.8, -0.5, 1.5], [0.0, 0.0, -2.0], [0.8, -0.5, 1.5],
                         [3.0, 0.0, -9.0], [0.0, 0.0, -stance.gravity]):
        coms = np.column_stack([stance.points[:, :2].mean(axis=0)
                                + rng.normal(0, 0.2, (400, 2)), np.full(400, 0.9)])
        accelerations = np.tile(acceleration, (400, 1))
        ours = fast.check(coms, accelerations=accelerations)
        theirs = general.check(*_as_lists(coms, accelerations))
        np.testing.assert_array_equal(ours.margin, theirs.margin)
        np.testing.assert_array_equal(ours.equilibrium, theirs.equilibrium)
        assert counters(fast) == counters(general)
    # the first region again, now with a second acceleration in the batch (grouped path)
    coms = np.column_stack([rng.normal(0, 0.2, (10, 2)), np.full(10, 0.9)])
    accelerations = np.tile([0.8, -0.5, 1.5], (10, 1))
    accelerations[5:] = [0.1, 0.2, 0.3]
    ours, theirs = fast.check(coms, accelerations), general.check(coms, accelerations)
    np.testing.assert_array_equal(ours.margin, theirs.margin)
    assert counters(fast) == counters(general)


def test_one_acceleration_batch_refuses_what_the_general_path_refuses():
    """Bad batches at one acceleration still raise ValueError naming the field."""
    model = build_model(random_rectangles_stance(np.random.default_rng(5), 2).contact_set(),
                        "pp", 8)
    coms, accelerations = _batch()
    bad_coms = coms.copy()
    bad_coms[1, 0] = np.nan
    with pytest.raises(ValueError, match="coms"):
        model.check(bad_coms, accelerations=accelerations)
    with pytest.raises(ValueError, match="coms"):
        model.check(coms[:, :2].copy(), accelerations=accelerations)
    with pytest.raises(ValueError, match="accelerations"):
        model.check(coms, accelerations=np.tile([MAX_ACCELERATION * 2, 0, 0], (5, 1)))
    with pytest.raises(ValueError, match="accelerations"):
        model.check(coms, accelerations=accelerations[:3])
