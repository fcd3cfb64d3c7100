"""Round trips of every CDR encoder/decoder (hypothesis) and a bounded fuzz of the decoders
(issue 5, items 2 and 3). The byte-for-byte comparison with rclpy is test_ros_cdr.py's; here:

- encode -> decode gives back the header and every number bit for bit (NaN payloads,
  infinities, -0.0 included), for any frame id, stamp and batch size;
- rclpy's serializer -> our decoder -> rclpy's deserializer agree (independent side);
- random, truncated, bit-flipped, overwritten, padded and forged byte strings make the
  decoders raise CdrError (a ValueError) or return a consistent message, never anything
  else (test/fuzzing.py; fixed seed, bounded count here; test_ros_fuzz_long.py and
  benchmarks/fuzz_decoders.py run 2e5).
"""
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from robust_equilibrium_ros.ros import cdr

import fuzzing  # test/fuzzing.py: the generator and the oracle

SETTINGS = settings(derandomize=True, deadline=None, max_examples=60, database=None)

frame_ids = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"),
                    max_size=40)
headers = st.builds(cdr.Header, st.integers(-2 ** 31, 2 ** 31 - 1), st.integers(0, 2 ** 32 - 1),
                    frame_ids)
any_float = st.floats(allow_nan=True, allow_infinity=True, width=64)
sizes = st.integers(0, 40)


def same_bits(a, b) -> bool:
    a, b = np.ascontiguousarray(a, dtype="<f8"), np.ascontiguousarray(b, dtype="<f8")
    return a.shape == b.shape and a.tobytes() == b.tobytes()


# ------------------------------------------------------------------ round trips

@SETTINGS
@given(header=headers)
def test_header_round_trip(header):
    data = cdr.encode_header(header)
    decoded, offset, order = cdr.decode_header(data)
    assert decoded == header and offset == len(data) and order == "<"


@SETTINGS
@given(header=headers, n=sizes, data=st.data())
def test_pose_array_round_trip(header, n, data):
    poses = data.draw(arrays(np.float64, (n, 7), elements=any_float))
    encoded = cdr.encode_pose_array(header, poses)
    view = cdr.decode_pose_array(encoded)
    assert view.header == header
    assert same_bits(view.poses, poses)
    assert view.poses.flags.writeable and view.poses.dtype == np.float64
    # a reply built from the copied header bytes is the same message
    assert cdr.encode_pose_array(view.header_bytes, view.poses) == encoded


@SETTINGS
@given(header=headers, n=sizes, data=st.data())
def test_positions_only_get_identity_orientations(header, n, data):
    positions = data.draw(arrays(np.float64, (n, 3), elements=st.floats(-1e6, 1e6)))
    view = cdr.decode_pose_array(cdr.encode_pose_array(header, positions))
    assert same_bits(view.positions, positions)
    np.testing.assert_array_equal(view.orientations, np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)))


@SETTINGS
@given(header=headers, n=sizes, data=st.data())
def test_result_cloud_round_trip(header, n, data):
    coms = data.draw(arrays(np.float64, (n, 3), elements=any_float))
    margin = data.draw(arrays(np.float64, (n,), elements=any_float))
    equilibrium = data.draw(arrays(np.uint8, (n,), elements=st.integers(0, 1)))
    status = data.draw(arrays(np.uint8, (n,), elements=st.integers(0, 255)))
    stance = (data.draw(st.integers(0, 2 ** 32 - 1)), data.draw(st.integers(0, 10 ** 9 - 1)))
    cloud = cdr.decode_result_cloud(cdr.encode_result_cloud(header, coms, equilibrium, margin,
                                                            status, stance))
    assert cloud.header == header and cloud.points.shape == (n,)
    assert same_bits(np.column_stack([cloud.points["x"], cloud.points["y"], cloud.points["z"]])
                     if n else np.zeros((0, 3)), coms)
    assert same_bits(cloud.points["margin"], margin)
    np.testing.assert_array_equal(cloud.points["equilibrium"], equilibrium)
    np.testing.assert_array_equal(cloud.points["status"], status)
    assert (cloud.points["stance_sec"] == stance[0]).all()
    assert (cloud.points["stance_nanosec"] == stance[1]).all()


@settings(derandomize=True, deadline=None, max_examples=30, database=None)
@given(sec=st.integers(-2 ** 31, 2 ** 31 - 1), nanosec=st.integers(0, 10 ** 9 - 1),
       frame=frame_ids, n=st.integers(0, 12), data=st.data())
def test_rclpy_and_our_codec_agree_both_ways(sec, nanosec, frame, n, data):
    from geometry_msgs.msg import Pose, PoseArray
    from rclpy.serialization import deserialize_message, serialize_message

    values = data.draw(arrays(np.float64, (n, 7), elements=st.floats(-1e9, 1e9)))
    message = PoseArray()
    message.header.stamp.sec, message.header.stamp.nanosec = sec, nanosec
    message.header.frame_id = frame
    for row in values:
        pose = Pose()
        (pose.position.x, pose.position.y, pose.position.z, pose.orientation.x,
         pose.orientation.y, pose.orientation.z, pose.orientation.w) = map(float, row)
        message.poses.append(pose)
    view = cdr.decode_pose_array(serialize_message(message))
    assert view.header == cdr.Header(sec, nanosec, frame)
    assert same_bits(view.poses, values)
    back = deserialize_message(cdr.encode_pose_array(view.header, view.poses), PoseArray)
    assert back.header.frame_id == frame and back.header.stamp.sec == sec
    assert [p.position.x for p in back.poses] == list(values[:, 0])


