"""The node as a user starts it: ``equilibrium_node --ros-args --params-file ...``.

Parameters from the file, answers over DDS, refusal of a bad file, ``python -m`` and a
clean exit (code 0, no traceback) on SIGINT and on SIGTERM.
"""
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import rclpy
import yaml

from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.ros.engine import Status

from ros_fixtures import (DEFAULT_METHOD, PARAMS_FILE, PATIENCE, console_script, domain_id,
                          entity, get_parameters, handles_signal, node_env, node_process,
                          reap, spawn, stop, wait_until)
from ros_fixtures import run as run_process

DOMAIN = domain_id(__name__)


@pytest.fixture
def client(ros, request):
    client = ros.client(f"process_client_{abs(hash(request.node.name)) % 10**6}")
    yield client
    ros.remove(client)


def assert_clean_exit(code: int, output: str) -> None:
    assert code == 0, output
    assert "Traceback" not in output, output


def test_params_file_loaded_and_answers(client):
    process = node_process(DOMAIN, "-p", "mass:=61.5")
    try:
        client.wait_for_server()
        values = get_parameters(client, "frame_id", "generators_per_contact", "qos_depth",
                                "friction_coefficient", "mass", "method")
        expected = yaml.safe_load(PARAMS_FILE.read_text())["/**"][
            "ros__parameters"]
        for name in ("frame_id", "generators_per_contact", "qos_depth",
                     "friction_coefficient"):
            assert values[name] == expected[name]
        assert values["mass"] == 61.5  # the command line overrides the file
        assert values["method"] == DEFAULT_METHOD
        points, normals, tangents = biped_stance(step_length=0.1)
        client.wait_polygon(client.publish_stance(points, normals, tangents), 10.0)
        coms = np.random.default_rng(3).uniform(-0.3, 0.3, (30, 3))
        result = client.query(coms)
        core = build_model(ContactSet(points, normals, expected["friction_coefficient"], 61.5,
                                      tangents), method=values["method"]).check(coms)
        assert (result.points["status"] == Status.ANSWERED).all()
        np.testing.assert_array_equal(result.points["equilibrium"].astype(bool),
                                      core.equilibrium)
    finally:
        assert_clean_exit(*stop(process, signal.SIGINT))


def test_a_restarted_node_picks_up_the_transient_local_stance(client):
    points, normals, tangents = biped_stance(step_length=0.12)
    stance = client.publish_stance(points, normals, tangents)  # before any node exists
    for _ in range(2):  # start, then restart: the client does not publish the stance again
        process = node_process(DOMAIN)
        try:
            client.wait_for_server()
            client.wait_polygon(stance)
            assert (client.query(np.zeros((3, 3))).points["status"] == Status.ANSWERED).all()
        finally:
            assert_clean_exit(*stop(process, signal.SIGTERM))
        client.forget_polygons()


def test_sigterm_exits_cleanly_while_busy(client):
    process = node_process(DOMAIN)
    try:
        client.wait_for_server()
        points, normals, tangents = biped_stance()
        client.wait_polygon(client.publish_stance(points, normals, tangents), 10.0)
        for _ in range(50):  # queries in flight when the signal arrives
            client.send_query(np.zeros((100, 3)))
    finally:
        assert_clean_exit(*stop(process, signal.SIGTERM))


def test_python_dash_m_runs_the_node(client):
    process = spawn(
        [sys.executable, "-m", "robust_equilibrium_ros", "--ros-args", "--params-file",
         str(PARAMS_FILE), "-p", f"method:={DEFAULT_METHOD}"],
        env=node_env(DOMAIN), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        client.wait_for_server()
        points, normals, tangents = biped_stance()
        client.wait_polygon(client.publish_stance(points, normals, tangents), 10.0)
        assert (client.query(np.zeros((2, 3))).points["status"] == Status.ANSWERED).all()
    finally:
        assert_clean_exit(*stop(process, signal.SIGINT))


#: moments [s] after the script's own signal handlers are in place (its first lines ran)
#: at which a start-up is interrupted: the imports of numpy, scipy, rclpy, the core, then
#: rclpy.init and the node's set-up (~1 s on a quiet machine, more under load)
START_UP_MOMENTS = (0.0, 0.05, 0.2, 0.5)


def interrupt_start_up(command: list[str], sig: int, moment, client=None):
    """Start ``command`` (the node), send ``sig`` ``moment`` seconds after its handlers
    are installed (``"ready"``: once it answers ``client``); (exit code, output)."""
    process = spawn(command, env=node_env(DOMAIN), stdout=subprocess.PIPE,
                    stderr=subprocess.STDOUT, text=True)
    try:
        wait_until(lambda: handles_signal(process.pid, signal.SIGTERM),
                   what="the script's signal handlers")
        if moment == "ready":
            client.wait_for_server()
        else:
            time.sleep(moment)
        process.send_signal(sig)
        output, _ = process.communicate(timeout=PATIENCE)
    finally:
        reap(process)
    return process.returncode, output


NODE_COMMANDS = {
    "equilibrium_node": console_script("equilibrium_node", "--ros-args", "--params-file",
                                       str(PARAMS_FILE)),
    "python -m": [sys.executable, "-m", "robust_equilibrium_ros", "--ros-args",
                  "--params-file", str(PARAMS_FILE)],
}


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("program", NODE_COMMANDS)
def test_a_signal_at_any_moment_of_start_up_exits_0_without_a_traceback(client, program, sig):
    """Ctrl-C or SIGTERM while the node imports, initializes or once it answers: exit 0
    (what the node does when stopped), no traceback, no KeyboardInterrupt, nothing left
    running (conftest checks the run's processes)."""
    for moment in (*START_UP_MOMENTS, "ready"):
        code, output = interrupt_start_up(NODE_COMMANDS[program], sig, moment, client)
        assert code == 0, (moment, output)
        assert "Traceback" not in output and "KeyboardInterrupt" not in output, (moment,
                                                                                  output)


def test_bad_params_file_refused_with_the_reason(tmp_path):
    bad = yaml.safe_load(PARAMS_FILE.read_text())
    bad["/**"]["ros__parameters"]["friction_coefficient"] = -0.5
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(bad))
    process = node_process(DOMAIN, params_file=path)
    output, _ = process.communicate(timeout=30.0)
    assert process.returncode == 2
    assert "friction_coefficient" in output and "Traceback" not in output


