"""Faults through real DDS on this machine (issue 5, item 4): a stance switch racing a
query stream, a node restarted under a publishing client, a client that vanishes
mid-stream, and a storm of distinct stances against the bounded model cache.

Truth is the core (``build_model(...).check`` on the same stance); nothing asserts on
timing. Node restart: the client's stance publisher is RELIABLE + TRANSIENT_LOCAL (as the
node's contacts subscription), so a restarted node gets the last stance again without
the client re-publishing; queries sent while no node runs are not answered (there is no
node to answer them; volatile topic), every query sent once the node is back is.
"""
from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.ros import cdr
from robust_equilibrium_ros.ros.engine import Status

from reliability_helpers import assert_core_answer, biped, core
from ros_fixtures import entity, wait_until
from ros_fixtures import (DEFAULT_METHOD, domain_id, in_process_node, kill_abruptly,
                          node_env, node_process, reap, spawn, stop)

DOMAIN = domain_id(__name__)
# CoMs whose verdicts differ between double support (A) and right-foot support (B)
PROBES = np.column_stack([np.linspace(-0.15, 0.25, 9).repeat(5),
                          np.tile(np.linspace(-0.2, 0.2, 5), 9), np.full(45, 0.9)])
STANCE_A = biped(step_length=0.1)
STANCE_B = biped(step_length=0.1, single_support=True)


def new_client(ros, name):
    return ros.client(name)


def drop(ros, client):
    ros.remove(client)


