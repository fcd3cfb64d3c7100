"""The benchmarks' ROS client: one node that sends stances and CoM batches to servers
(equilibrium_node, the latency benchmark's echo node) and times the answers.

Used by bench_node_latency.py and bench_soak.py; each keeps its own bookkeeping (what a
round trip is matched by, what is recorded) in its subclass, and this module holds what they
share, so that both measure the same thing the same way:

- a query is a serialized PoseArray (``ros/cdr.py``) whose header stamp identifies it;
  the client takes its send time *after* encoding, just before ``publish``
  (:meth:`BenchClient.publish_query`), and a result's arrival time first thing in the raw
  callback, before decoding its header (:func:`arrival`);
- queries and results are reliable, volatile, ``qos_depth`` deep (``stream_qos``), results
  are taken as raw bytes; the stance goes on the latched ``contacts`` topic;
- the node spins in a daemon thread with the node's own ``spin`` loop
  (:meth:`BenchClient.spin_in_background`).

The QoS profiles, the node's name and the spin loop come from the package's client module
(``robust_equilibrium_ros/ros/client.py``), the ones every client of the node uses. The
benchmark client does not subclass its ``EquilibriumClient``: that one decodes every
result it receives, which would add its cost to the round trips measured here.

Set ROS_DOMAIN_ID / ROS_AUTOMATIC_DISCOVERY_RANGE before ``rclpy.init()`` (the scripts do).
"""
from __future__ import annotations

import threading
import time
from collections.abc import Callable

import numpy as np
import rclpy
from geometry_msgs.msg import PoseArray
from rclpy.node import Node

from robust_equilibrium_ros.ros import cdr
from robust_equilibrium_ros.ros.conversions import contact_poses
from robust_equilibrium_ros.ros.client import (NODE_NAME, latched_qos, make_executor, spin,
                                               spin_in_background, stream_qos)

NODE_NAMESPACE = "/" + NODE_NAME
FRAME = "world"


def serve_until_shutdown(node: Node, executor_kind: str = "events",
                         spin_style: str = "spin_once") -> None:
    """Spin a benchmark's reference server (an echo, a sink) until rclpy shuts down.

    ``spin_style`` ``spin`` uses ``executor.spin()``, else the node's own spin loop; a
    shutdown race (SIGTERM while spinning) ends it quietly, as it does the node."""
    executor = make_executor(executor_kind)
    executor.add_node(node)
    try:
        executor.spin() if spin_style == "spin" else spin(executor)
    except (KeyboardInterrupt, Exception):  # noqa: BLE001 - shutdown races end the server
        pass
    finally:
        rclpy.try_shutdown()


def stamp_header(stamp_ns: int, frame: str = FRAME) -> cdr.Header:
    """A header whose stamp is ``stamp_ns`` [ns] (a query's identity)."""
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    return cdr.Header(sec, nanosec, frame)


def com_poses(coms: np.ndarray) -> np.ndarray:
    """(n, 3) CoMs -> (n, 7) poses (position, identity quaternion) of a query PoseArray."""
    return np.hstack([coms, np.tile([0.0, 0, 0, 1], (len(coms), 1))])


def arrival(data: bytes) -> tuple[float, int]:
    """(perf_counter at arrival, header stamp [ns]) of a raw result or echo message; the
    time is taken before decoding."""
    now = time.perf_counter()
    header, _, _ = cdr.decode_header(data)
    return now, header.stamp_ns


class Target:
    """One server as the client sees it: a query publisher and a raw result subscription."""

    def __init__(self, client: Node, namespace: str, result_topic: str | None, result_type,
                 callback: Callable[[bytes], None] | None, qos_depth: int):
        self.queries = client.create_publisher(PoseArray, f"{namespace}/query",
                                               stream_qos(qos_depth))
        # result_topic None: a server that answers nothing (the latency benchmark's sink)
        self.results = None if result_topic is None else client.create_subscription(
            result_type, f"{namespace}/{result_topic}", callback, stream_qos(qos_depth),
            raw=True)

    def matched(self) -> bool:
        return (self.queries.get_subscription_count() > 0
                and (self.results is None or self.results.get_publisher_count() > 0))


class BenchClient(Node):
    """A client node with a latched stance publisher and named query targets.

    Args:
        name: the node's name.
        server_namespace: where the equilibrium node's ``contacts`` topic lives.
    """

    def __init__(self, name: str, server_namespace: str = NODE_NAMESPACE):
        super().__init__(name)
        self.contacts = self.create_publisher(PoseArray, f"{server_namespace}/contacts",
                                              latched_qos())
        self.targets: dict[str, Target] = {}

    def add_target(self, name: str, namespace: str, result_topic: str | None, result_type,
                   callback: Callable[[bytes], None] | None, qos_depth: int) -> Target:
        """A server to query; ``result_topic`` None for one that never answers."""
        self.targets[name] = Target(self, namespace, result_topic, result_type, callback,
                                    qos_depth)
        return self.targets[name]

    def publish_stance(self, points, normals, tangents, stamp_ns: int) -> None:
        """The stance on the latched contacts topic, stamped ``stamp_ns``."""
        self.contacts.publish(cdr.encode_pose_array(stamp_header(stamp_ns),
                                                    contact_poses(points, normals, tangents)))

    def publish_query(self, target: str, stamp_ns: int, poses: np.ndarray) -> float:
        """Encode and publish one query; returns its send time (after encoding)."""
        data = cdr.encode_pose_array(stamp_header(stamp_ns), poses)
        sent = time.perf_counter()
        self.targets[target].queries.publish(data)
        return sent

    def matched(self, contacts: bool = False) -> bool:
        """Every target matched both ways (and the contacts topic has a subscriber)."""
        return (all(target.matched() for target in self.targets.values())
                and (not contacts or self.contacts.get_subscription_count() > 0))

    def wait_matched(self, timeout: float = 30.0, contacts: bool = False,
                     alive: Callable[[], bool] = lambda: True, what: str = "a server") -> None:
        deadline = time.monotonic() + timeout
        while not self.matched(contacts):
            if time.monotonic() > deadline or not alive():
                raise TimeoutError(f"{what} did not show up")
            time.sleep(0.05)

    def spin_in_background(self, executor_kind: str) -> threading.Thread:
        """Spin this node in a daemon thread (the node's ``spin`` loop)."""
        return spin_in_background(self, executor_kind)[1]


def wait_round_trips(sent: dict, received: dict, achieved: float,
                     timeout: float = 3.0) -> dict:
    """Wait up to ``timeout`` [s] for the results still out, then the run's summary: sent,
    lost, achieved rate [1/s] and round-trip p50/p99/max [ms] (``sent``/``received``: send
    and arrival times [s] by stamp)."""
    deadline = time.monotonic() + timeout
    while len(received) < len(sent) and time.monotonic() < deadline:
        time.sleep(0.05)
    trips = np.array([received[k] - t for k, t in sent.items() if k in received]) * 1e3
    return {"sent": len(sent), "lost": len(sent) - len(trips),
            "rate_achieved": round(achieved, 1),
            "p50_ms": float(np.percentile(trips, 50)) if trips.size else None,
            "p99_ms": float(np.percentile(trips, 99)) if trips.size else None,
            "max_ms": float(trips.max()) if trips.size else None}
