"""Poses <-> contact frames, vectorized (example stances: robust_equilibrium_ros.examples).

A contact pose carries the contact point (position) and the contact frame (orientation):
its z axis is the normal n (pointing into the robot), its x axis the first tangent t1.
"""
from __future__ import annotations

import numpy as np

_MIN_QUATERNION_NORM = 1e-6
# contact_frames' six rotation terms a + sign b, a and b products q_a q_b of the quaternion
# (x, y, z, w) = indices 0..3, flattened as 4 a + b: n_x, n_y, n_z, t1_x, t1_y, t1_z
_FIRST = np.array([0 * 4 + 2, 1 * 4 + 2, 0 * 4 + 0, 1 * 4 + 1, 0 * 4 + 1, 0 * 4 + 2])
_SECOND = np.array([1 * 4 + 3, 0 * 4 + 3, 1 * 4 + 1, 2 * 4 + 2, 2 * 4 + 3, 1 * 4 + 3])
_SIGNS = np.array([1.0, -1.0, 1.0, 1.0, 1.0, -1.0])
_DIAGONAL = np.array([False, False, True, True, False, False])  # 1 - 2 (...) terms


def _norms(q: np.ndarray) -> np.ndarray:
    """The (n,) norms of (n, 4) quaternions, summed as (x^2 + z^2) + (y^2 + w^2): the
    order numpy's einsum used here before (two SIMD lanes), written out so that the
    answer does not depend on the CPU's vector width and the node's C reader
    (_stance_reader.c) can compute the very same bits."""
    return np.sqrt((q[:, 0] * q[:, 0] + q[:, 2] * q[:, 2])
                   + (q[:, 1] * q[:, 1] + q[:, 3] * q[:, 3]))


def unit_quaternions(quaternions: np.ndarray) -> np.ndarray:
    """(n, 4) quaternions ``[x, y, z, w]``, normalized (a controller may send float32-rounded
    ones).

    Raises:
        ValueError naming the first pose whose quaternion is (nearly) zero or not finite.
    """
    q = np.asarray(quaternions, dtype=float).reshape(-1, 4)
    # scaled by the largest component first: the norm of a finite quaternion with
    # components beyond ~1e154 would overflow to inf (and q / inf give the identity)
    scale = np.abs(q).max(axis=1) if len(q) else None
    if scale is not None and 0.0 < scale.min() and scale.max() < np.inf:
        # every quaternion finite and non-zero (the usual stance): the same operations
        # without the guards, which cost more than the arithmetic for a few contacts
        q = q / scale[:, None]
        norms = _norms(q)
        if (norms * scale > _MIN_QUATERNION_NORM).all():
            return q / norms[:, None]
        q = np.asarray(quaternions, dtype=float).reshape(-1, 4)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.abs(q).max(axis=1)
        q = q / np.where(scale > 0, scale, 1.0)[:, None]  # inf/NaN -> NaN: refused below
    norms = _norms(q)
    bad = np.flatnonzero(~(norms * scale > _MIN_QUATERNION_NORM))  # also catches NaN
    if bad.size:
        raise ValueError(f"orientation: pose {int(bad[0])} has a zero or non-finite "
                         "quaternion")
    return q / norms[:, None]


def matrices_to_quaternions(rotations: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotation matrices -> (n, 4) unit quaternions ``[x, y, z, w]``."""
    r = np.asarray(rotations, dtype=float).reshape(-1, 3, 3)
    trace = np.trace(r, axis1=1, axis2=2)
    # Shepperd's method: pick, per matrix, the largest of w, x, y, z for stability
    candidates = np.stack([trace, r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]], axis=1)
    choice = np.argmax(candidates, axis=1)
    q = np.empty((r.shape[0], 4))
    for index, (i, j, k) in enumerate(((None, None, None), (0, 1, 2), (1, 2, 0), (2, 0, 1))):
        rows = np.flatnonzero(choice == index)
        if not rows.size:
            continue
        m = r[rows]
        if index == 0:
            s = 2 * np.sqrt(1 + trace[rows])
            q[rows] = np.stack([(m[:, 2, 1] - m[:, 1, 2]) / s, (m[:, 0, 2] - m[:, 2, 0]) / s,
                                (m[:, 1, 0] - m[:, 0, 1]) / s, s / 4], -1)
            continue
        s = 2 * np.sqrt(1 + m[:, i, i] - m[:, j, j] - m[:, k, k])
        out = np.empty((rows.size, 4))
        out[:, i] = s / 4
        out[:, j] = (m[:, j, i] + m[:, i, j]) / s
        out[:, k] = (m[:, k, i] + m[:, i, k]) / s
        out[:, 3] = (m[:, k, j] - m[:, j, k]) / s
        q[rows] = out
    return q * np.where(q[:, 3:] < 0, -1.0, 1.0)  # w >= 0: one canonical sign


def contact_frames(poses: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(k, 7) contact poses -> (points (k, 3) [m], normals (k, 3), tangents (k, 3)).

    normal = the orientation's z axis, tangent t1 = its x axis.
    """
    poses = np.asarray(poses, dtype=float).reshape(-1, 7)
    q = unit_quaternions(poses[:, 3:])
    # only the z and x columns of the rotation (a new stance's set-up is on the node's
    # path): n = (2(xz + yw), 2(yz - xw), 1 - 2(xx + yy)), t1 = (1 - 2(yy + zz),
    # 2(xy + zw), 2(xz - yw)), all six at once from the products q_a q_b
    products = (q[:, :, None] * q[:, None, :]).reshape(-1, 16)
    terms = products[:, _FIRST] + products[:, _SECOND] * _SIGNS
    terms *= 2.0
    terms[:, _DIAGONAL] = 1.0 - terms[:, _DIAGONAL]
    frames = np.ascontiguousarray(terms.reshape(-1, 2, 3).transpose(1, 0, 2))
    return poses[:, :3].copy(), frames[0], frames[1]


def contact_poses(points, normals, tangents=None) -> np.ndarray:
    """(k, 3) points, normals and optional tangents -> (k, 7) contact poses.

    Without tangents, t1 follows the core's rule (``contacts.default_tangents``) so the
    node rebuilds exactly the stance a core user would.
    """
    from ..contacts import ContactSet  # the same normalization and tangent rule as the core
    stance = ContactSet(points, normals, tangents=tangents)
    rotations = np.stack([stance.tangents, stance.bitangents, stance.normals], axis=2)
    return np.hstack([stance.points, matrices_to_quaternions(rotations)])
