"""Planar convex regions: the support polygon Y of Section II-B, and exact distances to it.

A region is the intersection of half-planes ``a_i . c <= b_i`` (|a_i| = 1, c in metres, xy
of the world frame). It may be bounded, unbounded or empty; it may also degenerate to a
segment or a point (two contacts on flat ground). Where regions come from:
halfplanes.py (a face list, e.g. cdd's), hull.py (points, eq. 10), tracing.py (the exact
boundary), halfplane_sweep.py (ipr's inner approximation).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kernel
from .lazy import lazy

#: Points within this distance [m] of the boundary count as inside.
BOUNDARY_TOLERANCE = 1e-9
#: Edges shorter than this [m] are rounding-level duplicates (e.g. two LP maximizers).
#: (The C polygon assembly's value, read from the kernel, as MIN_TURN.)
MIN_EDGE_LENGTH = kernel.MIN_EDGE_LENGTH
#: A vertex whose two edges turn by less than this [rad] is a point on one straight edge
#: (the tracer can stop on one where two columns give nearly the same edge); dropping it
#: moves the boundary by at most the edge's length times this angle.
MIN_TURN = kernel.MIN_TURN
_NO_ROWS = np.zeros((0, 2))


@dataclass(frozen=True)
class SupportPolygon:
    """A convex planar region, as half-planes and as its boundary.

    Build one with the named constructors (``empty_region``, ``whole_plane``,
    ``from_chain``, ``from_strip``) or the functions of halfplanes.py and hull.py.

    Attributes:
        normals: (e, 2) unit outward normals a_i of the edges (non-redundant).
        offsets: (e,) offsets b_i [m]: the region is {c : normals @ c <= offsets}.
        vertices: (v, 2) finite vertices [m], counter-clockwise.
        empty: no CoM position allows equilibrium.
        bounded: the region is bounded (False for the whole plane, a half-plane, a
            strip, a wedge...).
        unbounded_directions: (r, 2) unit directions of the extreme rays of the region's
            recession cone (r = 0 when bounded; two opposite rays for a line).
        pieces: (q, 6) the boundary as pieces c = start + t unit, t_low <= t <= t_high,
            columns (start x, start y, unit x, unit y, t_low, t_high); t_low = -inf or
            t_high = inf for rays and lines. Exterior distances are measured to them.
        aligned: piece i lies on edge line i, in boundary order (q = e); then the
            nearest boundary point of an exterior CoM lies on the piece of its most
            violated edge or next to it (see :meth:`signed_distance`).
    """

    normals: np.ndarray
    offsets: np.ndarray
    vertices: np.ndarray
    empty: bool
    bounded: bool
    unbounded_directions: np.ndarray
    pieces: np.ndarray
    aligned: bool = False

    def __post_init__(self) -> None:
        rows = np.empty((self.normals.shape[0], 3))
        rows[:, :2] = self.normals
        rows[:, 2] = self.offsets
        np.negative(rows[:, 2], out=rows[:, 2])
        object.__setattr__(self, "_rows", rows)
        if not (isinstance(self.pieces, np.ndarray) and self.pieces.dtype == np.float64
                and self.pieces.ndim == 2 and self.pieces.flags.c_contiguous):
            object.__setattr__(self, "pieces", np.ascontiguousarray(
                np.asarray(self.pieces, dtype=float).reshape(-1, 6)))

    # ------------------------------------------------------------------ constructors
    @classmethod
    def _closed(cls, normals, offsets, vertices, pieces, rows) -> SupportPolygon:
        """A polygon of positive area whose tables a C kernel has computed exactly as
        ``from_chain`` would (dynamic.py): aligned, bounded, rows (a_x, a_y, -b)."""
        polygon = object.__new__(cls)
        polygon.__dict__.update(normals=normals, offsets=offsets, vertices=vertices,
                                empty=False, bounded=True, unbounded_directions=_NO_ROWS,
                                pieces=pieces, aligned=True, _rows=rows)
        return polygon

    @classmethod
    def _tabled(cls, tables: bytes, start: int, count: int) -> SupportPolygon:
        """A polygon of positive area whose tables the C kernel has computed exactly as
        ``from_chain`` would (methods/direct.py): aligned, bounded; ``tables`` holds, as
        float64 from value ``start`` on, its count rows of vertices (2), normals (2),
        offsets (1), pieces (6) and rows (a_x, a_y, -b) (3), one table after the other.
        The arrays are read-only views of it, made when first read."""
        polygon = object.__new__(_TabledPolygon)
        state = polygon.__dict__      # item stores: the cheapest way in (~0.1 us each)
        state["_tables"] = tables
        state["_start"] = start
        state["_count"] = count
        return polygon

    @classmethod
    def empty_region(cls) -> SupportPolygon:
        """No CoM position allows equilibrium."""
        return cls(_NO_ROWS, np.zeros(0), _NO_ROWS, True, True, _NO_ROWS, np.zeros((0, 6)))

    @classmethod
    def whole_plane(cls) -> SupportPolygon:
        """Every CoM position allows equilibrium (e.g. a grasp-like stance)."""
        axes = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
        return cls(_NO_ROWS, np.zeros(0), _NO_ROWS, False, False, axes, np.zeros((0, 6)))

    @classmethod
    def from_chain(cls, vertices, ray_in=None, ray_out=None) -> SupportPolygon:
        """A region from its boundary traced counter-clockwise (tracing.py).

        Args:
            vertices: (v, 2) the boundary's vertices [m] in counter-clockwise order
                (v >= 1); rounding-level duplicates are merged. Without rays: a bounded
                region, a polygon (>= 3 vertices after merging), a segment or a point.
            ray_in, ray_out: for an unbounded region, the directions of the two rays
                that end the chain: the boundary comes in from infinity along the ray
                {vertices[0] + t ray_in, t >= 0} and leaves along {vertices[-1] +
                t ray_out}. Both None for a bounded region.
        """
        vertices = np.asarray(vertices, dtype=float).reshape(-1, 2)
        if ray_in is not None:
            vertices = _merge_duplicates(vertices, closed=False)
            return _open_polygon(cls, vertices, _unit(ray_in), _unit(ray_out))
        if vertices.shape[0] >= 3:
            polygon = _closed_polygon(cls, vertices)
            if polygon is not None:
                return polygon
        return _segment_or_point(cls, _merge_duplicates(vertices, closed=True))

    @classmethod
    def from_strip(cls, normal, lower: float, upper: float) -> SupportPolygon:
        """{c : lower <= normal . c <= upper}: a strip, a line (lower = upper), a
        half-plane (one bound infinite) or the whole plane (both infinite).

        The regions whose recession cone holds a line have no vertex: their boundary is
        one or two lines along the direction normal x e_z.
        """
        a = _unit(normal)
        along = np.array([-a[1], a[0]])
        if np.isfinite(lower) and np.isfinite(upper) and upper < lower:
            # a line whose two support values crossed by rounding, or truly nothing
            if lower - upper > BOUNDARY_TOLERANCE * max(1.0, abs(upper)):
                return cls.empty_region()
            lower = upper = 0.5 * (lower + upper)
        normals, offsets, pieces = [], [], []
        for side, bound in ((a, upper), (-a, -lower)):
            if np.isfinite(bound):
                start = bound * side
                direction = np.array([-side[1], side[0]])   # counter-clockwise
                normals.append(side)
                offsets.append(bound)
                pieces.append([*start, *direction, -np.inf, np.inf])
        if not normals:
            return cls.whole_plane()
        return cls(np.array(normals), np.array(offsets), _NO_ROWS, False, False,
                   np.array([along, -along]), np.array(pieces), True)

    def vertex_table(self) -> tuple | None:
        """(buffer, start, count) when the vertices (count, 2) are the float64 values
        ``start`` to ``start + 2 count`` of ``buffer`` as the C kernel wrote them (a
        polygon of ``_tabled``: read in place, no array made), else None."""
        return None

    # ------------------------------------------------------------------ queries
    #: ``distance_tables()`` region codes of the C kernel
    REGION, EMPTY = kernel.REGION_POLYGON, kernel.REGION_EMPTY
    WHOLE_PLANE = kernel.REGION_WHOLE_PLANE

    def distance_tables(self) -> tuple[np.ndarray, np.ndarray, bool, int]:
        """What the C kernel measures distances with: (rows (e, 3) of (a_x, a_y, -b),
        pieces (q, 6), aligned, region code: REGION, EMPTY or WHOLE_PLANE)."""
        if self.empty:
            return self._rows, self.pieces, False, self.EMPTY
        if self.normals.shape[0] == 0:
            return self._rows, self.pieces, False, self.WHOLE_PLANE
        return self._rows, self.pieces, self.aligned, self.REGION

    @property
    def area(self) -> float:
        """Area [m^2] (inf when unbounded, 0 when empty or degenerate)."""
        if self.empty:
            return 0.0
        if not self.bounded:
            return float("inf")
        return signed_area(self.vertices) if self.vertices.shape[0] >= 3 else 0.0

    def contains(self, points_xy: np.ndarray, tolerance: float = BOUNDARY_TOLERANCE) -> np.ndarray:
        """(n, 2) -> (n,) bool: inside or within ``tolerance`` [m] of the boundary."""
        return self.signed_distance(points_xy) >= -tolerance

    def signed_distance(self, points_xy: np.ndarray) -> np.ndarray:
        """Exact signed Euclidean distance [m] to the boundary, positive inside.

        Inside, it is min_i (b_i - a_i . c) (the polygon is the intersection of its edge
        half-planes); outside, the distance to the nearest boundary piece. For an
        ``aligned`` region that piece is the one of the edge e* that c violates most, or
        next to it: if the nearest point is inside edge e, a_e' . c - b_e' <= dist =
        a_e . c - b_e for every e'; if it is a vertex v, c - v lies between the normals of
        v's two edges, the only candidates for the largest a_e . (c - v). The C kernel
        measures e* and its two neighbours on each side (rounding where nearly parallel
        edges meet). An empty region gives -inf everywhere, the whole plane +inf.
        """
        points_xy = np.asarray(points_xy, dtype=float).reshape(-1, 2)
        n = points_xy.shape[0]
        if self.empty:
            return np.full(n, -np.inf)
        if self.normals.shape[0] == 0:
            return np.full(n, np.inf)
        return kernel.signed_distance(self._rows, self.pieces, points_xy, self.aligned)


def _table(polygon: _TabledPolygon, first: int, width: int) -> np.ndarray:
    """Table rows (count, width) from value start + first * count of the polygon's
    buffer (first: the widths of the tables before it)."""
    count = polygon._count
    # one ndarray constructor (read-only: the buffer is bytes), not frombuffer + reshape
    return _ndarray((count, width), _FLOAT64, polygon._tables,
                    8 * (polygon._start + first * count))


_ndarray, _FLOAT64 = np.ndarray, np.dtype(np.float64)


class _TabledPolygon(SupportPolygon):
    """SupportPolygon._tabled's polygon: the same attributes, read from the C kernel's
    buffer on first access (a new stance's polygon is often only measured against)."""

    # every tabled polygon is a closed ring of positive area: its flags are the class's
    empty = False
    bounded = True
    unbounded_directions = _NO_ROWS
    aligned = True

    def vertex_table(self) -> tuple:
        return self._tables, self._start, self._count

    @lazy
    def vertices(self) -> np.ndarray:
        return _table(self, 0, 2)

    @lazy
    def normals(self) -> np.ndarray:
        return _table(self, 2, 2)

    @lazy
    def offsets(self) -> np.ndarray:
        return _ndarray((self._count,), _FLOAT64, self._tables,
                        8 * (self._start + 4 * self._count))

    @lazy
    def pieces(self) -> np.ndarray:
        return _table(self, 5, 6)

    @lazy
    def _rows(self) -> np.ndarray:
        return _table(self, 11, 3)


#: the class of SupportPolygon._tabled's polygons (the C kernel makes them too:
#: kernel.stance_objects)
TABLED_POLYGON_CLASS = _TabledPolygon


def cyclic_shift(array: np.ndarray, shift: int) -> np.ndarray:
    """array[(i + shift) % n] along axis 0 (np.roll(array, -shift), without its overhead)."""
    shift %= max(array.shape[0], 1)
    return np.concatenate([array[shift:], array[:shift]])


def signed_area(vertices: np.ndarray) -> float:
    """Signed area [m^2] of a polygon (> 0 counter-clockwise)."""
    x, y = vertices.T
    return 0.5 * float(np.dot(x, cyclic_shift(y, 1)) - np.dot(y, cyclic_shift(x, 1)))


def _unit(vector) -> np.ndarray:
    vector = np.asarray(vector, dtype=float).reshape(2)
    return vector / np.hypot(vector[0], vector[1])


def _merge_duplicates(vertices: np.ndarray, closed: bool) -> np.ndarray:
    """Drop vertices within MIN_EDGE_LENGTH of their predecessor (cyclically if closed)."""
    if vertices.shape[0] <= 1:
        return vertices
    step = np.hypot(*(vertices[1:] - vertices[:-1]).T)
    keep = np.concatenate([[True], step > MIN_EDGE_LENGTH])
    vertices = vertices[keep]
    if closed and vertices.shape[0] > 1 and np.hypot(*(vertices[-1] - vertices[0])) <= \
            MIN_EDGE_LENGTH:
        vertices = vertices[:-1]
    return vertices


def _edge_pieces(starts: np.ndarray, ends: np.ndarray):
    """Segments start -> end: (normals (q, 2), offsets (q,), pieces (q, 6))."""
    edges = ends - starts
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    units = edges / lengths[:, None]
    normals = np.column_stack([units[:, 1], -units[:, 0]])
    offsets = np.einsum("ij,ij->i", normals, starts)
    pieces = np.column_stack([starts, units, np.zeros(len(lengths)), lengths])
    return normals, offsets, pieces


def _ring_edges(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edges v_{i+1} - v_i of a closed ring and their lengths."""
    edges = np.empty_like(vertices)
    np.subtract(vertices[1:], vertices[:-1], out=edges[:-1])
    np.subtract(vertices[0], vertices[-1], out=edges[-1])
    return edges, np.hypot(edges[:, 0], edges[:, 1])


def _closed_polygon(cls, vertices: np.ndarray) -> SupportPolygon | None:
    """A polygon of positive area from ccw vertices, or None when it has none.

    Few array operations (a new stance's polygon is on the node's path): edges, their
    lengths, rounding-level duplicates merged and points on straight edges dropped (the
    tracer already drops both; other callers may not), then rows and pieces in place."""
    edges, lengths = _ring_edges(vertices)
    if lengths.min() <= MIN_EDGE_LENGTH:
        vertices = _merge_duplicates(vertices, closed=True)
        if vertices.shape[0] < 3:
            return None
        edges, lengths = _ring_edges(vertices)
    # vertex i sits between edges i - 1 and i: drop it where they run straight on
    straight = _straight_at(np.concatenate([edges[-1:], edges[:-1]]), edges)
    if straight.any():
        vertices = vertices[~straight]
        if vertices.shape[0] < 3:
            return None
        edges, lengths = _ring_edges(vertices)
    # twice the area: sum of v_i x e_i (shoelace)
    if float(vertices[:, 0] @ edges[:, 1] - vertices[:, 1] @ edges[:, 0]) <= \
            2 * MIN_EDGE_LENGTH ** 2:
        return None
    count = vertices.shape[0]
    pieces = np.empty((count, 6))
    pieces[:, :2] = vertices
    np.divide(edges, lengths[:, None], out=pieces[:, 2:4])
    pieces[:, 4] = 0.0
    pieces[:, 5] = lengths
    normals = np.empty((count, 2))
    normals[:, 0] = pieces[:, 3]
    normals[:, 1] = -pieces[:, 2]
    offsets = normals[:, 0] * vertices[:, 0] + normals[:, 1] * vertices[:, 1]
    return cls(normals, offsets, vertices, False, True, _NO_ROWS, pieces, True)


def _segment_or_point(cls, vertices: np.ndarray) -> SupportPolygon:
    """A zero-area region: the segment between the two farthest vertices, or a point.

    As half-planes, a segment is its line (two opposite rows) closed by its two end
    rows; a point is four axis rows. Its boundary pieces are the segment itself (or the
    point as a piece of length 0), so that exterior distances are exact.
    """
    if vertices.shape[0] == 0:
        return cls.empty_region()
    spread = np.hypot(*(vertices - vertices[0]).T)
    first = vertices[int(np.argmax(spread))]
    spread = np.hypot(*(vertices - first).T)
    if spread.max() <= MIN_EDGE_LENGTH:
        x, y = vertices[0]
        normals = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
        offsets = np.array([x, -x, y, -y])
        piece = np.array([[x, y, 1.0, 0.0, 0.0, 0.0]])
        return cls(normals, offsets, vertices[:1].copy(), False, True, _NO_ROWS, piece)
    second = vertices[int(np.argmax(spread))]
    along = _unit(second - first)
    across = np.array([along[1], -along[0]])
    normals = np.array([across, -across, along, -along])
    offsets = np.array([across @ first, -across @ first, along @ second, -along @ first])
    length = float(np.hypot(*(second - first)))
    pieces = np.array([[*first, *along, 0.0, length], [*second, *-along, 0.0, length]])
    return cls(normals, offsets, np.array([first, second]), False, True, _NO_ROWS, pieces)


def _straight_at(incoming: np.ndarray, outgoing: np.ndarray) -> np.ndarray:
    """(v,) bool: the boundary runs straight on at each vertex whose incoming and outgoing
    edge directions (v, 2) turn by less than MIN_TURN: a point on an edge, no vertex."""
    cross = incoming[:, 0] * outgoing[:, 1] - incoming[:, 1] * outgoing[:, 0]
    lengths = np.hypot(incoming[:, 0], incoming[:, 1]) * np.hypot(outgoing[:, 0],
                                                                  outgoing[:, 1])
    return (cross < MIN_TURN * lengths) & (np.einsum("ij,ij->i", incoming, outgoing) > 0.0)


def _open_polygon(cls, vertices: np.ndarray, ray_in: np.ndarray,
                  ray_out: np.ndarray) -> SupportPolygon:
    """An unbounded region with at least one vertex: ray, segments, ray."""
    # the boundary arrives along -ray_in and leaves along ray_out; a traced chain can also
    # end at a point where it goes straight on along its ray
    edges = np.diff(vertices, axis=0)
    straight = _straight_at(np.vstack([-ray_in, edges]), np.vstack([edges, ray_out]))
    if straight.all():
        straight[0] = False
    vertices = vertices[~straight]
    first, last = vertices[0], vertices[-1]
    normals, offsets, pieces = _edge_pieces(vertices[:-1], vertices[1:])
    incoming, outgoing = -ray_in, ray_out      # directions of travel, counter-clockwise
    normal_in = np.array([incoming[1], -incoming[0]])
    normal_out = np.array([outgoing[1], -outgoing[0]])
    normals = np.vstack([normal_in, normals, normal_out])
    offsets = np.concatenate([[normal_in @ first], offsets, [normal_out @ last]])
    pieces = np.vstack([[*first, *incoming, -np.inf, 0.0], pieces,
                        [*last, *outgoing, 0.0, np.inf]])
    rays = np.array([ray_in]) if float(ray_in @ ray_out) > 1 - 1e-12 else \
        np.array([ray_in, ray_out])
    return cls(normals, offsets, vertices, False, False, rays, pieces, True)
