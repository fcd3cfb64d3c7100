"""The node as a ROS 2 user meets it, through real DDS on this machine (issue 10).

Stances from volatile and transient-local publishers, results that name their stance, a
support polygon that is never stale, a log that tells the user what went wrong (throttled),
parameter combinations refused in either order, descriptors that say what is accepted,
the params file under any namespace, the opt-in RViz markers, and a clean exit (no FATAL,
no stack) under both executors.
"""
import re
import signal
import time

import numpy as np
import pytest
from rclpy.parameter import Parameter
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray
from rcl_interfaces.srv import DescribeParameters
from rclpy.qos import QoSProfile, ReliabilityPolicy
from visualization_msgs.msg import Marker, MarkerArray

from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.ros import cdr
from robust_equilibrium_ros.ros.conversions import contact_poses
from robust_equilibrium_ros.ros.engine import Status
from robust_equilibrium_ros.ros.node import EquilibriumNode, latched_qos, stream_qos

from ros_fixtures import entity, wait_until
from ros_fixtures import (PARAMS_FILE, call, domain_id, get_parameters, in_process_node,
                          node_process, set_parameters, stop)

DOMAIN = domain_id(__name__)
COMS = np.array([[0.05, 0.0, 0.9], [0.6, 0.0, 0.9], [np.nan, 0.0, 0.9]])
FORBIDDEN_OUTPUT = ("FATAL", "Traceback", "Exception", "KeyboardInterrupt", "ERROR")


@pytest.fixture(scope="module")
def node(ros):
    return in_process_node(ros, markers=True)


@pytest.fixture(scope="module")
def client(ros, node):
    client = ros.client("usability_client")
    client.wait_for_server()
    client.volatile_contacts = entity(
        client.create_publisher, PoseArray, "/robust_equilibrium/contacts", stream_qos(10))
    return client


def biped_poses(step_length=0.1):
    return contact_poses(*biped_stance(step_length=step_length))


def vertices(polygon):
    return np.array([[p.x, p.y] for p in polygon.polygon.points])


# ---------------------------------------------------------------- stances and stamps

def test_a_volatile_publisher_is_accepted(node, client):
    wait_until(lambda: client.volatile_contacts.get_subscription_count() >= 1)
    header = client.stamp()
    client.volatile_contacts.publish(cdr.encode_pose_array(header, biped_poses(0.05)))
    polygon = client.wait_polygon(header)
    points, normals, tangents = biped_stance(step_length=0.05)
    expected = build_model(ContactSet(points, normals, tangents=tangents),
                           method="pp").support_polygon()
    np.testing.assert_allclose(vertices(polygon), expected.vertices, atol=1e-9)
    result = client.query(COMS[:2])
    assert (result.points["status"] == Status.ANSWERED).all()
    assert (result.points["stance_sec"] == header.sec).all()
    assert (result.points["stance_nanosec"] == header.nanosec).all()


def test_a_transient_local_stance_is_taken_once_and_a_late_copy_never_undoes_a_newer_one(
        node, client):
    """A transient-local sample reaches both contacts subscriptions: each of 6 stances sent
    in a burst is taken exactly once, and the last one stays active."""
    burst = entity(client.create_publisher, PoseArray, "/robust_equilibrium/contacts",
                   latched_qos(10))
    wait_until(lambda: burst.get_subscription_count() >= 2)  # the node's two subscriptions
    stances0, twins0 = node.engine.counters.stances, node.engine.counters.twin_contacts
    headers = [client.stamp() for _ in range(6)]
    for index, header in enumerate(headers):
        burst.publish(cdr.encode_pose_array(header, biped_poses(0.01 * index)))
    client.wait_polygon(headers[-1])
    wait_until(lambda: node.engine.counters.twin_contacts - twins0 == 6)
    time.sleep(0.2)  # nothing late may follow
    assert node.engine.counters.stances - stances0 == 6
    assert node.engine.stance.header == headers[-1]
    entity(client.destroy_publisher, burst)
    result = client.query(COMS[:1])
    assert (result.points["stance_sec"], result.points["stance_nanosec"]) == (
        headers[-1].sec, headers[-1].nanosec)


