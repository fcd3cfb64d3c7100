"""The node's engine without DDS: bytes in, bytes out, against the core.

Statuses before and after a stance, a refused qf stance, what the log says, the
report_force_margin field and the force arrows. The fuzz of both callbacks (mutated and
random bytes, the engine answering like the core afterwards) is test_ros_fuzz.py's.
"""
import dataclasses

import numpy as np
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import PointCloud2

from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.ros import cdr
from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.ros.conversions import contact_poses
from robust_equilibrium_ros.ros.engine import EquilibriumEngine, Status
from robust_equilibrium_ros.ros.params import NodeConfig

from ros_fixtures import DEFAULT_METHOD
from ros_fixtures import recording_engine as engine

COMS = np.column_stack([np.linspace(-0.3, 0.3, 13), np.linspace(-0.2, 0.2, 13), np.ones(13)])


def stance_bytes(stamp: int = 1, **kwargs) -> bytes:
    points, normals, tangents = biped_stance(**kwargs)
    return cdr.encode_pose_array(cdr.Header(stamp, 0, "world"),
                                 contact_poses(points, normals, tangents))


def query_bytes(coms=COMS, stamp: int = 7, frame: str = "world") -> bytes:
    return cdr.encode_pose_array(cdr.Header(0, stamp, frame), coms)


def answer(e: EquilibriumEngine, data: bytes) -> cdr.ResultCloud:
    result = e.on_query(data)
    assert result is not None
    cloud = deserialize_message(result, PointCloud2)  # valid for rclpy too
    assert cloud.width == cdr.decode_result_cloud(result).points.shape[0]
    return cdr.decode_result_cloud(result)


def test_statuses_before_and_after_a_stance():
    e = engine(max_batch_size=20)
    assert (answer(e, query_bytes()).points["status"] == Status.NO_STANCE).all()
    e.on_contacts(stance_bytes())
    assert (answer(e, query_bytes()).points["status"] == Status.ANSWERED).all()
    assert (answer(e, query_bytes(frame="map")).points["status"] == Status.FRAME_MISMATCH).all()
    big = answer(e, query_bytes(np.zeros((21, 3))))
    assert (big.points["status"] == Status.BATCH_TOO_LARGE).all()
    assert e.counters.statuses[Status.BATCH_TOO_LARGE] == 21
    assert e.counters.statuses[Status.INTERNAL_ERROR] == 0


def test_qf_on_a_tilted_stance_is_refused_with_status_3():
    e = engine()
    e.reconfigure(NodeConfig(method="qf"))
    points, normals, _ = biped_stance()
    tilt = np.array([np.sin(0.6), 0.0, np.cos(0.6)])  # 34 deg > atan(0.3)
    e.on_contacts(cdr.encode_pose_array(cdr.Header(1, 0, "world"),
                                        contact_poses(points, np.tile(tilt, (8, 1)))))
    assert e.stance.status == Status.STANCE_INVALID and e.stance.reason
    assert (answer(e, query_bytes()).points["status"] == Status.STANCE_INVALID).all()


def test_a_repeated_stance_is_logged_at_debug_level_and_a_new_one_at_info():
    """What `ros2 topic pub -r 1` does (the same message again and again) logs nothing
    above debug; a new stance logs one info line; the same contacts under a new stamp are
    a new stance (results name it) on the cached model, at debug level."""
    logged = []
    engine = EquilibriumEngine(NodeConfig(method=DEFAULT_METHOD),
                               lambda level, message: logged.append((level, message)))
    first = stance_bytes(stamp=5, step_length=0.1)
    assert engine.on_contacts(first, "live", now=10.0) is not None
    assert [level for level, _ in logged] == ["info"] and "5.000000000" in logged[0][1]
    for repeat in range(5):
        assert engine.on_contacts(first, "live", now=11.0 + repeat) is None
    assert [level for level, _ in logged[1:]] == ["debug"] * 5
    assert engine.counters.repeated_contacts == 5 and engine.counters.stances == 1
    del logged[:]
    assert engine.on_contacts(stance_bytes(stamp=6, step_length=0.1), "live",
                              now=20.0) is not None
    assert [level for level, _ in logged] == ["debug"] and engine.stance.stamp == (6, 0)
    assert "reused" in logged[0][1]
    result = cdr.decode_result_cloud(engine.on_query(query_bytes())).points
    assert set(result["stance_sec"].tolist()) == {6}
    del logged[:]
    assert engine.on_contacts(stance_bytes(stamp=7, step_length=0.2), "live",
                              now=21.0) is not None
    assert logged == [("info", f"stance 7.000000000: 8 contacts, {DEFAULT_METHOD} model "
                       "built")]


