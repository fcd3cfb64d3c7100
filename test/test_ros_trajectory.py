"""~/query_trajectory without DDS: the MultiDOFJointTrajectory codec against rclpy's
serializer, byte for byte, a fuzz of the decoder, and the engine's answers and statuses
against the core (dynamic equilibrium)."""
from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import Transform, Twist
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import PointCloud2
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.ros import cdr
from robust_equilibrium_ros.ros.conversions import contact_poses
from robust_equilibrium_ros.ros.engine import EquilibriumEngine, Status
from robust_equilibrium_ros.ros.params import NodeConfig

from ros_fixtures import recording_engine as engine


def trajectory_message(coms, accelerations=None, frame="world", stamp=(3, 4),
                       transforms=1, velocities=0, names=("com",)):
    """The rclpy message: ``transforms`` transforms per point (the first = the CoM), an
    acceleration per point where ``accelerations`` has one (None: none at all)."""
    message = MultiDOFJointTrajectory()
    message.header.frame_id = frame
    message.header.stamp.sec, message.header.stamp.nanosec = stamp
    message.joint_names = list(names)
    for i, com in enumerate(np.asarray(coms, float)):
        point = MultiDOFJointTrajectoryPoint()
        for j in range(transforms):
            transform = Transform()
            transform.translation.x, transform.translation.y, transform.translation.z = (
                float(v) + j for v in com)
            transform.rotation.w = 1.0
            point.transforms.append(transform)
        point.velocities = [Twist() for _ in range(velocities)]
        if accelerations is not None:
            twist = Twist()
            twist.linear.x, twist.linear.y, twist.linear.z = (float(v)
                                                              for v in accelerations[i])
            twist.angular.z = 9.0                 # ignored: zero angular-momentum rate
            point.accelerations = [twist, Twist()]
        point.time_from_start.sec = i
        point.time_from_start.nanosec = 5_000_000 * i
        message.points.append(point)
    return message


def padding_mask(encode) -> np.ndarray:
    """Which bytes of ``encode()``'s output are alignment padding: those that change when
    the encoder pads with 0xff instead of zeros."""
    zeros = np.frombuffer(encode(), np.uint8)
    saved = cdr._pad
    cdr._pad = lambda length, size: b"\xff" * (cdr._align(length, size) - length)
    try:
        ones = np.frombuffer(encode(), np.uint8)
    finally:
        cdr._pad = saved
    return zeros != ones


@pytest.mark.parametrize("n", [0, 1, 3, 17])
@pytest.mark.parametrize("frame", ["world", "", "odom_with_a_longer_name"])
def test_encoder_writes_rclpys_bytes_byte_for_byte(n, frame):
    rng = np.random.default_rng(n)
    coms, accelerations = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    header = cdr.Header(3, 4, frame)
    times = np.arange(n) * 1.005

    def encode():
        return cdr.encode_multidof_trajectory(header, coms, accelerations, times)

    message = trajectory_message(coms, accelerations, frame)
    for i, point in enumerate(message.points):
        point.accelerations = point.accelerations[:1]
        point.accelerations[0].angular.z = 0.0
        point.time_from_start.sec, point.time_from_start.nanosec = i, 5_000_000 * i
    theirs = np.frombuffer(serialize_message(message), np.uint8)
    mine = np.frombuffer(encode(), np.uint8)
    assert mine.shape == theirs.shape
    padding = padding_mask(encode)
    assert np.array_equal(mine[~padding], theirs[~padding])   # rclpy leaves padding unset
    assert not mine[padding].any()
    assert deserialize_message(encode(), MultiDOFJointTrajectory) == message


@pytest.mark.parametrize("transforms, velocities, with_accelerations, names",
                         [(1, 0, True, ("com",)), (2, 1, True, ()), (1, 3, False, ("a", "b")),
                          (0, 0, True, ("com",)), (3, 2, False, ())])
