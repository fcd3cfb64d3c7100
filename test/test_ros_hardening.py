"""Bad input through the node's whole path: bytes -> decode -> stance -> model -> check.

Most cases go through the engine (the node's callbacks without DDS, fast); the last ones
through real DDS on this machine with a raw publisher of arbitrary bytes. Each bad input
gets the contract's status (0 answered, 1 invalid CoM, 2 no stance, 3 stance invalid,
4 frame mismatch, 5 internal error) or, for bytes that are not a message at all, a logged
and counted error. After every bad input the node still gives the core's answer (the
independent truth: ``build_model(...).check`` on the same stance) to a good query, and the
cached model of a good stance is the same object as before.
"""
from __future__ import annotations

import dataclasses
import struct
import time

import numpy as np
import pytest
from geometry_msgs.msg import PoseArray

from robust_equilibrium_ros import EquilibriumError, available_methods
from robust_equilibrium_ros.ros import cdr
from robust_equilibrium_ros.ros.engine import Status
from robust_equilibrium_ros.ros.node import latched_qos, stream_qos

from reliability_helpers import (PROBES, Engine, ask, assert_core_answer, biped,
                                 poses_of, query_bytes, stance_bytes, statuses)
from ros_fixtures import entity, wait_until
from ros_fixtures import DEFAULT_METHOD, in_process_node

METHODS = available_methods()
UP = [0.0, 0.0, 1.0]


def good_engine(method=DEFAULT_METHOD, **config):
    """An engine on the biped stance; returns (engine, stance triple)."""
    engine = Engine(method=method, **config)
    stance = biped(step_length=0.1)
    engine.on_contacts(stance_bytes(poses_of(*stance)))
    assert engine.stance.status == Status.ANSWERED
    return engine, stance


def assert_recovers(engine, stance, method=DEFAULT_METHOD, stamp=99):
    """A good stance (again) and a good query: the core's answer, model from the cache if
    it was built before."""
    engine.on_contacts(stance_bytes(poses_of(*stance), stamp=stamp))
    assert engine.stance.status == Status.ANSWERED, engine.stance.reason
    assert_core_answer(ask(engine, PROBES), stance, PROBES, method)


# ------------------------------------------------------------------ stance content

@pytest.mark.parametrize("method", METHODS)
def test_empty_pose_array_is_stance_invalid(method):
    engine, stance = good_engine(method)
    engine.on_contacts(stance_bytes(np.zeros((0, 7)), stamp=2))
    assert engine.stance.status == Status.STANCE_INVALID
    assert "points" in engine.stance.reason
    assert statuses(ask(engine, PROBES[:3])) == {Status.STANCE_INVALID}
    assert any(level == "warn" and "refused" in message for level, message in engine.logged)
    assert_recovers(engine, stance, method)


DEGENERATE = {
    "one point": ([[0.0, 0.0, 0.0]], [UP]),
    "one point tilted": ([[0.05, 0.0, 0.0]], [[np.sin(0.1), 0.0, np.cos(0.1)]]),
    "duplicated points": ([[0.0, 0.0, 0.0]] * 4 + [[0.2, 0.1, 0.0]] * 4, [UP] * 8),
    "all four the same": ([[0.1, -0.1, 0.0]] * 4, [UP] * 4),
    "collinear": ([[x, 0.5 * x, 0.0] for x in (0.0, 0.1, 0.2, 0.3)], [UP] * 4),
    "collinear on a slope": ([[x, 0.0, 0.1 * x] for x in (0.0, 0.1, 0.3)],
                             [[-np.sin(0.1), 0.0, np.cos(0.1)]] * 3),
    "vertical wall only": ([[0.0, 0.0, 1.0], [0.0, 0.2, 1.0]], [[1.0, 0.0, 0.0]] * 2),
}


