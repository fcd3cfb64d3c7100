"""build_from_arrays (one C call from raw arrays to the polygon) is build_model(ContactSet).

Specs:
- the same stance (every array bit for bit, mass, gravity) and the same polygon (vertices, edges,
  pieces, emptiness, boundedness, rays) as ContactSet + build_model, on seeded stances
  (1-6 points, tilted normals, per-point friction, given or default tangents) for pp inner
  and outer with emax 0-5 N, and for qf;
- bad input raises the same ValueError, with the same message naming the field, on both
  paths: hostile shapes, NaN and inf in every field, zero normals, tangents along their
  normal, friction/mass/gravity <= 0, coordinates beyond 1e6 m, huge values, other dtypes,
  non-contiguous, Fortran-ordered and read-only arrays, numpy scalars, lists;
- the model answers like the general one (check, margins, stats);
- the stance and polygon built around the C call's buffer (their arrays made on first
  access) are plain ones: ContactSet.key's bytes, SupportPolygon.from_chain's tables of
  the same vertices, read-only arrays, a pickle round trip, stats counted once.
"""
from __future__ import annotations

import numpy as np
import pytest

from robust_equilibrium_ros import ContactSet, EquilibriumError, build_model
from robust_equilibrium_ros.methods.direct import build_from_arrays, build_from_frames
from stances import flat_biped as flat_biped_stance
from test_core_tracing import random_point_stance, same_directions


def general(points, normals, friction=0.3, mass=54.0, tangents=None, gravity=9.81,
            method="pp", generators=8, emax=0.0, linearization="inner"):
    stance = ContactSet(points, normals, friction=friction, mass=mass, tangents=tangents,
                        gravity=gravity)
    return build_model(stance, method, generators, emax, linearization)


def outcome(build, *args, **kwargs):
    """The model, or the error's type and message."""
    try:
        return build(*args, **kwargs)
    except (ValueError, EquilibriumError) as error:
        return (type(error), str(error))


def assert_same_model(direct, reference):
    for name in ("points", "normals", "tangents", "bitangents", "friction"):
        got, want = getattr(direct.stance, name), getattr(reference.stance, name)
        assert got.tobytes() == want.tobytes()          # the same C checks and frames
        assert not got.flags.writeable
    assert (direct.stance.mass, direct.stance.gravity) == (reference.stance.mass,
                                                           reference.stance.gravity)
    got, want = direct.support_polygon(), reference.support_polygon()
    assert (got.empty, got.bounded, got.aligned) == (want.empty, want.bounded, want.aligned)
    assert got.vertices.shape == want.vertices.shape
    np.testing.assert_allclose(got.vertices, want.vertices, rtol=0, atol=1e-12)
    assert got.normals.shape == want.normals.shape
    # the margins a user reads (edge normals of 1e-9 m edges differ by rounding)
    if not got.empty:
        rng = np.random.default_rng(0)
        low, high = direct.stance.points.min(axis=0), direct.stance.points.max(axis=0)
        coms = rng.uniform(low - 0.5, high + 0.5, (300, 3))
        np.testing.assert_allclose(direct.check(coms).margin, reference.check(coms).margin,
                                   rtol=0, atol=1e-11)
    assert same_directions(got.unbounded_directions, want.unbounded_directions, 1e-12)
    assert type(direct) is type(reference)
    assert (direct.generators, direct.emax, direct.linearization) == \
        (reference.generators, reference.emax, reference.linearization)
    if direct.name == "pp":        # pivots may differ: rounding-level ties in the system
        # a bounded region: one trace; an unbounded one: the C call's, then tracing.py's
        # (its direction search may take one more or less on a rounding-level tie)
        if want.bounded:
            assert direct.stats.traces == reference.stats.traces == 1
        else:
            assert direct.stats.traces >= 2


def assert_builds_alike(*args, **kwargs):
    """build_from_arrays and the general path, given the same arguments, refuse them
    with the same error type and message or build the same model."""
    direct = outcome(build_from_arrays, *args, **kwargs)
    reference = outcome(general, *args, **kwargs)
    if isinstance(reference, tuple):
        assert direct == reference
    else:
        assert not isinstance(direct, tuple), direct
        assert_same_model(direct, reference)


