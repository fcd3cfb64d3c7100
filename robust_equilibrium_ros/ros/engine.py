"""What the node does with its messages, without rclpy: stance in, bytes in, bytes out.

The node (node.py) only moves bytes between DDS and this engine, so everything here can
be tested and fuzzed by calling it directly. Single-threaded by design: the node calls it
from one executor thread, so stance switches and queries are totally ordered and every
result is computed on exactly one stance, whose stamp the result carries.
"""
from __future__ import annotations

import array
import math
import time
from dataclasses import dataclass, field
from dataclasses import fields as dataclass_fields

import numpy as np

from ..cache import ModelCache
from ..contacts import ContactSet
from ..methods import EquilibriumError, EquilibriumModel
from ..methods.base import CONSERVATIVE
from ..lazy import lazy
from ..methods.direct import builds_in_one_call, frames_builder
from ..polygon import BOUNDARY_TOLERANCE, SupportPolygon
from ..query import Answer, Query, Status
from . import cdr
from .conversions import contact_frames
from .params import NodeConfig
from .result_writer import answer_coms, answer_query, query_answerer
from .stance_reader import TWIN, frames_key, locate_poses, read_stance
from .trajectory_reader import read_trajectory

LATENCY_WINDOW = 4096  # queries kept for the latency percentiles
TWIN_WINDOW = 2.0      # [s] how long a stance waits for its copy on the other subscription
TWIN_CAPACITY = 64     # stance messages remembered for that
#: [s] a new stance's info line at most this often: a controller that changes stance at
#: 10-100 Hz gets one info line a second (the stance in between at debug level, counted
#: in the next info line), a stance now and then one line each as before
STANCE_INFO_INTERVAL = 1.0


# plain ints for the hot path (an IntEnum member lookup costs a microsecond)
_ANSWERED = int(Status.ANSWERED)
_ACCELERATION_UNSUPPORTED = int(Status.ACCELERATION_UNSUPPORTED)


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
    published_revision: int = -1  # model.revision when its polygon was last published
    published_at: float = 0.0     # [s, monotonic]
    #: the header as cdr.encode_header serializes it, when the stance reader had it
    header_bytes: bytes | None = None
    #: [m] the lowest contact point's z (the polygon is drawn at that height); 0 for none
    lowest_z: float = 0.0

    @lazy
    def region(self) -> tuple | None:
        """The fixed polygon of a pp/qf model as the C kernel reads it
        (model.region_tables()), None otherwise; made when first read (by the first
        query on the stance: a stance that no query asks about never makes it)."""
        model = self.model
        return None if model is None else model.region_tables()

    @property
    def stamp(self) -> tuple[int, int]:
        """(sec, nanosec) of the contacts header: the stance's name in results."""
        return self.header.sec, self.header.nanosec

    @property
    def name(self) -> str:
        return f"{self.header.sec}.{self.header.nanosec:09d}"


class _ReadStance(Stance):
    """The Stance of a message the stance reader read (on_contacts' usual case), made
    without the dataclass constructor: the same attributes (the defaults are the class's),
    its poses a view of the reader's values (stance_reader.ContactsMessage.values) made
    when first read."""

    @lazy
    def poses(self) -> np.ndarray:
        values = self.values
        return np.ndarray((len(values) >> 7, 7), np.float64, values)


_new, _new_tuple = object.__new__, tuple.__new__
_Header = cdr.Header


def _lowest_z(poses: np.ndarray) -> float:
    """[m] the lowest of the (k, 7) poses' z (0 without any)."""
    return float(poses[:, 2].min()) if len(poses) else 0.0


@dataclass(frozen=True)
class Reply:
    """The last query and its answer, kept for the RViz markers (references, no copies)."""

    header: cdr.Header
    query: Query
    answer: Answer


class TwinFilter:
    """Recognises the second copy of a stance message that came through both contacts
    subscriptions (the node's intake does the same in C on this filter's table:
    stance_reader.read_stance; this class is its Python twin).

    The node subscribes ``~/contacts`` twice (node.py says why): a sample of a transient-
    local publisher reaches both subscriptions, one of a volatile publisher only one. A
    message is a twin when the very same bytes came through the *other* subscription in
    the last ``window`` seconds and have not been paired yet; the stance then is already
    active (or was replaced by a newer one, which a late twin must not undo).
    """

    def __init__(self, window: float = TWIN_WINDOW, capacity: int = TWIN_CAPACITY):
        self.window, self.capacity = window, capacity
        # a plain dict keeps insertion order too (oldest first), and costs less
        self._seen: dict[bytes, tuple[str, float]] = {}

    def is_twin(self, data: bytes, source: str, now: float) -> bool:
        """True when ``data`` (from subscription ``source``) is a copy already handled.
        The node runs the same filter on this table in C (stance_reader.read_stance);
        this is its Python twin, which the tests hold it to."""
        seen = self._seen
        # the oldest first, while the table is full or its oldest entry is out of the window
        while seen and (len(seen) >= self.capacity
                        or now - next(iter(seen.values()))[1] > self.window):
            del seen[next(iter(seen))]
        if type(data) is not bytes:
            data = bytes(data)
        earlier = seen.pop(data, None)
        if earlier is not None and earlier[0] != source:
            return True
        seen[data] = (source, now)
        return False


