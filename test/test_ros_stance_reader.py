"""The node's C stance reader and polygon writer (ros/_stance_reader.c) against their numpy
twins, cdr.decode_pose_array + conversions.contact_frames and cdr.encode_polygon_stamped:

- on valid stances (bipeds, odd stances, quaternions of any scale) it answers, and what it
  answers is the twin's header, header bytes, poses and contact frames bit for bit;
- on hostile bytes (test/fuzzing.py's truncations, bit flips, forged lengths and counts,
  big-endian claims, random bytes) and hostile values (NaN, inf, huge, subnormal, zero
  quaternions) it either answers exactly what the twin answers or leaves the message to
  the twin (None), never anything else;
- the engine gives the same stances, statuses, log lines and polygon bytes with the reader
  as with the numpy path alone.
"""
import re
import struct

import numpy as np
import pytest

from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.ros import cdr, engine as engine_module, node as node_module
from robust_equilibrium_ros.ros import stance_reader
from robust_equilibrium_ros.ros.conversions import contact_frames, contact_poses
from robust_equilibrium_ros.ros.engine import EquilibriumEngine
from robust_equilibrium_ros.ros.params import NodeConfig

import fuzzing  # test/fuzzing.py: hostile messages and odd stances

HOSTILE_VALUES = (np.nan, np.inf, -np.inf, 1e308, -1e308, 5e-324, -0.0, 0.0, 1e-300, 1e300)


def numpy_twin(data, previous=None):
    """What the node's numpy path makes of ``data``: 'undecodable', 'refused' (a bad
    quaternion) or (view, (points, normals, tangents), same poses as ``previous``)."""
    try:
        view = cdr.decode_pose_array(data)
    except cdr.CdrError:
        return "undecodable"
    try:
        frames = contact_frames(view.poses)
    except ValueError:
        return "refused"
    same = previous is not None and np.array_equal(previous, view.poses)
    return view, frames, same


def bits(array) -> bytes:
    return np.ascontiguousarray(array, dtype="<f8").tobytes()


def assert_twins(data, previous=None):
    """The reader's answer is None or the twin's, bit for bit. Returns the answer."""
    read = stance_reader.read_contacts(data, previous)
    if read is None:
        return None
    twin = numpy_twin(data, previous)
    assert not isinstance(twin, str), f"the reader answered a message the twin calls {twin}"
    view, frames, same = twin
    assert read.header == view.header
    assert read.header_bytes == cdr.encode_header(view.header) == view.header_bytes
    assert bits(read.poses) == bits(view.poses) and read.poses.shape == view.poses.shape
    for mine, theirs in zip((read.points, read.normals, read.tangents), frames):
        assert mine.shape == theirs.shape and bits(mine) == bits(theirs)
    assert read.same_poses == same
    assert read.poses.flags.writeable and read.points.dtype == np.float64
    # the cache key: every frame value's 8 bytes, points, then normals, then tangents
    assert read.frames_key == b"".join(struct.pack("=d", value) for table in frames
                                       for value in np.asarray(table).ravel())
    assert read.frames_key == stance_reader.frames_key(*frames)
    assert read.lowest_z == min(pose[2] for pose in view.poses.tolist())
    return read


def biped_message(rng, stamp=1, frame="world") -> bytes:
    points, normals, tangents = biped_stance(step_length=rng.uniform(-0.3, 0.3),
                                             stance_width=rng.uniform(0.15, 0.35))
    return cdr.encode_pose_array(cdr.Header(stamp, 7, frame), contact_poses(points, normals,
                                                                             tangents))


def test_valid_stances_are_read_in_c_as_numpy_reads_them():
    rng = np.random.default_rng(3)
    answered = 0
    for index in range(400):
        poses = fuzzing.random_stance_poses(rng)
        frame = str(rng.choice(["world", "odom", "a", "map/with/slashes" * 3]))
        data = cdr.encode_pose_array(cdr.Header(index, 5 * index, frame), poses)
        twin = numpy_twin(data)
        read = assert_twins(data)
        usual = (len(poses) and np.isfinite(poses).all() and not isinstance(twin, str))
        if usual:  # the node's common case never falls back to numpy
            assert read is not None, poses
            answered += 1
    assert answered > 200


