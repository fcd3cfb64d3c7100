#!/usr/bin/env python3
"""Soak: a 1 kHz controller sending 100 CoMs per cycle for 10 minutes, with a new stance
every second, against ``equilibrium_node`` started like a user would.

What it reports (benchmarks/results/soak.md and .json):

- lost results: queries without a result 5 s after the last one was sent (target 0);
- round-trip latency (client publish -> result bytes received) p50 / p99 / max per minute;
- the node's RSS (``VmRSS`` of /proc/<pid>/status) at start, every minute and at the end
  (target: growth < 10 MB);
- statuses seen in the results (all should be 0), the node's own /diagnostics counters
  (cache evictions, undecodable messages), its exit code on SIGINT, and the load average
  (the machine is shared: 2 cores).

Every stance is new (the feet move: step length and width follow an irrational rotation,
one in three is single support), so the cache (``cache_size`` models) is also evicting all
the time. Discovery stays on this machine, on its own ROS_DOMAIN_ID.

Usage:
    python -m benchmarks.bench_soak                    # 10 min, writes results/soak.*
    python -m benchmarks.bench_soak --minutes 0.5 --output soak_short
    python -m benchmarks.bench_soak --rate 1000 --batch 100 --stance-period 1.0 --domain 101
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
RESULTS = ROOT / "benchmarks" / "results"
BIN = Path(sys.executable).parent
DEFAULT_DOMAIN = 101  # the benchmarks' and tests' domains are <= 100
GOLDEN = (5 ** 0.5 - 1) / 2


def _parse() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0, help="soak length [min]")
    parser.add_argument("--rate", type=float, default=1000.0, help="queries per second")
    parser.add_argument("--batch", type=int, default=100, help="CoMs per query")
    parser.add_argument("--stance-period", type=float, default=1.0,
                        help="a new stance every this many seconds")
    parser.add_argument("--window", type=float, default=60.0,
                        help="seconds per reported window (a minute)")
    parser.add_argument("--domain", type=int, default=DEFAULT_DOMAIN, help="ROS_DOMAIN_ID")
    parser.add_argument("--output", default="soak", help="results file stem")
    parser.add_argument("--qos-depth", type=int, default=None,
                        help="history depth of query/result on both sides (default: the "
                             "node's config/params.yaml value, 100)")
    parser.add_argument("--node-arg", action="append", default=[],
                        help="extra '-p name:=value' for the node (repeatable)")
    return parser.parse_args()


ARGS = _parse() if __name__ == "__main__" else None
if ARGS is not None:
    os.environ["ROS_DOMAIN_ID"] = str(ARGS.domain)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PolygonStamped  # noqa: E402
from sensor_msgs.msg import PointCloud2  # noqa: E402

from robust_equilibrium_ros.ros import cdr  # noqa: E402
from robust_equilibrium_ros.examples import biped_stance  # noqa: E402
from robust_equilibrium_ros.ros.params import NodeConfig  # noqa: E402
from robust_equilibrium_ros.ros.client import NODE_NAME, latched_qos  # noqa: E402

from benchmarks.client import NODE_NAMESPACE, BenchClient, arrival, com_poses  # noqa: E402

SERVER = NODE_NAMESPACE
STAMP_BASE = 1_700_000_000 * 1_000_000_000  # query i has stamp STAMP_BASE + i [ns]


def rss_kib(pid: int) -> int | None:
    """``VmRSS`` of a process [KiB], None when it is gone."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def soak_stance(index: int):
    """The ``index``-th stance of the soak: always new (irrational rotation)."""
    phase = (index * GOLDEN) % 1.0
    return biped_stance(step_length=-0.25 + 0.5 * phase,
                        stance_width=0.15 + 0.2 * ((index * GOLDEN * GOLDEN) % 1.0),
                        single_support=index % 3 == 2)