@pytest.mark.parametrize("seed", range(6))
def test_pp_from_arrays_is_pp_of_the_contact_set(seed):
    rng = np.random.default_rng(1700 + seed)
    for _ in range(40):
        raw = random_point_stance(rng)
        generators = int(rng.choice([3, 4, 6, 8, 16, 32]))
        emax = float(rng.choice([0.0, 0.0, 0.5, 5.0]))
        linearization = str(rng.choice(["inner", "outer"]))
        tangents = raw.tangents if rng.random() < 0.5 else None
        friction = raw.friction if rng.random() < 0.5 else float(raw.friction[0])
        args = (raw.points, raw.normals, friction, 54.0, tangents, 9.81, "pp", generators,
                emax, linearization)
        assert_builds_alike(*args)


def test_qf_from_arrays_is_qf_of_the_contact_set():
    rng = np.random.default_rng(17)
    for _ in range(80):
        k = int(rng.integers(1, 9)) if rng.random() < 0.7 else int(rng.integers(9, 80))
        points = rng.uniform(-0.5, 0.5, (k, 3))
        if rng.random() < 0.3:
            points[:, 1] = 0.25 * points[:, 0]          # collinear: a segment
        normals = np.tile([0.0, 0.0, 1.0], (k, 1)) + rng.normal(0, 0.05, (k, 3))
        args = (points, normals, 0.5, 60.0, None, 9.81, "qf")
        assert_builds_alike(*args)


def test_flat_biped_answers_like_the_general_model():
    stance = flat_biped_stance()
    direct = build_from_arrays(np.array(stance.points), np.array(stance.normals), 0.3)
    reference = general(stance.points, stance.normals)
    assert_same_model(direct, reference)
    coms = np.random.default_rng(3).uniform(-0.4, 0.4, (500, 3))
    np.testing.assert_array_equal(direct.check(coms).margin, reference.check(coms).margin)
    assert direct.stats.checks == 2 and direct.stats.build_seconds > 0    # 1 above


K = 4
GOOD = dict(points=np.random.default_rng(5).uniform(-0.3, 0.3, (K, 3)),
            normals=np.tile([0.1, 0.0, 1.0], (K, 1)), friction=0.4, mass=50.0,
            tangents=np.tile([1.0, 0.0, 0.0], (K, 1)), gravity=9.81)


def _with(field, value):
    values = dict(GOOD)
    values[field] = value
    return values


def _strided(shape):
    wide = np.ones((shape[0], 2 * shape[1]))
    return wide[:, ::2]