def test_quaternions_of_any_scale_give_numpys_unit_frames():
    rng = np.random.default_rng(4)
    for exponent in (-300, -150, -20, -5, 0, 5, 20, 150, 300):
        poses = contact_poses(*biped_stance(step_length=0.1))
        poses[:, 3:] *= 10.0 ** exponent * rng.uniform(0.5, 2.0, (len(poses), 1))
        data = cdr.encode_pose_array(cdr.Header(1, 0, "world"), poses)
        read = assert_twins(data)
        if exponent > -6:  # norms above conversions' 1e-6 floor
            assert read is not None, exponent
            assert np.allclose(np.linalg.norm(read.normals, axis=1), 1.0, atol=1e-12)
        else:              # below it the stance is refused, naming the pose
            assert read is None and numpy_twin(data) == "refused"


@pytest.mark.parametrize("value", HOSTILE_VALUES)
def test_hostile_values_anywhere_are_the_twins_or_left_to_it(value):
    rng = np.random.default_rng(5)
    base = contact_poses(*biped_stance(step_length=0.05))
    for position in range(base.size):
        poses = base.copy()
        poses.flat[position] = value
        data = cdr.encode_pose_array(cdr.Header(2, 3, "world"), poses)
        read = assert_twins(data)
        if not np.isfinite(value):
            assert read is None  # NaN/inf: cdr and ContactSet name the field
    zero = base.copy()
    zero[int(rng.integers(0, len(zero))), 3:] = 0.0
    assert stance_reader.read_contacts(cdr.encode_pose_array(cdr.Header(), zero)) is None
    assert numpy_twin(cdr.encode_pose_array(cdr.Header(), zero)) == "refused"


def test_hostile_bytes_never_make_the_reader_disagree():
    rng = np.random.default_rng(6)
    answered = 0
    for _ in range(3000):
        how = str(rng.choice(fuzzing.MUTATIONS))
        if rng.random() < 0.5:
            data = fuzzing.mutate(rng, fuzzing.valid_message(rng, "pose_array"), how)
        else:
            data = fuzzing.mutate(rng, biped_message(rng), how)
        answered += assert_twins(data) is not None
    assert answered > 300


def test_forged_lengths_and_counts_at_every_word():
    data = biped_message(np.random.default_rng(7))
    for position in range(4, len(data) - 3, 4):
        for value in (0, 1, 7, 8, 9, 55, 56, 57, 2 ** 31, 2 ** 32 - 1, len(data)):
            forged = bytearray(data)
            struct.pack_into("<I", forged, position, value)
            assert_twins(bytes(forged))
    for end in range(len(data) + 1):
        assert_twins(data[:end])


def test_frame_ids_the_reader_leaves_to_cdr():
    poses = contact_poses(*biped_stance())
    for frame in ("é", "wörld", "\x7f"):  # non-ASCII: cdr decodes UTF-8
        data = cdr.encode_pose_array(cdr.Header(1, 0, frame), poses)
        assert_twins(data)
    empty = cdr.encode_pose_array(cdr.Header(1, 0, ""), poses)
    assert assert_twins(empty) is not None  # "" is written as length 1 + NUL
    forged = bytearray(cdr.encode_pose_array(cdr.Header(1, 0, "abcd"), poses))
    forged[16 + 4] = ord("x")  # no NUL where the string ends
    assert stance_reader.read_contacts(bytes(forged)) is None
    assert isinstance(numpy_twin(bytes(forged)), tuple)  # cdr ignores that byte