class SoakClient(BenchClient):
    """Paced queries, a stance per period, arrival times by sequence number."""

    def __init__(self, capacity: int, qos_depth: int):
        super().__init__("soak_client", SERVER)
        self.add_target("node", SERVER, "result", PointCloud2, self.on_result, qos_depth)
        self.create_subscription(DiagnosticArray, "/diagnostics", self.on_diagnostics, 10)
        self.polygon_stamps: set[int] = set()
        self.create_subscription(PolygonStamped, f"{SERVER}/support_polygon",
                                 self.on_polygon, latched_qos())
        self.sent = np.full(capacity, np.nan)
        self.received = np.full(capacity, np.nan)
        self.duplicates = 0
        self.foreign = 0
        self.statuses = np.zeros(256, np.int64)
        self.sampled = 0
        self.diagnostics: dict[str, str] = {}

    def on_result(self, data: bytes) -> None:
        now, stamp_ns = arrival(data)
        index = stamp_ns - STAMP_BASE
        if not 0 <= index < len(self.received):
            self.foreign += 1
            return
        if not np.isnan(self.received[index]):
            self.duplicates += 1
        self.received[index] = now
        if index % 50 == 0:  # sample the statuses (decoding each costs client CPU)
            status = cdr.decode_result_cloud(data).points["status"]
            self.statuses += np.bincount(status, minlength=256)
            self.sampled += 1

    def on_diagnostics(self, message: DiagnosticArray) -> None:
        for status in message.status:
            if status.name.startswith(NODE_NAME):
                self.diagnostics = {v.key: v.value for v in status.values}

    def on_polygon(self, message: PolygonStamped) -> None:
        self.polygon_stamps.add(message.header.stamp.sec * 1_000_000_000
                                + message.header.stamp.nanosec)

    def publish_soak_stance(self, index: int, stamp_ns: int) -> None:
        self.publish_stance(*soak_stance(index), stamp_ns=stamp_ns)


def start_node(extra: list[str]) -> subprocess.Popen:
    command = [str(BIN / "equilibrium_node"), "--ros-args", "--params-file",
               str(ROOT / "config" / "params.yaml")]
    for value in extra:
        command += ["-p", value]
    (ROOT / "log").mkdir(exist_ok=True)
    log = open(ROOT / "log" / "soak_node.log", "w")  # noqa: SIM115 - the child keeps it
    return subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT,
                            env=dict(os.environ, PYTHONUNBUFFERED="1"))