def test_the_same_stance_sent_again_by_a_volatile_publisher_is_taken_again(node, client):
    """Switching back to an earlier stance by resending its very message works (stamp 0,
    as `ros2 topic pub` sends it, is a legal stamp)."""
    a = cdr.encode_pose_array(cdr.Header(0, 0, "world"), biped_poses(0.0))
    b = cdr.encode_pose_array(cdr.Header(0, 0, "world"), biped_poses(0.2))
    for data, step in ((a, 0.0), (b, 0.2), (a, 0.0)):
        client.volatile_contacts.publish(data)
        wait_until(lambda: node.engine.stance is not None and np.allclose(
            node.engine.stance.poses, biped_poses(step)))
    time.sleep(0.2)
    np.testing.assert_allclose(node.engine.stance.poses, biped_poses(0.0))


def test_a_best_effort_publisher_is_named_in_a_readable_warning(node, client, monkeypatch):
    logged = []
    monkeypatch.setattr(node, "_last_logged", {})
    monkeypatch.setattr(node, "_log", lambda level, message: logged.append((level, message)))
    best_effort = entity(client.create_publisher, PoseArray, "/robust_equilibrium/contacts",
                         QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
    try:
        wait_until(lambda: logged)
    finally:
        entity(client.destroy_publisher, best_effort)
    level, message = logged[0]
    assert level == "warn" and "reliability QoS policy is incompatible" in message
    assert "RMW_" not in message and "rmw_" not in message


# ---------------------------------------------------------------- the polygon is never stale

def test_a_refused_stance_replaces_the_polygon_with_an_empty_one_of_its_stamp(node, client):
    good = client.publish_stance(*biped_stance())
    assert len(client.wait_polygon(good).polygon.points) >= 4
    poses = biped_poses()
    poses[2, 3:] = 0.0  # a zero quaternion: refused
    bad = client.publish_stance_poses(poses)
    polygon = client.wait_polygon(bad)
    assert polygon.polygon.points == [] and polygon.header.frame_id == "world"
    assert (client.query(COMS[:1]).points["status"] == Status.STANCE_INVALID).all()
    assert node.engine.polygon_note().startswith("empty: stance")


def test_lp_says_it_keeps_no_polygon_on_the_topic_and_in_diagnostics(ros, node, client):
    stance = client.publish_stance(*biped_stance())
    assert len(client.wait_polygon(stance).polygon.points) >= 4
    received = []
    subscription = entity(client.create_subscription, DiagnosticArray, "/diagnostics",
                                              received.append, QoSProfile(depth=10))
    client.forget_polygons()
    try:
        assert all(r.successful for r in set_parameters(client, method="lp"))
        assert client.wait_polygon(stance).polygon.points == []  # republished, empty
        wait_until(lambda: any(v.key == "support_polygon" and "lp" in v.value
                               for m in received for s in m.status for v in s.values))
        last = [s for m in received for s in m.status][-1]
        assert "keeps no support polygon" in last.message
    finally:
        entity(client.destroy_subscription, subscription)
        client.forget_polygons()
        set_parameters(client, method="pp")
    assert len(client.wait_polygon(stance).polygon.points) >= 4  # back, same stance stamp


# ---------------------------------------------------------------- parameters

def test_qf_with_emax_is_refused_in_either_order_and_nothing_changes(node, client):
    try:
        assert set_parameters(client, force_error_bound=5.0)[0].successful
        refused = set_parameters(client, method="qf")[0]
        assert not refused.successful and "qf" in refused.reason
        assert get_parameters(client, "method")["method"] == "pp"
        assert set_parameters(client, force_error_bound=0.0)[0].successful
        assert set_parameters(client, method="qf")[0].successful
        refused = set_parameters(client, force_error_bound=5.0)[0]
        assert not refused.successful and "qf" in refused.reason
        assert get_parameters(client, "force_error_bound")["force_error_bound"] == 0.0
    finally:
        set_parameters(client, method="pp")
        set_parameters(client, force_error_bound=0.0)


def test_describe_shows_the_ranges_that_are_accepted(client):
    response = call(client, DescribeParameters, "/robust_equilibrium/describe_parameters",
                    DescribeParameters.Request(names=["friction_coefficient", "method"]))
    friction, method = response.descriptors
    low = friction.floating_point_range[0].from_value
    assert 0.0 < low <= 1e-6
    assert set_parameters(client, friction_coefficient=low)[0].successful
    assert not set_parameters(client, friction_coefficient=0.0)[0].successful
    set_parameters(client, friction_coefficient=0.3)
    assert "pp" in method.additional_constraints and "lp" in method.additional_constraints


def test_a_certified_model_short_of_its_tolerance_is_a_warning(node, client, monkeypatch):
    """What the node does with pp's stats: tolerance_met False -> a WARN in the log and in
    /diagnostics (the fake model stands for a certified build that ran out of budget)."""
    from dataclasses import dataclass

    from robust_equilibrium_ros.methods.stats import ModelStats

    @dataclass
    class CertifiedStats(ModelStats):
        pivots: int = 0
        bound_achieved: float = 0.0
        tolerance_met: bool = True

    def short_of_tolerance(stance, settings):
        model = build_model(stance, "pp")
        model.stats = CertifiedStats(pivots=42, bound_achieved=0.004, tolerance_met=False)
        return model

    import robust_equilibrium_ros.ros.engine as engine_module

    logged = []
    monkeypatch.setattr(node.engine.cache, "_builder", short_of_tolerance)
    # the fake stands for a certified build: the cache's builder, not pp's one C call
    # (the engine decides that once per configuration: made again with the patch)
    monkeypatch.setattr(engine_module, "builds_in_one_call", lambda **_: False)
    monkeypatch.setattr(node.engine, "_recipe_of", None)
    monkeypatch.setattr(node.engine, "_log", lambda level, message: logged.append(
        (level, message)))
    node.engine.cache.clear()
    header = client.publish_stance(*biped_stance(step_length=0.33))
    client.wait_polygon(header)
    assert any(level == "warn" and "cone_tolerance" in message for level, message in logged)
    status = node._status()
    values = {v.key: v.value for v in status.values}
    assert status.level == status.WARN and "cone_tolerance" in status.message
    assert (values["model_pivots"], values["model_tolerance_met"]) == ("42", "False")
    node.engine.cache.clear()


# ---------------------------------------------------------------- RViz markers

@pytest.mark.parametrize("enabled", [True, False])
def test_markers_are_advertised_at_start_up_when_enabled(ros, client, enabled):
    """`ros2 topic list` right after start-up shows ~/markers (no stance yet) when the
    markers parameter is true, and not when it is false; setting it true at run time
    advertises it then."""
    namespace = f"/markers_{str(enabled).lower()}"
    fresh = ros.add(EquilibriumNode(context=ros.context, namespace=namespace,
                                    parameter_overrides=[Parameter("markers", value=enabled)]))
    topic = f"{namespace}/robust_equilibrium/markers"
    try:
        assert fresh.engine.stance is None
        publishers = fresh.get_publishers_info_by_topic(topic)  # this process: no discovery
        assert [p.node_name for p in publishers] == (["robust_equilibrium"] if enabled
                                                     else [])
        if not enabled:
            results = set_parameters(client, f"{namespace}/robust_equilibrium", markers=True)
            assert results[0].successful
            wait_until(lambda: fresh.get_publishers_info_by_topic(topic), what="~/markers")
    finally:
        ros.remove(fresh)


def test_markers_show_the_polygon_and_the_coms_coloured_by_verdict(node, client):
    arrays = []
    subscription = entity(client.create_subscription, MarkerArray,
                          "/robust_equilibrium/markers", arrays.append, QoSProfile(depth=10))
    try:
        header = client.publish_stance(*biped_stance(step_length=0.1))
        polygon = vertices(client.wait_polygon(header))
        client.query(COMS)

        def ours(array) -> bool:  # the markers of this query (earlier ones may be queued)
            return len(array.markers) == 3 + 8 and [(p.x, p.y, p.z) for p in array.markers[
                1].points] == [tuple(c) for c in COMS[:2]]
        wait_until(lambda: any(ours(m) for m in arrays))
    finally:
        entity(client.destroy_subscription, subscription)
    outline, coms, note, *arrows = next(m for m in arrays if ours(m)).markers
    # the contact forces of the first CoM in equilibrium (COMS[0]), one arrow per point,
    # 1 mm per newton: the core's minimum-norm forces on the same stance
    points, normals, tangents = biped_stance(step_length=0.1)
    expected = build_model(ContactSet(points, normals, tangents=tangents), "pp",
                           8).contact_forces(COMS[0])
    assert [a.type for a in arrows] == [Marker.ARROW] * 8
    for arrow, point, force in zip(arrows, points, expected):
        start, end = (np.array([p.x, p.y, p.z]) for p in arrow.points)
        np.testing.assert_allclose(start, point, atol=1e-9)
        np.testing.assert_allclose((end - start) * 1e3, force, atol=1e-6)
    assert (outline.type, coms.type, note.type) == (Marker.LINE_STRIP, Marker.SPHERE_LIST,
                                                    Marker.TEXT_VIEW_FACING)
    drawn = np.array([[p.x, p.y] for p in outline.points])
    np.testing.assert_allclose(drawn, np.vstack([polygon, polygon[:1]]), atol=1e-9)
    assert len(coms.points) == 2  # the NaN CoM is not drawn
    inside, outside = coms.colors
    assert inside.g > 0.5 > inside.r * 0.5 and outside.r > 0.9 > outside.g + 0.5
    assert note.text == "exact"


@pytest.fixture
def quiet(ros):
    """A second node, /quiet/robust_equilibrium, default parameters, no stance yet."""
    quiet = ros.add(EquilibriumNode(context=ros.context, namespace="/quiet"))
    asker = ros.client("quiet_client", server="/quiet/robust_equilibrium")
    asker.wait_for_server()
    yield quiet, asker
    for node in (asker, quiet):
        ros.remove(node)


def test_markers_are_opt_in(client, quiet):
    node, asker = quiet
    assert not node.engine.config.markers
    asker.query(COMS[:1])
    time.sleep(0.3)
    assert asker.count_publishers("/quiet/robust_equilibrium/markers") == 0
    assert asker.count_publishers("/robust_equilibrium/markers") == 1  # the module's node


def test_results_name_the_stance_that_answered_and_0_0_before_any(quiet):
    _, asker = quiet
    before = asker.query(COMS[:2]).points
    assert (before["status"] == Status.NO_STANCE).all()
    assert (before["stance_sec"] == 0).all() and (before["stance_nanosec"] == 0).all()
    for step in (0.0, 0.15):
        header = asker.publish_stance(*biped_stance(step_length=step))
        asker.wait_polygon(header)
        points = asker.query(COMS[:2]).points
        assert (points["stance_sec"] == header.sec).all()
        assert (points["stance_nanosec"] == header.nanosec).all()


# ---------------------------------------------------------------- an idle node sleeps

def test_an_idle_node_neither_polls_the_graph_nor_ticks(node, client):
    """Between messages the node's executor has nothing to run but /diagnostics: the
    graph is looked at only when a stance publisher comes or goes, and the markers tick
    runs only while markers are due (here after a query, then it stops)."""
    contacts = node._contacts
    wait_until(lambda: contacts._recheck.is_canceled(), what="the graph agreeing")
    client.query(COMS[:2])                     # markers on: due, the tick armed once
    wait_until(lambda: node._tick.is_canceled() and not node._markers_due,
               what="the markers published and the tick stopped")
    looks = contacts.looks
    time.sleep(0.5)                            # five periods of the old 10 Hz poll
    assert contacts.looks == looks
    assert node._tick.is_canceled() and contacts._recheck.is_canceled()


def test_the_graph_is_looked_at_again_while_it_disagrees_with_the_match(node, monkeypatch):
    """After a publisher event, a graph that shows another number of reliable publishers
    than the subscription matched (discovery's two halves not yet in step) is looked at
    again every RECHECK_PERIOD until both agree, then no more."""
    contacts = node._contacts
    real = contacts._look
    behind = {"reliable": 1000}                # more than can ever be matched here

    def look():
        transient_local, reliable = real()
        return transient_local, reliable + behind["reliable"]
    monkeypatch.setattr(contacts, "_look", look)
    looks = contacts.looks
    entity(contacts._on_matched, None)
    wait_until(lambda: contacts.looks >= looks + 3, what="repeated looks")
    assert not contacts._recheck.is_canceled()
    behind["reliable"] = 0                     # in step: the next look stops the timer
    wait_until(lambda: contacts._recheck.is_canceled(), what="the looks stopping")
    looks = contacts.looks
    time.sleep(0.2)
    assert contacts.looks == looks


# ---------------------------------------------------------------- as a process

def test_params_file_applies_under_any_namespace_and_name(tmp_path, client):
    changed = yaml.safe_load(PARAMS_FILE.read_text())
    changed["/**"]["ros__parameters"]["mass"] = 61.5
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(changed))
    process = node_process(DOMAIN, "-r", "__ns:=/robot1", "-r", "__node:=balance",
                           params_file=path)
    try:
        values = get_parameters(client, "mass", "method", server="/robot1/balance")
        assert values == {"mass": 61.5, "method": "pp"}
    finally:
        code, output = stop(process)
    assert code == 0, output