def test_decoder_reads_what_rclpy_wrote(transforms, velocities, with_accelerations, names):
    rng = np.random.default_rng(transforms * 10 + velocities)
    coms, accelerations = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    message = trajectory_message(coms, accelerations if with_accelerations else None,
                                 transforms=transforms, velocities=velocities, names=names)
    view = cdr.decode_multidof_trajectory(serialize_message(message))
    assert view.header == cdr.Header(3, 4, "world")
    assert view.joint_names == names
    if transforms:
        np.testing.assert_array_equal(view.coms, coms)
    else:
        assert np.isnan(view.coms).all()       # no transform: no CoM (status 1)
    np.testing.assert_array_equal(view.accelerations,
                                  accelerations if with_accelerations else np.zeros((5, 3)))
    assert view.header_bytes == cdr.encode_header(view.header)


@pytest.mark.parametrize("odd", [None, 1, 2, 7, 39])
def test_decoder_reads_points_whose_layouts_differ(odd):
    """The decoder reads repeated point layouts in a few array operations: a point with
    another layout (more transforms, velocities, no acceleration) anywhere is read too."""
    rng = np.random.default_rng(40 + (odd or 0))
    coms, accelerations = rng.normal(size=(40, 3)), rng.normal(size=(40, 3))
    message = trajectory_message(coms, accelerations)
    if odd is not None:
        point = message.points[odd]
        point.transforms = list(point.transforms) * 3
        point.velocities = [Twist()]
        point.accelerations = []
        accelerations[odd] = 0.0
    view = cdr.decode_multidof_trajectory(serialize_message(message))
    np.testing.assert_array_equal(view.coms, coms)
    np.testing.assert_array_equal(view.accelerations, accelerations)


def test_decoder_refuses_malformed_bytes_with_cdr_errors_only():
    """Truncations at every length, flipped bytes, lengths that disagree with the size:
    a CdrError or a view, never another exception; counts beyond the bytes are refused
    before any allocation."""
    rng = np.random.default_rng(5)
    good = serialize_message(trajectory_message(rng.normal(size=(4, 3)),
                                                rng.normal(size=(4, 3)), velocities=1))
    for length in range(len(good)):
        with pytest.raises(cdr.CdrError):
            cdr.decode_multidof_trajectory(good[:length])
    for _ in range(3000):
        data = bytearray(good)
        for index in rng.integers(0, len(data), rng.integers(1, 6)):
            data[index] = int(rng.integers(0, 256))
        try:
            view = cdr.decode_multidof_trajectory(bytes(data))
        except cdr.CdrError:
            continue
        assert view.coms.shape == view.accelerations.shape == (len(view.coms), 3)
    huge = bytearray(cdr.encode_multidof_trajectory(cdr.Header(1, 2, "world"),
                                                    np.zeros((2, 3)), np.zeros((2, 3))))
    points_count = len(cdr.encode_header(cdr.Header(1, 2, "world")))
    points_count += (-points_count) % 4 + 4 + 8      # joint_names: count, "com\0" string
    huge[points_count:points_count + 4] = (2 ** 31).to_bytes(4, "little")
    with pytest.raises(cdr.CdrError, match="cannot fit"):
        cdr.decode_multidof_trajectory(bytes(huge))
    for data in (b"", b"\x00", b"\x00\x01\x00\x00", b"\x07\x07\x00\x00" + bytes(40), 12):
        with pytest.raises(cdr.CdrError):
            cdr.decode_multidof_trajectory(data)


# ---------------------------------------------------------------- the engine

def stance_bytes(stamp=1, step_length=0.0) -> bytes:
    points, normals, tangents = biped_stance(step_length=step_length)
    return cdr.encode_pose_array(cdr.Header(stamp, 0, "world"),
                                 contact_poses(points, normals, tangents))