HOSTILE = {
    "points NaN": _with("points", np.where(np.eye(K, 3) > 0, np.nan, GOOD["points"])),
    "points inf": _with("points", np.full((K, 3), np.inf)),
    "points 1-d": _with("points", np.ones(3)),
    "points 0-d": _with("points", np.array(1.0)),
    "points 3-d": _with("points", np.ones((1, K, 3))),
    "points (k, 4)": _with("points", np.ones((K, 4))),
    "points (k, 2)": _with("points", np.ones((K, 2))),
    "points empty": _with("points", np.zeros((0, 3))),
    "points far": _with("points", GOOD["points"] + [2e6, 0, 0]),
    "points huge": _with("points", np.full((K, 3), 1e300)),
    "points int": _with("points", np.ones((K, 3), dtype=np.int64)),
    "points float32": _with("points", GOOD["points"].astype(np.float32)),
    "points complex": _with("points", GOOD["points"].astype(complex)),
    "points text": _with("points", "abc"),
    "points list": _with("points", GOOD["points"].tolist()),
    "points strided": _with("points", _strided((K, 3))),
    "points fortran": _with("points", np.asfortranarray(GOOD["points"])),
    "normals NaN": _with("normals", np.full((K, 3), np.nan)),
    "normals inf": _with("normals", np.full((K, 3), -np.inf)),
    "normals shape": _with("normals", np.ones((K + 1, 3))),
    "normals 1-d": _with("normals", np.ones(3 * K)),
    "normals zero row": _with("normals", np.vstack([GOOD["normals"][:-1], [0, 0, 0]])),
    "normals tiny": _with("normals", np.full((K, 3), 1e-12)),
    "normals huge": _with("normals", np.full((K, 3), 1e300)),
    "normals strided": _with("normals", _strided((K, 3))),
    "friction 0": _with("friction", 0.0),
    "friction negative": _with("friction", -0.3),
    "friction NaN": _with("friction", float("nan")),
    "friction inf": _with("friction", float("inf")),
    "friction array 0": _with("friction", np.array([0.3, 0.3, 0.0, 0.3])),
    "friction array NaN": _with("friction", np.array([0.3, np.nan, 0.3, 0.3])),
    "friction shape": _with("friction", np.full(K + 1, 0.3)),
    "friction 2-d": _with("friction", np.full((K, 1), 0.3)),
    "friction 0-d": _with("friction", np.array(0.3)),
    "friction numpy scalar": _with("friction", np.float64(0.3)),
    "friction int": _with("friction", 1),
    "friction bool": _with("friction", True),
    "friction huge int": _with("friction", 10 ** 400),
    "friction text": _with("friction", "high"),
    "mass 0": _with("mass", 0.0),
    "mass negative": _with("mass", -5),
    "mass NaN": _with("mass", float("nan")),
    "mass inf": _with("mass", float("inf")),
    "mass array": _with("mass", np.array([1.0, 2.0])),
    "mass text": _with("mass", "heavy"),
    "gravity 0": _with("gravity", 0.0),
    "gravity NaN": _with("gravity", float("nan")),
    "gravity negative": _with("gravity", -9.81),
    "tangents NaN": _with("tangents", np.full((K, 3), np.nan)),
    "tangents shape": _with("tangents", np.ones((K, 2))),
    "tangents parallel": _with("tangents", GOOD["normals"] * 3.0),
    "tangents zero": _with("tangents", np.zeros((K, 3))),
    "tangents strided": _with("tangents", _strided((K, 3))),
    "emax far": dict(GOOD, emax=1e12),
}


@pytest.mark.parametrize("name", sorted(HOSTILE))
@pytest.mark.parametrize("method", ["pp", "qf"])
def test_bad_input_is_refused_with_the_same_message(name, method):
    values = dict(HOSTILE[name])
    emax = values.pop("emax", 0.0)
    if method == "qf" and emax:
        return
    args = dict(values, method=method, emax=emax)
    assert_builds_alike(**args)


def test_read_only_arrays_are_read_and_never_written():
    values = {name: (np.array(v) if isinstance(v, np.ndarray) else v)
              for name, v in GOOD.items()}
    for value in values.values():
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
    copies = {name: np.array(v) for name, v in values.items() if isinstance(v, np.ndarray)}
    assert_same_model(build_from_arrays(**values), general(**values))
    for name, copy in copies.items():
        np.testing.assert_array_equal(values[name], copy)


def test_the_raw_c_call_refuses_bad_scalars():
    from robust_equilibrium_ros import _kernel
    p, n = GOOD["points"], GOOD["normals"]
    for generators, emax, mode in ((2, 0.0, 0), (8, -1.0, 0), (8, float("nan"), 0),
                                   (8, 0.0, 3), (10 ** 6, 0.0, 0)):
        with pytest.raises(ValueError, match="generators, emax, mode"):
            _kernel.stance_polygon(p, n, 0.3, 54.0, None, 9.81, generators, emax, mode)
    with pytest.raises(TypeError):
        _kernel.stance_polygon(p, n)


C_REFUSES = [name for name in HOSTILE if name.split()[-1] not in
             ("int", "float32", "complex", "text", "list", "strided", "fortran", "bool",
              "array", "scalar", "0-d", "huge", "far") or name in ("points far", "points huge",
                                                                  "points 0-d")]


@pytest.mark.parametrize("name", sorted(C_REFUSES))
def test_the_c_call_itself_refuses_with_the_python_message(name):
    """Float64 C-contiguous arrays and plain numbers are checked in C (no fallback)."""
    from robust_equilibrium_ros import _kernel
    v = dict(HOSTILE[name])
    v.pop("emax", None)
    _, message = outcome(general, **v)
    with pytest.raises(ValueError) as raised:
        _kernel.stance_polygon(v["points"], v["normals"], v["friction"], v["mass"],
                               v["tangents"], v["gravity"], 8, 0.0, 0)
    assert str(raised.value) == message


