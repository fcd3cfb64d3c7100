"""Small 3-vector helpers for the per-stance set-up (a leaf module).

numpy's ``np.cross`` costs ~10 us per call on a handful of rows (axis handling); a new
stance calls it several times, so the set-up spells the components out.
"""
from __future__ import annotations

import numpy as np


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b along the last axis (shapes broadcast), the same values as np.cross."""
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    # the components' own products and differences, written in place (np.stack costs
    # ~9 us on a handful of rows)
    shape = a.shape if a.shape == b.shape or b.ndim == 1 else np.broadcast_shapes(a.shape,
                                                                                  b.shape)
    out = np.empty(shape, dtype=np.result_type(a, b))
    np.subtract(ay * bz, az * by, out=out[..., 0])
    np.subtract(az * bx, ax * bz, out=out[..., 1])
    np.subtract(ax * by, ay * bx, out=out[..., 2])
    return out
