#!/usr/bin/env python3
"""The node with CoM trajectories (~/query_trajectory, dynamic equilibrium) against a raw
echo node: round trips, CPU per message, messages lost.

Two servers, alive for the whole run and queried one at a time, back to back per case:

- ``echo``: a Python node with a raw ~/query_trajectory subscription that publishes the
  bytes back on ~/echo (the transport floor of a round trip);
- ``node``: ``equilibrium_node --ros-args --params-file config/params.yaml`` (pp).

The client publishes 100-point trajectories (serialized MultiDOFJointTrajectory) at each
rate for ``--seconds`` s and matches the answers by header stamp. Each case's message is
encoded once before the timed run and only its stamp and accelerations are written per
message (:class:`TrajectoryBytes`, the same bytes as cdr.encode_multidof_trajectory): that
encoder's Python loop over the points took ~0.8-1.2 ms of the client's CPU per message, so
at 1 kHz the client, not the server, fell behind and lost answers (diag_trajectory_transport.py,
results/trajectory_transport.md). The JSON rows give the client's own CPU per message sent
(``client_send_cpu_us_per_message``: its sending thread; ``client_cpu_us_per_message``: the
whole process, its receive path included). ``--kinds`` says what the
accelerations are: ``distinct`` (default), every point of every message its own, drawn
independently (a_x, a_y, a_z uniform in [-2, 2] m/s^2, fresh for each message: the worst
case for the node, one region per point, consecutive points far apart and nothing
repeated from one message to the next); ``smooth``, every point its own along a
planner's trajectory (a CoM ellipse over the feet, a(t) = (2 sin 2 pi t, 1.5 cos 2 pi t,
sin 4 pi t) m/s^2 over the 100 knots: consecutive points close, the case the warm chains
of pair_margins serve; every message shifts them by the same 0.01 sin(k / 100) m/s^2);
``shared``, one
acceleration per message for all its points (a controller's batch: one trace per
message); ``static``, none (every point a = 0: the cached static polygon). Round trip =
publish -> answer's bytes received [ms]; CPU per message = the server's user+system time
over the case / messages sent [us]; lost =
messages without an answer 3 s after the last one was sent. Stance: examples.biped_stance
(step 0.1 m), CoMs over the feet at 0.9 m.

    python -m benchmarks.bench_node_trajectory [--seconds 20] [--cases 100@100,100@1000]
                                               [--kinds distinct,shared,static]

Results: benchmarks/results/node_trajectory.{md,json}.

``--engine`` (no DDS, no node): the same messages through the node's engine in this one
process, CPU (thread_time) per message of each stage, medians over --repeats rounds of
--messages messages: decode (ros/trajectory_reader.py), model.answer, the result's encode,
and the engine's whole on_trajectory (the node's callback minus rclpy's receive and
publish, which the raw echo measures). Results: results/node_trajectory_engine.{md,json}.
``--engine --baseline TREE``: also the package of another source tree (a copy of older
code, built in place), imported under another name into this same process, its engine
fed the same messages, the two measured alternately round by round (the ratio of one run
on one machine state).
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import struct
import subprocess
import sys
import time

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(30 + os.getpid() % 60))

import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import PointCloud2  # noqa: E402
from trajectory_msgs.msg import MultiDOFJointTrajectory  # noqa: E402

from benchmarks.bench_node_latency import BIN, ROOT, cpu_seconds, stop_server  # noqa: E402
from benchmarks.client import (BenchClient, arrival, serve_until_shutdown,  # noqa: E402
                               stamp_header, wait_round_trips)
from benchmarks.common import (machine, machine_line, markdown_table,  # noqa: E402
                               module_command, write_results)
from robust_equilibrium_ros.examples import biped_stance  # noqa: E402
from robust_equilibrium_ros.ros import cdr  # noqa: E402
from robust_equilibrium_ros.ros.client import NODE_NAME, stream_qos  # noqa: E402

QOS_DEPTH = 1000
ECHO_NAMESPACE = "/trajectory_echo"
NODE_NAMESPACE = "/" + NODE_NAME


def serve_echo(ros_args: list[str]) -> None:
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    rclpy.init(args=ros_args)
    node = Node("echo")
    echo = node.create_publisher(MultiDOFJointTrajectory, "~/echo", stream_qos(QOS_DEPTH))
    node.create_subscription(MultiDOFJointTrajectory, "~/query_trajectory", echo.publish,
                             stream_qos(QOS_DEPTH), raw=True)
    serve_until_shutdown(node)


class TrajectoryClient(BenchClient):
    def __init__(self):
        super().__init__("trajectory_client")
        self.publishers_ = {
            name: self.create_publisher(MultiDOFJointTrajectory, f"{space}/query_trajectory",
                                        stream_qos(QOS_DEPTH))
            for name, space in (("echo", ECHO_NAMESPACE), ("node", NODE_NAMESPACE))}
        self.results_ = {
            "echo": self.create_subscription(MultiDOFJointTrajectory, f"{ECHO_NAMESPACE}/echo",
                                             self.on_answer, stream_qos(QOS_DEPTH), raw=True),
            "node": self.create_subscription(PointCloud2, f"{NODE_NAMESPACE}/result",
                                             self.on_answer, stream_qos(QOS_DEPTH), raw=True)}
        self.sent: dict[int, float] = {}
        self.received: dict[int, float] = {}
        self.statuses: set[int] = set()

    def ready(self) -> bool:
        return all(p.get_subscription_count() > 0 for p in self.publishers_.values()) and \
            all(s.get_publisher_count() > 0 for s in self.results_.values()) and \
            self.contacts.get_subscription_count() > 0

    def on_answer(self, data: bytes) -> None:
        now, stamp = arrival(data)
        self.received[stamp] = now
        if len(self.received) % 53 == 1 and data[:2] == cdr.ENCAPSULATION_LE[:2]:
            try:
                self.statuses.update(cdr.decode_result_cloud(data).points["status"].tolist())
            except cdr.CdrError:
                pass          # the echo's bytes: a trajectory, not a result

    def messages_for(self, coms, accelerations) -> TrajectoryBytes:
        """The case's messages, encoded once and patched per message (TrajectoryBytes)."""
        return TrajectoryBytes(coms, accelerations)

    def run(self, target, coms, accelerations, rate, seconds, counter) -> dict:
        self.sent.clear()
        self.received.clear()
        messages = self.messages_for(coms, accelerations)
        messages.check(counter[0] + 1)
        process_before, thread_before = time.process_time(), time.thread_time()
        period, start = 1.0 / rate, time.perf_counter()
        next_time = start
        while next_time - start < seconds:
            delay = next_time - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            counter[0] += 1
            data = messages.message(counter[0])
            self.sent[counter[0]] = time.perf_counter()
            self.publishers_[target].publish(data)
            next_time += period
        achieved = len(self.sent) / (time.perf_counter() - start)
        send_cpu = time.thread_time() - thread_before
        summary = wait_round_trips(self.sent, self.received, achieved)
        # the client's own CPU: the sending thread's, and the whole process's (its executor's
        # receive path included) over the case and the wait for the last answers
        summary["client_send_cpu_us_per_message"] = round(send_cpu / len(self.sent) * 1e6, 1)
        summary["client_cpu_us_per_message"] = round(
            (time.process_time() - process_before) / len(self.sent) * 1e6, 1)
        return summary