def test_not_bytes_are_left_to_cdr_and_buffers_are_read():
    data = biped_message(np.random.default_rng(8))
    for thing in (None, 3, "text", [1, 2]):
        assert stance_reader.read_contacts(thing) is None
    assert stance_reader.read_contacts(memoryview(data)).header == cdr.decode_header(data)[0]
    assert stance_reader.read_contacts(bytearray(data)) is not None


def test_same_poses_is_numpys_array_equal():
    rng = np.random.default_rng(9)
    data = biped_message(rng)
    poses = cdr.decode_pose_array(data).poses
    assert assert_twins(data, poses.copy()).same_poses
    signed = poses.copy()
    signed[signed == 0.0] = -0.0  # -0.0 == 0.0: the same stance
    assert assert_twins(data, signed).same_poses
    moved = poses.copy()
    moved[3, 1] += 1e-12
    assert not assert_twins(data, moved).same_poses
    assert not assert_twins(data, poses[:-1].copy()).same_poses
    assert not assert_twins(data, np.zeros((0, 7))).same_poses
    for previous in (poses[:, :3].copy(), poses.astype(np.float32), poses[::2]):
        with pytest.raises(ValueError, match="previous"):
            stance_reader.read_contacts(data, previous)


def test_polygon_message_is_cdrs_bit_for_bit():
    rng = np.random.default_rng(10)
    for _ in range(300):
        header = fuzzing.random_any_header(rng)
        v = int(rng.choice([0, 1, 3, 8, 40]))
        vertices = rng.standard_normal((v, 2)) * 10.0 ** rng.uniform(-40, 40)
        if v and rng.random() < 0.3:
            vertices.flat[int(rng.integers(0, vertices.size))] = rng.choice(HOSTILE_VALUES)
        height = float(rng.choice([0.0, -0.0, 0.3, 1e40, np.nan, 1e-46]))
        with np.errstate(over="ignore"):  # beyond float32: inf, in both
            twin = cdr.encode_polygon_stamped(header, vertices, height)
        assert stance_reader.polygon_stamped(cdr.encode_header(header), vertices, height) == twin
    strided = rng.standard_normal((6, 4))[:, ::2]   # a view: the wrapper copies it
    assert (stance_reader.polygon_stamped(cdr.encode_header(cdr.Header()), strided, 1.0)
            == cdr.encode_polygon_stamped(cdr.Header(), strided, 1.0))


def test_polygon_writer_refuses_what_is_not_a_polygon():
    from robust_equilibrium_ros.ros import _stance_reader
    head = cdr.encode_header(cdr.Header())
    with pytest.raises(ValueError, match="vertices"):
        _stance_reader.polygon_stamped(head, np.zeros((3, 3)), 0.0)
    with pytest.raises(ValueError, match="vertices"):
        _stance_reader.polygon_stamped(head, np.zeros((3, 2), np.float32), 0.0)
    with pytest.raises(ValueError, match="vertices"):
        _stance_reader.polygon_stamped(head, np.zeros((4, 4))[:, ::2], 0.0)
    with pytest.raises(ValueError, match="head"):
        _stance_reader.polygon_stamped(b"\x00\x01", np.zeros((3, 2)), 0.0)
    with pytest.raises(TypeError):
        _stance_reader.polygon_stamped("text", np.zeros((3, 2)), 0.0)


def test_an_earlier_answers_values_compare_as_its_poses():
    """``previous`` may be an earlier answer's values bytearray (the node's active
    stance keeps it): the same verdict as its poses array."""
    rng = np.random.default_rng(11)
    data = biped_message(rng)
    earlier = stance_reader.read_contacts(data)
    assert stance_reader.read_contacts(data, earlier.values).same_poses
    moved = bytearray(earlier.values)
    np.ndarray((earlier.count, 7), np.float64, moved)[3, 1] += 1e-12
    assert not stance_reader.read_contacts(data, moved).same_poses
    other = stance_reader.read_contacts(biped_message(rng))
    for previous in (other.values, bytearray(), bytearray(len(earlier.values) + 8)):
        assert not stance_reader.read_contacts(data, previous).same_poses
    assert stance_reader.read_contacts(data, bytearray(earlier.values)).same_poses