@pytest.mark.parametrize("case", DEGENERATE)
@pytest.mark.parametrize("method", METHODS)
def test_degenerate_stances_answer_like_the_core(method, case):
    points, normals = (np.array(v, float) for v in DEGENERATE[case])
    stance = (points, normals, None)
    engine = Engine(method=method)
    engine.on_contacts(stance_bytes(poses_of(*stance)))
    if method == "qf" and engine.stance.status != Status.ANSWERED:
        # qf only for quasi-flat stances: refused with a reason, never a wrong answer
        assert engine.stance.status == Status.STANCE_INVALID and engine.stance.reason
        assert statuses(ask(engine, PROBES[:4])) == {Status.STANCE_INVALID}
        return
    assert engine.stance.status == Status.ANSWERED, engine.stance.reason
    # probes include the contact points themselves (the degenerate region's only points)
    coms = np.vstack([PROBES[:12], np.column_stack([points[:, :2], np.full(len(points), 0.9)])])
    tangents = engine.stance.contact_set.tangents  # the node's frames, from the poses
    assert_core_answer(ask(engine, coms), (points, normals, tangents), coms, method)
    engine.polygon_due(0.0, stance_changed=True)  # never raises


# ------------------------------------------------------------------ orientations

@pytest.mark.parametrize("bad", [[0, 0, 0, 0], [1e-9, 0, 0, 1e-9], [np.nan, 0, 0, 1],
                                 [0, 0, 0, np.inf], [0, -np.inf, 0, 1]])
def test_zero_or_non_finite_quaternion_is_stance_invalid(bad):
    engine, stance = good_engine()
    poses = poses_of(*stance)
    poses[3, 3:] = bad
    engine.on_contacts(stance_bytes(poses, stamp=2))
    assert engine.stance.status == Status.STANCE_INVALID
    assert "quaternion" in engine.stance.reason or "normals" in engine.stance.reason
    assert statuses(ask(engine, PROBES[:3])) == {Status.STANCE_INVALID}
    assert_recovers(engine, stance)


@pytest.mark.parametrize("method", ["ipr", DEFAULT_METHOD])
@pytest.mark.parametrize("scale", [1e-5, 0.5, 3.7, 1e6, 1e200, -2.0])
def test_non_unit_quaternions_are_normalized(scale, method):
    """Same answers as unit quaternions, on a stance whose normals are tilted (a scale
    that overflowed the norm once gave the identity rotation: a wrong normal)."""
    points, _, _ = biped()
    normals = np.tile([np.sin(0.25), 0.0, np.cos(0.25)], (8, 1))
    poses = poses_of(points, normals)
    scaled = poses.copy()
    scaled[:, 3:] *= scale
    unit, other = Engine(method=method), Engine(method=method)
    unit.on_contacts(stance_bytes(poses))
    with np.errstate(over="ignore"):
        other.on_contacts(stance_bytes(scaled))
    assert other.stance.status == Status.ANSWERED, other.stance.reason
    np.testing.assert_allclose(other.stance.contact_set.normals,
                               unit.stance.contact_set.normals, atol=1e-12)
    answered = ask(other, PROBES)
    np.testing.assert_allclose(answered["margin"], ask(unit, PROBES)["margin"], atol=1e-12)
    assert_core_answer(answered, (points, normals, unit.stance.contact_set.tangents), PROBES,
                       method)


def plain_frames(poses):
    """The contact frames of (k, 7) poses, one rotation column term at a time: the
    straightforward formula (quaternion scaled by its largest component, normalized, then
    n = R e_z, t1 = R e_x)."""
    q = poses[:, 3:].copy()
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.abs(q).max(axis=1)
        q = q / np.where(scale > 0, scale, 1.0)[:, None]
    q = q / np.sqrt(np.einsum("ij,ij->i", q, q))[:, None]
    x, y, z, w = q.T
    normals = np.column_stack([2 * (x * z + y * w), 2 * (y * z - x * w),
                               1 - 2 * (x * x + y * y)])
    tangents = np.column_stack([1 - 2 * (y * y + z * z), 2 * (x * y + z * w),
                                2 * (x * z - y * w)])
    return poses[:, :3], normals, tangents


@pytest.mark.parametrize("contacts", [1, 2, 4, 8, 33])
def test_contact_frames_are_the_plain_formula_bit_for_bit(contacts):
    """conversions.contact_frames computes all six terms at once; every bit is the plain
    formula's (the answers the node gives depend on them), in C-contiguous arrays (what the
    one-call model build takes)."""
    from robust_equilibrium_ros.ros.conversions import contact_frames

    rng = np.random.default_rng(contacts)
    for _ in range(50):
        poses = rng.standard_normal((contacts, 7)) * rng.choice(
            [1e-5, 1.0, 1e100, 1e200], size=(contacts, 1))
        for mine, plain in zip(contact_frames(poses), plain_frames(poses)):
            assert mine.tobytes() == np.ascontiguousarray(plain).tobytes()
            assert mine.flags.c_contiguous and mine.dtype == np.float64


