"""IPR's inner approximation (Section III-B): the bounded intersection of half-planes
given in angle order (the chord lines of an IPR model)."""
from __future__ import annotations

import numpy as np

from .lines import line_intersection
from .polygon import signed_area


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
        x, y, det = line_intersection(*l1, *l2)
        return None if abs(det) < 1e-15 else (x, y)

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
    if signed_area(vertices) <= 0.0:
        return None
    return vertices
