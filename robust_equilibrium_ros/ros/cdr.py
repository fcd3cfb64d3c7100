"""Hand-written CDR codec for the node's two hot messages, in numpy.

Why: rclpy builds one Python object per pose; decoding a 100-CoM ``PoseArray`` that way
costs ~0.6 ms and 1000 CoMs ~9 ms (benchmarks/results/node_conversions.md), while the numbers
are a contiguous block of float64 in the serialized bytes. Subscriptions created with
``raw=True`` hand us those bytes; publishers accept bytes. This module reads and writes:

- ``geometry_msgs/PoseArray`` (decode and encode), the stance and the CoM queries;
- ``sensor_msgs/PointCloud2`` with the node's fixed result layout (encode and decode);
- ``geometry_msgs/PolygonStamped`` (encode), the support polygon of each new stance.

Wire format: the ROS 2 default, plain CDR (XCDR1) behind a 4-byte encapsulation header
(``00 01`` little endian, ``00 00`` big endian). Every primitive is aligned to its size,
counted from the end of the encapsulation header. Strings are a uint32 length that
includes the terminating NUL, then the bytes. Padding bytes are written as zeros (rclpy
leaves them uninitialized; any value is valid on the wire).

Everything here raises :class:`CdrError` (a ``ValueError``) on truncated or inconsistent
bytes, never anything else, so callers can catch one type.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..query import Answer, Query
from .result_writer import (
    FIELD_OFFSETS,
    FORCE_MARGIN_OFFSET,
    POINT_STEP,
    POINT_STEP_WITH_FORCE_MARGIN,
    POSE_BYTES,
)

ENCAPSULATION_LE = b"\x00\x01\x00\x00"
ENCAPSULATION_BE = b"\x00\x00\x00\x00"
_PAYLOAD = 4  # alignment is counted from the end of the encapsulation header

#: Result point layout: (name, offset [bytes], PointField datatype, numpy dtype), the
#: offsets and the step those of the C writer (_result_writer.c, which exports them).
#: Every member sits on an offset that is a multiple of its size, so a C++ reader can
#: overlay the plain struct of msg_defs/EquilibriumResult.msg (48 bytes, no packing
#: pragma): x y z equilibrium status, 2 padding bytes, stance_sec, margin, stance_nanosec,
#: 4 padding bytes. The offsets of the first six fields are those of the 40-byte layout
#: before the stance fields were added.
RESULT_FIELDS = tuple((name, FIELD_OFFSETS[name], datatype, dtype) for name, datatype, dtype in (
    ("x", 8, "<f8"), ("y", 8, "<f8"), ("z", 8, "<f8"), ("equilibrium", 2, "u1"),
    ("margin", 8, "<f8"), ("status", 2, "u1"), ("stance_sec", 6, "<u4"),
    ("stance_nanosec", 6, "<u4")))
RESULT_POINT_STEP = POINT_STEP  # [bytes], 48
RESULT_DTYPE = np.dtype({"names": [f[0] for f in RESULT_FIELDS],
                         "formats": [f[3] for f in RESULT_FIELDS],
                         "offsets": [f[1] for f in RESULT_FIELDS],
                         "itemsize": RESULT_POINT_STEP})
#: ``report_force_margin``: the same points plus force_margin float64 [N] at byte 48
#: (every other field keeps its offset; a reader by name finds the new one)
FORCE_MARGIN_FIELD = ("force_margin", FORCE_MARGIN_OFFSET, 8, "<f8")
RESULT_FIELDS_WITH_FORCE_MARGIN = RESULT_FIELDS + (FORCE_MARGIN_FIELD,)
RESULT_POINT_STEP_WITH_FORCE_MARGIN = POINT_STEP_WITH_FORCE_MARGIN  # [bytes], 56
RESULT_DTYPE_WITH_FORCE_MARGIN = np.dtype({
    "names": [f[0] for f in RESULT_FIELDS_WITH_FORCE_MARGIN],
    "formats": [f[3] for f in RESULT_FIELDS_WITH_FORCE_MARGIN],
    "offsets": [f[1] for f in RESULT_FIELDS_WITH_FORCE_MARGIN],
    "itemsize": RESULT_POINT_STEP_WITH_FORCE_MARGIN})
_POSE_DOUBLES = POSE_BYTES // 8  # position x y z, orientation x y z w
_MAX_FRAME_ID = 1 << 16  # longer frame ids mean garbage bytes, not a frame name


class CdrError(ValueError):
    """Serialized bytes that are not a valid message of the expected type."""


class Header(NamedTuple):
    """``std_msgs/Header``: stamp (sec, nanosec) and frame_id. A named tuple, not a
    frozen dataclass: every query makes one, and a dataclass costs ~3x more to make."""

    sec: int = 0
    nanosec: int = 0
    frame_id: str = ""

    @property
    def stamp_ns(self) -> int:
        """The stamp as integer nanoseconds."""
        return self.sec * 1_000_000_000 + self.nanosec


@dataclass(frozen=True)
class PoseArrayView:
    """A decoded ``PoseArray``.

    Attributes:
        header: the message header.
        poses: (n, 7) float64 ``[px, py, pz, qx, qy, qz, qw]`` (position [m], quaternion).
        header_bytes: the header exactly as serialized (encapsulation included), so a reply
            can copy it without re-encoding.
    """

    header: Header
    poses: np.ndarray
    header_bytes: bytes

    @property
    def positions(self) -> np.ndarray:
        """(n, 3) positions [m]."""
        return self.poses[:, :3]

    @property
    def orientations(self) -> np.ndarray:
        """(n, 4) quaternions ``[x, y, z, w]`` (not normalized)."""
        return self.poses[:, 3:]

    @property
    def query(self) -> Query:
        """The poses read as a static CoM query (``~/query``): positions only."""
        return Query(self.positions)


def _align(offset: int, size: int) -> int:
    """Next offset >= ``offset`` aligned to ``size`` relative to the payload start."""
    return offset + (-(offset - _PAYLOAD)) % size


def _endianness(data: bytes) -> str:
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise CdrError(f"expected serialized bytes, got {type(data).__name__}")
    if len(data) < _PAYLOAD:
        raise CdrError(f"{len(data)} bytes: shorter than the encapsulation header")
    head = bytes(data[:2])
    if head == ENCAPSULATION_LE[:2]:
        return "<"
    if head == ENCAPSULATION_BE[:2]:
        return ">"
    raise CdrError(f"unsupported CDR encapsulation {head.hex()}")


def _read_u32(data: bytes, offset: int, order: str) -> tuple[int, int]:
    offset = _align(offset, 4)
    if offset + 4 > len(data):
        raise CdrError(f"truncated at byte {offset} (need a uint32)")
    return struct.unpack_from(order + "I", data, offset)[0], offset + 4


def _read_string(data: bytes, offset: int, order: str) -> tuple[str, int]:
    length, offset = _read_u32(data, offset, order)
    if length == 0:  # some writers send 0 for the empty string
        return "", offset
    if length > _MAX_FRAME_ID or offset + length > len(data):
        raise CdrError(f"string of {length} bytes at byte {offset} exceeds the message")
    raw = bytes(data[offset:offset + length - 1])
    try:
        return raw.decode("utf-8"), offset + length
    except UnicodeDecodeError as error:
        raise CdrError(f"string at byte {offset} is not UTF-8 ({error})") from None


def decode_header(data: bytes) -> tuple[Header, int, str]:
    """Read the leading ``std_msgs/Header`` of a message.

    Returns:
        (header, offset just past it, byte order ``"<"`` or ``">"``).
    """
    order = _endianness(data)
    if len(data) < _PAYLOAD + 8:
        raise CdrError(f"{len(data)} bytes: truncated header stamp")
    sec, nanosec = struct.unpack_from(order + "iI", data, _PAYLOAD)
    frame_id, offset = _read_string(data, _PAYLOAD + 8, order)
    return Header(sec, nanosec, frame_id), offset, order


class PoseArrayLayout(NamedTuple):
    """Where the poses of a serialized ``PoseArray`` are, without reading them (a named
    tuple: one per query).

    Attributes:
        header: the message header; header_bytes: as :attr:`PoseArrayView.header_bytes`.
        offset: byte offset of the first pose (7 float64 each); count: poses.
        big_endian: the message's byte order.
    """

    header: Header
    header_bytes: bytes
    offset: int
    count: int
    big_endian: bool


def locate_poses(data: bytes) -> PoseArrayLayout:
    """The header of serialized ``PoseArray`` bytes and where its poses lie.

    Raises:
        CdrError for truncated bytes, a pose count that does not match the size, or an
        unknown encapsulation.
    """
    header, offset, order = decode_header(data)
    little_endian = order == "<" and struct.unpack_from("<I", data, _PAYLOAD + 8)[0] > 0
    # a reply copies these bytes, so they must be what encode_header would write
    header_bytes = bytes(data[:offset]) if little_endian else encode_header(header)
    count, offset = _read_u32(data, offset, order)
    if count:
        offset = _align(offset, 8)
        size = count * _POSE_DOUBLES * 8
        if offset + size > len(data):
            raise CdrError(f"{count} poses need {offset + size} bytes, got {len(data)}")
    return PoseArrayLayout(header, header_bytes, offset, count, order == ">")


def positions_in_place(data: bytes, layout: PoseArrayLayout) -> np.ndarray:
    """The (n, 3) positions [m] of serialized PoseArray bytes located by
    :func:`locate_poses`, a read-only view on ``data`` (no copy; the values of
    decode_pose_array(data).positions)."""
    order = ">" if layout.big_endian else "<"
    poses = np.frombuffer(data, dtype=order + "f8", count=layout.count * _POSE_DOUBLES,
                          offset=layout.offset if layout.count else 0)
    return poses.reshape(layout.count, _POSE_DOUBLES)[:, :3]


def decode_pose_array(data: bytes) -> PoseArrayView:
    """Decode serialized ``geometry_msgs/PoseArray`` bytes.

    Raises:
        CdrError for truncated bytes, a pose count that does not match the size, or an
        unknown encapsulation.
    """
    layout = locate_poses(data)
    header, header_bytes, count = layout.header, layout.header_bytes, layout.count
    if count == 0:
        return PoseArrayView(header, np.zeros((0, _POSE_DOUBLES)), header_bytes)
    order = ">" if layout.big_endian else "<"
    poses = np.frombuffer(data, dtype=order + "f8", count=count * _POSE_DOUBLES,
                          offset=layout.offset).reshape(count, _POSE_DOUBLES)
    # copy: native byte order, aligned, writable, and no reference to the DDS buffer
    return PoseArrayView(header, poses.astype(np.float64), header_bytes)


def encode_header(header: Header) -> bytes:
    """Serialize a header (encapsulation included, little endian)."""
    name = header.frame_id.encode("utf-8") + b"\x00"
    return (ENCAPSULATION_LE + struct.pack("<iII", header.sec, header.nanosec, len(name))
            + name)


def _pad(buffer_length: int, size: int) -> bytes:
    return bytes(_align(buffer_length, size) - buffer_length)


def encode_pose_array(header: Header | bytes, poses: np.ndarray) -> bytes:
    """Serialize a ``PoseArray``.

    Args:
        header: a :class:`Header`, or header bytes from :func:`encode_header` /
            :attr:`PoseArrayView.header_bytes` (little endian).
        poses: (n, 7) ``[px, py, pz, qx, qy, qz, qw]``, or (n, 3) positions (identity
            orientations are filled in).
    """
    head = encode_header(header) if isinstance(header, Header) else bytes(header)
    poses = np.asarray(poses, dtype="<f8")
    if poses.ndim != 2 or poses.shape[1] not in (3, _POSE_DOUBLES):
        raise ValueError(f"poses: expected shape (n, 7) or (n, 3), got {poses.shape}")
    if poses.shape[1] == 3:
        poses = np.hstack([poses, np.tile([0.0, 0.0, 0.0, 1.0], (poses.shape[0], 1))])
    parts = [head, _pad(len(head), 4), struct.pack("<I", poses.shape[0])]
    length = len(head) + len(parts[1]) + 4
    if poses.shape[0]:
        parts += [_pad(length, 8), np.ascontiguousarray(poses).tobytes()]
    return b"".join(parts)


def encode_polygon_stamped(header: Header, vertices: np.ndarray, height: float) -> bytes:
    """Serialize a ``geometry_msgs/PolygonStamped``: the (v, 2) ``vertices`` [m] at
    ``height`` [m], as its float32 ``Point32`` points (rounded to nearest, as rclpy's
    serializer does)."""
    head = encode_header(header)
    vertices = np.asarray(vertices, dtype=float).reshape(-1, 2)
    points = np.empty((vertices.shape[0], 3), dtype="<f4")
    points[:, :2] = vertices
    points[:, 2] = height
    return b"".join((head, _pad(len(head), 4), struct.pack("<I", vertices.shape[0]),
                     points.tobytes()))


def _result_fields_bytes(fields=RESULT_FIELDS) -> bytes:
    """The constant ``fields`` sequence of the result cloud (starts 4-aligned)."""
    parts = [struct.pack("<I", len(fields))]
    length = _PAYLOAD + 4  # any 4-aligned start gives the same bytes
    for name, offset, datatype, _ in fields:
        raw = name.encode() + b"\x00"
        block = struct.pack("<I", len(raw)) + raw
        block += _pad(length + len(block), 4) + struct.pack("<IB", offset, datatype)
        block += _pad(length + len(block), 4) + struct.pack("<I", 1)
        parts.append(block)
        length += len(block)
    return b"".join(parts)


#: The constant ``fields`` block (also for the C kernel that writes whole result clouds).
RESULT_FIELDS_BYTES = _result_fields_bytes()
RESULT_FIELDS_BYTES_WITH_FORCE_MARGIN = _result_fields_bytes(RESULT_FIELDS_WITH_FORCE_MARGIN)


def encode_result_cloud(header: Header | bytes, coms: np.ndarray, equilibrium: np.ndarray,
                        margin: np.ndarray, status: np.ndarray,
                        stance: tuple[int, int] = (0, 0),
                        force_margin: np.ndarray | None = None) -> bytes:
    """Serialize the node's result ``PointCloud2`` (height 1, width n, one point per CoM).

    Args:
        header: :class:`Header` or little-endian header bytes (copied from the query).
        coms: (n, 3) CoM positions [m], query frame.
        equilibrium: (n,) bool/uint8 verdicts.
        margin: (n,) float64 signed margins [m] (NaN when unknown).
        status: (n,) uint8 status codes (see msg_defs/EquilibriumResult.msg).
        stance: (sec, nanosec) stamp of the stance that answered, (0, 0) for none; the
            same for every point (sec is stored modulo 2^32 like a uint32).
        force_margin: None, or (n,) float64 [N] (``report_force_margin``): the points
            gain the field ``force_margin`` at byte 48 (RESULT_FIELDS_WITH_FORCE_MARGIN).
    """
    head = encode_header(header) if isinstance(header, Header) else bytes(header)
    n = len(coms)
    extended = force_margin is not None
    dtype = RESULT_DTYPE_WITH_FORCE_MARGIN if extended else RESULT_DTYPE
    step = RESULT_POINT_STEP_WITH_FORCE_MARGIN if extended else RESULT_POINT_STEP
    fields = RESULT_FIELDS_BYTES_WITH_FORCE_MARGIN if extended else RESULT_FIELDS_BYTES
    points = np.zeros(n, dtype=dtype)
    if n:
        coms = np.asarray(coms, dtype=float).reshape(n, 3)
        points["x"], points["y"], points["z"] = coms[:, 0], coms[:, 1], coms[:, 2]
        points["equilibrium"] = equilibrium
        points["margin"] = margin
        points["status"] = status
        points["stance_sec"] = stance[0] & 0xFFFFFFFF
        points["stance_nanosec"] = stance[1] & 0xFFFFFFFF
        if extended:
            points["force_margin"] = force_margin
    is_dense = bool(n == 0 or not np.any(points["status"]))
    return b"".join((
        head, _pad(len(head), 4), struct.pack("<II", 1, n), fields,
        struct.pack("<?xxxIII", False, step, step * n, step * n),
        points.tobytes(), struct.pack("<?", is_dense)))


def encode_answer(header: Header | bytes, query: Query, answer: Answer) -> bytes:
    """The result cloud of ``answer`` to ``query`` (:func:`encode_result_cloud`)."""
    return encode_result_cloud(header, query.coms, answer.equilibrium, answer.margin,
                               answer.status, answer.stance, answer.force_margin)


@dataclass(frozen=True)
class ResultCloud:
    """A decoded result cloud: header and an (n,) structured array of RESULT_DTYPE (or
    RESULT_DTYPE_WITH_FORCE_MARGIN when the node reports force margins)."""

    header: Header
    points: np.ndarray


def decode_result_cloud(data: bytes) -> ResultCloud:
    """Decode a result ``PointCloud2`` produced by :func:`encode_result_cloud`.

    The ``fields`` are read and checked against the node's layout, so a cloud from
    another publisher with a different layout raises :class:`CdrError`.
    """
    header, offset, order = decode_header(data)
    height, offset = _read_u32(data, offset, order)
    width, offset = _read_u32(data, offset, order)
    count, offset = _read_u32(data, offset, order)
    fields = []
    for _ in range(min(count, 64)):
        name, offset = _read_string(data, offset, order)
        field_offset, offset = _read_u32(data, offset, order)
        if offset >= len(data):
            raise CdrError("truncated PointField")
        datatype = data[offset]
        field_count, offset = _read_u32(data, offset + 1, order)
        fields.append((name, field_offset, datatype))
    if fields == [f[:3] for f in RESULT_FIELDS] and order == "<":
        dtype, step = RESULT_DTYPE, RESULT_POINT_STEP
    elif fields == [f[:3] for f in RESULT_FIELDS_WITH_FORCE_MARGIN] and order == "<":
        dtype, step = RESULT_DTYPE_WITH_FORCE_MARGIN, RESULT_POINT_STEP_WITH_FORCE_MARGIN
    else:
        raise CdrError(f"not an equilibrium result layout: {fields}")
    if offset + 1 > len(data):
        raise CdrError("truncated after fields")
    offset += 1  # is_bigendian
    point_step, offset = _read_u32(data, offset, order)
    _row_step, offset = _read_u32(data, offset, order)
    size, offset = _read_u32(data, offset, order)
    n = height * width
    if point_step != step or size != n * point_step or offset + size > len(data):
        raise CdrError(f"data of {size} bytes does not hold {n} points of {point_step}")
    if offset + size + 1 > len(data):
        raise CdrError("truncated: no is_dense byte after the data")
    points = np.frombuffer(data, dtype=dtype, count=n, offset=offset).copy()
    return ResultCloud(header, points)


# ---------------------------------------------------------------- CoM trajectories

_TRANSFORM_DOUBLES = 7   # translation x y z, rotation x y z w
_TWIST_DOUBLES = 6       # linear x y z, angular x y z
#: the least a MultiDOFJointTrajectoryPoint takes on the wire: three sequence lengths and
#: a Duration (bounds the point count before any point is read)
_MIN_POINT_BYTES = 3 * 4 + 8


@dataclass(frozen=True)
class TrajectoryView:
    """A decoded ``trajectory_msgs/MultiDOFJointTrajectory`` read as a CoM trajectory.

    Attributes:
        header: the message header; header_bytes: as :attr:`PoseArrayView.header_bytes`.
        coms: (n, 3) float64, ``points[i].transforms[0].translation`` [m]; NaN where a
            point has no transform.
        accelerations: (n, 3) float64, ``points[i].accelerations[0].linear`` [m/s^2];
            zero where a point has no acceleration.
        joint_names: the message's joint names (not used by the node).
    """

    header: Header
    header_bytes: bytes
    coms: np.ndarray
    accelerations: np.ndarray
    joint_names: tuple[str, ...] = ()

    @property
    def query(self) -> Query:
        """The trajectory read as a CoM query with one acceleration per point."""
        return Query(self.coms, self.accelerations)


def _sequence_start(data: bytes, offset: int, order: str, element_bytes: int,
                    what: str) -> tuple[int, int]:
    """(count, offset of the first element) of a sequence of 8-aligned elements of
    ``element_bytes``; CdrError when the bytes cannot hold them."""
    count, offset = _read_u32(data, offset, order)
    if count:
        offset = _align(offset, 8)
        if offset + count * element_bytes > len(data):
            raise CdrError(f"{count} {what} need {offset + count * element_bytes} bytes, "
                           f"got {len(data)}")
    return count, offset


def decode_multidof_trajectory(data: bytes) -> TrajectoryView:
    """Decode serialized ``trajectory_msgs/MultiDOFJointTrajectory`` bytes.

    Layout (plain CDR): Header; string[] joint_names; MultiDOFJointTrajectoryPoint[]
    points, each: Transform[] transforms (7 float64), Twist[] velocities (6 float64),
    Twist[] accelerations (6 float64), builtin_interfaces/Duration time_from_start
    (int32 sec, uint32 nanosec).

    Raises:
        CdrError for truncated bytes, lengths that do not fit the message, or an unknown
        encapsulation.
    """
    header, offset, order = decode_header(data)
    little_endian = order == "<" and struct.unpack_from("<I", data, _PAYLOAD + 8)[0] > 0
    header_bytes = bytes(data[:offset]) if little_endian else encode_header(header)
    names_count, offset = _read_u32(data, offset, order)
    if names_count * 4 > len(data) - offset:
        raise CdrError(f"{names_count} joint names cannot fit in {len(data)} bytes")
    names = []
    for _ in range(names_count):
        name, offset = _read_string(data, offset, order)
        names.append(name)
    count, offset = _read_u32(data, offset, order)
    if count * _MIN_POINT_BYTES > len(data) - offset:
        raise CdrError(f"{count} trajectory points cannot fit in {len(data)} bytes")
    coms = np.full((count, 3), np.nan)
    accelerations = np.zeros((count, 3))
    i = 0
    while i < count:
        start = offset
        offset, layout = _read_point(data, offset, order, i, coms, accelerations)
        i += 1
        if i == 2 and count > 2:     # the points after the first usually repeat a layout
            rest = _repeated_points(data, start, offset - start, layout, count - 1, order)
            if rest is not None:
                coms[1:], accelerations[1:] = rest
                break
    return TrajectoryView(header, header_bytes, coms, accelerations, tuple(names))


def _read_point(data: bytes, offset: int, order: str, i: int, coms: np.ndarray,
                accelerations: np.ndarray) -> tuple[int, tuple[int, ...]]:
    """Read trajectory point i at ``offset`` into coms[i] and accelerations[i]. Returns
    the offset after it and its layout: the three sequence lengths and where the
    translation and the linear acceleration sit, relative to ``offset``."""
    start = offset
    transforms, at_com, offset = _point_sequence(data, offset, order, _TRANSFORM_DOUBLES,
                                                 "transforms", start, coms, i)
    velocities_at = _align(offset, 4) - start
    velocities, _, offset = _point_sequence(data, offset, order, _TWIST_DOUBLES,
                                            "velocities", start, None, i)
    moving_at = _align(offset, 4) - start
    moving, at_acceleration, offset = _point_sequence(data, offset, order, _TWIST_DOUBLES,
                                                      "accelerations", start, accelerations, i)
    offset = _align(offset, 4)
    if offset + 8 > len(data):
        raise CdrError(f"truncated at byte {offset} (point {i}'s time_from_start)")
    return offset + 8, (transforms, velocities, moving, _align(start, 4) - start,
                        velocities_at, moving_at, at_com, at_acceleration)


def _point_sequence(data: bytes, offset: int, order: str, element_doubles: int, what: str,
                    start: int, out: np.ndarray | None, i: int) -> tuple[int, int, int]:
    """Read one sequence of a trajectory point (transforms, velocities or accelerations,
    elements of ``element_doubles`` float64) at ``offset``. When ``out`` is given and the
    sequence is not empty, its first element's first three float64 (the translation, or
    the linear part of the twist) go to out[i]. Returns (length, where those three sit
    relative to ``start``, or -1 when not read, the offset after the sequence)."""
    length, offset = _sequence_start(data, offset, order, 8 * element_doubles, what)
    at = -1
    if length and out is not None:
        out[i] = struct.unpack_from(order + "3d", data, offset)
        at = offset - start
    return length, at, offset + length * 8 * element_doubles


def _repeated_points(data: bytes, start: int, stride: int, layout: tuple[int, ...],
                     count: int, order: str):
    """The CoMs and accelerations (count, 3) of ``count`` points from ``start`` when each
    repeats the layout of the first of them (same sequence lengths, ``stride`` bytes
    apart, a multiple of 8 so that the padding repeats too), read in a few array
    operations; None when they do not (then they are read one by one)."""
    transforms, velocities, moving, *where, at_com, at_acceleration = layout
    if stride % 8 or start + count * stride > len(data):
        return None
    lengths = {where[0]: transforms, where[1]: velocities, where[2]: moving}
    for at, length in lengths.items():
        found = np.ndarray((count,), order + "u4", buffer=data, offset=start + at,
                           strides=(stride,))
        if (found != length).any():
            return None
    coms = np.full((count, 3), np.nan)
    accelerations = np.zeros((count, 3))
    if at_com >= 0:
        coms[:] = np.ndarray((count, 3), order + "f8", buffer=data, offset=start + at_com,
                             strides=(stride, 8))
    if at_acceleration >= 0:
        accelerations[:] = np.ndarray((count, 3), order + "f8", buffer=data,
                                      offset=start + at_acceleration, strides=(stride, 8))
    return coms, accelerations


def encode_multidof_trajectory(header: Header | bytes, coms: np.ndarray,
                               accelerations: np.ndarray | None = None,
                               times: np.ndarray | None = None,
                               joint_name: str = "com") -> bytes:
    """Serialize a CoM trajectory as ``MultiDOFJointTrajectory`` (one joint, one
    transform per point with identity rotation, no velocities, one acceleration per
    point when ``accelerations`` is given), as rclpy would (zero padding).

    Args:
        header: a :class:`Header`, or little-endian header bytes.
        coms: (n, 3) CoM positions [m]; accelerations: (n, 3) [m/s^2] or None.
        times: (n,) time_from_start [s] (default 0.01 s apart).
    """
    head = encode_header(header) if isinstance(header, Header) else bytes(header)
    coms = np.asarray(coms, dtype=float).reshape(-1, 3)
    n = coms.shape[0]
    times = np.arange(n) * 0.01 if times is None else np.asarray(times, dtype=float)
    name = joint_name.encode("utf-8") + b"\x00"
    parts = [head]
    length = len(head)

    def put(block: bytes, alignment: int) -> None:
        nonlocal length
        pad = _pad(length, alignment)
        parts.extend((pad, block))
        length += len(pad) + len(block)

    put(struct.pack("<II", 1, len(name)) + name, 4)
    put(struct.pack("<I", n), 4)
    for i in range(n):
        put(struct.pack("<I", 1), 4)
        put(struct.pack("<7d", *coms[i], 0.0, 0.0, 0.0, 1.0), 8)
        put(struct.pack("<I", 0), 4)
        if accelerations is None:
            put(struct.pack("<I", 0), 4)
        else:
            put(struct.pack("<I", 1), 4)
            put(struct.pack("<6d", *np.asarray(accelerations[i], dtype=float), 0.0, 0.0, 0.0),
                8)
        seconds = int(np.floor(times[i]))
        put(struct.pack("<iI", seconds, int(round((times[i] - seconds) * 1e9)) % 1_000_000_000),
            4)
    return b"".join(parts)
