"""``equilibrium_query`` run as a user runs it (the console script, a subprocess) against
a node in this process, through real DDS on this machine; and its stance files (no DDS).

Answers are compared with the core's ``build_model(...).check`` on the same stance.
"""
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseArray
from sensor_msgs.msg import PointCloud2

from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.ros import cdr
from robust_equilibrium_ros.ros.conversions import contact_poses
from robust_equilibrium_ros.ros.engine import Status
from robust_equilibrium_ros.ros.node import EquilibriumNode, latched_qos, stream_qos
from robust_equilibrium_ros.ros.stance_file import load_stance, parse_stance
from robust_equilibrium_ros.ros.trajectory_file import load_trajectory, parse_trajectory

from robust_equilibrium_ros.ros.entry_points import ends_by_signal
from robust_equilibrium_ros.ros.query_tool import build_parser, coms_last

from ros_fixtures import (PATIENCE, ROOT, console_script, domain_id, entity, handles_signal,
                          in_process_node, node_env, reap, spawn, wait_until)
from ros_fixtures import run as run_process

DOMAIN = domain_id(__name__)
TOOL = Path(sys.executable).parent / "equilibrium_query"
BIPED_FILE = ROOT / "config" / "biped_stance.yaml"


@pytest.fixture(scope="module")
def node(ros):
    return in_process_node(ros)


@pytest.fixture(scope="module")
def client(ros, node):
    client = ros.client("query_tool_test_client")
    client.wait_for_server()
    return client


def tool(*args: str, timeout: float = 30.0, env=None) -> subprocess.CompletedProcess:
    return run_process([str(TOOL), *args], env=env or node_env(DOMAIN), timeout=timeout)


def core_check(stance, coms):
    points, normals, tangents = stance
    return build_model(ContactSet(points, normals, tangents=tangents), "pp").check(coms)


def same_points(a, b) -> bool:
    return sorted(map(tuple, np.round(a, 12))) == sorted(map(tuple, np.round(b, 12)))


# ---------------------------------------------------------------- stance files

def test_the_shipped_biped_file_is_the_examples_biped():
    stance = load_stance(BIPED_FILE)
    points, normals, _ = biped_stance(step_length=0.1)
    assert stance.frame_id == "world"
    assert same_points(stance.points, points)
    np.testing.assert_allclose(stance.normals, np.tile([0, 0, 1.0], (8, 1)))


def test_points_with_normals_and_tilted_rectangles():
    stance = parse_stance({"frame_id": "odom", "contacts": [
        {"point": [0.5, 0.0, 1.0], "normal": [-2.0, 0.0, 0.0]},
        {"point": [0.0, 0.0, 0.0], "tangent": [1.0, 0.0, 0.5]}],
        "rectangles": [{"centre": [0.0, 0.0, 0.1], "size": [0.4, 0.2], "yaw": np.pi / 2,
                        "normal": [0.0, np.sin(0.3), np.cos(0.3)]}]})
    assert stance.frame_id == "odom" and stance.points.shape == (6, 3)
    np.testing.assert_allclose(stance.normals[0], [-1, 0, 0])
    np.testing.assert_allclose(stance.tangents[1], [1, 0, 0])  # made orthogonal to n
    corners, normal = stance.points[2:], stance.normals[2]
    np.testing.assert_allclose((corners - [0, 0, 0.1]) @ normal, 0, atol=1e-12)  # in plane
    sides = np.linalg.norm(np.diff(np.vstack([corners, corners[:1]]), axis=0), axis=1)
    np.testing.assert_allclose(sorted(sides), [0.2, 0.2, 0.4, 0.4])
    # yaw pi/2: the 0.4 m side (t1) is along the tilted y axis
    np.testing.assert_allclose(stance.tangents[2], [0, np.cos(0.3), -np.sin(0.3)],
                               atol=1e-12)


