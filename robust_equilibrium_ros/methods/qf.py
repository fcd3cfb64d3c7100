"""QF: the quasi-flat test of Section IV, c_xy in Hull({p_i^xy}) (eq. 10).

Sufficient for equilibrium when -g lies in every true friction cone (the proof of
Section IV-B sets every tangential force to zero, eq. 11). It ignores the linearization,
so ``generators`` only has to be valid. Robustness (emax > 0) is not derived for QF: with
f_i = l_i + f_i' the vertical-forces-only argument no longer balances the shifts' moments,
so building a robust QF model is refused.
"""
from __future__ import annotations

from ..hull import polygon_from_points
from .base import PolygonModel


class QFModel(PolygonModel):
    name = "qf"
    #: no robust variant (the module docstring says why): emax > 0 is refused
    robust = False
    #: the hull test is about the true cones: contact_forces asks LP (5) on the pyramids
    exact_for_pyramids = False

    def _build(self) -> None:
        if self.emax > 0:
            raise ValueError("emax: qf has no robust variant (Section IV's argument needs "
                             "the unshifted cones); use pp or ipr for emax > 0")
        if not self.stance.is_quasi_flat():
            raise ValueError("normals: qf needs a quasi-flat stance (-g inside every "
                             "friction cone, Section IV-B); this stance is not")
        self._polygon = polygon_from_points(self.stance.points[:, :2])
