"""The client side of the ``robust_equilibrium`` node: what a controller, a tool or a
benchmark needs to talk to it, without the server's module.

- :class:`EquilibriumClient`: publishes stances, sends CoM batches and trajectories and
  matches each result to its query by the header stamp (the node copies the query's
  header into the result);
- the QoS of the node's topics (:func:`stream_qos`, :func:`latched_qos`), the node's
  default name (:data:`NODE_NAME`), the executor and spin loop (:func:`make_executor`,
  :func:`spin`, :func:`spin_in_background`), the same ones the node uses;
- :data:`STATUS_TEXT` / :func:`status_name` (the per-point status codes in words) and
  :func:`result_text`, the one readable table of a result (``equilibrium_query`` and
  the demo print it).
"""
from __future__ import annotations

import collections
import math
import threading
import time

import numpy as np
from geometry_msgs.msg import PolygonStamped, PoseArray
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2
from trajectory_msgs.msg import MultiDOFJointTrajectory

from . import NODE_NAME, cdr
from .conversions import contact_poses
from .engine import Status
from .executors import make_executor, spin, spin_in_background
from .qos import latched_qos, stream_qos

__all__ = ["NODE_NAME", "STATUS_TEXT", "EquilibriumClient", "latched_qos", "make_executor",
           "result_text", "spin", "spin_in_background", "stance_name", "status_name",
           "stream_qos"]


class EquilibriumClient(Node):
    """Talks to the equilibrium node through its topics.

    Args:
        name: this client node's name.
        server: the equilibrium node's fully qualified name, e.g. ``/robust_equilibrium``.
        frame_id: the gravity-aligned frame of stances and queries.
        qos_depth: history depth of the query and result topics (cover the longest stall
            of the node, e.g. a model build, at your query rate).
    """

    def __init__(self, name: str = "equilibrium_client", server: str = "/" + NODE_NAME,
                 frame_id: str = "world", qos_depth: int = 1000, **kwargs):
        super().__init__(name, **kwargs)
        self.frame_id = frame_id
        self._contacts = self.create_publisher(PoseArray, f"{server}/contacts", latched_qos())
        self._queries = self.create_publisher(PoseArray, f"{server}/query",
                                              stream_qos(qos_depth))
        self._trajectories = self.create_publisher(MultiDOFJointTrajectory,
                                                   f"{server}/query_trajectory",
                                                   stream_qos(qos_depth))
        self._results: dict[int, cdr.ResultCloud] = {}
        #: stamps [ns] of the last results in the order they arrived
        self.arrival_order: collections.deque[int] = collections.deque(maxlen=1000)
        self._polygons: list[PolygonStamped] = []
        self._arrived = threading.Condition()
        self._result_subscription = self.create_subscription(
            PointCloud2, f"{server}/result", self._on_result, stream_qos(qos_depth), raw=True)
        self.create_subscription(PolygonStamped, f"{server}/support_polygon",
                                 self._on_polygon, latched_qos())
        self._next_stamp = int(time.time() * 1e9)

    def stamp(self) -> cdr.Header:
        """A fresh header with a unique stamp (ns since the epoch, strictly increasing)."""
        self._next_stamp = max(self._next_stamp + 1, time.time_ns())
        sec, nanosec = divmod(self._next_stamp, 1_000_000_000)
        return cdr.Header(sec, nanosec, self.frame_id)

    def publish_stance(self, points, normals, tangents=None) -> cdr.Header:
        """Publish contact points (k, 3) [m] with their normals (and tangents)."""
        header = self.stamp()
        self._contacts.publish(cdr.encode_pose_array(header,
                                                     contact_poses(points, normals, tangents)))
        return header

    def publish_stance_poses(self, poses: np.ndarray, header: cdr.Header | None = None):
        """Publish (k, 7) contact poses as they are (no validation)."""
        header = header or self.stamp()
        self._contacts.publish(cdr.encode_pose_array(header, poses))
        return header

    def send_query(self, coms, header: cdr.Header | None = None) -> cdr.Header:
        """Send a batch of (n, 3) CoMs [m]; returns the header that identifies it."""
        header = header or self.stamp()
        self._queries.publish(cdr.encode_pose_array(header, np.asarray(coms, dtype=float)))
        return header

    def send_trajectory(self, coms, accelerations=None,
                        header: cdr.Header | None = None) -> cdr.Header:
        """Send a CoM trajectory: (n, 3) CoMs [m] and (n, 3) accelerations [m/s^2] (None:
        no accelerations, i.e. static) on ~/query_trajectory; returns its header."""
        header = header or self.stamp()
        self._trajectories.publish(cdr.encode_multidof_trajectory(
            header, np.asarray(coms, dtype=float), accelerations))
        return header

    def wait_result(self, header: cdr.Header, timeout: float = 5.0) -> cdr.ResultCloud:
        """The result whose header equals ``header`` (needs an executor spinning us)."""
        deadline = time.monotonic() + timeout
        with self._arrived:
            while header.stamp_ns not in self._results:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise TimeoutError(f"no result for query {header}")
                self._arrived.wait(remaining)
            return self._results.pop(header.stamp_ns)

    def query(self, coms, timeout: float = 5.0) -> cdr.ResultCloud:
        """Send a batch and wait for its result."""
        return self.wait_result(self.send_query(coms), timeout)

    def wait_polygon(self, stance: cdr.Header, timeout: float = 5.0) -> PolygonStamped:
        """The latest support polygon stamped with ``stance``'s stamp."""
        deadline = time.monotonic() + timeout
        with self._arrived:
            while True:
                matching = [p for p in self._polygons
                            if (p.header.stamp.sec, p.header.stamp.nanosec)
                            == (stance.sec, stance.nanosec)]
                if matching:
                    return matching[-1]
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise TimeoutError(f"no support polygon for stance {stance}")
                self._arrived.wait(remaining)

    def latest_polygon(self, timeout: float = 0.0) -> PolygonStamped | None:
        """The last support polygon received (waiting up to ``timeout`` [s]), or None."""
        deadline = time.monotonic() + timeout
        with self._arrived:
            while not self._polygons:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return None
                self._arrived.wait(remaining)
            return self._polygons[-1]

    def forget_polygons(self) -> None:
        """Drop the polygons received so far (e.g. before a node restart)."""
        with self._arrived:
            self._polygons.clear()

    def wait_for_server(self, timeout: float = 10.0) -> None:
        """Block until the node subscribes to our queries and publishes results to us."""
        deadline = time.monotonic() + timeout
        while (self._queries.get_subscription_count() == 0
               or self._contacts.get_subscription_count() == 0
               or self._result_subscription.get_publisher_count() == 0):
            if time.monotonic() > deadline:
                raise TimeoutError("the equilibrium node did not show up")
            time.sleep(0.02)

    def _on_result(self, data: bytes) -> None:
        cloud = cdr.decode_result_cloud(data)
        with self._arrived:
            self._results[cloud.header.stamp_ns] = cloud
            self.arrival_order.append(cloud.header.stamp_ns)
            self._arrived.notify_all()

    def _on_polygon(self, message: PolygonStamped) -> None:
        with self._arrived:
            self._polygons.append(message)
            del self._polygons[:-16]
            self._arrived.notify_all()


