#!/usr/bin/env python3
"""Round-trip latency of the equilibrium node against a raw echo node, and the cost of the
first query on a new stance per method.

Round trip = client publishes a serialized CoM batch -> the server answers -> the client
has the answer's bytes (matched by header stamp). Three processes: this client, and one
server at a time, started like a user would:

- ``echo``: a Python node with a raw subscription that publishes the query bytes back
  (the transport floor: DDS + rclpy + one Python callback);
- ``node``: ``equilibrium_node --ros-args --params-file config/params.yaml``.

Usage:
    python benchmarks/bench_node_latency.py            # 60 s per case, writes results
    python benchmarks/bench_node_latency.py --short    # 3 s per case, quick sanity run
    python benchmarks/bench_node_latency.py --first-query-only
Results: benchmarks/results/node_latency.md (and .json).
"""
from __future__ import annotations

import argparse
import json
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
from robust_equilibrium_ros.ros.node import make_executor, spin, stream_qos  # noqa: E402
from robust_equilibrium_ros.ros.params import NodeConfig  # noqa: E402

from client import NODE_NAMESPACE, BenchClient, arrival, com_poses  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results"
QOS_DEPTH = 1000
BIN = Path(sys.executable).parent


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
    executor = make_executor(executor_kind)
    executor.add_node(node)
    try:
        executor.spin() if spin_style == "spin" else spin(executor)
    except (KeyboardInterrupt, Exception):  # noqa: BLE001 - shutdown races end the echo
        pass
    finally:
        rclpy.try_shutdown()


# --------------------------------------------------------------------------- client

ECHO_NAMESPACE = "/latency_echo"


class LatencyClient(BenchClient):
    """Publishes paced batches to one target at a time; records each round trip by stamp."""

    def __init__(self):
        super().__init__("latency_client", NODE_NAMESPACE)
        self.add_target("echo", ECHO_NAMESPACE, "echo", PoseArray, self.on_result, QOS_DEPTH)
        self.add_target("node", NODE_NAMESPACE, "result", PointCloud2, self.on_cloud,
                        QOS_DEPTH)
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
        deadline = time.monotonic() + 3.0
        while len(self.received) < len(self.sent) and time.monotonic() < deadline:
            time.sleep(0.05)
        trips = np.array([self.received[k] - t for k, t in self.sent.items()
                          if k in self.received]) * 1e3
        return {"sent": len(self.sent), "lost": len(self.sent) - len(trips),
                "rate_achieved": round(achieved, 1),
                "p50_ms": float(np.percentile(trips, 50)) if trips.size else None,
                "p99_ms": float(np.percentile(trips, 99)) if trips.size else None,
                "max_ms": float(trips.max()) if trips.size else None}


def start_servers(executor_kind: str, method: str | None) -> list[subprocess.Popen]:
    """The echo node and equilibrium_node (started like a user would), both kept alive so
    that each case measures them back to back under the same machine load."""
    echo = [sys.executable, __file__, "--serve-echo", "--executor", executor_kind,
            "--ros-args", "-r", f"__node:={ECHO_NAMESPACE[1:]}"]
    node = [str(BIN / "equilibrium_node"), "--ros-args", "--params-file",
            str(ROOT / "config" / "params.yaml"), "-p", f"executor:={executor_kind}",
            "-p", f"qos_depth:={QOS_DEPTH}", "-p", "max_batch_size:=100000"]
    if method:
        node += ["-p", f"method:={method}"]
    return [subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            for command in (echo, node)]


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


def measure_latency(cases, duration: float, executor_kind: str, method: str | None):
    servers = start_servers(executor_kind, method)
    rows = []
    rclpy.init()
    try:
        client = LatencyClient()
        client.spin_in_background(executor_kind)
        client.wait_matched()
        client.publish_stance(*biped_stance(step_length=0.1), stamp_ns=1_000_000_000)
        rng = np.random.default_rng(0)
        counter = [10_000_000_000]
        for target in client.targets:  # warm-up
            client.run(target, rng.uniform(-0.3, 0.3, (100, 3)), 200, 1.0, counter)
        for batch, rate in cases:
            coms = np.column_stack([rng.uniform(-0.3, 0.3, (batch, 2)), np.full(batch, 0.9)])
            for target, server in zip(client.targets, servers):
                load, cpu_before = os.getloadavg()[0], cpu_seconds(server.pid)
                row = {"target": target, "batch": batch, "rate_hz": rate,
                       "load_avg_1min": round(load, 2),
                       **client.run(target, coms, rate, duration, counter)}
                # CPU per query barely depends on what else loads the machine
                row["server_cpu_us_per_query"] = round(
                    (cpu_seconds(server.pid) - cpu_before) / row["sent"] * 1e6, 1)
                if target == "node" and client.statuses - {0}:
                    row["non_zero_status"] = sorted(client.statuses - {0})
                client.statuses.clear()
                print(json.dumps(row), flush=True)
                rows.append(row)
    finally:
        rclpy.try_shutdown()
        exits = [stop_server(server) for server in servers]
    print(f"server exit codes (echo, node): {exits}", flush=True)
    return rows


