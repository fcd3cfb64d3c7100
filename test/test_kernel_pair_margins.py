"""The C pair margins (_dynamic.c, kernel.pair_margins: one trace per (CoM, acceleration)
pair, the margin measured on the traced chain) against their numpy twin below, the
former Python implementation of dynamic.PairMargins, bit for bit: the same IEEE
operations in the same order. And the fallback flags where the chain cannot be used."""
from __future__ import annotations

import numpy as np
import pytest

from robust_equilibrium_ros import build_model
from robust_equilibrium_ros.dynamic import FREE_FALL_TOLERANCE
from robust_equilibrium_ros.kernel import TraceStatus, pair_margins, trace_chain
from robust_equilibrium_ros.polygon import MIN_EDGE_LENGTH
from robust_equilibrium_ros.tracing import MAX_VERTEX_DISTANCE, PIVOTS_PER_COLUMN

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


def c_margins(w, xy, keys):
    return pair_margins(w.V, w.robust, w.origin, w.mass, w.weight, xy, keys,
                        PIVOTS_PER_COLUMN * (w.V.shape[1] + 4) + 1000, FREE_FALL_TOLERANCE,
                        MAX_VERTEX_DISTANCE, MIN_EDGE_LENGTH)


@pytest.mark.parametrize("seed", range(12))
def test_c_pair_margins_equal_the_numpy_twin_bit_for_bit(seed):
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
    np.testing.assert_array_equal(out[~fallback], twin[~fallback])   # bits, infs included
    assert np.isfinite(out[~fallback]).sum() > count // 4     # finite margins compared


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
