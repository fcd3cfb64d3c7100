"""The hand-written CDR codec against rclpy's own serialize/deserialize, byte for byte.

rclpy leaves CDR padding bytes uninitialized, so "byte for byte" means: same length, the
same value at every data byte, and zeros at padding bytes. Which bytes are padding is
worked out by a small independent walker over the message's rosidl field types.
"""
import importlib
import re
from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import Point32, PolygonStamped, Pose, PoseArray
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import PointCloud2

from robust_equilibrium_ros.ros import cdr

PRIMITIVE_SIZES = {"boolean": 1, "uint8": 1, "int8": 1, "octet": 1, "char": 1,
                   "int16": 2, "uint16": 2, "int32": 4, "uint32": 4, "float": 4,
                   "int64": 8, "uint64": 8, "double": 8}
FRAME_ID_LENGTHS = range(0, 42)


def _message_class(type_name: str):
    package, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def data_mask(message) -> np.ndarray:
    """True at every byte of ``serialize_message(message)`` that carries data."""
    used: list[tuple[int, int]] = []
    end = _walk(message, 4, used)
    mask = np.zeros(end, dtype=bool)
    mask[:4] = True  # encapsulation header
    for start, size in used:
        mask[start:start + size] = True
    return mask


def _primitive(offset: int, size: int, used: list) -> int:
    offset += (-(offset - 4)) % size
    used.append((offset, size))
    return offset + size


def _walk_value(value, type_name: str, offset: int, used: list) -> int:
    if type_name.startswith("sequence<"):
        inner = type_name[len("sequence<"):-1]
        offset = _primitive(offset, 4, used)
        for item in value:
            offset = _walk_value(item, inner, offset, used)
        return offset
    if type_name == "string":
        offset = _primitive(offset, 4, used)
        length = len(value.encode()) + 1
        used.append((offset, length))
        return offset + length
    if type_name in PRIMITIVE_SIZES:
        return _primitive(offset, PRIMITIVE_SIZES[type_name], used)
    return _walk(value, offset, used)


def _walk(message, offset: int, used: list) -> int:
    for name, type_name in message.get_fields_and_field_types().items():
        offset = _walk_value(getattr(message, name), type_name, offset, used)
    return offset


def assert_same_wire(ours: bytes, message) -> None:
    """``ours`` equals rclpy's serialization of ``message`` on data bytes; zero padding."""
    theirs = np.frombuffer(serialize_message(message), dtype=np.uint8)
    mine = np.frombuffer(ours, dtype=np.uint8)
    assert mine.shape == theirs.shape
    mask = data_mask(message)
    assert mask.shape == theirs.shape
    np.testing.assert_array_equal(mine[mask], theirs[mask])
    assert not np.any(mine[~mask]), "padding must be zero"


def random_pose_array(rng, frame_length: int, count: int) -> PoseArray:
    message = PoseArray()
    message.header.stamp.sec = int(rng.integers(-2**31, 2**31))
    message.header.stamp.nanosec = int(rng.integers(0, 10**9))
    message.header.frame_id = "".join(rng.choice(list("abcxyz_/0129"), frame_length))
    values = rng.standard_normal((count, 7)) * 10.0 ** rng.integers(-3, 4, (count, 7))
    for row in values:
        pose = Pose()
        pose.position.x, pose.position.y, pose.position.z = map(float, row[:3])
        (pose.orientation.x, pose.orientation.y, pose.orientation.z,
         pose.orientation.w) = map(float, row[3:])
        message.poses.append(pose)
    return message


def poses_of(message: PoseArray) -> np.ndarray:
    return np.array([[p.position.x, p.position.y, p.position.z, p.orientation.x,
                      p.orientation.y, p.orientation.z, p.orientation.w]
                     for p in message.poses]).reshape(-1, 7)


def header_of(message) -> cdr.Header:
    stamp = message.header.stamp
    return cdr.Header(stamp.sec, stamp.nanosec, message.header.frame_id)


@pytest.mark.parametrize("frame_length", FRAME_ID_LENGTHS)
def test_pose_array_round_trips_against_rclpy(frame_length):
    rng = np.random.default_rng(frame_length)
    for count in (0, 1, 2, 7, 100):
        message = random_pose_array(rng, frame_length, count)
        decoded = cdr.decode_pose_array(serialize_message(message))
        assert decoded.header == header_of(message)
        np.testing.assert_array_equal(decoded.poses, poses_of(message))
        ours = cdr.encode_pose_array(header_of(message), poses_of(message))
        assert_same_wire(ours, message)
        assert deserialize_message(ours, PoseArray) == message
        # the header bytes kept for replies are a valid serialized header prefix
        assert ours.startswith(decoded.header_bytes)


