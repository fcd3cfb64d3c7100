"""The node's one-call answer on polygon models gives the very bytes of the general path.

Specs:
- for pp (traced), qf and certified models, on bounded, empty and whole-plane regions,
  with NaN CoMs, big-endian queries, empty queries and large batches, the result that the
  C writer writes in one call equals, byte for byte, the one the general path encodes
  from the core's ``model.check`` (cdr.encode_result_cloud);
- the engine takes the one-call path for those models and counts what it answered;
- an empty PoseArray is no check on either path (an all-NaN one is one check on both);
- with report_force_margin on, the engine still answers those models in one C call and
  sends the general path's very bytes (56-byte points, force_margin = model.force_margin,
  NaN where status is not 0), on emax 0 and > 0, empty and unbounded regions, NaN CoMs,
  big-endian queries and static trajectories, counting the same checks;
- the writer refuses a force-margin array of the wrong length, dtype, shape or layout
  (ValueError naming force_margins) and writes NaN for an invalid CoM whatever it holds;
- the raw C writer (ros/_result_writer.c) refuses poses that do not fit in the message
  and bad arguments;
- the layout the writer exports is the one cdr.py decodes (field offsets, point step) and
  its invalid-CoM status is the engine's.
"""
from __future__ import annotations

import struct

import numpy as np
import pytest

from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.polygon import BOUNDARY_TOLERANCE
from robust_equilibrium_ros.ros import _result_writer, cdr
from robust_equilibrium_ros.ros.conversions import contact_poses
from robust_equilibrium_ros.ros.engine import EquilibriumEngine
from robust_equilibrium_ros.ros.params import NodeConfig
from robust_equilibrium_ros.ros.result_writer import answer_coms

from stances import facing_walls, sloped_stances_that_cannot_hold_gravity


def general_path(model, data: bytes, stamp=(3, 4)) -> bytes:
    """What the engine's general path sends: decode, check valid CoMs, encode."""
    view = cdr.decode_pose_array(data)
    coms = view.positions
    valid = np.isfinite(coms).all(axis=1)
    equilibrium, margin = np.zeros(len(coms), dtype=bool), np.full(len(coms), np.nan)
    status = np.where(valid, 0, 1).astype(np.uint8)
    if valid.any():
        result = model.check(coms[valid])
        equilibrium[valid], margin[valid] = result.equilibrium, result.margin
    return cdr.encode_result_cloud(view.header_bytes, coms, equilibrium, margin, status, stamp)


def one_call(model, data: bytes, stamp=(3, 4)) -> bytes:
    layout = cdr.locate_poses(data)
    result, _ = _result_writer.answer_query(
        data, layout.offset, layout.count, layout.big_endian, layout.header_bytes,
        cdr.RESULT_FIELDS_BYTES, *model.support_polygon().distance_tables(),
        BOUNDARY_TOLERANCE, *stamp)
    return result


def big_endian_query(coms: np.ndarray) -> bytes:
    """A PoseArray serialized big endian (CDR_BE), as some DDS writers send."""
    name = b"world\x00"
    head = b"\x00\x00\x00\x00" + struct.pack(">iII", 5, 6, len(name)) + name
    body = head + bytes((-(len(head) - 4)) % 4) + struct.pack(">I", len(coms))
    body += bytes((-(len(body) - 4)) % 8)
    poses = np.hstack([coms, np.tile([0.0, 0.0, 0.0, 1.0], (len(coms), 1))])
    return body + poses.astype(">f8").tobytes()


def models():
    points, normals, tangents = biped_stance()
    biped = ContactSet(points, normals, 0.4, tangents=tangents)
    yield "pp", build_model(biped, "pp", 8)
    yield "pp robust", build_model(biped, "pp", 8, 5.0)
    yield "qf", build_model(biped, "qf")
    yield "certified", build_model(biped, "pp", 8, linearization="certified")
    yield "empty", build_model(sloped_stances_that_cannot_hold_gravity()["one_wall"]
                               .contact_set(), "pp", 8)
    yield "unbounded", build_model(facing_walls(1.0).contact_set(), "pp", 8)