@pytest.mark.parametrize("document, words", [
    ({}, "no contacts"), ({"contacts": [{"normal": [0, 0, 1]}]}, "contacts[0]: 'point'"),
    ({"rectangles": [{"centre": [0, 0, 0], "size": [0.2, -0.1]}]}, "rectangles[0]"),
    ({"contacts": [{"point": [0, 0, 0], "normal": [0, 0, 0]}]}, "contacts[0]"),
    ({"contact": []}, "unknown keys"), ([1, 2], "mapping")])
def test_bad_stance_files_name_the_entry(document, words):
    with pytest.raises(ValueError, match=words.replace("[", r"\[").replace("]", r"\]")):
        parse_stance(document)


# ---------------------------------------------------------------- against the node

def test_table_and_json_answer_like_the_core(client):
    stance = biped_stance(step_length=0.1)
    header = client.publish_stance(*stance)
    client.wait_polygon(header)
    coms = np.array([[0.05, 0.0, 0.9], [-0.05, -0.1, 0.0], [0.4, 0.0, 0.0]])
    args = ["0.05,0,0.9", "-0.05,-0.1", "0.4,0"]
    table = tool(*args)
    assert table.returncode == 0, table.stderr
    lines = table.stdout.strip().splitlines()
    assert f"answered on stance {header.sec}.{header.nanosec:09d}" in lines[0]
    expected = core_check(stance, coms)
    for line, verdict, margin in zip(lines[2:], expected.equilibrium, expected.margin):
        words = line.split()
        assert words[3] == ("yes" if verdict else "no") and words[-1] == "ok", line
        assert float(words[4]) == pytest.approx(margin, abs=1e-4)
    answers = json.loads(tool("--json", *args).stdout)
    assert [a["equilibrium"] for a in answers] == expected.equilibrium.tolist()
    np.testing.assert_allclose([a["margin"] for a in answers], expected.margin, atol=1e-12)
    np.testing.assert_array_equal([[a["x"], a["y"], a["z"]] for a in answers], coms)
    assert {(a["status"], a["stance_sec"], a["stance_nanosec"]) for a in answers} == {
        (0, header.sec, header.nanosec)}


def test_stance_file_published_queried_and_plotted(tmp_path, node):
    picture = tmp_path / "stance.png"
    run = tool("--stance", str(BIPED_FILE), "--json", "0.05,0", "0.5,0.5", "nan,0",
               "--plot", str(picture))
    assert run.returncode == 0, run.stderr
    answers = json.loads(run.stdout)
    assert [a["status"] for a in answers] == [Status.ANSWERED, Status.ANSWERED,
                                              Status.INVALID_COM]
    assert [a["equilibrium"] for a in answers] == [True, False, False]
    assert answers[2]["margin"] is None  # NaN is not JSON
    assert same_points(node.engine.stance.poses[:, :3], biped_stance(step_length=0.1)[0])
    data = picture.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_watch_prints_the_results_of_other_clients(client, node):
    header = client.publish_stance(*biped_stance())
    client.wait_polygon(header)
    watcher = spawn([str(TOOL), "--watch", "--json", "--count", "2"],
                    env=node_env(DOMAIN), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                    text=True)
    try:
        wait_until(lambda: node._results.get_subscription_count() >= 2  # ours, the watcher's
                   or watcher.poll() is not None, what="the watcher to subscribe")
        assert watcher.poll() is None, watcher.stderr.read()
        sent = [client.query(np.array([[0.0, 0.0, 0.9], [0.5, 0.0, 0.9]])),
                client.query(np.zeros((1, 3)))]
        output, errors = watcher.communicate(timeout=PATIENCE)
    finally:
        reap(watcher)
    assert watcher.returncode == 0, errors
    printed = [json.loads(line) for line in output.splitlines()]
    assert [p["stamp"] for p in printed] == [[c.header.sec, c.header.nanosec] for c in sent]
    assert [[q["equilibrium"] for q in p["points"]] for p in printed] == [[True, False],
                                                                           [True]]