def core_model(method="pp", step_length=0.0):
    points, normals, tangents = biped_stance(step_length=step_length)
    config = NodeConfig(method=method)
    return build_model(ContactSet(points, normals, config.friction_coefficient, config.mass,
                                  tangents, config.gravity), method,
                       config.generators_per_contact, config.force_error_bound)


def answer(e: EquilibriumEngine, data: bytes) -> cdr.ResultCloud:
    result = e.on_trajectory(data)
    assert result is not None
    deserialize_message(result, PointCloud2)             # valid for rclpy too
    return cdr.decode_result_cloud(result)


def trajectory(n=40, seed=1, frame="world"):
    rng = np.random.default_rng(seed)
    coms = np.column_stack([rng.uniform(-0.2, 0.2, (n, 2)), rng.uniform(0.8, 1.0, n)])
    accelerations = np.column_stack([rng.uniform(-2, 2, (n, 2)), rng.uniform(-2, 2, n)])
    accelerations[::7] = 0.0
    return coms, accelerations, serialize_message(trajectory_message(coms, accelerations,
                                                                     frame))


@pytest.mark.parametrize("method", ["pp", "lp"])
def test_trajectory_answers_equal_the_cores_dynamic_check(method):
    coms, accelerations, data = trajectory()
    e = engine(method)
    e.on_contacts(stance_bytes(stamp=11))
    cloud = answer(e, data)
    expected = core_model(method).check(coms, accelerations=accelerations)
    points = cloud.points
    assert cloud.header == cdr.Header(3, 4, "world")
    np.testing.assert_array_equal(np.column_stack([points["x"], points["y"], points["z"]]),
                                  coms)
    assert (points["status"] == Status.ANSWERED).all()
    np.testing.assert_array_equal(points["equilibrium"].astype(bool), expected.equilibrium)
    np.testing.assert_array_equal(points["margin"], expected.margin)
    assert (points["stance_sec"] == 11).all()
    assert 0 < expected.equilibrium.sum() < len(coms)


def test_trajectory_statuses():
    coms, accelerations, _ = trajectory(6)
    coms[1, 0] = np.nan
    accelerations[2, 2] = np.inf
    accelerations[3, 0] = 1e300                            # finite, but no acceleration
    message = trajectory_message(coms, accelerations)
    message.points[4].transforms = []                      # no CoM
    message.points[5].accelerations = []                   # no acceleration: static
    e = engine("pp")
    assert (answer(e, serialize_message(message)).points["status"] == Status.NO_STANCE).all()
    e.on_contacts(stance_bytes())
    points = answer(e, serialize_message(message)).points
    assert points["status"].tolist() == [0, 1, 1, 1, 1, 0]
    static = core_model().check(coms[5:6])
    assert points["margin"][5] == static.margin[0]
    assert np.isnan(points["margin"][1:5]).all() and not points["equilibrium"][1:5].any()
    foreign = trajectory_message(coms[:2], accelerations[:2], frame="odom")
    assert (answer(e, serialize_message(foreign)).points["status"]
            == Status.FRAME_MISMATCH).all()
    small = engine("pp", max_batch_size=3)
    small.on_contacts(stance_bytes())
    points = answer(small, serialize_message(trajectory_message(coms[:4],
                                                               accelerations[:4]))).points
    assert (points["status"] == Status.BATCH_TOO_LARGE).all() and len(points) == 4
    assert answer(e, serialize_message(trajectory_message(np.zeros((0, 3))))).points.size == 0


def test_a_static_only_method_answers_zero_accelerations_and_flags_the_others():
    coms, accelerations, data = trajectory(14)
    e = engine("ipr")
    e.on_contacts(stance_bytes())
    points = answer(e, data).points
    moving = accelerations.any(axis=1)
    assert (points["status"][moving] == Status.ACCELERATION_UNSUPPORTED).all()
    assert (points["status"][~moving] == Status.ANSWERED).all()
    static = core_model("pp").check(coms[~moving])
    np.testing.assert_array_equal(points["equilibrium"][~moving].astype(bool),
                                  static.equilibrium)
    warnings = [message for level, message in e.logged if "status 7" in message]
    assert warnings and "'pp'" in warnings[0] and "ipr" in warnings[0]


