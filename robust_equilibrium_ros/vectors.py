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
    return np.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], axis=-1)


def row_norms(vectors: np.ndarray) -> np.ndarray:
    """Euclidean norm of each row of a (k, 3) array."""
    return np.sqrt(np.einsum("ij,ij->i", vectors, vectors))
