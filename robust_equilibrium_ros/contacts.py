"""The stance: contact points, normals, tangents, friction and the robot's mass.

Frame convention (paper, Section II-A): every quantity is expressed in one inertial frame
whose z axis points up, against gravity ``g = (0, 0, -gravity)``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import kernel
from .lazy import lazy
from .vectors import cross, row_norms

STANDARD_GRAVITY = 9.81  # [m/s^2], the paper's value
_MIN_NORM = kernel.MIN_NORMAL_NORM  # a shorter normal is zero (the C checks' too)
#: Largest accepted |coordinate| of a contact point [m]. Moments are taken about a point
#: near the contacts (wrench.py), so a stance far from the world origin is fine, but the
#: polygon tolerances (~1e-9 m) fall below float64 resolution past ~1e7 m, where pp was
#: measured to return wrong regions. 1000 km leaves a wide margin; use a local frame
#: beyond it. (The C stance set-up's bound, read from the kernel.)
MAX_COORDINATE = kernel.MAX_COORDINATE


def as_float_array(value, name: str, copy: bool = True, finite: bool = True) -> np.ndarray:
    """``value`` as float64 (a copy when ``copy``: a stance keeps its arrays read-only),
    finite when ``finite``, or ValueError naming the field (strings, complex values...)."""
    try:
        if isinstance(value, np.ndarray) and value.dtype.kind in "fiu":
            # the common case, without inspection
            array = value.astype(np.float64, copy=copy)
        else:
            if np.iscomplexobj(value):
                raise TypeError("complex values")
            array = np.array(value, dtype=float) if copy else np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError) as error:
        raise ValueError(f"{name}: not a numeric array ({error})") from None
    if finite and not np.isfinite(array).all():
        raise ValueError(f"{name}: contains NaN or inf")
    return array


def _finite_number(value) -> bool:
    """A plain float or int with a finite float value (an int past 1e308 has none)."""
    return (type(value) is float and math.isfinite(value)) or \
        (type(value) is int and abs(value) < 1e308)


def _as_scalar(value, name: str) -> float:
    if _finite_number(value):
        return float(value)
    array = as_float_array(value, name)
    if array.size != 1:
        raise ValueError(f"{name}: expected a scalar, got shape {array.shape}")
    return float(array.reshape(()))


def _unit_rows(vectors: np.ndarray, name: str) -> np.ndarray:
    norms = row_norms(vectors)
    if norms.min() < _MIN_NORM:      # one reduction; the row is looked for only then
        bad = np.flatnonzero(norms < _MIN_NORM)
        raise ValueError(f"{name}: row {int(bad[0])} has zero length")
    return vectors / norms[:, None]


def default_tangents(normals: np.ndarray) -> np.ndarray:
    """First tangent t1 of each contact when the user gives none.

    Rule (the one of hpp-centroidal-dynamics, so that generators match the authors'
    library): ``t1 = normalize(n x e_y)``, or ``normalize(n x e_x)`` when n is (nearly)
    parallel to e_y.

    Args:
        normals: (k, 3) unit normals.
    Returns:
        (k, 3) unit tangents orthogonal to the normals.
    """
    t1 = cross(normals, np.array([0.0, 1.0, 0.0]))
    norms = row_norms(t1)
    if norms.min() < kernel.TANGENT_RULE_SWITCH:
        near_y = norms < kernel.TANGENT_RULE_SWITCH
        t1[near_y] = cross(normals[near_y], np.array([1.0, 0.0, 0.0]))
        norms[near_y] = row_norms(t1[near_y])
    return t1 / norms[:, None]


@dataclass(frozen=True, eq=False)
class ContactSet:
    """A stance: k contact points with their friction cones, and the robot's mass.

    Args:
        points: (k, 3) contact points p_i [m], z up.
        normals: (k, 3) contact normals n_i pointing into the robot (normalized here).
        friction: Coulomb coefficient mu, scalar or (k,), > 0.
        mass: robot mass m [kg], > 0.
        tangents: optional (k, 3) first tangent t1 per point; its component along the
            normal is removed. None uses :func:`default_tangents`.
        gravity: |g| [m/s^2], > 0; gravity acts along -z.

    Raises:
        ValueError naming the field for NaN/inf, wrong shapes, zero normals, tangents
        parallel to their normal, friction <= 0, mass <= 0, gravity <= 0, k = 0 or a
        point farther than MAX_COORDINATE from the origin.
    """

    points: np.ndarray
    normals: np.ndarray
    friction: np.ndarray | float = 0.3
    mass: float = 54.0
    tangents: np.ndarray | None = None
    gravity: float = STANDARD_GRAVITY
    bitangents: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        points = as_float_array(self.points, "points")
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValueError(f"points: expected shape (k, 3), got {points.shape}")
        k = points.shape[0]
        if k == 0:
            raise ValueError("points: a stance needs at least one contact point")
        if np.abs(points).max() > MAX_COORDINATE:
            raise ValueError(f"points: coordinates beyond {MAX_COORDINATE:g} m from the frame's "
                             "origin; express the stance in a local frame")
        normals = as_float_array(self.normals, "normals")
        if normals.shape != points.shape:
            raise ValueError(f"normals: expected shape {points.shape}, got {normals.shape}")
        normals = _unit_rows(normals, "normals")
        if _finite_number(self.friction):
            friction = np.full(k, float(self.friction))
        else:
            friction = as_float_array(self.friction, "friction")
        if friction.ndim == 0:
            friction = np.full(k, float(friction))
        if friction.shape != (k,):
            raise ValueError(f"friction: expected a scalar or shape ({k},), got {friction.shape}")
        if friction.min() <= 0:
            raise ValueError("friction: coefficients must be > 0")
        mass = _as_scalar(self.mass, "mass")
        if mass <= 0:
            raise ValueError("mass: must be > 0 kg")
        gravity = _as_scalar(self.gravity, "gravity")
        if gravity <= 0:
            raise ValueError("gravity: must be > 0 m/s^2")
        tangents = self._tangents(normals)
        bitangents = cross(normals, tangents)
        for name, value in (("points", points), ("normals", normals), ("friction", friction),
                            ("tangents", tangents), ("bitangents", bitangents)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "mass", mass)
        object.__setattr__(self, "gravity", gravity)

    @classmethod
    def _checked(cls, frames: bytes, k: int, mass: float, gravity: float) -> ContactSet:
        """A stance whose arrays the C kernel has already checked and completed exactly
        as ``__post_init__`` would (methods/direct.py): ``frames`` holds points, normals,
        tangents, bitangents (k, 3) and friction (k,) as float64 from its start (and
        anything after). The arrays are read-only views of it, made when first read."""
        stance = object.__new__(_FramedContactSet)
        stance.__dict__.update(_frames=frames, _k=k, mass=mass, gravity=gravity)
        return stance

    def _tangents(self, normals: np.ndarray) -> np.ndarray:
        if self.tangents is None:
            return default_tangents(normals)
        tangents = as_float_array(self.tangents, "tangents")
        if tangents.shape != normals.shape:
            raise ValueError(f"tangents: expected shape {normals.shape}, got {tangents.shape}")
        tangents -= np.einsum("ij,ij->i", tangents, normals)[:, None] * normals
        norms = row_norms(tangents)
        if norms.min() < kernel.MIN_TANGENT_NORM:
            bad = np.flatnonzero(norms < kernel.MIN_TANGENT_NORM)
            raise ValueError(f"tangents: row {int(bad[0])} is zero or parallel to its normal")
        return tangents / norms[:, None]

    @property
    def size(self) -> int:
        """Number of contact points k."""
        return self.points.shape[0]

    def key(self, decimals: int = 9) -> bytes:
        """A hashable digest of the stance's content (rounded to ``decimals``)."""
        # one array, rounded once (10 k + 2 numbers: k is implied by the length)
        values = np.concatenate((self.points.ravel(), self.normals.ravel(),
                                 self.tangents.ravel(), self.friction,
                                 (self.mass, self.gravity)))
        return np.round(values, decimals).tobytes()

    def is_quasi_flat(self) -> bool:
        """True when -g (straight up) lies inside every true (circular) friction cone.

        Section IV-B: the angle between n_i and e_z must not exceed atan(mu_i).
        """
        cos_angle = self.normals[:, 2]
        return bool(np.all(cos_angle >= 1.0 / np.sqrt(1.0 + self.friction ** 2)
                           - kernel.QUASI_FLAT_SLACK))