def test_a_stance_change_between_two_trajectories():
    """The second trajectory is answered on the new stance (and says so), with the new
    stance's dynamic regions, not the old one's cached regions."""
    coms, accelerations, data = trajectory(30, seed=3)
    e = engine("pp")
    e.on_contacts(stance_bytes(stamp=1))
    first = answer(e, data).points
    e.on_contacts(stance_bytes(stamp=2, step_length=0.25))
    second = answer(e, data).points
    assert (first["stance_sec"] == 1).all() and (second["stance_sec"] == 2).all()
    np.testing.assert_array_equal(
        first["margin"], core_model().check(coms, accelerations=accelerations).margin)
    np.testing.assert_array_equal(
        second["margin"],
        core_model(step_length=0.25).check(coms, accelerations=accelerations).margin)
    assert not np.array_equal(first["margin"], second["margin"])


def test_fuzzed_trajectories_never_raise_and_every_decodable_one_is_answered():
    rng = np.random.default_rng(77)
    coms, accelerations, good = trajectory(8, seed=4)
    e = engine("pp")
    e.on_contacts(stance_bytes())
    answered = 0
    for _ in range(1500):
        data = bytearray(good)
        for index in rng.integers(0, len(data), rng.integers(1, 10)):
            data[index] = int(rng.integers(0, 256))
        if rng.random() < 0.2:
            data = data[:rng.integers(0, len(data))]
        try:
            view = cdr.decode_multidof_trajectory(bytes(data))
        except cdr.CdrError:
            assert e.on_trajectory(bytes(data)) is None
            continue
        result = e.on_trajectory(bytes(data))
        points = cdr.decode_result_cloud(result).points
        assert len(points) == len(view.coms)
        answered += 1
    assert answered > 100
    assert e.counters.undecodable_trajectories == 1500 - answered
    cloud = answer(e, good)
    expected = core_model().check(coms, accelerations=accelerations)
    # a fresh model's answer: the same verdicts, the margins but for their last bits (the
    # engine's model keeps the chains of the regions of the 1500 messages before, which
    # may confirm another optimal basis at a vertex that has several: dynamic.PairMargins)
    np.testing.assert_array_equal(cloud.points["equilibrium"].astype(bool),
                                  expected.equilibrium)
    np.testing.assert_allclose(cloud.points["margin"], expected.margin, atol=1e-12, rtol=0)


def test_report_force_margin_of_a_trajectory_uses_its_accelerations():
    """report_force_margin on ~/query_trajectory: each point's force margin is the core's
    force_margin at that point's acceleration, not the static one."""
    coms, accelerations, data = trajectory(12, seed=8)
    e = engine("pp", report_force_margin=True)
    e.on_contacts(stance_bytes())
    result = e.on_trajectory(data)
    points = cdr.decode_result_cloud(result).points
    expected = core_model().force_margin(coms, accelerations=accelerations)
    np.testing.assert_allclose(points["force_margin"], expected, rtol=1e-9, atol=1e-9)
    assert not np.allclose(expected, core_model().force_margin(coms), equal_nan=True)
    # the same CoM at rest and accelerating sideways (by hand): accelerating costs margin
    coms = np.array([[0.0, 0.0, 0.9], [0.05, 0.0, 0.9], [0.0, 0.0, 0.9]])
    accelerations = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]])
    data = cdr.encode_multidof_trajectory(cdr.Header(0, 9, "world"), coms, accelerations)
    points = cdr.decode_result_cloud(e.on_trajectory(data)).points
    np.testing.assert_allclose(points["force_margin"],
                               core_model().force_margin(coms, accelerations=accelerations),
                               rtol=0, atol=1e-9)
    assert points["force_margin"][2] < points["force_margin"][0]
