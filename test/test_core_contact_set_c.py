"""ContactSet's one C call (kernel.contact_set, _stance_frames.c) against its numpy twin
(contacts._python_frames), which is the reference.

Specs:
- on seeded stances (1-12 points, normals of every direction and scale from 1e-8 to
  1e300, normals next to +-e_y where the default tangent rule switches, given tangents
  of any scale, scalar and per-point friction) the C call gives the twin's frames bit for
  bit, and mass and gravity as the same floats;
- every hostile input (shapes, dtypes, NaN and inf in each field, zero and tiny normals,
  huge values, tangents along their normal, non-positive friction/mass/gravity,
  non-contiguous, Fortran-ordered, read-only and big-endian arrays, lists, ints, bools,
  numpy scalars) gives the same outcome on both: the same ValueError message naming the
  field, or the same frames; two faults at once are reported in the twin's order;
- the C call answers None (the caller converts) exactly for what it does not read:
  anything but float64 C-contiguous arrays and plain floats/ints;
- ContactSet(...) is the twin's stance whatever the input's form, its arrays read-only
  and its own (later changes to the caller's arrays do not reach it), and the twin
  normalizes like an independent computation (np.linalg.norm, np.cross).
"""
from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest

from robust_equilibrium_ros import ContactSet, kernel
from robust_equilibrium_ros.contacts import _python_frames

FIELDS = ("points", "normals", "friction", "mass", "tangents", "gravity")


def outcome(function, *args):
    try:
        return function(*args)
    except ValueError as error:
        return ("ValueError", str(error))


def public(*args):
    """The public path's answer in the twin's form."""
    stance = ContactSet(*args)
    return stance._frames, stance._k, stance.mass, stance.gravity


def assert_same(args):
    """The C call (when it takes the arguments) and ContactSet(...) answer like the twin."""
    want = outcome(_python_frames, *args)
    got = outcome(kernel.contact_set, *args)
    if got is not None:
        assert got == want, args
        if not isinstance(want, tuple) or want[0] != "ValueError":
            assert all(type(value) is type(other) for value, other in zip(got, want))
    assert outcome(public, *args) == want, args


def random_stance(rng, k=None):
    k = int(rng.integers(1, 13)) if k is None else k
    points = rng.uniform(-2.0, 2.0, (k, 3)) * 10.0 ** rng.uniform(-3, 5)
    normals = rng.normal(size=(k, 3)) * 10.0 ** rng.uniform(-8, 300, (k, 1))
    if rng.random() < 0.3:                        # about +-e_y: the tangent rule switches
        row = int(rng.integers(k))
        normals[row] = [rng.normal() * 1e-5, rng.choice([-1.0, 1.0]),
                        rng.normal() * 10.0 ** rng.uniform(-9, -3)]
    if rng.random() < 0.2:
        normals[:] = [0.0, 0.0, 1.0]
    friction = rng.uniform(0.05, 1.5, k) if rng.random() < 0.5 else float(rng.uniform(0.05, 2))
    tangents = None
    if rng.random() < 0.5:
        tangents = rng.normal(size=(k, 3)) * 10.0 ** rng.uniform(-5, 300, (k, 1))
    mass = float(rng.uniform(1.0, 200.0)) if rng.random() < 0.8 else int(rng.integers(1, 99))
    return points, normals, friction, mass, tangents, 9.81


@pytest.mark.parametrize("seed", range(4))
def test_c_frames_are_the_twins_bit_for_bit(seed):
    rng = np.random.default_rng(1717 + seed)
    answered = 0
    for _ in range(400):
        args = random_stance(rng)
        want = outcome(_python_frames, *args)
        got = kernel.contact_set(*args)
        assert got == want
        answered += not (isinstance(want, tuple) and want[0] == "ValueError")
    assert answered > 300          # mostly valid stances, not only refusals


K = 4
RNG = np.random.default_rng(5)
GOOD = dict(points=RNG.uniform(-0.3, 0.3, (K, 3)), normals=np.tile([0.1, 0.0, 1.0], (K, 1)),
            friction=0.4, mass=50.0, tangents=np.tile([1.0, 0.2, 0.0], (K, 1)),
            gravity=9.81)