def test_polygon_message_from_a_buffer_is_cdrs_bit_for_bit():
    """polygon_stamped_values reads the vertices in place (a tabled polygon's buffer):
    the bytes of cdr.encode_polygon_stamped, and of the node's polygon_bytes before."""
    rng = np.random.default_rng(12)
    for _ in range(200):
        header = fuzzing.random_any_header(rng)
        v, start = int(rng.choice([0, 1, 3, 8, 40])), int(rng.integers(0, 9))
        values = rng.standard_normal(start + 2 * v + int(rng.integers(0, 5)))
        values *= 10.0 ** rng.uniform(-40, 40)
        height = float(rng.choice([0.0, -0.0, 0.3, 1e40, np.nan]))
        vertices = values[start:start + 2 * v].reshape(v, 2)
        with np.errstate(over="ignore"):
            twin = cdr.encode_polygon_stamped(header, vertices, height)
        head = cdr.encode_header(header)
        assert stance_reader.polygon_stamped_values(head, values.tobytes(), start, v,
                                                    height) == twin
    head = cdr.encode_header(cdr.Header())
    for start, count in ((-1, 1), (0, -1), (6, 0), (0, 3), (4, 1), (2 ** 40, 1)):
        with pytest.raises(ValueError, match="start, count"):
            stance_reader.polygon_stamped_values(head, bytes(40), start, count, 0.0)
    with pytest.raises(ValueError, match="head"):
        stance_reader.polygon_stamped_values(b"\x00\x01", bytes(16), 0, 1, 0.0)
    # arguments of another type are refused, never read
    for bad in ((bytearray(head), bytes(16), 0, 1, 0.0), (head, bytes(16), 0.0, 1, 0.0),
                (head, bytes(16), 0, "1", 0.0), (head, bytes(16), 0, 1, "0"),
                (head, [0.0, 0.0], 0, 1, 0.0), (head, bytes(16), 0, 1)):
        with pytest.raises(TypeError):
            stance_reader.polygon_stamped_values(*bad)
    with pytest.raises(OverflowError):
        stance_reader.polygon_stamped_values(head, bytes(16), 2 ** 80, 1, 0.0)
    # an int height, as the format "d" took it
    assert (stance_reader.polygon_stamped_values(head, bytes(16), 0, 1, 1)
            == stance_reader.polygon_stamped_values(head, bytes(16), 0, 1, 1.0))


def test_the_nodes_polygon_bytes_of_a_tabled_polygon_are_cdrs():
    """The node's ~/support_polygon bytes of a pp or qf model (its polygon tabled in C):
    cdr.encode_polygon_stamped of the polygon's vertices at the lowest contact's z."""
    rng = np.random.default_rng(13)
    engine = EquilibriumEngine(NodeConfig(frame_id="world"))
    for index in range(40):
        data = biped_message(rng, stamp=index + 1)
        stance = engine.on_contacts(data, "contacts", now=float(index))
        polygon = engine.polygon_due(float(index), True, stance)
        assert polygon.vertex_table() is not None
        header = cdr.decode_header(data)[0]
        twin = cdr.encode_polygon_stamped(header, polygon.vertices,
                                          cdr.decode_pose_array(data).poses[:, 2].min())
        assert node_module.polygon_bytes(polygon, stance) == twin


# ------------------------------------------------------------------ the intake

def python_intake(read):
    """read_stance's Python twin: engine.TwinFilter.is_twin on the same table, then
    ``read(data, previous)`` for a message that is no twin."""
    def intake(data, previous, seen, source, now, window, capacity):
        twins = engine_module.TwinFilter(window, capacity)
        twins._seen = seen
        if twins.is_twin(data, source, now):
            return stance_reader.TWIN
        return read(data, previous)
    return intake