def test_stances_at_100_hz_log_one_info_line_a_second_and_each_stance_once():
    """A controller stepping at 100 Hz: every stance logged once, naming its stamp, at
    info level at most once per second (the first one at once), the others at debug
    level, counted in the next info line."""
    logged = []
    engine = EquilibriumEngine(NodeConfig(method=DEFAULT_METHOD),
                               lambda level, message: logged.append((level, message)))
    rng = np.random.default_rng(21)
    lengths = rng.uniform(-0.3, 0.3, 250)
    for index, length in enumerate(lengths):
        assert engine.on_contacts(stance_bytes(stamp=index + 1, step_length=length), "live",
                                  now=100.0 + 0.01 * index) is not None
    assert len(logged) == 250
    for index, (_, message) in enumerate(logged):
        assert message.startswith(f"stance {index + 1}.000000000: 8 contacts")
    infos = [index for index, (level, _) in enumerate(logged) if level == "info"]
    assert infos == [0, 100, 200]
    assert {level for level, _ in logged} == {"info", "debug"}
    assert logged[100][1].endswith("; 99 more new stances in the last 1.0 s at debug "
                                   "level (99 built, 0 reused)")
    assert logged[0][1] == f"stance 1.000000000: 8 contacts, {DEFAULT_METHOD} model built"
    # a stance alone, 5 s later: its own info line again, with the ones before it counted
    engine.on_contacts(stance_bytes(stamp=999, step_length=0.4), "live", now=110.0)
    assert logged[-1][0] == "info" and "49 more new stances" in logged[-1][1]


def test_report_force_margin_adds_the_field_and_keeps_every_other_byte():
    """report_force_margin: the points gain force_margin [N] at byte 48 (= the core's
    force_margin on that stance, NaN for an invalid CoM); every other field keeps its
    offset and value, so a reader by offset or by name of the old layout still works."""
    coms = np.vstack([COMS, [[np.nan, 0.0, 1.0]]])
    plain, with_margin = engine(), engine(report_force_margin=True)
    for e in (plain, with_margin):
        e.on_contacts(stance_bytes())
    old = answer(plain, query_bytes(coms)).points
    new_bytes = with_margin.on_query(query_bytes(coms))
    cloud = deserialize_message(new_bytes, PointCloud2)     # valid for rclpy too
    assert cloud.point_step == 56
    offsets = {field.name: field.offset for field in cloud.fields}
    assert offsets["force_margin"] == 48
    assert all(offsets[name] == offset for name, offset, _, _ in cdr.RESULT_FIELDS)
    new = cdr.decode_result_cloud(new_bytes).points
    for name, _, _, _ in cdr.RESULT_FIELDS:
        assert np.array_equal(new[name], old[name], equal_nan=True), name
    points, normals, tangents = biped_stance()
    model = build_model(ContactSet(points, normals, tangents=tangents), DEFAULT_METHOD, 8)
    expected = model.force_margin(COMS)
    assert np.allclose(new["force_margin"][:-1], expected, rtol=0, atol=1e-9)
    assert np.isnan(new["force_margin"][-1]) and new["status"][-1] == Status.INVALID_COM
    clear = np.abs(new["force_margin"][:-1]) > 1e-9       # off the boundary (rounding)
    assert ((new["force_margin"][:-1] >= 0) == new["equilibrium"][:-1].astype(bool))[clear].all()


def test_report_force_margin_before_any_stance_is_nan():
    e = engine(report_force_margin=True)
    points = cdr.decode_result_cloud(e.on_query(query_bytes())).points
    assert np.isnan(points["force_margin"]).all()
    assert (points["status"] == Status.NO_STANCE).all()