def _with(field, value):
    values = dict(GOOD)
    values[field] = value
    return values


def _strided(array):
    wide = np.zeros((array.shape[0], 2 * array.shape[1]))
    wide[:, ::2] = array
    return wide[:, ::2]


def _read_only(array):
    array = np.array(array)
    array.setflags(write=False)
    return array


def _row(array, row, value):
    array = np.array(array, dtype=float)
    array[row] = value
    return array


ARRAY_FIELDS = ("points", "normals", "tangents")
HOSTILE = {}
for _name in ARRAY_FIELDS:
    _good = GOOD[_name]
    HOSTILE.update({
        f"{_name} NaN": _with(_name, _row(_good, 2, [0.1, np.nan, 1.0])),
        f"{_name} inf": _with(_name, _row(_good, 0, [np.inf, 0.0, 1.0])),
        f"{_name} -inf": _with(_name, np.full((K, 3), -np.inf)),
        f"{_name} 1-d": _with(_name, np.ones(3)),
        f"{_name} flat": _with(_name, np.ones(3 * K)),
        f"{_name} 0-d": _with(_name, np.array(1.0)),
        f"{_name} 3-d": _with(_name, np.ones((1, K, 3))),
        f"{_name} (k, 4)": _with(_name, np.ones((K, 4))),
        f"{_name} (k, 2)": _with(_name, np.ones((K, 2))),
        f"{_name} (k + 1, 3)": _with(_name, np.ones((K + 1, 3))),
        f"{_name} empty": _with(_name, np.zeros((0, 3))),
        f"{_name} int64": _with(_name, np.rint(_good * 10).astype(np.int64) + [0, 0, 1]),
        f"{_name} int32": _with(_name, np.rint(_good * 10).astype(np.int32) + [0, 0, 1]),
        f"{_name} uint8": _with(_name, np.ones((K, 3), dtype=np.uint8)),
        f"{_name} bool": _with(_name, np.ones((K, 3), dtype=bool)),
        f"{_name} float32": _with(_name, _good.astype(np.float32)),
        f"{_name} float16": _with(_name, _good.astype(np.float16)),
        f"{_name} big-endian": _with(_name, _good.astype(">f8")),
        f"{_name} complex": _with(_name, _good.astype(complex)),
        f"{_name} object": _with(_name, _good.astype(object)),
        f"{_name} text": _with(_name, "abc"),
        f"{_name} ragged": _with(_name, [[1.0, 2.0, 3.0], [1.0, 2.0]]),
        f"{_name} list": _with(_name, _good.tolist()),
        f"{_name} tuple": _with(_name, tuple(map(tuple, _good.tolist()))),
        f"{_name} strided": _with(_name, _strided(_good)),
        f"{_name} fortran": _with(_name, np.asfortranarray(_good)),
        f"{_name} read-only": _with(_name, _read_only(_good)),
        f"{_name} huge": _with(_name, np.full((K, 3), 1e300)),
        f"{_name} max": _with(_name, _row(_good, 1, [1.7e308, -1.7e308, 1.0])),
        f"{_name} subnormal": _with(_name, np.full((K, 3), 5e-324)),
        f"{_name} zero row": _with(_name, _row(_good, 3, [0.0, 0.0, 0.0])),
        f"{_name} tiny": _with(_name, np.full((K, 3), 1e-12)),
        f"{_name} just long enough": _with(_name, np.full((K, 3), 1.1e-6)),
        f"{_name} -0.0": _with(_name, _row(_good, 0, [-0.0, -0.0, 1.0])),
    })