def test_float32_rounded_quaternions_are_accepted():
    points, normals, tangents = biped()
    normals = np.tile([np.sin(0.2), 0.1, 1.0], (8, 1))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    poses = poses_of(points, normals).astype(np.float32).astype(np.float64)
    engine = Engine(method="pp")
    engine.on_contacts(stance_bytes(poses))
    assert engine.stance.status == Status.ANSWERED
    truth = engine.stance.contact_set  # the normalized frames the node derived
    assert_core_answer(ask(engine, PROBES), (truth.points, truth.normals, truth.tangents),
                       PROBES, "pp")


# ------------------------------------------------------------------ far and non-finite

@pytest.mark.parametrize("offset", [[1e9, 0, 0], [0, -1e9, 0], [0, 0, 1e9], [1e300, 0, 0]])
def test_contacts_at_a_billion_metres_are_stance_invalid(offset):
    engine, stance = good_engine()
    poses = poses_of(*stance)
    poses[:, :3] += offset
    engine.on_contacts(stance_bytes(poses, stamp=2))
    assert engine.stance.status == Status.STANCE_INVALID
    assert "points" in engine.stance.reason
    assert statuses(ask(engine, PROBES[:3])) == {Status.STANCE_INVALID}
    assert_recovers(engine, stance)


@pytest.mark.parametrize("method", METHODS)
def test_coms_at_a_billion_metres_are_out_and_leave_the_model_intact(method):
    engine, stance = good_engine(method)
    model = engine.stance.model
    far = np.array([[1e9, 0.0, 0.9], [0.0, -1e9, 0.9], [-1e9, 1e9, 0.9], [7e8, 3e8, -1e9]])
    result = ask(engine, far)
    assert statuses(result) == {Status.ANSWERED}
    assert not result["equilibrium"].any()
    if method != "lp":
        assert (result["margin"] < -1e8).all()
    assert_core_answer(ask(engine, PROBES), stance, PROBES, method)
    assert engine.stance.model is model


@pytest.mark.parametrize("where, value", [((0, 0), np.nan), ((2, 1), np.inf),
                                          ((5, 2), -np.inf), ((7, 0), np.nan)])
def test_non_finite_contact_position_is_stance_invalid(where, value):
    engine, stance = good_engine()
    poses = poses_of(*stance)
    poses[where] = value
    engine.on_contacts(stance_bytes(poses, stamp=2))
    assert engine.stance.status == Status.STANCE_INVALID
    assert "points" in engine.stance.reason
    assert_recovers(engine, stance)


@pytest.mark.parametrize("method", METHODS)
def test_non_finite_coms_get_status_1_and_the_others_the_core_answer(method):
    engine, stance = good_engine(method)
    coms = PROBES[:10].copy()
    coms[[1, 4, 8], [0, 1, 2]] = [np.nan, np.inf, -np.inf]
    result = ask(engine, coms)
    bad = np.zeros(10, bool)
    bad[[1, 4, 8]] = True
    assert (result["status"][bad] == Status.INVALID_COM).all()
    assert not result["equilibrium"][bad].any() and np.isnan(result["margin"][bad]).all()
    assert_core_answer(result[~bad], stance, coms[~bad], method)
    all_bad = np.full((3, 3), np.nan)
    assert statuses(ask(engine, all_bad)) == {Status.INVALID_COM}
    assert_core_answer(ask(engine, PROBES), stance, PROBES, method)


def test_nan_in_query_orientations_is_ignored():
    engine, stance = good_engine()
    poses = np.hstack([PROBES, np.full((len(PROBES), 4), np.nan)])
    data = cdr.encode_pose_array(cdr.Header(0, 7, "world"), poses)
    cloud = cdr.decode_result_cloud(engine.on_query(data))
    assert_core_answer(cloud.points, stance, PROBES)


