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


def _float64(value, name: str) -> np.ndarray:
    """``value`` as a C-contiguous float64 array (no copy when it is one already)."""
    try:
        return np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name}: not a numeric array ({error})") from None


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
        ValueError naming the argument for a wrong shape, NaN or inf, a zero direction
        or max_pivots outside 1..10^7.
    """
    # the C function checks shapes, finiteness and bounds (naming the argument); here
    # the arrays only become C-contiguous float64, the one layout it reads
    M, L, b = _float64(M, "M"), _float64(L, "L"), _float64(b, "b")
    direction = _float64(direction, "direction").reshape(-1)
    if direction.shape != (2,):
        raise ValueError(f"direction: expected 2 values, got {direction.shape[0]}")
    dx, dy = float(direction[0]), float(direction[1])
    status, vertices, ray, pivots, passes = _kernel.trace(M, L, b, dx, dy, int(max_pivots))
    return Trace(TraceStatus(status), np.frombuffer(vertices).reshape(-1, 2).copy(),
                 np.array(ray), int(pivots), int(passes))


def answer_query(query: bytes, poses_offset: int, count: int, big_endian: bool,
                 head: bytes, fields: bytes, region: tuple, tolerance: float,
                 stance: tuple[int, int]) -> tuple[bytes, int]:
    """The serialized result cloud for a serialized CoM query, in one C call.

    Args:
        query: the serialized PoseArray; poses_offset, count, big_endian: where its poses
            are (cdr.locate_poses).
        head: the query's header bytes (copied into the result); fields: the result's
            constant PointField block (cdr.RESULT_FIELDS_BYTES).
        region: SupportPolygon.distance_tables(): (rows, pieces, aligned, region code).
        tolerance: [m] a CoM this close outside still counts as in equilibrium.
        stance: (sec, nanosec) of the stance that answers.
    Returns:
        (result bytes, how many CoMs had a NaN or inf coordinate: status 1).
    """
    rows, pieces, aligned, code = region
    return _kernel.answer_query(query, poses_offset, count, big_endian, head, fields, rows,
                                pieces, aligned, code, tolerance, stance[0] & 0xFFFFFFFF,
                                stance[1] & 0xFFFFFFFF)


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
    rows, pieces = _float64(rows, "rows"), _float64(pieces, "pieces")
    points = _float64(points, "points")
    # the C function checks the shapes (naming the argument), finiteness and lengths
    out = np.empty(points.shape[0] if points.ndim else 0)
    _kernel.signed_distance(rows, pieces, points, bool(aligned), out)
    return out