class TrajectoryBytes:
    """A case's serialized trajectories, encoded once: message ``k`` is the bytes of
    ``cdr.encode_multidof_trajectory(stamp_header(k), coms, message_accelerations(acc, k))``
    (every message its own accelerations), made by writing the stamp and the accelerations
    into a template.

    Why: that encode is a Python loop over the points, ~0.7-0.9 ms of the client's CPU per
    100-point message; at 1 kHz it took the sender's whole period, and the client's receive
    path (the same process, the same GIL) fell behind the answers, so the benchmark lost
    answers and queued them for up to its history depth (1000 messages: p99 ~1 s at 1 kHz)
    whatever the server. Patching the template costs ~10 us.
    """

    def __init__(self, coms: np.ndarray, accelerations):
        self.coms = np.asarray(coms, dtype=float)
        self.accelerations = accelerations          # case_arrays': (n, 3), None or Fresh...
        n = len(self.coms)
        # markers: values no CoM or padding byte pattern holds, one per acceleration entry
        markers = None if accelerations is None else 1e6 + 0.5 + np.arange(3.0 * n).reshape(n, 3)
        template = cdr.encode_multidof_trajectory(stamp_header(0), self.coms, markers)
        self.buffer = np.frombuffer(bytearray(template), dtype=np.uint8)
        self.stamp = np.arange(4, 12)              # sec, nanosec: behind the encapsulation
        self.values = np.zeros(0, dtype=np.intp)
        if markers is not None:
            offsets = [template.index(struct.pack("<d", value)) for value in markers.ravel()]
            self.values = (np.asarray(offsets)[:, None] + np.arange(8)).ravel()

    def message(self, stamp_ns: int) -> bytes:
        sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
        self.buffer[self.stamp] = np.array([sec, nanosec], dtype="<u4").view(np.uint8)
        if self.accelerations is not None:
            values = np.asarray(message_accelerations(self.accelerations, stamp_ns), dtype="<f8")
            self.buffer[self.values] = values.view(np.uint8).ravel()
        return self.buffer.tobytes()

    def check(self, stamp_ns: int) -> None:
        """The patched bytes equal the encoder's (run before the timed loop)."""
        expected = cdr.encode_multidof_trajectory(
            stamp_header(stamp_ns), self.coms,
            message_accelerations(self.accelerations, stamp_ns))
        if self.message(stamp_ns) != expected:
            raise AssertionError("TrajectoryBytes differs from cdr.encode_multidof_trajectory")


