"""Validated entry points of the C kernel (``_kernel.c``): boundary tracing and distances.

The C functions check every shape, dtype and value again, but this is where inputs are
converted, documented and refused with a ``ValueError`` that names the argument. A
numerical failure of the tracer is a status here, and an ``EquilibriumError`` for the
caller (tracing.py): never a guessed polygon.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from . import _kernel

#: Rows the tracer accepts (4 for the support region: 3 forces and the vertical moment).
MAX_ROWS = 6
#: Columns the tracer accepts (k contacts x m generators).
MAX_COLUMNS = 100_000


class TraceStatus(enum.IntEnum):
    """How a trace ended (``trace`` in _kernel.c)."""

    CLOSED = 0            # bounded region: the vertices are its whole boundary
    OPEN = 1              # the boundary chain ends in a ray
    RAY_AT_START = 2      # unbounded in the start direction: only a ray is known
    EMPTY = 3             # no beta >= 0 solves M beta = b
    PIVOT_LIMIT = -1      # more pivots than allowed
    SINGULAR = -2         # a (near-)singular basis
    LOST_FEASIBILITY = -3  # a basic value went negative beyond the tolerance

    @property
    def failed(self) -> bool:
        return self.value < 0


@dataclass(frozen=True)
class Trace:
    """One counter-clockwise boundary chain of {L beta : M beta = b, beta >= 0}.

    Attributes:
        status: how the trace ended.
        vertices: (v, 2) the chain's vertices, counter-clockwise from the vertex that
            maximizes the start direction (empty unless CLOSED or OPEN).
        ray: (2,) direction (not normalized) of the ray that ends the chain (OPEN) or
            that makes the start direction unbounded (RAY_AT_START); zeros otherwise.
        pivots: simplex pivots, phase 1 included.
        passes: reduced-cost passes over the columns (pivots plus direction changes).
    """

    status: TraceStatus
    vertices: np.ndarray
    ray: np.ndarray
    pivots: int
    passes: int


def _float_array(value, name: str, shape: tuple) -> np.ndarray:
    try:
        array = np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name}: not a numeric array ({error})") from None
    if array.ndim != len(shape) or any(want is not None and got != want
                                       for got, want in zip(array.shape, shape)):
        raise ValueError(f"{name}: expected shape {shape}, got {array.shape}")
    return array


def trace(M, L, b, direction=(1.0, 0.0), max_pivots: int = 100_000) -> Trace:
    """Trace the boundary of Y = {L beta : M beta = b, beta >= 0} counter-clockwise.

    Args:
        M: (p, n) equality rows, 1 <= p <= 6 (finite).
        L: (2, n) the map from beta to the plane.
        b: (p,) right-hand side.
        direction: (2,) where to start: the chain begins at the point of Y farthest
            along it.
        max_pivots: give up (status PIVOT_LIMIT) after this many simplex pivots.
    Raises:
        ValueError naming the argument for a wrong shape, NaN or inf.
    """
    M = _float_array(M, "M", (None, None))
    p, n = M.shape
    if not (1 <= p <= MAX_ROWS and 1 <= n <= MAX_COLUMNS):
        raise ValueError(f"M: shape {M.shape} outside (1..{MAX_ROWS}, 1..{MAX_COLUMNS})")
    L = _float_array(L, "L", (2, n))
    b = _float_array(b, "b", (p,))
    direction = _float_array(direction, "direction", (2,))
    for name, array in (("M", M), ("L", L), ("b", b), ("direction", direction)):
        if not np.all(np.isfinite(array)):
            raise ValueError(f"{name}: contains NaN or inf")
    if not np.any(direction):
        raise ValueError("direction: must be non-zero")
    if not 1 <= int(max_pivots) <= 10_000_000:
        raise ValueError(f"max_pivots: expected 1..10000000, got {max_pivots}")
    status, vertices, ray, pivots, passes = _kernel.trace(
        M, L, b, float(direction[0]), float(direction[1]), int(max_pivots))
    return Trace(TraceStatus(status), np.frombuffer(vertices).reshape(-1, 2).copy(),
                 np.array(ray), int(pivots), int(passes))


def signed_distance(rows: np.ndarray, pieces: np.ndarray, points: np.ndarray,
                    aligned: bool) -> np.ndarray:
    """Signed distance [m] of each point to a convex region, positive inside.

    Args:
        rows: (e, 3) half-planes (a_x, a_y, -b) with unit a: the region is a . c <= b.
        pieces: (q, 6) boundary pieces (start x, start y, unit x, unit y, t_low, t_high):
            the points start + t unit, t_low <= t <= t_high (t_low may be -inf, t_high
            +inf for rays and lines).
        points: (n, 2) positions [m].
        aligned: piece i lies on row i (q = e) in boundary order; then only the pieces
            around the most violated row are measured (polygon.py says why that is exact).
    Returns:
        (n,) distances: min slack inside, minus the distance to the boundary outside.
    """
    rows = _float_array(rows, "rows", (None, 3))
    pieces = _float_array(pieces, "pieces", (None, 6))
    points = _float_array(points, "points", (None, 2))
    if rows.shape[0] == 0 or pieces.shape[0] == 0:
        raise ValueError("rows, pieces: need at least one of each")
    if aligned and pieces.shape[0] != rows.shape[0]:
        raise ValueError("pieces: aligned needs one piece per row")
    out = np.empty(points.shape[0])
    _kernel.signed_distance(rows, pieces, points, bool(aligned), out)
    return out