def test_the_direct_model_answers_dynamics_and_forces_like_the_general_one():
    """The model around the C call's result is a full pp model: accelerations, the
    dynamic polygon, contact forces and force margins equal the general model's."""
    stance = flat_biped_stance()
    points, normals = np.array(stance.points), np.array(stance.normals)
    direct, reference = build_from_arrays(points, normals, 0.5), general(points, normals, 0.5)
    rng = np.random.default_rng(11)
    centre = direct.support_polygon().vertices.mean(axis=0)
    coms = np.column_stack([centre + rng.uniform(-0.15, 0.15, (50, 2)), np.full(50, 0.9)])
    accelerations = rng.uniform(-1.0, 1.0, (50, 3))
    np.testing.assert_allclose(direct.check(coms, accelerations=accelerations).margin,
                               reference.check(coms, accelerations=accelerations).margin,
                               rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        direct.support_polygon(acceleration=(0.5, -0.2, 0.0), height=0.9).vertices,
        reference.support_polygon(acceleration=(0.5, -0.2, 0.0), height=0.9).vertices,
        rtol=0, atol=1e-9)
    np.testing.assert_allclose(direct.force_margin(coms[:10]), reference.force_margin(coms[:10]),
                               rtol=1e-6, atol=1e-6)
    forces = direct.contact_forces(coms[0])
    assert forces is not None
    np.testing.assert_allclose(forces, reference.contact_forces(coms[0]), rtol=1e-6, atol=1e-6)


def test_the_objects_around_the_buffer_are_plain_ones():
    import pickle

    from robust_equilibrium_ros.polygon import SupportPolygon
    stance = flat_biped_stance()
    points, normals = np.array(stance.points), np.array(stance.normals)
    model = build_from_arrays(points, normals, 0.5, generators=8, emax=2.0)
    lazy, polygon = model.stance, model.support_polygon()
    # the override reads the buffer in one view: ContactSet.key's bytes from the arrays
    assert lazy.key() == ContactSet.key(lazy) and lazy.key(6) == ContactSet.key(lazy, 6)
    assert lazy.key() != lazy.key(6)
    assert lazy.size == points.shape[0]
    plain = SupportPolygon.from_chain(np.array(polygon.vertices))
    for name in ("vertices", "normals", "offsets", "pieces", "_rows"):
        got, want = getattr(polygon, name), getattr(plain, name)
        assert got.shape == want.shape and not got.flags.writeable
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)
    for name in ("points", "normals", "tangents", "bitangents", "friction"):
        assert getattr(lazy, name) is getattr(lazy, name)      # made once, then kept
    again = pickle.loads(pickle.dumps(model))
    np.testing.assert_array_equal(again.support_polygon().vertices, polygon.vertices)
    np.testing.assert_array_equal(again.stance.normals, lazy.normals)
    coms = np.column_stack([polygon.vertices.mean(axis=0)[None, :], [[0.9]]])
    assert model.check(coms).equilibrium[0] and again.check(coms).equilibrium[0]
    assert model.stats.checks == 1 and model.stats.traces == 1 and model.stats.pivots > 0
    assert model.stats.build_seconds > 0.0 and model.stats.generators_used == 8


def _python_model(points, normals, friction, mass, tangents, gravity, generators, emax,
                  mode, linearization):
    """build_from_arrays' objects as its Python makes them around the C answer (the
    twin of kernel.stance_model's)."""
    from robust_equilibrium_ros import kernel
    from robust_equilibrium_ros.methods import direct
    answer = kernel.stance_polygon(points, normals, friction, mass, tangents, gravity,
                                   generators, emax, mode)
    stance = ContactSet._checked(answer[1], answer[2], float(mass), float(gravity))
    return direct._model(stance, answer, generators, emax, linearization, mode, 0.0)


def _state(model) -> dict:
    """The model's own attributes (its stance and polygon are compared apart)."""
    state = dict(model.__dict__)
    assert state.pop("_build_seconds") >= 0.0
    assert {type(state.pop("stance")).__name__, type(state.pop("_polygon")).__name__} == \
        {"ContactSet", "_TabledPolygon"}
    return state


