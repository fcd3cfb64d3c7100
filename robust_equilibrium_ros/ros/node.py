"""The ``robust_equilibrium`` node: stance in, CoM batches in, one result per query out.

Topics (all relative to the node, remappable; wire contract in msg_defs/):

- ``~/contacts``  geometry_msgs/PoseArray, in, reliable, volatile or transient local: the
  stance (contacts_input.py: how both are matched without a QoS warning).
- ``~/query``     geometry_msgs/PoseArray, in: a CoM batch.
- ``~/query_trajectory`` trajectory_msgs/MultiDOFJointTrajectory, in: a CoM trajectory
  with accelerations (dynamic equilibrium), answered on ``~/result`` like a query.
- ``~/result``    sensor_msgs/PointCloud2, out: exactly one per query, header copied, the
  answering stance's stamp in every point.
- ``~/support_polygon`` geometry_msgs/PolygonStamped, out, transient local.
- ``~/stance``    geometry_msgs/PoseArray, out, transient local: the stance the node answers
  on, the very message received on ~/contacts, republished when it changes.
- ``~/markers``   visualization_msgs/MarkerArray, out, only with ``markers: true`` (advertised
  from start-up, or from when the parameter is set).
- ``/diagnostics`` diagnostic_msgs/DiagnosticArray, out, every ``diagnostics_period``.

The hot topics are subscribed raw and decoded with numpy (cdr.py): rclpy message objects
would cost ~0.6 ms per 100 CoMs. All callbacks run on one executor thread, so a stance
switch is atomic with respect to queries.
"""
from __future__ import annotations

import os
import signal
import sys
import threading
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PolygonStamped, PoseArray
from rclpy.exceptions import ParameterException
from rclpy.logging import LoggingSeverity
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import qos_policy_name_from_kind
from sensor_msgs.msg import PointCloud2
from trajectory_msgs.msg import MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

from ..polygon import SupportPolygon
from . import NODE_NAME, cdr, diagnostics, markers, param_descriptors
from .contacts_input import ContactsInput
from .engine import EquilibriumEngine, Stance, Status
from .executors import make_executor, spin
from .qos import latched_qos, stream_qos
from .stance_reader import polygon_stamped, polygon_stamped_values

try:
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
    from rclpy.impl.rcutils_logger import RcutilsLogger
    _RCUTILS_LOG = _rclpy.rclpy_logging_rcutils_log
    _IS_ENABLED_FOR = _rclpy.rclpy_logging_logger_is_enabled_for
except (ImportError, AttributeError):  # another rclpy: its logger's public methods
    _RCUTILS_LOG = _IS_ENABLED_FOR = RcutilsLogger = None
# plain ints: rclpy's bindings take an int (an IntEnum member costs them ~0.4 us more)
_SEVERITIES = {"debug": int(LoggingSeverity.DEBUG), "info": int(LoggingSeverity.INFO),
               "warn": int(LoggingSeverity.WARN), "error": int(LoggingSeverity.ERROR)}
_DEBUG = _SEVERITIES["debug"]
_THIS_FILE = os.path.abspath(__file__)
LOG_INTERVAL = 1.0     # [s] a repeated log message is printed at most this often
MARKER_PERIOD = 0.1    # [s] ~/markers at most this often (Marker objects cost ~us per CoM)
#: [s] a new stance's outputs (~/stance, ~/support_polygon, its log line: ~50-80 us of CPU
#: paced) follow this long after it, so that a query sent with the stance is answered first
#: and its result has reached the client before they take a CPU (2 ms: a result takes
#: ~0.2-0.3 ms to a client's callback; at 0.1 ms the outputs ran while the result was on
#: its way, or before the query: benchmarks/results/node_stance_rtt.md)
STANCE_OUTPUTS_DELAY = 2e-3


