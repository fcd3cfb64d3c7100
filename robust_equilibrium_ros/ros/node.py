"""The ``robust_equilibrium`` node: stance in, CoM batches in, one result per query out.

Topics (all relative to the node, remappable; wire contract in msg_defs/):

- ``~/contacts``  geometry_msgs/PoseArray, in, reliable + transient local: the stance.
- ``~/query``     geometry_msgs/PoseArray, in: a CoM batch.
- ``~/result``    sensor_msgs/PointCloud2, out: exactly one per query, header copied.
- ``~/support_polygon`` geometry_msgs/PolygonStamped, out, transient local.
- ``/diagnostics`` diagnostic_msgs/DiagnosticArray, out, every ``diagnostics_period``.

The hot topics are subscribed raw and decoded with numpy (cdr.py): rclpy message objects
would cost ~0.6 ms per 100 CoMs. All callbacks run on one executor thread, so a stance
switch is atomic with respect to queries.
"""
from __future__ import annotations

import signal
import sys
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point32, PolygonStamped, PoseArray
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2

from ..polygon import SupportPolygon
from . import params
from .engine import EquilibriumEngine, Stance, Status

NODE_NAME = "robust_equilibrium"
LOG_INTERVAL = 1.0  # [s] a repeated log message is printed at most this often


def stream_qos(depth: int) -> QoSProfile:
    """Queries and results: reliable, volatile, ``depth`` deep."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def latched_qos(depth: int = 1) -> QoSProfile:
    """The stance and its polygon: a late joiner (or a restarted node) gets the last one."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


