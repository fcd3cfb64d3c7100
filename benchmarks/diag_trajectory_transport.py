#!/usr/bin/env python3
"""Who loses bench_node_trajectory's raw-echo messages at 1 kHz (issue 18, item 6)?

One case per run, each against a fresh raw echo that counts what it receives (the
benchmark's echo plus a counter, written to a file when it stops), the client of
bench_node_trajectory.py sending 100-point trajectories at ``--rate`` for ``--seconds`` s,
in two ways, alternated per round:

- ``encode``: the benchmark's sender before this script, ``cdr.encode_multidof_trajectory``
  per message inside the timed loop (a Python loop over the points);
- ``template``: the benchmark's sender now (``TrajectoryBytes``: encoded once, the stamp
  and accelerations patched per message).

Per run: messages sent, received by the echo, answers received by the client, so a loss is
placed before the echo's callback (the client's writer history or the echo's reader
history) or after it (the client's reader history: the client did not take its answers in
time); the client's CPU per message sent (its sending thread; the whole process, its
executor's receive path included) and the echo's; the round trip's p50/p99.

    python -m benchmarks.diag_trajectory_transport [--seconds 5] [--rounds 2]
                                                   [--kinds static,smooth]

Inside a DDS sandbox. Results: benchmarks/results/trajectory_transport.{md,json}.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks import bench_node_trajectory as bench  # sets the ROS environment first
from benchmarks.bench_node_latency import ROOT, cpu_seconds, stop_server
from benchmarks.common import machine, machine_line, markdown_table, module_command, write_results

import numpy as np  # noqa: E402  (after the benchmark's environment)
import rclpy  # noqa: E402
from rclpy.node import Node  # noqa: E402
from trajectory_msgs.msg import MultiDOFJointTrajectory  # noqa: E402

from benchmarks.client import serve_until_shutdown  # noqa: E402
from robust_equilibrium_ros.ros import cdr  # noqa: E402
from robust_equilibrium_ros.ros.client import stream_qos  # noqa: E402


def serve_counting_echo(count_file: str, ros_args: list[str]) -> None:
    """bench_node_trajectory's raw echo, counting the messages its callback received."""
    rclpy.init(args=ros_args)
    node = Node("echo")
    echo = node.create_publisher(MultiDOFJointTrajectory, "~/echo", stream_qos(bench.QOS_DEPTH))
    count = [0]

    def on_trajectory(data: bytes) -> None:
        count[0] += 1
        echo.publish(data)

    node.create_subscription(MultiDOFJointTrajectory, "~/query_trajectory", on_trajectory,
                             stream_qos(bench.QOS_DEPTH), raw=True)
    serve_until_shutdown(node)
    Path(count_file).write_text(str(count[0]))


class EncodedEachTime:
    """The sender before TrajectoryBytes: one full encode per message."""

    def __init__(self, coms, accelerations):
        self.coms, self.accelerations = coms, accelerations

    def message(self, stamp_ns: int) -> bytes:
        return cdr.encode_multidof_trajectory(
            bench.stamp_header(stamp_ns), self.coms,
            bench.message_accelerations(self.accelerations, stamp_ns))

    def check(self, stamp_ns: int) -> None:
        pass


class DiagnosisClient(bench.TrajectoryClient):
    sender = "template"

    def messages_for(self, coms, accelerations):
        if self.sender == "encode":
            return EncodedEachTime(coms, accelerations)
        return super().messages_for(coms, accelerations)

    def echo_matched(self) -> bool:
        return (self.publishers_["echo"].get_subscription_count() > 0
                and self.results_["echo"].get_publisher_count() > 0)


def one_run(client, sender, kind, rate, seconds, counter) -> dict:
    count_file = os.path.join(tempfile.gettempdir(), f"trajectory_echo_count_{os.getpid()}")
    echo = subprocess.Popen(module_command(__file__, "--serve-echo", count_file, "--ros-args",
                                           "-r", f"__node:={bench.ECHO_NAMESPACE[1:]}"),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
    try:
        deadline = time.monotonic() + 30
        while not client.echo_matched():
            if time.monotonic() > deadline:
                raise TimeoutError("the echo did not show up")
            time.sleep(0.05)
        time.sleep(0.5)
        coms, accelerations = bench.case_arrays(np.random.default_rng(0), 100, kind)
        client.sender = sender
        before = cpu_seconds(echo.pid)
        row = {"sender": sender, "accelerations": kind, "rate_hz": rate,
               "load_avg_1min": round(os.getloadavg()[0], 2),
               **client.run("echo", coms, accelerations, rate, seconds, counter)}
        row["echo_cpu_us_per_message"] = round(
            (cpu_seconds(echo.pid) - before) / row["sent"] * 1e6, 1)
    finally:
        stop_server(echo)
    row["echo_received"] = int(Path(count_file).read_text())
    os.unlink(count_file)
    row["lost_before_echo"] = row["sent"] - row["echo_received"]
    row["lost_after_echo"] = row["echo_received"] - (row["sent"] - row["lost"])
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--rate", type=int, default=1000)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--kinds", default="static,smooth")
    parser.add_argument("--serve-echo", metavar="COUNT_FILE", help=argparse.SUPPRESS)
    args, ros_args = parser.parse_known_args(argv)
    if args.serve_echo:
        serve_counting_echo(args.serve_echo, ros_args)
        return 0
    info, load_before = machine(), os.getloadavg()
    rows, counter = [], [10_000_000_000]
    rclpy.init()
    try:
        client = DiagnosisClient()
        client.spin_in_background("events")
        for _ in range(args.rounds):
            for kind in args.kinds.split(","):
                for sender in ("encode", "template"):
                    row = one_run(client, sender, kind, args.rate, args.seconds, counter)
                    print(json.dumps(row), flush=True)
                    rows.append(row)
    finally:
        rclpy.try_shutdown()
    lines = ["# Who loses the raw echo's 100-point trajectories at 1 kHz (issue 18)", "",
             f"Command: `python -m benchmarks.diag_trajectory_transport --seconds "
             f"{args.seconds:g} --rate {args.rate} --rounds {args.rounds} --kinds "
             f"{args.kinds}` (module doc): sender `encode` = the benchmark's client before, "
             "one cdr.encode_multidof_trajectory per message in the timed loop; `template` = "
             "now (TrajectoryBytes). Lost before the echo = sent - the echo's callbacks; "
             "after = the echo's callbacks - answers the client received.", "",
             f"Machine: {machine_line(info)}. Load average before / after: "
             f"{' '.join(f'{x:.2f}' for x in load_before)} / "
             f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}.", "",
             markdown_table(
                 ["sender", "accelerations", "sent (Hz achieved)", "echo received",
                  "client received", "lost before / after the echo", "p50 / p99 [ms]",
                  "client CPU send / process [us per message]", "echo CPU [us per message]",
                  "load"],
                 [[r["sender"], r["accelerations"], f"{r['sent']} ({r['rate_achieved']})",
                   r["echo_received"], r["sent"] - r["lost"],
                   f"{r['lost_before_echo']} / {r['lost_after_echo']}",
                   f"{r['p50_ms'] or float('nan'):.2f} / {r['p99_ms'] or float('nan'):.1f}",
                   f"{r['client_send_cpu_us_per_message']:.0f} / "
                   f"{r['client_cpu_us_per_message']:.0f}",
                   f"{r['echo_cpu_us_per_message']:.0f}", r["load_avg_1min"]] for r in rows])]
    write_results("trajectory_transport", {"machine": info, "rows": rows}, "\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