def test_the_log_tells_the_user_throttled_and_the_exit_is_clean(ros):
    """Statuses 2 and 4 are logged at most once per second, not once per query (the frame
    warning names both frames); refused parameter sets are logged with the reason."""
    process = node_process(DOMAIN, "-r", "__ns:=/talk")
    server = "/talk/robust_equilibrium"
    asker = ros.client("log_client", server=server)
    try:
        asker.wait_for_server()
        early = [asker.send_query(COMS[:1]) for _ in range(20)]  # one or two log lines
        for header in early:  # answered before the stance below exists
            assert (asker.wait_result(header).points["status"] == Status.NO_STANCE).all()
        stance = asker.publish_stance(*biped_stance())
        asker.wait_polygon(stance)
        foreign = []
        for _ in range(20):
            stamp = asker.stamp()
            foreign.append(asker.send_query(COMS[:1], cdr.Header(stamp.sec, stamp.nanosec,
                                                                 "odom")))
        for header in foreign:
            status = asker.wait_result(header).points["status"]
            assert (status == Status.FRAME_MISMATCH).all()
        refused = set_parameters(asker, server=server, method="magic")[0]
        assert not refused.successful
    finally:
        ros.remove(asker)
        code, output = stop(process, signal.SIGINT)
    assert code == 0, output
    # 20 queries each (a burst): logged, and at most once per second however long the
    # node took to answer them (the lines' own stamps: a loaded machine may spread them)
    for text in ("status 2 (no stance)", "status 4"):
        stamps = logged_at(output, text)
        assert stamps, output
        assert all(later - earlier >= 0.95 for earlier, later in zip(stamps, stamps[1:])), \
            (text, stamps, output)
    frame_lines = [line for line in output.splitlines() if "status 4" in line]
    assert "'odom'" in frame_lines[0] and "'world'" in frame_lines[0], output
    assert "parameters refused: method='magic'" in output, output
    assert not any(word in output for word in FORBIDDEN_OUTPUT), output


