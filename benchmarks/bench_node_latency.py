#!/usr/bin/env python3
"""Round-trip latency of the equilibrium node against a raw echo node, and the cost of the
first query on a new stance per method.

Round trip = client publishes a serialized CoM batch -> the server answers -> the client
has the answer's bytes (matched by header stamp). Four processes: this client and three
servers, all alive for the whole run and queried one at a time, back to back per case:

- ``echo``: a Python node with a raw subscription that publishes the query bytes back
  (the transport floor of a round trip: DDS + rclpy + one Python callback + a publish);
- ``node``: ``equilibrium_node --ros-args --params-file config/params.yaml``;
- ``sink``: a Python node that subscribes the same topic raw with the same QoS and does
  nothing (the transport's receive floor; no round trip, only its CPU per message).

Each server's CPU per message = user+system CPU time of its process over the case / the
messages sent. ``--method pp,ipr`` measures each method in turn (new servers per method).

Usage:
    python -m benchmarks.bench_node_latency            # 60 s per case, writes results
    python -m benchmarks.bench_node_latency --short    # 3 s per case, quick sanity run
    python -m benchmarks.bench_node_latency --first-query-only
    python -m benchmarks.bench_node_latency --method pp,ipr --cases 100@1000,1000@1000,100@100
    python -m benchmarks.bench_node_latency --method pp,pp+report_force_margin:=true \
        --cases 100@1000 --no-first-query --output node_latency_force_margin
    python -m benchmarks.bench_node_latency --method pp --cases 100@1000 --duration 10 \
        --repeats 5 --no-first-query --output node_latency_pp_1khz   # medians of 5 rounds
    python -m benchmarks.bench_node_latency --idle --duration 10 --repeats 5   # no traffic
    python benchmarks/bench_node_latency.py --stance [--tree /tmp/older_checkout]
Results: benchmarks/results/node_latency.md (and .json); --stance: node_stance.md (.json).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(30 + os.getpid() % 60))

import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from geometry_msgs.msg import PoseArray  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import PointCloud2  # noqa: E402

from robust_equilibrium_ros import available_methods  # noqa: E402
from robust_equilibrium_ros.ros import cdr  # noqa: E402
from robust_equilibrium_ros.examples import biped_stance  # noqa: E402
from robust_equilibrium_ros.ros.conversions import contact_poses  # noqa: E402
from robust_equilibrium_ros.ros.engine import EquilibriumEngine  # noqa: E402
from robust_equilibrium_ros.ros.client import stream_qos  # noqa: E402
from robust_equilibrium_ros.ros.params import NodeConfig  # noqa: E402

from benchmarks.client import (NODE_NAMESPACE, BenchClient, arrival, com_poses,  # noqa: E402
                               serve_until_shutdown, wait_round_trips)
from benchmarks.common import module_command, paced_ticks  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results"
QOS_DEPTH = 1000
BIN = Path(sys.executable).parent
NODE_LOG = os.environ.get("BENCH_NODE_LOG")  # a file for the node's stderr (default: none)


# --------------------------------------------------------------------------- echo server

def serve_echo(executor_kind: str, ros_args: list[str], spin_style: str = "spin_once") -> None:
    """The raw echo node: ~/query bytes back on ~/echo, nothing else.

    ``spin_style`` ``spin`` uses ``executor.spin()`` (for --executors), else the node's
    ``spin_once`` loop."""
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    rclpy.init(args=ros_args)
    node = Node("echo")
    echo = node.create_publisher(PoseArray, "~/echo", stream_qos(QOS_DEPTH))
    node.create_subscription(PoseArray, "~/query", echo.publish, stream_qos(QOS_DEPTH),
                             raw=True)
    serve_until_shutdown(node, executor_kind, spin_style)


def serve_sink(executor_kind: str, ros_args: list[str]) -> None:
    """The raw sink node: subscribes ~/query like the echo and the node do, and does
    nothing with the bytes (it counts them, printed at exit)."""
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    rclpy.init(args=ros_args)
    node = Node("sink")
    received = [0]

    def sink(_data: bytes, received=received) -> None:
        received[0] += 1

    node.create_subscription(PoseArray, "~/query", sink, stream_qos(QOS_DEPTH), raw=True)
    serve_until_shutdown(node, executor_kind)
    print(json.dumps({"sink_received": received[0]}), flush=True)


# --------------------------------------------------------------------------- client

ECHO_NAMESPACE = "/latency_echo"
SINK_NAMESPACE = "/latency_sink"
SERVERS = ("echo", "node", "sink")  # the order of the targets and the server processes


class LatencyClient(BenchClient):
    """Publishes paced batches to one target at a time; records each round trip by stamp."""

    def __init__(self):
        super().__init__("latency_client", NODE_NAMESPACE)
        self.add_target("echo", ECHO_NAMESPACE, "echo", PoseArray, self.on_result, QOS_DEPTH)
        self.add_target("node", NODE_NAMESPACE, "result", PointCloud2, self.on_cloud,
                        QOS_DEPTH)
        self.add_target("sink", SINK_NAMESPACE, None, None, None, QOS_DEPTH)
        self.sent: dict[int, float] = {}
        self.received: dict[int, float] = {}
        self.statuses: set[int] = set()

    def on_result(self, data: bytes) -> None:
        now, stamp_ns = arrival(data)
        self.received[stamp_ns] = now

    def on_cloud(self, data: bytes) -> None:
        self.on_result(data)
        if len(self.received) % 97 == 1:  # sample: every answer should be status 0
            self.statuses.update(cdr.decode_result_cloud(data).points["status"].tolist())

    def run(self, target: str, coms: np.ndarray, rate: float, duration: float,
            counter: list) -> dict:
        """Publish ``rate`` batches per second for ``duration`` s to ``target``; collect."""
        self.sent.clear()
        self.received.clear()
        period = 1.0 / rate
        poses = com_poses(coms)
        start = time.perf_counter()
        next_time = start
        while next_time - start < duration:
            delay = next_time - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            counter[0] += 1
            self.sent[counter[0]] = self.publish_query(target, counter[0], poses)
            next_time += period
        achieved = len(self.sent) / (time.perf_counter() - start)
        if self.targets[target].results is None:  # the sink answers nothing
            time.sleep(0.5)  # let it take the last queries before its CPU is read
            return {"sent": len(self.sent), "lost": None, "rate_achieved": round(achieved, 1),
                    "p50_ms": None, "p99_ms": None, "max_ms": None}
        return wait_round_trips(self.sent, self.received, achieved)


def split_variant(method: str | None) -> tuple[str | None, list[str]]:
    """``--method`` entries may carry node parameters after '+':
    ``pp+report_force_margin:=true`` -> ("pp", ["report_force_margin:=true"])."""
    if not method:
        return method, []
    name, *extras = method.split("+")
    return name or None, extras


def variant_config(method: str | None, **fixed) -> NodeConfig:
    """The NodeConfig of a ``--method`` entry (its '+' parameters parsed as YAML would)."""
    name, extras = split_variant(method)
    values = dict(fixed, method=name or NodeConfig().method)
    for extra in extras:
        key, value = extra.split(":=", 1)
        default = getattr(NodeConfig(), key)
        values[key] = (value.lower() == "true") if isinstance(default, bool) \
            else type(default)(value)
    return NodeConfig(**values)


def start_servers(executor_kind: str, method: str | None) -> list[subprocess.Popen]:
    """The echo node, equilibrium_node (started like a user would) and the sink node, all
    kept alive so that each case measures them back to back under the same machine load."""
    echo = module_command(__file__, "--serve-echo", "--executor", executor_kind,
                          "--ros-args", "-r", f"__node:={ECHO_NAMESPACE[1:]}")
    sink = module_command(__file__, "--serve-sink", "--executor", executor_kind,
                          "--ros-args", "-r", f"__node:={SINK_NAMESPACE[1:]}")
    node = [str(BIN / "equilibrium_node"), "--ros-args", "--params-file",
            str(ROOT / "config" / "params.yaml"), "-p", f"executor:={executor_kind}",
            "-p", f"qos_depth:={QOS_DEPTH}", "-p", "max_batch_size:=100000"]
    method, extras = split_variant(method)
    if method:
        node += ["-p", f"method:={method}"]
    for extra in extras:
        node += ["-p", extra]
    log = open(NODE_LOG, "a") if NODE_LOG else subprocess.DEVNULL  # noqa: SIM115
    return [subprocess.Popen(command, stdout=subprocess.PIPE if name == "sink"
                             else subprocess.DEVNULL,
                             stderr=log if name == "node" else subprocess.DEVNULL, text=True,
                             cwd=ROOT)
            for name, command in zip(SERVERS, (echo, node, sink))]


def cpu_seconds(pid: int) -> float:
    """User + system CPU time [s] of a process so far (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def stop_server(process: subprocess.Popen) -> int:
    process.send_signal(signal.SIGINT)
    try:
        return process.wait(10)
    except subprocess.TimeoutExpired:
        process.kill()
        return process.wait()


def client_on_a_stance(executor_kind: str) -> LatencyClient:
    """The benchmark's client, spinning, matched with the servers, after publishing the
    biped stance (transient local) that the node answers on."""
    client = LatencyClient()
    client.spin_in_background(executor_kind)
    client.wait_matched()
    client.publish_stance(*biped_stance(step_length=0.1), stamp_ns=1_000_000_000)
    return client


def measure_latency(cases, duration: float, executor_kind: str, method: str | None,
                    repeats: int = 1):
    """Each case on each server, ``repeats`` times: echo, node, sink, then sink, node,
    echo, and so on (the node next to the echo in every round), each row tagged with
    its round."""
    servers = start_servers(executor_kind, method)
    rows = []
    rclpy.init()
    try:
        client = client_on_a_stance(executor_kind)
        rng = np.random.default_rng(0)
        counter = [10_000_000_000]
        idle = {name: [0.0, 0.0] for name in SERVERS}  # [CPU s, wall s] while not queried
        warm_up = {target: client.run(target, rng.uniform(-0.3, 0.3, (100, 3)), 200, 1.0,
                                      counter)["sent"] for target in client.targets}
        batches = [(case, np.column_stack([rng.uniform(-0.3, 0.3, (case[0], 2)),
                                           np.full(case[0], 0.9)])) for case in cases]
        for number, ((batch, rate), coms) in ((n, b) for n in range(repeats) for b in batches):
            order = list(zip(client.targets, servers))
            for target, server in order if number % 2 == 0 else order[::-1]:
                load, cpu_before = os.getloadavg()[0], cpu_seconds(server.pid)
                others = {name: cpu_seconds(other.pid) for name, other
                          in zip(SERVERS, servers) if other is not server}
                case_started = time.monotonic()
                row = {"target": target, "method": method or NodeConfig().method,
                       "batch": batch, "rate_hz": rate, "round": number,
                       "load_avg_1min": round(load, 2),
                       **client.run(target, coms, rate, duration, counter)}
                # CPU per query barely depends on what else loads the machine
                row["server_cpu_us_per_query"] = round(
                    (cpu_seconds(server.pid) - cpu_before) / row["sent"] * 1e6, 1)
                case_seconds = time.monotonic() - case_started
                for name, other in zip(SERVERS, servers):  # the others idle meanwhile
                    if name in others:
                        idle[name][0] += cpu_seconds(other.pid) - others[name]
                        idle[name][1] += case_seconds
                if target == "node" and client.statuses - {0}:
                    row["non_zero_status"] = sorted(client.statuses - {0})
                client.statuses.clear()
                print(json.dumps(row), flush=True)
                rows.append(row)
    finally:
        rclpy.try_shutdown()
        exits = [stop_server(server) for server in servers]
    print(f"server exit codes {SERVERS}: {exits}", flush=True)
    sent = sum(row["sent"] for row in rows if row["target"] == "sink") + warm_up["sink"]
    output = servers[-1].stdout.read() if servers[-1].stdout else ""
    received = [json.loads(line)["sink_received"] for line in output.splitlines()
                if line.startswith("{")]
    for row in rows:  # idle CPU [ms per s]: timers, parameter services, executor waits
        row["server_idle_cpu_ms_per_s"] = round(
            idle[row["target"]][0] / max(idle[row["target"]][1], 1e-9) * 1e3, 2)
    for row in rows:  # the sink's counts include its warm-up
        if row["target"] == "sink":
            row["sink_received_total"] = received[0] if received else None
            row["sink_sent_total"] = sent
    return rows


# --------------------------------------------------------------------------- idle

def thread_cpu_seconds(pid: int) -> float:
    """CPU time [s] of all threads of a process so far, at nanosecond resolution
    (/proc/<pid>/task/*/schedstat: user + system time on a CPU)."""
    total = 0
    for task in os.listdir(f"/proc/{pid}/task"):
        try:
            total += int(Path(f"/proc/{pid}/task/{task}/schedstat").read_text().split()[0])
        except (OSError, ValueError, IndexError):  # a thread that just ended
            pass
    return total * 1e-9


def measure_idle(seconds: float, rounds: int, executor_kind: str) -> list[dict]:
    """The three servers with no traffic at all, the node on a stance from a transient-
    local publisher (its usual state): each server's CPU [ms/s] over ``rounds`` windows
    of ``seconds``, all three in the same windows."""
    servers = start_servers(executor_kind, None)
    rows = []
    rclpy.init()
    try:
        _client = client_on_a_stance(executor_kind)  # held: the stance's publisher
        time.sleep(3.0)  # the stance's outputs, discovery's late events
        for number in range(rounds):
            before = [thread_cpu_seconds(server.pid) for server in servers]
            started, load = time.monotonic(), os.getloadavg()[0]
            time.sleep(seconds)
            elapsed = time.monotonic() - started
            rows.append({"round": number, "seconds": round(elapsed, 2),
                         "load_avg_1min": round(load, 2),
                         **{name: round((thread_cpu_seconds(server.pid) - cpu) / elapsed * 1e3,
                                        3)
                            for name, server, cpu in zip(SERVERS, servers, before)}})
            print(json.dumps(rows[-1]), flush=True)
    finally:
        rclpy.try_shutdown()
        for server in servers:
            stop_server(server)
    return rows


def idle_report(rows: list[dict], command: str) -> list[str]:
    lines = ["# Idle CPU of the node and the raw echo", "",
             f"Command: `python {command}`. The servers of the latency benchmark (echo, "
             "equilibrium_node with config/params.yaml, sink) with no query at all, the node "
             "on a stance from the client's transient-local publisher; CPU [ms per s] of all "
             "threads of each process (/proc/<pid>/task/*/schedstat), the three in the same "
             "windows. 1 ms/s is 1 µs per message at 1 kHz.", "",
             "| round | seconds | node | echo | sink | node - echo | load |",
             "|---|---|---|---|---|---|---|"]
    for row in rows:
        lines.append(f"| {row['round']} | {row['seconds']} | {row['node']} | {row['echo']} | "
                     f"{row['sink']} | {row['node'] - row['echo']:.3f} | "
                     f"{row['load_avg_1min']} |")
    medians = {name: float(np.median([row[name] for row in rows])) for name in SERVERS}
    lines.append(f"| median | | {medians['node']:.3f} | {medians['echo']:.3f} | "
                 f"{medians['sink']:.3f} | {medians['node'] - medians['echo']:.3f} | |")
    return lines


# --------------------------------------------------------------------------- executors

def compare_executors(seconds: float = 3.0) -> list[dict]:
    """Echo servers with each executor and spin style: delivered share and CPU/message at
    1 kHz x 100 CoMs (the EventsExecutor's spin() reportedly delivered nothing)."""
    rows = []
    for kind, style in (("single_threaded", "spin"), ("single_threaded", "spin_once"),
                        ("events", "spin"), ("events", "spin_once")):
        server = subprocess.Popen(
            module_command(__file__, "--serve-echo", "--executor", kind, "--spin-style",
                           style, "--ros-args", "-r", f"__node:={ECHO_NAMESPACE[1:]}"),
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
        rclpy.init()
        try:
            client = LatencyClient()
            client.spin_in_background("single_threaded")
            deadline = time.monotonic() + 20
            while not client.targets["echo"].matched() and time.monotonic() < deadline:
                time.sleep(0.05)
            before = cpu_seconds(server.pid)
            row = client.run("echo", np.zeros((100, 3)), 1000, seconds, [10_000_000_000])
            rows.append({"executor": kind, "spin": style, "sent": row["sent"],
                         "delivered": row["sent"] - row["lost"],
                         "cpu_us_per_message": round(
                             (cpu_seconds(server.pid) - before) / row["sent"] * 1e6, 1)})
            print(json.dumps(rows[-1]), flush=True)
        finally:
            rclpy.try_shutdown()
            server.send_signal(signal.SIGTERM)
            try:
                server.wait(5)
            except subprocess.TimeoutExpired:  # executor.spin() ignores a Python handler
                server.kill()
                server.wait()
    return rows


# --------------------------------------------------------------------------- conversions

def conversion_costs(repeats: int = 200) -> list[dict]:
    """Why the node decodes raw bytes: rclpy message objects vs ros/cdr.py, per message."""
    from rclpy.serialization import deserialize_message, serialize_message
    from geometry_msgs.msg import Pose
    from sensor_msgs.msg import PointField

    def per_call(function) -> float:
        function()
        started = time.perf_counter()
        for _ in range(repeats):
            function()
        return (time.perf_counter() - started) / repeats * 1e6

    rows = []
    for n in (1, 100, 1000):
        message = PoseArray(poses=[Pose() for _ in range(n)])
        message.header.frame_id = "world"
        data = serialize_message(message)
        coms, flags, margin = np.zeros((n, 3)), np.zeros(n, bool), np.zeros(n)
        status = np.zeros(n, np.uint8)

        def rclpy_decode():
            poses = deserialize_message(data, PoseArray).poses
            return np.array([[p.position.x, p.position.y, p.position.z] for p in poses])

        def rclpy_encode():
            cloud = PointCloud2(height=1, width=n, point_step=cdr.RESULT_POINT_STEP,
                                fields=[PointField(name=f[0], offset=f[1], datatype=f[2],
                                                   count=1) for f in cdr.RESULT_FIELDS])
            points = np.zeros(n, dtype=cdr.RESULT_DTYPE)
            points["x"], points["margin"] = coms[:, 0], margin
            cloud.data = points.tobytes()
            return serialize_message(cloud)

        rows.append({"poses": n, "rclpy_decode_us": per_call(rclpy_decode),
                     "cdr_decode_us": per_call(lambda: cdr.decode_pose_array(data).positions),
                     "rclpy_encode_us": per_call(rclpy_encode),
                     "cdr_encode_us": per_call(lambda: cdr.encode_result_cloud(
                         cdr.Header(), coms, flags, margin, status))})
        print(json.dumps(rows[-1]), flush=True)
    return rows


# --------------------------------------------------------------------------- first query

def first_query_costs(stances: int = 30, batch: int = 100) -> list[dict]:
    """What the node's single thread spends on a new stance: contacts callback (validate +
    build the model) and the first query of ``batch`` CoMs, versus a repeated query."""
    rng = np.random.default_rng(1)
    rows = []
    for method in available_methods():
        engine = EquilibriumEngine(NodeConfig(method=method, cache_size=1000))
        build, first, steady, revisit, revisit_first = [], [], [], [], []
        seen = []
        for index in range(stances):
            points, normals, tangents = biped_stance(step_length=rng.uniform(-0.3, 0.3),
                                                     stance_width=rng.uniform(0.15, 0.35))
            contacts = cdr.encode_pose_array(cdr.Header(index + 1, 0, "world"),
                                             contact_poses(points, normals, tangents))
            coms = np.column_stack([rng.uniform(-0.4, 0.4, (batch, 2)), np.full(batch, 0.9)])
            query = cdr.encode_pose_array(cdr.Header(0, index, "world"), coms)
            started = time.perf_counter()
            engine.on_contacts(contacts)
            built = time.perf_counter()
            engine.on_query(query)
            answered = time.perf_counter()
            engine.on_query(query)
            steady.append(time.perf_counter() - answered)
            build.append(built - started)
            first.append(answered - built)
            seen.append((contacts, query))
        for index, (contacts, query) in enumerate(seen):  # back to a stance: a cache hit
            # same poses, new stamp: a new stance message whose model is in the cache
            header = cdr.Header(stances + index + 1, 0, "world")
            contacts = cdr.encode_pose_array(header, cdr.decode_pose_array(contacts).poses)
            started = time.perf_counter()
            engine.on_contacts(contacts)
            built = time.perf_counter()
            engine.on_query(query)
            revisit.append(built - started)
            revisit_first.append(time.perf_counter() - built)
        build, first, steady, revisit, revisit_first = (
            np.array(v) * 1e3 for v in (build, first, steady, revisit, revisit_first))
        rows.append({"method": method, "stances": stances, "batch": batch,
                     "stance_ms_p50": float(np.median(build)), "stance_ms_max": float(build.max()),
                     "first_query_ms_p50": float(np.median(first)),
                     "first_query_ms_max": float(first.max()),
                     "steady_query_ms_p50": float(np.median(steady)),
                     "revisit_stance_ms_p50": float(np.median(revisit)),
                     "revisit_first_query_ms_p50": float(np.median(revisit_first)),
                     "first_over_repeated": float(np.median(first / steady)),
                     "stance_and_first_over_repeated": float(np.median((build + first)
                                                                       / steady)),
                     "revisit_and_first_over_repeated": float(np.median(
                         (revisit + revisit_first) / steady))})
        print(json.dumps(rows[-1]), flush=True)
    return rows


# --------------------------------------------------------------------------- stance path

def random_stances(count: int, seed: int = 7) -> list[tuple]:
    """``count`` distinct biped stances (points, normals, tangents): steps and widths."""
    rng = np.random.default_rng(seed)
    return [biped_stance(step_length=rng.uniform(-0.3, 0.3),
                         stance_width=rng.uniform(0.15, 0.35)) for _ in range(count)]


class SwitchClient(BenchClient):
    """Queries the node only; records each round trip and the stance that answered it."""

    def __init__(self):
        super().__init__("stance_switch_client", NODE_NAMESPACE)
        self.add_target("node", NODE_NAMESPACE, "result", PointCloud2, self.on_cloud,
                        QOS_DEPTH)
        self.received: dict[int, float] = {}
        self.answered_on: dict[int, int] = {}

    def on_cloud(self, data: bytes) -> None:
        now, stamp_ns = arrival(data)
        self.received[stamp_ns] = now
        points = cdr.decode_result_cloud(data).points
        if len(points):
            self.answered_on[stamp_ns] = (int(points["stance_sec"][0]) * 1_000_000_000
                                          + int(points["stance_nanosec"][0]))


def stance_switch(queries: int = 1000, rate: float = 100.0, batch: int = 100,
                  executor_kind: str = "events", tree: str = str(ROOT)) -> dict:
    """A real client at ``rate`` Hz: every other query is sent right after a new stance
    (a distinct one: a cache miss), the others on the unchanged stance; round trips [ms]
    of both kinds, and how many of the first kind the new stance answered. The node runs
    the package of ``tree``."""
    node = subprocess.Popen(
        [str(BIN / "equilibrium_node"), "--ros-args", "--params-file",
         str(ROOT / "config" / "params.yaml"), "-p", f"executor:={executor_kind}",
         "-p", f"qos_depth:={QOS_DEPTH}"], env=dict(os.environ, PYTHONPATH=tree),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rclpy.init()
    try:
        client = SwitchClient()
        client.spin_in_background(executor_kind)
        client.wait_matched(contacts=True, alive=lambda: node.poll() is None,
                            what="equilibrium_node")
        stances = random_stances(queries // 2 + 1, seed=11)
        client.publish_stance(*stances[0], stamp_ns=1_000_000_000)
        time.sleep(1.0)  # the first stance's polygon, the interpreter warm
        rng = np.random.default_rng(3)
        coms = com_poses(np.column_stack([rng.uniform(-0.2, 0.2, (batch, 2)),
                                          np.full(batch, 0.9)]))
        sent, after_stance, stance_of = {}, set(), {}
        cpu_before = cpu_seconds(node.pid)
        stamp = 10_000_000_000
        for index in paced_ticks(queries, rate):
            stamp += 1
            if index % 2:
                stance_stamp = 2_000_000_000 + index
                client.publish_stance(*stances[index // 2 + 1], stamp_ns=stance_stamp)
                after_stance.add(stamp)
                stance_of[stamp] = stance_stamp
            sent[stamp] = client.publish_query("node", stamp, coms)
        load = os.getloadavg()[0]
        summary = wait_round_trips(sent, client.received, rate)
        # the node process's CPU (every thread: DDS, executor, callbacks) per pair of a
        # new stance and two queries
        node_cpu_us = (cpu_seconds(node.pid) - cpu_before) / (queries / 2) * 1e6
        trips = {key: (client.received[key] - t) * 1e3 for key, t in sent.items()
                 if key in client.received}
        new = np.array([v for k, v in trips.items() if k in after_stance])
        same = np.array([v for k, v in trips.items() if k not in after_stance])
        on_new = sum(client.answered_on.get(k) == stance_of[k] for k in after_stance)
    finally:
        rclpy.try_shutdown()
        code = stop_server(node)
    return {"queries": queries, "rate_hz": rate, "batch": batch, "lost": summary["lost"],
            "load_avg_1min": round(load, 2), "node_exit": code,
            "after_new_stance_p50_ms": round(float(np.median(new)), 3),
            "unchanged_stance_p50_ms": round(float(np.median(same)), 3),
            "after_new_stance_p90_ms": round(float(np.percentile(new, 90)), 3),
            "unchanged_stance_p90_ms": round(float(np.percentile(same, 90)), 3),
            "ratio_p50": round(float(np.median(new) / np.median(same)), 3),
            "answered_on_the_new_stance": f"{on_new} of {len(after_stance)}",
            "node_cpu_us_per_stance_and_two_queries": round(node_cpu_us, 1)}


def stance_report(cpu_rows: list[dict], switch_rows: list[dict], command: str) -> int:
    lines = ["# The node's stance path", "",
             f"Command: `python {command}` ({os.cpu_count()} CPUs shared with other jobs; "
             "`load` = 1-min load average).", "",
             "## CPU of the stance callback (in-process node, no client)", "",
             "`EquilibriumNode._on_contacts` (benchmarks/node_stance_cpu.py) on distinct "
             "biped stances (8 contacts, 8 generators, every one a cache miss) 5 ms apart "
             "(paced: CPU caches as the other processes leave them, as in the node), then "
             "back to back (warm): this thread's CPU time per callback [µs]. `engine` = "
             "`engine.on_contacts` inside it (twin filter, decode, contact frames, model "
             "build: one C call for pp/qf, cache, log line); `outside` = publishing the "
             "stance and its polygon (and markers when on).", "",
             "| tree | method | stances | paced callback p50 / p90 | paced engine p50 "
             "| paced outside p50 | back-to-back callback p50 | back-to-back engine p50 "
             "| load |", "|---|---|---|---|---|---|---|---|---|"]
    lines += [f"| {r.get('tree', 'this')} | {r['method']} | {r['stances']} | "
              f"{r['callback_cpu_us_p50']} / {r['callback_cpu_us_p90']} | "
              f"{r['engine_cpu_us_p50']} | {r['outside_engine_cpu_us_p50']} | "
              f"{r.get('back_to_back_callback_cpu_us_p50', '-')} | "
              f"{r.get('back_to_back_engine_cpu_us_p50', '-')} | "
              f"{r['load_avg_1min']} |" for r in cpu_rows]
    lines += ["", "## A query right after a new stance (real client)", "",
              "The client sends 100 CoMs at 100 Hz to `equilibrium_node` (config/params.yaml"
              ", pp); before every other query it publishes a new, distinct stance on "
              "`~/contacts`. Round trip [ms] of the queries sent right after a stance "
              "against those on an unchanged stance, in the same run. `node CPU` = the "
              "node process's CPU time (all its threads; 10 ms ticks) over the run per "
              "new stance and its two queries [µs].", "",
              "| tree | queries | lost | after new stance p50 / p90 | unchanged p50 / p90 "
              "| ratio p50 | answered on the new stance | node CPU | load |",
              "|---|---|---|---|---|---|---|---|---|"]
    lines += [f"| {r.get('tree', 'this')} | {r['queries']} | {r['lost']} | "
              f"{r['after_new_stance_p50_ms']} / {r['after_new_stance_p90_ms']} | "
              f"{r['unchanged_stance_p50_ms']} / {r['unchanged_stance_p90_ms']} | "
              f"{r['ratio_p50']} | {r['answered_on_the_new_stance']} | "
              f"{r.get('node_cpu_us_per_stance_and_two_queries', '-')} | "
              f"{r['load_avg_1min']} |" for r in switch_rows]
    (RESULTS / "node_stance.json").write_text(json.dumps(
        {"command": command, "stance_cpu": cpu_rows, "stance_switch": switch_rows},
        indent=1))
    return _write_table("node_stance.md", lines)


def stance_benchmarks(args) -> int:
    """``--stance``: the stance callback's CPU (benchmarks/node_stance_cpu.py, a process
    per method) and the new-stance round trip, for this checkout and for each ``--tree``
    (another checkout of the package, e.g. an older commit, with its C extension built),
    interleaved round by round."""
    trees = [("this", str(ROOT))] + [(Path(t).name, t) for t in args.tree]
    cpu_rows, switch_rows = [], []
    for _ in range(args.rounds):
        for label, tree in trees:
            for method in args.stance_methods.split(","):
                row = _stance_cpu_in(tree, method)
                cpu_rows.append(dict(row, tree=label))
                print(json.dumps(cpu_rows[-1]), flush=True)
            row = stance_switch(args.switch_queries, executor_kind=args.executor, tree=tree)
            switch_rows.append(dict(row, tree=label))
            print(json.dumps(switch_rows[-1]), flush=True)
    return stance_report(cpu_rows, switch_rows, args.command)


def _stance_cpu_in(tree: str, method: str) -> dict:
    """node_stance_cpu.py with the package of ``tree``; its line of JSON."""
    output = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "node_stance_cpu.py"), method],
        env=dict(os.environ, PYTHONPATH=tree), capture_output=True, text=True, check=True,
        timeout=600).stdout
    return json.loads(output.strip().splitlines()[-1])


# --------------------------------------------------------------------------- engine share

def engine_costs(method: str, cases, seconds: float = 2.0) -> list[dict]:
    """``engine.on_query`` alone, in this process, on the latency run's stance and CoMs:
    back to back (warm caches) and paced at each case's rate (cold caches between queries,
    as in the node). The engine's share of the node's CPU per message."""
    engine = EquilibriumEngine(variant_config(method, max_batch_size=100000))
    points, normals, tangents = biped_stance(step_length=0.1)
    engine.on_contacts(cdr.encode_pose_array(cdr.Header(1, 0, "world"),
                                             contact_poses(points, normals, tangents)))
    rng = np.random.default_rng(0)
    rows = []
    for batch, rate in cases:
        coms = np.column_stack([rng.uniform(-0.3, 0.3, (batch, 2)), np.full(batch, 0.9)])
        query = cdr.encode_pose_array(cdr.Header(0, 1, "world"), com_poses(coms))
        for _ in range(200):  # ipr learns these CoMs, as in the node after the first queries
            engine.on_query(query)
        loop = []
        for _ in range(2000):
            started = time.perf_counter()
            engine.on_query(query)
            loop.append(time.perf_counter() - started)
        paced = []
        for _ in paced_ticks(math.ceil(seconds * rate), rate):
            started = time.perf_counter()
            engine.on_query(query)
            paced.append(time.perf_counter() - started)
        rows.append({"method": method, "batch": batch, "rate_hz": rate,
                     "on_query_us_loop_p50": round(float(np.median(loop)) * 1e6, 1),
                     "on_query_us_paced_p50": round(float(np.median(paced)) * 1e6, 1),
                     "on_query_us_paced_mean": round(float(np.mean(paced)) * 1e6, 1)})
        print(json.dumps(rows[-1]), flush=True)
    return rows


# --------------------------------------------------------------------------- report

def _fmt(value) -> str:
    return "-" if value is None else f"{value:.3f}"


_MEDIAN_KEYS = ("p50_ms", "p99_ms", "max_ms", "server_cpu_us_per_query", "load_avg_1min",
                "rate_achieved")


def _round_medians(latency: list[dict]) -> list[dict]:
    """One row per method, case and target: the median over its rounds of each figure
    (lost and sent summed), so that --rounds N reports medians."""
    groups: dict[tuple, list[dict]] = {}
    for row in latency:
        key = (row.get("method", "-"), row["rate_hz"], row["batch"], row["target"])
        groups.setdefault(key, []).append(row)
    merged = []
    for rows in groups.values():
        row = dict(rows[-1], rounds=len(rows))
        for name in _MEDIAN_KEYS:
            values = [r[name] for r in rows if r.get(name) is not None]
            row[name] = float(np.median(values)) if values else None
        for name in ("sent", "lost"):
            values = [r[name] for r in rows if r.get(name) is not None]
            row[name] = sum(values) if values else None
        merged.append(row)
    return merged


def _rounds_table(latency: list[dict]) -> list[str]:
    """Per round, the three servers' CPU per message and the node/echo ratio (the
    ratio's median is the figure a target is read against)."""
    cases: dict[tuple, dict[int, dict[str, dict]]] = {}
    for row in latency:
        key = (row.get("method", "-"), row["rate_hz"], row["batch"])
        cases.setdefault(key, {}).setdefault(row.get("round", 0), {})[row["target"]] = row
    if all(len(rounds) < 2 for rounds in cases.values()):
        return []
    lines = ["## Rounds", "",
             "The same case again and again on the same servers, the order echo, node, sink "
             "then sink, node, echo (the node always next to the echo). CPU per message "
             "[µs]; `load` = 1-min load average at the start of the node's case.", "",
             "| method | rate [Hz] | CoMs | round | node | echo | sink | node/echo | load |",
             "|---|---|---|---|---|---|---|---|---|"]
    for key, rounds in sorted(cases.items(), key=lambda item: (item[0][0], -item[0][1],
                                                              item[0][2])):
        ratios = []
        for number, rows in sorted(rounds.items()):
            cpu = {name: rows.get(name, {}).get("server_cpu_us_per_query") for name in SERVERS}
            ratio = (cpu["node"] / cpu["echo"] if cpu["node"] is not None and cpu["echo"]
                     else None)
            if ratio is not None:
                ratios.append(ratio)
            lines.append(f"| {key[0]} | {key[1]} | {key[2]} | {number} | {cpu['node']} | "
                         f"{cpu['echo']} | {cpu['sink']} | "
                         f"{'-' if ratio is None else f'{ratio:.3f}'} | "
                         f"{rows.get('node', {}).get('load_avg_1min', '-')} |")
        if ratios:
            lines.append(f"| {key[0]} | {key[1]} | {key[2]} | median | | | | "
                         f"**{float(np.median(ratios)):.3f}** (min {min(ratios):.3f}, max "
                         f"{max(ratios):.3f}) | |")
    return lines + [""]


def _summary(latency: list[dict], engine: list[dict]) -> list[str]:
    """One line per method and case: round trips and CPU per message of the three
    servers side by side."""
    by_case: dict[tuple, dict[str, dict]] = {}
    for row in _round_medians(latency):
        key = (row.get("method", "-"), row["rate_hz"], row["batch"])
        by_case.setdefault(key, {})[row["target"]] = row
    costs = {(r["method"], r["rate_hz"], r["batch"]): r for r in engine}
    lines = ["## Side by side", "",
             "Round trips [ms] of the node and the echo, and the CPU per message [µs] of the "
             "three servers in the same case (`sink` = receive only, the floor). Idle CPU "
             "= a server's CPU while the others were queried (timers, executor wakeups); it "
             "is part of its CPU per message: 1 ms/s adds 1 µs per message at 1 kHz, 10 µs "
             "at 100 Hz. "
             "`engine` = `engine.on_query` alone in the benchmark process, paced at the "
             "case's rate (p50; back to back in the json): the engine's share of the node's "
             "CPU. `load` = 1-min load average at the start of the node's case.", "",
             "| method | rate [Hz] | CoMs | echo p50 / p99 | node p50 / p99 | node/echo p50 "
             "| node/echo p99 | lost (node, echo) | CPU node / echo / sink | CPU node/echo "
             "| engine | idle CPU node / echo / sink [ms/s] | load |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for key in sorted(by_case, key=lambda k: (k[0], -k[1], k[2])):
        rows = by_case[key]
        echo, node, sink = (rows.get(name, {}) for name in SERVERS)
        if not echo or not node:
            continue

        def cpu(row):
            return row.get("server_cpu_us_per_query", "-") if row else "-"

        def ratio(a, b):
            return "-" if a is None or b in (None, 0) else f"{a / b:.2f}"

        cost = costs.get(key)
        lines.append(
            f"| {key[0]} | {key[1]} | {key[2]} | {_fmt(echo['p50_ms'])} / "
            f"{_fmt(echo['p99_ms'])} | {_fmt(node['p50_ms'])} / {_fmt(node['p99_ms'])} | "
            f"{ratio(node['p50_ms'], echo['p50_ms'])} | "
            f"{ratio(node['p99_ms'], echo['p99_ms'])} | {node['lost']}, {echo['lost']} of "
            f"{node['sent']} | {cpu(node)} / {cpu(echo)} / {cpu(sink)} | "
            f"{ratio(cpu(node), cpu(echo)) if cpu(echo) != '-' else '-'} | "
            f"{cost['on_query_us_paced_p50'] if cost else '-'} | "
            f"{node.get('server_idle_cpu_ms_per_s', '-')} / "
            f"{echo.get('server_idle_cpu_ms_per_s', '-')} / "
            f"{sink.get('server_idle_cpu_ms_per_s', '-') if sink else '-'} | "
            f"{node['load_avg_1min']} |")
    sinks = {row.get("method"): row for row in latency if row["target"] == "sink"}
    for method, row in sinks.items():
        if row.get("sink_received_total") is not None:
            lines.append(f"\nSink ({method} run): received {row['sink_received_total']} of "
                         f"the {row['sink_sent_total']} queries sent to it (with warm-up).")
    return lines + [""]


def write_report(latency: list[dict], first: list[dict], args, elapsed: float,
                 engine: list[dict] | None = None) -> None:
    engine = engine or []
    lines = ["# Node latency", "",
             f"Command: `python {args.command}` ({args.duration:g} s per case, "
             f"executor `{args.executor}`, method `{args.method or 'from config/params.yaml'}`, "
             f"{os.cpu_count()} CPUs, total {elapsed:.0f} s).", "",
             *(_summary(latency, engine) if latency else []),
             *_rounds_table(latency),
             "## All rows", "",
             "Round trip client publish -> result bytes received, in ms. `echo` is a raw "
             "echo node (the transport floor); `node` is equilibrium_node. Both servers run "
             "for the whole benchmark and each case measures them back to back, so they "
             "share the machine's load (`load` = 1-min load average at the case's start, "
             "on 2 shared cores). Lost = queries without a result 3 s after the last one "
             "was sent. Server CPU/query = the server process's user+system CPU time over "
             "the case divided by the queries sent: what each message costs, whatever else "
             "runs on the machine.", "",
             "| method | target | CoMs | rate [Hz] | achieved [Hz] | sent | lost | p50 | p99 "
             "| max | p50 / echo | p99 / echo | server CPU/query [µs] | load |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    echo = {(r.get("method"), r["batch"], r["rate_hz"], r.get("round", 0)): r
            for r in latency if r["target"] == "echo"}
    for row in sorted(latency, key=lambda r: (r.get("method", ""), r["rate_hz"], r["batch"],
                                              r["target"], r.get("round", 0))):
        base = echo.get((row.get("method"), row["batch"], row["rate_hz"], row.get("round", 0)))
        def ratio(key, row=row, base=base):
            return ("-" if row["target"] == "echo" or not base or base[key] is None
                    or row[key] is None else f"{row[key] / base[key]:.2f}")
        lost = "-" if row["lost"] is None else row["lost"]
        lines.append(f"| {row.get('method', '-')} | {row['target']} | {row['batch']} | "
                     f"{row['rate_hz']} | {row['rate_achieved']} | {row['sent']} | {lost} | "
                     f"{_fmt(row['p50_ms'])} | {_fmt(row['p99_ms'])} | {_fmt(row['max_ms'])} "
                     f"| {ratio('p50_ms')} | {ratio('p99_ms')} | "
                     f"{row.get('server_cpu_us_per_query', '-')} | {row['load_avg_1min']} |")
    if first:
        lines += ["", "## First query on a new stance (node thread, no DDS)", "",
                  "What the node's single thread spends when a new stance arrives: the "
                  "contacts callback (decode, validate, build the model: a cache miss) and "
                  "the first query of 100 CoMs on it, versus the same query repeated. "
                  "`revisit` = the same stances again in new messages (model from the cache: "
                  "decode, validate, cache key). Ratios are medians over the stances of "
                  "(first query) / (repeated query), (stance + first query) / (repeated), "
                  "and (revisit + its first query) / (repeated). "
                  "Queries arriving meanwhile wait in the reliable query history "
                  "(`qos_depth`), none is lost.", "",
                  "| method | stances | stance p50 [ms] | stance max [ms] | first query p50 "
                  "[ms] | first query max [ms] | repeated query p50 [ms] | revisit p50 [ms] "
                  "| first / repeated | stance + first / repeated | revisit + first / "
                  "repeated |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for row in first:
            def get(key, row=row):
                return f"{row[key]:.2f}" if key in row else "-"
            lines.append(f"| {row['method']} | {row['stances']} | {_fmt(row['stance_ms_p50'])}"
                         f" | {_fmt(row['stance_ms_max'])} | {_fmt(row['first_query_ms_p50'])}"
                         f" | {_fmt(row['first_query_ms_max'])} | "
                         f"{_fmt(row['steady_query_ms_p50'])} | "
                         f"{_fmt(row.get('revisit_stance_ms_p50'))} | "
                         f"{get('first_over_repeated')} | "
                         f"{get('stance_and_first_over_repeated')} | "
                         f"{get('revisit_and_first_over_repeated')} |")
    lines += ["", "## Reading these numbers", "",
              "- The machine is a 2-CPU VM shared with other jobs (see the `load` column): "
              "p99 and max of both echo and node depend on its scheduling (on a loaded run a "
              "bare `time.sleep(1 ms)` loop overshot by up to ~120 ms a few times a minute); "
              "p50 and the CPU per query are the stable figures.",
              "- When batch x rate exceeds what the node sustains (/diagnostics "
              "`queries_per_second`, `latency_ms_p50`), or it stalls for longer than "
              "`qos_depth` / rate, results queue up and the oldest queries are overwritten "
              "in the reliable KEEP_LAST history: they show as lost.",
              "- CPU per message, split: `sink` = DDS + rclpy receive + an empty Python "
              "callback; `echo` - `sink` = publishing the bytes back; `node` - `echo` = "
              "`engine.on_query` (the `engine` column: for pp/qf/certified one C call that "
              "decodes, checks and encodes) + the node's callback around it (polygon-due "
              "check, publishing a result cloud instead of the received bytes) + its idle "
              "CPU (diagnostics and marker timers). The engine is timed paced at the case's "
              "rate because back to back (json `on_query_us_loop_p50`) its caches stay warm, "
              "which the node's are not after each executor wait.",
              "- `lost` counts results missing 3 s after the last query; `non_zero_status` "
              "(in the json) would list any status other than 0 seen in sampled results."]
    RESULTS.mkdir(parents=True, exist_ok=True)
    stem = args.output or ("node_latency_short" if args.short else "node_latency")
    (RESULTS / f"{stem}.md").write_text("\n".join(lines) + "\n")
    (RESULTS / f"{stem}.json").write_text(json.dumps(
        {"command": args.command, "seconds": elapsed, "latency": latency, "first_query": first,
         "engine_on_query": engine}, indent=1))
    print("\n".join(lines))


def _write_table(name: str, lines: list[str]) -> int:
    """Write a small markdown result to results/ and print it; the exit status."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / name).write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--short", "--quick", action="store_true", dest="short",
                        help="3 s per case (--quick: the name benchmarks/run_all.py uses)")
    parser.add_argument("--duration", type=float, default=None, help="[s] per case")
    parser.add_argument("--executor", default=NodeConfig().executor,
                        choices=("single_threaded", "events"),
                        help="of all three processes (default: the node's default)")
    parser.add_argument("--method", default=None,
                        help="override config/params.yaml; comma-separated: each in turn; "
                             "'+name:=value' adds node parameters (pp+report_force_margin:=true)")
    parser.add_argument("--cases", default="1@100,100@100,1000@100,1@1000,100@1000,1000@1000",
                        help="comma-separated BATCH@RATE_HZ")
    parser.add_argument("--output", default=None,
                        help="results file stem in benchmarks/results/ (default node_latency"
                             "[_short])")
    parser.add_argument("--first-query-only", action="store_true")
    parser.add_argument("--no-first-query", action="store_true")
    parser.add_argument("--report-only", action="store_true",
                        help="rewrite the .md from the saved .json (no measurement)")
    parser.add_argument("--conversions", action="store_true",
                        help="only time rclpy message objects against ros/cdr.py")
    parser.add_argument("--executors", action="store_true",
                        help="only compare executors and spin styles on the echo node")
    parser.add_argument("--idle", action="store_true",
                        help="only the servers' CPU without traffic (--duration s per "
                             "window, --repeats windows; results/node_idle_cpu.md)")
    parser.add_argument("--stance", action="store_true",
                        help="only the stance path: the stance callback's CPU and the round "
                             "trip of a query right after a new stance "
                             "(results/node_stance.md)")
    parser.add_argument("--tree", action="append", default=[],
                        help="with --stance: also measure the package of this checkout "
                             "(PYTHONPATH), side by side")
    parser.add_argument("--rounds", type=int, default=2, help="with --stance")
    parser.add_argument("--repeats", type=int, default=1,
                        help="each case this many times on the same servers, their order "
                             "alternating; medians reported, and each round")
    parser.add_argument("--stance-methods", default="pp,qf,ipr", help="with --stance")
    parser.add_argument("--switch-queries", type=int, default=1000, help="with --stance")
    parser.add_argument("--serve-echo", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--serve-sink", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--spin-style", default="spin_once", help=argparse.SUPPRESS)
    args, ros_args = parser.parse_known_args()
    if args.serve_echo:
        serve_echo(args.executor, ["echo"] + ros_args, args.spin_style)
        return 0
    if args.serve_sink:
        serve_sink(args.executor, ["sink"] + ros_args)
        return 0
    if args.stance:
        args.command = " ".join([os.path.relpath(sys.argv[0], ROOT)] + sys.argv[1:])
        return stance_benchmarks(args)
    args.duration = args.duration or (3.0 if args.short else 60.0)
    if args.conversions:
        rows = conversion_costs()
        lines = ["# Message conversion per message [µs]", "",
                 "Command: `python -m benchmarks.bench_node_latency --conversions`. Decode: "
                 "serialized PoseArray -> (n, 3) numpy CoMs; encode: verdicts -> serialized "
                 "result PointCloud2.", "",
                 "| poses | rclpy decode | cdr.py decode | rclpy encode | cdr.py encode |",
                 "|---|---|---|---|---|"]
        lines += [f"| {r['poses']} | {r['rclpy_decode_us']:.1f} | {r['cdr_decode_us']:.1f} | "
                  f"{r['rclpy_encode_us']:.1f} | {r['cdr_encode_us']:.1f} |" for r in rows]
        return _write_table("node_conversions.md", lines)
    if args.idle:
        command = " ".join(["-m", "benchmarks.bench_node_latency"] + sys.argv[1:])
        rows = measure_idle(args.duration, args.repeats, args.executor)
        (RESULTS / f"{args.output or 'node_idle_cpu'}.json").write_text(json.dumps(
            {"command": command, "rows": rows}, indent=1))
        return _write_table(f"{args.output or 'node_idle_cpu'}.md", idle_report(rows, command))
    if args.executors:
        rows = compare_executors()
        lines = ["# Executors on the raw echo node", "",
                 "Command: `python -m benchmarks.bench_node_latency --executors` (1 kHz x 100 "
                 "CoMs for 3 s; CPU = echo process user+system time per message).", "",
                 "| executor | spin | sent | delivered | CPU/message [µs] |",
                 "|---|---|---|---|---|"]
        lines += [f"| {r['executor']} | {r['spin']} | {r['sent']} | {r['delivered']} | "
                  f"{r['cpu_us_per_message']} |" for r in rows]
        return _write_table("node_executors.md", lines)
    if args.report_only:
        stem = args.output or ("node_latency_short" if args.short else "node_latency")
        saved = json.loads((RESULTS / f"{stem}.json").read_text())
        args.command = saved.get("command", "")
        methods = dict.fromkeys(row.get("method") for row in saved["latency"])
        args.method = args.method or ",".join(m for m in methods if m) or None
        write_report(saved["latency"], saved["first_query"], args, saved.get("seconds", 0),
                     saved.get("engine_on_query"))
        return 0
    args.command = " ".join(["-m", "benchmarks.bench_node_latency"] + sys.argv[1:])
    if args.method is None and "ipr" not in available_methods():
        args.method = "pp"  # the default method is not registered in this checkout
    started = time.monotonic()
    cases = [tuple(int(v) for v in case.split("@")) for case in args.cases.split(",")]
    latency, engine = [], []
    if not args.first_query_only:
        for method in (args.method or "").split(",") if args.method else [None]:
            latency += measure_latency(cases, args.duration, args.executor, method,
                                       args.repeats)
            engine += engine_costs(method or NodeConfig().method, cases,
                                   0.5 if args.short else 2.0)
    first = [] if args.no_first_query else first_query_costs(10 if args.short else 50)
    write_report(latency, first, args, time.monotonic() - started, engine)
    return 0


if __name__ == "__main__":
    sys.exit(main())
