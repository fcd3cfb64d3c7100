"""Planar convex regions: the support polygon Y of Section II-B and its approximations.

A region is the intersection of half-planes ``a_i . c <= b_i`` (|a_i| = 1, c in metres, xy
of the world frame). It may be bounded, unbounded or empty; it may also degenerate to a
segment or a point (two contacts on flat ground).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from .errors import EquilibriumError

#: Elements per (edges, CoMs) temporary in batch distance computations (256 KB).
_CHUNK_ELEMENTS = 131072
#: Up to this many (edge, exterior CoM) pairs, distances are taken to every edge.
_SMALL_EXTERIOR = 2048
#: Points within this distance [m] of the boundary count as inside.
BOUNDARY_TOLERANCE = 1e-9
_PARALLEL = 1e-12


@dataclass(frozen=True)
class SupportPolygon:
    """A convex planar region, as half-planes and as its boundary.

    Attributes:
        normals: (e, 2) unit outward normals a_i of the edges (non-redundant).
        offsets: (e,) offsets b_i [m]: the region is {c : normals @ c <= offsets}.
        vertices: (v, 2) finite vertices [m], counter-clockwise.
        empty: no CoM position allows equilibrium.
        bounded: the region is bounded (False for the whole plane, a half-plane, a
            strip, a wedge...).
        unbounded_directions: (r, 2) unit directions of the extreme rays of the region's
            recession cone (r = 0 when bounded; two opposite rays for a line).
    """

    normals: np.ndarray
    offsets: np.ndarray
    vertices: np.ndarray
    empty: bool
    bounded: bool
    unbounded_directions: np.ndarray
    # boundary pieces c = start + t u, t in [t_low, t_high], for exterior distances
    _starts: np.ndarray
    _units: np.ndarray
    _t_low: np.ndarray
    _t_high: np.ndarray
    # piece i lies on edge line i: the nearest boundary point of an exterior CoM is then
    # on the piece of its most violated edge (see signed_distance)
    _aligned: bool = False

    @classmethod
    def empty_region(cls) -> "SupportPolygon":
        """No CoM position allows equilibrium."""
        return _empty_polygon()

    @classmethod
    def whole_plane(cls) -> "SupportPolygon":
        """Every CoM position allows equilibrium (e.g. a grasp-like stance)."""
        return polygon_from_halfplanes(np.zeros((0, 2)), np.zeros(0))

    @classmethod
    def from_ccw_vertices(cls, vertices) -> "SupportPolygon":
        """A bounded convex polygon from its (>= 3) counter-clockwise vertices [m]."""
        return polygon_from_ccw_vertices(vertices)

    @property
    def area(self) -> float:
        """Area [m^2] (inf when unbounded, 0 when empty or degenerate)."""
        if self.empty:
            return 0.0
        if not self.bounded:
            return float("inf")
        return _area(self.vertices)

    def contains(self, points_xy: np.ndarray, tolerance: float = BOUNDARY_TOLERANCE) -> np.ndarray:
        """(n, 2) -> (n,) bool: inside or within ``tolerance`` [m] of the boundary."""
        return self.signed_distance(points_xy) >= -tolerance

    def signed_distance(self, points_xy: np.ndarray) -> np.ndarray:
        """Exact signed Euclidean distance [m] to the boundary, positive inside.

        Inside, it is min_i (b_i - a_i . c) (the polygon is the intersection of its edge
        half-planes); outside, the distance to the nearest boundary piece, which lies on
        the edge e* that c violates most (or at one of its ends): if the nearest point is
        inside edge e, a_e' . c - b_e' <= dist = a_e . c - b_e for every e'; if it is a
        vertex v, c - v lies between the normals of v's two edges, the only candidates
        for the largest a_e . (c - v). So one segment distance per CoM. An empty region
        gives -inf everywhere, the whole plane +inf.

        Arrays are laid out (edges, CoMs) so that every reduction runs across rows,
        element-wise, which numpy vectorizes; per-row reductions over a few edges cost
        several times more for large batches.
        """
        points_xy = np.asarray(points_xy, dtype=float).reshape(-1, 2)
        n = points_xy.shape[0]
        if self.empty:
            return np.full(n, -np.inf)
        if self.normals.shape[0] == 0:
            return np.full(n, np.inf)
        # chunks keep every (edges, CoMs) temporary in cache (and out of mmap'ed memory)
        chunk = max(64, _CHUNK_ELEMENTS // self.normals.shape[0])
        # homogeneous coordinates (x, y, 1): one matrix product gives a . c - b
        homogeneous = np.empty((3, n))
        homogeneous[:2] = points_xy.T
        homogeneous[2] = 1.0
        rows = self._rows
        if n <= chunk:
            return self._signed_distance_chunk(rows, homogeneous)
        distance = np.empty(n)
        for start in range(0, n, chunk):
            distance[start:start + chunk] = self._signed_distance_chunk(
                rows, homogeneous[:, start:start + chunk])
        return distance

    def _signed_distance_chunk(self, rows: np.ndarray, homogeneous: np.ndarray) -> np.ndarray:
        violation = rows @ homogeneous
        coms = homogeneous[:2]
        distance = -violation.max(axis=0)
        outside = distance < 0
        if outside.any():
            if self._aligned:
                # the most violated edge holds the nearest boundary point (see above);
                # its two neighbours on each side are tried too: where nearly parallel
                # edges meet, the clipped pieces' ends are off their exact lines by
                # rounding and the argmax can land one or two edges away
                count = self.normals.shape[0]
                if count * int(outside.sum()) <= _SMALL_EXTERIOR:
                    distance[outside] = -self._all_edges_distance(coms[:, outside],
                                                                  violation[:, outside])
                    return distance
                nearest = violation[:, outside].argmax(axis=0)
                steps = np.arange(-min(2, (count - 1) // 2), min(2, count // 2) + 1)
                candidates = (nearest[None, :] + steps[:, None]) % count
                distance[outside] = -self._segment_distance(coms[:, outside],
                                                            candidates).min(axis=0)
            else:
                distance[outside] = -self._exterior_distance(coms.T[outside])
        return distance

    def _all_edges_distance(self, coms: np.ndarray, violation: np.ndarray) -> np.ndarray:
        """(2, n) CoMs, their (e, n) violations -> (n,) distance to the nearest piece.

        Per edge, sqrt(perpendicular^2 + overshoot beyond the piece's ends^2): fewer
        numpy calls than the argmax path, which wins for a handful of CoMs."""
        units, along_offset, t_low, t_high = self._piece_columns
        along = units @ coms
        along -= along_offset
        overshoot = np.maximum(along - t_high, t_low - along)
        np.maximum(overshoot, 0.0, out=overshoot)
        return np.hypot(violation, overshoot).min(axis=0)   # hypot: no overflow at 1e200 m

    def _segment_distance(self, coms: np.ndarray, edges: np.ndarray) -> np.ndarray:
        """(2, n) CoMs, (k, n) edge indices -> (k, n) distances to those boundary pieces."""
        sx, sy, ux, uy, t_low, t_high = np.take(self._piece_table, edges, axis=1)
        dx = coms[0] - sx
        dy = coms[1] - sy
        t = dx * ux
        t += dy * uy
        np.clip(t, t_low, t_high, out=t)
        dx -= t * ux
        dy -= t * uy
        dx *= dx
        dy *= dy
        dx += dy
        return np.sqrt(dx, out=dx)

    def __post_init__(self) -> None:
        table = np.vstack([self._starts.T, self._units.T, self._t_low, self._t_high]) \
            if self._starts.shape[0] else np.zeros((6, 0))
        object.__setattr__(self, "_piece_table", table)
        object.__setattr__(self, "_rows", np.column_stack([self.normals, -self.offsets]))
        # for _all_edges_distance: units, u . start, and the pieces' ends, as columns
        object.__setattr__(self, "_piece_columns", (
            self._units, np.einsum("ej,ej->e", self._units, self._starts)[:, None],
            self._t_low[:, None], self._t_high[:, None]))

    def _exterior_distance(self, points_xy: np.ndarray) -> np.ndarray:
        rel = points_xy[:, None, :] - self._starts[None, :, :]
        t = np.einsum("nej,ej->ne", rel, self._units)
        t = np.clip(t, self._t_low, self._t_high)
        nearest = rel - t[..., None] * self._units[None, :, :]
        return np.sqrt(np.einsum("nej,nej->ne", nearest, nearest).min(axis=1))


def cyclic_shift(array: np.ndarray, shift: int) -> np.ndarray:
    """array[(i + shift) % n] along axis 0 (np.roll(array, -shift), without its overhead)."""
    shift %= max(array.shape[0], 1)
    return np.concatenate([array[shift:], array[:shift]])


def _empty_polygon() -> SupportPolygon:
    z2, z1 = np.zeros((0, 2)), np.zeros(0)
    return SupportPolygon(z2, z1, z2, True, True, z2, z2, z2, z1, z1)


def _normalize(normals: np.ndarray, offsets: np.ndarray):
    """Unit normals; returns None if a constant row 0 <= b is violated (empty region)."""
    norms = np.linalg.norm(normals, axis=1)
    scale = max(1.0, float(np.max(np.abs(offsets), initial=0.0)))
    constant = norms <= 1e-12 * scale
    if np.any(offsets[constant] < -1e-9 * scale):
        return None
    keep = ~constant
    return normals[keep] / norms[keep, None], offsets[keep] / norms[keep]


def _left_normal_angle(normals: np.ndarray) -> np.ndarray:
    return np.arctan2(normals[:, 1], normals[:, 0])


def _line_intersections(a1, b1, a2, b2):
    det = a1[:, 0] * a2[:, 1] - a1[:, 1] * a2[:, 0]
    x = (b1 * a2[:, 1] - b2 * a1[:, 1]) / det
    y = (a1[:, 0] * b2 - a2[:, 0] * b1) / det
    return np.column_stack([x, y])


def _chebyshev_center(normals: np.ndarray, offsets: np.ndarray, radius_cap: float):
    """Deepest point of the region (capped): (centre, radius); radius < 0 when empty.

    The LP (x free, r <= cap) is always feasible and bounded, so any other status is a
    solver failure: EquilibriumError, never an "empty region" guessed from it.
    """
    from .solvers import solve_lp

    e = normals.shape[0]
    cost = np.array([0.0, 0.0, -1.0])
    A = np.column_stack([normals, np.ones(e)])
    solution = solve_lp(cost, A_ub=A, b_ub=offsets,
                        lower=np.array([-np.inf, -np.inf, -np.inf]),
                        upper=np.array([np.inf, np.inf, radius_cap]))
    if solution.status != "optimal":
        raise EquilibriumError(f"polygon: Chebyshev-centre LP failed ({solution.status.value}: "
                               f"{solution.message})")
    return solution.x[:2], float(solution.x[2])


def polygon_from_halfplanes(normals, offsets, scale: float = 1.0,
                            interior_candidates=None) -> SupportPolygon:
    """The region {c in R^2 : normals @ c <= offsets}, with redundant rows removed.

    Args:
        normals: (e, 2) (not necessarily unit) row vectors a_i.
        offsets: (e,) right-hand sides b_i.
        scale: a length [m] typical of the problem (e.g. the contacts' extent); sets the
            tolerances and the cap of the interior-point search.
        interior_candidates: optional (p, 2) points likely to be strictly inside (e.g. the
            contacts' centroid); the first one that is saves the Chebyshev-centre LP.
    """
    normals = np.asarray(normals, dtype=float).reshape(-1, 2)
    offsets = np.asarray(offsets, dtype=float).reshape(-1)
    normalized = _normalize(normals, offsets)
    if normalized is None:
        return _empty_polygon()
    normals, offsets = normalized
    if normals.shape[0] == 0:
        # the whole plane: unbounded in every direction
        z2, z1 = np.zeros((0, 2)), np.zeros(0)
        return SupportPolygon(z2, z1, z2, False, False, _recession_rays(z2), z2, z2, z1, z1)
    scale = max(float(scale), 1e-3)
    centre = _deepest_candidate(normals, offsets, interior_candidates, 1e-6 * scale)
    if centre is None:
        centre = _chebyshev_center(normals, offsets, radius_cap=1e3 * scale)
    if centre is None:
        return _empty_polygon()
    point, radius = centre
    if radius > 1e-9 * scale and normals.shape[0] >= 3:
        try:
            keep = _nonredundant_by_polarity(normals, offsets, point)
        except QhullError:
            keep = np.arange(normals.shape[0])
    else:
        keep = np.arange(normals.shape[0])
    if radius < -1e-9 * scale:
        return _empty_polygon()
    return _assemble(normals[keep], offsets[keep], point, scale)


def _deepest_candidate(normals, offsets, candidates, depth: float):
    """(point, its depth) for the candidate deepest inside, if deeper than ``depth``."""
    if candidates is None:
        return None
    candidates = np.asarray(candidates, dtype=float).reshape(-1, 2)
    slack = (offsets[:, None] - normals @ candidates.T).min(axis=0)
    best = int(np.argmax(slack))
    return (candidates[best], float(slack[best])) if slack[best] > depth else None


def _nonredundant_by_polarity(normals, offsets, interior) -> np.ndarray:
    """Rows that support an edge: vertices of the hull of the polar points a_i / s_i.

    With the interior point at the origin the region is {c : (a_i / s_i) . c <= 1},
    s_i = b_i - a_i . o > 0, and its non-redundant rows are the hull vertices of the polar
    points together with the origin (Grünbaum, polarity of convex sets).
    """
    slack = offsets - normals @ interior
    polar = normals / slack[:, None]
    hull = ConvexHull(np.vstack([polar, np.zeros((1, 2))]))
    vertices = hull.vertices[hull.vertices < normals.shape[0]]
    return np.sort(vertices)


def _assemble(normals, offsets, interior, scale) -> SupportPolygon:
    """Order edges by normal angle, clip to a big box, and build the boundary pieces."""
    order = np.argsort(_left_normal_angle(normals), kind="stable")
    normals, offsets = normals[order], offsets[order]
    box = 1e6 * scale + float(np.max(np.abs(interior)))
    box_normals = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    clip_normals = np.vstack([normals, box_normals])
    clip_offsets = np.concatenate([offsets, np.full(4, box) + box_normals @ np.zeros(2)])
    polygon = _clip_box(clip_normals, clip_offsets, box, tolerance=1e-9 * scale)
    if polygon.shape[0] == 0:
        return _empty_polygon()
    on_box = np.any(np.abs(np.abs(polygon) - box) <= 1e-6 * box, axis=1)
    bounded = not np.any(on_box)
    finite = polygon[~on_box] if not bounded else polygon
    finite = _ccw_from(finite, polygon, on_box)
    directions = _recession_rays(normals) if not bounded else np.zeros((0, 2))
    # keep only rows that touch the finite boundary (or are unbounded edges)
    active = _active_rows(normals, offsets, polygon, 1e-7 * max(scale, 1.0))
    normals, offsets = normals[active], offsets[active]
    starts, units, t_low, t_high = _pieces(polygon, on_box, box, bounded)
    lengths = t_high - t_low
    proper = (starts.shape[0] >= 2 and np.all(lengths > 1e-9 * scale)
              and _area(polygon) > 1e-12 * scale ** 2)
    if proper:
        # one edge line per piece, in boundary order: aligned for signed_distance
        aligned = _rows_of_pieces(normals, offsets, starts, units, t_low, t_high, scale)
        proper = aligned is not None
        if proper:
            normals, offsets, starts, units, t_low, t_high = aligned
    return SupportPolygon(normals, offsets, finite, False, bounded, directions,
                          starts, units, t_low, t_high, proper)


def _rows_of_pieces(normals, offsets, starts, units, t_low, t_high, scale):
    """The half-plane row each boundary piece lies on, in piece order; None if a piece
    matches no row.

    The rows (from the projection) are exact; a piece's own direction is not when it is
    tiny: clipping nearly parallel rows can leave a piece of ~1e-9 m pointing backwards,
    whose line would cut the whole region off. So each piece takes the row on which both
    its ends lie and whose outward normal agrees with the piece's, or the fast aligned
    path is not used. A tiny piece (<= 1e-6 scale) becomes a point on its row, with the
    row's direction, so that its distance stays exact (to its length).
    """
    ends = starts + np.where(np.isfinite(t_high), t_high, 0.0)[:, None] * units
    begins = starts + np.where(np.isfinite(t_low), t_low, 0.0)[:, None] * units
    tolerance = 1e-7 * max(scale, 1.0)
    on_row = ((np.abs(begins @ normals.T - offsets) <= tolerance)
              & (np.abs(ends @ normals.T - offsets) <= tolerance))
    piece_normals = np.column_stack([units[:, 1], -units[:, 0]])
    agreement = np.where(on_row, piece_normals @ normals.T, -np.inf)
    best = agreement.argmax(axis=1)
    lengths = np.where(np.isfinite(t_high - t_low), t_high - t_low, np.inf)
    good = agreement[np.arange(best.size), best]
    # long pieces must point along their row; tiny ones only need to lie on one
    tiny = lengths <= 1e-6 * scale
    if np.any(~np.isfinite(good)) or np.any((good < 1 - 1e-6) & ~tiny):
        return None
    normals, offsets = normals[best], offsets[best]
    if np.any(tiny):
        units, starts = units.copy(), starts.copy()
        t_low, t_high = t_low.copy(), t_high.copy()
        units[tiny] = np.column_stack([-normals[tiny, 1], normals[tiny, 0]])
        starts[tiny] = begins[tiny]
        t_low[tiny] = 0.0
        t_high[tiny] = 0.0
    return normals, offsets, starts, units, t_low, t_high


def _area(polygon: np.ndarray) -> float:
    x, y = polygon.T
    return 0.5 * float(np.dot(x, cyclic_shift(y, 1)) - np.dot(y, cyclic_shift(x, 1)))


def _clip_box(normals, offsets, box, tolerance) -> np.ndarray:
    """Sutherland-Hodgman: clip the square [-box, box]^2 by each half-plane, CCW out."""
    polygon = np.array([[box, box], [-box, box], [-box, -box], [box, -box]], dtype=float)
    for a, b in zip(normals, offsets):
        if polygon.shape[0] == 0:
            break
        value = polygon @ a - b
        inside = value <= tolerance
        if np.all(inside):
            continue
        if not np.any(inside):
            return np.zeros((0, 2))
        nxt = np.roll(np.arange(polygon.shape[0]), -1)
        out = []
        for i in range(polygon.shape[0]):
            j = nxt[i]
            if inside[i]:
                out.append(polygon[i])
            if inside[i] != inside[j]:
                t = value[i] / (value[i] - value[j])
                out.append(polygon[i] + t * (polygon[j] - polygon[i]))
        polygon = np.array(out)
    return _dedupe(polygon, tolerance)


def _dedupe(polygon: np.ndarray, tolerance: float) -> np.ndarray:
    if polygon.shape[0] <= 1:
        return polygon
    keep = np.linalg.norm(polygon - np.roll(polygon, 1, axis=0), axis=1) > max(tolerance, 1e-12)
    if not np.any(keep):
        return polygon[:1]
    return polygon[keep]


def _ccw_from(finite, polygon, on_box):
    """Finite vertices in CCW order, starting after the box part for unbounded regions."""
    if not np.any(on_box):
        return finite
    n = polygon.shape[0]
    box_indices = np.flatnonzero(on_box)
    # rotate so the sequence starts right after the last box vertex of the box run
    for start in box_indices:
        if not on_box[(start + 1) % n]:
            rolled = np.roll(np.arange(n), -(start + 1))
            return polygon[rolled][~on_box[rolled]]
    return finite


def _recession_rays(normals: np.ndarray) -> np.ndarray:
    """Extreme rays of {u : normals @ u <= 0}, as unit vectors."""
    if normals.shape[0] == 0:
        return np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    candidates = np.vstack([np.column_stack([-normals[:, 1], normals[:, 0]]),
                            np.column_stack([normals[:, 1], -normals[:, 0]])])
    feasible = np.all(candidates @ normals.T <= 1e-9, axis=1)
    rays = candidates[feasible]
    if rays.shape[0] == 0:
        return np.zeros((0, 2))
    # drop duplicates by direction (not by arctan2 angle: -pi and pi are one direction)
    kept = []
    for ray in rays:
        if all(float(ray @ other) < 1 - 1e-9 for other in kept):
            kept.append(ray)
    return np.array(kept)


def _active_rows(normals, offsets, polygon, tolerance) -> np.ndarray:
    """Rows on which at least two boundary vertices (an edge) lie.

    A segment region (collinear contacts) has two vertices: the rows that close its ends
    touch one vertex each and must stay, or every CoM on the segment's line, however far
    beyond its ends, would pass the half-plane test.
    """
    touching = np.abs(polygon @ normals.T - offsets) <= tolerance
    count = touching.sum(axis=0)
    active = count >= 2
    if polygon.shape[0] <= 2 or not np.any(active):
        active = count >= 1
    return active


def _pieces(polygon, on_box, box, bounded):
    """Boundary pieces for exterior distances: segments, plus rays/lines if unbounded.

    For an unbounded region the clipped polygon has sides on the clipping box; they are
    not boundary. A side with both ends on the box is still a true edge (a whole line, as
    for a half-plane, a strip or a line region) unless it runs along the box, which its
    midpoint tells.
    """
    n = polygon.shape[0]
    nxt = np.roll(np.arange(n), -1)
    if bounded:
        keep = np.ones(n, dtype=bool)
    else:
        middle = 0.5 * (polygon + polygon[nxt])
        along_box = np.any(np.abs(np.abs(middle) - box) <= 1e-6 * box, axis=1)
        keep = ~(on_box & on_box[nxt] & along_box)
    starts = polygon[keep]
    vectors = polygon[nxt][keep] - starts
    lengths = np.linalg.norm(vectors, axis=1)
    units = np.where(lengths[:, None] > 0, vectors / np.where(lengths > 0, lengths, 1)[:, None],
                     np.array([1.0, 0.0]))
    t_low = np.zeros(starts.shape[0])
    t_high = lengths
    if not bounded:
        # a piece that reaches the box is really a ray: let it run on
        ends_on_box = on_box[nxt][keep]
        starts_on_box = on_box[keep]
        t_high = np.where(ends_on_box, np.inf, t_high)
        t_low = np.where(starts_on_box, -np.inf, t_low)
    return starts, units, t_low, t_high


def polygon_from_ccw_vertices(vertices: np.ndarray) -> SupportPolygon:
    """A bounded convex polygon from its counter-clockwise vertices (>= 3, no checks)."""
    vertices = np.asarray(vertices, dtype=float)
    edges = cyclic_shift(vertices, 1) - vertices
    lengths = np.linalg.norm(edges, axis=1)
    keep = lengths > 1e-10   # [m]: rounding-level duplicates, e.g. two LP maximizers
    vertices, edges, lengths = vertices[keep], edges[keep], lengths[keep]
    units = edges / lengths[:, None]
    normals = np.column_stack([units[:, 1], -units[:, 0]])
    offsets = np.einsum("ij,ij->i", normals, vertices)
    return SupportPolygon(normals, offsets, vertices, False, True, np.zeros((0, 2)),
                          vertices, units, np.zeros(lengths.shape[0]), lengths, True)


def intersect_sorted_halfplanes(normals: np.ndarray, offsets: np.ndarray,
                                tolerance: float = 1e-12) -> np.ndarray | None:
    """CCW vertices of a bounded intersection of half-planes given in cyclic angle order.

    The classic deque sweep (each line enters once, leaves at most once), for the few tens
    of lines of an IPR inner approximation. Returns None when the intersection is empty
    or degenerate. ``normals`` (e, 2) must be unit vectors, ordered counter-clockwise.
    """
    angles = np.arctan2(normals[:, 1], normals[:, 0])
    start = int(np.argmin(angles))
    order = list(range(start, len(angles))) + list(range(start))
    lines = [(float(normals[i, 0]), float(normals[i, 1]), float(offsets[i])) for i in order]

    def meet(l1, l2):
        det = l1[0] * l2[1] - l1[1] * l2[0]
        if abs(det) < 1e-15:
            return None
        return ((l1[2] * l2[1] - l2[2] * l1[1]) / det, (l1[0] * l2[2] - l2[0] * l1[2]) / det)

    def outside(line, point):
        return point is None or line[0] * point[0] + line[1] * point[1] - line[2] > tolerance

    def parallel(l1, l2):
        # 1e-12: rows that should be equal differ by rounding (~1e-14 in a normal)
        return abs(l1[0] * l2[1] - l1[1] * l2[0]) < 1e-12 and l1[0] * l2[0] + l1[1] * l2[1] > 0

    kept: list = []
    for line in lines:
        if kept and parallel(kept[-1], line):
            if line[2] >= kept[-1][2]:
                continue          # parallel, same side, looser
            kept.pop()
        while len(kept) >= 2 and outside(line, meet(kept[-2], kept[-1])):
            kept.pop()
        while len(kept) >= 2 and outside(line, meet(kept[0], kept[1])):
            kept.pop(0)
        kept.append(line)
    # a row whose angle is near -pi can also stand, by rounding, at the end of the order
    while len(kept) >= 2 and parallel(kept[-1], kept[0]):
        if kept[-1][2] < kept[0][2]:
            kept[0] = kept[-1]
        kept.pop()
    while len(kept) >= 3 and outside(kept[0], meet(kept[-2], kept[-1])):
        kept.pop()
    while len(kept) >= 3 and outside(kept[-1], meet(kept[0], kept[1])):
        kept.pop(0)
    if len(kept) < 3:
        return None
    vertices = [meet(kept[i], kept[(i + 1) % len(kept)]) for i in range(len(kept))]
    if any(v is None for v in vertices):
        return None
    vertices = np.array(vertices)
    if _area(vertices) <= 0.0:
        return None
    return vertices


def polygon_from_points(points_xy) -> SupportPolygon:
    """Convex hull of planar points (eq. 10), as a region; handles points and segments."""
    points_xy = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    scale = max(float(np.ptp(points_xy, axis=0).max(initial=0.0)), 1e-3)
    try:
        hull = ConvexHull(points_xy)
        if hull.volume <= 1e-12 * scale ** 2:
            raise QhullError("flat")
    except (QhullError, ValueError):
        return _degenerate_hull(points_xy, scale)
    return polygon_from_ccw_vertices(points_xy[hull.vertices])


def _degenerate_hull(points_xy, scale) -> SupportPolygon:
    """Hull of collinear or coincident points: a segment or a point, as half-planes."""
    centre = points_xy.mean(axis=0)
    spread = points_xy - centre
    _, _, vt = np.linalg.svd(spread, full_matrices=True)
    along = vt[0]
    across = np.array([-along[1], along[0]])
    t = spread @ along
    normals = np.array([along, -along, across, -across])
    offsets = np.array([t.max(), -t.min(), 0.0, 0.0]) + normals @ centre
    return polygon_from_halfplanes(normals, offsets, scale)