@pytest.mark.parametrize("name, model", list(models()), ids=[n for n, _ in models()])
def test_one_call_answer_equals_the_general_path(name, model):
    rng = np.random.default_rng(len(name))
    for count in (0, 1, 7, 100, 3000):
        coms = np.column_stack([rng.uniform(-0.5, 0.5, (count, 2)), np.full(count, 0.9)])
        if count >= 7:
            coms[3] = [np.nan, 0.0, 0.9]
            coms[5] = [0.0, np.inf, 0.9]
            coms[6] = [0.1, 0.0, -np.inf]
        data = cdr.encode_pose_array(cdr.Header(1, 2, "world"), coms)
        assert one_call(model, data) == general_path(model, data)
        big = big_endian_query(coms)
        assert one_call(model, big) == general_path(model, big)


@pytest.mark.parametrize("name, model", list(models())[:3], ids=[n for n, _ in models()][:3])
def test_the_writer_reads_a_querys_com_array_like_the_message(name, model):
    """The writer reads CoMs at any stride: a Query's (n, 3) array gives the bytes it
    writes from the PoseArray's poses."""
    rng = np.random.default_rng(11)
    coms = np.column_stack([rng.uniform(-0.5, 0.5, (50, 2)), np.full(50, 0.9)])
    coms[4] = [np.nan, 0.0, 0.9]
    data = cdr.encode_pose_array(cdr.Header(1, 2, "world"), coms)
    head = cdr.locate_poses(data).header_bytes
    tables = model.support_polygon().distance_tables()
    from_array, invalid = answer_coms(coms, head, cdr.RESULT_FIELDS_BYTES, tables,
                                      BOUNDARY_TOLERANCE, (3, 4))
    assert invalid == 1 and from_array == one_call(model, data) == general_path(model, data)
    with pytest.raises(ValueError):          # CoMs closer than 24 bytes: not three float64
        _result_writer.answer_query(coms, 0, 50, False, head, cdr.RESULT_FIELDS_BYTES,
                                    *tables, BOUNDARY_TOLERANCE, 3, 4, 16)
    with pytest.raises(ValueError):          # the last CoM beyond the array
        _result_writer.answer_query(coms, 24, 50, False, head, cdr.RESULT_FIELDS_BYTES,
                                    *tables, BOUNDARY_TOLERANCE, 3, 4, 24)


def pp_engine_counting_one_calls(monkeypatch) -> tuple[EquilibriumEngine, list]:
    """A pp engine on the biped stance (stamp (9, 8), frame "world") and the list that
    gets one entry per answer of the C writer (the one-call path: answer_query, or the
    QueryAnswerer that on_query calls first, when it answers)."""
    import robust_equilibrium_ros.ros.engine as engine_module

    points, normals, tangents = biped_stance()
    engine = EquilibriumEngine(NodeConfig(method="pp"))
    engine.on_contacts(cdr.encode_pose_array(cdr.Header(9, 8, "world"),
                                             contact_poses(points, normals, tangents)))
    calls = []
    real = _result_writer.answer_query
    monkeypatch.setattr(_result_writer, "answer_query", lambda *a: calls.append(1) or real(*a))
    make = engine_module.query_answerer

    def counting_answerer(*arguments):
        answerer = make(*arguments)

        def answer(data):
            answered = answerer(data)
            if answered is not None:
                calls.append(1)
            return answered
        return answer
    monkeypatch.setattr(engine_module, "query_answerer", counting_answerer)
    return engine, calls