@dataclass
class EngineCounters:
    """Counters since start; ``statuses[c]`` counts result points with status c,
    ``latencies`` the last LATENCY_WINDOW queries' times in the engine [s] (NaN: none
    yet). The hot path counts in plain ints and an array.array (a numpy item update
    costs ~0.2 us); both properties hand out numpy arrays."""

    queries: int = 0
    points: int = 0
    stances: int = 0
    undecodable_queries: int = 0
    undecodable_contacts: int = 0
    undecodable_trajectories: int = 0
    twin_contacts: int = 0  # stance copies dropped (they came through both subscriptions)
    repeated_contacts: int = 0  # the active stance's very message again (dropped)
    _statuses: np.ndarray = field(default_factory=lambda: np.zeros(len(Status), np.int64),
                                  repr=False)
    # points of status 0 and 1 counted by count_answered, not yet in _statuses
    _answered: int = field(default=0, repr=False)
    _invalid: int = field(default=0, repr=False)
    _latencies: array.array = field(
        default_factory=lambda: array.array("d", [math.nan]) * LATENCY_WINDOW, repr=False)

    @property
    def statuses(self) -> np.ndarray:
        if self._answered or self._invalid:
            self._statuses[0] += self._answered
            self._statuses[1] += self._invalid
            self._answered = self._invalid = 0
        return self._statuses

    def as_dict(self) -> dict[str, object]:
        """The counters by name, ``statuses`` with them (``latencies`` left out): what
        the fields were before the hot path kept private tallies."""
        values = {f.name: getattr(self, f.name) for f in dataclass_fields(self)
                  if not f.name.startswith("_")}
        values["statuses"] = self.statuses
        return values

    @property
    def latencies(self) -> np.ndarray:
        """A float64 view of the window (no copy)."""
        return np.frombuffer(self._latencies, dtype=np.float64)

    def count(self, status: np.ndarray) -> None:
        """Count the points of one result by status."""
        self.points += len(status)
        if status.size and status.max() == 0:  # the usual case, without bincount
            self._answered += len(status)
        elif status.size:
            self._statuses += np.bincount(status, minlength=len(Status))[:len(Status)]

    def count_answered(self, points: int, invalid: int) -> None:
        """Count a result whose points are all answered (0) but ``invalid`` ones (1)."""
        self.points += points
        self._answered += points - invalid
        self._invalid += invalid

    def record_latency(self, seconds: float) -> None:
        self._latencies[self.queries % LATENCY_WINDOW] = seconds

    def count_query(self, points: int, invalid: int, seconds: float) -> None:
        """:meth:`count_answered`, :meth:`record_latency` and one more query, in one call
        (the engine's hot path)."""
        self.points += points
        self._answered += points - invalid
        self._invalid += invalid
        self._latencies[self.queries % LATENCY_WINDOW] = seconds
        self.queries += 1