HOSTILE.update({
    "points far": _with("points", GOOD["points"] + [2e6, 0, 0]),
    "points at the bound": _with("points", _row(GOOD["points"], 0, [1e6, -1e6, 0.0])),
    "normals along e_y": _with("normals", np.tile([0.0, 1.0, 0.0], (K, 1))),
    "normals along -e_y": _with("normals", np.tile([1e-7, -1.0, 0.0], (K, 1))),
    "tangents None": _with("tangents", None),
    "tangents parallel": _with("tangents", GOOD["normals"] * 3.0),
    "tangents nearly parallel": _with("tangents", GOOD["normals"] + [1e-9, 0, 0]),
    "friction 0": _with("friction", 0.0),
    "friction -0.0": _with("friction", -0.0),
    "friction negative": _with("friction", -0.3),
    "friction NaN": _with("friction", float("nan")),
    "friction inf": _with("friction", float("inf")),
    "friction array 0": _with("friction", np.array([0.3, 0.3, 0.0, 0.3])),
    "friction array NaN": _with("friction", np.array([0.3, np.nan, 0.3, 0.3])),
    "friction array inf": _with("friction", np.array([0.3, 0.3, 0.3, np.inf])),
    "friction array": _with("friction", np.array([0.3, 0.4, 0.5, 0.6])),
    "friction list": _with("friction", [0.3, 0.4, 0.5, 0.6]),
    "friction int array": _with("friction", np.array([1, 2, 1, 2])),
    "friction strided": _with("friction", np.linspace(0.1, 0.8, 2 * K)[::2]),
    "friction read-only": _with("friction", _read_only([0.3, 0.4, 0.5, 0.6])),
    "friction shape": _with("friction", np.full(K + 1, 0.3)),
    "friction (1,)": _with("friction", np.full(1, 0.3)),
    "friction 2-d": _with("friction", np.full((K, 1), 0.3)),
    "friction 0-d": _with("friction", np.array(0.3)),
    "friction 0-d NaN": _with("friction", np.array(np.nan)),
    "friction numpy scalar": _with("friction", np.float64(0.3)),
    "friction float32 scalar": _with("friction", np.float32(0.3)),
    "friction int": _with("friction", 1),
    "friction bool": _with("friction", True),
    "friction False": _with("friction", False),
    "friction huge int": _with("friction", 10 ** 400),
    "friction big int": _with("friction", 10 ** 300),
    "friction huge": _with("friction", 1e300),
    "friction text": _with("friction", "high"),
    "friction None": _with("friction", None),
    "friction complex": _with("friction", 0.3 + 0j),
    "mass 0": _with("mass", 0.0),
    "mass negative": _with("mass", -5),
    "mass NaN": _with("mass", float("nan")),
    "mass inf": _with("mass", float("inf")),
    "mass int": _with("mass", 60),
    "mass huge int": _with("mass", 10 ** 400),
    "mass bool": _with("mass", True),
    "mass numpy scalar": _with("mass", np.float64(60.0)),
    "mass numpy int": _with("mass", np.int64(60)),
    "mass 0-d": _with("mass", np.array(60.0)),
    "mass (1,)": _with("mass", np.array([60.0])),
    "mass array": _with("mass", np.array([1.0, 2.0])),
    "mass text": _with("mass", "heavy"),
    "mass None": _with("mass", None),
    "gravity 0": _with("gravity", 0.0),
    "gravity NaN": _with("gravity", float("nan")),
    "gravity negative": _with("gravity", -9.81),
    "gravity int": _with("gravity", 10),
    "gravity numpy": _with("gravity", np.float32(9.81)),
    "gravity text": _with("gravity", "down"),
    "one point": dict(GOOD, points=GOOD["points"][:1], normals=GOOD["normals"][:1],
                      tangents=None),
})


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_hostile_input_gets_the_twins_answer(name):
    assert_same(tuple(HOSTILE[name][field] for field in FIELDS))


def test_two_faults_are_reported_in_the_twins_order():
    rng = np.random.default_rng(99)
    faults = [{field: values[field] for field in FIELDS if values[field] is not GOOD[field]}
              for values in HOSTILE.values()]
    for _ in range(600):
        first, second = rng.choice(len(faults), 2, replace=False)
        values = {**GOOD, **faults[first], **faults[second]}
        assert_same(tuple(values[field] for field in FIELDS))