class FreshAccelerations:
    """``distinct``'s accelerations: every message's drawn anew (module doc)."""

    def __init__(self, batch: int, seed: int = 0):
        self.batch, self.seed = batch, seed

    def __call__(self, index: int) -> np.ndarray:
        return np.random.default_rng((self.seed, index)).uniform(-2.0, 2.0, (self.batch, 3))


def message_accelerations(accelerations, index: int):
    """Message ``index``'s accelerations (batch, 3) or None from a case's (case_arrays):
    ``distinct`` draws them anew, the others shift the case's by 0.01 sin(index / 100)."""
    if accelerations is None:
        return None
    if isinstance(accelerations, FreshAccelerations):
        return accelerations(index)
    return accelerations + 0.01 * np.sin(index * 0.01)


def case_arrays(rng, batch: int, kind: str):
    """The CoMs (batch, 3) and the accelerations of a case (module doc): (batch, 3), None,
    or for ``distinct`` a FreshAccelerations (message_accelerations gives each message's)."""
    coms = np.column_stack([rng.uniform(-0.1, 0.2, (batch, 2)), np.full(batch, 0.9)])
    accelerations = np.column_stack([rng.uniform(-2, 2, (batch, 2)),
                                     rng.uniform(-2, 2, batch)])
    if kind == "smooth":
        t = np.linspace(0.0, 1.0, batch)
        coms = np.column_stack([0.05 + 0.1 * np.sin(2 * np.pi * t),
                                0.1 * np.cos(2 * np.pi * t),
                                0.9 + 0.02 * np.sin(2 * np.pi * t)])
        accelerations = np.column_stack([2.0 * np.sin(2 * np.pi * t),
                                         1.5 * np.cos(2 * np.pi * t),
                                         np.sin(4 * np.pi * t)])
    if kind == "shared":
        accelerations[:] = accelerations[0]
    elif kind == "static":
        accelerations = None
    elif kind == "distinct":
        accelerations = FreshAccelerations(batch, int(rng.integers(1 << 31)))
    return coms, accelerations


def package_under_another_name(tree: str, name: str = "baseline_rer"):
    """The robust_equilibrium_ros package of source tree ``tree`` (built in place),
    imported as ``name`` (its imports are relative: it runs beside this one)."""
    import atexit
    import importlib
    import shutil
    import tempfile

    home = tempfile.mkdtemp(prefix="bench_baseline_")
    atexit.register(shutil.rmtree, home, True)     # the copy goes with the process
    shutil.copytree(os.path.join(tree, "robust_equilibrium_ros"), os.path.join(home, name))
    sys.path.insert(0, home)
    return importlib.import_module(name)


class EngineUnderTest:
    """One code's engine on the benchmark's stance, and its stages (module doc)."""

    def __init__(self, package):
        import importlib

        engine_module = importlib.import_module(package.__name__ + ".ros.engine")
        params = importlib.import_module(package.__name__ + ".ros.params")
        conversions = importlib.import_module(package.__name__ + ".ros.conversions")
        self.cdr = importlib.import_module(package.__name__ + ".ros.cdr")
        try:
            reader = importlib.import_module(package.__name__ + ".ros.trajectory_reader")
            self.read_trajectory = reader.read_trajectory
        except ImportError:              # the code before the C reader: measured the same way
            self.read_trajectory = self.cdr.decode_multidof_trajectory
        self.engine = engine_module.EquilibriumEngine(params.NodeConfig(method="pp"))
        self.engine.on_contacts(self.cdr.encode_pose_array(
            self.cdr.Header(1, 0, "world"),
            conversions.contact_poses(*biped_stance(step_length=0.1))))
        self.model = self.engine.stance.model

    def stages(self, decode, answer, engine, per_message) -> dict:
        """CPU per message [us] of each stage, each on its own messages (distinct's are
        never seen twice): decode, model.answer, encode, the whole on_trajectory."""
        views = [self.read_trajectory(message) for message in answer]
        answers = [self.model.answer(view.query) for view in views]   # each its own
        return {"decode_us": per_message(self.read_trajectory, decode),
                "answer_us": per_message(lambda view: self.model.answer(view.query), views),
                "encode_us": per_message(
                    lambda i: self.cdr.encode_answer(views[i].header_bytes, views[i].query,
                                                     answers[i]), range(len(views))),
                "engine_us": per_message(self.engine.on_trajectory, engine)}