def logged_at(output: str, text: str) -> list[float]:
    """The stamps [s] of the node's log lines holding ``text`` (rcutils' default format
    "[SEVERITY] [sec.nanosec] [name]: message")."""
    stamps = []
    for line in output.splitlines():
        if text in line:
            found = re.match(r"\[\w+\] \[(\d+\.\d+)\]", line)
            assert found, f"a log line without its stamp: {line!r}"
            stamps.append(float(found.group(1)))
    return stamps


@pytest.mark.parametrize("executor, sig", [("events", signal.SIGINT),
                                           ("events", signal.SIGTERM),
                                           ("single_threaded", signal.SIGINT),
                                           ("single_threaded", signal.SIGTERM)])
def test_shutdown_output_is_clean_under_every_executor(ros, executor, sig):
    process = node_process(DOMAIN, "-r", f"__ns:=/{executor}", "-p",
                           f"executor:={executor}", "-p", "diagnostics_period:=0.05")
    asker = ros.client("stop_client", server=f"/{executor}/robust_equilibrium")
    try:
        asker.wait_for_server()
        asker.wait_polygon(asker.publish_stance(*biped_stance()), 10.0)
        for _ in range(30):  # queries and timers busy when the signal arrives
            asker.send_query(np.zeros((50, 3)))
    finally:
        ros.remove(asker)
        code, output = stop(process, sig)
    assert code == 0, output
    assert "stopping" in output, output
    assert not any(word in output for word in FORBIDDEN_OUTPUT), output
