"""Example stances shared by the demo, the demo client, the tests and the benchmarks.

ROS-free, like the rest of the core. Three kinds:

- ``biped_stance``: a humanoid's two flat feet as raw arrays (points, normals, tangents),
  the stance the ROS demo client publishes and the node tests use;
- ``sloped_biped``: two feet that may stand on slopes or a step, as a ContactSet (the core
  demo's scenes);
- ``random_stance`` / ``random_coms``: the random protocol of the benchmarks (the paper's
  Sections VI-A/B, with the choices it leaves open written down below).

Random protocol:
- ``contacts`` rectangular contacts (feet or hands) of 0.2 m x 0.1 m (half sizes 0.1, 0.05),
  4 corner points each, friction mu = 0.3, mass 54 kg, gravity 9.81 m/s^2 along -z;
- each rectangle's centre uniform in the box [-0.5, 0.5] x [-0.5, 0.5] x [0, 0.5] m;
- its orientation: a tilt of the normal away from +z, uniform in [0, ``max_tilt``] about a
  random horizontal axis, composed with a uniform yaw about the normal
  (``random_tilted_rotation``);
- tangents are left to the default rule (t1 = normalize(n x e_y)), which is the rule of
  hpp-centroidal-dynamics, so its generators and ours are the same set;
- CoMs: uniform in the xy bounding box of the contact points enlarged by ``com_margin``
  (a fraction of the box's extent, 10 % per side by default: "a box slightly bigger than the
  convex hull of the contact points"), z = highest contact + 0.9 m (z plays no role, eq. 3).
"""
from __future__ import annotations

import numpy as np

from .contacts import ContactSet, rectangle_contact_points, rectangle_contacts

FRICTION = 0.3
MASS = 54.0                        # [kg]
HALF_SIZES = (0.1, 0.05)           # [m], the random protocol's rectangles
FOOT_HALF_SIZES = (0.11, 0.06)     # [m], a humanoid sole (sloped_biped)
POSITION_BOX = (np.array([-0.5, -0.5, 0.0]), np.array([0.5, 0.5, 0.5]))
MAX_TILT = np.radians(30.0)


# --------------------------------------------------------------------------- rotations

def rotation_about(axis, angle) -> np.ndarray:
    """Rodrigues' rotation matrix about a (not necessarily unit) axis, angle [rad]."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    x, y, z = axis
    skew = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + np.sin(angle) * skew + (1 - np.cos(angle)) * skew @ skew


def random_tilted_rotation(rng: np.random.Generator, max_tilt: float = MAX_TILT) -> np.ndarray:
    """A random yaw followed by a tilt of up to ``max_tilt`` [rad] about a random
    horizontal axis; the z column (the contact normal) is at most ``max_tilt`` from e_z.
    Draws, in this order: yaw, the tilt axis' heading, the tilt."""
    yaw = rotation_about([0, 0, 1], rng.uniform(-np.pi, np.pi))
    heading = rng.uniform(-np.pi, np.pi)
    tilt = rotation_about([np.cos(heading), np.sin(heading), 0.0], rng.uniform(0, max_tilt))
    return tilt @ yaw


def roll_pitch_rotation(roll: float, pitch: float) -> np.ndarray:
    """R = R_y(pitch) R_x(roll) [rad]."""
    cr, sr, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    return ry @ rx


# ----------------------------------------------------------------------------- bipeds

def foot_corners(centre, yaw: float, half_sizes=(0.1, 0.05)) -> np.ndarray:
    """(4, 3) corners of a flat rectangular sole [m], counter-clockwise from above."""
    c, s = np.cos(yaw), np.sin(yaw)
    local = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * half_sizes
    return np.column_stack([np.asarray(centre[:2]) + local @ np.array([[c, s], [-s, c]]),
                            np.full(4, centre[2])])


def biped_stance(step_length: float = 0.0, stance_width: float = 0.2,
                 single_support: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A humanoid's feet on flat ground (the ROS demo's stance), world frame, z up.

    Args:
        step_length: how far [m] the left foot is ahead (x) of the right one.
        stance_width: distance [m] between the feet centres along y.
        single_support: only the right foot touches the ground.
    Returns:
        (points (k, 3), normals (k, 3), tangents (k, 3)), k = 4 or 8.
    """
    right = foot_corners((0.0, -stance_width / 2, 0.0), 0.0)
    left = foot_corners((step_length, stance_width / 2, 0.0), 0.0)
    points = right if single_support else np.vstack([right, left])
    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    tangents = np.tile([1.0, 0.0, 0.0], (len(points), 1))
    return points, normals, tangents


def sloped_biped(left_tilt=(0.0, 0.0), right_tilt=(0.0, 0.0), step=0.0,
                 friction=0.5) -> ContactSet:
    """Two feet 0.2 m apart, each tilted by (roll, pitch) [rad]; ``step`` [m] raises and
    advances the left one (the core demo's scenes). Soles of FOOT_HALF_SIZES, 54 kg."""
    feet = [rectangle_contacts([step, 0.1, step / 2], roll_pitch_rotation(*left_tilt),
                               FOOT_HALF_SIZES),
            rectangle_contacts([0.0, -0.1, 0.0], roll_pitch_rotation(*right_tilt),
                               FOOT_HALF_SIZES)]
    points, normals, tangents = (np.vstack(parts) for parts in zip(*feet))
    return ContactSet(points, normals, friction=friction, mass=MASS, tangents=tangents)


# -------------------------------------------------------------------- random protocol

def random_stance(rng: np.random.Generator, contacts: int = 2, max_tilt: float = MAX_TILT,
                  friction: float = FRICTION, mass: float = MASS) -> ContactSet:
    """``contacts`` random rectangular contacts (4 points each), as one ContactSet.
    Per contact it draws the rotation (``random_tilted_rotation``), then the centre."""
    low, high = POSITION_BOX
    points, normals = [], []
    for _ in range(contacts):
        rotation = random_tilted_rotation(rng, max_tilt)
        position = rng.uniform(low, high)
        points.append(rectangle_contact_points(position, rotation, HALF_SIZES))
        normals.append(np.tile(rotation[:, 2], (4, 1)))
    return ContactSet(np.vstack(points), np.vstack(normals), friction=friction, mass=mass)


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