# ------------------------------------------------------------------------ fuzz

def test_fuzz_decoders_fixed_seed():
    """20 000 random and mutated messages: CdrError or a consistent result, never another
    exception (fuzz() raises AssertionError with the offending bytes)."""
    counts = fuzzing.fuzz_decoders(20_000, seed=2026)
    rejected = sum(v for k, v in counts.items() if isinstance(k, tuple) and k[2] == "CdrError")
    decoded = sum(v for k, v in counts.items() if isinstance(k, tuple) and k[2] == "decoded")
    assert rejected + decoded == 20_000
    # every valid message decodes; every pure-garbage / truncated one is rejected
    for kind in fuzzing.DECODERS:
        assert counts[(kind, "valid", "CdrError")] == 0
        for how in ("random", "truncate", "empty_or_tiny"):
            assert counts[(kind, how, "decoded")] == 0, (kind, how)


def rclpy_pose_array_bytes(rng, frame_length: int, count: int) -> bytes:
    """A PoseArray with random stamp, frame id and poses, serialized by rclpy."""
    from geometry_msgs.msg import Pose, PoseArray
    from rclpy.serialization import serialize_message

    message = PoseArray()
    message.header.stamp.sec = int(rng.integers(-2**31, 2**31))
    message.header.stamp.nanosec = int(rng.integers(0, 10**9))
    message.header.frame_id = "".join(rng.choice(list("abcxyz_/0129"), frame_length))
    for row in rng.standard_normal((count, 7)):
        pose = Pose()
        (pose.position.x, pose.position.y, pose.position.z, pose.orientation.x,
         pose.orientation.y, pose.orientation.z, pose.orientation.w) = map(float, row)
        message.poses.append(pose)
    return serialize_message(message)


@pytest.mark.parametrize("kind, writer", [(kind, "ours") for kind in fuzzing.DECODERS]
                         + [("pose_array", "rclpy")])
def test_every_strict_prefix_of_a_message_is_rejected(kind, writer):
    """A message cut anywhere (even by its last byte) is not a message, whether our
    encoder or rclpy's serializer wrote it."""
    rng = np.random.default_rng(3)
    decode, _ = fuzzing.DECODERS[kind]
    data = (fuzzing.valid_message(rng, kind) if writer == "ours"
            else rclpy_pose_array_bytes(rng, 5, 3))
    while len(data) < 60:
        data = fuzzing.valid_message(rng, kind)
    accepted = []
    for cut in range(len(data)):
        try:
            decode(data[:cut])
            accepted.append(cut)
        except cdr.CdrError:
            pass
    assert accepted == [], f"prefixes of {len(data)} bytes accepted: {accepted[-5:]}"


@pytest.mark.parametrize("data", [b"", b"\x00", b"\x00\x01", b"\x00\x01\x00\x00",
                                  b"\x00\x01\x00\x00" + b"\xff" * 12, b"\x01\x01\x00\x00" * 8,
                                  b"\x00\x03\x00\x00" + bytes(40), bytes(1000)])
@pytest.mark.parametrize("kind", list(fuzzing.DECODERS))
def test_hand_made_garbage_raises_cdr_error(kind, data):
    """Garbage gives a CdrError (nothing else escapes) that says what is wrong with the
    bytes, or a message consistent with them."""
    decode, check = fuzzing.DECODERS[kind]
    try:
        result = decode(data)
    except cdr.CdrError as error:
        assert re.search(r"\d+ bytes|byte \d+|encapsulation|truncated|layout", str(error)), \
            str(error)
    else:
        check(result, data)


@settings(derandomize=True, deadline=None, max_examples=300, database=None)
@given(data=st.binary(max_size=700), prefix=st.sampled_from([b"", b"\x00\x01\x00\x00",
                                                             b"\x00\x00\x00\x00"]))
def test_hypothesis_bytes_give_cdr_error_or_a_consistent_message(data, prefix):
    data = prefix + data
    for decode, check in fuzzing.DECODERS.values():
        try:
            result = decode(data)
        except cdr.CdrError:
            continue
        check(result, data)
    try:
        header, offset, order = cdr.decode_header(data)
    except cdr.CdrError:
        return
    assert isinstance(header.frame_id, str) and offset <= len(data) and order in "<>"


@pytest.mark.parametrize("value", [None, "\x00\x01\x00\x00", 17, [0, 1, 0, 0], np.zeros(8)])
@pytest.mark.parametrize("kind", list(fuzzing.DECODERS))
def test_non_bytes_input_raises_cdr_error(kind, value):
    """A caller that hands over something other than serialized bytes gets the codec's
    own error (the node logs it as a bad message), not a TypeError from deep inside."""
    decode, _ = fuzzing.DECODERS[kind]
    with pytest.raises(cdr.CdrError):
        decode(value)