def rss_kib(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise AssertionError("no VmRSS")


# ------------------------------------------------------------------ race

def test_stance_switches_racing_queries_never_mix(ros):
    """A and B alternate every ~15 ms while queries stream: each result equals the core's
    answer on A or on B entirely, and each polygon fits the stance its stamp names."""
    node = in_process_node(ros, polygon_update_period=0.0)
    client = new_client(ros, "race_client")
    try:
        client.wait_for_server()
        truth = {name: (core(*stance, PROBES, method="pp"), core(*stance, PROBES))
                 for name, stance in (("A", STANCE_A), ("B", STANCE_B))}
        assert (truth["A"][1].equilibrium != truth["B"][1].equilibrium).sum() >= 10
        stamps: dict[int, str] = {}
        client.wait_polygon(client.publish_stance(*STANCE_A))
        stop_flag = threading.Event()

        def switch():
            index = 0
            while not stop_flag.is_set():
                name = "AB"[index % 2]
                stance = STANCE_A if name == "A" else STANCE_B
                header = client.stamp()
                stamps[header.stamp_ns] = name
                client.publish_stance_poses(_poses(stance), header)
                index += 1
                time.sleep(0.015)
        switcher = threading.Thread(target=switch, daemon=True)
        switcher.start()
        headers = []
        try:
            for _ in range(300):
                headers.append(client.send_query(PROBES))
                time.sleep(0.004)
        finally:
            stop_flag.set()
            switcher.join(5.0)
        seen = {"A": 0, "B": 0}
        for header in headers:
            points = client.wait_result(header).points
            assert (points["status"] == Status.ANSWERED).all()
            verdict = points["equilibrium"].astype(bool)
            matches = [name for name in "AB"
                       if np.array_equal(verdict, truth[name][1].equilibrium)]
            assert len(matches) == 1, "a result is not one stance's answer (mixed?)"
            name = matches[0]
            seen[name] += 1
            exact = truth[name][0].margin  # ip/ipr: conservative w.r.t. pp on that stance
            assert (points["margin"] <= exact + 1e-7).all()
            if DEFAULT_METHOD in ("pp", "qf"):
                np.testing.assert_allclose(points["margin"], exact, atol=1e-9)
        assert seen["A"] > 0 and seen["B"] > 0, seen  # the race did happen
        polygons = list(client._polygons)
        exact_polygon = {name: build_model(ContactSet(stance[0], stance[1], tangents=stance[2]),
                                           method="pp").support_polygon()
                         for name, stance in (("A", STANCE_A), ("B", STANCE_B))}
        checked = 0
        for polygon in polygons:
            stamp = polygon.header.stamp.sec * 1_000_000_000 + polygon.header.stamp.nanosec
            if stamp not in stamps or not polygon.polygon.points:
                continue
            name = stamps[stamp]
            vertices = np.array([[p.x, p.y] for p in polygon.polygon.points])
            assert (exact_polygon[name].signed_distance(vertices) >= -1e-7).all()
            checked += 1
        assert checked > 0
    finally:
        drop(ros, client)
        ros.remove(node)


def _poses(stance):
    from robust_equilibrium_ros.ros.conversions import contact_poses
    return contact_poses(*stance)


# ------------------------------------------------------------------ restart

def test_node_restarted_while_a_client_keeps_publishing(ros):
    client = new_client(ros, "restart_client")
    qos = client._contacts.qos_profile
    assert qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert qos.reliability == ReliabilityPolicy.RELIABLE
    stance = biped(step_length=0.07)
    stance_header = client.publish_stance(*stance)  # once, before any node exists
    sent: list[tuple[float, cdr.Header]] = []
    stop_flag = threading.Event()

    def stream():
        while not stop_flag.is_set():
            sent.append((time.monotonic(), client.send_query(PROBES)))
            time.sleep(0.01)
    streamer = threading.Thread(target=stream, daemon=True)
    process = node_process(DOMAIN)
    try:
        streamer.start()
        for run in range(2):
            client.wait_for_server(30.0)
            # the node's side of ~/contacts: reliable, one volatile subscription (every
            # reliable publisher matches it) and, since our publisher is transient local,
            # a transient-local one (it gets the latched stance)
            def durabilities():
                infos = client.get_subscriptions_info_by_topic("/robust_equilibrium/contacts")
                assert all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE
                           for i in infos)
                return sorted(i.qos_profile.durability for i in infos)
            wait_until(lambda: durabilities() == sorted(
                [DurabilityPolicy.TRANSIENT_LOCAL, DurabilityPolicy.VOLATILE]),
                what="the node's two contacts subscriptions")
            client.wait_polygon(stance_header)  # the latched stance, not re-published
            back = time.monotonic()
            wait_until(lambda: sum(t > back for t, _ in sent) >= 20, what="queries")
            after = [h for t, h in sent if t > back][:20]
            for header in after:
                assert_core_answer(client.wait_result(header).points, stance, PROBES)
            code, output = stop(process, signal.SIGTERM)
            assert code == 0 and "Traceback" not in output, output
            client.forget_polygons()
            if run == 0:
                time.sleep(0.3)  # the client keeps publishing into the void
                process = node_process(DOMAIN)
    finally:
        stop_flag.set()
        streamer.join(5.0)
        if process.poll() is None:
            stop(process, signal.SIGTERM)
        drop(ros, client)


# ------------------------------------------------------------------ vanishing client

VANISHING = r"""
import sys, time, threading
import numpy as np, rclpy
from rclpy.executors import SingleThreadedExecutor
from robust_equilibrium_ros.ros.client import EquilibriumClient
from robust_equilibrium_ros.examples import biped_stance
rclpy.init()
client = EquilibriumClient("vanishing_client")
executor = SingleThreadedExecutor(); executor.add_node(client)
threading.Thread(target=executor.spin, daemon=True).start()
client.wait_for_server(30.0)
client.wait_polygon(client.publish_stance(*biped_stance(step_length=-0.08)), 20.0)
print("streaming", flush=True)
coms = np.random.default_rng(0).uniform(-0.3, 0.3, (100, 3))
while True:
    client.send_query(coms)
    time.sleep(0.002)
"""


