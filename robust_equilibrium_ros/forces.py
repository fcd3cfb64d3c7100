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
- the minimum-norm QP (:class:`ContactForceQP`: a C active-set solver, proxsuite and
  HiGHS behind it), only for CoMs that the exact verdict says are balanced, each answer
  re-checked (the fallbacks' answers polished to exactness first);
- the force-margin LP (:class:`ForceMarginLP`, HiGHS), the largest emax still balanced.

The Newton-Euler wrench is wrench.newton_euler_wrench, the one the dynamic checks of the
methods use (:func:`target_wrench` adds a static shortcut).
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import highspy
import numpy as np
import proxsuite

from . import kernel
from .contacts import ContactSet, as_float_array
from .errors import EquilibriumError
from .kernel import MarginStatus, margin_simplex
from .solvers import LinearProgram, LPStatus, solve_lp
from .vectors import cross
from .wrench import generator_wrenches, moment_origin, newton_euler_wrench

#: acceptance bounds of every returned set of forces (in physical units)
FORCE_RESIDUAL = 1e-6      # [N]   |sum f - m (a - g)|_inf
MOMENT_RESIDUAL = 1e-6     # [N m] |sum (p - o) x f - (c - o) x m (a - g)|_inf
CONE_SLACK = -1e-9         # [N]   min over faces of a_ij . (f_i - l_i), a_ij unit
#: a polished solution may cost this much more (relative) than proxqp's own optimum
OBJECTIVE_SLACK = 1e-8
#: pivots the margin kernel may spend on one CoM before HiGHS answers it
MAX_MARGIN_PIVOTS = 200
#: optimal bases the margin kernel remembers per stance
MARGIN_BASIS_CACHE = 256
#: batches larger than this are visited in a serpentine order (smaller ones: the vertex
#: cache alone; ordering them cost more than the pivots it saves)
SERPENTINE_FROM = 256


def robust_shift_per_newton(stance: ContactSet) -> np.ndarray:
    """l_i / emax = (sqrt(2) + mu_i) / mu_i n_i (Section V-B): (k, 3), dimensionless."""
    scale = (np.sqrt(2.0) + stance.friction) / stance.friction
    return scale[:, None] * stance.normals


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

    with a_ij the inward unit face normals of cone(G_i) (:func:`face_normals`). Both have
    the same feasible forces, but the face form is the smaller QP and strictly convex:
    3k unknowns and k m rows, where the span form has k m unknowns (1024 for 16 points x
    64 generators) and a singular Hessian G^T G for m > 3; so its optimum is unique.
    Scaling: unknowns x = f / W, rows divided by W, so the tolerances are relative to the
    weight W = m |g|.

    How a call is answered:

    1. the C solver (kernel.ForceQP, _force_qp.c: Goldfarb-Idnani's dual active-set
       method), warm-started from the previous call's active faces on this stance;
       accepted when its forces pass :class:`ForceCheck`;
    2. when it fails (gives up, says infeasible while the verdict says balanced, or its
       forces fail the check): proxqp (dense, one object per model, warm-started from
       its previous result) on all rows, then polished: the exact minimum-norm x of its
       active set, accepted when it passes :class:`ForceCheck` with an objective no worse
       than proxqp's (to OBJECTIVE_SLACK) or passes the KKT test;
    3. HiGHS's QP solver (active set) on all rows, polished the same way.

    Every answer passes :class:`ForceCheck` before it is returned; None when none does.
    """

    def __init__(self, stance: ContactSet, faces: np.ndarray, origin: np.ndarray,
                 force_generators: Callable[[], np.ndarray]):
        """faces: (k, m, 3) the inward unit face normals of the pyramids
        (:func:`face_normals`); force_generators: their (k, m, 3) generators, asked for
        only by the fallbacks' KKT test."""
        k, m, _ = faces.shape
        self.stance = stance
        self.origin = origin
        self._weight = stance.mass * stance.gravity
        self._arms = stance.points - origin
        self._faces = faces
        self._force_generators = force_generators
        self._m = m
        self._n, self._rows = 3 * k, k * m
        self._solver = kernel.ForceQP(self._arms, self._faces)
        self._wrench_rows: np.ndarray | None = None          # the fallbacks' A and C
        self._offsets_scaled = np.zeros((k, 3))                        # l_i / W, per solve
        self._face_matrix: np.ndarray | None = None
        self._qp = None
        self.c_solves = 0          # answered by the C solver
        self.c_failures = 0        # the C solver failed or its answer failed the check
        self.proxqp_solves = 0
        self.fallbacks = 0         # HiGHS's QP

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
        status, forces = self._solver.solve(wrench, offsets, self._weight)
        if status == kernel.ForceQPStatus.OPTIMAL and _within_bounds(
                *self._solver.check(wrench, offsets, forces)):
            self.c_solves += 1
            return forces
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


class WrenchLP:
    """LP (5) with the robust shift and a target wrench: is w(c, a) reachable by forces
    f_i = l_i + G_i beta_i, beta >= 0? (the exact verdict when the model cannot answer)

        find beta >= 0 with V_w beta = w(c, a) - A l            (rows and beta over W)

    and the force-margin LP (the largest emax that keeps it reachable, Section V-B):

        maximize over e, beta    e
        subject to               e A l^1 + V_w beta = w(c, a),  beta >= 0,  e free

    with l^1 = l / emax (:func:`robust_shift_per_newton`); rows and unknowns over W.
    Each is a persistent HiGHS model: a CoM changes only the right-hand side, so each
    solve warm-starts from the previous basis (as methods/lp.py does).
    """

    def __init__(self, stance: ContactSet, force_generators: np.ndarray, origin: np.ndarray):
        self._weight = stance.mass * stance.gravity
        arms = stance.points - origin
        generators = generator_wrenches(arms, force_generators) / self._weight
        unit_shift = robust_shift_per_newton(stance)
        self._shift_wrench = np.concatenate([unit_shift.sum(axis=0),
                                             cross(arms, unit_shift).sum(axis=0)])
        self._rows = np.arange(6)
        zeros = np.zeros(6)
        self._feasibility = LinearProgram(np.zeros(generators.shape[1]), generators,
                                          zeros, zeros)
        columns = np.hstack([self._shift_wrench[:, None], generators])
        cost = np.zeros(columns.shape[1])
        cost[0] = -1.0                                       # maximize e / W
        lower = np.zeros(columns.shape[1])
        lower[0] = -np.inf
        self._margin = LinearProgram(cost, columns, zeros, zeros, lower)
        self._margin.set_tolerances(1e-10)     # e to 1e-9 N needs e / W to ~1e-12
        self._margin_columns = columns
        # the C kernel's dual LP: rows g_j = V's columns (unit generators' wrenches), so
        # its multipliers are (e, beta) / W
        self._kernel_rows = np.ascontiguousarray(generator_wrenches(arms, force_generators).T)
        self._kernel_shift = np.ascontiguousarray(self._shift_wrench)
        self._basis: np.ndarray | None = None
        self._inverse: np.ndarray | None = None
        # optimal bases seen so far: each CoM starts from the one whose vertex is lowest
        # for it (a stance's margin function has a few dozen linear pieces)
        self._cache_bases = np.zeros((MARGIN_BASIS_CACHE, 5), dtype=np.int64)
        self._cache_inverses = np.zeros((MARGIN_BASIS_CACHE, 36))
        self._cache_count = np.zeros(1, dtype=np.int64)
        # one CoM's margin (1,) and status (1,), for _kernel_margin
        self._one = (np.empty(1), np.empty(1, dtype=np.int64))
        self.solves = 0
        self.kernel_pivots = 0
        self.kernel_gave_up = 0

    def feasible(self, wrench: np.ndarray, emax: float) -> bool:
        """True iff forces in the cones shifted by emax produce ``wrench`` (6,)."""
        rhs = (wrench - emax * self._shift_wrench) / self._weight
        self._feasibility.set_row_bounds(self._rows, rhs, rhs)
        self.solves += 1
        solution = self._feasibility.solve()
        if solution.status == LPStatus.OPTIMAL:
            return True
        if solution.status == LPStatus.INFEASIBLE:
            return False
        raise EquilibriumError(f"robust LP (5) failed ({solution.status.value}: "
                               f"{solution.message})")

    def margins(self, wrenches: np.ndarray) -> np.ndarray:
        """:meth:`margin` of each wrench (n, 6), by the warm primal simplex of the dual
        LP in C (_margin_kernel.c: from the previous CoM's optimal vertex, usually no
        pivot at all) once a first HiGHS solve has given an optimal basis; HiGHS answers
        the CoMs the kernel gives up on."""
        n = wrenches.shape[0]
        if n == 1 and self._basis is not None:
            return np.array([self.margin_of_one(wrenches[0])])
        out = np.empty(n)
        start = 0
        while self._basis is None and start < n:
            value = self.margin(wrenches[start])        # its optimal basis, once one is
            if self._basis is None:
                out[start] = value
                start += 1      # taken, the kernel answers this CoM too (more exactly:
                                # HiGHS leaves ~1e-11 W of its tolerances in e)
        if start == n:
            return out
        # nearby wrenches one after the other (their optimal vertices are near):
        # a serpentine order over a grid of the moment rows, which carry the CoM
        order = _serpentine_order(wrenches[start:, 3:5])
        rest = np.ascontiguousarray(wrenches[start:][order] / self._weight)
        solved = np.empty(rest.shape[0])
        status_sorted = np.empty(rest.shape[0], dtype=np.int64)
        self.kernel_pivots += margin_simplex(
            self._kernel_rows, self._kernel_shift, rest, self._basis, self._inverse, solved,
            status_sorted, MAX_MARGIN_PIVOTS, self._cache_bases, self._cache_inverses,
            self._cache_count)
        self.solves += rest.shape[0]
        values = np.empty_like(solved)
        values[order] = solved * self._weight
        if status_sorted.any():
            status = np.empty_like(status_sorted)
            status[order] = status_sorted
            values[status == MarginStatus.UNBOUNDED_BELOW] = -np.inf
            for index in np.flatnonzero(status == MarginStatus.GAVE_UP):
                self.kernel_gave_up += 1
                values[index] = self.margin(wrenches[start + index])
        out[start:] = values
        return out

    def _kernel_margin(self, scaled: np.ndarray) -> float | None:
        """The kernel's margin [N] of one wrench / W, (1, 6), on arrays kept for it (a
        single CoM's allocations and reordering cost more than its pivots); None when
        it gives up (HiGHS answers then)."""
        margin, status = self._one
        self.kernel_pivots += margin_simplex(
            self._kernel_rows, self._kernel_shift, scaled, self._basis, self._inverse,
            margin, status, MAX_MARGIN_PIVOTS, self._cache_bases, self._cache_inverses,
            self._cache_count)
        self.solves += 1
        code = int(status[0])
        if code == MarginStatus.OPTIMAL:
            return float(margin[0]) * self._weight
        if code == MarginStatus.UNBOUNDED_BELOW:
            return float("-inf")
        self.kernel_gave_up += 1
        return None

    def margin_of_one(self, wrench: np.ndarray) -> float:
        """:meth:`margins` of one wrench (6,) once the kernel has a basis."""
        value = self._kernel_margin((wrench / self._weight)[None])
        return self.margin(wrench) if value is None else value

    def static_margin(self, com_x: float, com_y: float, origin_xy) -> float | None:
        """:meth:`margins` of one static CoM [m], or None before a first HiGHS solve has
        given the kernel a basis. The wrench and its scaling are :func:`target_wrench`'s
        (the same float operations), without its arrays."""
        if self._basis is None:
            return None
        weight = self._weight
        moment_x, moment_y = weight * (com_y - origin_xy[1]), -weight * (com_x - origin_xy[0])
        value = self._kernel_margin(np.array([[0.0, 0.0, weight / weight, moment_x / weight,
                                               moment_y / weight, 0.0]]))
        if value is None:
            value = self.margin(np.array([0.0, 0.0, weight, moment_x, moment_y, 0.0]))
        return value

    def _take_basis(self) -> None:
        """The kernel's warm start from HiGHS's optimum: its basis when that is e and
        five beta columns; otherwise (a degenerate basis with basic row slacks) five rows
        tight at the dual vertex y = -lambda (HiGHS's row duals: u . y = 1, g_j . y >= 0),
        chosen greedily so that [u; g_j1..5] is invertible. The kernel then pivots from
        that vertex if it is not quite optimal."""
        basic = self._margin.basic_columns()
        if basic.size == 6 and basic[0] == 0:
            basis = basic[1:] - 1
        else:
            basis = self._tight_rows(-self._margin.row_duals())
            if basis is None:
                return
        basis = np.ascontiguousarray(basis, dtype=np.int64)
        inverse = np.empty((6, 6))
        try:
            margin_simplex(self._kernel_rows, self._kernel_shift, np.zeros((0, 6)), basis,
                           inverse, np.zeros(0), np.zeros(0, dtype=np.int64), 0,
                           self._cache_bases, self._cache_inverses, self._cache_count)
        except ValueError:                       # singular basis: keep HiGHS
            return
        self._basis, self._inverse = basis, inverse

    def _tight_rows(self, y: np.ndarray) -> np.ndarray | None:
        rows = self._kernel_rows
        slack = rows @ y / np.linalg.norm(rows, axis=1)
        chosen = [self._kernel_shift / np.linalg.norm(self._kernel_shift)]
        picked = []
        for j in np.argsort(slack):
            if slack[j] > 1e-7:
                break
            candidate = rows[j] / np.linalg.norm(rows[j])
            if np.linalg.matrix_rank(np.vstack(chosen + [candidate]), tol=1e-8) == len(chosen) + 1:
                chosen.append(candidate)
                picked.append(j)
                if len(picked) == 5:
                    return np.array(picked)
        return None

    def margin(self, wrench: np.ndarray) -> float:
        """The largest emax [N] at which ``wrench`` (6,) is reachable: +inf when every
        emax is (the shift's wrench is balanced by internal forces, a grasp), -inf when no
        emax is (the wrench is outside A's range, e.g. collinear contact points)."""
        rhs = wrench / self._weight
        self._margin.set_row_bounds(self._rows, rhs, rhs)
        self.solves += 1
        solution = self._margin.solve()
        if solution.status == LPStatus.OPTIMAL:
            if self._basis is None:
                self._take_basis()
            return self._exact_margin(solution.x, rhs)
        if solution.status == LPStatus.UNBOUNDED:
            return float("inf")
        if solution.status == LPStatus.INFEASIBLE:
            return float("-inf")
        raise EquilibriumError(f"force-margin LP failed ({solution.status.value}: "
                               f"{solution.message})")


    def _exact_margin(self, x: np.ndarray, rhs: np.ndarray) -> float:
        """e [N] recomputed from the optimal support: the columns of e and of the
        positive beta solve the 6 rows exactly (lstsq, consistent), which removes the
        ~1e-11 W the simplex's own arithmetic leaves (1e-9 N matters at W ~ 500 N)."""
        support = np.flatnonzero(x > 1e-13)
        support = np.union1d([0], support)
        exact = np.linalg.lstsq(self._margin_columns[:, support], rhs, rcond=None)[0]
        if support.size > 1 and exact[1:].min() < -1e-13:
            return float(x[0] * self._weight)           # a degenerate support: keep HiGHS's
        return float(exact[0] * self._weight)


def _serpentine_order(points: np.ndarray) -> np.ndarray:
    """An order of (n, 2) points that visits a ~sqrt(n) x sqrt(n) grid row by row,
    alternating direction, so that consecutive points are near each other (one argsort
    of row + position along it)."""
    n = points.shape[0]
    if n <= SERPENTINE_FROM:
        return np.arange(n)
    low = points.min(axis=0)
    span = np.maximum(points.max(axis=0) - low, 1e-300)
    cells = max(1, int(np.sqrt(n)))
    scaled = (points - low) / span                       # in [0, 1]
    row = np.minimum(np.floor(scaled[:, 1] * cells), cells - 1)
    along = np.where(row % 2 == 1, 1.0 - scaled[:, 0], scaled[:, 0])
    return np.argsort(row + 0.5 * along, kind="stable")


class ForceDistribution:
    """The force problems of one model: its stance, its linearized cones, its origin."""

    def __init__(self, stance: ContactSet, generators: int, friction: np.ndarray,
                 force_generators: Callable[[], np.ndarray]):
        """The pyramids: m = ``generators`` faces per point with coefficients ``friction``
        (k,) mu' (kernel.cone_faces); ``force_generators`` gives their (k, m, 3)
        generators (cones.cone_generators) when an LP or a fallback first needs them."""
        self.stance = stance
        self.origin = moment_origin(stance.points)
        self.faces = kernel.cone_faces(stance, friction, generators)
        self._make_generators = force_generators
        self._generators: np.ndarray | None = None
        self._weight = stance.mass * stance.gravity
        self._origin_xy = (float(self.origin[0]), float(self.origin[1]))
        self._offsets, self._offsets_emax = np.zeros((stance.points.shape[0], 3)), 0.0
        self._qp: ContactForceQP | None = None
        self._lp: WrenchLP | None = None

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
            self._qp = ContactForceQP(self.stance, self.faces, self.origin,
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

    def _static_wrench(self, com: np.ndarray) -> np.ndarray:
        """:func:`target_wrench` of one static CoM (3,), the same operations on floats
        (a single CoM's arrays cost more than its arithmetic)."""
        weight, origin = self._weight, self._origin_xy
        return np.array([0.0, 0.0, weight, weight * (float(com[1]) - origin[1]),
                         -weight * (float(com[0]) - origin[0]), 0.0])

    def forces(self, com: np.ndarray, acceleration: np.ndarray | None,
               emax: float) -> np.ndarray:
        """Minimum-norm forces (k, 3) [N] for a CoM already known to be balanced;
        EquilibriumError when no solver gives forces that pass the checks."""
        if acceleration is None:
            wrench = self._static_wrench(com)
        else:
            wrench = self.wrenches(com[None], acceleration[None])[0]
        if emax != self._offsets_emax:
            self._offsets, self._offsets_emax = emax * self.unit_shift, emax
        offsets = self._offsets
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
