#!/usr/bin/env python3
"""Where a query sent right after a new stance spends its round trip: timestamps on one
clock (CLOCK_REALTIME, ``time.time_ns``) in the client and in the node.

``python benchmarks/trace_stance_rtt.py [--queries 1000] [--out FILE] [--tree CHECKOUT]``
runs ``bench_node_latency.stance_switch``'s protocol (a real client at 100 Hz, a new
distinct stance before every other query, 100 CoMs, the EventsExecutor on both sides)
against ``equilibrium_node`` started through this script's ``--serve-node``, which wraps,
without changing them, every subscription callback (its start and end, and the stamp in
the message's header: which query or stance it was), every timer callback, every publish
call (wall and thread CPU time) and Python's garbage collector (gc.callbacks). The client
records per query: the stance's publish call (start, end, CPU), the query's publish call
and the arrival of its result (first thing in the raw callback).

DDS's own reception time (MessageInfo) is not recorded: rclpy's EventsExecutor (Jazzy)
fails on a callback that asks for it ("SystemError: null argument to internal routine").

Prints, for both kinds of query, the p50 of each interval, and writes the raw events to
``--out`` (JSON; ``--analyse FILE`` prints them again). Run it, like every DDS
benchmark, with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a ROS_DOMAIN_ID of its own (we
ran it in a network namespace of its own, so that no other process's traffic shares it).
The wrappers are installed on rclpy's ``Node`` and ``Publisher`` classes before the node
module is imported; the node's code is the checkout's (``--tree``: another one's).
"""
from __future__ import annotations

import argparse
import gc
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from struct import unpack_from

ROOT = Path(__file__).resolve().parents[1]
# the package of --tree (the node's process) or of this checkout
TREE = os.environ.get("TRACE_STANCE_TREE", str(ROOT))
for _path in dict.fromkeys((str(ROOT), TREE)):
    if _path not in sys.path:
        sys.path.insert(0, _path)
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

now_ns = time.time_ns  # CLOCK_REALTIME, one clock for both processes
thread_ns = time.thread_time_ns


# --------------------------------------------------------------------------- node side

def serve_node(out: str, ros_args: list[str]) -> int:
    """Run equilibrium_node's main with every callback and GC pass timestamped."""
    import rclpy.node
    import rclpy.publisher

    events: list[tuple] = []
    record = events.append
    create_subscription = rclpy.node.Node.create_subscription
    create_timer = rclpy.node.Node.create_timer

    def traced_subscription(self, msg_type, topic, callback, qos, **kwargs):
        name = topic
        durability = getattr(qos, "durability", None)
        if "contacts" in topic:
            name = f"contacts/{int(durability)}"

        def timed(msg, name=name, callback=callback):
            start = now_ns()
            try:
                return callback(msg)
            finally:
                end = now_ns()
                sec, nanosec = unpack_from("<iI", msg, 4)  # the header's stamp
                record(("sub", name, sec * 1_000_000_000 + nanosec, 0, start, end,
                        len(msg)))
        return create_subscription(self, msg_type, topic, timed, qos, **kwargs)

    def traced_timer(self, period, callback, *args, **kwargs):
        label = getattr(callback, "__name__", "timer")

        def timed(label=label, callback=callback):
            start = now_ns()
            try:
                return callback()
            finally:
                record(("timer", label, 0, 0, start, now_ns(), 0))
        return create_timer(self, period, timed, *args, **kwargs)

    publish = rclpy.publisher.Publisher.publish

    def traced_publish(self, msg):
        start, cpu = now_ns(), thread_ns()
        try:
            return publish(self, msg)
        finally:
            record(("pub", self.topic_name, 0, 0, start, now_ns(), thread_ns() - cpu))

    rclpy.node.Node.create_subscription = traced_subscription
    rclpy.publisher.Publisher.publish = traced_publish
    rclpy.node.Node.create_timer = traced_timer
    gc_started = [0]

    def on_gc(phase, info):
        if phase == "start":
            gc_started[0] = now_ns()
        else:
            record(("gc", str(info["generation"]), 0, 0, gc_started[0], now_ns(),
                    info["collected"]))
    gc.callbacks.append(on_gc)

    from robust_equilibrium_ros.ros import node
    try:
        return node.main(["equilibrium_node", "--ros-args", *ros_args])
    finally:
        Path(out).write_text(json.dumps(events))


# --------------------------------------------------------------------------- client side

