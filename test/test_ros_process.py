"""The node as a user starts it: ``equilibrium_node --ros-args --params-file ...``.

Parameters from the file, answers over DDS, refusal of a bad file, ``python -m`` and a
clean exit (code 0, no traceback) on SIGINT and on SIGTERM.
"""
import signal
import subprocess
import sys

import numpy as np
import pytest
import yaml

from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.ros.engine import Status

from ros_fixtures import (DEFAULT_METHOD, PARAMS_FILE, domain_id, get_parameters,
                          node_env, node_process, spawn, stop)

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
        client.wait_for_server(20.0)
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
            client.wait_for_server(20.0)
            client.wait_polygon(stance, 10.0)
            assert (client.query(np.zeros((3, 3))).points["status"] == Status.ANSWERED).all()
        finally:
            assert_clean_exit(*stop(process, signal.SIGTERM))
        client.forget_polygons()


def test_sigterm_exits_cleanly_while_busy(client):
    process = node_process(DOMAIN)
    try:
        client.wait_for_server(20.0)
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
        client.wait_for_server(20.0)
        points, normals, tangents = biped_stance()
        client.wait_polygon(client.publish_stance(points, normals, tangents), 10.0)
        assert (client.query(np.zeros((2, 3))).points["status"] == Status.ANSWERED).all()
    finally:
        assert_clean_exit(*stop(process, signal.SIGINT))


def test_bad_params_file_refused_with_the_reason(tmp_path):
    bad = yaml.safe_load(PARAMS_FILE.read_text())
    bad["/**"]["ros__parameters"]["friction_coefficient"] = -0.5
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(bad))
    process = node_process(DOMAIN, params_file=path)
    output, _ = process.communicate(timeout=30.0)
    assert process.returncode == 2
    assert "friction_coefficient" in output and "Traceback" not in output
