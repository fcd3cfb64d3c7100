"""The node's CoM trajectories in (``~/query_trajectory``), in C (``_trajectory_reader.c``).

Decoding a 100-point MultiDOFJointTrajectory with cdr.decode_multidof_trajectory costs
~45 us of Python per message (a header, a joint name, the first points read with
struct, then strided numpy views); :func:`read_trajectory` reads the same values in one C
call of a few microseconds. It answers exactly what cdr.py answers (the same bytes
copied, no arithmetic: test/test_ros_trajectory_reader.py holds it to cdr.py, on hostile
bytes too), and leaves to cdr.py whatever that reads differently or refuses (big-endian
bytes, a header cdr.encode_header would not write back, non-ASCII names, malformed
messages), so the errors the node logs are cdr.py's.
"""
from __future__ import annotations

import numpy as np

from . import _trajectory_reader, cdr


def read_trajectory(data: bytes) -> cdr.TrajectoryView:
    """``cdr.decode_multidof_trajectory(data)``, its usual case read in C.

    Raises:
        cdr.CdrError as cdr.decode_multidof_trajectory does (it reads whatever the C call
        leaves).
    """
    read = _trajectory_reader.read_trajectory(data)
    if read is None:
        return cdr.decode_multidof_trajectory(data)
    sec, nanosec, frame_id, header_end, names, values = read
    flat = np.frombuffer(values)          # a bytearray: writable, owned by the arrays
    count = len(flat) // 6
    return cdr.TrajectoryView(cdr.Header(sec, nanosec, frame_id), bytes(data[:header_end]),
                              flat[:3 * count].reshape(count, 3),
                              flat[3 * count:].reshape(count, 3), names)
