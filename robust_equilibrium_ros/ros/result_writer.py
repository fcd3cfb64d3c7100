"""The node's result cloud for a serialized CoM query, in one C call (``_result_writer.c``,
the ros layer's own C extension: the core's C measures distances and knows nothing of the
ROS wire format).

The C module also exports the point layout it writes (``POINT_STEP``, ``FIELD_OFFSETS``,
``POSE_BYTES``, ``STATUS_INVALID_COM``); cdr.py builds its field table from these, so the
layout is written down once.
"""
from __future__ import annotations

from . import _result_writer

#: [bytes] one result point (msg_defs/EquilibriumResult.msg)
POINT_STEP: int = _result_writer.POINT_STEP
#: [bytes] each result field's offset in a point, by name
FIELD_OFFSETS: dict[str, int] = dict(_result_writer.FIELD_OFFSETS)
#: [bytes] one geometry_msgs/Pose of the query (7 float64)
POSE_BYTES: int = _result_writer.POSE_BYTES
#: the point status the writer gives a CoM with a NaN or inf coordinate
STATUS_INVALID_COM: int = _result_writer.STATUS_INVALID_COM


def answer_query(query: bytes, poses_offset: int, count: int, big_endian: bool,
                 head: bytes, fields: bytes, region: tuple, tolerance: float,
                 stance: tuple[int, int]) -> tuple[bytes, int]:
    """The serialized result cloud for a serialized CoM query, in one C call.

    Args:
        query: the serialized PoseArray; poses_offset, count, big_endian: where its poses
            are (cdr.locate_poses).
        head: the query's header bytes (copied into the result); fields: the result's
            constant PointField block (cdr.RESULT_FIELDS_BYTES).
        region: SupportPolygon.distance_tables(): (rows, pieces, aligned, region code).
        tolerance: [m] a CoM this close outside still counts as in equilibrium.
        stance: (sec, nanosec) of the stance that answers.
    Returns:
        (result bytes, how many CoMs had a NaN or inf coordinate: status
        STATUS_INVALID_COM).
    """
    rows, pieces, aligned, code = region
    return _result_writer.answer_query(query, poses_offset, count, big_endian, head, fields,
                                       rows, pieces, aligned, code, tolerance,
                                       stance[0] & 0xFFFFFFFF, stance[1] & 0xFFFFFFFF)