def engine_stages(cases: str, kinds: list[str], messages: int, repeats: int,
                  baseline: str | None = None) -> int:
    """``--engine``: each stage's CPU per message in this process (module doc)."""
    import gc

    import robust_equilibrium_ros

    codes = {"this code": EngineUnderTest(robust_equilibrium_ros)}
    if baseline is not None:
        codes["baseline"] = EngineUnderTest(package_under_another_name(baseline))
    batches = sorted({int(case.split("@")[0]) for case in cases.split(",")})
    info = machine()
    rng, rows, stamp = np.random.default_rng(0), [], [0]

    def per_message(function, items) -> float:
        gc.disable()
        started = time.thread_time_ns()
        for item in items:
            function(item)
        elapsed = (time.thread_time_ns() - started) / len(items) / 1e3
        gc.enable()
        return elapsed

    for batch in batches:
        for kind in kinds:
            coms, accelerations = case_arrays(rng, batch, kind)

            def fresh():
                out = []
                for _ in range(messages):
                    stamp[0] += 1
                    out.append(cdr.encode_multidof_trajectory(
                        stamp_header(stamp[0]), coms,
                        message_accelerations(accelerations, stamp[0])))
                return out

            warm_up = fresh()[:20]
            for code in codes.values():
                for message in warm_up:
                    code.engine.on_trajectory(message)
            samples = {name: [] for name in codes}
            for round_ in range(repeats):
                # the same messages for every code, in turns (which goes first alternates)
                decode, answer, engine = fresh(), fresh(), fresh()
                names = list(codes) if round_ % 2 == 0 else list(codes)[::-1]
                for name in names:
                    samples[name].append(codes[name].stages(decode, answer, engine,
                                                            per_message))
            for name in codes:
                row = {"code": name, "points": batch, "accelerations": kind,
                       **{stage: float(np.median([s[stage] for s in samples[name]]))
                          for stage in samples[name][0]}}
                print(json.dumps(row), flush=True)
                rows.append(row)
    compared = f" --baseline {baseline}" if baseline else ""
    lines = ["# The node's engine with CoM trajectories, per stage (issue 18)", "",
             f"Command: `python -m benchmarks.bench_node_trajectory --engine --cases "
             f"{cases} --kinds {','.join(kinds)} --messages "
             f"{messages} --repeats {repeats}{compared}` (no DDS: the node's "
             "EquilibriumEngine in one process, config/params.yaml's pp, the node "
             "benchmark's stance and messages, every stage on messages of its own); CPU "
             "(thread_time) per message, medians over the repeats"
             + (", the baseline's package (another tree) beside this one, fed the same "
                "messages in alternating turns" if baseline else "")
             + ". engine = the whole on_trajectory (decode, answer, encode, counters): the "
             "node's callback minus rclpy's receive and publish; a static trajectory is "
             "answered by the result writer in one C call, not model.answer (its column: "
             "what answer would cost).", "",
             f"Machine: {machine_line(info)}.", ""]
    table = []
    for r in rows:
        ratio = ""
        if baseline:
            base = next(b for b in rows if b["code"] == "baseline"
                        and b["points"] == r["points"]
                        and b["accelerations"] == r["accelerations"])
            ratio = f"{r['engine_us'] / base['engine_us']:.2f}x"
        table.append([r["code"], r["points"], r["accelerations"], f"{r['decode_us']:.0f}",
                      f"{r['answer_us']:.0f}", f"{r['encode_us']:.0f}",
                      f"{r['engine_us']:.0f}", ratio])
    lines.append(markdown_table(["code", "points", "accelerations", "decode [us]",
                                 "model.answer [us]", "encode [us]", "engine [us]",
                                 "engine / baseline"], table))
    write_results("node_trajectory_engine", {"machine": info, "rows": rows}, "\n".join(lines))
    print("\n".join(lines))
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--cases", default="100@100,100@1000")
    parser.add_argument("--kinds", default="distinct")
    parser.add_argument("--serve-echo", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--engine", action="store_true",
                        help="each stage's CPU per message in this process, no DDS")
    parser.add_argument("--messages", type=int, default=300, help="--engine: per round")
    parser.add_argument("--repeats", type=int, default=5, help="--engine: rounds")
    parser.add_argument("--baseline", help="--engine: a source tree whose engine runs beside "
                        "this one (module doc)")
    args, ros_args = parser.parse_known_args(argv)
    if args.serve_echo:
        serve_echo(ros_args)
        return 0
    if args.engine:
        return engine_stages(args.cases, args.kinds.split(","), args.messages, args.repeats,
                             args.baseline)
    cases = [(*(int(v) for v in case.split("@")), kind) for kind in args.kinds.split(",")
             for case in args.cases.split(",")]
    info, load_before = machine(), os.getloadavg()
    servers = {
        "echo": subprocess.Popen(module_command(__file__, "--serve-echo", "--ros-args",
                                                "-r", f"__node:={ECHO_NAMESPACE[1:]}"),
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                 cwd=ROOT),
        "node": subprocess.Popen([str(BIN / "equilibrium_node"), "--ros-args",
                                  "--params-file", str(ROOT / "config" / "params.yaml"),
                                  "-p", f"qos_depth:={QOS_DEPTH}"],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)}
    rows = []
    rclpy.init()
    try:
        client = TrajectoryClient()
        client.spin_in_background("events")
        deadline = time.monotonic() + 30
        while not client.ready():
            if time.monotonic() > deadline:
                raise TimeoutError("the servers did not show up")
            time.sleep(0.05)
        client.publish_stance(*biped_stance(step_length=0.1), stamp_ns=1_000_000_000)
        time.sleep(1.0)
        rng = np.random.default_rng(0)
        counter = [10_000_000_000]
        for batch, rate, kind in cases:
            coms, accelerations = case_arrays(rng, batch, kind)
            client.run("node", coms, accelerations, 50, 1.0, counter)      # warm-up
            for target in ("echo", "node"):
                before = cpu_seconds(servers[target].pid)
                row = {"target": target, "points": batch, "rate_hz": rate,
                       "accelerations": kind,
                       "load_avg_1min": round(os.getloadavg()[0], 2),
                       **client.run(target, coms, accelerations, rate, args.seconds,
                                    counter)}
                row["cpu_us_per_message"] = round(
                    (cpu_seconds(servers[target].pid) - before) / row["sent"] * 1e6, 1)
                if target == "node":
                    row["statuses_seen"] = sorted(client.statuses)
                client.statuses.clear()
                print(json.dumps(row), flush=True)
                rows.append(row)
    finally:
        rclpy.try_shutdown()
        for server in servers.values():
            stop_server(server)
    lines = ["# The node with CoM trajectories (issue 18)", "",
             f"Command: `python -m benchmarks.bench_node_trajectory --seconds {args.seconds:g} "
             f"--cases {args.cases} --kinds {args.kinds}`; accelerations: distinct = every "
             "point of every message its own, drawn independently; smooth = every point its "
             "own along a smooth trajectory (consecutive knots close); shared = one per "
             "message; static = none.",
             "", f"Machine: {machine_line(info)}. Load average before / after: "
             f"{' '.join(f'{x:.2f}' for x in load_before)} / "
             f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}.", ""]
    table = []
    for batch, rate, kind in cases:
        echo, node = (next(r for r in rows if r["target"] == target and r["rate_hz"] == rate
                           and r["points"] == batch and r["accelerations"] == kind)
                      for target in ("echo", "node"))

        def fmt(value):
            return "n/a" if value is None else f"{value:.3f}"

        table.append([f"{batch} points @ {rate} Hz, {kind}", f"{fmt(echo['p50_ms'])} / "
                      f"{fmt(echo['p99_ms'])}", f"{fmt(node['p50_ms'])} / {fmt(node['p99_ms'])}",
                      f"{node['lost']} of {node['sent']} ({node['rate_achieved']} Hz sent)",
                      f"{echo['lost']} of {echo['sent']} ({echo['rate_achieved']} Hz sent)",
                      f"{node['cpu_us_per_message']:.0f} / {echo['cpu_us_per_message']:.0f}",
                      ", ".join(map(str, node["statuses_seen"]))])
    lines += [markdown_table(["case", "echo p50 / p99 [ms]", "node p50 / p99 [ms]",
                              "node lost", "echo lost", "CPU node / echo [us per message]",
                              "statuses seen"], table)]
    write_results("node_trajectory", {"machine": info, "rows": rows}, "\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
