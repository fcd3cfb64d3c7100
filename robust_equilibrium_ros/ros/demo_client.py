"""A small controller client of the ``robust_equilibrium`` node (``equilibrium_demo_client``).

It is also the example to copy: :class:`EquilibriumClient` publishes a stance, sends CoM
batches and matches each result to its query by the header stamp (the node copies the
query's header into the result). The demo publishes a biped stance, asks about a row of
CoMs, switches to single support, asks again, prints tables and exits.
"""
from __future__ import annotations

import argparse
import collections
import sys
import threading
import time

import numpy as np
import rclpy
from geometry_msgs.msg import PolygonStamped, PoseArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2
from trajectory_msgs.msg import MultiDOFJointTrajectory

from . import cdr
from ..examples import biped_stance
from .conversions import contact_poses
from .engine import Status
from .node import NODE_NAME, latched_qos, spin, stream_qos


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


STATUS_TEXT = {Status.ANSWERED: "ok", Status.INVALID_COM: "invalid CoM",
               Status.NO_STANCE: "no stance", Status.STANCE_INVALID: "stance invalid",
               Status.FRAME_MISMATCH: "frame mismatch", Status.INTERNAL_ERROR: "internal error",
               Status.BATCH_TOO_LARGE: "batch too large",
               Status.ACCELERATION_UNSUPPORTED: "acceleration: use pp or lp"}


def result_table(title: str, cloud: cdr.ResultCloud) -> str:
    """A readable table of one result."""
    lines = [title, f"  {'x [m]':>7} {'y [m]':>7}  {'equilibrium':<11} {'margin [m]':>10}  "
             "status"]
    for point in cloud.points:
        verdict = "yes" if point["equilibrium"] else "no"
        margin = f"{point['margin']:+.3f}" if np.isfinite(point["margin"]) else "-"
        lines.append(f"  {point['x']:7.3f} {point['y']:7.3f}  {verdict:<11} {margin:>10}  "
                     f"{STATUS_TEXT.get(int(point['status']), point['status'])}")
    return "\n".join(lines)


def polygon_text(polygon: PolygonStamped) -> str:
    if not polygon.polygon.points:
        return "  support polygon: empty (no CoM position is in equilibrium)"
    vertices = " ".join(f"({p.x:+.3f},{p.y:+.3f})" for p in polygon.polygon.points)
    return f"  support polygon ({len(polygon.polygon.points)} vertices): {vertices}"


def run_demo(client: EquilibriumClient, out=print) -> None:
    """The demo scenario: double support, a CoM sweep, single support, the same sweep."""
    sweep = np.column_stack([np.zeros(7), np.linspace(-0.3, 0.3, 7), np.full(7, 0.9)])
    sweep = np.vstack([sweep, [[np.nan, 0.0, 0.9]]])  # a controller bug: NaN CoM
    for title, single in (("double support (both feet, 0.2 m apart)", False),
                          ("single support (right foot only)", True)):
        points, normals, tangents = biped_stance(step_length=0.1, single_support=single)
        stance = client.publish_stance(points, normals, tangents)
        out(f"\n== stance: {title}")
        out(polygon_text(client.wait_polygon(stance)))
        out(result_table("  CoM sweep across the feet (x = 0):", client.query(sweep)))
        time.sleep(0.3)  # ip/ipr: the node republishes the polygon the queries refined
        out(polygon_text(client.wait_polygon(stance)) + "  <- after the queries")


def main(args=None) -> int:
    """Console script ``equilibrium_demo_client``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--server", default="/" + NODE_NAME, help="the node's namespace")
    parser.add_argument("--frame-id", default="world")
    parser.add_argument("--timeout", type=float, default=20.0, help="wait for the node [s]")
    options, ros_args = parser.parse_known_args(args)
    rclpy.init(args=ros_args)
    client = EquilibriumClient(server=options.server, frame_id=options.frame_id)
    executor = SingleThreadedExecutor()
    executor.add_node(client)
    spinner = threading.Thread(target=spin, args=(executor,), daemon=True)
    spinner.start()
    try:
        client.wait_for_server(options.timeout)
        run_demo(client)
        return 0
    except (TimeoutError, KeyboardInterrupt) as error:
        print(f"demo client: {error or 'interrupted'}", file=sys.stderr)
        return 1
    finally:
        rclpy.try_shutdown()  # wakes the spinning executor
        spinner.join(timeout=5.0)
        executor.shutdown(timeout_sec=1.0)
        client.destroy_node()


if __name__ == "__main__":
    sys.exit(main())
