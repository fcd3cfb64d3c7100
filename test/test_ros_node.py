"""The node in-process (executor on a thread) through real DDS on this machine.

Answers are compared with the core's own ``build_model(...).check`` on the same stance;
nothing here asserts on timing.
"""
import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile

from robust_equilibrium_ros import ContactSet, EquilibriumError, available_methods, build_model
from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.ros import cdr
from robust_equilibrium_ros.ros.conversions import contact_poses
from robust_equilibrium_ros.ros.engine import Status

from ros_fixtures import entity, wait_until
from ros_fixtures import DEFAULT_METHOD, PATIENCE, in_process_node, set_parameters

RNG = np.random.default_rng(4)
COMS = np.column_stack([RNG.uniform(-0.35, 0.45, (60, 2)), np.full(60, 0.9)])


@pytest.fixture(scope="module")
def node(ros):
    return in_process_node(ros, cache_size=8, max_batch_size=500)


@pytest.fixture(scope="module")
def client(ros, node):
    client = ros.client()
    client.wait_for_server()
    return client


def core_answer(points, normals, tangents, coms, method=DEFAULT_METHOD, friction=0.3,
                mass=54.0, generators=8, emax=0.0):
    stance = ContactSet(points, normals, friction, mass, tangents)
    return build_model(stance, method=method, generators=generators, emax=emax).check(coms)


def assert_matches_core(result, stance, coms, method=DEFAULT_METHOD, **kwargs):
    """Verdicts equal a fresh core model's; margins exact for pp/qf, NaN for lp, and for
    ip/ipr conservative (never more room than the exact pp polygon gives), since their
    margin depends on what the model learnt from earlier queries."""
    points = result.points
    assert (points["status"] == Status.ANSWERED).all()
    expected = core_answer(*stance, coms, method=method, **kwargs)
    np.testing.assert_array_equal(points["equilibrium"].astype(bool), expected.equilibrium)
    if method in ("ip", "ipr"):
        exact = core_answer(*stance, coms, method="pp", **kwargs).margin
        assert (points["margin"] <= exact + 1e-9).all()
        assert ((points["margin"] >= -1e-9) == expected.equilibrium).all()
    else:
        np.testing.assert_allclose(points["margin"], expected.margin, atol=1e-12)


def publish_biped(client, **kwargs):
    points, normals, tangents = biped_stance(**kwargs)
    header = client.publish_stance(points, normals, tangents)
    client.wait_polygon(header)
    return header, (points, normals, tangents)


def test_1_no_stance_yet_every_point_status_2_header_echoed(client):
    header = client.send_query(COMS[:5])
    result = client.wait_result(header)
    assert result.header == header
    assert (result.points["status"] == Status.NO_STANCE).all()
    assert not result.points["equilibrium"].any()
    np.testing.assert_array_equal(result.points["x"], COMS[:5, 0])
    np.testing.assert_array_equal(result.points["z"], COMS[:5, 2])


def test_answers_equal_the_core(client):
    _, stance = publish_biped(client, step_length=0.1)
    result = client.query(COMS)
    assert_matches_core(result, stance, COMS)
    assert result.points["equilibrium"].any() and not result.points["equilibrium"].all()


@pytest.mark.parametrize("method", [m for m in available_methods() if m != DEFAULT_METHOD])
def test_every_method_is_selectable_and_equals_the_core(client, node, method):
    _, stance = publish_biped(client, step_length=0.05)
    assert all(r.successful for r in set_parameters(client, method=method))
    try:
        coms = COMS[:10] if method == "lp" else COMS
        assert_matches_core(client.query(coms), stance, coms, method)
    finally:
        set_parameters(client, method=DEFAULT_METHOD)


