"""The node's hot path: result_writer.query_answerer, one C call per CoM query.

Specs:
- on every polygon model (pp, robust pp, qf, certified, empty and unbounded regions) the
  answerer's result for a little-endian query in the stance's frame is, byte for byte,
  the C writer's answer_query on cdr.locate_poses' layout and the general path's
  encoding of the core's model.check (NaN and inf CoMs included), with the query's count
  and its invalid CoMs;
- it answers only what it is sure of and gives None for the rest, which the engine sends
  the Python way: no CoM, more than max_count, another frame (a prefix or extension of
  the stance's too), big endian, encapsulation options, a frame_id without its NUL, of
  length 0 or not ASCII, truncated or inflated messages, bytes that are no message; on
  random corruptions of a query it never answers something cdr.py would read otherwise;
- a frame_id that is not ASCII gets no answerer; the raw constructor refuses a bad
  region, tolerance, stamp, field block or max_count (ValueError) and non-bytes;
- the engine makes its answerer per stance and parameters: a new stance in another
  frame, or a smaller max_batch_size, is followed at once (status 6 for a batch over it).
"""
from __future__ import annotations

import struct

import numpy as np
import pytest

from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.polygon import BOUNDARY_TOLERANCE
from robust_equilibrium_ros.ros import _result_writer, cdr
from robust_equilibrium_ros.ros.conversions import contact_poses
from robust_equilibrium_ros.ros.engine import EquilibriumEngine, Status
from robust_equilibrium_ros.ros.params import NodeConfig
from robust_equilibrium_ros.ros.result_writer import query_answerer

from test_ros_fast_path import big_endian_query, general_path, models, one_call

STAMP = (3, 4)


def answerer_of(model, frame="world", max_count=10000):
    return query_answerer(model.support_polygon().distance_tables(), BOUNDARY_TOLERANCE,
                          STAMP, cdr.RESULT_FIELDS_BYTES, frame, max_count)


def queries(rng, counts=(1, 7, 100, 3000)):
    for count in counts:
        coms = np.column_stack([rng.uniform(-0.5, 0.5, (count, 2)), np.full(count, 0.9)])
        if count >= 7:
            coms[3] = [np.nan, 0.0, 0.9]
            coms[5] = [0.0, np.inf, 0.9]
            coms[6] = [0.1, 0.0, -np.inf]
        yield coms


@pytest.mark.parametrize("name, model", list(models()), ids=[n for n, _ in models()])
def test_the_answerer_writes_the_general_paths_bytes(name, model):
    answerer = answerer_of(model)
    for coms in queries(np.random.default_rng(len(name))):
        data = cdr.encode_pose_array(cdr.Header(1, 2, "world"), coms)
        result, count, invalid = answerer(data)
        assert result == one_call(model, data, STAMP) == general_path(model, data, STAMP)
        assert count == len(coms)
        assert invalid == int((~np.isfinite(coms).all(axis=1)).sum())
        assert answerer(bytearray(data))[0] == result   # any buffer of those bytes


def test_the_answerer_leaves_every_other_message_to_the_python_path():
    model = dict(models())["pp"]
    answerer = answerer_of(model, max_count=5)
    coms = np.zeros((3, 3))

    def query(frame="world", n=3):
        return cdr.encode_pose_array(cdr.Header(1, 2, frame), np.zeros((n, 3)))

    good = query()
    assert answerer(good) is not None and answerer(query(n=5)) is not None
    name_at = 4 + 8  # the frame_id's length, then its bytes
    length = struct.unpack_from("<I", good, name_at)[0]
    no_nul = bytearray(good)
    no_nul[name_at + 4 + length - 1] = ord("x")
    options = bytearray(good)
    options[3] = 1
    non_ascii = bytearray(query("w\u00f6rld"))
    refused = {
        "no CoM": query(n=0), "too many": query(n=6), "another frame": query("map"),
        "a prefix": query("worl"), "an extension": query("world2"), "no frame": query(""),
        "big endian": big_endian_query(coms), "options": bytes(options),
        "frame without NUL": bytes(no_nul), "not ASCII": bytes(non_ascii),
        "zero length": good[:name_at] + struct.pack("<I", 0) + good[name_at + 4:],
        "one pose too many": good[:-1], "no count": good[:name_at + 4 + length],
        "empty": b"", "encapsulation only": good[:4],
    }
    for what, data in refused.items():
        assert answerer(data) is None, what
    inflated = bytearray(good)  # the count claims more poses than the bytes hold
    count_at = name_at + 4 + length + (-(length) % 4)
    struct.pack_into("<I", inflated, count_at, 4)
    assert answerer(bytes(inflated)) is None
    assert answerer("not bytes") is None and answerer(None) is None
    with pytest.raises(TypeError):
        answerer()


