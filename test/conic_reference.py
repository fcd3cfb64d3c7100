"""Static equilibrium for the true (circular) Coulomb cones: an independent conic reference.

Written from the paper's equations, with Clarabel (an interior-point conic solver) called
directly; nothing here uses the package's cones, wrenches, tracer or polygons.

Unknowns: one contact force f_i in R^3 per point. For a CoM c (xy; its height plays no
role, eq. 3) the stance is in (robust) static equilibrium iff there are forces with

    f_i - l_i in the second-order cone  ||(t1_i . (f_i - l_i), t2_i . (f_i - l_i))||
                                         <= mu_i n_i . (f_i - l_i),
    sum_i f_i = (0, 0, W),
    sum_i (p_i - o) x f_i = W ((c - o)_y, -(c - o)_x, 0),

with W = m g (gravity along -z), o any origin (here the contacts' xy centroid, for
conditioning) and l_i = emax (sqrt(2) + mu_i) / mu_i n_i the apex shift of Section V
(l_i = 0 for emax = 0). t1_i, t2_i is any orthonormal pair completing n_i: the cone is
circular, so it does not matter which (the package's tangents are not used).

Scaling: the unknowns are g_i = f_i / W and every row is divided by W, so the solver's
absolute tolerances are relative to the robot's weight; the CoM unknowns are in metres.

Statuses: Clarabel's answer is *verified here* before it is believed. "Solved" counts as
feasible only if the returned forces satisfy the equations and the cones to 1e-8 (in units
of W); "PrimalInfeasible" counts as infeasible only if the returned certificate (y, z) is a
valid Farkas certificate to 1e-8. Everything else (AlmostSolved, AlmostPrimalInfeasible,
MaxIterations, NumericalError, a verification that fails) is ``UNCLEAR``: the callers count
those answers and never treat them as feasible.
"""
from __future__ import annotations

from dataclasses import dataclass

import clarabel
import numpy as np
from scipy import sparse

GRAVITY = 9.81
#: Half-side [m] of the box on the CoM in support problems (keeps them bounded).
SUPPORT_CAP = 1e3
#: Verification tolerance of solutions and certificates, in units of the weight W.
VERIFY = 1e-8

FEASIBLE, INFEASIBLE, UNCLEAR = "feasible", "infeasible", "unclear"


def _settings(tight: float = 1e-10, max_iter: int = 200):
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = tight
    settings.tol_gap_rel = tight
    settings.tol_feas = tight
    settings.tol_infeas_abs = tight
    settings.tol_infeas_rel = tight
    settings.tol_ktratio = 1e-8
    settings.max_iter = max_iter
    return settings