def test_static_trajectories_take_the_one_call_path_and_moving_ones_do_not(monkeypatch):
    engine, calls = pp_engine_counting_one_calls(monkeypatch)
    coms = np.array([[0.0, 0.0, 0.9], [np.nan, 0.0, 0.9], [2.0, 0.0, 0.9], [0.05, 0.0, 0.8]])
    as_poses = general_path(engine.stance.model, cdr.encode_pose_array(
        cdr.Header(1, 2, "world"), coms), (9, 8))
    checks = engine.stance.model.stats.checks
    for accelerations in (None, np.zeros((4, 3))):
        data = cdr.encode_multidof_trajectory(cdr.Header(1, 2, "world"), coms, accelerations)
        assert engine.on_trajectory(data) == as_poses      # the query's very bytes
    assert len(calls) == 2 and engine.stance.model.stats.checks == checks + 2
    assert engine.counters.statuses[0] == 6 and engine.counters.statuses[1] == 2
    moving = np.zeros((4, 3))
    moving[0] = [0.5, 0.0, 0.0]
    data = cdr.encode_multidof_trajectory(cdr.Header(1, 2, "world"), coms, moving)
    points_out = cdr.decode_result_cloud(engine.on_trajectory(data)).points
    assert len(calls) == 2                                 # the general path
    expected = engine.stance.model.check(coms[[0, 2, 3]], accelerations=moving[[0, 2, 3]])
    np.testing.assert_array_equal(points_out["margin"][[0, 2, 3]], expected.margin)


def test_the_engine_answers_polygon_models_in_one_call(monkeypatch):
    engine, calls = pp_engine_counting_one_calls(monkeypatch)
    coms = np.array([[0.0, 0.0, 0.9], [np.nan, 0.0, 0.9], [2.0, 0.0, 0.9]])
    data = cdr.encode_pose_array(cdr.Header(1, 2, "world"), coms)
    result = engine.on_query(data)
    assert calls == [1]
    assert result == general_path(engine.stance.model, data, (9, 8))
    assert engine.counters.statuses[0] == 2 and engine.counters.statuses[1] == 1
    assert engine.counters.queries == 1 and engine.counters.points == 3
    np.testing.assert_array_equal(engine.last_answer.answer.status, [0, 1, 0])
    # another frame is not for the one-call path: status 4 from the general path
    other = engine.on_query(cdr.encode_pose_array(cdr.Header(1, 2, "map"), coms))
    assert calls == [1]
    assert set(cdr.decode_result_cloud(other).points["status"]) == {4}


@pytest.mark.parametrize("report_force_margin", [False, True])
def test_both_paths_count_no_check_for_an_empty_pose_array(report_force_margin, monkeypatch):
    """A PoseArray with no pose is no check (model.stats.checks and coms_checked stay),
    on the one-call path as on the general path, with or without force margins; a
    PoseArray whose poses are all NaN is one check of 0 CoMs on both (model.check counts
    a static batch, as it always did). Both paths send the same bytes and count one
    query. Expected counts from the rule, not from either path."""
    points, normals, tangents = biped_stance()
    answers = {}
    for general in (False, True):
        engine = EquilibriumEngine(NodeConfig(method="pp",
                                              report_force_margin=report_force_margin))
        engine.on_contacts(cdr.encode_pose_array(cdr.Header(9, 8, "world"),
                                                 contact_poses(points, normals, tangents)))
        if general:
            monkeypatch.setattr(engine, "_one_call_applies", lambda *a: False)
        stats = engine.stance.model.stats
        checks, coms_checked = stats.checks, stats.coms_checked
        empty = engine.on_query(cdr.encode_pose_array(cdr.Header(1, 2, "world"),
                                                       np.zeros((0, 3))))
        assert (stats.checks, stats.coms_checked) == (checks, coms_checked), general
        assert engine.counters.queries == 1 and engine.counters.points == 0
        assert len(cdr.decode_result_cloud(empty).points) == 0
        nan = engine.on_query(cdr.encode_pose_array(cdr.Header(1, 2, "world"),
                                                     np.full((2, 3), np.nan)))
        assert (stats.checks, stats.coms_checked) == (checks + 1, coms_checked), general
        assert engine.counters.statuses[1] == 2
        answers[general] = (empty, nan)
    assert answers[False] == answers[True]