def test_a_client_that_vanishes_mid_stream_does_not_disturb_another(ros):
    node = in_process_node(ros)
    survivor = new_client(ros, "surviving_client")
    process = spawn([sys.executable, "-c", VANISHING], env=node_env(DOMAIN),
                    stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        survivor.wait_for_server()
        assert process.stdout.readline().strip() == "streaming", process.stdout.read()
        stance = biped(step_length=-0.08)  # the vanishing client's stance is active
        wait_until(lambda: node.engine.counters.queries > 200, what="the other stream")
        before = node.engine.counters.queries
        for _ in range(10):
            assert_core_answer(survivor.query(PROBES).points, stance, PROBES)
        kill_abruptly(process)  # no goodbye: its DDS reader stays "alive"
        assert node.engine.counters.queries > before  # it was streaming meanwhile
        for _ in range(40):  # results keep coming to the survivor, on the same stance
            assert_core_answer(survivor.query(PROBES).points, stance, PROBES)
        assert node.engine.stance.header.frame_id == "world"
    finally:
        reap(process)
        drop(ros, survivor)
        ros.remove(node)


# ------------------------------------------------------------------ stance storm

#: [KiB] per stance: what the node may keep per distinct stance once its cache is full.
#: A pp model of a biped holds ~4 KiB (tracemalloc, numpy data included), the stance
#: message ~0.5 KiB; a leak of either per stance shows as a slope above this bound, while
#: allocator noise (arena steps of ~100 KiB-1 MiB, now and then) spread over 300 stances
#: stays well below it.
LEAK_SLOPE_KIB = 4.0
WARM_UP, CHECKPOINTS, STEP = 60, 7, 50


def test_a_storm_of_distinct_stances_keeps_memory_flat(ros):
    """cache_size 4 and 360 distinct stances (each waited for): the cache stays at 4
    models, and the node's RSS, sampled every 50 stances after a warm-up, does not grow
    with the number of stances (least-squares slope below LEAK_SLOPE_KIB per stance).

    Measured on the one node this test started: the test domain is its own (no other
    node can answer), and the node must be the only subscriber of ~/query.
    """
    process = node_process(DOMAIN, "-p", "cache_size:=4")
    client = new_client(ros, "storm_client")
    diagnostics = []
    entity(client.create_subscription, DiagnosticArray, "/diagnostics",
           lambda m: diagnostics.extend(m.status), 10)
    rng = np.random.default_rng(8)
    try:
        client.wait_for_server(30.0)
        assert client._queries.get_subscription_count() == 1, "another node is answering"

        def storm(count):
            for _ in range(count):
                stance = biped(step_length=rng.uniform(-0.3, 0.3),
                               stance_width=rng.uniform(0.1, 0.4),
                               single_support=rng.random() < 0.3)
                client.wait_polygon(client.publish_stance(*stance))
            return stance
        storm(WARM_UP)  # imports, solver workspaces, allocator pools, DDS history
        counts, samples = [], []
        for checkpoint in range(CHECKPOINTS):
            if checkpoint:
                last = storm(STEP)
            counts.append(checkpoint * STEP)
            samples.append(rss_kib(process.pid))
        assert_core_answer(client.query(PROBES).points, last, PROBES)
        slope = np.polyfit(counts, samples, 1)[0]  # [KiB / stance]
        print(f"stance storm: RSS {samples[0] / 1024:.1f} MiB after {WARM_UP} stances, "
              f"then {[round((s - samples[0]) / 1024, 2) for s in samples]} MiB every "
              f"{STEP}: slope {slope:.2f} KiB/stance")
        diagnostics.clear()
        wait_until(lambda: any(s.name.startswith("robust_equilibrium") for s in diagnostics),
                   what="diagnostics")
        values = {v.key: v.value for v in diagnostics[-1].values}
        assert int(values["cache_entries"]) == 4
        assert int(values["cache_evictions"]) >= WARM_UP + (CHECKPOINTS - 1) * STEP - 4 - 20
        assert slope < LEAK_SLOPE_KIB, (
            f"RSS grows by {slope:.1f} KiB per distinct stance: {samples} KiB")
    finally:
        code, output = stop(process, signal.SIGTERM)
        drop(ros, client)
    assert code == 0, output