@pytest.mark.parametrize("method,linearization", [("pp", "inner"), ("pp", "outer"),
                                                  ("qf", "inner")])
def test_the_objects_made_in_c_are_the_pythons(method, linearization):
    """kernel.stance_model's stance, polygon and model (build_from_arrays' answer for a
    polygon) are those its Python twin makes: the same classes and the same attributes."""
    from robust_equilibrium_ros import kernel
    from robust_equilibrium_ros.methods import direct
    mode = direct._MODES[(method, linearization)]
    rng = np.random.default_rng(808)
    made = 0
    for _ in range(100):
        raw = random_point_stance(rng)
        normals = np.tile([0.0, 0.0, 1.0], (raw.points.shape[0], 1)) if method == "qf" \
            else raw.normals
        friction = float(raw.friction[0]) if rng.random() < 0.5 else raw.friction
        mass = 54 if rng.random() < 0.3 else 54.0      # an int becomes a float
        args = (raw.points, normals, friction, mass, None, 9.81)
        generators = int(rng.choice([3, 4, 8, 16]))
        got = build_from_arrays(*args, method=method, generators=generators,
                                linearization=linearization)
        want = _python_model(*args, generators, 0.0, mode, linearization)
        polygon, reference = got.support_polygon(), want.support_polygon()
        if type(polygon).__name__ != "_TabledPolygon":
            continue                               # another code: the Python made both
        made += 1
        for a, b in ((got, want), (got.stance, want.stance), (polygon, reference)):
            assert type(a) is type(b)
        assert _state(got) == _state(want)
        assert got.stance.__dict__ == want.stance.__dict__
        assert type(got.stance.mass) is float
        assert polygon.__dict__ == reference.__dict__
        assert got.stats.as_dict().keys() == want.stats.as_dict().keys()
        # build_model's way from the stance's frames (kernel.stance_model_framed)
        stance = want.stance
        framed = build_model(stance, method, generators, linearization=linearization)
        answer = kernel.stance_polygon_framed(stance._frames, stance._k,
                                              stance.mass * stance.gravity, generators, 0.0,
                                              mode)
        twin = direct._model(stance, answer, generators, 0.0, linearization, mode, 0.0)
        assert type(framed) is type(twin) and framed.stance is stance
        assert type(framed.support_polygon()) is type(twin.support_polygon())
        assert _state(framed) == _state(twin)
        assert framed.support_polygon().__dict__ == twin.support_polygon().__dict__
    assert made >= 10


def test_the_c_made_model_keeps_no_reference():
    """Repeated builds leave the arguments' reference counts and the traced memory flat
    (the C constructor steals and releases exactly what it makes)."""
    import sys
    import tracemalloc
    points, normals = GOOD["points"].copy(), GOOD["normals"].copy()
    emax, linearization = float(np.float64(0.0)), "".join(["in", "ner"])
    watched = (points, normals, emax, linearization)
    before = [sys.getrefcount(value) for value in watched]
    for _ in range(200):
        build_from_arrays(points, normals, 0.4, 50.0, None, 9.81, "pp", 8, emax,
                          linearization).support_polygon().vertices
    assert [sys.getrefcount(value) for value in watched] == before
    stance = ContactSet(points, normals, friction=0.4, mass=50.0)
    watched = (stance, stance._frames, emax, linearization)
    before = [sys.getrefcount(value) for value in watched]
    for _ in range(200):
        build_model(stance, "pp", 8, emax, linearization).support_polygon().vertices
    assert [sys.getrefcount(value) for value in watched] == before
    tracemalloc.start()
    try:
        for _ in range(300):
            build_from_arrays(points, normals, 0.4, 50.0, None, 9.81, "pp", 8, emax,
                              linearization)
        first = tracemalloc.get_traced_memory()[0]
        for _ in range(3000):
            build_from_arrays(points, normals, 0.4, 50.0, None, 9.81, "pp", 8, emax,
                              linearization)
        grown = tracemalloc.get_traced_memory()[0] - first
    finally:
        tracemalloc.stop()
    assert grown < 64_000, grown           # < ~20 bytes per build: nothing kept


# ------------------------------------------------------------ build_from_frames (the node's)