def test_the_raw_writer_refuses_poses_outside_the_message():
    model = build_model(ContactSet(*biped_stance()[:2]), "pp", 8)
    data = cdr.encode_pose_array(cdr.Header(1, 2, "world"), np.zeros((4, 3)))
    layout = cdr.locate_poses(data)
    tables = model.support_polygon().distance_tables()
    args = [data, layout.offset, layout.count, False, layout.header_bytes,
            cdr.RESULT_FIELDS_BYTES, *tables, BOUNDARY_TOLERANCE, 0, 0]
    for index, bad in ((1, len(data)), (1, -1), (2, 5), (2, -1), (2, 1 << 60),
                       (4, b""), (5, b"abc"), (9, 7), (10, float("nan")), (10, -1.0),
                       (6, np.zeros((3, 2))), (7, np.zeros((3, 6)))):
        broken = list(args)
        broken[index] = bad
        with pytest.raises((ValueError, OverflowError)):
            _result_writer.answer_query(*broken)
    with pytest.raises(TypeError):
        _result_writer.answer_query("not bytes", *args[1:])
    assert _result_writer.answer_query(*args)[1] == 0


def test_the_writer_layout_is_the_one_the_codec_and_the_engine_use():
    from robust_equilibrium_ros.ros.engine import Status

    assert _result_writer.STATUS_INVALID_COM == Status.INVALID_COM
    assert cdr.RESULT_DTYPE.itemsize == _result_writer.POINT_STEP == 48
    for name, offset in _result_writer.FIELD_OFFSETS.items():
        assert cdr.RESULT_DTYPE.fields[name][1] == offset
    # a written point read back by name through the codec's dtype
    model = build_model(ContactSet(*biped_stance()[:2]), "pp", 8)
    coms = np.array([[0.0, 0.0, 0.9], [np.nan, 0.0, 0.9]])
    points = cdr.decode_result_cloud(one_call(model, cdr.encode_pose_array(
        cdr.Header(1, 2, "world"), coms), (7, 9))).points
    assert list(points["status"]) == [0, Status.INVALID_COM]
    assert list(points["stance_sec"]) == [7, 7] and list(points["stance_nanosec"]) == [9, 9]
    assert points["equilibrium"][0] == 1 and np.isnan(points["margin"][1])
    np.testing.assert_array_equal(points["x"][:1], [0.0])


# ------------------------------------------------------------ report_force_margin
def force_margin_engines():
    """(name, engine) with report_force_margin on, each on its stance (stamp (9, 8),
    frame "world"): pp at emax 0 and 5 N, qf, certified, an empty and an unbounded
    region."""
    walls = facing_walls(1.0)
    wall = sloped_stances_that_cannot_hold_gravity()["one_wall"]
    biped = biped_stance()
    for name, settings, (points, normals, tangents) in (
            ("pp", {"method": "pp"}, biped),
            ("pp robust", {"method": "pp", "force_error_bound": 5.0}, biped),
            ("qf", {"method": "qf"}, biped),
            ("certified", {"method": "pp", "cone_linearization": "certified"}, biped),
            ("empty", {"method": "pp", "friction_coefficient": 0.9},
             (wall.points, wall.normals, wall.tangents)),
            ("unbounded", {"method": "pp", "friction_coefficient": 1.0},
             (walls.points, walls.normals, walls.tangents))):
        engine = EquilibriumEngine(NodeConfig(report_force_margin=True, **settings))
        engine.on_contacts(cdr.encode_pose_array(cdr.Header(9, 8, "world"),
                                                 contact_poses(points, normals, tangents)))
        assert engine.stance is not None and engine.stance.region is not None, name
        yield name, engine


def force_margin_reference(model, data: bytes, stamp=(9, 8)) -> bytes:
    """The general path's bytes with the field, from the core alone: model.check and
    model.force_margin on the valid CoMs, NaN elsewhere (cdr.encode_result_cloud)."""
    view = cdr.decode_pose_array(data)
    coms = view.positions
    valid = np.isfinite(coms).all(axis=1)
    equilibrium, margin = np.zeros(len(coms), dtype=bool), np.full(len(coms), np.nan)
    force_margin = np.full(len(coms), np.nan)
    if valid.any():
        result = model.check(coms[valid])
        equilibrium[valid], margin[valid] = result.equilibrium, result.margin
        force_margin[valid] = model.force_margin(coms[valid])
    return cdr.encode_result_cloud(view.header_bytes, coms, equilibrium, margin,
                                   np.where(valid, 0, 1).astype(np.uint8), stamp,
                                   force_margin)


@pytest.mark.parametrize("name, engine", list(force_margin_engines()),
                         ids=[n for n, _ in force_margin_engines()])
