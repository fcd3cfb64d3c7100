"""The gravito-inertial wrench (GIW) matrices of eqs. (2)-(3).

w = A f with A = [I_3 ... I_3; p_1^ ... p_k^] (eq. 2); at static equilibrium the GIW is
w0 = D c + d with D = [0; m g^], d = [-m g; 0] (eq. 3), which does not depend on c_z, so
w0 = D_xy c_xy + d. A robust stance replaces d by d - A l (Section V-C).

Moments are taken about a reference point ``origin`` near the contacts, not about the
world origin: for contacts 1 km away the moment rows of V_w would be ~1e3 times its force
rows, and both HiGHS (status Unknown) and cdd (wrong face lists) fail on that. Taking
moments about o is the row operation T = [I 0; -o^ I] on w = A f = D_xy c + d, which keeps
the solution set: T V_w are the generators' moments about o, T D_xy = D_xy (its force rows
are zero), and T d = d_o - D_xy o, where d_o is d written with the points p_i - o. So every
method still works in world coordinates c. ``origin`` is the points' mean rounded to a
multiple of 8 m: zero (no change at all) for stances near the world origin, and p_i - o
is computed exactly.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import kernel
from .cones import INNER, cone_generators, robust_force_offsets
from .contacts import ContactSet
from .vectors import cross

_ORIGIN_GRID = kernel.ORIGIN_GRID  # [m], a power of two (8; the C set-up's too)
#: emax beyond this many weights is refused: d - A l would cancel terms ~emax |p| down to
#: ~W, losing every digit (emax = 1e300 N ended in HiGHS status "Empty" instead of an
#: answer). Any emax above ~W already empties flat stances; 1e6 W is far past useful.
#: (The C set-up's bound, read from the kernel.)
MAX_EMAX_PER_WEIGHT = kernel.MAX_EMAX_PER_WEIGHT


def check_emax_against_weight(emax: float, weight: float) -> None:
    """ValueError when emax [N] exceeds MAX_EMAX_PER_WEIGHT times the weight [N]."""
    if float(emax) > MAX_EMAX_PER_WEIGHT * weight:
        raise ValueError(f"emax: {float(emax):g} N is more than {MAX_EMAX_PER_WEIGHT:g} times "
                         f"the robot's weight ({weight:g} N); the robust shift d - A l "
                         "cannot be computed in float64 that far out")


def moment_origin(points: np.ndarray) -> np.ndarray:
    """The reference point o [m] of the moment rows: the points' mean rounded to a
    multiple of 8 m (module docstring)."""
    # np.mean's own sum and division (bit for bit) without its ~10 us of dispatch
    mean = np.add.reduce(points, axis=0) / points.shape[0]
    return _ORIGIN_GRID * np.round(mean / _ORIGIN_GRID)


def generator_wrenches(arms: np.ndarray, force_generators: np.ndarray) -> np.ndarray:
    """V_w = A V_f (Section II-E): (6, k m), column i m + j = (g_ij, arm_i x g_ij), for
    (k, m, 3) force generators at points with moment arms (k, 3) [m]."""
    k, m, _ = force_generators.shape
    columns = np.empty((6, k * m))
    columns[:3] = force_generators.reshape(k * m, 3).T
    columns[3:] = cross(arms[:, None, :], force_generators).reshape(k * m, 3).T
    return columns


def gravito_inertial_offset(arms: np.ndarray, offsets: np.ndarray, weight: float,
                            origin: np.ndarray) -> np.ndarray:
    """d of eq. (3), robust (d - A l, Section V-C) and about the origin o: (6,) [N, N m].

    d = (0, 0, W, 0, 0, 0) - A l, then T d = d - D_xy o (module docstring)."""
    d = -wrench_of_forces(arms, offsets) if offsets.any() else np.zeros(6)
    d[2] += weight
    d[3] -= weight * origin[1]      # D_xy o: torque_x += W o_y, torque_y -= W o_x
    d[4] += weight * origin[0]
    return d


def wrench_of_forces(arms: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """w = A f of eq. (2) for forces f_i [N] at points with moment arms p_i - o [m]: the
    (6,) stacked net force and net moment [N, N m]."""
    return np.concatenate([forces.sum(axis=0), cross(arms, forces).sum(axis=0)])


@dataclass(frozen=True)
class WrenchModel:
    """Everything the methods share for one stance, one linearization and one emax.

    Attributes:
        stance: the contacts.
        generators: m, generators per point.
        force_error_bound: emax [N].
        force_generators: V_f as (k, m, 3) unit directions.
        wrench_generators: V_w = A V_f, (6, k m); column i*m + j is generator j of point i.
        D_xy: (6, 2) CoM-to-GIW map of eq. (3) restricted to c_xy.
        d: (6,) GIW offset, already robust: d - A l (Section V-C).
        force_offsets: (k, 3) the robust shifts l_i [N] (zero when emax = 0).
        origin: (3,) the point [m] about which the moment rows are taken (see above).
    """

    stance: ContactSet
    generators: int
    force_error_bound: float
    linearization: str
    force_generators: np.ndarray
    wrench_generators: np.ndarray
    D_xy: np.ndarray
    d: np.ndarray
    force_offsets: np.ndarray
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def weight(self) -> float:
        """m |g| [N]."""
        return self.stance.mass * self.stance.gravity


def build_wrench_model(stance: ContactSet, generators: int = 8, emax: float = 0.0,
                       linearization: str = INNER) -> WrenchModel:
    """Assemble V_w, D_xy and the (robust) d for a stance. Units: N and N m; moments
    about ``origin`` (module docstring)."""
    force_generators = cone_generators(stance, generators, linearization)
    k, m, _ = force_generators.shape
    weight = stance.mass * stance.gravity
    offsets = robust_force_offsets(stance, emax)      # validates emax
    check_emax_against_weight(emax, weight)
    origin = moment_origin(stance.points)
    arms = stance.points - origin
    wrench_generators = generator_wrenches(arms, force_generators)
    D_xy = np.zeros((6, 2))
    D_xy[3, 1] = weight     # m g^ c with g = (0, 0, -|g|): torque_x = m|g| c_y
    D_xy[4, 0] = -weight    # torque_y = -m|g| c_x
    d = gravito_inertial_offset(arms, offsets, weight, origin)
    for array in (wrench_generators, D_xy, d, offsets, origin):
        array.setflags(write=False)
    return WrenchModel(stance, int(generators), float(emax), linearization, force_generators,
                       wrench_generators, D_xy, d, offsets, origin)


def newton_euler_wrench(coms, accelerations, mass: float, gravity: float,
                        origin=(0.0, 0.0, 0.0)) -> np.ndarray:
    """The contact wrench that moves the CoM with a given acceleration: eqs. (2)-(3)
    generalized to dynamics (Newton-Euler, zero angular-momentum rate about the CoM).

    With g = (0, 0, -gravity) the contact forces must satisfy

        sum_i f_i             = F = m (a - g)                      [N]
        sum_i (p_i - o) x f_i = (c - o) x F                        [N m]

    so the wrench returned is w = (F, (c - o) x F), the one A f of eq. (2) must equal
    (before the robust shift - A l of Section V-C). With a = 0 it is eq. (3)'s
    w0 = D c + d, about o. Shared by the dynamic-equilibrium queries and the contact
    forces of a (CoM, acceleration) pair.

    Args:
        coms: (n, 3) or (3,) CoM positions c [m], world frame, z up.
        accelerations: (n, 3) or (3,) CoM accelerations a [m/s^2], same frame.
        mass: m [kg]; gravity: |g| [m/s^2].
        origin: (3,) the point o [m] the moments are taken about (wrench.moment_origin).
    Returns:
        (n, 6) or (6,) wrenches: net force [N], net moment about o [N m].
    """
    coms = np.asarray(coms, dtype=float)
    accelerations = np.asarray(accelerations, dtype=float)
    force = mass * accelerations
    force = force + np.array([0.0, 0.0, mass * gravity])
    arms = coms - np.asarray(origin, dtype=float)
    force, arms = np.broadcast_arrays(force, arms)
    return np.concatenate([force, cross(arms, force)], axis=-1)