def test_a_namespaced_node_is_reached_with_node(ros):
    other = ros.add(EquilibriumNode(context=ros.context, namespace="/robot1"))
    try:
        run = tool("--node", "/robot1/robust_equilibrium", "--stance", str(BIPED_FILE),
                   "0,0")
        assert run.returncode == 0, run.stderr
        assert "yes" in run.stdout.splitlines()[-1]
        assert other.engine.stance is not None and len(other.engine.stance.poses) == 8
    finally:
        ros.remove(other)


def test_no_node_answers_exit_1_with_a_clear_message():
    """The tool gives up by itself after its --timeout (a hang fails tool()'s deadline;
    no wall-clock bound here: a loaded machine stretches the interpreter's start-up)."""
    run = tool("--node", "/nobody/robust_equilibrium", "--timeout", "1", "0,0")
    assert run.returncode == 1
    assert "no node /nobody/robust_equilibrium answered within 1 s" in run.stderr
    assert "--node" in run.stderr and "Traceback" not in run.stderr


def test_a_refused_stance_file_is_reported(tmp_path, node):
    node_frame = node.engine.config.frame_id
    path = tmp_path / "odom.yaml"
    path.write_text("frame_id: odom\nrectangles:\n  - {centre: [0, 0, 0], size: [0.2, 0.1]}\n")
    run = tool("--stance", str(path))
    assert run.returncode == 1 and node_frame == "world"
    assert "refused this stance (status stance invalid)" in run.stderr, run.stderr


def test_command_line_mistakes_exit_2_without_ros(tmp_path):
    bad_com = tool("1,2,3,4")
    assert bad_com.returncode == 2 and "a CoM is X,Y or X,Y,Z" in bad_com.stderr
    nothing = tool()  # nothing to do
    assert nothing.returncode == 2 and "give CoMs" in nothing.stderr
    hidden = tmp_path / "no_matplotlib" / "matplotlib"
    hidden.mkdir(parents=True)
    (hidden / "__init__.py").write_text("raise ImportError('hidden by the test')\n")
    env = node_env(DOMAIN)
    # prepend, not replace: the tool must still import the package of the tree under test
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(hidden.parent), env.get("PYTHONPATH"))
                                        if p)
    run = tool("--plot", str(tmp_path / "x.png"), "0,0", env=env)
    assert run.returncode == 2 and "--plot needs matplotlib" in run.stderr
    assert not (tmp_path / "x.png").exists()


# ---------------------------------------------------------------- dynamic equilibrium

TRAJECTORY_FILE = ROOT / "config" / "com_trajectory.yaml"


def core_dynamic(stance, coms, accelerations):
    points, normals, tangents = stance
    return build_model(ContactSet(points, normals, tangents=tangents), "pp").check(
        coms, accelerations=accelerations)


def test_the_shipped_trajectory_file_parses():
    spec = load_trajectory(TRAJECTORY_FILE)
    assert spec.frame_id == "world" and spec.coms.shape == spec.accelerations.shape == (4, 3)
    assert not spec.accelerations[0].any() and spec.accelerations[3, 0] == 4.0


@pytest.mark.parametrize("document, words", [
    ({"points": []}, "'points' is empty"), ({"points": [{"acc": [0, 0, 0]}]}, "points[0]"),
    ({"points": [{"com": [0, 0]}]}, "points[0].com"),
    ({"points": [{"com": [0, 0, 1], "acc": [0, "x", 0]}]}, "points[0].acc"),
    ({"points": [{"com": [0, 0, float("nan")]}]}, "finite"), ([], "mapping")])
def test_bad_trajectory_files_name_the_entry(document, words):
    with pytest.raises(ValueError, match=re.escape(words)):
        parse_trajectory(document)