def _frame_rows(stance: _FramedContactSet, block: int) -> np.ndarray:
    k = stance._k
    return np.frombuffer(stance._frames, count=3 * k, offset=24 * k * block).reshape(k, 3)


class _FramedContactSet(ContactSet):
    """ContactSet._checked's stance: the same attributes, read from the C kernel's
    buffer on first access (a model built from raw arrays often never reads them)."""

    @lazy
    def points(self) -> np.ndarray:
        return _frame_rows(self, 0)

    @lazy
    def normals(self) -> np.ndarray:
        return _frame_rows(self, 1)

    @lazy
    def tangents(self) -> np.ndarray:
        return _frame_rows(self, 2)

    @lazy
    def bitangents(self) -> np.ndarray:
        return _frame_rows(self, 3)

    @lazy
    def friction(self) -> np.ndarray:
        return np.frombuffer(self._frames, count=self._k, offset=96 * self._k)

    @property
    def size(self) -> int:
        return self._k

    def key(self, decimals: int = 9) -> bytes:
        # ContactSet.key's values in its order (points, normals, tangents are the
        # buffer's first 9 k values, friction follows the bitangents), from one view
        k = self._k
        frames = np.frombuffer(self._frames, count=13 * k)
        values = np.concatenate((frames[:9 * k], frames[12 * k:], (self.mass, self.gravity)))
        return np.round(values, decimals).tobytes()


def rectangle_contact_points(position, rotation, half_sizes) -> np.ndarray:
    """The 4 corner points of a rectangular contact (a foot sole, a hand on a flat grip).

    Args:
        position: (3,) centre of the rectangle [m] in the world frame.
        rotation: (3, 3) rotation matrix of the contact frame; its z column is the normal.
        half_sizes: (2,) half length along the frame's x and half width along its y [m].
    Returns:
        (4, 3) corners, counter-clockwise seen from the normal.
    """
    position = as_float_array(position, "position").reshape(3)
    rotation = as_float_array(rotation, "rotation")
    if rotation.shape != (3, 3):
        raise ValueError(f"rotation: expected shape (3, 3), got {rotation.shape}")
    if not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-6):
        raise ValueError("rotation: not orthonormal")
    half = as_float_array(half_sizes, "half_sizes").reshape(2)
    if np.any(half <= 0):
        raise ValueError("half_sizes: must be > 0")
    signs = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float)
    local = np.column_stack([signs * half, np.zeros(4)])
    return position + local @ rotation.T


def rectangle_contacts(position, rotation, half_sizes):
    """Corner points and their (shared) normal and tangent for one rectangular contact.

    Returns:
        (points (4, 3), normals (4, 3), tangents (4, 3)); normal = rotation's z column,
        tangent = its x column.
    """
    points = rectangle_contact_points(position, rotation, half_sizes)
    rotation = np.asarray(rotation, dtype=float)
    return points, np.tile(rotation[:, 2], (4, 1)), np.tile(rotation[:, 0], (4, 1))