def _orthonormal_frame(normals: np.ndarray):
    """Unit n and an orthonormal t1, t2 completing it (any pair: the cone is circular)."""
    n = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    helper = np.where(np.abs(n[:, [0]]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    t1 = helper - np.sum(helper * n, axis=1, keepdims=True) * n
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(n, t1)
    return n, t1, t2


def _skew(v) -> np.ndarray:
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


@dataclass
class Answer:
    """One conic answer: ``verdict`` is FEASIBLE, INFEASIBLE or UNCLEAR (with ``status``,
    Clarabel's own); for support problems ``value`` (max a.c, -inf when infeasible) and
    ``com`` (a maximizer, xy)."""

    verdict: str
    status: str
    value: float = float("nan")
    com: np.ndarray | None = None


class ConicEquilibrium:
    """The conic feasibility problem of one stance (module docstring).

    Args:
        points: (k, 3) contact points [m]; normals: (k, 3) into the robot (normalized
        here); friction: scalar or (k,) mu_i; mass [kg]; emax [N] (Section V); gravity.
    """

    def __init__(self, points, normals, friction, mass: float = 54.0, emax: float = 0.0,
                 gravity: float = GRAVITY):
        points = np.asarray(points, float).reshape(-1, 3)
        k = points.shape[0]
        n, t1, t2 = _orthonormal_frame(np.asarray(normals, float).reshape(-1, 3))
        mu = np.broadcast_to(np.asarray(friction, float), (k,)).astype(float)
        self.k = k
        self.weight = float(mass) * float(gravity)
        self.origin = points[:, :2].mean(axis=0)
        arms = points - np.array([*self.origin, 0.0])
        # shifted apexes, in units of W
        shift = (float(emax) * (np.sqrt(2.0) + mu) / mu)[:, None] * n / self.weight
        # equality rows (6 x 3k) acting on g = (g_1, ..., g_k)
        self.E = np.zeros((6, 3 * k))
        for i in range(k):
            self.E[0:3, 3 * i:3 * i + 3] = np.eye(3)
            self.E[3:6, 3 * i:3 * i + 3] = _skew(arms[i])          # arm x g
        # cone rows: s_i = C_i (g_i - shift_i) in the SOC, C_i = [mu n; t1; t2]
        self.C = np.zeros((3 * k, 3 * k))
        self.c0 = np.zeros(3 * k)
        for i in range(k):
            block = np.vstack([mu[i] * n[i], t1[i], t2[i]])
            self.C[3 * i:3 * i + 3, 3 * i:3 * i + 3] = block
            self.c0[3 * i:3 * i + 3] = block @ shift[i]
        self.cones = [clarabel.ZeroConeT(6)] + [clarabel.SecondOrderConeT(3)] * k

    @classmethod
    def of(cls, stance, emax: float = 0.0, friction=None):
        """From any object with points, normals, friction and mass (a ContactSet or a
        test Stance); only those raw arrays are read."""
        return cls(stance.points, stance.normals,
                   stance.friction if friction is None else friction, stance.mass, emax,
                   getattr(stance, "gravity", GRAVITY))

    # ---------------------------------------------------------------- feasibility
    def _moment_rhs(self, xy) -> np.ndarray:
        r = np.asarray(xy, float)[:2] - self.origin
        return np.array([0.0, 0.0, 1.0, r[1], -r[0], 0.0])

    def check(self, xy) -> Answer:
        """Is the CoM (xy, or xyz) in equilibrium for the true cones?"""
        nv = 3 * self.k
        A = sparse.csc_matrix(np.vstack([self.E, -self.C]))
        b = np.concatenate([self._moment_rhs(xy), -self.c0])
        P = sparse.csc_matrix((nv, nv))
        q = np.zeros(nv)
        for attempt in range(2):
            settings = _settings() if attempt == 0 else _settings(1e-9, 500)
            if attempt == 1:
                settings.equilibrate_enable = False
            solution = clarabel.DefaultSolver(P, q, A, b, self.cones, settings).solve()
            status = str(solution.status).split(".")[-1]
            verdict = self._judge(status, A, b, solution, nv)
            if verdict != UNCLEAR:
                return Answer(verdict, status)
        return Answer(UNCLEAR, status)

    def verdicts(self, xys) -> np.ndarray:
        """(n,) array of FEASIBLE / INFEASIBLE / UNCLEAR strings."""
        return np.array([self.check(xy).verdict for xy in np.asarray(xys, float)])

    # ---------------------------------------------------------------- support function
    def support(self, direction, cap: float = SUPPORT_CAP) -> Answer:
        """h_true(a) = max a.c over the region (c within a box of half-side ``cap`` m
        around the contacts' centroid); value -inf when the region is empty. A value at
        the cap means the region is unbounded in that direction."""
        nv = 3 * self.k
        a = np.asarray(direction, float)[:2]
        # unknowns (g, u), u = c - origin: E g - D u = e_z, D u = (u_y, -u_x, 0) on rows 3-5
        D = np.zeros((6, 2))
        D[3, 1] = 1.0
        D[4, 0] = -1.0
        eq = np.hstack([self.E, -D])
        soc = np.hstack([-self.C, np.zeros((nv, 2))])
        box = np.hstack([np.zeros((4, nv)), np.vstack([np.eye(2), -np.eye(2)])])
        A = sparse.csc_matrix(np.vstack([eq, soc, box]))
        b = np.concatenate([[0.0, 0.0, 1.0, 0.0, 0.0, 0.0], -self.c0, np.full(4, cap)])
        cones = self.cones + [clarabel.NonnegativeConeT(4)]
        P = sparse.csc_matrix((nv + 2, nv + 2))
        q = np.concatenate([np.zeros(nv), -a])
        for attempt in range(2):
            settings = _settings() if attempt == 0 else _settings(1e-9, 500)
            if attempt == 1:
                settings.equilibrate_enable = False
            solver = clarabel.DefaultSolver(P, q, A, b, cones, settings)
            solution = solver.solve()
            status = str(solution.status).split(".")[-1]
            verdict = self._judge(status, A, b, solution, nv, extra=4)
            if verdict == INFEASIBLE:
                return Answer(INFEASIBLE, status, -np.inf)
            if verdict == FEASIBLE:
                x = np.asarray(solution.x)
                u = x[nv:]
                return Answer(FEASIBLE, status, float(a @ u + a @ self.origin),
                              u + self.origin)
        return Answer(UNCLEAR, status)

    # ---------------------------------------------------------------- verification
    def _judge(self, status: str, A, b, solution, nv: int, extra: int = 0) -> str:
        """FEASIBLE / INFEASIBLE only when the solver's claim checks out (module doc)."""
        A = A.toarray()
        if status == "Solved":
            x = np.asarray(solution.x)
            s = b - A @ x                       # slacks: zero rows, cones, box
            scale = max(1.0, float(np.abs(x[:3 * self.k]).max()))
            if np.abs(s[:6]).max() > VERIFY * scale:
                return UNCLEAR
            cones = s[6:6 + nv].reshape(-1, 3)
            if np.any(np.hypot(cones[:, 1], cones[:, 2]) - cones[:, 0] > VERIFY * scale):
                return UNCLEAR
            if extra and np.any(s[6 + nv:] < -VERIFY * SUPPORT_CAP):
                return UNCLEAR
            return FEASIBLE
        if status == "PrimalInfeasible":
            # Farkas: A^T z = 0, b . z < 0, z in the dual cone (zero rows free, SOC
            # self-dual, nonnegative rows >= 0)  =>  no x with b - A x in the cone.
            z = np.asarray(solution.z)
            norm = float(np.abs(z).max())
            if not np.isfinite(norm) or norm == 0.0:
                return UNCLEAR
            z = z / norm
            cones = z[6:6 + nv].reshape(-1, 3)
            # project the SOC parts into the cone (raise z0 to the norm) then re-check
            cones[:, 0] = np.maximum(cones[:, 0], np.hypot(cones[:, 1], cones[:, 2]))
            z[6:6 + nv] = cones.ravel()
            if extra:
                z[6 + nv:] = np.maximum(z[6 + nv:], 0.0)
            gap = float(b @ z)
            residual = float(np.abs(A.T @ z).max())
            # b.z < 0 must dominate what the residual could hide over the feasible
            # unknowns' range (forces up to ~1e4 W for support problems at the cap)
            reach = 1e4 if extra else 1e2
            if gap < -VERIFY and residual * reach < -gap:
                return INFEASIBLE
            return UNCLEAR
        return UNCLEAR
