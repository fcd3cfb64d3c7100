"""The convex hull of planar points as a region: QF's polygon (eq. 10)."""
from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from .halfplanes import polygon_from_halfplanes
from .polygon import SupportPolygon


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
    return SupportPolygon.from_ccw_vertices(points_xy[hull.vertices])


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
