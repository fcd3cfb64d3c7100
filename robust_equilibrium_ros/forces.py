"""Contact forces that balance a CoM (a QP) and its force-error margin (an LP).

Newton-Euler with zero angular-momentum rate (eq. 2 with L' = 0), moments about the
stance's reference point o (wrench.py, ``moment_origin``):

    sum_i f_i                = m (a - g)                      [N]
    sum_i (p_i - o) x f_i    = (c - o) x m (a - g)            [N m]

with g = (0, 0, -|g|); a = 0 is static equilibrium, where the right-hand side is
w0 = D_xy c_xy + d of eq. (3). Each force lies in its linearized cone shifted by the robust
apex l_i = emax (sqrt(2) + mu_i) / mu_i n_i (Section V-B): f_i - l_i in cone(G_i), G_i the
(3, m) unit generators of point i (cones.py).

Three problems, one object per model (:class:`ForceDistribution`):

- the verdict LP, LP (5) with the robust shift and any acceleration (when the model's own
  test cannot answer: a non-zero acceleration on ip/ipr/qf, an emax other than the
  model's, or qf's hull test, which is about the true cones);
- the minimum-norm QP (force_qp.py, ``ContactForceQP``: a C active-set solver, proxsuite
  and HiGHS behind it), only for CoMs that the exact verdict says are balanced, each
  answer re-checked (the fallbacks' answers polished to exactness first);
- the force-margin LP (force_margin.py, ``WrenchLP``: HiGHS, then a warm dual simplex in
  C), the largest emax still balanced; the verdict LP is its sibling there.

This module holds the pieces that tie them to a model: the target wrench, the pyramids'
faces and :class:`ForceDistribution`.

The Newton-Euler wrench is wrench.newton_euler_wrench, the one the dynamic checks of the
methods use (:func:`target_wrench` adds a static shortcut).
"""
from __future__ import annotations

from collections.abc import Callable
from functools import cached_property

import numpy as np

from . import kernel
from .contacts import ContactSet, as_float_array
from .errors import EquilibriumError
from .force_margin import WrenchLP, robust_shift_per_newton
from .force_qp import ContactForceQP
from .solvers import LPStatus, solve_lp
from .vectors import cross
from .wrench import generator_wrenches, newton_euler_wrench


def target_wrench(stance: ContactSet, origin: np.ndarray, coms: np.ndarray,
                  accelerations: np.ndarray | None) -> np.ndarray:
    """The wrench the contact forces must produce, (n, 6) [N, N m], moments about o:
    wrench.newton_euler_wrench (eq. 2, L' = 0) for (n, 3) CoMs and accelerations; None:
    static, eq. (3)'s (0, 0, W, W (c_y - o_y), -W (c_x - o_x), 0) for (n, 2) or (n, 3)
    CoMs (c_z plays no role), without the cross products."""
    if accelerations is not None:
        return newton_euler_wrench(coms, accelerations, stance.mass, stance.gravity, origin)
    weight = stance.mass * stance.gravity
    wrench = np.zeros((coms.shape[0], 6))
    wrench[:, 2] = weight
    wrench[:, 3] = weight * (coms[:, 1] - origin[1])
    wrench[:, 4] = -weight * (coms[:, 0] - origin[0])
    return wrench



def face_normals(force_generators: np.ndarray) -> np.ndarray:
    """Inward unit normals a_ij of the faces of each linearized cone, (k, m, 3).

    The generators of a point go counter-clockwise about its normal (phi_j increases,
    t2 = n x t1), so face j, spanned by g_j and g_{j+1}, has the inward normal
    g_j x g_{j+1} (its component along n is mu'^2 sin(2 pi / m) > 0): f is in cone(G_i)
    iff a_ij . f >= 0 for every j (m >= 3, so each generator is an extreme ray).
    """
    return kernel.face_normals(force_generators)      # one C loop (a numpy twin: tests)