def _frames(points, normals, tangents) -> bytes:
    """The stance reader's frame bytes: points, normals, tangents (k, 3) float64."""
    return b"".join(np.ascontiguousarray(a, dtype=np.float64).tobytes()
                    for a in (points, normals, tangents))


def _same_bits(direct, reference):
    """The very model: the stance's frames and the polygon's tables bit for bit."""
    assert type(direct) is type(reference)
    assert direct.stance._frames == reference.stance._frames
    got, want = direct.support_polygon(), reference.support_polygon()
    assert type(got) is type(want) and got.empty == want.empty
    for name in ("vertices", "normals", "offsets", "pieces"):
        assert getattr(got, name).tobytes() == getattr(want, name).tobytes(), name


@pytest.mark.parametrize("method", ["pp", "qf"])
def test_frames_build_is_the_arrays_build_bit_for_bit(method):
    """build_from_frames reads points, normals, tangents from one buffer in C: the same
    model as build_from_arrays of the arrays (held to the general path above)."""
    rng = np.random.default_rng(4100)
    for _ in range(60):
        raw = random_point_stance(rng)
        if method == "qf":
            raw.normals[:] = np.tile([0.0, 0.0, 1.0], (len(raw.points), 1)) + rng.normal(
                0, 0.05, raw.normals.shape)
        generators = int(rng.choice([3, 4, 8, 16]))
        emax = 0.0 if method == "qf" else float(rng.choice([0.0, 0.5, 5.0]))
        linearization = str(rng.choice(["inner", "outer"]))
        args = (0.4, 54.0, 9.81, method, generators, emax, linearization)
        direct = outcome(build_from_frames, _frames(raw.points, raw.normals, raw.tangents),
                         len(raw.points), *args)
        reference = outcome(build_from_arrays, raw.points, raw.normals, 0.4, 54.0,
                            raw.tangents, 9.81, method, generators, emax, linearization)
        if isinstance(reference, tuple):
            assert direct == reference
        else:
            _same_bits(direct, reference)


FRAMED_HOSTILE = [name for name, v in HOSTILE.items()
                  if all(isinstance(v[f], np.ndarray) and v[f].dtype == np.float64
                         and v[f].shape == (K, 3) for f in ("points", "normals", "tangents"))]


@pytest.mark.parametrize("name", sorted(FRAMED_HOSTILE))
def test_frames_build_refuses_with_the_python_message(name):
    """NaN, inf, zero or tiny normals, huge values, bad tangents, bad scalars: refused
    with ContactSet's own message (the general path's), or built alike."""
    v = dict(HOSTILE[name])
    emax = v.pop("emax", 0.0)
    direct = outcome(build_from_frames, _frames(v["points"], v["normals"], v["tangents"]),
                     K, v["friction"], v["mass"], v["gravity"], "pp", 8, emax)
    reference = outcome(general, **v, emax=emax)
    if isinstance(reference, tuple):
        assert direct == reference
    else:
        assert_same_model(direct, reference)


def test_the_frames_c_call_leaves_what_it_cannot_read():
    """Too short, misaligned, no buffer, k out of range: None (the caller's general
    path); bad settings: the ValueError of stance_polygon."""
    from robust_equilibrium_ros import _kernel
    frames = _frames(GOOD["points"], GOOD["normals"], GOOD["tangents"])
    call = _kernel.stance_model_values
    args = (0.4, 50.0, 9.81, 8, 0.0, 0, "inner", 0.0)
    assert call(frames[:-8], K, *args) is None
    assert call(memoryview(b"\0" + frames)[1:], K, *args) is None
    assert call("not a buffer", K, *args) is None
    assert call(frames, 0, *args) is None and call(frames, -3, *args) is None
    assert call(frames, 10 ** 9, *args) is None
    model = call(bytearray(frames), K, *args)
    assert model is not None and not isinstance(model, tuple)
    _same_bits(model, build_from_arrays(**GOOD))
    assert bytes(frames) == _frames(GOOD["points"], GOOD["normals"], GOOD["tangents"])
    with pytest.raises(ValueError, match="generators, emax, mode"):
        call(frames, K, 0.4, 50.0, 9.81, 2, 0.0, 0, "inner", 0.0)
    with pytest.raises(TypeError):
        call(frames, K)