# ------------------------------------------------------------------ frames and sizes

def test_query_in_another_frame_is_status_4_and_nothing_computed():
    engine, stance = good_engine()
    checked = engine.stance.model.stats.coms_checked
    for frame in ("odom", "", "world ", "World", "w" * 300):
        result = ask(engine, PROBES[:5], frame=frame)
        assert statuses(result) == {Status.FRAME_MISMATCH}, frame
        assert not result["equilibrium"].any()
    assert engine.stance.model.stats.coms_checked == checked
    assert_core_answer(ask(engine, PROBES), stance, PROBES)


def test_stance_in_another_frame_than_frame_id_is_status_3():
    engine, stance = good_engine()
    engine.on_contacts(stance_bytes(poses_of(*stance), stamp=2, frame="odom"))
    assert engine.stance.status == Status.STANCE_INVALID and "frame" in engine.stance.reason
    # whatever frame the query names: the stance cannot answer
    assert statuses(ask(engine, PROBES[:3], frame="odom")) == {Status.STANCE_INVALID}
    assert statuses(ask(engine, PROBES[:3])) == {Status.STANCE_INVALID}
    assert_recovers(engine, stance)


def test_any_frame_accepted_when_frame_id_is_empty_but_queries_must_match_it():
    engine = Engine(frame_id="")
    stance = biped()
    engine.on_contacts(stance_bytes(poses_of(*stance), frame="odom"))
    assert_core_answer(ask(engine, PROBES, frame="odom"), stance, PROBES)
    assert statuses(ask(engine, PROBES[:3], frame="world")) == {Status.FRAME_MISMATCH}


@pytest.mark.parametrize("limit", [1, 64])
def test_batches_over_max_batch_size_get_status_6_and_nothing_is_computed(limit):
    engine, stance = good_engine(max_batch_size=limit)
    checked = engine.stance.model.stats.coms_checked
    for n in (limit + 1, 3 * limit + 7, 5000):
        coms = np.tile(PROBES[:1], (n, 1))
        result = ask(engine, coms)
        assert statuses(result) == {Status.BATCH_TOO_LARGE}
        assert not result["equilibrium"].any() and np.isnan(result["margin"]).all()
        np.testing.assert_array_equal(result["x"], coms[:, 0])  # CoMs still echoed
    assert engine.stance.model.stats.coms_checked == checked
    assert any("max_batch_size" in message for _, message in engine.logged)
    coms = PROBES[:limit]  # exactly the limit: computed
    assert_core_answer(ask(engine, coms), stance, coms)


def test_no_stance_yet_and_empty_batches():
    engine = Engine()
    assert statuses(ask(engine, PROBES[:4])) == {Status.NO_STANCE}
    assert len(ask(engine, np.zeros((0, 3)))) == 0
    engine, stance = good_engine()
    assert len(ask(engine, np.zeros((0, 3)))) == 0
    assert_core_answer(ask(engine, PROBES), stance, PROBES)


# ------------------------------------------------------------------ friction limits

@pytest.mark.parametrize("friction", [1e-6, 1e-3, 10.0])
@pytest.mark.parametrize("method", METHODS)
def test_friction_at_its_limits_answers_like_the_core(method, friction):
    stance = biped(step_length=0.1)
    engine = Engine(method=method, friction_coefficient=friction)
    engine.on_contacts(stance_bytes(poses_of(*stance)))
    if engine.stance.status != Status.ANSWERED:  # a refusal is allowed, never a wrong answer
        assert engine.stance.status in (Status.STANCE_INVALID, Status.INTERNAL_ERROR)
        assert engine.stance.reason
        return
    result = ask(engine, PROBES)
    if statuses(result) == {Status.INTERNAL_ERROR}:
        return  # numerical trouble reported as such
    assert_core_answer(result, stance, PROBES, method, friction=friction)


# ------------------------------------------------------------------ numerical failures

@pytest.mark.parametrize("error", [EquilibriumError("cdd: numerical inconsistency"),
                                   RuntimeError("HiGHS: iteration limit"),
                                   FloatingPointError("overflow"), MemoryError()])
