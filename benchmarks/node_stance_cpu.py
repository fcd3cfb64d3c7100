#!/usr/bin/env python3
"""The CPU of the node's stance callback, in-process: ``python node_stance_cpu.py METHOD``.

``EquilibriumNode._on_contacts`` (twin filter, decode, validate, build, cache, publish the
stance and its polygon, the log line; since those outputs wait for the queries already
due, ``_on_contacts`` + ``_flush_stance``) on 200 distinct biped stances 5 ms apart (a
controller's new steps; every one a cache miss; the caches of the CPU as other processes
leave them), then on 200 more back to back (warm caches): this thread's CPU time per
callback [us], and the engine's part (``engine.on_contacts``). Prints one line of JSON.

It imports only what every checkout of the package since issue 15 has (ros.cdr,
ros.conversions, examples, ros.node.EquilibriumNode), so ``bench_node_latency.py --stance
--tree OLD`` can run it on an older checkout, side by side. The node is measured here
in-process (its callback's CPU cannot be told apart from the executor's in a process).
Set ROS_DOMAIN_ID / ROS_AUTOMATIC_DISCOVERY_RANGE (the driver inherits them).
"""
from __future__ import annotations

import json
import os
import sys
import time

import numpy as np
import rclpy

from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.ros import cdr
from robust_equilibrium_ros.ros.conversions import contact_poses
from robust_equilibrium_ros.ros.node import EquilibriumNode


def stance_cpu(method: str, stances: int = 200, pause: float = 0.005) -> dict:
    rclpy.init(args=["--ros-args", "-p", f"method:={method}", "-p", "cache_size:=1000"])
    node = EquilibriumNode()
    engine_cpu: list[int] = []
    on_contacts = node.engine.on_contacts

    def timed(*args, **kwargs):
        started = time.thread_time_ns()
        try:
            return on_contacts(*args, **kwargs)
        finally:
            engine_cpu.append(time.thread_time_ns() - started)
    node.engine.on_contacts = timed
    # since the stance's outputs wait for the queries already due: its whole cost is
    # _on_contacts + _flush_stance (older checkouts publish inside _on_contacts)
    flush = getattr(node, "_flush_stance", None)
    rng = np.random.default_rng(7)
    total = []
    try:
        for index in range(stances):
            points, normals, tangents = biped_stance(step_length=rng.uniform(-0.3, 0.3),
                                                     stance_width=rng.uniform(0.15, 0.35))
            data = cdr.encode_pose_array(cdr.Header(index + 1, 0, "world"),
                                         contact_poses(points, normals, tangents))
            time.sleep(pause)
            started = time.thread_time_ns()
            node._on_contacts(data, "contacts")
            if flush is not None:  # the outputs the executor runs next (a guard condition)
                flush()
            total.append(time.thread_time_ns() - started)
        assert node.engine.stance.model is not None, node.engine.stance.reason
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    skip = stances // 10  # the first ones warm the interpreter's caches
    total_us = np.array(total[skip:]) / 1e3
    engine_us = np.array(engine_cpu[skip:]) / 1e3
    return {"method": method, "stances": len(total_us), "pause_s": pause,
            "load_avg_1min": round(os.getloadavg()[0], 2),
            "callback_cpu_us_p50": round(float(np.median(total_us)), 1),
            "callback_cpu_us_p90": round(float(np.percentile(total_us, 90)), 1),
            "engine_cpu_us_p50": round(float(np.median(engine_us)), 1),
            "outside_engine_cpu_us_p50": round(float(np.median(total_us - engine_us)), 1)}


if __name__ == "__main__":
    method = sys.argv[1] if len(sys.argv) > 1 else "pp"
    paced = stance_cpu(method)
    warm = stance_cpu(method, pause=0.0)  # < 256 stances: the log limiter never prunes
    print(json.dumps(dict(paced, **{f"back_to_back_{key}": value for key, value in warm.items()
                                    if key.endswith("_p50")})))
