"""The stance: contact points, normals, tangents, friction and the robot's mass.

Frame convention (paper, Section II-A): every quantity is expressed in one inertial frame
whose z axis points up, against gravity ``g = (0, 0, -gravity)``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import kernel
from .lazy import lazy
from .vectors import cross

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


def _row_dots(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a_i . b_i of (k, 3) rows summed as (x + z) + y: the order numpy's einsum used here
    before (two SIMD lanes), written out so that the bits do not depend on the CPU's
    vector width and the C kernel (_stance.c's row_dot) computes the very same ones."""
    return (a[:, 0] * b[:, 0] + a[:, 2] * b[:, 2]) + a[:, 1] * b[:, 1]


def _row_norms(vectors: np.ndarray) -> np.ndarray:
    return np.sqrt(_row_dots(vectors, vectors))


def _row_scales(vectors: np.ndarray) -> np.ndarray:
    """The (k, 1) largest |component| of each row (the rows whose squared norm overflows
    are divided by it first: dividing by an infinite norm would give zero)."""
    return np.abs(vectors).max(axis=1)[:, None]


def _unit_rows(vectors: np.ndarray, name: str) -> np.ndarray:
    norms = _row_norms(vectors)
    if norms.min() < _MIN_NORM:      # one reduction; the row is looked for only then
        bad = np.flatnonzero(norms < _MIN_NORM)
        raise ValueError(f"{name}: row {int(bad[0])} has zero length")
    units = vectors / norms[:, None]
    huge = norms == np.inf
    if huge.any():
        scaled = vectors[huge] / _row_scales(vectors[huge])
        units[huge] = scaled / _row_norms(scaled)[:, None]
    return units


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
    norms = _row_norms(t1)
    if norms.min() < kernel.TANGENT_RULE_SWITCH:
        near_y = norms < kernel.TANGENT_RULE_SWITCH
        t1[near_y] = cross(normals[near_y], np.array([1.0, 0.0, 0.0]))
        norms[near_y] = _row_norms(t1[near_y])
    return t1 / norms[:, None]