class ForceDistribution:
    """The force problems of one model: its stance, its linearized cones, its origin."""

    def __init__(self, stance: ContactSet, generators: int, friction: np.ndarray,
                 force_generators: Callable[[], np.ndarray]):
        """The pyramids: m = ``generators`` faces per point with coefficients ``friction``
        (k,) mu'; ``force_generators`` gives their (k, m, 3) generators
        (cones.cone_generators) when an LP or a fallback first needs them. The QP's C
        problem (origin, arms, faces, its rows) is set up here in one call
        (kernel.ForceQP.from_frames): a first contact_forces on a new stance does no
        matrix assembly in Python."""
        self.stance = stance
        self._solver = kernel.ForceQP.from_frames(stance, friction, generators)
        self._make_generators = force_generators
        self._generators: np.ndarray | None = None
        self._weight = stance.mass * stance.gravity
        self._offsets, self._offsets_emax = np.zeros((stance.points.shape[0], 3)), 0.0
        self._qp: ContactForceQP | None = None
        self._lp: WrenchLP | None = None

    @cached_property
    def origin(self) -> np.ndarray:
        """o (3,) [m]: wrench.moment_origin of the points (computed in C, the same
        float operations)."""
        return self._solver.origin

    @cached_property
    def faces(self) -> np.ndarray:
        """(k, m, 3) the pyramids' inward unit face normals (made in C from the contact
        frames: :func:`face_normals` of the generators, to rounding)."""
        return self._solver.faces

    @cached_property
    def _origin_xy(self) -> tuple[float, float]:
        return float(self.origin[0]), float(self.origin[1])

    @cached_property
    def unit_shift(self) -> np.ndarray:
        """l_i / emax, (k, 3) (:func:`robust_shift_per_newton`; emax = 0 needs none)."""
        return robust_shift_per_newton(self.stance)

    @property
    def force_generators(self) -> np.ndarray:
        """(k, m, 3) the pyramids' unit generators."""
        if self._generators is None:
            self._generators = self._make_generators()
        return self._generators

    @property
    def qp(self) -> ContactForceQP:
        if self._qp is None:
            self._qp = ContactForceQP(self.stance, self._solver,
                                      lambda: self.force_generators)
        return self._qp

    @property
    def lp(self) -> WrenchLP:
        if self._lp is None:
            self._lp = WrenchLP(self.stance, self.force_generators, self.origin)
        return self._lp

    def wrenches(self, coms: np.ndarray, accelerations: np.ndarray | None) -> np.ndarray:
        return target_wrench(self.stance, self.origin, coms, accelerations)

    def static_margin(self, xy: np.ndarray) -> np.ndarray:
        """WrenchLP.margins of one static CoM, xy (1, 2) [m] (its single-call path)."""
        value = self.lp.static_margin(float(xy[0, 0]), float(xy[0, 1]), self._origin_xy)
        if value is None:
            return self.lp.margins(self.wrenches(xy, None))
        return np.array([value])

    def static_margins(self, coms: np.ndarray) -> tuple[np.ndarray, int]:
        """WrenchLP.margins of static CoMs (n, c >= 2) [m], C-contiguous float64, and how
        many were computed: a CoM with a NaN or inf in any column gets NaN and is not
        counted (the node's one-call path hands its CoMs as they came). One C call once
        the kernel has its basis; before that, and for batches that WrenchLP visits in
        its serpentine order, the wrenches of the finite CoMs through WrenchLP.margins."""
        answer = self.lp.static_margins(coms, self._origin_xy)
        if answer is not None:
            return answer
        finite = np.isfinite(coms).all(axis=1)
        values = np.full(coms.shape[0], np.nan)
        if finite.any():
            values[finite] = self.lp.margins(self.wrenches(coms[finite, :2], None))
        return values, int(np.count_nonzero(finite))

    def forces(self, com: np.ndarray, acceleration: np.ndarray | None,
               emax: float) -> np.ndarray:
        """Minimum-norm forces (k, 3) [N] for a CoM already known to be balanced;
        EquilibriumError when no solver gives forces that pass the checks."""
        if emax != self._offsets_emax:
            self._offsets, self._offsets_emax = emax * self.unit_shift, emax
        offsets = self._offsets
        if acceleration is None:
            com_x, com_y = float(com[0]), float(com[1])
            forces = self.qp.solve_static(com_x, com_y, offsets)
            if forces is None:
                forces = self._nearest_reachable(self.qp.static_wrench(com_x, com_y), offsets)
            return forces
        wrench = self.wrenches(com[None], acceleration[None])[0]
        forces = self.qp.solve(wrench, offsets)
        if forces is None:
            forces = self._nearest_reachable(wrench, offsets)
        return forces

    def _nearest_reachable(self, wrench, offsets) -> np.ndarray:
        """A CoM the verdict accepts on its boundary tolerance may be 1e-9 m outside:
        the forces are then those of the nearest reachable wrench (an LP: minimize
        |A f - w|_inf over forces in the shifted cones), accepted when that wrench is
        within the residual bounds."""
        k, m, _ = self.force_generators.shape
        weight = self.stance.mass * self.stance.gravity
        arms = self.stance.points - self.origin
        V = generator_wrenches(arms, self.force_generators) / weight
        target = (wrench - np.concatenate([offsets.sum(axis=0),
                                           cross(arms, offsets).sum(axis=0)])) / weight
        # unknowns (beta / W, t): minimize t s.t. -t <= V beta - target <= t
        columns = k * m + 1
        ones = np.ones((6, 1))
        A_ub = np.vstack([np.hstack([V, -ones]), np.hstack([-V, -ones])])
        b_ub = np.concatenate([target, -target])
        cost = np.zeros(columns)
        cost[-1] = 1.0
        solution = solve_lp(cost, A_ub, b_ub)
        if solution.status != LPStatus.OPTIMAL:
            raise EquilibriumError("contact forces: the verdict says balanced but no "
                                   f"forces were found ({solution.status.value})")
        beta = solution.x[:-1] * weight
        reachable = wrench + (V @ solution.x[:-1] - target) * weight
        forces = self.qp.solve(reachable, offsets)
        if forces is None:
            forces = offsets + np.einsum("ijc,ij->ic", self.force_generators,
                                         beta.reshape(k, m))
        check = self.qp.check(forces, wrench, offsets)
        if not check.passes:
            raise EquilibriumError(f"contact forces: the verdict says balanced but the best "
                                   f"forces miss the equations by {check}")
        return forces


def as_single_com(value) -> np.ndarray:
    """A finite (3,) or (2,) CoM [m] as (3,) (z = 0 for (2,)); ValueError naming com."""
    com = as_float_array(value, "com")
    if com.shape == (1, 3) or com.shape == (1, 2):
        com = com[0]
    if com.shape not in ((2,), (3,)):
        raise ValueError(f"com: expected shape (3,) or (2,), got {com.shape}")
    return np.append(com, 0.0) if com.shape == (2,) else com
