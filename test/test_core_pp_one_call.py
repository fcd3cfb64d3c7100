"""build_model(ContactSet, "pp") builds its traced polygon in one C call
(kernel.stance_polygon_framed) with the bits and counters of the numpy path.

Specs:
- on seeded stances (1-6 contacts, 3-64 generators, emax 0-5 N, inner and outer
  pyramids, tilted normals, per-point friction) the model's polygon equals, bit for bit,
  tracing.trace_stance's (kernel.support_system, the kernel trace, polygon.py's tables):
  vertices, edge normals, offsets, boundary pieces, emptiness, boundedness, rays; and the
  model's stats report that trace's pivots and traces;
- a stance built from raw arrays in C (build_from_arrays' ContactSet) gives build_model
  the same bits as the same stance's plain ContactSet;
- build_model's pp (traced) and qf models, built around that C call, are the ones the
  method's class builds itself (type, options, counters, polygon, margins, refusals).
"""
from __future__ import annotations

import numpy as np
import pytest

from robust_equilibrium_ros import ContactSet, EquilibriumError, build_model
import robust_equilibrium_ros.methods.pp as pp_module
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


def _without_clock(stats) -> dict:
    values = stats.as_dict()
    assert values.pop("build_seconds") > 0.0
    return values


@pytest.mark.parametrize("method", ["pp", "qf"])
def test_build_model_is_the_methods_own_model(method):
    """build_model's one C call on the stance's frames (methods/direct.py) gives the model
    the method's class builds itself (PPModel's own build on the numpy trace; QFModel's
    hull.py): its type, options, counters, polygon bits and margins; and what the class
    refuses, it refuses with the same message."""
    from robust_equilibrium_ros.methods import METHODS
    model_class = METHODS[method]
    rng = np.random.default_rng(4600 + len(method))
    compared = 0
    for _ in range(40):
        raw = random_point_stance(rng)
        if method == "qf" and rng.random() < 0.7:
            raw.normals[:] = [0.0, 0.0, 1.0]                      # mostly quasi-flat
        stance = raw.contact_set()
        generators = int(rng.choice(GENERATOR_CHOICES))
        emax = 0.0 if method == "qf" else float(rng.choice([0.0, 2.0, 1e9]))
        linearization = str(rng.choice(["inner", "outer"]))
        options = {"tolerance": 2e-3} if method == "pp" and rng.random() < 0.3 else {}
        want = outcome_of(lambda: own_model(model_class, stance, generators, emax,
                                            linearization, options))
        got = outcome_of(lambda: build_model(stance, method, generators, emax, linearization,
                                             **options))
        if isinstance(want, str):
            assert got == want
            continue
        compared += 1
        assert type(got) is type(want)
        for name in ("generators", "emax", "linearization", "projection", "tolerance",
                     "certified"):
            assert getattr(got, name, None) == getattr(want, name, None), name
        assert _without_clock(got.stats) == _without_clock(want.stats)
        assert_same_bits(got.support_polygon(), want.support_polygon())
        coms = rng.uniform(-1.0, 1.0, (50, 3))
        assert got.check(coms).margin.tobytes() == want.check(coms).margin.tobytes()
    assert compared >= 15


def own_model(model_class, stance, generators, emax, linearization, options):
    """The class's own build (pp: the numpy trace, its one C call switched off)."""
    one_call = pp_module.PPModel._build_in_one_call
    pp_module.PPModel._build_in_one_call = lambda self: False
    try:
        return model_class(stance, generators, emax, linearization, **options)
    finally:
        pp_module.PPModel._build_in_one_call = one_call


def outcome_of(build):
    try:
        return build()
    except (ValueError, EquilibriumError) as error:
        return f"{type(error).__name__}: {error}"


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
    frames of another dtype, too short or of another layout, a k out of range, or bad
    scalars answer None or raise; the stance's own bytes and a float64 array of the same
    values (longer ones too: only the first 13 k count) give the same answer."""
    from robust_equilibrium_ros.kernel import stance_polygon_framed
    stance = random_point_stance(np.random.default_rng(4300)).contact_set()
    k = stance.size
    frames = np.concatenate((stance.points.ravel(), stance.normals.ravel(),
                             stance.tangents.ravel(), stance.bitangents.ravel(),
                             stance.friction))
    want = stance_polygon_framed(frames, k, 500.0, 8, 0.0, 0)
    assert want is not None
    assert stance_polygon_framed(stance._frames, k, 500.0, 8, 0.0, 0) == want
    assert stance_polygon_framed(np.append(frames, [np.nan, 1.0]), k, 500.0, 8, 0.0, 0) == want
    assert stance_polygon_framed(frames.tobytes() + b"tail", k, 500.0, 8, 0.0, 0) == want
    for index, value in ((0, np.nan), (5, np.inf), (12 * k, 0.0), (13 * k - 1, -0.3)):
        bad = frames.copy()
        bad[index] = value
        with pytest.raises(ValueError, match="frames"):
            stance_polygon_framed(bad, k, 500.0, 8, 0.0, 0)
        with pytest.raises(ValueError, match="frames"):
            stance_polygon_framed(bad.tobytes(), k, 500.0, 8, 0.0, 0)
    for other in (frames[:-1], frames.tobytes()[:-1], frames.astype(np.float32),
                  frames.copy()[::2], np.zeros(0), [0.0] * 13 * k, "text" * 100,
                  frames.view(np.int64)):
        assert stance_polygon_framed(other, k, 500.0, 8, 0.0, 0) is None
    for count in (0, -1, 10 ** 6):
        assert stance_polygon_framed(frames, count, 500.0, 8, 0.0, 0) is None
    for weight, generators, emax, mode in ((0.0, 8, 0.0, 0), (np.nan, 8, 0.0, 0),
                                           (500.0, 2, 0.0, 0), (500.0, 8, -1.0, 0),
                                           (500.0, 8, 1e10, 0), (500.0, 8, 0.0, 3)):
        with pytest.raises(ValueError):
            stance_polygon_framed(frames, k, weight, generators, emax, mode)
    with pytest.raises(TypeError):
        stance_polygon_framed(frames, 500.0, 8, 0.0, 0)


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