def _off_normals(tangents: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """t - (t . n) n of given tangents and unit normals, and their norms; rows where that
    overflows are made from t / max |t_c| (the same direction)."""
    off = tangents - _row_dots(tangents, normals)[:, None] * normals
    norms = _row_norms(off)
    huge = ~np.isfinite(norms)
    if huge.any():
        scaled = tangents[huge] / _row_scales(tangents[huge])
        off[huge] = scaled - _row_dots(scaled, normals[huge])[:, None] * normals[huge]
        norms[huge] = _row_norms(off[huge])
    return off, norms


def _python_frames(points, normals, friction, mass, tangents,
                   gravity) -> tuple[bytes, int, float, float]:
    """ContactSet's checks and frames in numpy: the twin of the C kernel's
    (kernel.contact_set), with the same messages in the same order and the same bits,
    and the way for what the C call does not take. Returns (frames, k, mass, gravity):
    frames = the float64 bytes of points, unit normals, tangents, bitangents (k, 3) and
    friction (k,)."""
    points = as_float_array(points, "points")
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points: expected shape (k, 3), got {points.shape}")
    k = points.shape[0]
    if k == 0:
        raise ValueError("points: a stance needs at least one contact point")
    if np.abs(points).max() > MAX_COORDINATE:
        raise ValueError(f"points: coordinates beyond {MAX_COORDINATE:g} m from the frame's "
                         "origin; express the stance in a local frame")
    normals = as_float_array(normals, "normals")
    if normals.shape != points.shape:
        raise ValueError(f"normals: expected shape {points.shape}, got {normals.shape}")
    with np.errstate(over="ignore"):        # huge rows: _unit_rows rescales them
        normals = _unit_rows(normals, "normals")
    if _finite_number(friction):
        friction = np.full(k, float(friction))
    else:
        friction = as_float_array(friction, "friction")
    if friction.ndim == 0:
        friction = np.full(k, float(friction))
    if friction.shape != (k,):
        raise ValueError(f"friction: expected a scalar or shape ({k},), got {friction.shape}")
    if friction.min() <= 0:
        raise ValueError("friction: coefficients must be > 0")
    mass = _as_scalar(mass, "mass")
    if mass <= 0:
        raise ValueError("mass: must be > 0 kg")
    gravity = _as_scalar(gravity, "gravity")
    if gravity <= 0:
        raise ValueError("gravity: must be > 0 m/s^2")
    if tangents is None:
        tangents = default_tangents(normals)
    else:
        tangents = as_float_array(tangents, "tangents")
        if tangents.shape != normals.shape:
            raise ValueError(f"tangents: expected shape {normals.shape}, got {tangents.shape}")
        with np.errstate(over="ignore", invalid="ignore"):   # huge rows: rescaled
            tangents, norms = _off_normals(tangents, normals)
        if norms.min() < kernel.MIN_TANGENT_NORM:
            bad = np.flatnonzero(norms < kernel.MIN_TANGENT_NORM)
            raise ValueError(f"tangents: row {int(bad[0])} is zero or parallel to its normal")
        tangents = tangents / norms[:, None]
    frames = np.concatenate((points.ravel(), normals.ravel(), tangents.ravel(),
                             cross(normals, tangents).ravel(), friction))
    return frames.tobytes(), k, mass, gravity


def _converted(points, normals, friction, mass, tangents, gravity) -> tuple:
    """The arguments as the C call takes them (C-contiguous float64 arrays, floats), or
    ValueError where one cannot be (then _python_frames says which, in its order)."""
    def array(value, name):
        return np.asarray(as_float_array(value, name, copy=False, finite=False), order="C")
    if not _finite_number(friction) and type(friction) is not float:
        friction = array(friction, "friction")
    return (array(points, "points"), array(normals, "normals"), friction,
            mass if _finite_number(mass) else _as_scalar(mass, "mass"),
            None if tangents is None else array(tangents, "tangents"),
            gravity if _finite_number(gravity) else _as_scalar(gravity, "gravity"))


def _checked_frames(points, normals, friction, mass, tangents,
                    gravity) -> tuple[bytes, int, float, float]:
    """(frames, k, mass, gravity) of _python_frames, in one C call where it can be."""
    checked = kernel.contact_set(points, normals, friction, mass, tangents, gravity)
    if checked is not None:
        return checked
    try:
        converted = _converted(points, normals, friction, mass, tangents, gravity)
    except ValueError:
        converted = None
    if converted is not None:
        checked = kernel.contact_set(*converted)
    if checked is None:
        checked = _python_frames(points, normals, friction, mass, tangents, gravity)
    return checked


def _frame_rows(block: int, doc: str) -> lazy:
    """A lazy (k, 3) read-only view of the stance's frames, rows ``block`` (0 points,
    1 normals, 2 tangents, 3 bitangents)."""
    def rows(stance: ContactSet) -> np.ndarray:
        k = stance._k
        return np.frombuffer(stance._frames, count=3 * k, offset=24 * k * block).reshape(k, 3)
    rows.__doc__ = doc
    return lazy(rows)


def _frame_friction(stance: ContactSet) -> np.ndarray:
    """(k,) Coulomb coefficient mu_i of each point."""
    return np.frombuffer(stance._frames, count=stance._k, offset=96 * stance._k)


@dataclass(frozen=True, eq=False, init=False)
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

    The checks and the frames are one C call (kernel.contact_set; _python_frames is its
    numpy twin, and the way for inputs it does not take: lists, other dtypes, strided
    arrays). The stance keeps their float64 buffer; points, normals, tangents,
    bitangents (t2 = n x t1) and friction (k,) are read-only views of it, made when
    first read (a model built from a new stance often never reads them).
    """

    points: np.ndarray = _frame_rows(0, "(k, 3) contact points p_i [m].")
    normals: np.ndarray = _frame_rows(1, "(k, 3) unit contact normals n_i.")
    friction: np.ndarray = lazy(_frame_friction)
    mass: float = 54.0
    tangents: np.ndarray = _frame_rows(2, "(k, 3) unit first tangents t1, orthogonal to n.")
    gravity: float = STANDARD_GRAVITY

    def __init__(self, points, normals, friction=0.3, mass: float = 54.0, tangents=None,
                 gravity: float = STANDARD_GRAVITY) -> None:
        frames, k, mass, gravity = _checked_frames(points, normals, friction, mass,
                                                   tangents, gravity)
        self.__dict__.update(_frames=frames, _k=k, mass=mass, gravity=gravity)

    bitangents = _frame_rows(3, "(k, 3) unit second tangents t2 = n x t1.")

    @classmethod
    def _checked(cls, frames: bytes, k: int, mass: float, gravity: float) -> ContactSet:
        """A stance whose arrays the C kernel has already checked and completed exactly
        as ``__init__`` would (methods/direct.py): ``frames`` holds points, normals,
        tangents, bitangents (k, 3) and friction (k,) as float64 from its start (and
        anything after)."""
        stance = object.__new__(cls)
        stance.__dict__.update(_frames=frames, _k=k, mass=mass, gravity=gravity)
        return stance

    @property
    def size(self) -> int:
        """Number of contact points k."""
        return self._k

    def key(self, decimals: int = 9) -> bytes:
        """A hashable digest of the stance's content (rounded to ``decimals``)."""
        # points, normals, tangents, friction, mass, gravity in one array, rounded once
        # (10 k + 2 numbers: k is implied by the length): the frames' first 9 k values,
        # then friction (after the bitangents)
        k = self._k
        frames = np.frombuffer(self._frames, count=13 * k)
        values = np.concatenate((frames[:9 * k], frames[12 * k:], (self.mass, self.gravity)))
        return np.round(values, decimals).tobytes()

    def is_quasi_flat(self) -> bool:
        """True when -g (straight up) lies inside every true (circular) friction cone.

        Section IV-B: the angle between n_i and e_z must not exceed atan(mu_i).
        """
        cos_angle = self.normals[:, 2]
        return bool(np.all(cos_angle >= 1.0 / np.sqrt(1.0 + self.friction ** 2)
                           - kernel.QUASI_FLAT_SLACK))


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