def test_accel_and_trajectory_answer_like_the_cores_dynamic_check(tmp_path, client):
    stance = biped_stance(step_length=0.1)
    header = client.publish_stance(*stance)
    client.wait_polygon(header)
    coms = np.array([[0.05, 0.0, 0.9], [0.15, 0.0, 0.9], [0.0, 0.05, 1.2]])
    picture = tmp_path / "accel.png"
    run = tool("--json", "--accel", "1.5,0,0.5", "0.05,0,0.9", "0.15,0,0.9", "0,0.05,1.2",
               "--plot", str(picture))
    assert run.returncode == 0, run.stderr
    answers = json.loads(run.stdout)
    expected = core_dynamic(stance, coms, np.tile([1.5, 0.0, 0.5], (3, 1)))
    assert [a["equilibrium"] for a in answers] == expected.equilibrium.tolist()
    np.testing.assert_allclose([a["margin"] for a in answers], expected.margin, atol=1e-12)
    data = picture.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert "no dynamic region" not in run.stderr, run.stderr
    spec = load_trajectory(TRAJECTORY_FILE)
    run = tool("--json", "--trajectory", str(TRAJECTORY_FILE))
    assert run.returncode == 0, run.stderr
    answers = json.loads(run.stdout)
    expected = core_dynamic(stance, spec.coms, spec.accelerations)
    assert [a["equilibrium"] for a in answers] == expected.equilibrium.tolist()
    assert expected.equilibrium.tolist() == [True, True, True, False]
    table = tool("--trajectory", str(TRAJECTORY_FILE))
    assert table.returncode == 0 and len(table.stdout.strip().splitlines()) == 2 + 4


def test_dynamic_command_line_mistakes_exit_2(tmp_path):
    bad = tool("--accel", "1,2", "0,0,0.9")
    assert bad.returncode == 2 and "an acceleration is AX,AY,AZ" in bad.stderr
    lonely = tool("--accel", "1,0,0")
    assert lonely.returncode == 2 and "--accel needs CoMs" in lonely.stderr
    path = tmp_path / "bad.yaml"
    path.write_text("points:\n  - {com: [0, 0]}\n")
    broken = tool("--trajectory", str(path))
    assert broken.returncode == 2 and "points[0].com" in broken.stderr


# ---------------------------------------------------------------- issue 15: signals, JSON,
# ---------------------------------------------------------------- no stance, ~/stance, plot

def strict_json(text: str):
    """json.loads that refuses NaN, Infinity and -Infinity (not JSON)."""
    def refuse(constant):
        raise AssertionError(f"{constant} is not JSON")
    return json.loads(text, parse_constant=refuse)


def test_json_is_strict_with_a_nan_and_an_infinite_com(client):
    client.wait_polygon(client.publish_stance(*biped_stance()))
    run = tool("--json", "nan,0", "0,inf,0.9", "0,0")
    assert run.returncode == 0, run.stderr
    answers = strict_json(run.stdout)
    assert [a["status"] for a in answers] == [Status.INVALID_COM, Status.INVALID_COM,
                                              Status.ANSWERED]
    assert answers[0]["x"] is None and answers[0]["y"] == 0.0
    assert answers[1]["y"] is None and answers[1]["z"] == 0.9
    assert answers[0]["margin"] is None and answers[1]["margin"] is None
    expected = core_check(biped_stance(), np.zeros((1, 3)))
    assert answers[2]["margin"] == pytest.approx(expected.margin[0], abs=1e-12)


def test_a_query_no_stance_answered_exits_3_saying_what_to_publish(ros):
    fresh = ros.add(EquilibriumNode(context=ros.context, namespace="/fresh"))
    try:
        run = tool("--node", "/fresh/robust_equilibrium", "0,0")
        assert run.returncode == 3, run.stderr
        assert "no stance" in run.stdout  # the answer is still printed
        assert "no stance yet" in run.stderr
        assert "/fresh/robust_equilibrium/contacts" in run.stderr
        assert "--stance config/biped_stance.yaml" in run.stderr
        json_run = tool("--json", "--node", "/fresh/robust_equilibrium", "0,0")
        assert json_run.returncode == 3
        assert strict_json(json_run.stdout)[0]["status"] == Status.NO_STANCE
    finally:
        ros.remove(fresh)


