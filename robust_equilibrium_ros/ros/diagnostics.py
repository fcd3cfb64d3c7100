"""The node's /diagnostics, published as serialized bytes (no rclpy message objects).

A status of ~45 key/value pairs built as diagnostic_msgs objects and serialized by rclpy
cost ~0.4 ms of CPU per publication (KeyValue objects ~40 us, rclpy's conversion ~50 us,
numpy's percentile over the latency window ~100 us); written here it costs a fraction of
that, with the same content. No rclpy import: the bytes are tested against rclpy's own
serializer (test_ros_diagnostics.py).

Wire format (CDR, little endian, alignment counted from the end of the encapsulation):
diagnostic_msgs/DiagnosticArray = std_msgs/Header header, DiagnosticStatus[] status;
DiagnosticStatus = byte level, string name, string message, string hardware_id,
KeyValue[] values; KeyValue = string key, string value.
"""
from __future__ import annotations

import math
import struct
from typing import Iterable, NamedTuple

import numpy as np

from .cdr import ENCAPSULATION_LE

#: DiagnosticStatus levels (diagnostic_msgs/DiagnosticStatus.msg)
OK, WARN, ERROR, STALE = 0, 1, 2, 3

class Status(NamedTuple):
    """One DiagnosticStatus: level (OK, WARN, ERROR, STALE), name, message, hardware_id,
    and its (key, value) string pairs in order."""

    level: int
    name: str
    message: str
    hardware_id: str
    values: list[tuple[str, str]]


_U32 = struct.Struct("<I").pack
_PADDING = (b"", b"\x00\x00\x00", b"\x00\x00", b"\x00")  # by length % 4


def _put_string(out: bytearray, text: str) -> None:
    """A CDR string at the end of ``out``: the uint32 length (NUL included) 4-aligned,
    the UTF-8 bytes, the NUL. The payload starts at byte 4, so alignment from it is
    alignment of len(out)."""
    data = text.encode("utf-8")
    out += _PADDING[len(out) % 4]
    out += _U32(len(data) + 1)
    out += data
    out += b"\x00"


def encode_diagnostic_array(sec: int, nanosec: int, statuses: Iterable[Status],
                            frame_id: str = "") -> bytes:
    """A serialized diagnostic_msgs/DiagnosticArray stamped (sec, nanosec)."""
    out = bytearray(ENCAPSULATION_LE)
    out += struct.pack("<iI", sec, nanosec)
    _put_string(out, frame_id)
    statuses = list(statuses)
    out += _PADDING[len(out) % 4]
    out += _U32(len(statuses))
    for status in statuses:
        out.append(status.level)   # a byte: no alignment
        _put_string(out, status.name)
        _put_string(out, status.message)
        _put_string(out, status.hardware_id)
        out += _PADDING[len(out) % 4]
        out += _U32(len(status.values))
        for key, value in status.values:
            _put_string(out, key)
            _put_string(out, value)
    return bytes(out)


def latency_percentiles(seconds: np.ndarray) -> tuple[float, float, float]:
    """(p50, p99, max) [ms] of the finite entries of ``seconds`` (the latency window;
    NaN marks an unused slot), the values np.percentile(..., [50, 99]) gives (its
    default linear interpolation, the same operations), from one partial sort; NaN for
    all three when there is none."""
    values = seconds[np.isfinite(seconds)] * 1e3
    n = len(values)
    if n == 0:
        return math.nan, math.nan, math.nan
    wanted = [(n - 1) * 0.5, (n - 1) * 0.99]   # numpy's virtual indices, q / 100
    below = [min(max(math.floor(v), 0), n - 1) for v in wanted]
    kth = sorted({b for b in below} | {min(b + 1, n - 1) for b in below} | {n - 1})
    values.partition(kth)
    p50, p99 = (_lerp(float(values[b]), float(values[min(b + 1, n - 1)]), v - b)
                for v, b in zip(wanted, below))
    return p50, p99, float(values[n - 1])


def _lerp(a: float, b: float, t: float) -> float:
    """numpy's _lerp: a + (b - a) t, written from b's side for t >= 0.5."""
    difference = b - a
    return b - difference * (1 - t) if t >= 0.5 else a + difference * t
