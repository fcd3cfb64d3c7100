"""Launch-free harness for the node tests: in-process and subprocess, real DDS, localhost.

Every module gets its own ROS_DOMAIN_ID (derived from the pid and a per-module slot), and
discovery stays on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST), so concurrent
test runs and other machines never see each other.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import rclpy  # noqa: E402
from rcl_interfaces.srv import (GetParameters, SetParameters,  # noqa: E402
                                SetParametersAtomically)
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from robust_equilibrium_ros.ros.demo_client import EquilibriumClient  # noqa: E402
from robust_equilibrium_ros.ros.node import EquilibriumNode  # noqa: E402
from robust_equilibrium_ros.ros.params import NodeConfig  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PARAMS_FILE = ROOT / "config" / "params.yaml"
NODE_EXECUTABLE = Path(sys.executable).parent / "equilibrium_node"
#: one slot per test module that talks DDS (domain = base + slot)
DOMAIN_SLOTS = {"test_ros_node": 0, "test_ros_process": 1, "test_ros_params": 2,
                "test_ros_colcon": 3, "test_ros_hardening": 4, "test_ros_fuzz": 5,
                "test_ros_faults": 6, "test_ros_query_tool": 7, "test_ros_usability": 8}
_SLOT_STRIDE = 10  # > max slot: runs with other pids get other domains
DEFAULT_METHOD = NodeConfig().method  # the node's default (pp)


def domain_id(module: str) -> int:
    """A ROS_DOMAIN_ID in 1..100 for ``module``, distinct between the modules of a run."""
    base = (os.getpid() % (100 // _SLOT_STRIDE)) * _SLOT_STRIDE
    return 1 + base + DOMAIN_SLOTS[module.rsplit(".", 1)[-1]]


class Ros:
    """An rclpy context on ``domain`` with an executor spinning on a thread."""

    def __init__(self, domain: int):
        self.domain = domain
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.executor = SingleThreadedExecutor(context=self.context)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        try:
            while self.context.ok():
                self.executor.spin_once(timeout_sec=0.1)
        except ExternalShutdownException:
            pass
        except Exception:  # RCLError "context is not valid": close() raced the wait set
            if self.context.ok():
                raise

    def add(self, node):
        self.executor.add_node(node)
        return node

    def client(self, name: str = "test_client", **kwargs) -> EquilibriumClient:
        return self.add(EquilibriumClient(name, context=self.context, **kwargs))

    def close(self) -> None:
        for node in self.executor.get_nodes():
            self.executor.remove_node(node)
            node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        self._thread.join(5.0)
        self.executor.shutdown(timeout_sec=1.0)


def in_process_node(ros: Ros, **overrides) -> EquilibriumNode:
    """The node inside this process, parameters from the defaults plus ``overrides``."""
    overrides.setdefault("method", DEFAULT_METHOD)
    return ros.add(EquilibriumNode(
        context=ros.context,
        parameter_overrides=[Parameter(name, value=value) for name, value in overrides.items()]))


def node_process(domain: int, *extra_args: str, params_file: Path | None = PARAMS_FILE,
                 method: str | None = None) -> subprocess.Popen:
    """``equilibrium_node --ros-args --params-file config/params.yaml`` as a user starts it."""
    command = [str(NODE_EXECUTABLE), "--ros-args"]
    if params_file is not None:
        command += ["--params-file", str(params_file)]
    if method:
        command += ["-p", f"method:={method}"]
    command += list(extra_args)
    return subprocess.Popen(command, env=node_env(domain), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def node_env(domain: int) -> dict:
    """This process's environment on ``domain``, discovery on localhost only."""
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                PYTHONUNBUFFERED="1")


def stop(process: subprocess.Popen, sig=signal.SIGINT, timeout: float = 10.0) -> tuple[int, str]:
    """Send ``sig``; returns (exit code, output). Kills (and fails later) on a hang."""
    if process.poll() is None:
        process.send_signal(sig)
    try:
        output, _ = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        output, _ = process.communicate()
        return -999, output
    return process.returncode, output


def call(node, service_type, name: str, request, timeout: float = 5.0):
    """Call a service from a node spun elsewhere; returns the response."""
    client = node.create_client(service_type, name)
    try:
        if not client.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"service {name} not available")
        future = client.call_async(request)
        deadline = time.monotonic() + timeout
        while not future.done():
            if time.monotonic() > deadline:
                raise TimeoutError(f"service {name} did not answer")
            time.sleep(0.005)
        return future.result()
    finally:
        node.destroy_client(client)


def set_parameters(node, server: str = "/robust_equilibrium", atomic: bool = False,
                   **values):
    """Set parameters of the server node through ROS; returns the SetParametersResults
    (one per parameter; one for all when ``atomic``)."""
    parameters = [Parameter(name, value=value).to_parameter_msg()
                  for name, value in values.items()]
    if atomic:
        request = SetParametersAtomically.Request(parameters=parameters)
        return [call(node, SetParametersAtomically, f"{server}/set_parameters_atomically",
                     request).result]
    request = SetParameters.Request(parameters=parameters)
    return call(node, SetParameters, f"{server}/set_parameters", request).results


def get_parameters(node, *names: str, server: str = "/robust_equilibrium") -> dict:
    response = call(node, GetParameters, f"{server}/get_parameters",
                    GetParameters.Request(names=list(names)))
    return {name: Parameter.from_parameter_msg(
        type("P", (), {"name": name, "value": value})()).value
        for name, value in zip(names, response.values)}


def wait_until(predicate, timeout: float = 20.0, what: str = "condition") -> None:
    """Poll ``predicate`` every 10 ms until it holds; AssertionError after ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.01)