def test_on_corrupted_queries_the_answerer_answers_only_what_cdr_reads_the_same():
    """Random byte flips and truncations of a query: where the answerer answers, cdr.py
    reads a little-endian query in the stance's frame with 1..max_count poses, and the
    answer is answer_query's on that layout (the Python twin)."""
    model = dict(models())["pp"]
    answerer = answerer_of(model, max_count=50)
    rng = np.random.default_rng(5)
    base = cdr.encode_pose_array(cdr.Header(1, 2, "world"), rng.uniform(-0.3, 0.3, (20, 3)))
    answered = 0
    for trial in range(3000):
        data = bytearray(base)
        for _ in range(rng.integers(1, 4)):
            data[rng.integers(0, 40)] = rng.integers(0, 256)
        if trial % 3 == 0:
            data = data[:rng.integers(0, len(data) + 1)]
        data = bytes(data)
        answer = answerer(data)
        if answer is None:
            continue
        answered += 1
        layout = cdr.locate_poses(data)
        assert (layout.header.frame_id == "world" and not layout.big_endian
                and 1 <= layout.count <= 50 and answer[1] == layout.count)
        assert answer[0] == one_call(model, data, STAMP)
    assert answered > 100  # the flips that left the header alone


def test_the_answerer_refuses_what_it_cannot_answer_for():
    model = dict(models())["pp"]
    assert answerer_of(model, "w\u00f6rld") is None and answerer_of(model, "a\0b") is None
    rows, pieces, aligned, code = model.support_polygon().distance_tables()
    args = [rows, pieces, aligned, code, BOUNDARY_TOLERANCE, 3, 4, cdr.RESULT_FIELDS_BYTES,
            b"world", 100]
    assert _result_writer.QueryAnswerer(*args) is not None
    for index, bad in ((0, np.zeros((3, 2))), (1, np.zeros((3, 5))), (3, 7),
                       (4, float("nan")), (4, -1.0), (5, 1 << 40), (7, b"abc"),
                       (8, b"w\xf6rld"), (8, b"a\0b"), (9, -1)):
        broken = list(args)
        broken[index] = bad
        with pytest.raises((ValueError, OverflowError)):
            _result_writer.QueryAnswerer(*broken)
    rows_with_nan = rows.copy()
    rows_with_nan[:, 2] = np.nan   # check_region: every value finite
    with pytest.raises(ValueError):
        _result_writer.QueryAnswerer(rows_with_nan, *args[1:])
    for index in (7, 8):
        broken = list(args)
        broken[index] = "text"
        with pytest.raises(TypeError):
            _result_writer.QueryAnswerer(*broken)


def test_the_engine_follows_a_new_frame_and_a_smaller_batch_limit_at_once():
    points, normals, tangents = biped_stance()
    poses = contact_poses(points, normals, tangents)
    engine = EquilibriumEngine(NodeConfig(method="pp", frame_id=""))
    coms = np.zeros((4, 3))
    for sec, frame in ((1, "world"), (2, "odom")):
        engine.on_contacts(cdr.encode_pose_array(cdr.Header(sec, 0, frame), poses))
        for query_frame in ("world", "odom"):
            result = cdr.decode_result_cloud(engine.on_query(cdr.encode_pose_array(
                cdr.Header(0, 1, query_frame), coms))).points
            expected = Status.ANSWERED if query_frame == frame else Status.FRAME_MISMATCH
            assert (result["status"] == expected).all(), (frame, query_frame)
            assert (result["stance_sec"] == sec).all()
    engine.reconfigure(NodeConfig(method="pp", frame_id="", max_batch_size=3))
    result = cdr.decode_result_cloud(engine.on_query(cdr.encode_pose_array(
        cdr.Header(0, 1, "odom"), coms))).points
    assert (result["status"] == Status.BATCH_TOO_LARGE).all()
    assert (cdr.decode_result_cloud(engine.on_query(cdr.encode_pose_array(
        cdr.Header(0, 1, "odom"), coms[:3]))).points["status"] == Status.ANSWERED).all()