class EquilibriumNode(Node):
    """Answers "is this CoM in (robust) static equilibrium on the current stance?"."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        logger = self.get_logger()
        # rclpy's rcutils logger (the node's for its life): _enabled_for asks rcutils by
        # this name, with no get_logger() or isinstance per call (every new stance asks)
        self._rcutils_name = (logger.name if _IS_ENABLED_FOR is not None
                              and isinstance(logger, RcutilsLogger) else None)
        self._last_logged: dict[str, float] = {}
        # a new stance's outputs (its echo on ~/stance, its polygon, the log lines from
        # then on) wait for the queries already received: _on_contacts, _flush_stance
        self._held_logs: list[tuple] | None = None
        self._pending_stance: tuple[bytes, Stance] | None = None  # (message, stance)
        # a one-shot timer (reset per stance): the EventsExecutor has no guard conditions
        self._stance_outputs = self.create_timer(STANCE_OUTPUTS_DELAY, self._flush_stance)
        self._stance_outputs.cancel()
        config = param_descriptors.declare(self)
        self.engine = EquilibriumEngine(config, self._log,
                                        lambda: self._enabled_for(_DEBUG))
        self.add_on_set_parameters_callback(
            lambda parameters: param_descriptors.validate(parameters, self.engine.config))
        self.add_post_set_parameters_callback(self._on_parameters_set)
        self._results = self.create_publisher(PointCloud2, "~/result",
                                              stream_qos(config.qos_depth))
        self._polygons = self.create_publisher(PolygonStamped, "~/support_polygon",
                                               latched_qos())
        self._polygon: SupportPolygon | None = None  # the last one published
        self._stances = self.create_publisher(PoseArray, "~/stance", latched_qos())
        # a one-shot timer, armed only when it has something to do (the executor sleeps
        # otherwise): a polygon that queries refined (ip, ipr) while polygon_update_period
        # held it back, ~/markers (at most every MARKER_PERIOD)
        self._tick = self.create_timer(MARKER_PERIOD, self._on_tick)
        self._tick.cancel()
        self._tick_armed = False
        self._markers = None  # advertised once the markers parameter is true (start-up on)
        self._markers_due = False
        self._advertise_markers()
        self._diagnostics = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_subscription(PoseArray, "~/query", self._on_query,
                                 stream_qos(config.qos_depth), raw=True)
        self.create_subscription(MultiDOFJointTrajectory, "~/query_trajectory",
                                 self._on_trajectory, stream_qos(config.qos_depth), raw=True)
        self._contacts = ContactsInput(self, config.qos_depth, self._on_contacts,
                                       self._on_incompatible_contacts_qos)
        self._diagnostics_window = (time.monotonic(), 0)
        self.create_timer(config.diagnostics_period, self._publish_diagnostics)
        self.get_logger().info(
            f"ready: method {config.method}, frame {config.frame_id or '(any)'}, "
            f"{config.generators_per_contact} generators, mu {config.friction_coefficient}, "
            f"mass {config.mass} kg, emax {config.force_error_bound} N")

    # ------------------------------------------------------------------ callbacks
    def _on_query(self, data: bytes) -> None:
        try:
            result = self.engine.on_query(data)
            self._after_answer(result)
        except Exception as error:  # noqa: BLE001 - an exception would stop the executor
            self._log("error", f"query callback: {type(error).__name__}: {error}")

    def _on_trajectory(self, data: bytes) -> None:
        try:
            self._after_answer(self.engine.on_trajectory(data))
        except Exception as error:  # noqa: BLE001 - an exception would stop the executor
            self._log("error", f"trajectory callback: {type(error).__name__}: {error}")

    def _after_answer(self, result: bytes | None) -> None:
        """Publish a query's or a trajectory's result. A pending stance's outputs wait for
        their timer (STANCE_OUTPUTS_DELAY), not for this callback's end: here they would
        share the CPUs with the result's way to the client; they go first only when the
        answer refined the polygon (ip, ipr), whose update must follow the stance's
        polygon."""
        if result is not None:
            self._results.publish(result)
            if not self._markers_due:  # (always due while markers are off)
                self._markers_now_due()
        if self.engine.polygon_may_have_changed:
            self._flush_stance()
            self._publish_refined_polygon()

    def _on_contacts(self, data: bytes, source: str) -> None:
        """Make the message the active stance; its outputs follow in :meth:`_flush_stance`,
        once the executor has run the callbacks already due (a query sent right after the
        stance is answered on it without waiting for them). Its copy through the other
        subscription (engine.TwinFilter), which the executor runs before such a query,
        flushes nothing."""
        try:
            if self._held_logs is None:
                self._held_logs = []
            stance = self.engine.on_contacts(data, source)
            if stance is not None:
                if self._pending_stance is not None:  # the previous stance's outputs
                    self._flush_stance()
                if self._held_logs is None:  # flushed with the new stance's lines
                    self._held_logs = []
                self._pending_stance = (data, stance)
                self._stance_outputs.reset()
        except Exception as error:  # noqa: BLE001
            self._log("error", f"contacts callback: {type(error).__name__}: {error}")
        if self._pending_stance is None:
            self._emit_held_logs()

    def _flush_stance(self) -> None:
        """The pending stance's outputs: its log lines (and any held since, in order),
        its echo on ~/stance, then its polygon (a client that sees the polygon finds the
        stance). Run by the timer that _on_contacts starts (STANCE_OUTPUTS_DELAY: the
        callbacks already due run first), or earlier by whichever callback comes first
        and must not overtake them (a query's or a trajectory's refined polygon, the
        tick, a parameter change, the next stance)."""
        pending, self._pending_stance = self._pending_stance, None
        if pending is None:
            return
        data, stance = pending
        self._stance_outputs.cancel()
        self._emit_held_logs()
        try:
            self._stances.publish(data if type(data) is bytes else bytes(data))
            self._publish_polygon(self.engine.polygon_due(time.monotonic(), True, stance),
                                  stance)
        except Exception as error:  # noqa: BLE001
            self._log("error", f"contacts callback: {type(error).__name__}: {error}")

    def _emit_held_logs(self) -> None:
        held, self._held_logs = self._held_logs, None
        for line in held or ():
            self._emit(*line)

    def _on_tick(self) -> None:
        self._tick.cancel()
        self._tick_armed = False
        self._flush_stance()
        self._publish_refined_polygon()
        if self._markers_due and self.engine.config.markers:
            self._publish_markers()

    def _arm_tick(self) -> None:
        """Run :meth:`_on_tick` once, MARKER_PERIOD from now (if it is not due already)."""
        if not self._tick_armed:
            self._tick_armed = True
            self._tick.reset()

    def _markers_now_due(self) -> None:
        """Something ~/markers draws changed: republish them from the tick."""
        self._markers_due = True
        if self.engine.config.markers:
            self._arm_tick()

    def _publish_refined_polygon(self) -> None:
        """The polygon that queries refined (ip, ipr), at most every polygon_update_period:
        now, or from the tick while that period holds it back (a burst's last refinement
        is published even if no query follows)."""
        self.engine.polygon_may_have_changed = False
        self._publish_polygon(self.engine.polygon_due(time.monotonic()))
        if self.engine.polygon_behind():
            self._arm_tick()

    def _on_parameters_set(self, parameters) -> None:
        self._flush_stance()
        if self.engine.reconfigure(param_descriptors.read(self)):
            self._publish_polygon(self.engine.polygon_due(time.monotonic(), True))
        self._advertise_markers()
        changed = ", ".join(f"{p.name}={p.value}" for p in parameters)
        self.get_logger().info(f"parameters set: {changed}")

    def set_parameters_atomically(self, parameter_list):
        """rclpy's, plus a log line when the set is refused (range, read-only or our
        checks): the caller sees the reason, the node's log should too."""
        result = super().set_parameters_atomically(parameter_list)
        if not result.successful:
            values = ", ".join(f"{p.name}={p.value!r}" for p in parameter_list)
            self.get_logger().warning(f"parameters refused: {values}: {result.reason}")
        return result

    def _on_incompatible_contacts_qos(self, event) -> None:
        policy = qos_policy_name_from_kind(event.last_policy_kind).lower()
        self._log("warn", f"contacts: a publisher's {policy} QoS policy is incompatible, "
                  "its stances are not received; publish the stance RELIABLE (durability "
                  "volatile or transient local; transient local survives a node restart)")

    # ------------------------------------------------------------------ outputs
    def destroy_node(self) -> None:
        try:
            self._flush_stance()  # a stance received last still gets its outputs
        except Exception:  # noqa: BLE001 - the node goes anyway
            pass
        super().destroy_node()

    def _publish_polygon(self, polygon: SupportPolygon | None,
                         stance: Stance | None = None) -> None:
        """Publish ``polygon`` of ``stance`` (default: the active one), if any."""
        stance = self.engine.stance if stance is None else stance
        if polygon is None or stance is None:
            return
        self._polygons.publish(polygon_bytes(polygon, stance))
        self._polygon = polygon
        self._markers_now_due()

    def _advertise_markers(self) -> None:
        """~/markers exists once the markers parameter is true (``ros2 topic list`` at
        start-up shows it; RViz can subscribe before the first stance)."""
        if self.engine.config.markers and self._markers is None:
            self._markers = self.create_publisher(MarkerArray, "~/markers", 1)
            self._markers_due = True  # an empty array at once: RViz clears old markers
        if self.engine.config.markers and self._markers_due:
            self._arm_tick()

    def _publish_markers(self) -> None:
        stance = self.engine.stance
        frame = stance.header.frame_id if stance is not None else self.engine.config.frame_id
        height = float(stance.poses[:, 2].min()) if stance is not None and len(
            stance.poses) else 0.0
        answer = self.engine.last_answer
        points, forces = self._contact_forces(stance, answer)
        self._markers.publish(markers.markers(self._polygon, answer,
                                              self.engine.polygon_note(), frame, height,
                                              points, forces))
        self._markers_due = False

    def _contact_forces(self, stance, answer):
        """(contact points, forces) of the first balanced CoM of the last query for the
        arrows (at most at the markers' rate); forces None when there is none."""
        if stance is None or stance.model is None:
            return None, None
        points = stance.model.stance.points
        com = markers.first_balanced_com(answer)
        if com is None:
            return points, None
        try:
            return points, stance.model.contact_forces(com)
        except Exception as error:  # noqa: BLE001 - markers never stop the node
            self.get_logger().warn(f"contact forces for ~/markers failed: {error}")
            return points, None

    def _publish_diagnostics(self) -> None:
        sec, nanosec = self.get_clock().now().seconds_nanoseconds()
        self._diagnostics.publish(diagnostics.encode_diagnostic_array(
            sec, nanosec, [self._status_values()]))

    def _status(self) -> DiagnosticStatus:
        """The status /diagnostics publishes, as a diagnostic_msgs object."""
        status = self._status_values()
        return DiagnosticStatus(level=bytes((status.level,)), name=status.name,
                                message=status.message, hardware_id=status.hardware_id,
                                values=[KeyValue(key=k, value=v) for k, v in status.values])

    def _status_values(self) -> diagnostics.Status:
        """The node's DiagnosticStatus in plain values: counters since start, the query
        rate since the last one, latency percentiles over the last LATENCY_WINDOW
        queries, the model's counters."""
        engine, counters, cache = self.engine, self.engine.counters, self.engine.cache.stats
        now = time.monotonic()
        since, queries_then = self._diagnostics_window
        rate = (counters.queries - queries_then) / max(now - since, 1e-9)
        self._diagnostics_window = (now, counters.queries)
        p50, p99, worst = diagnostics.latency_percentiles(counters.latencies)
        stance = engine.stance
        model_stats = engine.model_stats()
        level, summary = diagnostics.OK, "answering"
        if stance is None:
            level, summary = diagnostics.WARN, "no stance yet"
        elif stance.status != Status.ANSWERED:
            level, summary = diagnostics.WARN, f"stance refused: {stance.reason}"
        elif model_stats.get("tolerance_met", True) is False:
            level, summary = diagnostics.WARN, (
                f"certified model did not reach cone_tolerance {engine.config.cone_tolerance}"
                f" m (bound achieved: {model_stats.get('bound_achieved')} m)")
        elif stance.model is not None and not stance.model.has_region:
            summary = f"answering; method {engine.config.method} keeps no support polygon"
        values = {
            "method": engine.config.method,
            "stance_stamp": "" if stance is None else stance.name,
            "stance_contacts": 0 if stance is None else len(stance.poses),
            "support_polygon": engine.polygon_note(),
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
            "undecodable_trajectories": counters.undecodable_trajectories,
            "undecodable_contacts": counters.undecodable_contacts,
            "contacts_twins_dropped": counters.twin_contacts,
            "contacts_repeats_dropped": counters.repeated_contacts,
        }
        values.update({f"points_status_{s.value}_{s.name.lower()}": int(counters.statuses[s])
                       for s in Status})
        values.update({f"model_{name}": value for name, value in model_stats.items()})
        return diagnostics.Status(level, f"{self.get_name()}: equilibrium", summary,
                                  self.get_fully_qualified_name(),
                                  [(k, str(v)) for k, v in values.items()])

    def _log(self, level: str, message: str) -> None:
        """Log, printing a repeated message (same first words) at most once per second.
        A debug line while the logger is not enabled for debug goes nowhere at once (a
        new stance logs one, most of them at debug level: engine.STANCE_INFO_INTERVAL)."""
        if level == "debug" and not self._enabled_for(_DEBUG):
            return
        key = level + message[:32]
        now = time.monotonic()
        if now - self._last_logged.get(key, -LOG_INTERVAL) < LOG_INTERVAL:
            return
        if len(self._last_logged) >= 256:
            # keys carry stance stamps: without pruning a long run grows this dict forever
            self._last_logged = {k: t for k, t in self._last_logged.items()
                                 if now - t < LOG_INTERVAL}
        self._last_logged[key] = now
        line = (level, message, sys._getframe().f_lineno)
        if self._held_logs is not None:  # a new stance's outputs are pending
            self._held_logs.append(line)
        else:
            self._emit(*line)

    def _enabled_for(self, severity: int) -> bool:
        """Whether the node's logger prints ``severity`` now (its level can change at
        run time)."""
        if self._rcutils_name is not None:  # without is_enabled_for's enum
            return _IS_ENABLED_FOR(self._rcutils_name, severity)
        return self.get_logger().is_enabled_for(severity)

    def _emit(self, level: str, message: str, line: int) -> None:
        """Write one log line that :meth:`_log` let through, ``line`` its call site."""
        logger = self.get_logger()
        if _RCUTILS_LOG is not None and isinstance(logger, RcutilsLogger):
            severity = _SEVERITIES[level]
            if _IS_ENABLED_FOR(logger.name, severity):
                # rclpy's own last step, with _log as the caller: RcutilsLogger.log
                # looks its caller up with inspect (source file reads, realpath), measured
                # at ~0.5 ms per message, more than a new stance's whole set-up
                _RCUTILS_LOG(severity, logger.name, message, "_log", _THIS_FILE, line)
            return
        # one call per severity: rclpy refuses two severities from one call site
        if level == "debug":
            logger.debug(message)
        elif level == "info":
            logger.info(message)
        elif level == "warn":
            logger.warning(message)
        else:
            logger.error(message)