def run_client(queries: int, rate: float, batch: int, node_out: str,
               ros_params: list[str]) -> dict:
    import numpy as np
    import rclpy
    from sensor_msgs.msg import PointCloud2

    from benchmarks.bench_node_latency import (QOS_DEPTH, random_stances, stop_server)
    from benchmarks.client import NODE_NAMESPACE, BenchClient, com_poses, stamp_header
    from benchmarks.common import paced_ticks
    from robust_equilibrium_ros.ros import cdr
    from robust_equilibrium_ros.ros.conversions import contact_poses

    node = subprocess.Popen(
        [sys.executable, __file__, "--serve-node", node_out, "--", "--params-file",
         str(ROOT / "config" / "params.yaml"), "-p", f"qos_depth:={QOS_DEPTH}",
         *sum((["-p", p] for p in ros_params), [])],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    received: dict[int, tuple] = {}

    def on_cloud(data: bytes) -> None:
        arrived = now_ns()
        header, _, _ = cdr.decode_header(data)
        received[header.stamp_ns] = (0, arrived)

    rclpy.init()
    try:
        client = BenchClient("stance_trace_client", NODE_NAMESPACE)
        client.add_target("node", NODE_NAMESPACE, "result", PointCloud2, on_cloud,
                          QOS_DEPTH)
        client.spin_in_background("events")
        client.wait_matched(contacts=True, alive=lambda: node.poll() is None,
                            what="equilibrium_node")
        stances = random_stances(queries // 2 + 1, seed=11)
        client.publish_stance(*stances[0], stamp_ns=1_000_000_000)
        time.sleep(1.0)
        rng = np.random.default_rng(3)
        coms = com_poses(np.column_stack([rng.uniform(-0.2, 0.2, (batch, 2)),
                                          np.full(batch, 0.9)]))
        publisher = client.targets["node"].queries
        rows, cpus = {}, {}
        stamp = 10_000_000_000
        for index in paced_ticks(queries, rate):
            stamp += 1
            stance = (0, 0, 0)
            if index % 2:
                stance_stamp = 2_000_000_000 + index
                message = cdr.encode_pose_array(stamp_header(stance_stamp),
                                                contact_poses(*stances[index // 2 + 1]))
                start, cpu = now_ns(), thread_ns()
                client.contacts.publish(message)
                stance = (stance_stamp, start, now_ns())
                cpus[stamp] = [thread_ns() - cpu]
            data = cdr.encode_pose_array(stamp_header(stamp), coms)
            start, cpu = now_ns(), thread_ns()
            publisher.publish(data)
            rows[stamp] = (bool(index % 2), *stance, start, now_ns())
            cpus.setdefault(stamp, [0]).append(thread_ns() - cpu)
        deadline = time.monotonic() + 3.0
        while len(received) < len(rows) and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        rclpy.try_shutdown()
        stop_server(node)
    return {"client": {str(k): list(v) + [received.get(k, (0, 0))[1]]
                       for k, v in rows.items()},
            "client_cpu": {str(k): v for k, v in cpus.items()},
            "node": json.loads(Path(node_out).read_text())}


# --------------------------------------------------------------------------- analysis

def decompose(trace: dict) -> list[str]:
    """Per query, the intervals [us] between the client's and the node's timestamps;
    the p50 of each for the two kinds of query."""
    import numpy as np

    events = trace["node"]
    subs = [e for e in events if e[0] == "sub"]
    queries = {e[2]: e for e in subs if e[1].endswith("/query")}
    contacts: dict[int, list] = {}
    for e in sorted((e for e in subs if e[1].startswith("contacts")), key=lambda e: e[4]):
        contacts.setdefault(e[2], []).append(e)
    busy = sorted((e for e in events if e[0] in ("sub", "timer")), key=lambda e: e[4])
    gcs = [e for e in events if e[0] == "gc"]
    pubs: dict[str, list] = {}
    for e in events:
        if e[0] == "pub":
            pubs.setdefault(e[1].rsplit("/", 1)[-1], []).append(e)
    kinds: dict[bool, list[dict]] = {True: [], False: []}
    legs: dict[bool, list[dict]] = {True: [], False: []}

    def overlap(items, lo, hi):
        return sum(max(0, min(e[5], hi) - max(e[4], lo)) for e in items)

    for key, row in trace["client"].items():
        after, stance_stamp, s_start, s_end, q_start, q_end, r_py = row
        q = queries.get(int(key))
        if not r_py or q is None:
            continue
        result = [e for e in pubs.get("result", ()) if q[4] <= e[4] <= q[5]]
        item = {"round trip": r_py - q_start,
                "client: query publish call": q_end - q_start,
                "query publish -> node query callback start": q[4] - q_start,
                "  node busy in other callbacks meanwhile": overlap(
                    [e for e in busy if e is not q], q_start, q[4]),
                "  node GC meanwhile": overlap(gcs, q_start, q[4]),
                "node query callback": q[5] - q[4],
                "  GC inside it": overlap(gcs, q[4], q[5]),
                "node callback end -> client result callback": r_py - q[5]}
        if result:
            item["  callback start -> result publish start"] = result[0][4] - q[4]
            item["  result publish call"] = result[0][5] - result[0][4]
            item["  result publish end -> callback end"] = q[5] - result[0][5]
            item["node result publish start -> client result callback"] = \
                r_py - result[0][4]
            for topic in ("stance", "support_polygon"):
                inside = [e for e in pubs.get(topic, ()) if q[4] <= e[4] <= q[5]]
                if inside:
                    item[f"  {topic} publish call inside the query callback"] = \
                        inside[0][5] - inside[0][4]
        previous = [e for e in busy if e[5] <= q[4] and e is not q]
        if previous and q[4] - previous[-1][5] < 2_000_000:
            item["gap: previous callback end -> query callback start"] = \
                q[4] - previous[-1][5]
        cpu = trace.get("client_cpu", {}).get(key)
        if cpu:
            item["client: query publish call's CPU"] = cpu[1]
        if result:
            item["  result publish call's CPU"] = result[0][6]
        copies = contacts.get(stance_stamp, []) if after else []
        if result:  # the three legs that add up to the round trip (the means table)
            wait = q[4] - q_start
            first = [e for e in copies[:1] if e[4] < q[4]]
            twin = [(first[0][5], e[5]) for e in copies[1:2] if first and e[4] < q[4]]
            in_first = overlap(first, q_start, q[4])
            # the twin: the executor's dispatch after the first copy, and its callback
            in_twin = sum(max(0, min(b, q[4]) - max(a, q_start)) for a, b in twin)
            in_timers = overlap([e for e in busy if e[0] == "timer"], q_start, q[4])
            legs[after].append({
                "query publish -> node query callback start": wait,
                "  in the stance's callback": in_first,
                "  in the stance's twin (dispatch + callback)": in_twin,
                "  in timer callbacks": in_timers,
                "  the rest (transport, wake-up, dispatch)":
                    wait - in_first - in_twin - in_timers,
                "query callback start -> result publish start": result[0][4] - q[4],
                "result publish start -> client's result callback": r_py - result[0][4],
                "round trip": r_py - q_start})
        if after:
            item["client: stance publish call"] = s_end - s_start
            if cpu:
                item["client: stance publish call's CPU"] = cpu[0]
            item["client: stance publish start -> query publish start"] = q_start - s_start
            for n, e in enumerate(contacts.get(stance_stamp, [])):
                where = "before" if e[4] < q[4] else "after"
                item[f"stance copy {n + 1}: publish -> callback start"] = e[4] - s_start
                item[f"stance copy {n + 1}: callback ({e[1]}, {where} the query)"] = \
                    e[5] - e[4]
        kinds[after].append(item)
    lines = ["| interval [us], p50 over the queries | after a new stance | unchanged stance |",
             "|---|---|---|"]
    keys = list(dict.fromkeys(k for rows in kinds.values() for row in rows for k in row))
    for key in keys:
        cells = []
        for after in (True, False):
            values = [row[key] for row in kinds[after] if key in row]
            cells.append(f"{np.median(values) * 1e-3:.1f}" + (
                f" (n={len(values)})" if len(values) != len(kinds[after]) else "")
                if values else "-")
        lines.append(f"| {key} | {cells[0]} | {cells[1]} |")
    lines.append(f"\nqueries: {len(kinds[True])} after a new stance, {len(kinds[False])} "
                 "on an unchanged one")
    # means add up; the queries whose round trip is above their kind's p90 are left out
    # (a machine shared with other jobs stalls a few for milliseconds, which would own
    # the means)
    kept = {}
    for after in (True, False):
        trips = [row["round trip"] for row in legs[after]]
        cut = np.percentile(trips, 90) if trips else 0
        kept[after] = [row for row in legs[after] if row["round trip"] <= cut]
    lines += ["", "| leg [us], mean over the queries up to their p90 round trip (the legs "
              "add up) | after a new stance | unchanged stance | difference |",
              "|---|---|---|---|"]
    for key in kept[True][0] if kept[True] and kept[False] else ():
        means = [float(np.mean([row[key] for row in kept[after]])) * 1e-3
                 for after in (True, False)]
        lines.append(f"| {key} | {means[0]:.1f} | {means[1]:.1f} | "
                     f"{means[0] - means[1]:+.1f} |")
    return lines


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--serve-node", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--queries", type=int, default=1000)
    parser.add_argument("--rate", type=float, default=100.0)
    parser.add_argument("--out", default=None, help="the raw events (JSON)")
    parser.add_argument("--param", action="append", default=[],
                        help="a node parameter name:=value")
    parser.add_argument("--analyse", default=None, help="only analyse a saved --out file")
    parser.add_argument("--tree", default=None,
                        help="run the node on the package of this checkout (its C "
                             "extensions built), e.g. an older commit")
    args, rest = parser.parse_known_args()
    if args.serve_node:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        return serve_node(args.serve_node, [a for a in rest if a != "--"])
    if args.tree:  # the node's process imports the package from there
        os.environ["TRACE_STANCE_TREE"] = str(Path(args.tree).resolve())
    if args.analyse:
        trace = json.loads(Path(args.analyse).read_text())
    else:
        with tempfile.TemporaryDirectory() as scratch:
            trace = run_client(args.queries, args.rate, 100, f"{scratch}/node.json",
                               args.param)
        trace["load_avg_1min"] = os.getloadavg()[0]
        if args.out:
            Path(args.out).write_text(json.dumps(trace))
    print("\n".join(decompose(trace)))
    print(f"load {trace.get('load_avg_1min')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
