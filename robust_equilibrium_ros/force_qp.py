"""The minimum-norm contact forces of one CoM: the QP of :class:`ContactForceQP` (a C
active-set solver, proxsuite and HiGHS behind it) and the re-check every answer passes.

Newton-Euler with zero angular-momentum rate (eq. 2 with L' = 0), moments about the
stance's reference point o, each force in its linearized cone shifted by the robust apex
l_i (Section V-B); forces.py says which CoMs get here (those the exact verdict balances).
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import highspy
import numpy as np
import proxsuite

from . import kernel
from .contacts import ContactSet

#: acceptance bounds of every returned set of forces (in physical units)
FORCE_RESIDUAL = 1e-6      # [N]   |sum f - m (a - g)|_inf
MOMENT_RESIDUAL = 1e-6     # [N m] |sum (p - o) x f - (c - o) x m (a - g)|_inf
CONE_SLACK = -1e-9         # [N]   min over faces of a_ij . (f_i - l_i), a_ij unit
#: a polished solution may cost this much more (relative) than proxqp's own optimum
OBJECTIVE_SLACK = 1e-8


def wrench_matrix(arms: np.ndarray) -> np.ndarray:
    """A of eq. (2): the (6, 3k) map from the forces (f_1, ..., f_k) [N] to their wrench
    (sum f_i, sum a_i x f_i) [N, N m], a_i = p_i - o the (k, 3) moment arms [m]."""
    k = arms.shape[0]
    A = np.zeros((6, 3 * k))
    for i in range(k):
        A[:3, 3 * i:3 * i + 3] = np.eye(3)
        px, py, pz = arms[i]
        A[3:, 3 * i:3 * i + 3] = [[0, -pz, py], [pz, 0, -px], [-py, px, 0]]
    return A




@dataclass(frozen=True)
class ForceCheck:
    """How well a set of forces satisfies the problem, in physical units.

    Attributes:
        force_residual: |sum f - m (a - g)|_inf [N].
        moment_residual: |sum (p - o) x f - (c - o) x m (a - g)|_inf [N m].
        cone_slack: min_ij a_ij . (f_i - l_i) [N] (>= 0 inside every shifted cone).
    """

    force_residual: float
    moment_residual: float
    cone_slack: float

    @property
    def passes(self) -> bool:
        return _within_bounds(self.force_residual, self.moment_residual, self.cone_slack)


def _within_bounds(force_residual: float, moment_residual: float, cone_slack: float) -> bool:
    """The acceptance bounds (False on NaN)."""
    return (force_residual <= FORCE_RESIDUAL and moment_residual <= MOMENT_RESIDUAL
            and cone_slack >= CONE_SLACK)


class ContactForceQP:
    """The minimum-norm contact forces of one stance: a C active-set QP, proxqp and HiGHS
    behind it.

    The problem (for a CoM c, acceleration a, bound emax, l_i = emax l_i^1):

        minimize over beta       sum_i |f_i|^2,   f_i = l_i + G_i beta_i
        subject to               beta_i >= 0                         (m weights per point)
                                 sum_i f_i = m (a - g)
                                 sum_i (p_i - o) x f_i = (c - o) x m (a - g)

    It is solved in the equivalent face form, in the forces themselves:

        minimize over f in R^3k  sum_i |f_i|^2
        subject to               A f = w(c, a)                       (6 rows, eq. 2)
                                 a_ij . f_i >= a_ij . l_i            (k m rows)

    with a_ij the inward unit face normals of cone(G_i) (forces.face_normals). Both have
    the same feasible forces, but the face form is the smaller QP and strictly convex:
    3k unknowns and k m rows, where the span form has k m unknowns (1024 for 16 points x
    64 generators) and a singular Hessian G^T G for m > 3; so its optimum is unique.
    Scaling: unknowns x = f / W, rows divided by W, so the tolerances are relative to the
    weight W = m |g|.

    How a call is answered:

    1. the C solver (kernel.ForceQP, _force_qp.c: Goldfarb-Idnani's dual active-set
       method; its rows and scratch a C-owned object set up in one call from the
       stance's frames, _force_problem.c), warm-started from the previous call's active
       faces on this stance; accepted when its forces pass :class:`ForceCheck` (the C
       call returns the check with the forces);
    2. when it fails (gives up, says infeasible while the verdict says balanced, or its
       forces fail the check): proxqp (dense, one object per model, warm-started from
       its previous result) on all rows, then polished: the exact minimum-norm x of its
       active set, accepted when it passes :class:`ForceCheck` with an objective no worse
       than proxqp's (to OBJECTIVE_SLACK) or passes the KKT test;
    3. HiGHS's QP solver (active set) on all rows, polished the same way.

    Every answer passes :class:`ForceCheck` before it is returned; None when none does.
    """

    def __init__(self, stance: ContactSet, solver: kernel.ForceQP,
                 force_generators: Callable[[], np.ndarray]):
        """solver: the stance's C problem (kernel.ForceQP.from_frames: its origin, arms
        and inward unit face normals, forces.face_normals); force_generators: the
        pyramids' (k, m, 3) generators, asked for only by the fallbacks' KKT test."""
        k, m = solver.points, solver.faces_per_point
        self.stance = stance
        self._weight = stance.mass * stance.gravity
        self._force_generators = force_generators
        self._m = m
        self._n, self._rows = 3 * k, k * m
        self._solver = solver
        self._origin_xy: tuple[float, float] | None = None
        self._wrench_rows: np.ndarray | None = None          # the fallbacks' A and C
        self._offsets_scaled = np.zeros((k, 3))                        # l_i / W, per solve
        self._face_matrix: np.ndarray | None = None
        self._qp = None
        self.c_solves = 0          # answered by the C solver
        self.c_failures = 0        # the C solver failed or its answer failed the check
        self.proxqp_solves = 0
        self.fallbacks = 0         # HiGHS's QP

    @property
    def origin(self) -> np.ndarray:
        """o (3,) [m], the moments' reference point (wrench.moment_origin)."""
        return self._solver.origin

    @property
    def _arms(self) -> np.ndarray:
        return self._solver.arms

    @property
    def _faces(self) -> np.ndarray:
        return self._solver.faces

    @property
    def _A(self) -> np.ndarray:
        """A of eq. (2), (6, 3k) (the fallbacks')."""
        if self._wrench_rows is None:
            self._wrench_rows = wrench_matrix(self._arms)
        return self._wrench_rows

    @property
    def _C(self) -> np.ndarray:
        """The face rows as a dense (k m, 3k) block-diagonal matrix (the fallbacks')."""
        if self._face_matrix is None:
            k, m = self._n // 3, self._m
            C = np.zeros((k * m, 3 * k))
            for i in range(k):
                C[i * m:(i + 1) * m, 3 * i:3 * i + 3] = self._faces[i]
            self._face_matrix = C
        return self._face_matrix

    def solve(self, wrench: np.ndarray, offsets: np.ndarray) -> np.ndarray | None:
        """The minimum-norm forces (k, 3) [N] for the target wrench (6,) [N, N m] and
        the apex shifts (k, 3) [N], or None when no solver gives forces that pass
        :class:`ForceCheck` (the problem is then infeasible or nearly so)."""
        status, forces, check = self._solver.solve_checked(wrench, offsets, self._weight)
        if status == kernel.ForceQPStatus.OPTIMAL and _within_bounds(*check):
            self.c_solves += 1
            return forces
        return self._fallbacks(wrench, offsets)

    def solve_static(self, com_x: float, com_y: float, offsets: np.ndarray) -> np.ndarray | None:
        """:meth:`solve` for a static CoM [m] (c_z plays no role): the C solver makes the
        wrench (0, 0, W, W (c_y - o_y), -W (c_x - o_x), 0), eq. (3), itself; offsets
        (k, 3) float64 C-contiguous."""
        status, forces, check = self._solver.solve_static(com_x, com_y, offsets, self._weight)
        if status == kernel.ForceQPStatus.OPTIMAL and _within_bounds(*check):
            self.c_solves += 1
            return forces
        return self._fallbacks(self.static_wrench(com_x, com_y), offsets)

    def static_wrench(self, com_x: float, com_y: float) -> np.ndarray:
        """The static wrench (6,) [N, N m] of a CoM [m]: forces.target_wrench's float
        operations (and the C solver's), without its arrays."""
        if self._origin_xy is None:
            self._origin_xy = (float(self.origin[0]), float(self.origin[1]))
        weight, (origin_x, origin_y) = self._weight, self._origin_xy
        return np.array([0.0, 0.0, weight, weight * (com_y - origin_y),
                         -weight * (com_x - origin_x), 0.0])

    def _fallbacks(self, wrench: np.ndarray, offsets: np.ndarray) -> np.ndarray | None:
        """Steps 2 and 3: proxqp, then HiGHS, each answer polished and checked."""
        self.c_failures += 1
        b = wrench / self._weight
        lower = np.einsum("ijc,ic->ij", self._faces, offsets).reshape(-1) / self._weight
        self._offsets_scaled = offsets / self._weight
        x = self._solve_proxqp(b, lower)
        if x is not None:
            polished = self._polish(x, b, lower, wrench, offsets)
            if polished is not None:
                return self._accept(polished)
        self.fallbacks += 1
        x = self._solve_highs(b, lower)
        if x is not None:
            polished = self._polish(x, b, lower, wrench, offsets, objective=None)
            if polished is not None:
                return self._accept(polished)
        return None

    def _accept(self, x: np.ndarray) -> np.ndarray:
        return x.reshape(-1, 3) * self._weight

    # ------------------------------------------------------------------ the solvers

    def _solve_proxqp(self, b, lower) -> np.ndarray | None:
        self.proxqp_solves += 1
        if self._qp is None:
            qp = proxsuite.proxqp.dense.QP(self._n, 6, self._rows)
            settings = qp.settings
            settings.eps_abs = 1e-10
            settings.eps_rel = 0.0
            settings.verbose = False
            settings.max_iter = 2000
            settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            qp.init(np.eye(self._n), np.zeros(self._n), self._A, b, self._C, lower,
                    np.full(self._rows, 1e20))
            self._qp = qp
        else:
            self._qp.update(b=b, l=lower)
        self._qp.solve()
        if self._qp.results.info.status != proxsuite.proxqp.PROXQP_SOLVED:
            # proxsuite 0.8.0's warm start is unsafe after a failed solve (a segfault
            # after an infeasible one, benchmarks/README.md): start afresh next time
            self._qp = None
            return None
        return np.array(self._qp.results.x)

    def _solve_highs(self, b, lower) -> np.ndarray | None:
        highs = highspy.Highs()
        highs.setOptionValue("output_flag", False)
        highs.setOptionValue("primal_feasibility_tolerance", 1e-10)
        highs.setOptionValue("dual_feasibility_tolerance", 1e-10)
        lp = highspy.HighsLp()
        lp.num_col_, lp.num_row_ = self._n, 6 + self._rows
        lp.col_cost_ = np.zeros(self._n)
        lp.col_lower_ = np.full(self._n, -highspy.kHighsInf)
        lp.col_upper_ = np.full(self._n, highspy.kHighsInf)
        lp.row_lower_ = np.concatenate([b, lower])
        lp.row_upper_ = np.concatenate([b, np.full(self._rows, highspy.kHighsInf)])
        matrix = np.vstack([self._A, self._C])
        nonzero = matrix != 0
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_ = np.concatenate([[0], np.cumsum(nonzero.sum(axis=0))]).astype(np.int32)
        lp.a_matrix_.index_ = np.nonzero(nonzero.T)[1].astype(np.int32)
        lp.a_matrix_.value_ = matrix.T[nonzero.T]
        model = highspy.HighsModel()
        model.lp_ = lp
        hessian = highspy.HighsHessian()
        hessian.dim_ = self._n
        hessian.format_ = highspy.HessianFormat.kTriangular
        hessian.start_ = np.arange(self._n + 1, dtype=np.int32)
        hessian.index_ = np.arange(self._n, dtype=np.int32)
        hessian.value_ = np.ones(self._n)
        model.hessian_ = hessian
        highs.passModel(model)
        highs.run()
        if highs.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            return None
        return np.array(highs.getSolution().col_value)

    # ------------------------------------------------------------- exactness, checked

    def check(self, forces: np.ndarray, wrench: np.ndarray, offsets: np.ndarray) -> ForceCheck:
        """The residuals and cone slack of forces (k, 3) [N], in physical units, from
        the forces and the problem's data alone (kernel.ForceQP.check, in C; its numpy
        twin is in the tests)."""
        return ForceCheck(*self._solver.check(wrench, offsets, forces))

    def _passes(self, x, b, lower) -> bool:
        """ForceCheck's bounds on a scaled x (cheaper than building the forces)."""
        weight = self._weight
        error = np.abs(self._A @ x - b) * weight
        return (error[:3].max() <= FORCE_RESIDUAL and error[3:].max() <= MOMENT_RESIDUAL
                and (self._C @ x - lower).min() * weight >= CONE_SLACK)

    def _kkt_point(self, b, lower, active) -> np.ndarray | None:
        """The minimum-norm x with A x = b and the ``active`` face rows held as
        equalities, when it is the QP's optimum; else None.

        A point with three or more active faces sits at its apex: its rows are replaced
        by x_i = l_i / W (3 rows), so the equality rows E stay independent and
        x = E^T nu with (E E^T) nu = rhs (Cholesky of a (6 + r) matrix). Stationarity
        holds by construction; x is the optimum (KKT) when every row is feasible and the
        multipliers have the right sign: nu >= 0 on a face row, and at an apex the
        multiplier vector lies in the dual cone (nu_i . g_ij >= 0 for every generator).
        """
        m = self._m
        point_of = active // m
        counts = np.bincount(point_of, minlength=self._n // 3)
        apex_points = np.flatnonzero(counts >= 3)
        face_rows = active[counts[point_of] < 3]
        apex_rows = np.zeros((3 * apex_points.size, self._n))
        for index, point in enumerate(apex_points):
            apex_rows[3 * index:3 * index + 3, 3 * point:3 * point + 3] = np.eye(3)
        apex_rhs = self._apex_of(lower, apex_points)
        E = np.vstack([self._A, self._C[face_rows], apex_rows])
        rhs = np.concatenate([b, lower[face_rows], apex_rhs])
        try:
            nu = np.linalg.solve(E @ E.T, rhs)
        except np.linalg.LinAlgError:
            return None
        x = E.T @ nu
        if not self._passes(x, b, lower):
            return None
        faces_end = 6 + face_rows.size
        if face_rows.size and nu[6:faces_end].min() < -1e-9:
            return None
        if apex_points.size:
            reactions = nu[faces_end:].reshape(-1, 3)
            generators = self._force_generators()[apex_points]
            if np.einsum("ijc,ic->ij", generators, reactions).min() < -1e-9:
                return None
        return x

    def _apex_of(self, lower, points) -> np.ndarray:
        """x_i = l_i / W at the given points, from their face rows' bounds: l_i is the
        point where all faces meet, so three faces' bounds fix it."""
        if points.size == 0:
            return np.zeros(0)
        return (self._offsets_scaled[points]).reshape(-1)

    def _polish(self, x, b, lower, wrench, offsets, objective: float | None = -1.0):
        """The exact optimum on x's active set (scaled), or None when it fails the checks.

        The minimum-norm x with the equalities and the nearly active rows (three
        thresholds tried) held as equalities is lstsq's answer; it is the QP's optimum
        when it passes the KKT test, or when it is feasible and no worse than x (to
        OBJECTIVE_SLACK), x being the solver's near-optimum (``objective=None``: HiGHS's
        answer, the objective test is skipped, the KKT one must pass).
        """
        reference = float(x @ x)
        slack = self._C @ x - lower
        for tolerance in (1e-9, 1e-7, 1e-5):
            active = np.flatnonzero(slack < tolerance)
            kkt = self._kkt_point(b, lower, active)
            if kkt is not None:
                return kkt
            if objective is None:
                continue
            rows = np.vstack([self._A, self._C[active]])
            exact = np.linalg.lstsq(rows, np.concatenate([b, lower[active]]), rcond=None)[0]
            if self._passes(exact, b, lower) and exact @ exact <= reference * (1 + OBJECTIVE_SLACK):
                return exact
        if self._passes(x, b, lower):
            return x
        return None