def test_stance_is_the_answering_stance_as_received_and_republished_on_change(ros, client,
                                                                              node):
    header = client.stamp()
    sent = cdr.encode_pose_array(header, contact_poses(*biped_stance(step_length=0.13)))
    client._contacts.publish(sent)
    client.wait_polygon(header)
    received = []
    listener = ros.add(rclpy.create_node("stance_listener", context=ros.context))
    entity(listener.create_subscription, PoseArray, "/robust_equilibrium/stance",
           received.append, latched_qos(), raw=True)
    try:
        wait_until(lambda: received, what="the latched ~/stance")  # a late joiner gets it
        assert bytes(received[-1]) == sent  # the very message, as received
        other = client.stamp()
        changed = cdr.encode_pose_array(other, contact_poses(*biped_stance(step_length=-0.1)))
        client._contacts.publish(changed)
        wait_until(lambda: bytes(received[-1]) == changed, what="the new stance")
        count = len(received)
        client._contacts.publish(changed)  # the same message again: nothing changes
        client.query(np.zeros((1, 3)))  # it has been handled (one executor, in order)
        assert len(received) == count
        assert node.engine.stance.header == other
    finally:
        ros.remove(listener)


def test_plot_draws_the_contacts_of_a_stance_another_tool_published(client, tmp_path):
    stance = biped_stance(step_length=0.05)
    header = client.publish_stance(*stance)
    client.wait_polygon(header)
    picture = tmp_path / "other.png"
    run = tool("0.02,0", "--plot", str(picture))
    assert run.returncode == 0, run.stderr
    assert (f"support polygon of stance {header.sec}.{header.nanosec:09d}, 8 contacts "
            "(the node's ~/stance), 1 CoM(s)") in run.stderr, run.stderr
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


class Silent:
    """A node that looks like the equilibrium node (its topics) but never answers."""

    def __init__(self, ros):
        self.queries = []
        self.node = ros.add(rclpy.create_node("robust_equilibrium", namespace="/silent",
                                              context=ros.context))
        entity(self.node.create_subscription, PoseArray, "~/query", self.queries.append,
               stream_qos(10), raw=True)
        entity(self.node.create_subscription, PoseArray, "~/contacts", lambda m: None,
               stream_qos(10), raw=True)
        entity(self.node.create_publisher, PointCloud2, "~/result", stream_qos(10))


def tool_process(*args):
    return spawn([str(TOOL), *args], env=node_env(DOMAIN), stdout=subprocess.PIPE,
                 stderr=subprocess.PIPE, text=True)


def stop_and_time(process, sig):
    """Send ``sig``; (exit code, stdout, stderr, seconds to exit)."""
    sent = time.monotonic()
    process.send_signal(sig)
    output, errors = process.communicate(timeout=20.0)
    return process.returncode, output, errors, time.monotonic() - sent


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signals_stop_every_mode(ros, node, client, sig):
    """SIGINT and SIGTERM end --watch and --latch with 0, a query waiting for a node that
    is not there or for an answer that does not come with 128 + the signal; all without
    a traceback. (How long each took is printed: the target is < 1 s.)"""
    silent = Silent(ros)
    times = {}
    try:
        cases = {
            "watch": (["--watch"], 0,
                      lambda: node._results.get_subscription_count() >= 2),
            "latch": (["--stance", str(BIPED_FILE), "--latch"], 0,
                      lambda: "holding" in "".join(lines)),
            "no node yet": (["--node", "/nobody/robust_equilibrium", "--timeout", "60",
                             "0,0"], 128 + sig,
                            lambda: any(n.startswith("equilibrium_query")
                                        for n in client.get_node_names())),
            "no answer yet": (["--node", "/silent/robust_equilibrium", "--timeout", "60",
                               "0,0"], 128 + sig, lambda: silent.queries),
        }
        for name, (args, expected_code, ready) in cases.items():
            silent.queries.clear()
            lines = []
            process = tool_process(*args)
            try:
                if name == "latch":
                    lines.append(process.stdout.readline())
                    lines.append(process.stdout.readline())
                wait_until(ready, timeout=30.0, what=f"{name}: the tool to be waiting")
                time.sleep(0.2)
                code, output, errors, seconds = stop_and_time(process, sig)
            finally:
                reap(process)
            times[name] = round(seconds, 3)
            assert code == expected_code, (name, code, errors)
            assert "Traceback" not in errors, (name, errors)
        print(f"{signal.Signals(sig).name}: seconds to exit {times}")
    finally:
        ros.remove(silent.node)