def test_a_failing_model_build_is_status_5_and_caches_nothing(error, monkeypatch):
    """Whichever way the model is built: the cache's builder (a ContactSet first) or the
    one C call from the stance reader's frame bytes (pp, qf: the builder of
    methods/direct.frames_builder, which the engine asks once per configuration)."""
    import robust_equilibrium_ros.ros.engine as engine_module

    engine, stance = good_engine()
    other = biped(step_length=-0.2)

    def failing(*args, **kwargs):
        raise error
    builder, engine.cache._builder = engine.cache._builder, failing
    monkeypatch.setattr(engine_module, "frames_builder", lambda *args: (failing, ()))
    engine.reconfigure(dataclasses.replace(engine.config))  # the same values, asked again
    engine.on_contacts(stance_bytes(poses_of(*other), stamp=2))
    assert engine.stance.status == Status.INTERNAL_ERROR and engine.stance.reason
    assert statuses(ask(engine, PROBES[:3])) == {Status.INTERNAL_ERROR}
    assert any(level == "error" for level, _ in engine.logged)
    engine.cache._builder = builder
    monkeypatch.undo()
    engine.reconfigure(dataclasses.replace(engine.config))
    assert_recovers(engine, stance)  # the good stance's model: from the cache
    assert engine.cache.stats.hits >= 1
    assert_recovers(engine, other, stamp=100)  # built now: the failure cached nothing


@pytest.mark.parametrize("error", [EquilibriumError("LP: unknown status"),
                                   ZeroDivisionError(), ValueError("coms")])
def test_a_failing_check_is_status_5_never_a_verdict(error, monkeypatch):
    """On both paths: the core's model.check (general path) and the C kernel's one-call
    answer of polygon models (engine._answer_on_polygon)."""
    import robust_equilibrium_ros.ros.engine as engine_module

    engine, stance = good_engine()
    model = engine.stance.model
    check = model.check
    region = engine.stance.region

    def failing(*args):
        raise error
    model.check = failing
    engine.stance.region = None          # the general path
    try:
        result = ask(engine, PROBES[:6])
    finally:
        model.check = check
        engine.stance.region = region
    assert statuses(result) == {Status.INTERNAL_ERROR}
    assert not result["equilibrium"].any() and np.isnan(result["margin"]).all()
    if region is not None:               # the one-call path of pp/qf models
        with monkeypatch.context() as patch:
            patch.setattr(engine_module, "answer_query", failing)
            result = ask(engine, PROBES[:6])
        assert statuses(result) == {Status.INTERNAL_ERROR}
        assert not result["equilibrium"].any() and np.isnan(result["margin"]).all()
    assert_core_answer(ask(engine, PROBES), stance, PROBES)


# ------------------------------------------------------------------ bytes

def _big_endian_pose_array(stamp_sec: int, frame: str, poses: np.ndarray) -> bytes:
    name = frame.encode() + b"\x00"
    head = b"\x00\x00\x00\x00" + struct.pack(">iII", stamp_sec, 0, len(name)) + name
    head += bytes(-(len(head) - 4) % 4) + struct.pack(">I", len(poses))
    head += bytes(-(len(head) - 4) % 8)
    return head + np.asarray(poses, ">f8").tobytes()


def test_every_truncation_of_a_contacts_message_keeps_the_previous_stance():
    engine, stance = good_engine()
    model = engine.stance.model
    data = stance_bytes(poses_of(*biped(step_length=-0.1)), stamp=5)
    for cut in range(len(data)):
        assert engine.on_contacts(data[:cut]) is None, cut
        assert engine.stance.model is model
    assert engine.counters.undecodable_contacts == len(data)
    assert any(level == "error" and "undecodable" in message
               for level, message in engine.logged)
    assert_core_answer(ask(engine, PROBES), stance, PROBES)


def test_every_truncation_of_a_query_is_counted_and_the_next_query_answered():
    engine, stance = good_engine()
    data = query_bytes(PROBES[:5])
    answered = 0
    for cut in range(len(data)):
        result = engine.on_query(data[:cut])
        if result is not None:  # a prefix that is itself a valid, shorter message
            answered += 1
            cdr.decode_result_cloud(result)
    assert answered == 0
    assert engine.counters.undecodable_queries == len(data)
    assert_core_answer(ask(engine, PROBES), stance, PROBES)