def test_the_intakes_twin_filter_is_the_pythons():
    """read_stance's twin verdicts and its table after every message are TwinFilter's
    (same bytes through the other subscription within the window, not paired yet; the
    oldest dropped beyond the capacity or the window), and its read is read_contacts'."""
    twin_of = python_intake(lambda data, previous: "read")
    rng = np.random.default_rng(14)
    pool = [biped_message(rng, stamp=i) for i in range(6)] + [b"", b"\x00\x01\x00\x00"]
    verdicts = set()
    for _ in range(30):
        window, capacity = float(rng.choice([0.05, 2.0])), int(rng.choice([1, 3, 64]))
        mine, theirs, now = {}, {}, 0.0
        for _ in range(80):
            data = pool[int(rng.integers(len(pool)))]
            source = str(rng.choice(["live", "latched"]))
            now += float(rng.choice([0.0, 0.001, 0.03, 0.5]))
            got = stance_reader.read_stance(data, None, mine, source, now, window, capacity)
            want = twin_of(data, None, theirs, source, now, window, capacity)
            verdicts.add(want is stance_reader.TWIN)
            if want is stance_reader.TWIN:
                assert got is stance_reader.TWIN
            else:
                assert got is not stance_reader.TWIN
                read = stance_reader.read_contacts(data)
                assert (got is None) == (read is None)
                if read is not None:
                    assert got[6] == read.frames_key and got[3] == read.header_bytes
            assert list(mine.items()) == list(theirs.items())
    assert verdicts == {True, False}      # both cases were met


def test_the_intake_refuses_what_is_not_its_table():
    data = biped_message(np.random.default_rng(15))
    with pytest.raises(TypeError, match="data, seen"):
        stance_reader.read_stance(bytearray(data), None, {}, "live", 0.0, 2.0, 64)
    with pytest.raises(TypeError, match="data, seen"):
        stance_reader.read_stance(data, None, [], "live", 0.0, 2.0, 64)
    with pytest.raises(TypeError, match="seen: values"):
        stance_reader.read_stance(data, None, {b"x": 1.0}, "live", 0.0, 2.0, 64)
    with pytest.raises(TypeError, match="seen: values"):
        stance_reader.read_stance(data, None, {b"x": ("live", "now")}, "live", 0.0, 2.0, 64)
    with pytest.raises(TypeError):
        stance_reader.read_stance(data, None, {}, "live", "now", 2.0, 64)


def test_a_refused_previous_leaves_the_table_as_it_was():
    """A bad ``previous`` is refused before the message counts as seen (else its twin
    through the other subscription would be dropped as handled)."""
    data = biped_message(np.random.default_rng(16))
    seen = {b"older": ("latched", 0.5)}
    for previous in (np.zeros((2, 6)), np.zeros(7, dtype=np.float32), "poses"):
        with pytest.raises((ValueError, TypeError)):
            stance_reader.read_stance(data, previous, seen, "live", 1.0, 2.0, 64)
        assert seen == {b"older": ("latched", 0.5)}


def test_the_intake_takes_integer_times_as_twin_filter_does():
    data = biped_message(np.random.default_rng(17))
    mine, theirs = {b"older": ("live", 0)}, {b"older": ("live", 0)}
    got = stance_reader.read_stance(data, None, mine, "live", 1.0, 2.0, 64)
    want = python_intake(lambda data, previous: "read")(data, None, theirs, "live", 1.0,
                                                          2.0, 64)
    assert (got is stance_reader.TWIN) == (want is stance_reader.TWIN)
    assert list(mine.items()) == list(theirs.items())


# ------------------------------------------------------------------ the engine

