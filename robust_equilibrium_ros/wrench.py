"""The gravito-inertial wrench (GIW) matrices of eqs. (2)-(3).

w = A f with A = [I_3 ... I_3; p_1^ ... p_k^] (eq. 2); at static equilibrium the GIW is
w0 = D c + d with D = [0; m g^], d = [-m g; 0] (eq. 3), which does not depend on c_z, so
w0 = D_xy c_xy + d. A robust stance replaces d by d - A l (Section V-C).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .cones import INNER, cone_generators, robust_force_offsets
from .contacts import ContactSet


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

    @property
    def weight(self) -> float:
        """m |g| [N]."""
        return self.stance.mass * self.stance.gravity


def build_wrench_model(stance: ContactSet, generators: int = 8, emax: float = 0.0,
                       linearization: str = INNER) -> WrenchModel:
    """Assemble V_w, D_xy and the (robust) d for a stance. Units: N and N m."""
    force_generators = cone_generators(stance, generators, linearization)
    k, m, _ = force_generators.shape
    moments = np.cross(np.repeat(stance.points, m, axis=0), force_generators.reshape(k * m, 3))
    wrench_generators = np.vstack([force_generators.reshape(k * m, 3).T, moments.T])
    weight = stance.mass * stance.gravity
    D_xy = np.zeros((6, 2))
    D_xy[3, 1] = weight     # m g^ c with g = (0, 0, -|g|): torque_x = m|g| c_y
    D_xy[4, 0] = -weight    # torque_y = -m|g| c_x
    offsets = robust_force_offsets(stance, emax)
    d = np.zeros(6)
    d[2] = weight
    d = d - contact_wrench_matrix(stance.points) @ offsets.reshape(-1)
    for array in (wrench_generators, D_xy, d, offsets):
        array.setflags(write=False)
    return WrenchModel(stance, int(generators), float(emax), linearization, force_generators,
                       wrench_generators, D_xy, d, offsets)
