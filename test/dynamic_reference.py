"""Dynamic equilibrium written from the equations: an independent reference for the tests.

Nothing here uses the package's cones, wrenches, tracer, polygons or solvers wrapper: the
generators come from test/stances.py (a plain loop over the contract's formula), the LPs
are solved by HiGHS (highspy directly, or scipy's linprog), the conic ones by Clarabel.

Newton-Euler with zero angular-momentum rate, gravity (0, 0, -g), F = m (a - g):

    sum_i f_i = F,    sum_i p_i x f_i = c x F,

with f_i = l_i + sum_j beta_ij v_ij, beta >= 0, l_i = emax (sqrt(2) + mu_i) / mu_i n_i
(Section V; zero for emax = 0). Every row is divided by the weight W = m g and the
unknowns are beta / W. Moments are about the world origin (the tests' stances lie within
a metre of it).
"""
from __future__ import annotations

import highspy
import numpy as np
from scipy.optimize import linprog

from conic_reference import ConicEquilibrium
from stances import GRAVITY, frame_of, linprog_feasible, reference_generators

#: box [m or m/s^2] on the planar unknowns of support LPs: a value on it = unbounded
CAP = 1e3


class DynamicReference:
    """The per-pair LP and the support LPs of one stance (module docstring)."""

    def __init__(self, stance, m: int, emax: float = 0.0, gravity: float = GRAVITY):
        points = np.asarray(stance.points, float)
        generators = reference_generators(stance.normals, stance.tangents, stance.friction,
                                          m).reshape(-1, 3)
        arms = np.repeat(points, m, axis=0)
        self.mass = float(stance.mass)
        self.gravity = gravity
        self.weight = self.mass * gravity
        self.V = np.vstack([generators.T, np.cross(arms, generators).T]) / self.weight
        n, _, _ = frame_of(stance.normals, stance.tangents)
        mu = np.broadcast_to(np.asarray(stance.friction, float), (n.shape[0],))
        offsets = (emax * (np.sqrt(2) + mu) / mu)[:, None] * n
        self.shift = np.concatenate([offsets.sum(axis=0),
                                     np.cross(points, offsets).sum(axis=0)]) / self.weight
        self._highs = None

    # ------------------------------------------------------------------ per pair
    def force(self, acceleration) -> np.ndarray:
        """F / W for an acceleration [m/s^2]."""
        return self.mass * (np.asarray(acceleration, float) + [0.0, 0.0, self.gravity]) \
            / self.weight

    def rhs(self, com, acceleration) -> np.ndarray:
        F = self.force(acceleration)
        return np.concatenate([F, np.cross(np.asarray(com, float), F)]) - self.shift

    def feasible(self, com, acceleration) -> bool:
        """One LP per pair: is there beta >= 0 with V beta = rhs(c, a)? (persistent HiGHS
        model, only the row bounds change between pairs)."""
        highs = self._model()
        rhs = self.rhs(com, acceleration)
        highs.changeRowsBounds(6, np.arange(6, dtype=np.int32), rhs, rhs)
        highs.run()
        status = highs.getModelStatus()
        if status == highspy.HighsModelStatus.kOptimal:
            return True
        if status == highspy.HighsModelStatus.kInfeasible:
            return False
        # degenerate warm start ("unknown"): solve this pair from scratch with linprog's
        # dual simplex, then its interior-point method
        highs.clearSolver()
        for method in ("highs-ds", "highs-ipm"):
            result = linprog(np.zeros(self.V.shape[1]), A_eq=self.V, b_eq=rhs,
                             bounds=(0, None), method=method)
            if result.status in (0, 2):
                break
        return linprog_feasible(result)

    def _model(self):
        if self._highs is None:
            highs = highspy.Highs()
            highs.setOptionValue("output_flag", False)
            # the package runs HiGHS single-threaded, and the first instance to run fixes
            # the scheduler for the whole process
            highs.setOptionValue("threads", 1)
            highs.setOptionValue("primal_feasibility_tolerance", 1e-10)
            highs.setOptionValue("dual_feasibility_tolerance", 1e-10)
            n = self.V.shape[1]
            lp = highspy.HighsLp()
            lp.num_col_, lp.num_row_ = n, 6
            lp.col_cost_ = np.zeros(n)
            lp.col_lower_, lp.col_upper_ = np.zeros(n), np.full(n, highspy.kHighsInf)
            lp.row_lower_, lp.row_upper_ = np.zeros(6), np.zeros(6)
            lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
            lp.a_matrix_.start_ = np.arange(0, 6 * n + 1, 6, dtype=np.int32)
            lp.a_matrix_.index_ = np.tile(np.arange(6, dtype=np.int32), n)
            lp.a_matrix_.value_ = self.V.T.ravel()
            highs.passModel(lp)
            self._highs = highs
        return self._highs

    # ------------------------------------------------------------------ support LPs
    def _support(self, extra: np.ndarray, rhs: np.ndarray, direction) -> tuple[float, np.ndarray]:
        """max direction . u over {(beta, u) : V beta + extra u = rhs, beta >= 0,
        |u| <= CAP}: (value, maximizer u), (-inf, None) when infeasible."""
        n = self.V.shape[1]
        A = np.hstack([self.V, extra])
        cost = np.concatenate([np.zeros(n), -np.asarray(direction, float)])
        bounds = [(0, None)] * n + [(-CAP, CAP)] * extra.shape[1]
        result = linprog(cost, A_eq=A, b_eq=rhs, bounds=bounds, method="highs")
        if result.status == 2:
            return -np.inf, None
        if result.status != 0:
            raise RuntimeError(f"reference support LP failed: {result.message}")
        return -result.fun, result.x[n:]

    def region_support(self, direction, acceleration, height: float):
        """max direction . c_xy over the CoMs at ``height`` that balance ``acceleration``:
        c x F = (c_y F_z - z F_y, z F_x - c_x F_z, c_x F_y - c_y F_x)."""
        F = self.force(acceleration)
        J = np.zeros((6, 2))
        J[3] = [0.0, F[2]]
        J[4] = [-F[2], 0.0]
        J[5] = [F[1], -F[0]]
        rhs = np.concatenate([F, [-height * F[1], height * F[0], 0.0]]) - self.shift
        return self._support(-J, rhs, direction)

    def acceleration_support(self, direction, com, vertical: float):
        """max direction . (a_x, a_y) over the feasible horizontal accelerations at ``com``
        for a_z = ``vertical``: F = m (a_x, a_y, a_z + g)."""
        com = np.asarray(com, float)
        scale = self.mass / self.weight
        K = np.zeros((6, 2))
        K[0, 0] = K[1, 1] = scale
        K[3:, 0] = np.cross(com, [scale, 0.0, 0.0])
        K[3:, 1] = np.cross(com, [0.0, scale, 0.0])
        rhs = self.rhs(com, [0.0, 0.0, vertical])
        return self._support(-K, rhs, direction)

    def max_acceleration(self, com, direction) -> float:
        """max alpha >= 0 with V beta = rhs(c, alpha d): inf when unbounded (at CAP),
        -1 when even alpha = 0 is infeasible."""
        com = np.asarray(com, float)
        direction = np.asarray(direction, float)
        if not self.feasible(com, np.zeros(3)):
            return -1.0
        scale = self.mass / self.weight
        column = np.concatenate([direction, np.cross(com, direction)]) * scale
        n = self.V.shape[1]
        A = np.hstack([self.V, -column[:, None]])
        cost = np.zeros(n + 1)
        cost[-1] = -1.0
        result = linprog(cost, A_eq=A, b_eq=self.rhs(com, np.zeros(3)),
                         bounds=[(0, None)] * n + [(0, None)], method="highs")
        if result.status == 3:
            return np.inf
        if result.status != 0:
            raise RuntimeError(f"reference max-acceleration LP failed: {result.message}")
        return float(result.x[-1])


class DynamicConic(ConicEquilibrium):
    """The true (circular) cones with a CoM acceleration: ConicEquilibrium's problem with
    the Newton-Euler right-hand side (F, (c - o) x F) / W."""

    def check_pair(self, com, acceleration):
        self._pair = (np.asarray(com, float), np.asarray(acceleration, float))
        return self.check(com)

    def _moment_rhs(self, xy) -> np.ndarray:
        com, acceleration = self._pair
        F = (acceleration + [0.0, 0.0, GRAVITY]) * (self.weight / GRAVITY) / self.weight
        arm = com - np.array([*self.origin, 0.0])
        return np.concatenate([F, np.cross(arm, F)])