# --------------------------------------------------------------------------- executors

def compare_executors(seconds: float = 3.0) -> list[dict]:
    """Echo servers with each executor and spin style: delivered share and CPU/message at
    1 kHz x 100 CoMs (the EventsExecutor's spin() reportedly delivered nothing)."""
    rows = []
    for kind, style in (("single_threaded", "spin"), ("single_threaded", "spin_once"),
                        ("events", "spin"), ("events", "spin_once")):
        server = subprocess.Popen(
            [sys.executable, __file__, "--serve-echo", "--executor", kind, "--spin-style",
             style, "--ros-args", "-r", f"__node:={ECHO_NAMESPACE[1:]}"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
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
        build, first, steady = [], [], []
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
        build, first, steady = (np.array(v) * 1e3 for v in (build, first, steady))
        rows.append({"method": method, "stances": stances, "batch": batch,
                     "stance_ms_p50": float(np.median(build)), "stance_ms_max": float(build.max()),
                     "first_query_ms_p50": float(np.median(first)),
                     "first_query_ms_max": float(first.max()),
                     "steady_query_ms_p50": float(np.median(steady))})
        print(json.dumps(rows[-1]), flush=True)
    return rows


# --------------------------------------------------------------------------- report

def _fmt(value) -> str:
    return "-" if value is None else f"{value:.3f}"


def write_report(latency: list[dict], first: list[dict], args, elapsed: float) -> None:
    lines = ["# Node latency", "",
             f"Command: `python {args.command}` ({args.duration:g} s per case, "
             f"executor `{args.executor}`, method `{args.method or 'from config/params.yaml'}`, "
             f"{os.cpu_count()} CPUs, total {elapsed:.0f} s).", "",
             "Round trip client publish -> result bytes received, in ms. `echo` is a raw "
             "echo node (the transport floor); `node` is equilibrium_node. Both servers run "
             "for the whole benchmark and each case measures them back to back, so they "
             "share the machine's load (`load` = 1-min load average at the case's start, "
             "on 2 shared cores). Lost = queries without a result 3 s after the last one "
             "was sent. Server CPU/query = the server process's user+system CPU time over "
             "the case divided by the queries sent: what each message costs, whatever else "
             "runs on the machine.", "",
             "| target | CoMs | rate [Hz] | achieved [Hz] | sent | lost | p50 | p99 | max | "
             "p50 / echo | p99 / echo | server CPU/query [µs] | load |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    echo = {(r["batch"], r["rate_hz"]): r for r in latency if r["target"] == "echo"}
    for row in sorted(latency, key=lambda r: (r["rate_hz"], r["batch"], r["target"])):
        base = echo.get((row["batch"], row["rate_hz"]))
        def ratio(key, row=row, base=base):
            return ("-" if row["target"] == "echo" or not base or base[key] is None
                    or row[key] is None else f"{row[key] / base[key]:.2f}")
        lines.append(f"| {row['target']} | {row['batch']} | {row['rate_hz']} | "
                     f"{row['rate_achieved']} | {row['sent']} | {row['lost']} | "
                     f"{_fmt(row['p50_ms'])} | {_fmt(row['p99_ms'])} | {_fmt(row['max_ms'])} "
                     f"| {ratio('p50_ms')} | {ratio('p99_ms')} | "
                     f"{row.get('server_cpu_us_per_query', '-')} | {row['load_avg_1min']} |")
    if first:
        lines += ["", "## First query on a new stance (node thread, no DDS)", "",
                  "What the node's single thread spends when a new stance arrives: the "
                  "contacts callback (decode, validate, build the model: a cache miss) and "
                  "the first query of 100 CoMs on it, versus the same query repeated. "
                  "Queries arriving meanwhile wait in the reliable query history "
                  "(`qos_depth`), none is lost.", "",
                  "| method | stances | stance p50 [ms] | stance max [ms] | first query p50 "
                  "[ms] | first query max [ms] | repeated query p50 [ms] |",
                  "|---|---|---|---|---|---|---|"]
        for row in first:
            lines.append(f"| {row['method']} | {row['stances']} | {_fmt(row['stance_ms_p50'])}"
                         f" | {_fmt(row['stance_ms_max'])} | {_fmt(row['first_query_ms_p50'])}"
                         f" | {_fmt(row['first_query_ms_max'])} | "
                         f"{_fmt(row['steady_query_ms_p50'])} |")
    lines += ["", "## Reading these numbers", "",
              "- The machine is a 2-CPU VM shared with other jobs (see the `load` column): "
              "p99 and max of both echo and node depend on its scheduling (on a loaded run a "
              "bare `time.sleep(1 ms)` loop overshot by up to ~120 ms a few times a minute); "
              "p50 and the CPU per query are the stable figures.",
              "- When batch x rate exceeds what the node sustains (/diagnostics "
              "`queries_per_second`, `latency_ms_p50`), or it stalls for longer than "
              "`qos_depth` / rate, results queue up and the oldest queries are overwritten "
              "in the reliable KEEP_LAST history: they show as lost.",
              "- The node's CPU per query = the echo's (DDS + rclpy + one Python callback) + "
              "its engine (decode and encode with `ros/cdr.py`, ~15 us, and the method's "
              "`check`: the first-query table's repeated-query column) + the publish of a "
              "result cloud instead of the echoed bytes.",
              "- `lost` counts results missing 3 s after the last query; `non_zero_status` "
              "(in the json) would list any status other than 0 seen in sampled results."]
    RESULTS.mkdir(parents=True, exist_ok=True)
    stem = args.output or ("node_latency_short" if args.short else "node_latency")
    (RESULTS / f"{stem}.md").write_text("\n".join(lines) + "\n")
    (RESULTS / f"{stem}.json").write_text(json.dumps(
        {"command": args.command, "seconds": elapsed, "latency": latency, "first_query": first},
        indent=1))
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
    parser.add_argument("--method", default=None, help="override config/params.yaml")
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
    parser.add_argument("--serve-echo", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--spin-style", default="spin_once", help=argparse.SUPPRESS)
    args, ros_args = parser.parse_known_args()
    if args.serve_echo:
        serve_echo(args.executor, ["echo"] + ros_args, args.spin_style)
        return 0
    args.duration = args.duration or (3.0 if args.short else 60.0)
    if args.conversions:
        rows = conversion_costs()
        lines = ["# Message conversion per message [µs]", "",
                 "Command: `python benchmarks/bench_node_latency.py --conversions`. Decode: "
                 "serialized PoseArray -> (n, 3) numpy CoMs; encode: verdicts -> serialized "
                 "result PointCloud2.", "",
                 "| poses | rclpy decode | cdr.py decode | rclpy encode | cdr.py encode |",
                 "|---|---|---|---|---|"]
        lines += [f"| {r['poses']} | {r['rclpy_decode_us']:.1f} | {r['cdr_decode_us']:.1f} | "
                  f"{r['rclpy_encode_us']:.1f} | {r['cdr_encode_us']:.1f} |" for r in rows]
        return _write_table("node_conversions.md", lines)
    if args.executors:
        rows = compare_executors()
        lines = ["# Executors on the raw echo node", "",
                 "Command: `python benchmarks/bench_node_latency.py --executors` (1 kHz x 100 "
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
        write_report(saved["latency"], saved["first_query"], args, saved.get("seconds", 0))
        return 0
    args.command = " ".join([os.path.relpath(sys.argv[0], ROOT)] + sys.argv[1:])
    if args.method is None and "ipr" not in available_methods():
        args.method = "pp"  # the default method is not registered in this checkout
    started = time.monotonic()
    cases = [tuple(int(v) for v in case.split("@")) for case in args.cases.split(",")]
    latency = []
    if not args.first_query_only:
        latency = measure_latency(cases, args.duration, args.executor, args.method)
    first = [] if args.no_first_query else first_query_costs(10 if args.short else 50)
    write_report(latency, first, args, time.monotonic() - started)
    return 0


if __name__ == "__main__":
    sys.exit(main())