# ---------------------------------------------------------------- stance QoS, both sides

PUBLISHER = r"""
import sys, time
import rclpy
from geometry_msgs.msg import PolygonStamped, PoseArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.ros import cdr
from robust_equilibrium_ros.ros.conversions import contact_poses
durability, mode, step, sec = sys.argv[1], sys.argv[2], float(sys.argv[3]), int(sys.argv[4])
rclpy.init()
node = rclpy.create_node("stance_publisher")
# as `ros2 topic pub` does: rclpy's default event callbacks (they print QoS warnings)
publisher = node.create_publisher(PoseArray, "/robust_equilibrium/contacts", QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE,
    durability=getattr(DurabilityPolicy, durability.upper())))
polygons = []
node.create_subscription(PolygonStamped, "/robust_equilibrium/support_polygon",
                         polygons.append, QoSProfile(
                             depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL))
executor = SingleThreadedExecutor()
executor.add_node(node)
deadline = time.monotonic() + 20.0
def waiting():  # as `ros2 topic pub` waits for a match (bare: for any subscription at all)
    if mode == "bare":
        return node.count_subscribers("/robust_equilibrium/contacts") == 0
    return publisher.get_subscription_count() == 0
while waiting() and time.monotonic() < deadline:
    executor.spin_once(timeout_sec=0.05)
data = cdr.encode_pose_array(cdr.Header(sec, 0, "world"),
                             contact_poses(*biped_stance(step_length=step)))
publisher.publish(data)
repeats = 0
if mode == "bare":
    deadline = time.monotonic() + 1.0          # the discovery event, then go
while time.monotonic() < deadline:
    executor.spin_once(timeout_sec=0.1)
    if mode == "keep" and repeats < 8:          # as `ros2 topic pub -r 10`
        publisher.publish(data)
        repeats += 1
    if any(p.header.stamp.sec == sec for p in polygons) and (mode == "once" or repeats >= 8):
        print("answered", flush=True)
        break
for _ in range(5):                              # late discovery events still get printed
    executor.spin_once(timeout_sec=0.1)
# an explicit shutdown, as `ros2 topic pub` ends: leaving it to the interpreter's exit
# once kept the process alive past its 60 s under load, after it had printed "answered"
executor.shutdown()
node.destroy_node()
rclpy.try_shutdown()
"""


def publish_stance_like_ros2_topic_pub(durability: str, mode: str, step: float, sec: int):
    """(exit code, stdout, stderr) of a stance publisher process of that QoS."""
    done = run_process([sys.executable, "-c", PUBLISHER, durability, mode, str(step),
                        str(sec)], env=node_env(DOMAIN), timeout=60.0)
    return done.returncode, done.stdout, done.stderr


KINDS = [("transient_local", "keep"), ("volatile", "keep"), ("transient_local", "once"),
         ("volatile", "once"), ("transient_local", "keep"), ("volatile", "once")]


def test_no_qos_warning_on_either_side_for_any_reliable_stance_publisher(ros):
    """Reliable stance publishers of both durabilities, kept up (repeating their stance)
    or publishing once, one after another: no 'incompatible QoS' line from any publisher
    or from the node, every stance answered; each new stance logs one line (INFO, or
    DEBUG within a second of the last INFO one: engine.STANCE_INFO_INTERVAL), its
    repetitions DEBUG lines only."""
    process = node_process(DOMAIN, "--log-level", "robust_equilibrium:=debug")
    try:
        for index, (durability, mode) in enumerate(KINDS):
            code, output, errors = publish_stance_like_ros2_topic_pub(
                durability, mode, 0.02 * index, 1000 + index)
            assert code == 0 and "answered" in output, (durability, mode, errors)
            assert "incompatible QoS" not in errors, (durability, mode, errors)
    finally:
        code, log = stop(process, signal.SIGTERM)
    assert code == 0, log
    assert "incompatible" not in log and "[WARN]" not in log, log
    for index, (durability, mode) in enumerate(KINDS):
        name = f"stance {1000 + index}.000000000"
        lines = [line for line in log.splitlines() if f"{name}: 8 contacts" in line]
        assert len(lines) == 1, (name, log)
        assert "[INFO]" in lines[0] or (index and "[DEBUG]" in lines[0]), (name, log)
        if mode == "keep":
            assert f"{name}: the same message again" in log


def test_the_qos_check_sees_a_warning_when_there_is_one(ros):
    """Control: with a transient-local subscription on ~/contacts (what the node used
    to keep all the time) a volatile publisher does print the warning that the test
    above looks for."""
    from geometry_msgs.msg import PoseArray
    from robust_equilibrium_ros.ros.node import latched_qos
    listener = ros.add(rclpy.create_node("latched_listener", context=ros.context))
    entity(listener.create_subscription, PoseArray, "/robust_equilibrium/contacts",
           lambda message: None, latched_qos())
    try:
        code, output, errors = publish_stance_like_ros2_topic_pub("volatile", "bare", 0.0, 7)
    finally:
        ros.remove(listener)
    assert "incompatible QoS" in errors and "DURABILITY" in errors, errors