class EquilibriumEngine:
    """Stance state, model cache and query answering.

    Args:
        config: the parameters.
        log: ``log(level, message)`` with level ``"debug"``, ``"info"``, ``"warn"`` or
            ``"error"``;
            the node rate-limits repeated messages (same first 32 characters).
        debug_enabled: ``debug_enabled()``, whether ``log`` prints debug lines now (a new
            stance's line is not even written when not: most stances log at debug level);
            default: always.
    """

    def __init__(self, config: NodeConfig, log=lambda level, message: None,
                 debug_enabled=lambda: True):
        self.config = config
        self.cache = ModelCache(config.cache_size)
        self.stance: Stance | None = None
        self.counters = EngineCounters()
        self._last_answer: Answer | tuple | None = None
        self._twins = TwinFilter()
        self._log, self._debug_enabled = log, debug_enabled
        self._stance_info_at = -float("inf")   # [s] the last new stance's info line
        self._quiet_stances = self._quiet_builds = 0  # logged at debug since then
        self._recipe_of: NodeConfig | None = None  # the config _recipe_value is of
        self._recipe_value: tuple = ()
        #: True once a model's region changed while it answered (ip and ipr refine it as
        #: they answer: their revision moves); the node then asks :meth:`polygon_due` and
        #: clears it. Fixed models (pp, qf, certified) never set it.
        self.polygon_may_have_changed = False
        # the hot path's C answerer (result_writer.query_answerer) of the stance and the
        # parameters it was made for: remade when either object is replaced
        self._answerer = None
        self._answerer_for: tuple = (None, None)

    # ------------------------------------------------------------------ stance
    def on_contacts(self, data: bytes, source: str = "contacts",
                    now: float | None = None) -> Stance | None:
        """Make the contacts in ``data`` (serialized PoseArray) the active stance.

        Args:
            data: the serialized message.
            source: which subscription it came through (see :class:`TwinFilter`).
            now: [s, monotonic] arrival time (default: the clock).
        Returns:
            The new stance; None when the bytes are not a PoseArray (the previous stance
            stays: there is no header to say which stance was meant), are the twin of a
            message already handled, or repeat the active stance's message (a publisher
            that keeps sending it: logged at debug level only).

        The same contacts under a new stamp make a new stance (results name it) on the
        same cached model, logged at debug level too: only a change of contacts, frame
        or model gets an info line, at most one per STANCE_INFO_INTERVAL (the stances in
        between at debug level, counted in the next info line).
        """
        if now is None:
            now = time.monotonic()
        if type(data) is not bytes:
            data = bytes(data)
        active = self.stance
        # the twin filter, the message and its contact frames in one C call
        # (stance_reader.read_stance), or None: cdr.py and conversions.py then decode it
        # and say what is wrong; the active stance's poses to compare with are the
        # reader's values when it read them
        if active is None:
            previous = None
        else:
            previous = active.__dict__.get("values")
            if previous is None:
                previous = active.poses
        twins = self._twins
        read = read_stance(data, previous, twins._seen, source, now, twins.window,
                           twins.capacity)
        if read is TWIN:
            self.counters.twin_contacts += 1
            return None
        if read is None:
            return self._on_decoded_contacts(data, active, now)
        # read: (sec, nanosec, frame_id, header bytes, same poses, values, frames, z)
        header = _new_tuple(_Header, read[:3])
        same_contacts = read[4] and active.header.frame_id == header.frame_id
        if same_contacts and active.header == header:
            return self._repeated(active)
        self.counters.stances += 1
        # the Stance of the reader's answer (_ReadStance), by item stores: the cheapest
        # way in, and no frame of its own on the path of every new stance
        stance = _new(_ReadStance)
        state = stance.__dict__
        state["header"] = header
        state["values"] = read[5]
        state["header_bytes"] = read[3]
        state["lowest_z"] = read[7]
        self.stance = stance
        self._prepare(stance, "debug" if same_contacts else "info", read[6],
                      len(read[5]) >> 7, now)     # 16 float64 per pose
        return stance

    def _on_decoded_contacts(self, data: bytes, active: Stance | None,
                             now: float) -> Stance | None:
        """:meth:`on_contacts` for a message the stance reader leaves to cdr.py (big
        endian, or what is wrong with it: cdr.py and conversions.py say what)."""
        view = self._decode(data, "contacts")
        if view is None:
            return None
        header = view.header
        same_contacts = (active is not None and active.header.frame_id
                         == header.frame_id and np.array_equal(active.poses, view.poses))
        if same_contacts and active.header == header:
            return self._repeated(active)
        self.counters.stances += 1
        stance = Stance(header, view.poses, lowest_z=_lowest_z(view.poses))
        self.stance = stance
        self._prepare(stance, "debug" if same_contacts else "info", now=now)
        return stance

    def _repeated(self, active: Stance) -> None:
        """The active stance's very message again: counted, logged at debug level."""
        self.counters.repeated_contacts += 1
        self._log("debug", f"stance {active.name}: the same message again, unchanged")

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
        model_changed = config.model_inputs != self.config.model_inputs
        self.config = config
        self.cache.capacity = config.cache_size
        if not model_changed or self.stance is None:
            return False
        self.stance = Stance(self.stance.header, self.stance.poses,
                             header_bytes=self.stance.header_bytes,
                             lowest_z=self.stance.lowest_z)
        self._prepare(self.stance)
        return True

    def _prepare(self, stance: Stance, level: str = "info", frames: bytes | None = None,
                 k: int = 0, now: float | None = None) -> None:
        """Validate the stance and fetch (or build) its model, logging the outcome at
        ``level`` (refusals at warn/error; a new stance's info line throttled when ``now``,
        its arrival [s, monotonic], is given); never raises. ``frames``, ``k``: the
        frames' bytes and the contact count as the stance reader computed them
        (ContactsMessage.frames_key and count; else they are made from the poses:
        conversions.contact_frames and stance_reader.frames_key, the same values)."""
        config = self.config
        frame = config.frame_id
        if frame and stance.header.frame_id != frame:
            self._refuse(stance, Status.STANCE_INVALID, f"contacts are in frame "
                         f"{stance.header.frame_id!r}, expected {frame!r}")
            return
        try:
            if frames is None:
                tables = contact_frames(stance.poses)
                frames, k = frames_key(*tables), len(tables[0])
            # the model of the k contact frames under the current parameters, looked up
            # before anything is built: pp (traced) and qf go from the frames' bytes to
            # the model in one C call (methods/direct.build_from_frames), cheaper than
            # the ContactSet alone; the other methods validate a ContactSet first and
            # build with the cache's builder (_general_model); the builder and its
            # arguments are worked out once per configuration (_new_recipe)
            if self._recipe_of is not config:
                self._new_recipe()
            parameters, one_call, build, arguments = self._recipe_value
            # (the key: ModelCache.frames_key(frames, parameters), spelled out)
            model, hit = self.cache.fetch((frames,) + parameters, build, frames, k,
                                          *arguments)
        except ValueError as error:
            self._refuse(stance, Status.STANCE_INVALID, str(error))
        except EquilibriumError as error:
            self._refuse(stance, Status.INTERNAL_ERROR, f"model: {error}")
        except Exception as error:  # noqa: BLE001 - a control loop must get an answer
            self._refuse(stance, Status.INTERNAL_ERROR, f"model: {type(error).__name__}: "
                         f"{error}")
        else:
            stance.model, stance.contact_set = model, model.stance
            summary = ""
            if level == "info" and now is not None:
                if now - self._stance_info_at < STANCE_INFO_INTERVAL:
                    # between two info lines: at debug level, counted in the next one
                    level = "debug"
                    self._quiet_stances += 1
                    self._quiet_builds += not hit
                else:
                    summary = self._stance_info(now)
            if level != "debug" or self._debug_enabled():
                self._log(level, f"stance {stance.name}: {k} contacts, "
                          f"{self.config.method} model {'reused' if hit else 'built'}"
                          f"{summary}")
            # a model of the one C call is never certified (and makes its stats when
            # first read): only the others can miss a tolerance
            if not one_call and getattr(model.stats, "tolerance_met", True) is False:
                self._log("warn", f"certified model of stance {stance.name} did not reach "
                          f"cone_tolerance {self.config.cone_tolerance} m (bound achieved: "
                          f"{getattr(model.stats, 'bound_achieved', float('nan'))} m)")

    def _stance_info(self, now: float) -> str:
        """What a new stance's info line (at most one per STANCE_INFO_INTERVAL: the
        stances in between are at debug level, counted by _prepare) appends: how many
        stances were logged at debug level since the last one."""
        since = now - self._stance_info_at
        quiet, built = self._quiet_stances, self._quiet_builds
        self._stance_info_at, self._quiet_stances, self._quiet_builds = now, 0, 0
        if not quiet:
            return ""
        return (f"; {quiet} more new stance{'s' if quiet > 1 else ''} in the last "
                f"{since:.1f} s at debug level ({built} built, {quiet - built} reused)")

    def _general_model(self, frames: bytes, k: int) -> EquilibriumModel:
        """The model of the k contact frames (``frames``: stance_reader.frames_key of
        points, normals, tangents (k, 3)) built the general way: a ContactSet (its
        checks) and the cache's builder."""
        config = self.config
        points, normals, tangents = np.frombuffer(frames, np.float64).reshape(3, k, 3)
        return self.cache.builder(ContactSet(
            points, normals, config.friction_coefficient, config.mass, tangents,
            config.gravity), config.model_settings)

    def _new_recipe(self) -> None:
        """``_recipe_value``: (the cache key's parameters (ModelCache.frames_key's after
        the frames), whether the model is built in one C call from the frames, and the
        builder with its arguments after frames and k: methods/direct.frames_builder's,
        else _general_model) of the current parameters, made once per configuration."""
        config = self.config
        settings = config.model_settings
        arguments = settings.build_arguments()
        one_call = builds_in_one_call(**arguments)
        build, build_arguments = (frames_builder(
            config.friction_coefficient, config.mass, config.gravity, arguments["method"],
            arguments["generators"], arguments["emax"], arguments["linearization"])
            if one_call else (self._general_model, ()))
        self._recipe_value = (
            ModelCache.stance_parameters(config.friction_coefficient, config.mass,
                                         config.gravity, settings),
            one_call, build, build_arguments)
        self._recipe_of = config

    def _refuse(self, stance: Stance, status: Status, reason: str) -> None:
        stance.status, stance.reason, stance.model = status, reason, None
        self._log("warn" if status == Status.STANCE_INVALID else "error",
                  f"stance {stance.name} refused: {reason}")

    # ------------------------------------------------------------------ queries
    def on_query(self, data: bytes) -> bytes | None:
        """Answer one serialized PoseArray of CoMs with one serialized result cloud.

        Returns None only when the bytes are not a PoseArray at all (no header to answer
        to); that is counted and logged.

        The usual query (little endian, in the stance's frame, 1 to max_batch_size CoMs,
        on a pp/qf/certified model) is answered by one C call on its bytes
        (:meth:`_query_answerer`); every other one goes :meth:`_on_message`'s way, which
        gives the same bytes for the usual one (test_ros_fast_path).
        """
        started = time.perf_counter()
        stance = self.stance
        if self._answerer_for[0] is not stance or self._answerer_for[1] is not self.config:
            self._answerer = self._query_answerer(stance)
        try:
            answered = None if self._answerer is None else self._answerer(data)
        except Exception:  # noqa: BLE001 - (out of memory) the Python path answers status 5
            answered = None
        if answered is None:
            return self._on_message(data, "queries", started)
        result, count, invalid = answered
        stance.model.record_checks(count - invalid)
        self._last_answer = (data, result)
        self.counters.count_query(count, invalid, time.perf_counter() - started)
        return result

    def _query_answerer(self, stance: Stance | None):
        """The C answerer of ``stance`` under the current parameters, or None where the
        one-call path does not apply (:meth:`_one_call_applies`) or adds force margins
        (``report_force_margin``: :meth:`_answer_in_one_call` computes them)."""
        self._answerer_for = (stance, self.config)
        if not self._one_call_applies() or self.config.report_force_margin:
            return None
        return query_answerer(stance.region, BOUNDARY_TOLERANCE, stance.stamp,
                              cdr.RESULT_FIELDS_BYTES, stance.header.frame_id,
                              self.config.max_batch_size)

    def on_trajectory(self, data: bytes) -> bytes | None:
        """Answer one serialized MultiDOFJointTrajectory (a CoM trajectory: per point,
        transforms[0].translation = CoM, accelerations[0].linear = its acceleration, none
        = 0) with one result cloud, one point per trajectory point, in order.

        Returns None only when the bytes are not such a message (counted and logged).
        """
        return self._on_message(data, "trajectories")

    def _on_message(self, data: bytes, topic: str, started: float | None = None) -> bytes | None:
        """Both query topics' one path: the one-call answer where it applies, else
        decode into a Query, :meth:`answer` it, encode the Answer. ``started``: [s,
        perf_counter] when the message came (default: now)."""
        started = time.perf_counter() if started is None else started
        result = None
        if topic == "queries" and self._one_call_applies():
            result = self._answer_in_one_call(data)      # straight from the message bytes
        if result is None:
            view = self._decode_query(data, topic)
            if view is None:
                return None
            query = view.query
            if topic == "trajectories" and self._one_call_applies(view.header, query):
                result = self._answer_coms_in_one_call(view.header, view.header_bytes, query)
            if result is None:
                result = self._reply(view.header, view.header_bytes, query,
                                     self.answer(view.header, query))
        self.counters.record_latency(time.perf_counter() - started)
        self.counters.queries += 1
        return result

    def _decode_query(self, data: bytes, topic: str):
        """The decoded message of ``topic`` (a view with header, header_bytes and query),
        or None (counted, logged) when the bytes are not one."""
        if topic == "queries":
            return self._decode(data, "queries")
        try:
            return read_trajectory(data)      # in C (trajectory_reader.py), else cdr.py
        except cdr.CdrError as error:
            self.counters.undecodable_trajectories += 1
            self._log("error", f"query_trajectory: undecodable message, no answer possible "
                      f"({error})")
            return None

    def answer(self, header: cdr.Header, query: Query) -> Answer:
        """The answer to ``query`` (CoMs (n, 3) [m], None or accelerations (n, 3)
        [m/s^2]) in ``header.frame_id``, on the active stance.

        Every point shares a status first (batch too large, no stance, refused stance,
        foreign frame); then the model answers point by point (EquilibriumModel.answer:
        status 1 for a NaN/inf CoM or acceleration, 7 for a non-zero acceleration on a
        static-only method, 5 where the check failed, logged here).
        """
        n = len(query)
        shared = self._query_status(header, n)
        stance = self.stance
        stamp = stance.stamp if stance is not None else (0, 0)
        if n == 0 or shared != _ANSWERED:
            return Answer.unanswered(n, shared, stamp)
        revision = stance.model.revision
        answer = stance.model.answer(query, stamp)
        # only a model that refined its region answering (ip, ipr) has a new polygon
        self.polygon_may_have_changed |= stance.model.revision != revision
        if answer.failure:   # a batch with accelerations was retried point by point
            self._log_failure(header, answer, query.accelerations is not None)
        if query.accelerations is not None and (answer.status == _ACCELERATION_UNSUPPORTED).any():
            self._log("warn", f"trajectory with non-zero accelerations: method "
                      f"{self.config.method!r} answers static equilibrium only, those points "
                      f"get status 7; set the parameter method to 'pp' (or 'lp') to check "
                      f"dynamic equilibrium")
        return answer

    def _log_failure(self, header: cdr.Header, answer: Answer, one_by_one: bool) -> None:
        what = "trajectory check failed" if one_by_one else "check failed"
        then = "its points answered one by one" if one_by_one else "status 5"
        self._log("error", f"{self.config.method} {what} ({answer.failure}), query "
                  f"{header.sec}.{header.nanosec:09d}: {then}")

    def _reply(self, header: cdr.Header, header_bytes: bytes, query: Query,
               answer: Answer) -> bytes:
        """Encode, count and remember an answer computed in Python (with its force
        margins under ``report_force_margin``)."""
        if self.config.report_force_margin:
            answer = answer.with_force_margin(self._force_margins(header, query, answer))
        self._last_answer = Reply(header, query, answer)
        self.counters.count(answer.status)
        return cdr.encode_answer(header_bytes, query, answer)

    def _force_margins(self, header: cdr.Header, query: Query, answer: Answer) -> np.ndarray:
        """``report_force_margin``: model.force_margin [N] of every answered point (status
        0, with its acceleration for a trajectory), NaN elsewhere; a failure is logged and
        leaves NaN (the verdicts stand)."""
        return self._force_margins_of(header, query.coms, query.accelerations,
                                      answer.status == _ANSWERED)

    def _force_margins_of(self, header: cdr.Header, coms: np.ndarray,
                          accelerations: np.ndarray | None,
                          answered: np.ndarray) -> np.ndarray:
        """:meth:`_force_margins` of the points ``answered`` ((n,) bool) of ``coms`` (n, 3)
        [m] (and ``accelerations``), one batch call of model.force_margin: the general
        path's and the one-call path's one computation, so both write the same values."""
        values = np.full(len(coms), np.nan)
        if self.stance is None or self.stance.model is None or not answered.any():
            return values
        try:
            values[answered] = self.stance.model.force_margin(
                coms[answered], None if accelerations is None else accelerations[answered])
        except Exception as error:  # noqa: BLE001 - the verdicts are answered already
            self._log("error", f"force_margin failed ({type(error).__name__}: {error}), "
                      f"query {header.sec}.{header.nanosec:09d}: NaN")
        return values

    # ------------------------------------------------------------ the one-call path
    def _one_call_applies(self, header: cdr.Header | None = None,
                          query: Query | None = None) -> bool:
        """Whether the C writer can answer (ros/result_writer.py, the same bytes as the
        general path, test_ros_fast_path): the stance's model has a fixed region (its trait
        ``region_tables``: pp, qf, certified; under ``report_force_margin`` the margins
        come from one batch call of model.force_margin and the writer adds the field), and,
        for a decoded ``query``, it is
        static (no acceleration, or all exactly zero), in the stance's frame and within
        max_batch_size (the other cases are statuses the general path gives)."""
        stance = self.stance
        if stance is None or stance.region is None:
            return False
        if query is None:
            return True
        return (len(query) <= self.config.max_batch_size
                and header.frame_id == stance.header.frame_id
                and (query.accelerations is None or not query.accelerations.any()))

    def _answer_in_one_call(self, data: bytes) -> bytes | None:
        """The whole answer to a serialized PoseArray in one C call, its CoMs read in
        place; None sends the query down the general path (another frame, too many CoMs,
        no CoM, undecodable bytes)."""
        stance = self.stance
        try:
            layout = locate_poses(data)     # cdr.locate_poses, in C (stance_reader.py)
        except cdr.CdrError:
            return None
        if (layout.count > self.config.max_batch_size
                or layout.header.frame_id != stance.header.frame_id):
            return None
        if layout.count == 0:
            # an empty PoseArray is no check: the general path's empty answer (engine.answer)
            return None
        try:
            fields, margins = cdr.RESULT_FIELDS_BYTES, None
            if self.config.report_force_margin:
                fields = cdr.RESULT_FIELDS_BYTES_WITH_FORCE_MARGIN
                margins = self._one_call_force_margins(layout.header,
                                                       cdr.positions_in_place(data, layout), None)
            result, invalid = answer_query(data, layout.offset, layout.count,
                                           layout.big_endian, layout.header_bytes,
                                           fields, stance.region, BOUNDARY_TOLERANCE,
                                           stance.stamp, force_margins=margins)
        except Exception as error:  # noqa: BLE001 - answer with status 5, never crash
            return self._failed_one_call(layout.header, layout.header_bytes,
                                         cdr.decode_pose_array(data).query, error)
        return self._answered_in_one_call(layout.header, result, layout.count, invalid,
                                          count_empty=True)

    def _answer_coms_in_one_call(self, header: cdr.Header, header_bytes: bytes,
                                 query: Query) -> bytes:
        """A decoded static query (a trajectory without accelerations) in one C call on
        its CoMs array."""
        try:
            fields, margins = cdr.RESULT_FIELDS_BYTES, None
            if self.config.report_force_margin:
                fields = cdr.RESULT_FIELDS_BYTES_WITH_FORCE_MARGIN
                margins = self._one_call_force_margins(header, query.coms, query.accelerations)
            result, invalid = answer_coms(query.coms, header_bytes, fields, self.stance.region,
                                          BOUNDARY_TOLERANCE, self.stance.stamp,
                                          force_margins=margins)
        except Exception as error:  # noqa: BLE001 - answer with status 5, never crash
            return self._failed_one_call(header, header_bytes, query, error)
        # a trajectory none of whose points is valid is not checked (EquilibriumModel.answer)
        return self._answered_in_one_call(header, result, len(query), invalid,
                                          count_empty=False)

    def _one_call_force_margins(self, header: cdr.Header, coms: np.ndarray,
                                accelerations: np.ndarray | None) -> np.ndarray:
        """``report_force_margin`` on the one-call path: the margins [N] of the points the
        writer answers (status 0: every finite CoM, the one-call path's queries being in
        the stance's frame, static and within max_batch_size), NaN elsewhere."""
        if accelerations is not None or self.stance is None or self.stance.model is None:
            coms = np.asarray(coms, dtype=np.float64)
            return self._force_margins_of(header, coms, accelerations,
                                          np.isfinite(coms).all(axis=1))
        # one C call: NaN for the CoMs that are not finite, the others' margins (the
        # values _force_margins_of would give: the same kernel on the same CoMs in order)
        coms = np.ascontiguousarray(coms, dtype=np.float64)  # a big-endian message's, native
        try:
            return self.stance.model.static_force_margins(coms)
        except Exception as error:  # noqa: BLE001 - the verdicts are answered already
            self._log("error", f"force_margin failed ({type(error).__name__}: {error}), "
                      f"query {header.sec}.{header.nanosec:09d}: NaN")
            return np.full(len(coms), np.nan)

    def _answered_in_one_call(self, header: cdr.Header, result: bytes, count: int,
                              invalid: int, count_empty: bool) -> bytes:
        """Count and remember what the writer answered (the model counts its checks)."""
        if count_empty or count > invalid:
            self.stance.model.record_checks(count - invalid)
        self.counters.count_answered(count, invalid)
        self._last_answer = (header, result)
        return result

    def _failed_one_call(self, header: cdr.Header, header_bytes: bytes, query: Query,
                         error: Exception) -> bytes:
        """Status 5 on every valid CoM (1 on the others), logged, as a failed check."""
        status = np.where(np.isfinite(query.coms).all(axis=1), Status.INTERNAL_ERROR,
                          Status.INVALID_COM).astype(np.uint8)
        answer = Answer(np.zeros(len(query), dtype=bool), np.full(len(query), np.nan),
                        status, self.stance.stamp, failure=f"{type(error).__name__}: {error}")
        self._log_failure(header, answer, one_by_one=False)
        return self._reply(header, header_bytes, query, answer)

    @property
    def last_answer(self) -> Reply | None:
        """The last query's answer (for the RViz markers); decoded from the result bytes
        when the one-call path answered it."""
        if isinstance(self._last_answer, tuple):
            header, result = self._last_answer
            if not isinstance(header, cdr.Header):  # the query's bytes (on_query's C path)
                header = cdr.decode_header(header)[0]
            points = cdr.decode_result_cloud(result).points
            coms = np.column_stack([points["x"], points["y"], points["z"]])
            force_margin = (points["force_margin"] if "force_margin" in points.dtype.names
                            else None)
            self._last_answer = Reply(header, Query(coms), Answer(
                points["equilibrium"].astype(bool), points["margin"], points["status"],
                (int(points["stance_sec"][0]), int(points["stance_nanosec"][0]))
                if len(points) else (0, 0), force_margin))
        return self._last_answer
    def _query_status(self, header: cdr.Header, n: int) -> Status:
        """The status every point of a query shares, before looking at each CoM.

        Every status but 0 is logged, rate-limited: a controller that keeps asking in the
        wrong frame or before a stance shows up once a second, not once a query.
        """
        stance = self.stance
        if n > self.config.max_batch_size:
            self._log("warn", f"query of {n} CoMs exceeds max_batch_size "
                      f"{self.config.max_batch_size}: status 6, not computed")
            return Status.BATCH_TOO_LARGE
        if stance is None:
            self._log("warn", "query before any stance: status 2 (no stance); publish the "
                      "stance on ~/contacts")
            return Status.NO_STANCE
        if stance.status != Status.ANSWERED:
            self._log("warn", f"query on a refused stance: status {int(stance.status)} "
                      f"(stance {stance.name}: {stance.reason})")
            return stance.status
        if header.frame_id != stance.header.frame_id:
            self._log("warn", f"query frame {header.frame_id!r} is not the stance's frame "
                      f"{stance.header.frame_id!r}: status 4 (frame mismatch)")
            return Status.FRAME_MISMATCH
        return Status.ANSWERED

    # ------------------------------------------------------------------ polygon
    def polygon_due(self, now: float, stance_changed: bool = False,
                    stance: Stance | None = None) -> SupportPolygon | None:
        """The active model's support polygon, when it should be (re)published.

        Published on every stance (or model) change, and again when queries have refined
        it (ip/ipr), at most once per ``polygon_update_period``. A stance without a polygon
        (refused, or a method that keeps none: lp) gets an empty one, so that the latched
        polygon of the previous stance never outlives it; :meth:`polygon_note` says which.
        ``stance``: another stance than the active one (the node publishes a stance's
        outputs after it, when a newer one may be active already).
        """
        stance = self.stance if stance is None else stance
        if stance is None:
            return None
        model = stance.model
        if model is None or not model.has_region:
            return SupportPolygon.empty_region() if stance_changed else None
        revision = model.revision
        if not stance_changed:
            period = self.config.polygon_update_period
            if (period <= 0 or revision == stance.published_revision
                    or now - stance.published_at < period):
                return None
        try:
            polygon = model.support_polygon()
        except Exception as error:  # noqa: BLE001
            self._log("error", f"support polygon: {type(error).__name__}: {error}")
            return SupportPolygon.empty_region() if stance_changed else None
        stance.published_revision, stance.published_at = revision, now
        return polygon

    def polygon_behind(self) -> bool:
        """Whether :meth:`polygon_due` will have a polygon once ``polygon_update_period``
        has passed: the active model's region changed (queries refined it: ip, ipr) since
        its polygon was last published, and refinements are published (period > 0)."""
        stance = self.stance
        model = None if stance is None else stance.model
        return (model is not None and model.has_region
                and self.config.polygon_update_period > 0
                and model.revision != stance.published_revision)

    def polygon_note(self) -> str:
        """What ``~/support_polygon`` holds, in words (for /diagnostics and RViz)."""
        stance = self.stance
        if stance is None:
            return "none: no stance yet"
        if stance.model is None:
            return f"empty: stance {stance.name} refused ({stance.reason})"
        if not stance.model.has_region:
            return f"empty: method {self.config.method} keeps no polygon"
        if stance.model.margin_kind == CONSERVATIVE:
            return "inner approximation, refined by queries"
        return "exact"

    def model_stats(self) -> dict[str, object]:
        """The active model's counters by name ({} without a model)."""
        model = self.stance.model if self.stance is not None else None
        if model is None:
            return {}
        values = model.stats.as_dict()  # every model's stats is a ModelStats
        values["revision"] = model.revision
        return values