def test_c_call_declines_exactly_what_it_does_not_read():
    args = [GOOD[field] for field in FIELDS]
    assert kernel.contact_set(*args) is not None
    for index, value in ((0, GOOD["points"].tolist()), (1, _strided(GOOD["normals"])),
                         (4, GOOD["tangents"].astype(np.float32)), (2, np.float32(0.3)),
                         (3, np.int64(50)), (5, True), (2, [0.3] * K),
                         (0, np.asfortranarray(GOOD["points"])),
                         (1, GOOD["normals"].astype(">f8"))):
        changed = list(args)
        changed[index] = value
        assert kernel.contact_set(*changed) is None, (index, value)
    # read-only arrays, plain ints and floats (np.float64 is one) are read as they are
    changed = list(args)
    changed[0], changed[3], changed[2] = _read_only(GOOD["points"]), 50, np.float64(0.5)
    assert kernel.contact_set(*changed) == _python_frames(*changed)
    with pytest.raises(TypeError):
        kernel.contact_set(*args[:5])


def test_stance_owns_read_only_arrays():
    points, normals = GOOD["points"].copy(), GOOD["normals"].copy()
    friction = np.array([0.3, 0.4, 0.5, 0.6])
    stance = ContactSet(points, normals, friction=friction, mass=50.0)
    kept = stance.points.copy(), stance.normals.copy(), stance.friction.copy()
    points += 1.0
    normals[:] = [1.0, 0.0, 0.0]
    friction[:] = 9.0
    np.testing.assert_array_equal(stance.points, kept[0])
    np.testing.assert_array_equal(stance.normals, kept[1])
    np.testing.assert_array_equal(stance.friction, kept[2])
    for name in ("points", "normals", "tangents", "bitangents", "friction"):
        array = getattr(stance, name)
        assert not array.flags.writeable
        with pytest.raises(ValueError):
            array[0] = 0.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        stance.mass = 1.0


def test_stance_is_a_plain_value_object():
    stance = ContactSet(GOOD["points"], GOOD["normals"], friction=0.5, mass=40,
                        tangents=GOOD["tangents"])
    assert stance.size == K and stance.mass == 40.0 and type(stance.mass) is float
    copy = pickle.loads(pickle.dumps(stance))
    for name in ("points", "normals", "tangents", "bitangents", "friction"):
        np.testing.assert_array_equal(getattr(copy, name), getattr(stance, name))
    assert copy.key() == stance.key()
    heavier = dataclasses.replace(stance, mass=80.0)    # the unit frames normalized again
    assert heavier.mass == 80.0
    np.testing.assert_allclose(heavier.tangents, stance.tangents, rtol=0, atol=1e-15)
    assert "mass=40.0" in repr(stance) and "points=array(" in repr(stance)
    # the key is ContactSet's: points, normals, tangents, friction, mass, gravity rounded
    want = np.round(np.concatenate((stance.points.ravel(), stance.normals.ravel(),
                                    stance.tangents.ravel(), stance.friction, (40.0, 9.81))), 9)
    assert stance.key() == want.tobytes()


@pytest.mark.parametrize("seed", range(2))
def test_twin_normalizes_like_an_independent_computation(seed):
    rng = np.random.default_rng(seed)
    for _ in range(200):
        points, normals, friction, mass, tangents, gravity = random_stance(rng)
        try:
            stance = ContactSet(points, normals, friction=friction, mass=mass,
                                tangents=tangents)
        except ValueError:
            continue
        scale = np.abs(normals).max(axis=1)[:, None]
        unit = (normals / scale) / np.linalg.norm(normals / scale, axis=1)[:, None]
        np.testing.assert_allclose(stance.normals, unit, rtol=0, atol=4e-16)
        if tangents is not None:
            t = tangents / np.abs(tangents).max(axis=1)[:, None]
            t = t - np.sum(t * unit, axis=1)[:, None] * unit
            t /= np.linalg.norm(t, axis=1)[:, None]
            np.testing.assert_allclose(stance.tangents, t, rtol=0, atol=1e-9)
        np.testing.assert_allclose(stance.bitangents, np.cross(stance.normals, stance.tangents),
                                   rtol=0, atol=1e-15)
        np.testing.assert_allclose(np.linalg.norm(stance.tangents, axis=1), 1.0, atol=1e-15)
