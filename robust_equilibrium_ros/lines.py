"""Where two lines a . c = b of the plane meet: the one helper for every intersection.

Written with plain float arithmetic: the deque sweep of halfplane_sweep.py meets one pair
of lines at a time, where numpy's per-call overhead would dominate.
"""
from __future__ import annotations


def line_intersection(a1x, a1y, b1, a2x, a2y, b2):
    """The point (x, y) [m] on both lines a1 . c = b1 and a2 . c = b2, by Cramer's rule.

    Returns:
        (x, y, det) with det = a1 x a2; the caller decides when |det| is too small (the
        lines nearly parallel) for the point to mean anything.
    """
    det = a1x * a2y - a1y * a2x
    if det == 0.0:
        return float("nan"), float("nan"), det
    return (b1 * a2y - b2 * a1y) / det, (a1x * b2 - a2x * b1) / det, det
