"""What the node does with its messages, without rclpy: stance in, bytes in, bytes out.

The node (node.py) only moves bytes between DDS and this engine, so everything here can
be tested and fuzzed by calling it directly. Single-threaded by design: the node calls it
from one executor thread, so stance switches and queries are totally ordered and every
result is computed on exactly one stance.
"""
from __future__ import annotations

import enum
import time
from dataclasses import dataclass, field

import numpy as np

from ..cache import ModelCache
from ..contacts import ContactSet
from ..methods import EquilibriumError, EquilibriumModel
from ..polygon import SupportPolygon
from . import cdr
from .conversions import contact_frames
from .params import NodeConfig

LATENCY_WINDOW = 4096  # queries kept for the latency percentiles


class Status(enum.IntEnum):
    """Per-point ``status`` of a result (msg_defs/EquilibriumResult.msg)."""

    ANSWERED = 0
    INVALID_COM = 1
    NO_STANCE = 2
    STANCE_INVALID = 3
    FRAME_MISMATCH = 4
    INTERNAL_ERROR = 5


# plain ints for the hot path (an IntEnum member lookup costs a microsecond)
_ANSWERED, _INVALID_COM, _INTERNAL_ERROR = (int(Status.ANSWERED), int(Status.INVALID_COM),
                                            int(Status.INTERNAL_ERROR))


@dataclass
class Stance:
    """The active stance: what the last contacts message said, and its model (if any).

    Attributes:
        header: the contacts header (its stamp identifies the stance).
        poses: (k, 7) contact poses as received.
        contact_set: the validated stance under the current parameters, or None.
        model: its equilibrium model, or None when it could not be built.
        status: what a query on it gets: ANSWERED, STANCE_INVALID or INTERNAL_ERROR.
        reason: why the stance cannot answer ('' when it can).
    """

    header: cdr.Header
    poses: np.ndarray
    contact_set: ContactSet | None = None
    model: EquilibriumModel | None = None
    status: Status = Status.ANSWERED
    reason: str = ""
    published_lps: float = -1.0  # model.stats.lps when its polygon was last published
    published_at: float = 0.0    # [s, monotonic]


@dataclass
class EngineCounters:
    """Counters since start; ``statuses[c]`` counts result points with status c."""

    queries: int = 0
    points: int = 0
    stances: int = 0
    undecodable_queries: int = 0
    undecodable_contacts: int = 0
    statuses: np.ndarray = field(default_factory=lambda: np.zeros(len(Status), np.int64))
    latencies: np.ndarray = field(default_factory=lambda: np.full(LATENCY_WINDOW, np.nan))

    def count(self, status: np.ndarray) -> None:
        """Count the points of one result by status."""
        self.points += len(status)
        if status.size and status.max() == 0:  # the usual case, without bincount
            self.statuses[0] += len(status)
        elif status.size:
            self.statuses += np.bincount(status, minlength=len(Status))[:len(Status)]

    def record_latency(self, seconds: float) -> None:
        self.latencies[self.queries % LATENCY_WINDOW] = seconds