@pytest.mark.parametrize("frame_length", FRAME_ID_LENGTHS)
def test_polygon_stamped_matches_rclpy(frame_length):
    """The node's ~/support_polygon bytes are what rclpy makes of Point32 objects built
    from the same float64 vertices (float32 rounding included)."""
    rng = np.random.default_rng(100 + frame_length)
    for count in (0, 1, 3, 8, 40):
        header = cdr.Header(int(rng.integers(-2**31, 2**31)), int(rng.integers(0, 10**9)),
                            "".join(rng.choice(list("abcxyz_/0129"), frame_length)))
        vertices = rng.standard_normal((count, 2)) * 10.0 ** rng.integers(-3, 4, (count, 2))
        height = float(rng.standard_normal()) / 3.0
        message = PolygonStamped()
        message.header.stamp.sec, message.header.stamp.nanosec = header.sec, header.nanosec
        message.header.frame_id = header.frame_id
        message.polygon.points = [Point32(x=float(x), y=float(y), z=height)
                                  for x, y in vertices]
        ours = cdr.encode_polygon_stamped(header, vertices, height)
        assert_same_wire(ours, message)
        # a Point32 object holds the float64 until it is serialized as float32
        assert deserialize_message(ours, PolygonStamped) == deserialize_message(
            serialize_message(message), PolygonStamped)


def test_pose_array_accepts_positions_only():
    message = PoseArray()
    message.poses = [Pose() for _ in range(3)]
    for index, pose in enumerate(message.poses):
        pose.position.x = float(index)
    ours = cdr.encode_pose_array(cdr.Header(), [[0, 0, 0], [1, 0, 0], [2, 0, 0]])
    assert deserialize_message(ours, PoseArray) == message


def random_result(rng, n: int):
    coms = rng.standard_normal((n, 3))
    equilibrium = rng.integers(0, 2, n).astype(bool)
    margin = rng.standard_normal(n)
    margin[rng.random(n) < 0.2] = np.nan
    status = rng.integers(0, 7, n).astype(np.uint8)
    return coms, equilibrium, margin, status


def rclpy_result_cloud(header: cdr.Header, coms, equilibrium, margin, status,
                       stance=(0, 0)) -> PointCloud2:
    """The same cloud built the slow way, with rclpy message objects."""
    from sensor_msgs.msg import PointField
    cloud = PointCloud2()
    cloud.header.stamp.sec, cloud.header.stamp.nanosec = header.sec, header.nanosec
    cloud.header.frame_id = header.frame_id
    cloud.height, cloud.width = 1, len(coms)
    cloud.fields = [PointField(name=name, offset=offset, datatype=datatype, count=1)
                    for name, offset, datatype, _ in cdr.RESULT_FIELDS]
    cloud.point_step = cdr.RESULT_POINT_STEP
    cloud.row_step = cdr.RESULT_POINT_STEP * len(coms)
    data = np.zeros((len(coms), cdr.RESULT_POINT_STEP), dtype=np.uint8)
    for column, offset, dtype, value in ((0, 0, "<f8", coms[:, 0] if len(coms) else []),
                                         (1, 8, "<f8", coms[:, 1] if len(coms) else []),
                                         (2, 16, "<f8", coms[:, 2] if len(coms) else []),
                                         (3, 32, "<f8", margin), (4, 24, "u1", equilibrium),
                                         (5, 25, "u1", status),
                                         (6, 28, "<u4", np.full(len(coms), stance[0])),
                                         (7, 40, "<u4", np.full(len(coms), stance[1]))):
        raw = np.asarray(value, dtype=dtype).reshape(-1, 1).view(np.uint8)
        data[:, offset:offset + raw.shape[1]] = raw
    cloud.data = data.tobytes()
    cloud.is_dense = bool(not np.any(status))
    return cloud


@pytest.mark.parametrize("frame_length", FRAME_ID_LENGTHS)
def test_result_cloud_matches_rclpy(frame_length):
    rng = np.random.default_rng(100 + frame_length)
    for n in (0, 1, 3, 100):
        header = cdr.Header(int(rng.integers(0, 2**31)), int(rng.integers(0, 10**9)),
                            "f" * frame_length)
        fields = random_result(rng, n)
        stance = (int(rng.integers(0, 2**32)), int(rng.integers(0, 10**9)))
        ours = cdr.encode_result_cloud(header, *fields, stance)
        expected = rclpy_result_cloud(header, *fields, stance)
        assert_same_wire(ours, expected)
        decoded_by_rclpy = deserialize_message(ours, PointCloud2)
        assert decoded_by_rclpy.header == expected.header
        assert bytes(decoded_by_rclpy.data) == bytes(expected.data)
        decoded = cdr.decode_result_cloud(serialize_message(expected))
        assert decoded.header == header
        np.testing.assert_array_equal(decoded.points["margin"], fields[2])
        np.testing.assert_array_equal(decoded.points["status"], fields[3])
        np.testing.assert_array_equal(decoded.points["x"], fields[0][:, 0] if n else [])
        assert (decoded.points["stance_sec"] == stance[0]).all()
        assert (decoded.points["stance_nanosec"] == stance[1]).all()