def polygon_bytes(polygon: SupportPolygon, stance: Stance) -> bytes:
    """The support polygon in the stance's frame, stamped with the stance's stamp, as a
    serialized PolygonStamped (~20x cheaper than rclpy's Point32 objects).

    Vertices are counter-clockwise at the height of the lowest contact point (the region
    is a set of CoM xy positions; the height only helps RViz draw it near the feet). An
    empty region gives an empty polygon; an unbounded one its finite vertices.
    """
    head = stance.header_bytes or cdr.encode_header(stance.header)
    tables = polygon.vertex_table()
    if tables is not None:          # a polygon the C kernel tabled: its vertices in place
        return polygon_stamped_values(head, *tables, stance.lowest_z)
    vertices = polygon.vertices if not polygon.empty else np.zeros((0, 2))
    height = stance.lowest_z if len(vertices) else 0.0
    # one C call (stance_reader.py), the bytes of cdr.encode_polygon_stamped
    return polygon_stamped(head, vertices, height)


def main(args=None) -> int:
    """Console script ``equilibrium_node``: run until Ctrl-C or SIGTERM, exit 0."""
    # SIGINT and SIGTERM (systemd, docker stop, a supervisor) only set a flag that the spin
    # loop reads. Raising KeyboardInterrupt from the handler, as Python does by default,
    # lands inside whichever callback runs, and the EventsExecutor logs that as FATAL with
    # a stack. SIGINT is set explicitly: a shell starts background jobs with SIGINT
    # ignored, and Python then installs no handler of its own (`make demo` uses SIGINT).
    stop = threading.Event()
    for number in (signal.SIGINT, signal.SIGTERM):
        signal.signal(number, lambda signum, frame: stop.set())
    rclpy.init(args=args, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = executor = None
    try:
        node = EquilibriumNode()
        executor = make_executor(node.engine.config.executor)
        executor.add_node(node)
        spin(executor, stop=stop.is_set)
        node.get_logger().info("stopping")
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ParameterException as error:  # a bad --params-file value: say which, exit 2
        print(f"{NODE_NAME}: refused parameter: {error}", file=sys.stderr)
        return 2
    finally:
        # the executor lets go of the node before the node's entities are destroyed:
        # destroying them while an executor still holds them in its wait set (or, for the
        # EventsExecutor, its event queue) is the order rclpy's examples avoid
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
