"""The node's result cloud for a serialized CoM query, in one C call (``_result_writer.c``,
the ros layer's own C extension: the core's C measures distances and knows nothing of the
ROS wire format).

The C module also exports the point layout it writes (``POINT_STEP``, ``FIELD_OFFSETS``,
``POSE_BYTES``, ``STATUS_INVALID_COM``, ``FORCE_MARGIN_OFFSET``,
``POINT_STEP_WITH_FORCE_MARGIN``); cdr.py builds its field table from these, so the
layout is written down once.

:func:`query_answerer` is the node's hot path: the same answer for a whole serialized query,
the stance's region checked and laid out once, the message's header read in C.
"""
from __future__ import annotations

import sys

import numpy as np

from . import _result_writer

#: [bytes] one result point (msg_defs/EquilibriumResult.msg)
POINT_STEP: int = _result_writer.POINT_STEP
#: [bytes] each result field's offset in a point, by name
FIELD_OFFSETS: dict[str, int] = dict(_result_writer.FIELD_OFFSETS)
#: [bytes] one geometry_msgs/Pose of the query (7 float64)
POSE_BYTES: int = _result_writer.POSE_BYTES
#: [bytes] one CoM (x, y, z float64): the stride of a Query's (n, 3) array
COM_BYTES: int = _result_writer.COM_BYTES
#: the point status the writer gives a CoM with a NaN or inf coordinate
STATUS_INVALID_COM: int = _result_writer.STATUS_INVALID_COM
#: [bytes] ``report_force_margin``: force_margin float64 [N] in a point of this step
FORCE_MARGIN_OFFSET: int = _result_writer.FORCE_MARGIN_OFFSET
POINT_STEP_WITH_FORCE_MARGIN: int = _result_writer.POINT_STEP_WITH_FORCE_MARGIN


def answer_query(query: bytes, poses_offset: int, count: int, big_endian: bool,
                 head: bytes, fields: bytes, region: tuple, tolerance: float,
                 stance: tuple[int, int], stride: int = POSE_BYTES,
                 force_margins: np.ndarray | None = None) -> tuple[bytes, int]:
    """The serialized result cloud for a serialized CoM query, in one C call.

    Args:
        query: the buffer that holds the CoMs: a serialized PoseArray, or a Query's (n, 3)
            float64 array (:func:`answer_coms`); poses_offset, count, big_endian: where its
            CoMs are (cdr.locate_poses); stride: [bytes] from one CoM to the next (a
            PoseArray's poses: POSE_BYTES).
        head: the query's header bytes (copied into the result); fields: the result's
            constant PointField block (cdr.RESULT_FIELDS_BYTES).
        region: SupportPolygon.distance_tables(): (rows, pieces, aligned, region code).
        tolerance: [m] a CoM this close outside still counts as in equilibrium.
        stance: (sec, nanosec) of the stance that answers.
        force_margins: None, or ``report_force_margin``'s (count,) float64 [N] (NaN where
            not answered): the points are then POINT_STEP_WITH_FORCE_MARGIN bytes with
            force_margin at FORCE_MARGIN_OFFSET (NaN for an invalid CoM), and ``fields``
            must be cdr.RESULT_FIELDS_BYTES_WITH_FORCE_MARGIN. The C writer refuses any
            other length or dtype (ValueError naming force_margins).
    Returns:
        (result bytes, how many CoMs had a NaN or inf coordinate: status
        STATUS_INVALID_COM).
    """
    rows, pieces, aligned, code = region
    return _result_writer.answer_query(query, poses_offset, count, big_endian, head, fields,
                                       rows, pieces, aligned, code, tolerance,
                                       stance[0] & 0xFFFFFFFF, stance[1] & 0xFFFFFFFF,
                                       int(stride), force_margins)


def answer_coms(coms: np.ndarray, head: bytes, fields: bytes, region: tuple,
                tolerance: float, stance: tuple[int, int],
                force_margins: np.ndarray | None = None) -> tuple[bytes, int]:
    """:func:`answer_query` for CoMs already decoded: a Query's (n, 3) float64 array [m]
    (a trajectory's), read in place when it is C-contiguous and native."""
    coms = np.ascontiguousarray(coms, dtype=np.float64)
    if coms.ndim != 2 or coms.shape[1] != 3:
        raise ValueError(f"coms: expected shape (n, 3), got {coms.shape}")
    return answer_query(coms, 0, coms.shape[0], sys.byteorder == "big", head, fields, region,
                        tolerance, stance, stride=COM_BYTES, force_margins=force_margins)


def query_answerer(region: tuple, tolerance: float, stance: tuple[int, int], fields: bytes,
                   frame_id: str, max_count: int):
    """``answerer(message) -> None or (result, count, invalid)``: :func:`answer_query` of a
    whole serialized CoM query (PoseArray) on one stance, in one C call per message.

    The answerer takes a little-endian message whose header is as cdr.encode_header
    writes it (no encapsulation options, an ASCII frame_id with its NUL), in the stance's
    ``frame_id``, with 1 to ``max_count`` poses: its result is answer_query's for the
    message's header bytes, poses and these arguments, and count its CoMs. Every other
    message gives None (the caller's general path decides: another frame, no CoM, too
    many, big endian, undecodable). None instead of an answerer when ``frame_id`` is not
    ASCII (no message then passes that test).
    """
    try:
        name = frame_id.encode("ascii")
    except UnicodeEncodeError:
        return None
    if b"\0" in name:
        return None
    rows, pieces, aligned, code = region
    return _result_writer.QueryAnswerer(rows, pieces, aligned, code, tolerance,
                                        stance[0] & 0xFFFFFFFF, stance[1] & 0xFFFFFFFF,
                                        fields, name, max_count)
