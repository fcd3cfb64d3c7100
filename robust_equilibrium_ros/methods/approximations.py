"""Y_out and Y_in of the incremental methods IP (Section II-F) and IPR (Section III).

Y_out (:class:`OuterApproximation`) is the intersection of the half-planes a . c <= b that
LPs bounding the support region Y in a direction a give (:class:`Bound`); it is stored as
a counter-clockwise polygon whose every edge carries the :class:`EdgeKind` of the
half-plane it lies on. Zero-length edges are kept on purpose: they are the "coincident
vertices" of Section III-B. Y_in (:class:`InnerRegion`) is a subset of Y given by its
half-planes; IP's (and IPR's fallback) is the hull of known points of Y
(:func:`hull_polygon`).
"""
from __future__ import annotations

import enum
from functools import cached_property
from typing import Callable, NamedTuple

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from ..kernel import EdgeKind, beyond_bounds_into, clip_outer_into
from ..polygon import BOUNDARY_TOLERANCE, SupportPolygon


class BoundStatus(enum.Enum):
    """What an LP in direction a says about Y."""

    BOUNDED = "bounded"        # sup of a . c over Y is finite
    UNBOUNDED = "unbounded"    # Y has no bound in direction a
    EMPTY = "empty"            # Y is empty: no CoM allows equilibrium


class Bound(NamedTuple):
    """One LP's answer in direction a (unit).

    Attributes:
        status: see :class:`BoundStatus`.
        offset: BOUNDED: sup of a . c over Y [m]; UNBOUNDED: a far virtual bound or None
            (the model then places one); EMPTY: None.
        point: a maximizer c* (2,) [m] in Y when the LP gives one (LP (7)), else None.
    """

    status: BoundStatus
    offset: float | None = None
    point: np.ndarray | None = None


class InnerRegion:
    """Y_in, a subset of Y: {c : normals @ c <= offsets}.

    Args:
        normals: (e, 2) unit outward normals; offsets: (e,) [m]; e = 0 while Y_in is
            empty.
        polygon_of: builds Y_in as a polygon (None while it has no area). Called on first
            use of :attr:`polygon` only: the decision loop tests the half-planes, and
            building the polygon of every intermediate IPR state would cost time.
    """

    def __init__(self, normals: np.ndarray, offsets: np.ndarray,
                 polygon_of: Callable[[], SupportPolygon | None]):
        self.normals, self.offsets = normals, offsets
        self._polygon_of = polygon_of

    @classmethod
    def nothing(cls) -> InnerRegion:
        """Y_in empty: nothing proven yet."""
        return cls(np.zeros((0, 2)), np.zeros(0), lambda: None)

    @classmethod
    def of_polygon(cls, polygon: SupportPolygon | None) -> InnerRegion:
        """Y_in given as a polygon (None: empty); its half-planes are the polygon's."""
        if polygon is None:
            return cls.nothing()
        return cls(polygon.normals, polygon.offsets, lambda: polygon)

    @cached_property
    def polygon(self) -> SupportPolygon | None:
        return self._polygon_of()

    @property
    def is_empty(self) -> bool:
        return self.offsets.size == 0


def hull_polygon(points: list[np.ndarray], scale: float) -> SupportPolygon | None:
    """conv(points) as a polygon, None while it has (almost) no area.

    ``scale`` [m] is the stance's size: areas below 1e-14 scale^2 count as none.
    """
    if len(points) < 3:
        return None
    points = np.array(points)
    try:
        hull = ConvexHull(points)
    except QhullError:
        return None
    if hull.volume <= 1e-14 * scale ** 2:
        return None
    return SupportPolygon.from_chain(points[hull.vertices])


class OuterApproximation:
    """Y_out as a CCW polygon with labelled edges, clipped one half-plane at a time."""

    def __init__(self, centre: np.ndarray, radius: float, tolerance: float):
        corners = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
        self.vertices = centre + radius * corners
        self.kinds = np.full(4, int(EdgeKind.BOX), dtype=np.int64)  # edge vertices[i] -> [i+1]
        self.tolerance = tolerance
        self.real_normals = np.zeros((0, 2))
        self.real_offsets = np.zeros(0)
        # directions an LP proved Y unbounded in; their edge may have zero length (a
        # boxed LP (7) maximizer in a corner of the far box)
        self.unbounded_normals = np.zeros((0, 2))
        self._last_kind = EdgeKind.BOX
        self.version = 0

    def add(self, normal: np.ndarray, offset: float, kind: EdgeKind) -> None:
        """Intersect with {c : normal . c <= offset}; ``normal`` is a unit vector."""
        self._last_kind = kind
        kind = int(kind)                  # self.kinds holds plain ints (numpy compares those fast)
        if kind == EdgeKind.REAL:
            self.real_normals = np.vstack([self.real_normals, normal])
            self.real_offsets = np.append(self.real_offsets, offset)
        elif kind == EdgeKind.TOUCHED:
            self.unbounded_normals = np.vstack([self.unbounded_normals, normal])
        self.version += 1
        vertices, kinds = self.vertices, self.kinds
        capacity = vertices.shape[0] + 2
        out_vertices, out_kinds = np.empty((capacity, 2)), np.empty(capacity, dtype=np.int64)
        # _ipr_kernel.c's clip_outer (kernel.clip_outer documents it; numpy twin in
        # test/ipr_twins.py): the bound runs along edges (their kind improves: IP's
        # maximizer on the far box), passes through a vertex (kept as a zero-length
        # edge), leaves every vertex outside (only rounding noise can do this: one point
        # remains) or cuts a run of vertices off (the usual case)
        count, _ = clip_outer_into(vertices, kinds, float(normal[0]), float(normal[1]),
                                   float(offset), kind, self.tolerance, out_vertices,
                                   out_kinds)
        self.vertices, self.kinds = out_vertices[:count], out_kinds[:count]

    def edges_of(self, kind: EdgeKind) -> np.ndarray:
        """(e,) bool: which edges are of ``kind``."""
        return self.kinds == int(kind)

    def untouched_edge_normal(self) -> np.ndarray | None:
        """Outward normal of a remaining BOX edge, or None."""
        box_edges = np.flatnonzero(self.edges_of(EdgeKind.BOX))
        if box_edges.size == 0:
            return None
        i = int(box_edges[0])
        edge = self.vertices[(i + 1) % self.vertices.shape[0]] - self.vertices[i]
        normal = np.array([edge[1], -edge[0]])
        norm = np.linalg.norm(normal)
        if norm == 0.0:
            centre = self.vertices.mean(axis=0)
            normal, norm = self.vertices[i] - centre, np.linalg.norm(self.vertices[i] - centre)
        return normal / norm

    def last_real_cuts(self, c: np.ndarray) -> bool:
        """The most recent bound is a tight one and c lies beyond it."""
        if self._last_kind is not EdgeKind.REAL:
            return False
        return float(self.real_normals[-1] @ c - self.real_offsets[-1]) > BOUNDARY_TOLERANCE

    def outside_real(self, xy: np.ndarray) -> np.ndarray:
        """(n,) bool: beyond some tight LP bound, hence certainly not in Y."""
        out = np.zeros(xy.shape[0], dtype=bool)
        if self.real_offsets.size:
            beyond_bounds_into(self.real_normals, self.real_offsets, xy, BOUNDARY_TOLERANCE,
                               out)
        return out
