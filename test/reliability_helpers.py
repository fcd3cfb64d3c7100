"""Shared helpers of the node reliability tests (test_ros_hardening, _fuzz, _faults).

The independent truth is always the core: ``build_model(ContactSet(...)).check`` on the
same stance with the node's parameters. ip/ipr learn from every query, so their margins
are compared as conservative (never more room than pp's exact polygon gives) and their
verdicts exactly.
"""
from __future__ import annotations

import numpy as np

from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.ros import cdr
from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.methods import METHODS
from robust_equilibrium_ros.methods.base import CONSERVATIVE
from robust_equilibrium_ros.ros.conversions import contact_poses
from robust_equilibrium_ros.ros.engine import EquilibriumEngine, Status
from robust_equilibrium_ros.ros.params import NodeConfig

FRAME = "world"
RNG = np.random.default_rng(11)
#: probe CoMs across and around a biped's feet (some in, some out)
PROBES = np.column_stack([RNG.uniform(-0.4, 0.45, (40, 2)), np.full(40, 0.9)])


class Engine(EquilibriumEngine):
    """An engine that keeps its log lines."""

    def __init__(self, **config):
        config.setdefault("method", "ipr")
        self.logged: list[tuple[str, str]] = []
        super().__init__(NodeConfig(**config), lambda level, message:
                         self.logged.append((level, message)))


def poses_of(points, normals, tangents=None) -> np.ndarray:
    return contact_poses(points, normals, tangents)


def biped(**kwargs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return biped_stance(**kwargs)


def stance_bytes(poses, stamp: int = 1, frame: str = FRAME) -> bytes:
    return cdr.encode_pose_array(cdr.Header(stamp, 0, frame), np.asarray(poses, float))


def query_bytes(coms, stamp: int = 7, frame: str = FRAME) -> bytes:
    return cdr.encode_pose_array(cdr.Header(0, stamp, frame), np.asarray(coms, float))


def ask(engine: EquilibriumEngine, coms, stamp: int = 7, frame: str = FRAME) -> np.ndarray:
    """The result points of one query through the engine (it must answer)."""
    data = engine.on_query(query_bytes(coms, stamp, frame))
    assert data is not None, "a decodable query got no result"
    cloud = cdr.decode_result_cloud(data)
    assert cloud.header == cdr.Header(0, stamp, frame)
    assert len(cloud.points) == len(coms)
    return cloud.points


def core(points, normals, tangents, coms, method="ipr", friction=0.3, mass=54.0,
         generators=8, emax=0.0):
    stance = ContactSet(points, normals, friction, mass, tangents)
    return build_model(stance, method=method, generators=generators, emax=emax).check(coms)


def assert_core_answer(points_out: np.ndarray, stance, coms, method="ipr", **kwargs) -> None:
    """Result points (status 0) equal the core's answer on ``stance`` = (p, n, t)."""
    assert (points_out["status"] == Status.ANSWERED).all(), points_out["status"]
    expected = core(*stance, coms, method=method, **kwargs)
    np.testing.assert_array_equal(points_out["equilibrium"].astype(bool), expected.equilibrium)
    if METHODS[method].margin_kind == CONSERVATIVE:
        exact = core(*stance, coms, method="pp", **kwargs).margin
        assert (points_out["margin"] <= exact + 1e-7).all()
        assert ((points_out["margin"] >= -1e-9) == expected.equilibrium).all()
    else:
        np.testing.assert_allclose(points_out["margin"], expected.margin, atol=1e-9)


def statuses(points_out: np.ndarray) -> set[int]:
    return set(points_out["status"].tolist())
