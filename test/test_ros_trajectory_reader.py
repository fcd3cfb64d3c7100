"""The node's C trajectory reader (ros/_trajectory_reader.c) against its Python twin,
cdr.decode_multidof_trajectory:

- on valid trajectories (rclpy's serializer: any number of transforms, velocities and
  accelerations per point, joint names, frames) it answers, and what it answers is the
  twin's header, header bytes, joint names, CoMs and accelerations bit for bit;
- on hostile bytes (test/fuzzing.py's mutations, forged lengths at every word, every
  truncation) and hostile values (NaN, inf, huge, subnormal) it either answers exactly
  what the twin answers or leaves the message to the twin (None), never anything else;
- the engine answers every trajectory the twin decodes, with the same bytes with the
  reader as with the twin alone, and stays up on the others.
"""
from __future__ import annotations

import struct

import numpy as np
import pytest
from geometry_msgs.msg import Transform, Twist
from rclpy.serialization import serialize_message
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.ros import _trajectory_reader, cdr, trajectory_reader
from robust_equilibrium_ros.ros.conversions import contact_poses
from robust_equilibrium_ros.ros.engine import EquilibriumEngine
from robust_equilibrium_ros.ros.params import NodeConfig

import fuzzing  # test/fuzzing.py: hostile messages

HOSTILE_VALUES = (np.nan, np.inf, -np.inf, 1e308, -1e308, 5e-324, -0.0, 1e300)


def rclpy_trajectory(rng, n: int, frame: str = "world", names=("com",)) -> bytes:
    """rclpy's bytes of an n-point trajectory whose points each have 0-2 transforms,
    velocities and accelerations (random, independent)."""
    message = MultiDOFJointTrajectory()
    message.header.frame_id = frame
    message.header.stamp.sec, message.header.stamp.nanosec = 5, 6
    message.joint_names = list(names)
    for i in range(n):
        point = MultiDOFJointTrajectoryPoint()
        for _ in range(int(rng.integers(0, 3))):
            transform = Transform()
            transform.translation.x, transform.translation.y, transform.translation.z = (
                float(v) for v in rng.normal(size=3))
            transform.rotation.w = 1.0
            point.transforms.append(transform)
        for sequence in (point.velocities, point.accelerations):
            for _ in range(int(rng.integers(0, 3))):
                twist = Twist()
                twist.linear.x, twist.linear.y, twist.linear.z = (
                    float(v) for v in rng.normal(size=3))
                twist.angular.z = float(rng.normal())
                sequence.append(twist)
        point.time_from_start.sec = i
        message.points.append(point)
    return serialize_message(message)


def twin(data):
    try:
        return cdr.decode_multidof_trajectory(data)
    except cdr.CdrError:
        return None


def bits(array) -> bytes:
    return np.ascontiguousarray(array, dtype="<f8").tobytes()


def assert_twins(data) -> bool:
    """The reader's answer is None or the twin's, bit for bit; whether it answered."""
    read = _trajectory_reader.read_trajectory(data)
    if read is None:
        return False
    expected = twin(data)
    assert expected is not None, "the reader answered a message the twin cannot decode"
    view = trajectory_reader.read_trajectory(data)
    assert view.header == expected.header
    assert view.header_bytes == expected.header_bytes == cdr.encode_header(expected.header)
    assert view.joint_names == expected.joint_names
    for mine, theirs in ((view.coms, expected.coms),
                         (view.accelerations, expected.accelerations)):
        assert mine.shape == theirs.shape and mine.dtype == np.float64
        assert bits(mine) == bits(theirs)
    assert view.coms.flags.writeable
    return True


def test_valid_trajectories_are_read_in_c_as_cdr_reads_them():
    rng = np.random.default_rng(11)
    for index in range(300):
        n = int(rng.choice([0, 1, 2, 5, 40]))
        frame = str(rng.choice(["world", "odom", "a", "map/with/slashes" * 3]))
        names = tuple(str(rng.choice(["com", "", "base_link", "x" * 9]))
                      for _ in range(int(rng.integers(0, 3))))
        data = rclpy_trajectory(rng, n, frame, names)
        assert assert_twins(data), (index, n, frame, names)   # the usual case never falls back
    coms = rng.normal(size=(100, 3))
    data = cdr.encode_multidof_trajectory(cdr.Header(1, 2, "world"), coms, -coms)
    assert assert_twins(data)
    view = trajectory_reader.read_trajectory(data)
    assert bits(view.coms) == bits(coms) and bits(view.accelerations) == bits(-coms)


@pytest.mark.parametrize("value", HOSTILE_VALUES)
def test_hostile_values_are_read_as_they_are(value):
    rng = np.random.default_rng(12)
    coms, accelerations = rng.normal(size=(6, 3)), rng.normal(size=(6, 3))
    for position in range(coms.size):
        for array in (coms, accelerations):
            saved = array.flat[position]
            array.flat[position] = value
            data = cdr.encode_multidof_trajectory(cdr.Header(1, 2, "world"), coms,
                                                  accelerations)
            assert assert_twins(data)      # values are data: the node gives them status 1
            array.flat[position] = saved