GARBAGE = [b"", b"\x00", b"\x00\x01\x00\x00", b"\xff" * 64, b"\x00\x01\x00\x00" + b"\xff" * 60,
           b"\x00\x03\x00\x00" + bytes(40),  # XCDR2 encapsulation: refused, not misread
           b"\x00\x01\x00\x00" + struct.pack("<iII", 1, 0, 6) + b"world\x00" + b"\x00" * 2
           + struct.pack("<I", 0xFFFFFFFF),  # pose count beyond the message
           b"\x00\x01\x00\x00" + struct.pack("<iII", 1, 0, 0xFFFFFFF0) + b"x" * 32,
           b"\x00\x01\x00\x00" + struct.pack("<iII", 1, 0, 3) + b"\xc3\x28\x00" + bytes(9)]


@pytest.mark.parametrize("index", range(len(GARBAGE)))
def test_garbage_bytes_on_both_topics(index):
    engine, stance = good_engine()
    model = engine.stance.model
    assert engine.on_contacts(GARBAGE[index]) is None
    assert engine.on_query(GARBAGE[index]) is None
    assert engine.stance.model is model
    assert engine.counters.undecodable_contacts == engine.counters.undecodable_queries == 1
    assert_core_answer(ask(engine, PROBES), stance, PROBES)


def test_big_endian_messages_are_answered_like_little_endian_ones():
    stance = biped(step_length=0.1)
    engine = Engine()
    engine.on_contacts(_big_endian_pose_array(1, "world", poses_of(*stance)))
    assert engine.stance.status == Status.ANSWERED
    poses = np.hstack([PROBES, np.tile([0, 0, 0, 1.0], (len(PROBES), 1))])
    cloud = cdr.decode_result_cloud(engine.on_query(_big_endian_pose_array(3, "world", poses)))
    assert cloud.header == cdr.Header(3, 0, "world")
    assert_core_answer(cloud.points, stance, PROBES)


def test_a_valid_message_with_trailing_bytes_is_still_answered():
    engine, stance = good_engine()
    result = engine.on_query(query_bytes(PROBES) + b"\x00" * 13)
    assert_core_answer(cdr.decode_result_cloud(result).points, stance, PROBES)


# ================================================================== through real DDS

@pytest.fixture(scope="module")
def node(ros):
    return in_process_node(ros, max_batch_size=50)


@pytest.fixture(scope="module")
def client(ros, node):
    client = ros.client("hardening_client")
    client.wait_for_server()
    client.raw_queries = entity(client.create_publisher, PoseArray, "/robust_equilibrium/query",
                                                 stream_qos(100))
    client.raw_contacts = entity(client.create_publisher, PoseArray, "/robust_equilibrium/contacts",
                                                  latched_qos())
    return client


def publish_good(client, stance):
    header = client.publish_stance(*stance)
    client.wait_polygon(header)
    return header


def test_dds_garbage_on_both_topics_the_node_keeps_serving(ros, node, client):
    stance = biped(step_length=0.1)
    publish_good(client, stance)
    model = node.engine.stance.model
    wait_until(lambda: client.raw_contacts.get_subscription_count() > 0
               and client.raw_queries.get_subscription_count() > 0)
    counters = node.engine.counters
    contacts0, queries0 = counters.undecodable_contacts, counters.undecodable_queries
    rng = np.random.default_rng(5)
    good = query_bytes(PROBES, frame="world")
    sent = 0
    for data in GARBAGE[1:] + [bytes(rng.integers(0, 256, int(rng.integers(1, 300)),
                                                 dtype=np.uint8)) for _ in range(20)]:
        if _decodes(data):
            continue
        client.raw_contacts.publish(data)
        client.raw_queries.publish(data)
        sent += 1
    for cut in range(0, len(good), 7):
        client.raw_queries.publish(good[:cut])
        sent += 1
    wait_until(lambda: counters.undecodable_queries - queries0 == sent)
    wait_until(lambda: counters.undecodable_contacts - contacts0 >= 1)
    assert node.engine.stance.model is model  # garbage never replaced the stance
    assert ros._thread.is_alive()
    assert_core_answer(client.query(PROBES).points, stance, PROBES)