def test_force_margins_in_one_call_give_the_general_paths_bytes(name, engine, monkeypatch):
    """report_force_margin on: the one-call path (its margins from one batch call of
    model.force_margin, written by the C writer) sends the general path's very bytes,
    for PoseArrays (little and big endian) and static trajectories, NaN CoMs included."""
    calls = []
    real = _result_writer.answer_query
    monkeypatch.setattr(_result_writer, "answer_query", lambda *a: calls.append(1) or real(*a))
    rng = np.random.default_rng(len(name) + 19)
    for count in (0, 1, 7, 100):
        coms = np.column_stack([rng.uniform(-0.5, 0.5, (count, 2)), np.full(count, 0.9)])
        if count >= 7:
            coms[3] = [np.nan, 0.0, 0.9]
            coms[5] = [0.0, np.inf, 0.9]
        messages = [cdr.encode_pose_array(cdr.Header(1, 2, "world"), coms),
                    big_endian_query(coms)]
        for data in messages:
            before, checks = len(calls), engine.stance.model.stats.checks
            fast = engine.on_query(data)
            counted = engine.stance.model.stats.checks - checks
            # the one-call path (an empty PoseArray: the general path, which counts no check)
            assert len(calls) == before + (count > 0)
            with monkeypatch.context() as general:
                general.setattr(engine, "_one_call_applies", lambda *a: False)
                slow = engine.on_query(data)
            assert len(calls) == before + (count > 0)           # the general path
            # both paths count the same checks
            assert engine.stance.model.stats.checks - checks == 2 * counted
            assert fast == slow == force_margin_reference(engine.stance.model, data)
        trajectory = cdr.encode_multidof_trajectory(cdr.Header(1, 2, "world"), coms,
                                                    np.zeros((count, 3)))
        fast = engine.on_trajectory(trajectory)
        with monkeypatch.context() as general:
            general.setattr(engine, "_one_call_applies", lambda *a: False)
            assert fast == engine.on_trajectory(trajectory)
    points = cdr.decode_result_cloud(fast).points
    assert np.isnan(points["force_margin"][[3, 5]]).all()
    if name == "empty":     # nothing balances: every valid point's margin is negative
        assert (points["force_margin"][points["status"] == 0] < 0).all()
    np.testing.assert_array_equal(engine.last_answer.answer.force_margin,
                                  points["force_margin"])


def test_the_writer_refuses_force_margins_of_the_wrong_length_or_type():
    """Nothing in C trusts its input: the margins must be (count,) C-contiguous float64."""
    model = build_model(ContactSet(*biped_stance()[:2]), "pp", 8)
    coms = np.array([[0.0, 0.0, 0.9], [np.nan, 0.0, 0.9], [0.1, 0.0, 0.9]])
    data = cdr.encode_pose_array(cdr.Header(1, 2, "world"), coms)
    layout = cdr.locate_poses(data)
    args = [data, layout.offset, layout.count, False, layout.header_bytes,
            cdr.RESULT_FIELDS_BYTES_WITH_FORCE_MARGIN,
            *model.support_polygon().distance_tables(), BOUNDARY_TOLERANCE, 9, 8, 56]
    for bad in (np.zeros(2), np.zeros(4), np.zeros((3, 1)), np.zeros(3, dtype=np.float32),
                np.zeros(3, dtype=np.int64), np.zeros(6)[::2], b"\x00" * 24, [0.0, 0.0, 0.0]):
        with pytest.raises((ValueError, TypeError)) as error:
            _result_writer.answer_query(*args, bad)
        if isinstance(error.value, ValueError):
            assert "force_margins" in str(error.value)
    margins = np.array([1.5, 2.0, -0.25])
    result, invalid = _result_writer.answer_query(*args, margins)
    points = cdr.decode_result_cloud(result).points
    assert invalid == 1 and _result_writer.POINT_STEP_WITH_FORCE_MARGIN == 56
    assert cdr.RESULT_DTYPE_WITH_FORCE_MARGIN.fields["force_margin"][1] == 48
    # status 1 gets NaN whatever the array says; the others their value
    np.testing.assert_array_equal(points["force_margin"], [1.5, np.nan, -0.25])