class EquilibriumEngine:
    """Stance state, model cache and query answering.

    Args:
        config: the parameters.
        log: ``log(level, message)`` with level ``"info"``, ``"warn"`` or ``"error"``.
    """

    def __init__(self, config: NodeConfig, log=lambda level, message: None):
        self.config = config
        self.cache = ModelCache(config.cache_size)
        self.stance: Stance | None = None
        self.counters = EngineCounters()
        self._log = log

    # ------------------------------------------------------------------ stance
    def on_contacts(self, data: bytes) -> Stance | None:
        """Make the contacts in ``data`` (serialized PoseArray) the active stance.

        Returns the new stance, or None when the bytes are not a PoseArray (the previous
        stance stays: there is no header to say which stance was meant).
        """
        view = self._decode(data, "contacts")
        if view is None:
            return None
        self.counters.stances += 1
        self.stance = Stance(view.header, view.poses)
        self._prepare(self.stance)
        return self.stance

    def _decode(self, data: bytes, topic: str) -> cdr.PoseArrayView | None:
        """The PoseArray in ``data``, or None (counted, logged) when it is not one."""
        try:
            return cdr.decode_pose_array(data)
        except cdr.CdrError as error:
            name = f"undecodable_{topic}"
            setattr(self.counters, name, getattr(self.counters, name) + 1)
            self._log("error", f"{topic}: undecodable message, no answer possible ({error})")
            return None

    def reconfigure(self, config: NodeConfig) -> bool:
        """Apply new parameters. Returns True when the active stance got another model."""
        model_changed = config.model_settings != self.config.model_settings or (
            (config.friction_coefficient, config.mass, config.gravity, config.frame_id)
            != (self.config.friction_coefficient, self.config.mass, self.config.gravity,
                self.config.frame_id))
        self.config = config
        self.cache.capacity = config.cache_size
        if model_changed and self.stance is not None:
            self.stance = Stance(self.stance.header, self.stance.poses)
            self._prepare(self.stance)
        return model_changed and self.stance is not None

    def _prepare(self, stance: Stance) -> None:
        """Validate the stance and fetch (or build) its model; never raises."""
        frame = self.config.frame_id
        if frame and stance.header.frame_id != frame:
            self._refuse(stance, Status.STANCE_INVALID, f"contacts are in frame "
                         f"{stance.header.frame_id!r}, expected {frame!r}")
            return
        try:
            points, normals, tangents = contact_frames(stance.poses)
            stance.contact_set = ContactSet(points, normals, self.config.friction_coefficient,
                                            self.config.mass, tangents, self.config.gravity)
            stance.model, hit = self.cache.get(stance.contact_set, self.config.model_settings)
        except ValueError as error:
            self._refuse(stance, Status.STANCE_INVALID, str(error))
        except EquilibriumError as error:
            self._refuse(stance, Status.INTERNAL_ERROR, f"model: {error}")
        except Exception as error:  # noqa: BLE001 - a control loop must get an answer
            self._refuse(stance, Status.INTERNAL_ERROR, f"model: {type(error).__name__}: "
                         f"{error}")
        else:
            self._log("info", f"stance {stance.header.sec}.{stance.header.nanosec:09d}: "
                      f"{len(points)} contacts, {self.config.method} model "
                      f"{'reused' if hit else 'built'}")

    def _refuse(self, stance: Stance, status: Status, reason: str) -> None:
        stance.status, stance.reason, stance.model = status, reason, None
        self._log("warn" if status == Status.STANCE_INVALID else "error",
                  f"stance {stance.header.sec}.{stance.header.nanosec:09d} refused: {reason}")

    # ------------------------------------------------------------------ queries
    def on_query(self, data: bytes) -> bytes | None:
        """Answer one serialized PoseArray of CoMs with one serialized result cloud.

        Returns None only when the bytes are not a PoseArray at all (no header to answer
        to); that is counted and logged.
        """
        started = time.perf_counter()
        view = self._decode(data, "queries")
        if view is None:
            return None
        coms = view.positions
        equilibrium, margin, status = self.answer(view.header, coms)
        result = cdr.encode_result_cloud(view.header_bytes, coms, equilibrium, margin, status)
        self.counters.count(status)
        self.counters.record_latency(time.perf_counter() - started)
        self.counters.queries += 1
        return result

    def answer(self, header: cdr.Header, coms: np.ndarray):
        """Verdicts for (n, 3) CoMs [m] in ``header.frame_id``.

        Returns:
            (equilibrium (n,) bool, margin (n,) float [m], status (n,) uint8).
        """
        n = len(coms)
        shared = self._query_status(header, n)
        status = np.full(n, shared, dtype=np.uint8)
        if n == 0 or shared != _ANSWERED:
            return np.zeros(n, dtype=bool), np.full(n, np.nan), status
        valid = np.isfinite(coms).all(axis=1)
        all_valid = bool(valid.all())
        if not all_valid:  # per point: the others still get their answer
            status[~valid] = _INVALID_COM
        try:
            result = self.stance.model.check(coms if all_valid else coms[valid])
        except Exception as error:  # noqa: BLE001 - answer with status 5, never crash
            status[valid] = _INTERNAL_ERROR
            self._log("error", f"query {header.sec}.{header.nanosec:09d}: {self.config.method}"
                      f" check failed ({type(error).__name__}: {error})")
            return np.zeros(n, dtype=bool), np.full(n, np.nan), status
        if all_valid:
            return result.equilibrium, result.margin, status
        equilibrium, margin = np.zeros(n, dtype=bool), np.full(n, np.nan)
        equilibrium[valid], margin[valid] = result.equilibrium, result.margin
        return equilibrium, margin, status

    def _query_status(self, header: cdr.Header, n: int) -> Status:
        """The status every point of a query shares, before looking at each CoM."""
        if n > self.config.max_batch_size:
            self._log("warn", f"query of {n} CoMs exceeds max_batch_size "
                      f"{self.config.max_batch_size}: not computed")
            return Status.INTERNAL_ERROR
        if self.stance is None:
            return Status.NO_STANCE
        if self.stance.status != Status.ANSWERED:
            return self.stance.status
        if header.frame_id != self.stance.header.frame_id:
            return Status.FRAME_MISMATCH
        return Status.ANSWERED

    # ------------------------------------------------------------------ polygon
    def polygon_due(self, now: float, stance_changed: bool = False) -> SupportPolygon | None:
        """The active model's support polygon, when it should be (re)published.

        Published on every stance (or model) change, and again when queries have refined
        it (ip/ipr solve LPs), at most once per ``polygon_update_period``.
        """
        stance = self.stance
        if stance is None or stance.model is None:
            return None
        lps = stance.model.stats.lps
        if not stance_changed:
            period = self.config.polygon_update_period
            if period <= 0 or lps == stance.published_lps or now - stance.published_at < period:
                return None
        if not stance.model.has_region:
            return None  # lp keeps no region
        try:
            polygon = stance.model.support_polygon()
        except Exception as error:  # noqa: BLE001
            self._log("error", f"support polygon: {type(error).__name__}: {error}")
            return None
        stance.published_lps, stance.published_at = lps, now
        return polygon
