"""The force-margin LP (the largest emax still balanced, Section V-B) and LP (5) with the
robust shift, for the CoMs the model's own test cannot answer: :class:`WrenchLP`
(persistent HiGHS models, and the warm dual simplex of _margin_kernel.c for batches).
"""
from __future__ import annotations

import numpy as np

from .contacts import ContactSet
from .errors import EquilibriumError
from .kernel import MarginKernel, MarginStatus
from .solvers import LinearProgram, LPStatus, feasible
from .vectors import cross
from .wrench import generator_wrenches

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
        # its state in C: the current basis and the optimal bases seen so far (each CoM
        # starts from the one whose vertex is lowest for it: a stance's margin function
        # has a few dozen linear pieces)
        self._kernel = MarginKernel(self._kernel_rows, self._kernel_shift, self._weight,
                                    origin, MARGIN_BASIS_CACHE)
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
        return feasible(self._feasibility.solve(), "robust LP (5)")

    @property
    def has_basis(self) -> bool:
        """Whether a first HiGHS solve has given the C kernel its warm start."""
        return self._kernel.has_basis

    def margins(self, wrenches: np.ndarray) -> np.ndarray:
        """:meth:`margin` of each wrench (n, 6) [N, N m], by the warm primal simplex of
        the dual LP in C (_margin_kernel.c: from the previous CoM's optimal vertex or the
        lowest cached one, usually no pivot at all) once a first HiGHS solve has given an
        optimal basis; HiGHS answers the CoMs the kernel gives up on."""
        n = wrenches.shape[0]
        if n == 1 and self._kernel.has_basis:
            return np.array([self.margin_of_one(wrenches[0])])
        out = np.empty(n)
        start = 0
        while not self._kernel.has_basis and start < n:
            value = self.margin(wrenches[start])        # its optimal basis, once one is
            if not self._kernel.has_basis:
                out[start] = value
                start += 1      # taken, the kernel answers this CoM too (more exactly:
                                # HiGHS leaves ~1e-11 W of its tolerances in e)
        if start == n:
            return out
        # nearby wrenches one after the other (their optimal vertices are near):
        # a serpentine order over a grid of the moment rows, which carry the CoM
        order = _serpentine_order(wrenches[start:, 3:5])
        rest = wrenches[start:] if order is None else wrenches[start:][order]
        rest = np.ascontiguousarray(rest, dtype=np.float64)
        solved = np.empty(rest.shape[0])
        status = np.empty(rest.shape[0], dtype=np.int64)
        pivots, gave_up, _ = self._kernel.wrenches(rest, solved, status, MAX_MARGIN_PIVOTS)
        self.kernel_pivots += pivots
        self.solves += rest.shape[0]
        if order is not None:
            solved[order], status[order] = solved.copy(), status.copy()
        if gave_up:
            for index in np.flatnonzero(status == MarginStatus.GAVE_UP):
                self.kernel_gave_up += 1
                solved[index] = self.margin(wrenches[start + index])
        out[start:] = solved
        return out

    def static_margins(self, coms: np.ndarray, origin_xy) -> tuple[np.ndarray, int] | None:
        """:meth:`margins` of static CoMs (n, c >= 2) [m], C-contiguous float64, in one C
        call that also makes their wrenches (forces.target_wrench's float operations),
        and how many were computed: a CoM with a NaN or inf gets NaN and is not
        counted. None (nothing done) before a
        first HiGHS solve has given the kernel a basis, or for a batch that
        :meth:`margins` would visit in its serpentine order."""
        n = coms.shape[0]
        if not self._kernel.has_basis or n > SERPENTINE_FROM:
            return None
        out = np.empty(n)
        status = np.empty(n, dtype=np.int64)
        pivots, gave_up, skipped = self._kernel.static_coms(coms, out, status,
                                                            MAX_MARGIN_PIVOTS)
        self.kernel_pivots += pivots
        self.solves += n - skipped
        if gave_up:
            weight = self._weight
            for index in np.flatnonzero(status == MarginStatus.GAVE_UP):
                self.kernel_gave_up += 1
                x, y = float(coms[index, 0]), float(coms[index, 1])
                out[index] = self.margin(np.array([0.0, 0.0, weight,
                                                   weight * (y - origin_xy[1]),
                                                   -weight * (x - origin_xy[0]), 0.0]))
        return out, n - skipped

    def _kernel_margin(self, com_or_wrench: np.ndarray, static: bool) -> float | None:
        """The kernel's margin [N] of one static CoM (1, 2) [m] or one wrench (1, 6)
        [N, N m], on arrays kept for it (a single CoM's allocations cost more than its
        pivots); None when it gives up (HiGHS answers then)."""
        margin, status = self._one
        call = self._kernel.static_coms if static else self._kernel.wrenches
        pivots, gave_up, _ = call(com_or_wrench, margin, status, MAX_MARGIN_PIVOTS)
        self.kernel_pivots += pivots
        self.solves += 1
        if gave_up:
            self.kernel_gave_up += 1
            return None
        return float(margin[0])

    def margin_of_one(self, wrench: np.ndarray) -> float:
        """:meth:`margins` of one wrench (6,) once the kernel has a basis."""
        value = self._kernel_margin(np.ascontiguousarray(wrench, dtype=np.float64)[None],
                                    static=False)
        return self.margin(wrench) if value is None else value

    def static_margin(self, com_x: float, com_y: float, origin_xy) -> float | None:
        """:meth:`margins` of one static CoM [m], or None before a first HiGHS solve has
        given the kernel a basis (the wrench is made in C, as forces.target_wrench makes
        it: the same float operations)."""
        if not self._kernel.has_basis:
            return None
        value = self._kernel_margin(np.array([[com_x, com_y]]), static=True)
        if value is None:
            weight = self._weight
            value = self.margin(np.array([0.0, 0.0, weight, weight * (com_y - origin_xy[1]),
                                          -weight * (com_x - origin_xy[0]), 0.0]))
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
        try:
            self._kernel.start_from(basis)
        except ValueError:                       # singular basis: keep HiGHS
            return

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
            if not self._kernel.has_basis:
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


def _serpentine_order(points: np.ndarray) -> np.ndarray | None:
    """An order of (n, 2) points that visits a ~sqrt(n) x sqrt(n) grid row by row,
    alternating direction, so that consecutive points are near each other (one argsort
    of row + position along it)."""
    n = points.shape[0]
    if n <= SERPENTINE_FROM:
        return None                 # the given order
    low = points.min(axis=0)
    span = np.maximum(points.max(axis=0) - low, 1e-300)
    cells = max(1, int(np.sqrt(n)))
    scaled = (points - low) / span                       # in [0, 1]
    row = np.minimum(np.floor(scaled[:, 1] * cells), cells - 1)
    along = np.where(row % 2 == 1, 1.0 - scaled[:, 0], scaled[:, 0])
    return np.argsort(row + 0.5 * along, kind="stable")