def test_support_polygon_stamped_with_the_stance(client, node):
    points, normals, tangents = biped_stance(step_length=0.2)
    header = client.publish_stance(points, normals, tangents)
    polygon = client.wait_polygon(header)
    assert polygon.header.frame_id == "world"
    vertices = np.array([[p.x, p.y] for p in polygon.polygon.points])
    expected = build_model(ContactSet(points, normals, tangents=tangents),
                           method="pp").support_polygon()
    if DEFAULT_METHOD == "pp":
        np.testing.assert_allclose(vertices, expected.vertices, atol=1e-9)
    else:  # ip/ipr: an inner approximation, conservative: inside the exact polygon
        assert (expected.signed_distance(vertices) >= -1e-7).all()


def test_support_polygon_reaches_a_late_joiner(ros, client):
    header, _ = publish_biped(client, step_length=0.15)
    late = ros.client("late_joiner")
    try:
        polygon = late.wait_polygon(header)  # transient local: no new publication needed
        assert len(polygon.polygon.points) >= 3
    finally:
        ros.remove(late)


def test_results_in_order_one_per_query(client):
    publish_biped(client)
    headers = [client.send_query(COMS[i:i + 3]) for i in range(40)]
    for index, header in enumerate(headers):
        result = client.wait_result(header)
        assert result.header == header
        np.testing.assert_array_equal(result.points["x"], COMS[index:index + 3, 0])
    assert list(client.arrival_order)[-40:] == [h.stamp_ns for h in headers]


def test_invalid_com_only_that_point(client):
    _, stance = publish_biped(client)
    coms = COMS[:6].copy()
    coms[2, 0] = np.nan
    coms[4, 2] = np.inf
    result = client.query(coms)
    status = result.points["status"]
    assert status.tolist() == [0, 0, Status.INVALID_COM, 0, Status.INVALID_COM, 0]
    good = status == 0
    expected = core_answer(*stance, coms[good])
    np.testing.assert_array_equal(result.points["equilibrium"][good].astype(bool),
                                  expected.equilibrium)


def test_empty_query_gets_an_empty_result(client):
    publish_biped(client)
    result = client.query(np.zeros((0, 3)))
    assert len(result.points) == 0


def test_frame_mismatch_status_4(client):
    publish_biped(client)
    header = client.stamp()
    header = type(header)(header.sec, header.nanosec, "odom")
    result = client.wait_result(client.send_query(COMS[:4], header))
    assert result.header.frame_id == "odom"
    assert (result.points["status"] == Status.FRAME_MISMATCH).all()


def test_invalid_stance_status_3_then_recovers(client, node):
    points, normals, tangents = biped_stance()
    poses = contact_poses(points, normals, tangents)
    poses[1, 3:] = 0.0  # a zero quaternion: no contact frame
    client.publish_stance_poses(poses)
    result = wait_for_status(client, Status.STANCE_INVALID)
    assert "quaternion" in node.engine.stance.reason
    publish_biped(client)
    assert (client.query(COMS[:3]).points["status"] == Status.ANSWERED).all()
    assert result is not None


def test_stance_in_the_wrong_frame_is_refused(client, node):
    points, normals, tangents = biped_stance()
    header = client.stamp()
    client.publish_stance_poses(contact_poses(points, normals, tangents),
                                type(header)(header.sec, header.nanosec, "odom"))
    wait_for_status(client, Status.STANCE_INVALID)
    assert "frame" in node.engine.stance.reason
    publish_biped(client)


def test_batch_over_max_batch_size_not_computed(client, node):
    publish_biped(client)
    checked = node.engine.stance.model.stats.coms_checked
    result = client.query(np.zeros((501, 3)))
    assert len(result.points) == 501
    assert (result.points["status"] == Status.BATCH_TOO_LARGE).all()
    assert node.engine.stance.model.stats.coms_checked == checked


def test_numerical_failure_answers_status_5(client, node, monkeypatch):
    publish_biped(client)

    def failing(*args):
        raise EquilibriumError("LP iteration limit")
    monkeypatch.setattr(node.engine.stance.model, "check", failing)
    # pp/qf answer in one C call (the engine's query answerer, then answer_query when
    # that cannot); make both fail as well
    monkeypatch.setattr("robust_equilibrium_ros.ros.engine.query_answerer",
                        lambda *args: failing)
    monkeypatch.setattr("robust_equilibrium_ros.ros.engine.answer_query", failing)
    result = client.query(COMS[:4])
    assert (result.points["status"] == Status.INTERNAL_ERROR).all()
    assert not result.points["equilibrium"].any()