class EquilibriumNode(Node):
    """Answers "is this CoM in (robust) static equilibrium on the current stance?"."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self._last_logged: dict[str, float] = {}
        self.engine: EquilibriumEngine | None = None
        self.add_on_set_parameters_callback(params.validate)
        config = params.declare(self)
        self.engine = EquilibriumEngine(config, self._log)
        self.add_post_set_parameters_callback(self._on_parameters_set)
        self._results = self.create_publisher(PointCloud2, "~/result",
                                              stream_qos(config.qos_depth))
        self._polygons = self.create_publisher(PolygonStamped, "~/support_polygon",
                                               latched_qos())
        self._diagnostics = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_subscription(PoseArray, "~/query", self._on_query,
                                 stream_qos(config.qos_depth), raw=True)
        self.create_subscription(
            PoseArray, "~/contacts", self._on_contacts, latched_qos(config.qos_depth),
            raw=True, event_callbacks=SubscriptionEventCallbacks(
                incompatible_qos=self._on_incompatible_contacts_qos))
        self._diagnostics_window = (time.monotonic(), 0)
        self.create_timer(config.diagnostics_period, self._publish_diagnostics)
        # a polygon refined by the last queries of a burst is published even if no query
        # follows (the query path only checks when a query arrives)
        self.create_timer(0.1, lambda: self._publish_polygon(
            self.engine.polygon_due(time.monotonic())))
        self.get_logger().info(
            f"ready: method {config.method}, frame {config.frame_id or '(any)'}, "
            f"{config.generators_per_contact} generators, mu {config.friction_coefficient}, "
            f"mass {config.mass} kg, emax {config.force_error_bound} N")

    # ------------------------------------------------------------------ callbacks
    def _on_query(self, data: bytes) -> None:
        try:
            result = self.engine.on_query(data)
            if result is not None:
                self._results.publish(result)
            self._publish_polygon(self.engine.polygon_due(time.monotonic()))
        except Exception as error:  # noqa: BLE001 - an exception would stop the executor
            self._log("error", f"query callback: {type(error).__name__}: {error}")

    def _on_contacts(self, data: bytes) -> None:
        try:
            if self.engine.on_contacts(data) is not None:
                self._publish_polygon(self.engine.polygon_due(time.monotonic(), True))
        except Exception as error:  # noqa: BLE001
            self._log("error", f"contacts callback: {type(error).__name__}: {error}")

    def _on_parameters_set(self, parameters) -> None:
        if self.engine is None:  # during declaration
            return
        if self.engine.reconfigure(params.read(self)):
            self._publish_polygon(self.engine.polygon_due(time.monotonic(), True))
        changed = ", ".join(f"{p.name}={p.value}" for p in parameters)
        self.get_logger().info(f"parameters set: {changed}")

    def _on_incompatible_contacts_qos(self, event) -> None:
        self._log("warn", "contacts: a publisher's QoS is incompatible (policy "
                  f"{event.last_policy_kind}); publish the stance RELIABLE and "
                  "TRANSIENT_LOCAL so that a restarted node gets it again")

    # ------------------------------------------------------------------ outputs
    def _publish_polygon(self, polygon: SupportPolygon | None) -> None:
        stance = self.engine.stance
        if polygon is None or stance is None:
            return
        self._polygons.publish(polygon_message(polygon, stance))

    def _publish_diagnostics(self) -> None:
        message = DiagnosticArray()
        message.header.stamp = self.get_clock().now().to_msg()
        message.status = [self._status()]
        self._diagnostics.publish(message)

    def _status(self) -> DiagnosticStatus:
        engine, counters, cache = self.engine, self.engine.counters, self.engine.cache.stats
        now = time.monotonic()
        since, queries_then = self._diagnostics_window
        rate = (counters.queries - queries_then) / max(now - since, 1e-9)
        self._diagnostics_window = (now, counters.queries)
        latency = counters.latencies[np.isfinite(counters.latencies)] * 1e3
        p50, p99, worst = (np.percentile(latency, [50, 99]).tolist() + [latency.max()]
                           if latency.size else [float("nan")] * 3)
        stance = engine.stance
        level, summary = DiagnosticStatus.OK, "answering"
        if stance is None:
            level, summary = DiagnosticStatus.WARN, "no stance yet"
        elif stance.status != Status.ANSWERED:
            level, summary = DiagnosticStatus.WARN, f"stance refused: {stance.reason}"
        values = {
            "method": engine.config.method,
            "stance_stamp": "" if stance is None else
                            f"{stance.header.sec}.{stance.header.nanosec:09d}",
            "stance_contacts": 0 if stance is None else len(stance.poses),
            "cache_entries": len(engine.cache), "cache_size": engine.cache.capacity,
            "cache_hits": cache.hits, "cache_misses": cache.misses,
            "cache_evictions": cache.evictions,
            "build_ms_last": round(cache.last_build_seconds * 1e3, 3),
            "build_ms_max": round(cache.max_build_seconds * 1e3, 3),
            "queries": counters.queries, "queries_per_second": round(rate, 1),
            "points": counters.points,
            "latency_ms_p50": round(p50, 4), "latency_ms_p99": round(p99, 4),
            "latency_ms_max": round(worst, 4),
            "undecodable_queries": counters.undecodable_queries,
            "undecodable_contacts": counters.undecodable_contacts,
        }
        values.update({f"points_status_{s.value}_{s.name.lower()}": int(counters.statuses[s])
                       for s in Status})
        return DiagnosticStatus(level=level, name=f"{self.get_name()}: equilibrium",
                                message=summary, hardware_id=self.get_fully_qualified_name(),
                                values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])

    def _log(self, level: str, message: str) -> None:
        """Log, printing a repeated message (same first words) at most once per second."""
        key = level + message[:32]
        now = time.monotonic()
        if now - self._last_logged.get(key, -LOG_INTERVAL) < LOG_INTERVAL:
            return
        if len(self._last_logged) >= 256:
            # keys carry stance stamps: without pruning a long run grows this dict forever
            self._last_logged = {k: t for k, t in self._last_logged.items()
                                 if now - t < LOG_INTERVAL}
        self._last_logged[key] = now
        # one call per severity: rclpy refuses two severities from one call site
        logger = self.get_logger()
        if level == "info":
            logger.info(message)
        elif level == "warn":
            logger.warning(message)
        else:
            logger.error(message)


def polygon_message(polygon: SupportPolygon, stance: Stance) -> PolygonStamped:
    """The support polygon in the stance's frame, stamped with the stance's stamp.

    Vertices are counter-clockwise at the height of the lowest contact point (the region
    is a set of CoM xy positions; the height only helps RViz draw it near the feet). An
    empty region gives an empty polygon; an unbounded one its finite vertices.
    """
    message = PolygonStamped()
    message.header.stamp.sec = stance.header.sec
    message.header.stamp.nanosec = stance.header.nanosec
    message.header.frame_id = stance.header.frame_id
    if polygon.empty:
        return message
    height = float(stance.poses[:, 2].min())
    message.polygon.points = [Point32(x=float(x), y=float(y), z=height)
                              for x, y in polygon.vertices]
    return message


def make_executor(kind: str, context=None):
    """``single_threaded`` (rclpy's default) or ``events`` (EventsExecutor, Jazzy)."""
    if kind == "events":
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def spin(executor, context=None) -> None:
    """Run callbacks until the context shuts down.

    A ``spin_once`` loop rather than ``executor.spin()``: measured on Jazzy (rclpy 7.1),
    ``EventsExecutor.spin()`` delivered no message at all, and the timeout lets a Python
    SIGTERM handler run within 0.5 s.
    """
    context = context or rclpy.get_default_context()
    try:
        while context.ok():
            executor.spin_once(timeout_sec=0.5)
    except ExternalShutdownException:
        pass


def _raise_keyboard_interrupt(signum, frame):
    raise KeyboardInterrupt


def main(args=None) -> int:
    """Console script ``equilibrium_node``: run until Ctrl-C or SIGTERM, exit 0."""
    # SIGTERM (systemd, docker stop, a supervisor) exits like Ctrl-C. SIGINT is set
    # explicitly: a shell starts background jobs with SIGINT ignored, and Python then
    # installs no handler of its own (`make demo` stops the node with SIGINT).
    signal.signal(signal.SIGTERM, _raise_keyboard_interrupt)
    signal.signal(signal.SIGINT, _raise_keyboard_interrupt)
    rclpy.init(args=args, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = None
    try:
        node = EquilibriumNode()
        executor = make_executor(node.engine.config.executor)
        executor.add_node(node)
        spin(executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ParameterException as error:  # a bad --params-file value: say which, exit 2
        print(f"{NODE_NAME}: refused parameter: {error}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