def test_result_layout_is_the_documented_cpp_struct():
    """point_step 48 and the offsets of msg_defs' struct: every member at a multiple of
    its size (so the overlay needs no packing pragma), no two members overlapping."""
    offsets = {name: (offset, np.dtype(dtype).itemsize)
               for name, offset, _, dtype in cdr.RESULT_FIELDS}
    assert offsets == {"x": (0, 8), "y": (8, 8), "z": (16, 8), "equilibrium": (24, 1),
                       "status": (25, 1), "stance_sec": (28, 4), "margin": (32, 8),
                       "stance_nanosec": (40, 4)}
    assert cdr.RESULT_POINT_STEP == 48 == cdr.RESULT_DTYPE.itemsize
    spans = sorted((o, o + size) for o, size in offsets.values())
    assert all(end <= start for (_, end), (start, _) in zip(spans, spans[1:]))
    assert all(o % size == 0 for o, size in offsets.values())
    text = (Path(__file__).resolve().parents[1] / "msg_defs" / "EquilibriumResult.msg"
            ).read_text()
    for name, (offset, _) in offsets.items():
        assert re.search(rf"^#\s+{name}\s+{offset}\s", text, re.M), name
    assert "sizeof == 48" in text


def test_stance_stamp_defaults_to_zero_and_wraps_like_a_uint32():
    coms = np.zeros((2, 3))
    args = (coms, [1, 0], [0.1, np.nan], [0, 1])
    none = cdr.decode_result_cloud(cdr.encode_result_cloud(cdr.Header(5, 6, "w"), *args))
    assert (none.points["stance_sec"] == 0).all() and (none.points["stance_nanosec"] == 0).all()
    negative = cdr.decode_result_cloud(cdr.encode_result_cloud(cdr.Header(5, 6, "w"), *args,
                                                               (-1, 999_999_999)))
    assert (negative.points["stance_sec"] == 2**32 - 1).all()
    assert (negative.points["stance_nanosec"] == 999_999_999).all()


def test_result_header_copied_from_query_bytes():
    rng = np.random.default_rng(7)
    for length in FRAME_ID_LENGTHS:
        query = random_pose_array(rng, length, 2)
        view = cdr.decode_pose_array(serialize_message(query))
        ours = cdr.encode_result_cloud(view.header_bytes, view.positions, [True, False],
                                       [0.1, -0.2], [0, 0])
        cloud = deserialize_message(ours, PointCloud2)
        assert cloud.header == query.header


def test_big_endian_pose_array_decodes():
    poses = np.arange(14, dtype=float).reshape(2, 7)
    little = cdr.encode_pose_array(cdr.Header(3, 4, "odom"), poses)
    # rebuild the same message big endian, field by field
    import struct
    name = b"odom\x00"
    big = (cdr.ENCAPSULATION_BE + struct.pack(">iII", 3, 4, len(name)) + name
           + bytes(3) + struct.pack(">I", 2) + poses.astype(">f8").tobytes())
    assert len(big) == len(little)
    view = cdr.decode_pose_array(big)
    assert view.header == cdr.Header(3, 4, "odom")
    np.testing.assert_array_equal(view.poses, poses)
    assert view.header_bytes == little[:len(view.header_bytes)]


def test_result_cloud_with_force_margin_reads_in_rclpy_and_keeps_the_old_offsets():
    """The report_force_margin layout: rclpy reads it (fields, step, data: its own
    serializer leaves padding bytes uninitialized, so bytes are compared field by field);
    the old fields keep their offsets."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import PointCloud2

    coms = np.array([[0.1, 0.2, 0.9], [0.3, -0.1, 0.8]])
    equilibrium, margin = np.array([1, 0], dtype=np.uint8), np.array([0.05, -0.02])
    status, force = np.array([0, 0], dtype=np.uint8), np.array([12.5, -3.25])
    ours = cdr.encode_result_cloud(cdr.Header(3, 4, "world"), coms, equilibrium, margin,
                                   status, (5, 6), force)
    cloud = deserialize_message(ours, PointCloud2)
    assert cloud.header.frame_id == "world" and cloud.is_dense
    assert [(f.name, f.offset, f.datatype, f.count) for f in cloud.fields] == \
        [(name, offset, datatype, 1)
         for name, offset, datatype, _ in cdr.RESULT_FIELDS_WITH_FORCE_MARGIN]
    assert (cloud.point_step, cloud.row_step, cloud.width) == (56, 112, 2)
    raw = np.frombuffer(bytes(cloud.data), dtype=np.uint8).reshape(2, 56)
    assert np.array_equal(raw[:, 48:56].copy().view("<f8").ravel(), force)
    assert np.array_equal(raw[:, 32:40].copy().view("<f8").ravel(), margin)
    assert np.array_equal(raw[:, 0:8].copy().view("<f8").ravel(), coms[:, 0])
    decoded = cdr.decode_result_cloud(ours).points
    assert np.array_equal(decoded["force_margin"], force)
    assert [f[:2] for f in cdr.RESULT_FIELDS_WITH_FORCE_MARGIN[:-1]] == \
        [f[:2] for f in cdr.RESULT_FIELDS]
