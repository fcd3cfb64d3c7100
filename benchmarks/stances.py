"""Random stances and CoM samples for the benchmarks (protocol of the paper, Section VI).

Kept apart from test/stances.py on purpose: benchmark code never imports test code.

Protocol (paper Sections VI-A/B, the parts it leaves open are chosen here and written down):
- ``contacts`` rectangular contacts (feet or hands) of 0.2 m x 0.1 m (half sizes 0.1, 0.05),
  4 corner points each, friction mu = 0.3, mass 54 kg, gravity 9.81 m/s^2 along -z;
- each rectangle's centre uniform in the box [-0.5, 0.5] x [-0.5, 0.5] x [0, 0.5] m;
- its orientation: a tilt of the normal away from +z, uniform in [0, ``max_tilt``] about a
  random horizontal axis, composed with a uniform yaw about the normal;
- tangents are left to the default rule (t1 = normalize(n x e_y)), which is the rule of
  hpp-centroidal-dynamics, so its generators and ours are the same set;
- CoMs: uniform in the xy bounding box of the contact points enlarged by ``com_margin``
  (a fraction of the box's extent, 10 % per side by default: "a box slightly bigger than the
  convex hull of the contact points"), z = highest contact + 0.9 m (z plays no role, eq. 3).
"""
from __future__ import annotations

import numpy as np

from robust_equilibrium_ros import ContactSet, rectangle_contact_points

FRICTION = 0.3
MASS = 54.0
HALF_SIZES = (0.1, 0.05)
POSITION_BOX = (np.array([-0.5, -0.5, 0.0]), np.array([0.5, 0.5, 0.5]))
MAX_TILT = np.radians(30.0)


def _axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    x, y, z = axis
    skew = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + np.sin(angle) * skew + (1 - np.cos(angle)) * skew @ skew


def random_rotation(rng: np.random.Generator, max_tilt: float = MAX_TILT) -> np.ndarray:
    """Contact frame: z (the normal) tilted by <= max_tilt [rad] from +z, random yaw."""
    yaw = rng.uniform(-np.pi, np.pi)
    heading = rng.uniform(-np.pi, np.pi)
    tilt = rng.uniform(0.0, max_tilt)
    tilt_axis = np.array([np.cos(heading), np.sin(heading), 0.0])
    return _axis_rotation(tilt_axis, tilt) @ _axis_rotation(np.array([0.0, 0.0, 1.0]), yaw)


def random_stance(rng: np.random.Generator, contacts: int = 2, max_tilt: float = MAX_TILT,
                  friction: float = FRICTION, mass: float = MASS) -> ContactSet:
    """``contacts`` random rectangular contacts (4 points each), as one ContactSet."""
    low, high = POSITION_BOX
    points, normals = [], []
    for _ in range(contacts):
        rotation = random_rotation(rng, max_tilt)
        position = rng.uniform(low, high)
        points.append(rectangle_contact_points(position, rotation, HALF_SIZES))
        normals.append(np.tile(rotation[:, 2], (4, 1)))
    return ContactSet(np.vstack(points), np.vstack(normals), friction=friction, mass=mass)


def biped_flat(separation: float = 0.25) -> ContactSet:
    """Two flat feet side by side (a fixed, non-random reference stance)."""
    eye = np.eye(3)
    points = np.vstack([rectangle_contact_points([0.0, y, 0.0], eye, HALF_SIZES)
                        for y in (-separation / 2, separation / 2)])
    return ContactSet(points, np.tile([0.0, 0.0, 1.0], (8, 1)), friction=FRICTION, mass=MASS)


def com_box(stance: ContactSet, com_margin: float = 0.1):
    """(low_xy, high_xy, z) of the CoM sampling box."""
    xy = stance.points[:, :2]
    low, high = xy.min(axis=0), xy.max(axis=0)
    pad = com_margin * np.maximum(high - low, 0.05)
    return low - pad, high + pad, float(stance.points[:, 2].max()) + 0.9


def random_coms(rng: np.random.Generator, stance: ContactSet, count: int = 100,
                com_margin: float = 0.1) -> np.ndarray:
    """(count, 3) CoMs uniform in the enlarged bounding box of the contact points."""
    low, high, z = com_box(stance, com_margin)
    xy = rng.uniform(low, high, size=(count, 2))
    return np.column_stack([xy, np.full(count, z)])