def test_force_arrows_follow_the_forces_and_delete_without_them():
    from visualization_msgs.msg import Marker
    from robust_equilibrium_ros.ros import markers
    points = np.array([[0.0, 0.0, 0.0], [0.2, 0.0, 0.0]])
    forces = np.array([[0.0, 0.0, 100.0], [10.0, 0.0, 200.0]])
    arrows = markers.force_markers(points, forces, "world")
    ends = [(a.points[1].x, a.points[1].y, a.points[1].z) for a in arrows]
    np.testing.assert_allclose(ends, points + markers.FORCE_SCALE * forces)
    assert [a.id for a in arrows] == [0, 1]
    assert all(a.action == Marker.DELETE for a in markers.force_markers(points, None, "w"))


MODEL_CHANGES = [("method", "qf"), ("method", "ipr"), ("pp_projection", "cdd"),
                 ("friction_coefficient", 0.5), ("generators_per_contact", 4),
                 ("cone_linearization", "outer"), ("cone_tolerance", 2e-3), ("mass", 60.0),
                 ("force_error_bound", 5.0), ("gravity", 9.0)]


def test_every_model_parameter_is_in_the_cache_key():
    """The engine keys its cache before it builds (the stance reader's frames and the
    parameters): a change of any parameter that changes the answer gets another model
    (every one of them is listed), and the way back the first model, from the cache: the
    key of the frames that conversions.py computes again (reconfigure) is the C
    reader's."""
    from robust_equilibrium_ros.ros.params import MODEL_PARAMETERS
    assert {name for name, _ in MODEL_CHANGES} == MODEL_PARAMETERS - {"frame_id"}
    e = engine()
    e.on_contacts(stance_bytes(step_length=0.1))
    first = e.stance.model
    base = e.config
    for name, value in MODEL_CHANGES:
        misses, hits = e.cache.stats.misses, e.cache.stats.hits
        assert e.reconfigure(dataclasses.replace(base, **{name: value}))
        assert e.stance.model is not first and e.cache.stats.misses == misses + 1, name
        assert e.reconfigure(base)
        assert e.stance.model is first and e.cache.stats.hits == hits + 1, name


def test_the_cache_tells_stances_apart_to_the_last_bit_and_reuses_an_equal_one():
    """Another stamp on the same contacts reuses the model; a contact moved by 1e-12 m,
    or a quaternion of opposite sign (the same frames), are what they are: another
    model, the same model."""
    e = engine()
    points, normals, tangents = biped_stance(step_length=0.1)
    poses = contact_poses(points, normals, tangents)
    e.on_contacts(cdr.encode_pose_array(cdr.Header(1, 0, "world"), poses))
    first = e.stance.model
    e.on_contacts(cdr.encode_pose_array(cdr.Header(2, 0, "world"), poses))
    assert e.stance.model is first and e.cache.stats.hits == 1
    flipped = poses.copy()
    flipped[:, 3:] *= -1.0
    e.on_contacts(cdr.encode_pose_array(cdr.Header(3, 0, "world"), flipped))
    assert e.stance.model is first and e.cache.stats.hits == 2
    moved = poses.copy()
    moved[3, 0] += 1e-12
    e.on_contacts(cdr.encode_pose_array(cdr.Header(4, 0, "world"), moved))
    assert e.stance.model is not first and e.cache.stats.misses == 2


def test_a_stance_at_debug_level_is_not_written_when_debug_lines_go_nowhere():
    """With a log that prints no debug lines (the node at its default level), the stances
    between two info lines are not logged at all, yet counted in the next info line."""
    logged = []
    engine = EquilibriumEngine(NodeConfig(method=DEFAULT_METHOD),
                               lambda level, message: logged.append((level, message)),
                               debug_enabled=lambda: False)
    for index in range(5):
        engine.on_contacts(stance_bytes(stamp=index + 1, step_length=0.05 * index), "live",
                           now=50.0 + 0.3 * index)
    assert [message.split(":")[0] for _, message in logged] == [
        "stance 1.000000000", "stance 5.000000000"]
    assert {level for level, _ in logged} == {"info"}
    assert "3 more new stances in the last 1.2 s" in logged[1][1]
