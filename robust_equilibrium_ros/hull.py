"""The convex hull of planar points as a region: QF's polygon (eq. 10).

A stance has a few tens of points at most; Andrew's monotone chain on them, in plain
Python, takes ~10 us where scipy's Qhull call costs ~35 us (half of a qf build, measured:
benchmarks/README.md), so the hull is computed here and tested against scipy's.
"""
from __future__ import annotations

import numpy as np

from .polygon import SupportPolygon


def polygon_from_points(points_xy) -> SupportPolygon:
    """Convex hull of planar points [m] (eq. 10), as a region; collinear or coincident
    points give a segment or a point."""
    points_xy = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    return SupportPolygon.from_chain(convex_hull(points_xy))


def convex_hull(points_xy: np.ndarray) -> np.ndarray:
    """(h, 2) hull vertices, counter-clockwise, without collinear points (Andrew's
    monotone chain: sort by x then y, build the lower and the upper chain)."""
    order = np.lexsort((points_xy[:, 1], points_xy[:, 0]))
    ordered = points_xy[order].tolist()
    if len(ordered) <= 2:
        return np.array(ordered).reshape(-1, 2)
    lower = _chain(ordered)
    upper = _chain(ordered[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _chain(points: list) -> list:
    """One monotone half of the hull: keep only strict left turns."""
    chain: list = []
    for x, y in points:
        while len(chain) >= 2:
            (ax, ay), (bx, by) = chain[-2], chain[-1]
            if (bx - ax) * (y - ay) - (by - ay) * (x - ax) > 0.0:
                break
            chain.pop()
        chain.append((x, y))
    return chain