def test_empty_support_region_is_an_empty_polygon(client):
    # one contact on a vertical wall: friction alone cannot carry the weight
    header = client.publish_stance([[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    assert len(client.wait_polygon(header).polygon.points) == 0
    result = client.query(COMS[:5])
    assert (result.points["status"] == Status.ANSWERED).all()
    assert not result.points["equilibrium"].any()


def test_cache_reuses_models_across_stance_switches(client, node):
    stats = node.engine.cache.stats
    first, _ = publish_biped(client, step_length=0.31)
    model_a = node.engine.stance.model
    publish_biped(client, step_length=-0.31)
    hits = stats.hits
    publish_biped(client, step_length=0.31)  # A again, a new stamp
    assert stats.hits == hits + 1
    assert node.engine.stance.model is model_a


def test_parameter_change_accepted_changes_answers_without_mixing(client, node):
    _, stance = publish_biped(client, step_length=0.1)
    before = client.query(COMS)
    model_before = node.engine.stance.model
    try:
        assert all(r.successful for r in set_parameters(client, friction_coefficient=0.05,
                                                        mass=80.0))
        after = client.query(COMS)
        assert_matches_core(after, stance, COMS, friction=0.05, mass=80.0)
        assert node.engine.stance.model is not model_before
    finally:
        set_parameters(client, friction_coefficient=0.3, mass=54.0)
    again = client.query(COMS)
    np.testing.assert_array_equal(again.points["equilibrium"], before.points["equilibrium"])
    assert node.engine.stance.model is model_before  # back from the cache, not rebuilt


@pytest.mark.parametrize("values, words", [
    ({"friction_coefficient": -0.1}, "friction_coefficient"),
    ({"friction_coefficient": 0.0}, "friction_coefficient"),
    ({"method": "magic"}, "method"),
    ({"generators_per_contact": 2}, ""),
    ({"cone_linearization": "sideways"}, "cone_linearization"),
    ({"mass": 0.0}, "mass"),
    ({"qos_depth": 5}, ""),  # read-only
    ({"method": "pp", "gravity": -9.81}, "gravity"),  # all or nothing
])
def test_parameter_change_refused_changes_nothing(client, node, values, words):
    config = node.engine.config
    results = set_parameters(client, atomic=True, **values)
    assert not all(r.successful for r in results)
    assert words in " ".join(r.reason for r in results)
    assert node.engine.config == config
    for name in values:
        assert node.get_parameter(name).value == getattr(config, name)


def test_diagnostics_about_once_a_second(ros, client, node):
    received = []
    subscription = entity(client.create_subscription, DiagnosticArray, "/diagnostics",
                                              received.append, QoSProfile(depth=10))
    try:
        publish_biped(client)
        client.query(COMS)
        wait_until(lambda: any(s.name.startswith("robust_equilibrium")
                               for m in received for s in m.status))
    finally:
        entity(client.destroy_subscription, subscription)
    status = [s for m in received for s in m.status][-1]
    values = {v.key: v.value for v in status.values}
    assert values["method"] == DEFAULT_METHOD
    for key in ("cache_hits", "cache_misses", "queries_per_second", "latency_ms_p50",
                "latency_ms_p99", "build_ms_max", "points_status_5_internal_error",
                "points_status_6_batch_too_large", "support_polygon", "model_lps",
                "model_revision", "contacts_twins_dropped"):
        assert key in values
    assert int(values["queries"]) > 0


# ---------------------------------------------------------------------- helpers

def wait_for_status(client, status, timeout=PATIENCE):
    """Query until the node answers with ``status`` (a stance switch is asynchronous)."""
    import time
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        result = client.query(COMS[:2])
        if (result.points["status"] == status).all():
            return result
        time.sleep(0.02)
    raise AssertionError(f"never got status {status}")




# ---------------------------------------------------------------- ~/query_trajectory

TRAJECTORY_ACCELERATIONS = np.column_stack([RNG.uniform(-2, 2, (60, 2)),
                                            RNG.uniform(-3, 3, 60)])


def dynamic_core(stance, coms, accelerations):
    return build_model(ContactSet(*stance[:2], 0.3, 54.0, stance[2]), "pp", 8).check(
        coms, accelerations=accelerations)


def trajectory_client(client):
    wait_until(lambda: client._trajectories.get_subscription_count() > 0,
               what="the node's ~/query_trajectory subscription")
    return client


def test_trajectories_across_a_stance_change(client):
    """CoM trajectories with accelerations answered on ~/result like queries (header
    copied, one point per trajectory point, the CoM as x y z), each on the stance active
    when it arrived, with exact dynamic margins."""
    client = trajectory_client(client)
    first_stance, stance = publish_biped(client, step_length=0.0)
    header = client.send_trajectory(COMS, TRAJECTORY_ACCELERATIONS)
    first = client.wait_result(header)
    assert first.header == header
    assert (first.points["status"] == Status.ANSWERED).all()
    assert (first.points["stance_sec"] == first_stance.sec).all()
    expected = dynamic_core(stance, COMS, TRAJECTORY_ACCELERATIONS)
    np.testing.assert_array_equal(first.points["equilibrium"].astype(bool),
                                  expected.equilibrium)
    np.testing.assert_array_equal(first.points["margin"], expected.margin)
    np.testing.assert_array_equal(first.points["x"], COMS[:, 0])
    assert expected.equilibrium.any() and not expected.equilibrium.all()
    second_stance, stance = publish_biped(client, step_length=0.3)
    second = client.wait_result(client.send_trajectory(COMS, TRAJECTORY_ACCELERATIONS))
    assert (second.points["stance_nanosec"] == second_stance.nanosec).all()
    np.testing.assert_array_equal(second.points["margin"],
                                  dynamic_core(stance, COMS, TRAJECTORY_ACCELERATIONS).margin)


def test_trajectory_statuses_over_dds(client, node):
    client = trajectory_client(client)
    publish_biped(client, step_length=0.1)
    coms, accelerations = COMS[:4].copy(), TRAJECTORY_ACCELERATIONS[:4].copy()
    coms[1, 2] = np.nan
    accelerations[2, 0] = np.inf
    points = client.wait_result(client.send_trajectory(coms, accelerations)).points
    assert points["status"].tolist() == [0, 1, 1, 0]
    too_many = client.wait_result(client.send_trajectory(np.zeros((501, 3))))
    assert (too_many.points["status"] == Status.BATCH_TOO_LARGE).all()
    stamp = client.stamp()
    foreign = type(stamp)(stamp.sec, stamp.nanosec, "odom")
    points = client.wait_result(client.send_trajectory(
        COMS[:3], TRAJECTORY_ACCELERATIONS[:3], header=foreign)).points
    assert (points["status"] == Status.FRAME_MISMATCH).all()
    assert all(r.successful for r in set_parameters(client, method="ipr"))
    try:
        accelerations = TRAJECTORY_ACCELERATIONS[:5].copy()
        accelerations[0] = 0.0
        points = client.wait_result(client.send_trajectory(COMS[:5], accelerations)).points
        assert points["status"].tolist() == [0, 7, 7, 7, 7]
    finally:
        set_parameters(client, method=DEFAULT_METHOD)


def test_hostile_trajectories_over_dds_each_get_their_result(client, node):
    """200 trajectories with NaN, inf and huge CoMs and accelerations, points without
    transforms or accelerations, lengths 0-120, and undecodable bytes in between: every
    decodable one gets exactly its result (one point per trajectory point, status 1 where
    the CoM or acceleration is not finite or beyond 10^4 m/s^2), the node keeps answering
    like the core."""
    from rclpy.serialization import serialize_message
    from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint
    from geometry_msgs.msg import Transform, Twist

    from robust_equilibrium_ros.ros import cdr

    client = trajectory_client(client)
    _, stance = publish_biped(client, step_length=0.05)
    rng = np.random.default_rng(99)
    hostile = np.array([np.nan, np.inf, -np.inf, 1e300, -1e12, 2e4, 0.0])
    sent = []
    for index in range(200):
        n = int(rng.integers(0, 121))
        coms = np.column_stack([rng.uniform(-0.3, 0.3, (n, 2)), np.full(n, 0.9)])
        accelerations = rng.uniform(-3, 3, (n, 3))
        for array in (coms, accelerations):
            mask = rng.random(array.shape) < 0.05
            array[mask] = rng.choice(hostile, mask.sum())
        header = client.stamp()
        if index % 10 == 0:                       # bytes that are no trajectory at all
            client._trajectories.publish(bytes(rng.integers(0, 256, 40, dtype=np.uint8)))
        if index % 3 == 0:                        # some points without transforms / accs
            message = MultiDOFJointTrajectory()
            message.header.stamp.sec, message.header.stamp.nanosec = header.sec, header.nanosec
            message.header.frame_id = "world"
            for i in range(n):
                point = MultiDOFJointTrajectoryPoint()
                if rng.random() < 0.8:
                    transform = Transform()
                    (transform.translation.x, transform.translation.y,
                     transform.translation.z) = (float(v) for v in coms[i])
                    point.transforms = [transform]
                else:
                    coms[i] = np.nan
                if rng.random() < 0.7:
                    twist = Twist()
                    twist.linear.x, twist.linear.y, twist.linear.z = (
                        float(v) for v in accelerations[i])
                    point.accelerations = [twist]
                else:
                    accelerations[i] = 0.0
                message.points.append(point)
            client._trajectories.publish(serialize_message(message))
        else:
            client._trajectories.publish(cdr.encode_multidof_trajectory(header, coms,
                                                                        accelerations))
        bad = ~np.isfinite(coms).all(axis=1) | ~np.isfinite(accelerations).all(axis=1)
        bad |= np.abs(np.nan_to_num(accelerations, posinf=0, neginf=0)).max(
            axis=1, initial=0) > 1e4
        sent.append((header, n, bad))
    for header, n, bad in sent:
        points = client.wait_result(header).points
        assert len(points) == n
        assert (points["status"][bad] == Status.INVALID_COM).all()
        assert (points["status"][~bad] == Status.ANSWERED).all()
    good = client.wait_result(client.send_trajectory(COMS, TRAJECTORY_ACCELERATIONS))
    # a fresh model's answer: the same verdicts, the margins but for their last bits (the
    # node's model keeps the chains of the regions of the trajectories before, which may
    # confirm another optimal basis at a vertex that has several: dynamic.PairMargins)
    expected = dynamic_core(stance, COMS, TRAJECTORY_ACCELERATIONS)
    np.testing.assert_array_equal(good.points["equilibrium"].astype(bool),
                                  expected.equilibrium)
    np.testing.assert_allclose(good.points["margin"], expected.margin, atol=1e-12, rtol=0)
    assert node.engine.counters.undecodable_trajectories >= 20


# ---------------------------------------------------------------- a new stance's outputs
# (they wait for the queries already due: node._on_contacts, node._flush_stance)

def recording_node(ros, monkeypatch, method: str = "pp"):
    """An EquilibriumNode on no executor (its callbacks called here), its outputs
    recorded in order: ("result", bytes), ("stance", bytes), ("polygon", bytes),
    ("log", level, message)."""
    from rclpy.parameter import Parameter

    from robust_equilibrium_ros.ros.node import EquilibriumNode

    node = EquilibriumNode(context=ros.context,
                           parameter_overrides=[Parameter("method", value=method)])
    outputs = []
    for attribute, name in (("_results", "result"), ("_stances", "stance"),
                            ("_polygons", "polygon")):
        monkeypatch.setattr(getattr(node, attribute), "publish",
                            lambda data, name=name: outputs.append((name, bytes(data))))
    monkeypatch.setattr(node, "_emit", lambda level, message, line: outputs.append(
        ("log", level, message)))
    # every level reaches _emit, as under --log-level debug (the recorder is the logger)
    monkeypatch.setattr(node, "_enabled_for", lambda severity: True)
    return node, outputs


def stance_message(rng, stamp: int) -> bytes:
    points, normals, tangents = biped_stance(step_length=rng.uniform(-0.3, 0.3),
                                             stance_width=rng.uniform(0.15, 0.35))
    return cdr.encode_pose_array(cdr.Header(stamp, 7, "world"), contact_poses(
        points, normals, tangents))


def query_bytes(stamp: int) -> bytes:
    return cdr.encode_pose_array(cdr.Header(stamp, 0, "world"), np.array(
        [[0.0, 0.0, 0.9], [5.0, 0.0, 0.9]]))


def test_a_query_right_after_a_stance_is_answered_before_the_stances_outputs(ros, monkeypatch):
    node, outputs = recording_node(ros, monkeypatch)
    try:
        stance = stance_message(np.random.default_rng(12), 41)
        node._on_contacts(stance, "live")
        assert outputs == []            # built; its outputs wait for the queries due
        node._on_query(query_bytes(42))
        # and for their timer: the result travels to the client without them on a CPU
        assert [entry[0] for entry in outputs] == ["result"]
        assert not node._stance_outputs.is_canceled()
        node._flush_stance()                         # what the timer runs
        kinds = [entry[0] for entry in outputs]
        assert kinds == ["result", "log", "stance", "polygon"]
        assert node._stance_outputs.is_canceled()
        points = cdr.decode_result_cloud(outputs[0][1]).points
        assert list(points["status"]) == [0, 0] and list(points["equilibrium"]) == [1, 0]
        assert (int(points["stance_sec"][0]), int(points["stance_nanosec"][0])) == (41, 7)
        assert outputs[1][1:] == ("info", "stance 41.000000007: 8 contacts, pp model built")
        assert outputs[2][1] == stance               # the very message, as received
        polygon = outputs[3][1]
        assert polygon[:len(cdr.encode_header(cdr.Header(41, 7, "world")))] == \
            cdr.encode_header(cdr.Header(41, 7, "world"))
    finally:
        node.destroy_node()


def test_a_query_that_refines_the_polygon_releases_the_stances_outputs_first(ros,
                                                                            monkeypatch):
    """ipr: the first query's LPs refine the polygon; the refined one is published after
    the stance's own (a client reading ~/support_polygon sees them in that order)."""
    node, outputs = recording_node(ros, monkeypatch, method="ipr")
    try:
        stance = stance_message(np.random.default_rng(15), 61)
        node._on_contacts(stance, "live")
        node._on_query(query_bytes(62))
        kinds = [entry[0] for entry in outputs if entry[0] != "log"]
        assert kinds[:3] == ["result", "stance", "polygon"] and set(kinds[3:]) <= {"polygon"}
        assert outputs[[entry[0] for entry in outputs].index("stance")][1] == stance
        assert node._stance_outputs.is_canceled()    # nothing left for the timer
    finally:
        node.destroy_node()


@pytest.mark.parametrize("method", ["pp", "ipr"])
def test_a_trajectory_right_after_a_stance_keeps_the_stances_outputs_in_order(
        ros, monkeypatch, method):
    """A trajectory (distinct accelerations) right after a new stance: its result first,
    then the stance's log line, echo and one polygon, as for a query; pp's polygon is
    fixed, so its outputs wait for their timer (ipr answers no acceleration: nothing to
    refine either) and no second polygon follows."""
    node, outputs = recording_node(ros, monkeypatch, method=method)
    try:
        stance = stance_message(np.random.default_rng(16), 71)
        node._on_contacts(stance, "live")
        coms = np.array([[0.0, 0.0, 0.9], [0.02, 0.0, 0.9], [5.0, 0.0, 0.9]])
        accelerations = np.array([[0.5, 0.0, 0.0], [0.0, -0.4, 0.3], [0.1, 0.1, 0.0]])
        node._on_trajectory(cdr.encode_multidof_trajectory(cdr.Header(72, 0, "world"),
                                                           coms, accelerations))
        assert [entry[0] for entry in outputs] == ["result"]
        node._flush_stance()                         # what the timer runs
        kinds = [entry[0] for entry in outputs if entry[0] != "log"]
        assert kinds == ["result", "stance", "polygon"]
        node._on_trajectory(cdr.encode_multidof_trajectory(cdr.Header(73, 0, "world"),
                                                           coms, accelerations))
        assert [entry[0] for entry in outputs if entry[0] != "log"][3:] == ["result"]
    finally:
        node.destroy_node()


def polygon_stamp(polygon: bytes) -> tuple[int, int]:
    header, _, _ = cdr.decode_header(polygon)
    return header.sec, header.nanosec


def test_a_stances_copy_through_the_latched_subscription_does_not_release_its_outputs(
        ros, monkeypatch):
    node, outputs = recording_node(ros, monkeypatch)
    try:
        stance = stance_message(np.random.default_rng(14), 51)
        node._on_contacts(stance, "live")
        node._on_contacts(stance, "latched")      # the twin: dropped, nothing published
        assert outputs == [] and node.engine.counters.twin_contacts == 1
        node._on_query(query_bytes(52))
        node._flush_stance()                         # what the timer runs
        assert [entry[0] for entry in outputs] == ["result", "log", "stance", "polygon"]
    finally:
        node.destroy_node()


def test_every_stance_gets_its_outputs_in_order_and_its_log_lines_keep_theirs(ros, monkeypatch):
    node, outputs = recording_node(ros, monkeypatch)
    try:
        rng = np.random.default_rng(13)
        first, second = stance_message(rng, 1), stance_message(rng, 2)
        node._on_contacts(first, "live")
        node._on_contacts(second, "live")           # before the first one's timer
        node._on_contacts(b"\x00\x01\x00\x00junk", "live")   # undecodable
        node._flush_stance()                         # what the timer runs
        assert [entry[0] for entry in outputs] == ["log", "log", "stance", "polygon", "log",
                                                   "stance", "polygon"]
        assert "stance 1.000000007" in outputs[0][2] and "stance 2.000000007" in outputs[1][2]
        assert outputs[2][1] == first and polygon_stamp(outputs[3][1]) == (1, 7)
        assert outputs[4][1] == "error" and "undecodable" in outputs[4][2]
        assert outputs[5][1] == second and polygon_stamp(outputs[6][1]) == (2, 7)
        node._flush_stance()                         # nothing pending: nothing more
        assert len(outputs) == 7
        node._on_contacts(second, "live")   # the same message again: logged at once
        assert outputs[7:] == [("log", "debug", "stance 2.000000007: the same message "
                                "again, unchanged")]
    finally:
        node.destroy_node()


def test_a_debug_line_reaches_the_log_only_when_the_logger_prints_debug(ros, monkeypatch):
    """Most new stances log at debug level (engine.STANCE_INFO_INTERVAL): a node at the
    default level drops those lines before anything else (no rate limiter entry, no held
    line), and prints them once its logger is set to debug at run time."""
    from rclpy.logging import LoggingSeverity

    from robust_equilibrium_ros.ros.node import EquilibriumNode
    node = EquilibriumNode(context=ros.context)
    emitted = []
    monkeypatch.setattr(node, "_emit", lambda level, message, line: emitted.append(
        (level, message)))
    logger = node.get_logger()
    level = logger.get_effective_level()
    try:
        logger.set_level(LoggingSeverity.INFO)
        node._log("debug", "stance 3.000000000: 8 contacts, pp model built")
        node._log("info", "stance 4.000000000: 8 contacts, pp model built")
        assert emitted == [("info", "stance 4.000000000: 8 contacts, pp model built")]
        assert not any(key.startswith("debug") for key in node._last_logged)
        logger.set_level(LoggingSeverity.DEBUG)
        node._log("debug", "stance 5.000000000: 8 contacts, pp model built")
        assert emitted[-1] == ("debug", "stance 5.000000000: 8 contacts, pp model built")
    finally:
        logger.set_level(level)
        node.destroy_node()