@pytest.mark.parametrize("argv", [
    ["--watch"], ["--wat"], ["--w", "--count", "3"], ["--stance", "s.yaml", "--latch"],
    ["--la", "--stance", "s.yaml"], ["0,0"], ["--timeout", "3", "0,0", "--json"],
    ["--stance", "s.yaml", "0.1,-0.2"], ["--forces", "0,0"], ["--accel", "1,0,0", "0,0,1"]])
def test_the_start_up_exit_code_rule_reads_the_modes_as_the_parser_does(argv):
    """The light entry point decides, without the parser (argparse's abbreviations
    included), whether a signal during start-up ends a --watch / --latch run (exit 0)."""
    options = build_parser().parse_args(coms_last(argv))
    assert ends_by_signal(argv) == (options.watch or options.latch)


#: moments [s] after the script's own signal handlers are in place (its first lines ran)
START_UP_MOMENTS = (0.0, 0.05, 0.2, 0.5)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_during_start_up_exits_like_a_signal_once_running(client, sig):
    """Ctrl-C or SIGTERM while the tool imports numpy, rclpy and the core, initializes,
    or waits for a node: 128 + the signal for a query, 0 for --watch; never a traceback,
    nothing left running. The tool is the console script as setup.py declares it."""
    cases = {"query": (["--node", "/nobody/robust_equilibrium", "--timeout", "60", "0,0"],
                       128 + sig),
             "watch": (["--watch"], 0)}
    for name, (args, expected_code) in cases.items():
        for moment in (*START_UP_MOMENTS, "ready"):
            process = spawn(console_script("equilibrium_query", *args), env=node_env(DOMAIN),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            try:
                wait_until(lambda: handles_signal(process.pid, signal.SIGTERM),
                           what="the script's signal handlers")
                if moment == "ready":  # its node in the graph: it waits (for a node, results)
                    wait_until(lambda: any(n.startswith("equilibrium_query")
                                           for n in client.get_node_names()),
                               what="the tool's node")
                else:
                    time.sleep(moment)
                process.send_signal(sig)
                output, errors = process.communicate(timeout=PATIENCE)
            finally:
                reap(process)
            assert process.returncode == expected_code, (name, moment, errors)
            assert "Traceback" not in errors and "KeyboardInterrupt" not in errors, (
                name, moment, errors)


def test_forces_prints_the_cores_contact_forces_of_each_balanced_com(client):
    """--forces: per CoM in equilibrium one line per contact, and 'forces' in --json: the
    core's contact_forces on the same stance; null for a CoM that is not balanced."""
    stance = biped_stance(step_length=0.1)
    header = client.publish_stance(*stance)
    client.wait_polygon(header)
    points, normals, tangents = stance
    model = build_model(ContactSet(points, normals, tangents=tangents), "pp")
    expected = model.contact_forces([0.05, 0.0, 0.9])
    answers = json.loads(tool("--json", "--forces", "0.05,0,0.9", "0.4,0").stdout)
    np.testing.assert_allclose(answers[0]["forces"], expected, atol=1e-9)
    assert answers[1]["forces"] is None and not answers[1]["equilibrium"]
    table = tool("--forces", "0.05,0,0.9", "0.4,0")
    assert table.returncode == 0, table.stderr
    lines = table.stdout.strip().splitlines()
    contact_lines = [line for line in lines if line.strip().startswith("contact ")]
    assert len(contact_lines) == len(points)
    for line, force in zip(contact_lines, expected):
        assert [float(v) for v in line.split()[3:6]] == pytest.approx(force, abs=1e-3)