#: the per-point ``status`` codes (msg_defs/EquilibriumResult.msg) in words
STATUS_TEXT = {Status.ANSWERED: "ok", Status.INVALID_COM: "invalid CoM",
               Status.NO_STANCE: "no stance", Status.STANCE_INVALID: "stance invalid",
               Status.FRAME_MISMATCH: "frame mismatch", Status.INTERNAL_ERROR: "internal error",
               Status.BATCH_TOO_LARGE: "batch too large",
               Status.ACCELERATION_UNSUPPORTED: "acceleration: use pp or lp"}


def status_name(code: int) -> str:
    """A result point's status code in words (an unknown code as ``status N``)."""
    return STATUS_TEXT.get(int(code), f"status {int(code)}")


def stance_name(sec: int, nanosec: int) -> str:
    """A stance's stamp as results name it: ``sec.nanosec``, ``none`` for 0 0."""
    return "none" if (sec, nanosec) == (0, 0) else f"{sec}.{nanosec:09d}"


def result_text(cloud: cdr.ResultCloud, forces: list | None = None) -> str:
    """A readable table: a title line (query stamp, frame, answering stance), one line
    per CoM; with ``forces``, one line per contact [N] under each CoM in equilibrium."""
    points = cloud.points
    stance = (stance_name(int(points["stance_sec"][0]), int(points["stance_nanosec"][0]))
              if len(points) else "-")
    header = cloud.header
    lines = [f"query {header.sec}.{header.nanosec:09d} in frame {header.frame_id!r}, "
             f"{len(points)} CoM(s), answered on stance {stance}",
             f"  {'x [m]':>8} {'y [m]':>8} {'z [m]':>8}  {'equilibrium':<11}  "
             f"{'margin [m]':>10}  status"]
    for index, p in enumerate(points):
        margin = f"{p['margin']:+.4f}" if math.isfinite(p["margin"]) else "-"
        lines.append(f"  {p['x']:8.3f} {p['y']:8.3f} {p['z']:8.3f}  "
                     f"{'yes' if p['equilibrium'] else 'no':<11}  {margin:>10}  "
                     f"{status_name(p['status'])}")
        if forces is not None and forces[index] is not None:
            for contact, (fx, fy, fz) in enumerate(forces[index]):
                lines.append(f"      contact {contact}: force {fx:9.3f} {fy:9.3f} {fz:9.3f} N")
    return "\n".join(lines)
