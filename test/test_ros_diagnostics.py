"""The /diagnostics bytes the node writes itself (ros/diagnostics.py).

Specs:
- encode_diagnostic_array gives what rclpy serializes for the same DiagnosticArray: rclpy
  reads the bytes back as that message, and they are as long as rclpy's (Fast CDR leaves
  its padding bytes unwritten, so those are compared by length, not value); several
  statuses, every level, empty and non-ASCII strings, no values, a frame_id;
- latency_percentiles gives numpy's np.percentile(..., [50, 99]) and max, bit for bit,
  on the finite entries of windows of every small size, with duplicates, NaN slots and
  a full window; NaN for all three when no query was timed.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.serialization import deserialize_message, serialize_message

from robust_equilibrium_ros.ros import diagnostics


def rclpy_message(sec, nanosec, statuses, frame_id=""):
    message = DiagnosticArray()
    message.header.stamp.sec, message.header.stamp.nanosec = sec, nanosec
    message.header.frame_id = frame_id
    message.status = [DiagnosticStatus(level=bytes((s.level,)), name=s.name,
                                       message=s.message, hardware_id=s.hardware_id,
                                       values=[KeyValue(key=k, value=v) for k, v in s.values])
                      for s in statuses]
    return message


CASES = [
    (0, 0, [], ""),
    (1, 2, [diagnostics.Status(diagnostics.OK, "robust_equilibrium: equilibrium",
                               "answering", "/robust_equilibrium",
                               [("method", "pp"), ("queries", "12"), ("latency_ms_p50",
                                                                       "nan")])], ""),
    (-5, 999_999_999, [diagnostics.Status(diagnostics.WARN, "a", "", "", []),
                       diagnostics.Status(diagnostics.ERROR, "", "stance refused: \u00fcber",
                                          "h\u00e9", [("", ""), ("k" * 7, "v" * 5)]),
                       diagnostics.Status(diagnostics.STALE, "abc", "x" * 3, "y", [("z", "")])],
     "base_link"),
]


@pytest.mark.parametrize("sec, nanosec, statuses, frame_id", CASES)
def test_the_bytes_are_rclpys_serialization(sec, nanosec, statuses, frame_id):
    data = diagnostics.encode_diagnostic_array(sec, nanosec, statuses, frame_id)
    message = rclpy_message(sec, nanosec, statuses, frame_id)
    assert deserialize_message(data, DiagnosticArray) == message
    assert len(data) == len(serialize_message(message))


def test_percentiles_are_numpys():
    rng = np.random.default_rng(2)
    windows = [rng.lognormal(-9, 0.5, n) for n in list(range(1, 40)) + [101, 4096]]
    windows += [np.round(w, 6) for w in windows[:10]]            # duplicates
    holed = np.full(4096, np.nan)
    holed[:333] = rng.lognormal(-9, 0.5, 333)                    # a window still filling
    windows.append(holed)
    for window in windows:
        finite = window[np.isfinite(window)] * 1e3
        expected = np.percentile(finite, [50, 99]).tolist() + [finite.max()]
        assert diagnostics.latency_percentiles(window.copy()) == tuple(expected), len(window)
    assert all(math.isnan(v) for v in diagnostics.latency_percentiles(np.full(8, np.nan)))
