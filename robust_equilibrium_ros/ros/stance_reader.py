"""The stance message in (and a query's header), its support polygon out, in C
(``_stance_reader.c``).

A new stance is on the node's single thread between two queries, so its cost is a
query's delay. Decoding the PoseArray (cdr.py) and turning its quaternions into contact
frames (conversions.py) in numpy cost ~150 us of CPU paced (benchmarks/results/
node_stance.md); :func:`read_contacts` does both in one C call that reads the message's
bytes, and :func:`polygon_stamped` writes the polygon's message. Both answer exactly what
the numpy code answers (test/test_ros_stance_reader.py holds them to it, on hostile bytes
too); :func:`read_contacts` answers None for whatever it leaves to that code (big-endian
or malformed bytes, NaN or inf, zero quaternions, no pose), which raises the errors the
node logs. :func:`locate_poses` finds a CoM query's header and poses (cdr.locate_poses:
~13 us of Python per query) the same way.
"""
from __future__ import annotations

import numpy as np

from ..lazy import lazy
from . import _stance_reader, cdr

#: more contacts than this go the numpy way
MAX_CONTACTS: int = _stance_reader.MAX_CONTACTS


class ContactsMessage:
    """A stance message read by :func:`read_contacts`.

    Attributes:
        header: its header; header_bytes: the header serialized (encapsulation included),
            the very bytes ``cdr.encode_header(header)`` writes.
        poses: (k, 7) ``[px, py, pz, qx, qy, qz, qw]`` as received (cdr.decode_pose_array).
        points (k, 3) [m], normals (k, 3), tangents (k, 3): conversions.contact_frames(poses)
            (normal = the orientation's z axis, tangent t1 = its x axis, in the message's
            frame).
        same_poses: the poses equal ``previous`` value for value (np.array_equal).
        frames_key: :func:`frames_key` of points, normals, tangents (the model cache's key
            of the stance, cache.py; methods/direct.build_from_frames builds from it).
        lowest_z: [m] the lowest contact point's z (``points[:, 2].min()``).
        count: k; values: the bytearray the four arrays are views of (poses, points,
            normals, tangents, one table after the other), which ``read_contacts`` also
            takes as ``previous``.

    The four arrays are writable views of ``values``, made when first read: a new
    stance's model is built from ``frames_key`` alone, so most are never made.
    """

    header: cdr.Header
    header_bytes: bytes
    same_poses: bool
    frames_key: bytes
    lowest_z: float
    count: int
    values: bytearray

    @lazy
    def poses(self) -> np.ndarray:
        return _ndarray((self.count, 7), _FLOAT64, self.values)

    @lazy
    def points(self) -> np.ndarray:
        return _ndarray((self.count, 3), _FLOAT64, self.values, 56 * self.count)

    @lazy
    def normals(self) -> np.ndarray:
        return _ndarray((self.count, 3), _FLOAT64, self.values, 80 * self.count)

    @lazy
    def tangents(self) -> np.ndarray:
        return _ndarray((self.count, 3), _FLOAT64, self.values, 104 * self.count)


def frames_key(points: np.ndarray, normals: np.ndarray, tangents: np.ndarray) -> bytes:
    """The contact frames as the model cache keys them (``ModelCache.frames_key``): the
    native float64 bytes of points, normals and tangents (k, 3), one table after the other;
    :func:`read_contacts` writes the same bytes in C."""
    return np.concatenate((points, normals, tangents)).astype(np.float64, copy=False).tobytes()


def read_contacts(data: bytes, previous=None) -> ContactsMessage | None:
    """The serialized PoseArray ``data`` and its contact frames, or None for the numpy path
    (cdr.decode_pose_array and conversions.contact_frames, which raise what is wrong).
    The node reads its stances through :func:`read_stance` (the twin filter and this read
    in one call); this is the read alone, the reference its tests hold it to.

    Args:
        data: the serialized message.
        previous: None, the (n, 7) float64 C-contiguous poses to compare with (the
            active stance's), or an earlier answer's ``values`` (its poses).
    """
    read = _stance_reader.read_contacts(data, previous)
    if read is None:
        return None
    message = _new(ContactsMessage)
    state = message.__dict__          # item stores: the cheapest way in
    state["header"] = _new_tuple(cdr.Header, read[:3])
    state["header_bytes"] = read[3]
    state["same_poses"] = read[4]
    values = state["values"] = read[5]
    state["frames_key"] = read[6]
    state["lowest_z"] = read[7]
    state["count"] = len(values) >> 7      # 16 float64 per pose
    return message


#: read_stance(data, previous, seen, source, now, window, capacity) -> TWIN, None or the
#: tuple read_contacts reads (sec, nanosec, frame_id, header_bytes, same, values, key,
#: lowest_z): the node's stance intake in one C call, engine.TwinFilter.is_twin on its
#: table ``seen`` (the same verdict and updates; test_ros_stance_reader holds the two to
#: each other), then, for a message that is no twin, read_contacts (``data``: bytes)
read_stance = _stance_reader.read_stance
#: read_stance's answer for a twin
TWIN = _stance_reader.TWIN

_ndarray, _FLOAT64 = np.ndarray, np.dtype(np.float64)
_new, _new_tuple = object.__new__, tuple.__new__


def locate_poses(data: bytes) -> cdr.PoseArrayLayout:
    """``cdr.locate_poses(data)`` (a CoM query's header and where its poses lie), its
    usual case (little endian, an ASCII frame_id) read in C.

    Raises:
        cdr.CdrError as cdr.locate_poses does (it reads whatever the C call leaves).
    """
    located = _stance_reader.locate_poses(data)
    if located is None:
        return cdr.locate_poses(data)
    sec, nanosec, frame_id, header_end, offset, count = located
    return cdr.PoseArrayLayout(cdr.Header(sec, nanosec, frame_id), bytes(data[:header_end]),
                               offset, count, False)


def polygon_stamped(header_bytes: bytes, vertices: np.ndarray, height: float) -> bytes:
    """``cdr.encode_polygon_stamped(header, vertices, height)`` from the serialized header
    (``cdr.encode_header(header)``): the (v, 2) vertices [m] at ``height`` [m] as float32
    Point32s, in one C call."""
    vertices = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 2)
    return _stance_reader.polygon_stamped(header_bytes, vertices, float(height))


#: polygon_stamped_values(header_bytes, values, start, count, height) -> bytes:
#: :func:`polygon_stamped` of the (count, 2) vertices held as the float64 values ``start``
#: to ``start + 2 count`` of the buffer ``values`` (a tabled polygon's, read in place: no
#: array made; ValueError when they are not all inside it): the same bytes. The C
#: function itself (a new stance's polygon costs no Python frame around it).
polygon_stamped_values = _stance_reader.polygon_stamped_values
