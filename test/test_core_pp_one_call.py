"""build_model(ContactSet, "pp") builds its traced polygon in one C call
(kernel.stance_polygon_framed) with the bits and counters of the numpy path.

Specs:
- on seeded stances (1-6 contacts, 3-64 generators, emax 0-5 N, inner and outer
  pyramids, tilted normals, per-point friction) the model's polygon equals, bit for bit,
  tracing.trace_stance's (kernel.support_system, the kernel trace, polygon.py's tables):
  vertices, edge normals, offsets, boundary pieces, emptiness, boundedness, rays; and the
  model's stats report that trace's pivots and traces;
- a stance built from raw arrays in C (build_from_arrays' ContactSet) gives build_model
  the same bits as the same stance's plain ContactSet.
"""
from __future__ import annotations

import numpy as np
import pytest

from robust_equilibrium_ros import ContactSet, EquilibriumError, build_model
from robust_equilibrium_ros.methods.direct import build_from_arrays
from robust_equilibrium_ros.tracing import trace_stance
from test_core_tracing import GENERATOR_CHOICES, random_point_stance

TABLES = ("vertices", "normals", "offsets", "pieces", "unbounded_directions")


def assert_same_bits(got, want):
    assert (got.empty, got.bounded) == (want.empty, want.bounded)
    for name in TABLES:
        a, b = getattr(got, name), getattr(want, name)
        assert a.shape == b.shape, name
        assert a.tobytes() == b.tobytes(), name


def traced_or_error(stance, generators, emax, linearization):
    try:
        return trace_stance(stance, generators, emax, linearization)
    except EquilibriumError as error:
        return str(error)


@pytest.mark.parametrize("seed", range(4))
def test_build_model_is_the_numpy_trace_bit_for_bit(seed):
    rng = np.random.default_rng(4100 + seed)
    for _ in range(60):
        stance = random_point_stance(rng).contact_set()
        generators = int(rng.choice(GENERATOR_CHOICES))
        emax = float(rng.choice([0.0, rng.uniform(0.0, 5.0)]))
        linearization = str(rng.choice(["inner", "outer"]))
        want = traced_or_error(stance, generators, emax, linearization)
        if isinstance(want, str):
            with pytest.raises(EquilibriumError, match="pp:"):
                build_model(stance, "pp", generators, emax, linearization)
            continue
        model = build_model(stance, "pp", generators, emax, linearization)
        assert_same_bits(model.support_polygon(), want.polygon)
        assert (model.stats.pivots, model.stats.traces) == (want.pivots, want.traces)
        assert model.stats.generators_used == generators


def test_a_stance_built_in_c_gives_the_same_bits():
    rng = np.random.default_rng(4200)
    for _ in range(40):
        raw = random_point_stance(rng)
        generators = int(rng.choice(GENERATOR_CHOICES))
        direct = build_from_arrays(raw.points, raw.normals, raw.friction,
                                   tangents=raw.tangents, generators=generators)
        framed = direct.stance
        plain = ContactSet(framed.points.copy(), framed.normals.copy(),
                           friction=framed.friction.copy(), tangents=framed.tangents.copy())
        if not np.array_equal(plain.normals, framed.normals) or \
                not np.array_equal(plain.tangents, framed.tangents):
            continue                    # ContactSet's normalization moved a bit
        try:
            want = build_model(plain, "pp", generators).support_polygon()
        except EquilibriumError:
            continue
        assert_same_bits(build_model(framed, "pp", generators).support_polygon(), want)


def test_the_framed_c_call_refuses_bad_frames():
    """The C call trusts nothing: a non-finite value or friction <= 0 is a ValueError,
    frames of another dtype, length or layout, or bad scalars answer None or raise."""
    from robust_equilibrium_ros.kernel import stance_polygon_framed
    stance = random_point_stance(np.random.default_rng(4300)).contact_set()
    k = stance.size
    frames = np.concatenate((stance.points.ravel(), stance.normals.ravel(),
                             stance.tangents.ravel(), stance.bitangents.ravel(),
                             stance.friction))
    assert stance_polygon_framed(frames, 500.0, 8, 0.0, 0) is not None
    for index, value in ((0, np.nan), (5, np.inf), (12 * k, 0.0), (13 * k - 1, -0.3)):
        bad = frames.copy()
        bad[index] = value
        with pytest.raises(ValueError, match="frames"):
            stance_polygon_framed(bad, 500.0, 8, 0.0, 0)
    for other in (frames[:-1], frames.astype(np.float32), frames.copy()[::2],
                  np.zeros(0), [0.0] * 13):
        assert stance_polygon_framed(other, 500.0, 8, 0.0, 0) is None
    for weight, generators, emax, mode in ((0.0, 8, 0.0, 0), (np.nan, 8, 0.0, 0),
                                           (500.0, 2, 0.0, 0), (500.0, 8, -1.0, 0),
                                           (500.0, 8, 1e10, 0), (500.0, 8, 0.0, 3)):
        with pytest.raises(ValueError):
            stance_polygon_framed(frames, weight, generators, emax, mode)


def test_the_cross_product_helper_is_numpys_bit_for_bit():
    """vectors.cross (a stance's tangents and bitangents) against np.cross: the same
    bytes, signed zeros included, for (k, 3) x (k, 3), (k, 3) x (3,), broadcast shapes."""
    from robust_equilibrium_ros.vectors import cross
    rng = np.random.default_rng(4400)
    axes = (np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    for _ in range(300):
        k = int(rng.integers(1, 20))
        a = rng.standard_normal((k, 3)) * 10.0 ** rng.integers(-6, 6)
        b = rng.standard_normal((k, 3))
        for other in (b, *axes):
            assert cross(a, other).tobytes() == np.cross(a, other).tobytes()
        wide = rng.standard_normal((k, 4, 3))
        assert cross(a[:, None, :], wide).tobytes() == np.cross(a[:, None, :], wide).tobytes()
    zeros = np.array([[0.0, -0.0, 1.0], [-0.0, 0.0, -1.0], [0.0, 1.0, -0.0]])
    for other in axes:
        assert cross(zeros, other).tobytes() == np.cross(zeros, other).tobytes()
