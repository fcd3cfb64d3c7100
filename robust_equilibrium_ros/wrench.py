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

from .cones import INNER, cone_generators, robust_force_offsets
from .contacts import ContactSet

_ORIGIN_GRID = 8.0  # [m], a power of two
#: emax beyond this many weights is refused: d - A l would cancel terms ~emax |p| down to
#: ~W, losing every digit (emax = 1e300 N ended in HiGHS status "Empty" instead of an
#: answer). Any emax above ~W already empties flat stances; 1e6 W is far past useful.
_MAX_EMAX_PER_WEIGHT = 1e6


def cross_matrix(vectors: np.ndarray) -> np.ndarray:
    """(..., 3) -> (..., 3, 3) skew matrices v^ with v^ x = v x x."""
    x, y, z = vectors[..., 0], vectors[..., 1], vectors[..., 2]
    zero = np.zeros_like(x)
    return np.stack([np.stack([zero, -z, y], -1),
                     np.stack([z, zero, -x], -1),
                     np.stack([-y, x, zero], -1)], -2)


def contact_wrench_matrix(points: np.ndarray) -> np.ndarray:
    """A of eq. (2): (6, 3k), maps stacked contact forces [N] to the GIW [N, N m]."""
    k = points.shape[0]
    top = np.tile(np.eye(3), (1, k))
    bottom = np.concatenate(list(cross_matrix(points)), axis=1)
    return np.vstack([top, bottom])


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
    origin = _ORIGIN_GRID * np.round(stance.points.mean(axis=0) / _ORIGIN_GRID)
    arms = stance.points - origin
    moments = np.cross(np.repeat(arms, m, axis=0), force_generators.reshape(k * m, 3))
    wrench_generators = np.vstack([force_generators.reshape(k * m, 3).T, moments.T])
    weight = stance.mass * stance.gravity
    D_xy = np.zeros((6, 2))
    D_xy[3, 1] = weight     # m g^ c with g = (0, 0, -|g|): torque_x = m|g| c_y
    D_xy[4, 0] = -weight    # torque_y = -m|g| c_x
    offsets = robust_force_offsets(stance, emax)
    if float(emax) > _MAX_EMAX_PER_WEIGHT * weight:
        raise ValueError(f"emax: {float(emax):g} N is more than {_MAX_EMAX_PER_WEIGHT:g} times "
                         f"the robot's weight ({weight:g} N); the robust shift d - A l "
                         "cannot be computed in float64 that far out")
    d = np.zeros(6)
    d[2] = weight
    d = d - contact_wrench_matrix(arms) @ offsets.reshape(-1)
    d = d - D_xy @ origin[:2]
    for array in (wrench_generators, D_xy, d, offsets, origin):
        array.setflags(write=False)
    return WrenchModel(stance, int(generators), float(emax), linearization, force_generators,
                       wrench_generators, D_xy, d, offsets, origin)