def engine_run(messages, with_reader: bool, monkeypatch):
    """Feed ``messages`` to a fresh engine; its log, stances and polygon bytes."""
    if not with_reader:       # the twin filter in Python, no C reader: numpy decodes all
        monkeypatch.setattr(engine_module, "read_stance", python_intake(lambda data, _: None))
    log = []
    engine = EquilibriumEngine(NodeConfig(frame_id="world", cache_size=8),
                               lambda level, message: log.append((level, message)))
    seen = []
    for data in messages:
        stance = engine.on_contacts(data, "contacts", now=0.0)
        polygon = engine.polygon_due(0.0, True) if stance is not None else None
        active = engine.stance
        seen.append(None if stance is None else (
            stance.header, bits(stance.poses), int(stance.status), stance.reason,
            None if polygon is None else node_module.polygon_bytes(polygon, active),
            engine.cache.stats.hits, engine.cache.stats.misses))
    monkeypatch.undo()
    counters = engine.counters
    return log, seen, (counters.stances, counters.undecodable_contacts,
                       counters.repeated_contacts, counters.twin_contacts)


def test_engine_answers_the_same_with_and_without_the_reader(monkeypatch):
    rng = np.random.default_rng(11)
    messages = []
    for index in range(120):
        kind = rng.random()
        if kind < 0.5:
            data = biped_message(rng, stamp=index, frame=str(rng.choice(["world", "odom"])))
        elif kind < 0.8:
            data = cdr.encode_pose_array(cdr.Header(index, 0, "world"),
                                         fuzzing.random_stance_poses(rng))
        else:
            data = fuzzing.mutate(rng, biped_message(rng, stamp=index),
                                  str(rng.choice(fuzzing.MUTATIONS)))
        messages.append(data)
        if rng.random() < 0.2:
            messages.append(data)                          # the same message again
        if rng.random() < 0.2:                             # same contacts, new stamp
            messages.append(data[:4] + struct.pack("<i", index + 1000) + data[8:])
    with_reader = engine_run(messages, True, monkeypatch)
    without = engine_run(messages, False, monkeypatch)
    assert with_reader[0] == without[0]           # every log line, level and text
    assert with_reader[1] == without[1]
    assert with_reader[2] == without[2]           # counters
    assert sum(s is not None and s[2] == 0 for s in with_reader[1]) > 40



# ------------------------------------------------------------------ a query's header

def assert_located_alike(data):
    """stance_reader.locate_poses(data) is cdr.locate_poses(data), error included; True
    when the C call answered."""
    from robust_equilibrium_ros.ros import _stance_reader
    try:
        twin = cdr.locate_poses(data)
    except cdr.CdrError as error:
        with pytest.raises(cdr.CdrError, match=re.escape(str(error))):
            stance_reader.locate_poses(data)
        assert _stance_reader.locate_poses(data) is None
        return False
    assert stance_reader.locate_poses(data) == twin
    return _stance_reader.locate_poses(data) is not None


def test_query_headers_are_located_as_cdr_locates_them():
    rng = np.random.default_rng(14)
    answered = 0
    for index in range(400):
        n = int(rng.choice([0, 1, 2, 100, 1000]))
        coms = rng.standard_normal((n, 7))
        if n and rng.random() < 0.3:
            coms.flat[int(rng.integers(0, coms.size))] = rng.choice(HOSTILE_VALUES)
        header = cdr.Header(index, 3, str(rng.choice(["world", "", "odom", "é"])))
        answered += assert_located_alike(cdr.encode_pose_array(header, coms))
    assert answered > 250   # the usual query never goes the Python way


def test_hostile_query_bytes_are_located_as_cdr_locates_them():
    rng = np.random.default_rng(15)
    for _ in range(3000):
        data = fuzzing.mutate(rng, fuzzing.valid_message(rng, "pose_array"),
                              str(rng.choice(fuzzing.MUTATIONS)))
        assert_located_alike(data)
    data = cdr.encode_pose_array(cdr.Header(1, 2, "world"), np.zeros((3, 7)))
    for position in range(4, len(data) - 3, 4):
        for value in (0, 1, 2, 3, 4, 2 ** 31, 2 ** 32 - 1):
            forged = bytearray(data)
            struct.pack_into("<I", forged, position, value)
            assert_located_alike(bytes(forged))
    for end in range(len(data) + 1):
        assert_located_alike(data[:end])