def test_hostile_bytes_never_make_the_reader_disagree():
    rng = np.random.default_rng(13)
    answered = 0
    for _ in range(3000):
        how = str(rng.choice(fuzzing.MUTATIONS))
        if rng.random() < 0.5:
            base = rclpy_trajectory(rng, int(rng.choice([0, 1, 3, 12])))
        else:
            n = int(rng.integers(0, 20))
            base = cdr.encode_multidof_trajectory(
                fuzzing.random_any_header(rng), rng.normal(size=(n, 3)),
                rng.normal(size=(n, 3)) if rng.random() < 0.7 else None)
        answered += assert_twins(fuzzing.mutate(rng, base, how))
    assert answered > 300


def test_forged_lengths_and_counts_at_every_word():
    rng = np.random.default_rng(14)
    data = rclpy_trajectory(rng, 4, names=("com", "other"))
    for position in range(4, len(data) - 3, 4):
        for value in (0, 1, 2, 3, 7, 8, 20, 48, 56, 57, 2 ** 31, 2 ** 32 - 1, len(data)):
            forged = bytearray(data)
            struct.pack_into("<I", forged, position, value)
            assert_twins(bytes(forged))
    for end in range(len(data) + 1):
        assert_twins(data[:end])
    assert not assert_twins(data[:-1])      # the last Duration cut: cdr raises
    assert twin(data[:-1]) is None


def test_what_the_reader_leaves_to_cdr():
    rng = np.random.default_rng(15)
    for frame in ("é", "wörld"):            # non-ASCII frame: cdr decodes UTF-8
        data = rclpy_trajectory(rng, 3, frame)
        assert _trajectory_reader.read_trajectory(data) is None and twin(data) is not None
        assert trajectory_reader.read_trajectory(data).header.frame_id == frame
    data = rclpy_trajectory(rng, 3, names=("jöint",))
    assert _trajectory_reader.read_trajectory(data) is None
    assert trajectory_reader.read_trajectory(data).joint_names == ("jöint",)
    big = bytearray(rclpy_trajectory(rng, 3))
    big[1] = 0                              # big endian: cdr reads it byte-swapped
    assert _trajectory_reader.read_trajectory(bytes(big)) is None
    for not_bytes in (None, 3, "text"):
        assert _trajectory_reader.read_trajectory(not_bytes) is None
        with pytest.raises(cdr.CdrError):
            trajectory_reader.read_trajectory(not_bytes)
    data = rclpy_trajectory(rng, 2)
    assert assert_twins(bytearray(data)) and assert_twins(memoryview(data))


def stance_bytes() -> bytes:
    return cdr.encode_pose_array(cdr.Header(1, 0, "world"),
                                 contact_poses(*biped_stance(step_length=0.1)))


def engine_answers(messages, with_reader: bool, monkeypatch) -> list:
    from robust_equilibrium_ros.ros import engine as engine_module
    if not with_reader:
        monkeypatch.setattr(engine_module, "read_trajectory", cdr.decode_multidof_trajectory)
    e = EquilibriumEngine(NodeConfig(method="pp"))
    e.on_contacts(stance_bytes())
    answers = [e.on_trajectory(data) for data in messages]
    monkeypatch.undo()
    return answers, e.counters.undecodable_trajectories


def test_engine_answers_the_same_with_and_without_the_reader(monkeypatch):
    """Every trajectory the twin decodes is answered, with the same bytes either way;
    the others are counted undecodable and the engine stays up."""
    rng = np.random.default_rng(16)
    messages = []
    for index in range(300):
        n = int(rng.integers(1, 12))
        coms = np.column_stack([rng.uniform(-0.1, 0.2, (n, 2)), np.full(n, 0.9)])
        accelerations = rng.uniform(-2, 2, (n, 3))
        if rng.random() < 0.2:
            accelerations.flat[rng.integers(0, accelerations.size)] = np.nan
        data = cdr.encode_multidof_trajectory(cdr.Header(index, 0, "world"), coms,
                                              accelerations if rng.random() < 0.8 else None)
        if rng.random() < 0.5:
            data = fuzzing.mutate(rng, data, str(rng.choice(fuzzing.MUTATIONS)))
        messages.append(data)
    with_reader, undecodable = engine_answers(messages, True, monkeypatch)
    without, undecodable_twin = engine_answers(messages, False, monkeypatch)
    assert with_reader == without and undecodable == undecodable_twin
    for data, answer in zip(messages, with_reader):
        view = twin(data)
        if view is None:
            assert answer is None
        else:
            assert len(cdr.decode_result_cloud(answer).points) == len(view.coms)
    assert sum(answer is not None for answer in with_reader) > 150