def _decodes(data: bytes) -> bool:
    try:
        cdr.decode_pose_array(data)
        return True
    except cdr.CdrError:
        return False


def test_dds_bad_stances_get_their_status_and_a_good_one_recovers(node, client):
    stance = biped(step_length=0.05)
    cases = [np.zeros((0, 7)), poses_of(*stance) + [[1e9, 0, 0, 0, 0, 0, 0]],
             np.where(np.arange(7) == 3, np.nan, poses_of(*stance))]
    zero_q = poses_of(*stance)
    zero_q[2, 3:] = 0.0
    cases.append(zero_q)
    for poses in cases:
        header = client.publish_stance_poses(poses)
        # the node may hold no stance yet when this test runs first (alone)
        wait_until(lambda h=header: node.engine.stance is not None
                   and node.engine.stance.header.stamp_ns == h.stamp_ns)
        assert node.engine.stance.status == Status.STANCE_INVALID
        assert statuses(client.query(PROBES[:4]).points) == {Status.STANCE_INVALID}
    publish_good(client, stance)
    assert_core_answer(client.query(PROBES).points, stance, PROBES)


def test_dds_query_statuses_in_one_stream(node, client):
    stance = biped(step_length=-0.05)
    header = publish_good(client, stance)
    coms = PROBES[:8].copy()
    coms[3] = [np.nan, 0.0, 0.9]
    other = client.stamp()
    other = cdr.Header(other.sec, other.nanosec, "odom")
    headers = [client.send_query(coms), client.send_query(np.zeros((51, 3))),
               client.send_query(PROBES[:2], other), client.send_query(np.zeros((0, 3)))]
    first, big, mismatch, empty = (client.wait_result(h).points for h in headers)
    assert first["status"].tolist() == [0, 0, 0, Status.INVALID_COM, 0, 0, 0, 0]
    keep = np.arange(8) != 3
    assert_core_answer(first[keep], stance, coms[keep])
    assert statuses(big) == {Status.BATCH_TOO_LARGE} and len(big) == 51
    assert statuses(mismatch) == {Status.FRAME_MISMATCH}
    assert len(empty) == 0
    assert node.engine.stance.header.stamp_ns == header.stamp_ns


def test_dds_errors_are_logged_rate_limited(node, client, monkeypatch):
    """200 undecodable queries in a burst: each counted, the log line printed at most
    once per LOG_INTERVAL (1 s) plus the first."""
    printed = []

    class Logger:
        def info(self, message):
            printed.append(("info", message))

        def warning(self, message):
            printed.append(("warn", message))

        def error(self, message):
            printed.append(("error", message))
    monkeypatch.setattr(node, "get_logger", lambda: Logger())
    monkeypatch.setattr(node, "_last_logged", {})  # earlier tests' lines do not count
    queries0 = node.engine.counters.undecodable_queries
    started = time.monotonic()
    for _ in range(200):
        client.raw_queries.publish(b"\x00\x01\x00\x00\x01")
    wait_until(lambda: node.engine.counters.undecodable_queries - queries0 == 200)
    elapsed = time.monotonic() - started
    undecodable = [m for level, m in printed if level == "error" and "undecodable" in m]
    assert 1 <= len(undecodable) <= elapsed / 1.0 + 1


def test_the_log_rate_limiter_forgets_old_lines(node, monkeypatch):
    """Log lines carry stance stamps, so a node that runs for days meets ever new lines:
    the rate limiter's memory stays bounded (lines older than LOG_INTERVAL are dropped)."""
    import types

    from robust_equilibrium_ros.ros import node as node_module

    clock = iter(np.arange(0.0, 1e5, 0.5))     # a new stance every 0.5 s
    # the node module's clock only (the executor thread keeps the real one)
    monkeypatch.setattr(node_module, "time", types.SimpleNamespace(
        monotonic=lambda: float(next(clock))))
    monkeypatch.setattr(node, "get_logger", lambda: type("Quiet", (), {
        "info": lambda *_: None, "warning": lambda *_: None, "error": lambda *_: None})())
    monkeypatch.setattr(node, "_last_logged", {})
    for index in range(5000):
        node._log("info", f"stance {index}.000000000: 8 contacts, ipr model built")
    assert len(node._last_logged) <= 256
