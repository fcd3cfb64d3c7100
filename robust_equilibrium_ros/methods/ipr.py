"""IPR: incremental projection revisited (Section III), the paper's 4-variable LP.

Outer approximation (Section III-A): LP (9) in direction a (written out in
:meth:`IPRModel._prepare_lp`) gives the Y_out half-plane a . c <= -d^T h* without any
contact force. (9) unbounded means (7) infeasible: Y is empty; (9) infeasible means (7)
unbounded: Y is unbounded in direction a. Robust equilibrium only changes d into d - A l
(Section V-C).

Inner approximation (Section III-B): with the Y_out vertices v_i in CCW order (zero-length
edges kept, so coincident vertices count), Y_in is the intersection of the half-planes
bounded by the chords v_i v_{i+2} on the side away from v_{i+1}. Every Y_out edge lies on a
tight bound and so holds a point of Y; each chord then lies on the inner side of the
segment joining the touch points of the two edges around v_{i+1}, hence
Y_in is inside conv(touch points), inside Y. Y_in needs at least five vertices.
"""
from __future__ import annotations

import numpy as np

from ..errors import EquilibriumError
from ..halfplane_sweep import intersect_sorted_halfplanes
from ..kernel import chord_region_into
from ..polygon import SupportPolygon
from ..solvers import LPStatus
from ..solvers.dual_simplex4 import WarmDualSimplex
from .approximations import Bound, BoundStatus, InnerRegion
from .incremental import IncrementalModel
from .support_point_lp import SupportPointLP

_FREE = [0, 1, 2, 5]


class IPRModel(IncrementalModel):
    name = "ipr"
    initial_directions = 5

    def _prepare_lp(self) -> None:
        """LP (9) for this stance, as a 4-variable LP whose right-hand side alone moves.

        LP (9), in direction a (unit):

            maximize over h in R^6   d^T h
            subject to               V_w^T h <= 0,    D_xy^T h = a

        With g = (0, 0, -|g|) and W = m|g|, D_xy has only two non-zero entries,
        D_xy[3, 1] = W and D_xy[4, 0] = -W, so D_xy^T h = a reads

            h_3 = a_y / W,    h_4 = -a_x / W.

        Scaling h by W (the constraints are homogeneous) and keeping z = (h_0, h_1, h_2,
        h_5) free, (9) becomes

            maximize over z in R^4   q . z + (d_3 a_y - d_4 a_x) / W,
                                     q = (d_0, d_1, d_2, d_5) / W
            subject to               G z <= a_x V_4 - a_y V_3,
                                     G = V_w[[0, 1, 2, 5]]^T  (k m x 4)

        where V_3, V_4 are rows 3 and 4 of V_w. The optimal basis of one direction is dual
        feasible for the next, so a small dense dual simplex (solvers/dual_simplex4.py)
        re-solves from it; HiGHS backs it up. The optimum gives d^T h* per unit W.
        """
        weight = self.wrench.weight
        V = self.wrench.wrench_generators
        d = self.wrench.d / weight
        self._torque_rows = V[[3, 4]]                      # V_3, V_4
        self._d34 = d[[3, 4]]
        self._lp = WarmDualSimplex(V[_FREE].T, d[_FREE])
        self._support_lp: SupportPointLP | None = None   # only for unbounded directions

    def _bound(self, direction: np.ndarray) -> Bound:
        """LP (9) in ``direction``: Y_out gains a . c <= -d^T h*."""
        ax, ay = direction
        rhs = ax * self._torque_rows[1] - ay * self._torque_rows[0]
        solution = self._lp.solve(rhs, hint=direction)
        if solution.status == LPStatus.UNBOUNDED:
            return Bound(BoundStatus.EMPTY)
        if solution.status == LPStatus.INFEASIBLE:
            return self._unbounded_direction(direction)
        if solution.status != LPStatus.OPTIMAL:
            raise EquilibriumError(f"ipr: LP (9) failed ({solution.status.value})")
        d_dot_h = solution.objective + self._d34[0] * ay - self._d34[1] * ax
        return Bound(BoundStatus.BOUNDED, -float(d_dot_h))

    def _unbounded_direction(self, direction: np.ndarray) -> Bound:
        """(9) infeasible: Y is unbounded along ``direction``. The chord rule needs a
        point of Y on every edge, which a virtual far bound does not guarantee, so LP (7)
        (boxed) gives a real point of Y far along it; Y_in falls back to the hull of such
        known points wherever the chord rule cannot be used."""
        if self._support_lp is None:
            self._support_lp = SupportPointLP(self.wrench, self._centre, self._radius)
        return self._support_lp.bound(direction)

    def _inner_region(self) -> InnerRegion:
        """The chord rule, or where it cannot be used the hull of the known points of Y."""
        normals, offsets, corners = self._chords()
        if offsets.size == 0:
            return self._hull_region()
        return InnerRegion(normals, offsets,
                           lambda: self._chord_polygon(normals, offsets, corners))

    def _chords(self):
        """The chord rule of Section III-B on the current Y_out vertices v_0..v_{n-1}.

        Chord i joins v_i and v_{i+2}; Y_in = {c : a_i . c <= a_i . v_i} with a_i the unit
        normal of the chord pointing away from v_{i+1}. The rule needs a point of Y on
        every edge. A REAL edge has one. A TOUCHED (virtual) edge meets Y only if its
        neighbours are true bounds: Y crosses its line, inside REAL neighbours'
        half-planes, but two virtual edges in a row may cut that crossing off (a
        wedge-shaped Y then got a 100 m Y_in outside it); a BOX edge has none. Vertices
        within 1e-7 scale of their predecessor are snapped together first: a chord
        between nearly coincident vertices has a direction set by rounding noise;
        snapped, it has zero length and is skipped (its corner is a point of Y).

        Returns (normals (e, 2), offsets (e,) [m], corners): e = 0 where the rule cannot
        be used; corners: the chord polygon's CCW vertices from consecutive
        intersections (each within 1e-9 scale of every chord), or None. In C
        (``chord_region`` of _ipr_kernel.c; numpy twin in test/ipr_twins.py).
        """
        vertices, kinds = self.outer.vertices, self.outer.kinds
        v = vertices.shape[0]
        normals, offsets, corners = np.empty((v, 2)), np.empty(v), np.empty((v, 2))
        chords, count = chord_region_into(vertices, kinds, 1e-7 * self._scale,
                                          1e-9 * self._scale, normals, offsets, corners)
        return normals[:chords], offsets[:chords], corners[:count] if count > 0 else None

    def _chord_polygon(self, normals: np.ndarray, offsets: np.ndarray,
                       corners: np.ndarray | None) -> SupportPolygon | None:
        """The intersection of the chord half-planes (in CCW order), None without area:
        the consecutive intersections when they are its vertices, else the general sweep."""
        if offsets.size < 3:
            return None
        if corners is not None:
            return SupportPolygon.from_chain(corners)
        vertices = intersect_sorted_halfplanes(normals, offsets)
        if vertices is None or vertices.shape[0] < 3:
            return None
        return SupportPolygon.from_chain(vertices)
