"""IP: incremental projection of Bretl and Lall (Section II-F), LP (7).

Each LP (7) (:class:`~.support_point_lp.SupportPointLP`) in a direction a gives a maximizer c*,
a point of Y on its boundary: Y_out gains a . c <= a . c*, and Y_in, the convex hull of
the maximizers found so far (a vertex list, as in the paper), gains c*. The far box on c
keeps LP (7) bounded; a maximizer on it marks a direction in which Y is unbounded.
"""
from __future__ import annotations

import numpy as np

from .approximations import Bound, InnerRegion
from .incremental import IncrementalModel
from .support_point_lp import SupportPointLP


class IPModel(IncrementalModel):
    name = "ip"
    initial_directions = 3

    def _prepare_lp(self) -> None:
        self._support_lp = SupportPointLP(self.wrench, self._centre, self._radius)

    def _bound(self, direction: np.ndarray) -> Bound:
        return self._support_lp.bound(direction)

    def _inner_region(self) -> InnerRegion:
        """Y_in = conv(maximizers of LP (7), CoMs that LP (5) accepted)."""
        return self._hull_region()