def run(args) -> dict:
    RESULTS.mkdir(parents=True, exist_ok=True)
    duration = args.minutes * 60.0
    total = int(round(duration * args.rate))
    extra = list(args.node_arg)
    if args.qos_depth:
        extra.append(f"qos_depth:={args.qos_depth}")
    node = start_node(extra)
    rss_boot = None
    rclpy.init()
    # the client's query publisher and result subscription get the node's depth (README)
    qos_depth = args.qos_depth or NodeConfig().qos_depth
    client = SoakClient(total, qos_depth=qos_depth)
    spinner = client.spin_in_background("events")
    try:
        deadline = time.monotonic() + 30.0
        client.wait_matched(30.0, contacts=True, alive=lambda: node.poll() is None,
                            what="equilibrium_node")
        rss_boot = rss_kib(node.pid)
        # stance 0 first, and its polygon back: the first queries must not race it
        client.publish_soak_stance(0, STAMP_BASE - 10**9)
        while STAMP_BASE - 10**9 not in client.polygon_stamps:
            if time.monotonic() > deadline + 30.0:
                raise RuntimeError("no support polygon for the first stance")
            time.sleep(0.01)
        rng = np.random.default_rng(0)
        period = 1.0 / args.rate
        stance_every = max(1, int(round(args.stance_period * args.rate)))
        window_queries = int(round(args.window * args.rate))
        com_sets = [np.column_stack([rng.uniform(-0.35, 0.35, (args.batch, 2)),
                                     np.full(args.batch, 0.9)]) for _ in range(16)]
        poses = [com_poses(c) for c in com_sets]
        samples = []  # (query index, seconds since start, RSS KiB, load average)
        stance_index = 1
        start = time.perf_counter()
        for i in range(total):
            target = start + i * period
            delay = target - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            if i % stance_every == 0 and i:
                client.publish_soak_stance(stance_index, STAMP_BASE - 10**9 + stance_index)
                stance_index += 1
            if i % window_queries == 0:
                samples.append((i, time.perf_counter() - start, rss_kib(node.pid),
                                os.getloadavg()[0]))
            client.sent[i] = client.publish_query("node", STAMP_BASE + i,
                                                  poses[(i // stance_every) % len(poses)])
        sending = time.perf_counter() - start
        samples.append((total, sending, rss_kib(node.pid), os.getloadavg()[0]))
        wait_until = time.monotonic() + 5.0
        while np.isnan(client.received).any() and time.monotonic() < wait_until:
            time.sleep(0.05)
        time.sleep(1.5)  # one more /diagnostics
        rss_end = rss_kib(node.pid)
        alive = node.poll() is None
    finally:
        rclpy.try_shutdown()
        spinner.join(5.0)
        if node.poll() is None:
            node.send_signal(signal.SIGINT)
        try:
            exit_code = node.wait(15)
        except subprocess.TimeoutExpired:
            node.kill()
            exit_code = "killed after 15 s (hang)"

    trips = (client.received - client.sent) * 1e3
    windows = []
    for (first, t0, rss, load), (last, t1, _, _) in zip(samples, samples[1:]):
        chunk = trips[first:last]
        got = chunk[np.isfinite(chunk)]
        windows.append({
            "minute": len(windows) + 1, "queries": int(last - first),
            "rate_achieved": round((last - first) / max(t1 - t0, 1e-9), 1),
            "lost": int(np.isnan(chunk).sum()),
            "p50_ms": float(np.percentile(got, 50)) if got.size else None,
            "p99_ms": float(np.percentile(got, 99)) if got.size else None,
            "max_ms": float(got.max()) if got.size else None,
            "rss_start_mib": None if rss is None else round(rss / 1024, 2),
            "load_avg_1min": round(load, 2)})
    got = trips[np.isfinite(trips)]
    rss_start = samples[0][2]
    statuses = {str(code): int(count) for code, count in enumerate(client.statuses) if count}
    return {
        "command": "python " + " ".join(["-m", "benchmarks.bench_soak"] + sys.argv[1:]),
        "minutes": args.minutes, "rate_hz": args.rate, "batch": args.batch,
        "stance_period_s": args.stance_period, "stances": stance_index,
        "sent": total, "lost": int(np.isnan(trips).sum()),
        "duplicates": client.duplicates, "foreign": client.foreign,
        "qos_depth": qos_depth,
        "rss_after_minute_1_mib": (windows[1]["rss_start_mib"] if len(windows) > 1
                                   else None),
        "node_queries": int(client.diagnostics.get("queries", -1)),
        "rate_achieved": round(total / sending, 1),
        "p50_ms": float(np.percentile(got, 50)) if got.size else None,
        "p99_ms": float(np.percentile(got, 99)) if got.size else None,
        "max_ms": float(got.max()) if got.size else None,
        "rss_boot_mib": None if rss_boot is None else round(rss_boot / 1024, 2),
        "rss_start_mib": None if rss_start is None else round(rss_start / 1024, 2),
        "rss_end_mib": None if rss_end is None else round(rss_end / 1024, 2),
        "rss_growth_mib": (None if rss_start is None or rss_end is None
                           else round((rss_end - rss_start) / 1024, 2)),
        "sampled_results": client.sampled, "sampled_statuses": statuses,
        "node_alive_at_end": alive, "node_exit_code": exit_code,
        "node_diagnostics": client.diagnostics,
        "load_avg_end": [round(v, 2) for v in os.getloadavg()], "cpus": os.cpu_count(),
        "windows": windows,
    }


def _growth_after_minute_1(row: dict) -> str:
    after = row.get("rss_after_minute_1_mib")
    if after is None or row["rss_end_mib"] is None:
        return "-"
    return f"{row['rss_end_mib'] - after:.2f}"


def _fmt(value) -> str:
    return "-" if value is None else f"{value:.3f}"


def write_report(row: dict, stem: str) -> None:
    d = row["node_diagnostics"]
    lines = [
        "# Soak: 1 kHz x 100 CoMs, a new stance every second", "",
        f"Command: `{row['command']}` ({row['minutes']:g} min, {row['rate_hz']:g} Hz x "
        f"{row['batch']} CoMs, a new stance every {row['stance_period_s']:g} s, node = "
        "`equilibrium_node --ros-args --params-file config/params.yaml` (its defaults: pp, "
        f"events executor, cache_size 32; qos_depth {row['qos_depth']} on both sides), "
        f"{row['cpus']} shared CPUs).", "",
        "Round trip = client publish -> result bytes received [ms]. Lost = queries without "
        "a result 5 s after the last one was sent; `node saw` = the node's own query counter"
        " (/diagnostics), so `sent - node saw` were lost before the node's callback (DDS "
        "history overflow while the node was descheduled) and `node saw - received` after "
        "it. RSS = VmRSS of the node process, `start` after discovery and the first stance, "
        "before the first query. The per-minute table shows where it grows: the first minute"
        " fills the model cache (`cache_size` models) and the DDS histories (`qos_depth` "
        "queries and results).", "",
        "| sent | node saw | lost | duplicates | stances | achieved [Hz] | p50 | p99 | max "
        "| RSS boot [MiB] | RSS start | RSS end | growth [MiB] | node exit |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        f"| {row['sent']} | {row['node_queries']} | {row['lost']} | {row['duplicates']} | "
        f"{row['stances']} | "
        f"{row['rate_achieved']} | {_fmt(row['p50_ms'])} | {_fmt(row['p99_ms'])} | "
        f"{_fmt(row['max_ms'])} | {row['rss_boot_mib']} | {row['rss_start_mib']} | "
        f"{row['rss_end_mib']} | {row['rss_growth_mib']} | {row['node_exit_code']} |", "",
        f"RSS growth after the first minute: {_growth_after_minute_1(row)} MiB.", "",
        "Per minute (RSS at the minute's start; load = 1-min load average then):", "",
        "| minute | queries | achieved [Hz] | lost | p50 | p99 | max | RSS [MiB] | load |",
        "|---|---|---|---|---|---|---|---|---|"]
    for w in row["windows"]:
        lines.append(f"| {w['minute']} | {w['queries']} | {w['rate_achieved']} | {w['lost']} "
                     f"| {_fmt(w['p50_ms'])} | {_fmt(w['p99_ms'])} | {_fmt(w['max_ms'])} | "
                     f"{w['rss_start_mib']} | {w['load_avg_1min']} |")
    lines += [
        "", f"Statuses in {row['sampled_results']} sampled results (every 50th), point "
        f"counts by code: {row['sampled_statuses']}. Load average at the end (1, 5, 15 min):"
        f" {row['load_avg_end']}.", "",
        "The node's last /diagnostics: "
        + ", ".join(f"{k} {d.get(k, '-')}" for k in (
            "queries", "cache_entries", "cache_hits", "cache_misses", "cache_evictions",
            "build_ms_max", "latency_ms_p99", "undecodable_queries", "undecodable_contacts",
            "points_status_5_internal_error")) + " (latency = inside the node's callback)."]
    (RESULTS / f"{stem}.md").write_text("\n".join(lines) + "\n")
    (RESULTS / f"{stem}.json").write_text(json.dumps(row, indent=1) + "\n")


def main() -> int:
    row = run(ARGS)
    write_report(row, ARGS.output)
    print(json.dumps({k: v for k, v in row.items() if k != "windows"}, indent=1))
    print(f"results: {RESULTS / (ARGS.output + '.md')}")
    return 0 if row["lost"] == 0 and row["node_exit_code"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
