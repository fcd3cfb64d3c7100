"""Half-planes to region: {c : a_i . c <= b_i} as a :class:`SupportPolygon`.

For pp's face lists (cdd, eq. 6) and the degenerate hulls of hull.py: normalize the rows,
find an interior point (a candidate, else the Chebyshev centre LP), keep the rows that
support an edge (polarity), clip a far box to get the boundary, and mark the box's parts
as rays where the region is unbounded.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from .errors import EquilibriumError
from .polygon import SupportPolygon, signed_area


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
        return SupportPolygon.empty_region()
    normals, offsets = normalized
    if normals.shape[0] == 0:
        return SupportPolygon.whole_plane()
    scale = max(float(scale), 1e-3)
    centre = _deepest_candidate(normals, offsets, interior_candidates, 1e-6 * scale)
    if centre is None:
        centre = _chebyshev_center(normals, offsets, radius_cap=1e3 * scale)
    point, radius = centre
    if radius > 1e-9 * scale and normals.shape[0] >= 3:
        try:
            keep = _nonredundant_by_polarity(normals, offsets, point)
        except QhullError:
            keep = np.arange(normals.shape[0])
    else:
        keep = np.arange(normals.shape[0])
    if radius < -1e-9 * scale:
        return SupportPolygon.empty_region()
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
    clip_offsets = np.concatenate([offsets, np.full(4, box)])
    polygon = clip_square(clip_normals, clip_offsets, box, tolerance=1e-9 * scale)
    if polygon.shape[0] == 0:
        return SupportPolygon.empty_region()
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
              and signed_area(polygon) > 1e-12 * scale ** 2)
    if proper:
        # one edge line per piece, in boundary order: aligned for signed_distance
        aligned = _rows_of_pieces(normals, offsets, starts, units, t_low, t_high, scale)
        proper = aligned is not None
        if proper:
            normals, offsets, starts, units, t_low, t_high = aligned
    pieces = np.column_stack([starts, units, t_low, t_high])
    return SupportPolygon(normals, offsets, finite, False, bounded, directions, pieces, proper)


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


def clip_square(normals, offsets, box, tolerance) -> np.ndarray:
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
