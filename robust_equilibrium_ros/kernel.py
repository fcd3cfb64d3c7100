"""The one way into the C kernel (the ``_kernel`` extension; its files by job are listed
in ``_kernel.h``): boundary tracing, distances, a stance's set-up, IPR's LP (9) and
bookkeeping, the force-margin LP, the contact forces' QP (``ForceQP``: its solve and its
re-check, from the contact frames) and the pyramids' faces.

Every C entry point the package uses has its wrapper here, and no other package module
imports ``_kernel``. The C functions check every shape, dtype and value again, but this is
where inputs are documented, converted and refused with a ``ValueError`` that names the
argument. Two kinds of wrapper:

- the plain ones (``trace``, ``signed_distance``, ``dual_simplex``, ``clip_outer``, ...)
  take any array-like, convert it to the one layout C reads and allocate their outputs;
- the ``*_into`` ones (and ``MarginKernel``, ``stance_polygon``, ``trace_chain``) are
  for the hot paths that already hold C-contiguous arrays of the right dtype and their
  own output buffers: no copy, no conversion; the C call refuses anything else with a
  ``ValueError`` naming it.

The enums, codes, limits and shared tolerances below are read from the C module (it
exports them at import), so no number is mirrored by hand. A numerical failure of the
tracer is a status here, and an ``EquilibriumError`` for the caller (tracing.py): never
a guessed polygon.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from . import _kernel

# --------------------------------------------------------------------------- constants
#: [m] vertices closer than this are one (polygon.py; _tolerances.h)
MIN_EDGE_LENGTH: float = _kernel.MIN_EDGE_LENGTH
#: [rad] a vertex whose edges turn by less is a point on one straight edge (polygon.py,
#: the tracer's chain)
MIN_TURN: float = _kernel.MIN_TURN
#: [m] contact coordinates beyond this are refused (contacts.py)
MAX_COORDINATE: float = _kernel.MAX_COORDINATE
#: a normal shorter than this is zero; a given tangent with less than this left off its
#: normal is parallel to it; the default tangent rule switches from n x e_y to n x e_x
#: below this |n x e_y| (contacts.py)
MIN_NORMAL_NORM: float = _kernel.MIN_NORMAL_NORM
MIN_TANGENT_NORM: float = _kernel.MIN_TANGENT_NORM
TANGENT_RULE_SWITCH: float = _kernel.TANGENT_RULE_SWITCH
#: quasi-flat: n_z >= 1 / sqrt(1 + mu^2) - this (contacts.ContactSet.is_quasi_flat)
QUASI_FLAT_SLACK: float = _kernel.QUASI_FLAT_SLACK
#: emax beyond this many weights is refused (wrench.py)
MAX_EMAX_PER_WEIGHT: float = _kernel.MAX_EMAX_PER_WEIGHT
#: [m] the moments' origin is the contact points' mean rounded to a multiple of this
#: (a power of two: wrench.moment_origin)
ORIGIN_GRID: float = _kernel.ORIGIN_GRID
#: [m] a traced vertex farther out means trouble (tracing.py)
MAX_VERTEX_DISTANCE: float = _kernel.MAX_VERTEX_DISTANCE
#: a trace gives up after this many pivots per column (plus 1000) (tracing.py)
PIVOTS_PER_COLUMN: int = _kernel.PIVOTS_PER_COLUMN
#: [rad] the first friction-cone generator's angle: phi_j = GENERATOR_PHASE + 2 pi j / m
#: (cones.generator_angles, _stance.c)
GENERATOR_PHASE: float = _kernel.GENERATOR_PHASE
#: stance_polygon's bound on the generators per cone (more goes the general way)
STANCE_MAX_GENERATORS: int = _kernel.STANCE_MAX_GENERATORS
#: the region codes of SupportPolygon.distance_tables() (what signed distances and the
#: node's result writer read): the rows and pieces, no point (-inf), every point (+inf)
REGION_POLYGON: int = _kernel.REGION_POLYGON
REGION_EMPTY: int = _kernel.REGION_EMPTY
REGION_WHOLE_PLANE: int = _kernel.REGION_WHOLE_PLANE


# --------------------------------------------------------------------------- enums
class TraceStatus(enum.IntEnum):
    """How a trace ended (``trace`` in _kernel.c)."""

    CLOSED = _kernel.TRACE_CLOSED              # bounded: the vertices are its whole boundary
    OPEN = _kernel.TRACE_OPEN                  # the boundary chain ends in a ray
    RAY_AT_START = _kernel.TRACE_RAY_AT_START  # unbounded in the start direction: only a ray
    EMPTY = _kernel.TRACE_EMPTY                # no beta >= 0 solves M beta = b
    PIVOT_LIMIT = _kernel.TRACE_PIVOT_LIMIT    # more pivots than allowed
    SINGULAR = _kernel.TRACE_SINGULAR          # a (near-)singular basis
    LOST_FEASIBILITY = _kernel.TRACE_LOST_FEASIBILITY  # a basic value went negative

    @property
    def failed(self) -> bool:
        return self.value < 0


class SimplexStatus(enum.IntEnum):
    """How ``dual_simplex`` ended."""

    OPTIMAL = _kernel.SIMPLEX_OPTIMAL
    INFEASIBLE = _kernel.SIMPLEX_INFEASIBLE    # no dual step exists: G z <= r has no solution
    GAVE_UP = _kernel.SIMPLEX_GAVE_UP          # near-singular pivot or pivot limit: ask HiGHS


class ClipCase(enum.IntEnum):
    """What ``clip_outer`` did to Y_out."""

    ALONG = _kernel.CLIP_ALONG                 # the line runs along edges: their kind improves
    TOUCH = _kernel.CLIP_TOUCH                 # the line touches a vertex: a zero-length edge
    ALL_OUTSIDE = _kernel.CLIP_ALL_OUTSIDE     # every vertex outside (rounding noise): one point
    CUT = _kernel.CLIP_CUT                     # the usual case: a run of vertices replaced by two


class EdgeKind(enum.IntEnum):
    """The half-plane a Y_out edge lies on (methods/approximations.py); a smaller value is
    better known."""

    REAL = _kernel.EDGE_REAL         # a tight LP bound: Y touches that edge
    TOUCHED = _kernel.EDGE_TOUCHED   # a virtual bound far out where Y is unbounded: Y crosses it
    BOX = _kernel.EDGE_BOX           # the initial far box, not yet replaced by an LP bound


class MarginStatus(enum.IntEnum):
    """How ``MarginKernel`` ended for one wrench or CoM."""

    OPTIMAL = _kernel.MARGIN_OPTIMAL
    UNBOUNDED_BELOW = _kernel.MARGIN_UNBOUNDED_BELOW   # the dual is unbounded: e* = -inf
    GAVE_UP = _kernel.MARGIN_GAVE_UP                   # pivot limit or a singular basis: HiGHS
    NOT_FINITE = _kernel.MARGIN_NOT_FINITE             # a CoM with NaN or inf: NaN, skipped


class StanceCode(enum.IntEnum):
    """What ``stance_polygon`` answered."""

    POLYGON = _kernel.STANCE_POLYGON   # the polygon's tables are in the buffer
    EMPTY = _kernel.STANCE_EMPTY       # no CoM allows equilibrium
    CHAIN = _kernel.STANCE_CHAIN       # a chain without area (segment, point)
    TRACE = _kernel.STANCE_TRACE       # unbounded or numerical trouble: trace M, L, b in Python
    NOT_FLAT = _kernel.STANCE_NOT_FLAT  # qf refuses the stance


class StanceMode(enum.IntEnum):
    """What ``stance_polygon`` builds."""

    PP_INNER = _kernel.STANCE_PP_INNER   # pp, inner pyramids
    PP_OUTER = _kernel.STANCE_PP_OUTER   # pp, outer pyramids (mu / cos(pi / m))
    QF = _kernel.STANCE_QF               # qf: the hull of the contact points' xy


# the members by value: a dict lookup on the hot paths (an Enum call costs ~10 times more)
_TRACE_STATUS = {int(member): member for member in TraceStatus}
_SIMPLEX_STATUS = {int(member): member for member in SimplexStatus}
_CLIP_CASE = {int(member): member for member in ClipCase}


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
        M: (p, n) equality rows, 1 <= p <= 6 and 1 <= n <= 100000 (finite).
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


def trace_chain(M: np.ndarray, L: np.ndarray, b: np.ndarray,
                max_pivots: int) -> tuple[TraceStatus, np.ndarray]:
    """:func:`trace` from the direction (1, 0) on the caller's own arrays, for the hot
    loops (dynamic.py traces one system per acceleration): no conversion, no copy.

    Args:
        M (p, n), L (2, n), b (p,): C-contiguous float64 (anything else is refused with a
            ValueError naming it), as in :func:`trace`.
        max_pivots: 1..10^7.
    Returns:
        (status, vertices (v, 2)): a read-only view of the chain (empty unless CLOSED or
        OPEN).
    """
    status, vertices, _, _, _ = _kernel.trace(M, L, b, 1.0, 0.0, max_pivots)
    return _TRACE_STATUS[status], np.frombuffer(vertices).reshape(-1, 2)


def pair_margins(V, robust, origin, mass: float, weight: float, xy, keys, max_pivots: int,
                 free_fall: float, max_vertex: float, min_edge: float, warm: bool = True,
                 library: np.ndarray | None = None):
    """Exact signed margins [m] of (CoM, acceleration) pairs, one dynamic region each,
    in one C call (_dynamic.c; dynamic.PairMargins is the caller, its module docstring
    derives the region system).

    Args:
        V: (6, n) the wrench generators; robust: (6,) the robust shift; origin: (3,) the
            moments' origin [m]; mass [kg]; weight [N].
        xy: (N, 2) CoMs [m]; keys: (N, 4) (a_x, a_y, a_z [m/s^2], height [m]).
        max_pivots: per trace; free_fall: |F_z| <= free_fall * weight is free fall;
        max_vertex [m], min_edge [m]: chains the margin is not measured on.
        warm: let a pair's region be the chain of bases of a nearby pair's region (of
            this call, or of earlier calls through ``library``) once LP duality confirms
            it (_pair_chain.c), or that chain repaired by a partial trace where it breaks
            at one vertex; False traces each.
        library: None, or the chain library that the calls share (:func:`pair_library`):
            the chains of bases of the regions earlier calls found, tried first (each one
            still confirmed for the pair at hand, so it changes the cost, not the answer
            beyond the last bits at a vertex with several optimal bases); None: the call's
            own, empty at its start.
    Returns:
        (margins (N,), fallback (N,) bool, (checked, repaired, traced, pivots)): where
        fallback is set, the caller measures the pair on its SupportPolygon (free fall,
        unbounded, degenerate, failed trace); checked, repaired and traced count the
        regions found each way, pivots the traces' simplex pivots (phase 1 included).
    """
    xy, keys = _float64(xy, "xy"), _float64(keys, "keys")
    count = xy.shape[0] if xy.ndim == 2 else 0
    out, fallback = np.empty(count), np.zeros(count, dtype=bool)
    counts = _kernel.pair_margins(_float64(V, "V"), _float64(robust, "robust"),
                                  _float64(origin, "origin"), float(mass), float(weight), xy,
                                  keys, int(max_pivots), float(free_fall), float(max_vertex),
                                  float(min_edge), out, fallback, bool(warm), library)
    return out, fallback, counts


def pair_library() -> np.ndarray:
    """An empty chain library for :func:`pair_margins` (PAIR_LIBRARY_WORDS int64 words that
    only the C call reads and writes; any content is safe: it is checked where it is
    read). One call at a time may use a library (the C loop runs without the GIL on big
    batches): dynamic.PairMargins holds a lock around it."""
    return np.zeros(_kernel.PAIR_LIBRARY_WORDS, dtype=np.int64)


def pair_keys(coms, accelerations, max_acceleration: float, xy: np.ndarray, keys: np.ndarray,
              invalid: np.ndarray, moving: np.ndarray):
    """model.answer's per-point classification of a batch with accelerations and its
    moving points' region keys, in one C pass (_dynamic.c), for the trajectory path.

    Args:
        coms: (n, 3), accelerations: (n, 3); anything that is not C-contiguous float64 of
            those shapes is simply not the case (None).
        max_acceleration: [m/s^2] a larger |a| makes a point invalid.
        xy: (n, 2) float64, receives every CoM's xy; keys: (n, 4) float64, receives the
            moving points' keys (a_x, a_y, a_z, height) in order (dynamic.region_keys'
            rows: height 0.0 without a horizontal acceleration).
        invalid: (n,) bool, receives: a NaN or inf CoM coordinate or acceleration, or an
            |a| beyond max_acceleration (status INVALID_COM); moving: (n,) bool, receives:
            valid with a non-zero acceleration.
    Returns:
        None, or (valid, moving, equal_rows, distinct): how many points are valid and
        moving, whether every valid point's acceleration equals (==) the first valid
        one's, whether no two moving keys are equal (==).
    """
    return _kernel.pair_keys(coms, accelerations, float(max_acceleration), xy, keys, invalid,
                             moving)


#: the doubles per vertex of :func:`dynamic_region`'s tables
REGION_TABLE_WIDTH = 14


def dynamic_region(V: np.ndarray, robust: np.ndarray, origin: np.ndarray, mass: float,
                   weight: float, ax: float, ay: float, az: float, height: float,
                   free_fall: float, max_vertex: float, xy: np.ndarray | None = None,
                   out: np.ndarray | None = None):
    """The dynamic region of one acceleration in one C call (_dynamic_region.c: the system
    of dynamic.DynamicWrench.region_system, its trace from (1, 0), the tables that
    polygon.py's from_chain builds of a closed chain), the same bits as that Python path.

    Args:
        V: (6, n) the wrench generators; robust: (6,) the robust shift; origin: (3,) the
            moments' origin [m] (C-contiguous float64: anything else is refused by name);
            mass [kg], weight [N]; (ax, ay, az) [m/s^2] and height [m]: the region's key;
        free_fall: |F_z| <= free_fall * weight is free fall; max_vertex [m]: a farther
            traced vertex means trouble.
        xy: None, or (N, 2) CoMs [m] (finite) to measure, and out (N,) for their signed
            distances (both C-contiguous float64): written only when the answer is a
            polygon, with the values signed_distance gives on its tables.
    Returns:
        None where the Python path must decide (free fall, unbounded, a failed trace, a
        chain from_chain repairs); (REGION_EMPTY, None, 0); or (REGION_POLYGON, tables,
        e): the bytes of the e vertices (e, 2), normals (e, 2), offsets (e,), pieces
        (e, 6) and rows (e, 3), one after the other.
    """
    return _kernel.dynamic_region(V, robust, origin, float(mass), float(weight), ax, ay, az,
                                  height, float(free_fall), float(max_vertex), xy, out)


def batch_acceleration(coms, accelerations, max_acceleration: float, xy: np.ndarray):
    """Is this (coms, accelerations) batch one acceleration's? One pass in C
    (_dynamic_region.c), for model.check's common case.

    Args:
        coms: (n, 2 or 3), accelerations: (n, 3); anything that is not C-contiguous
            float64 of those shapes with n >= 2 is simply not the case.
        max_acceleration: [m/s^2] a larger |a| is not the case (the general path refuses it).
        xy: (n, 2) float64, receives the CoMs' xy when it is the case.
    Returns:
        None, or (key, ax, ay, az, height): every xy and acceleration finite and every
        acceleration row equal to the first, not zero, and with a horizontal one every
        height finite and equal to the first; key is the bytes of the float64s
        (ax, ay, az, height), height 0.0 without a horizontal acceleration
        (dynamic.region_keys' row).
    """
    return _kernel.batch_acceleration(coms, accelerations, max_acceleration, xy)


def support_system(stance, friction: np.ndarray, generators: int, offsets: np.ndarray,
                   origin: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                np.ndarray]:
    """pp's tracing system of a stance in one C call (tracing.py has the equations).

    Args:
        stance: a ContactSet (validated points and orthonormal contact frames).
        friction: (k,) the pyramids' coefficients mu' (inner: mu, outer: mu / cos(pi/m)).
        generators: m >= 3 per cone.
        offsets: (k, 3) the robust apex shifts l_i [N] (Section V).
        origin: (3,) the moments' reference point [m].
    Returns:
        (M (4, k m), L (2, k m), b (4,), offset (2,)).
    """
    k = stance.points.shape[0]
    M, L = np.empty((4, k * generators)), np.empty((2, k * generators))
    b, offset = np.empty(4), np.empty(2)
    _kernel.support_system(stance.points, stance.normals, stance.tangents,
                           stance.bitangents, _float64(friction, "friction"), int(generators),
                           _float64(offsets, "offsets"), stance.mass * stance.gravity,
                           _float64(origin, "origin"), M, L, b, offset)
    return M, L, b, offset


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


def signed_distance_into(rows: np.ndarray, pieces: np.ndarray, points: np.ndarray,
                         aligned: bool, out: np.ndarray) -> None:
    """:func:`signed_distance` into ``out`` (n,) on the caller's C-contiguous float64
    arrays (no conversion: anything else is refused with a ValueError naming it)."""
    _kernel.signed_distance(rows, pieces, points, aligned, out)


#: contact_set(points, normals, friction, mass, tangents, gravity) -> None or (frames, k,
#: mass, gravity): ContactSet's checks and normalization in one C call (contacts.py),
#: with its messages naming the field. Takes points, normals (k, 3), friction ((k,) or
#: 0-d), tangents ((k, 3) or None) as float64 C-contiguous arrays and friction, mass,
#: gravity as Python floats or ints; None for anything else (the caller converts). frames:
#: the bytes of 13 k float64 = points, unit normals, tangents, bitangents (k, 3) and
#: friction (k,). The C function itself (no Python frame around it: a new stance's set-up
#: costs ~1 us); its docstring has the rest.
contact_set = _kernel.contact_set


#: stance_polygon(points, normals, friction, mass, tangents, gravity, generators, emax,
#: mode) -> None or (code, buffer, k, v, c, pivots): from raw arrays to the exact support
#: polygon in one C call (methods/direct.py reads the answer): ContactSet's checks and
#: messages and its frames (contact_set's), pp's system (eqs. 2-3, robust shifts of
#: Section V) and its trace from (1, 0), or qf's hull.
#:
#: points, normals (k, 3), friction (scalar or (k,)), tangents ((k, 3) or None) are
#: float64 C-contiguous arrays, mass [kg] and gravity [m/s^2] Python floats or ints:
#: anything else makes the call answer None (the Python path converts). generators:
#: 3..STANCE_MAX_GENERATORS per cone; emax [N] >= 0; mode: a StanceMode value. code is a
#: StanceCode value (plain ints, as mode may be: the hot path compares ints); the float64
#: buffer (bytes, exactly as long as the code needs) holds the frames, then the polygon's
#: tables (POLYGON: v rows each), the chain (CHAIN) or pp's system (TRACE) (the C
#: docstring gives the layout); c = v. ValueError naming the field, with ContactSet's
#: messages. The C function itself, no Python frame around it (~0.2 us of a ~10 us build).
stance_polygon = _kernel.stance_polygon

#: stance_model(points, normals, friction, mass, tangents, gravity, generators, emax, mode,
#: linearization, started) -> the model, or stance_polygon's answer: stance_polygon, and
#: where it answers a polygon, build_from_arrays' stance, polygon and model made in C
#: around it (the objects methods/direct.py's Python makes, of the classes it hands to
#: stance_objects(ContactSet, TabledPolygon, PPModel, QFModel, perf_counter) once);
#: linearization: the model's str, started: perf_counter() at the build's start [s].
stance_model = _kernel.stance_model
stance_objects = _kernel.stance_objects
#: stance_model_framed(stance, frames, k, weight, generators, emax, mode, linearization,
#: started): the same for a ContactSet's frames (stance_polygon_framed's arguments after
#: the stance; build_model's way, methods/direct.py's model_of_stance)
stance_model_framed = _kernel.stance_model_framed
#: stance_model_values(values, k, friction, mass, gravity, generators, emax, mode,
#: linearization, started): stance_model with points, normals, tangents (k, 3) read from
#: the first 9 k float64 of one buffer (the node's stance reader's frames bytes), checked
#: with the same messages; None where that buffer is too short or misaligned
stance_model_values = _kernel.stance_model_values

#: stance_polygon_framed(frames, k, weight, generators, emax, mode) -> None or
#: stance_polygon's (code, buffer, k, v, c, pivots), for a stance whose frames are made
#: (build_model's pp or qf of a ContactSet, methods/direct.py): pp's system (eqs. 2-3,
#: robust shifts of Section V) from the frames as they are, the trace from (1, 0) and the
#: polygon's tables (or qf's hull), in one C call; the same bits as kernel.support_system
#: + trace + polygon.py on those arrays. frames: a C-contiguous float64 array or bytes
#: whose first 13 k float64 are points, normals, tangents, bitangents (k, 3) and friction
#: (k,) (a ContactSet's ``_frames``; the call checks finiteness and friction > 0 only);
#: weight: m g [N]; emax [N] in [0, MAX_EMAX_PER_WEIGHT weight]. None: k or k m out of
#: the call's bounds, or frames too short or of another type (the Python path takes it).
stance_polygon_framed = _kernel.stance_polygon_framed


# --------------------------------------------------------------------------- IPR
# IPR's LP (9) (_dual_simplex.c) and its bookkeeping (_ipr_kernel.c), Section III of the
# paper. The numpy twins of these functions are in test/ipr_twins.py;
# test/test_kernel_ipr.py holds them to each other.

def _int64(value, name: str) -> np.ndarray:
    try:
        return np.ascontiguousarray(value, dtype=np.int64)
    except (TypeError, ValueError, OverflowError) as error:
        raise ValueError(f"{name}: not an integer array ({error})") from None


def dual_simplex(G, q, r, row_scale, real_rows: int, basis, inverse, max_pivots: int):
    """maximize q . z s.t. G z <= r (z free) by dual simplex pivots from a dual feasible
    basis: the warm solver of IPR's LP (9) (solvers/dual_simplex4.py writes LP (9) out).

    Args:
        G: (M, n) rows, 1 <= n <= 16; rows real_rows..M-1 are a far box.
        q: (n,) objective; r: (M,) right-hand side; row_scale: (M,) > 0, the slack of row
            j is measured as (r_j - G_j z) / row_scale_j.
        basis: (n,) row indices of a basis whose multipliers G_B^-T q are >= 0;
            inverse: (n, n) G_B^-1. Neither is modified (copies are pivoted).
        max_pivots: give up (GAVE_UP) after this many pivots.
    Returns:
        (status, z (n,), objective q . z, basis, inverse, pivots, on_box): the final basis
        and its inverse; on_box: a box row carries a positive multiplier (the LP without
        the box is unbounded).
    Raises:
        ValueError naming the argument (shape, dtype, NaN or inf, a row index out of
        range, a non-positive row scale).
    """
    G, q, r = _float64(G, "G"), _float64(q, "q"), _float64(r, "r")
    row_scale = _float64(row_scale, "row_scale")
    basis = _int64(basis, "basis").copy()
    inverse = _float64(inverse, "inverse").copy()
    z = np.empty(G.shape[1] if G.ndim == 2 else 0)
    status, objective, pivots, on_box = _kernel.dual_simplex(
        G, q, r, row_scale, int(real_rows), basis, inverse, z, int(max_pivots))
    return SimplexStatus(status), z, objective, basis, inverse, pivots, bool(on_box)


def dual_simplex_into(G: np.ndarray, q: np.ndarray, r: np.ndarray, row_scale: np.ndarray,
                      real_rows: int, basis: np.ndarray, inverse: np.ndarray, z: np.ndarray,
                      max_pivots: int) -> tuple[SimplexStatus, float, int, bool]:
    """:func:`dual_simplex` on the caller's own arrays (solvers/dual_simplex4.py): basis
    (n,) int64 and inverse (n, n) are pivoted in place, z (n,) receives the last basic
    point; all C-contiguous (no conversion: anything else is refused by name).

    Returns:
        (status, objective, pivots, on_box).
    """
    status, objective, pivots, on_box = _kernel.dual_simplex(
        G, q, r, row_scale, real_rows, basis, inverse, z, max_pivots)
    return _SIMPLEX_STATUS[status], objective, pivots, bool(on_box)


def clip_outer(vertices, kinds, normal, offset: float, kind: int, tolerance: float):
    """Y_out intersected with {c : normal . c <= offset} (methods/approximations.py).

    Args:
        vertices: (v, 2) counter-clockwise vertices [m], v >= 1; kinds: (v,) edge kinds
            (0 REAL, 1 TOUCHED, 2 BOX), edge i from vertex i to vertex i + 1.
        normal: (2,) unit; offset [m]; kind: the new edge's kind; tolerance [m]: a vertex
            counts as outside when normal . v - offset > tolerance.
    Returns:
        (vertices (v', 2), kinds (v',), :class:`ClipCase`), new arrays.
    """
    vertices, kinds = _float64(vertices, "vertices"), _int64(kinds, "kinds")
    normal = _float64(normal, "normal").reshape(-1)
    if normal.shape != (2,):
        raise ValueError(f"normal: expected 2 values, got {normal.shape[0]}")
    capacity = (vertices.shape[0] if vertices.ndim else 0) + 2
    out_vertices, out_kinds = np.empty((capacity, 2)), np.empty(capacity, dtype=np.int64)
    count, case = _kernel.clip_outer(vertices, kinds, float(normal[0]), float(normal[1]),
                                     float(offset), int(kind), float(tolerance),
                                     out_vertices, out_kinds)
    return out_vertices[:count], out_kinds[:count], ClipCase(case)


def clip_outer_into(vertices: np.ndarray, kinds: np.ndarray, nx: float, ny: float,
                    offset: float, kind: int, tolerance: float, out_vertices: np.ndarray,
                    out_kinds: np.ndarray) -> tuple[int, ClipCase]:
    """:func:`clip_outer` into the caller's out_vertices (cap, 2) / out_kinds (cap,) int64,
    cap >= v + 2 (no conversion: C-contiguous arrays of the right dtype, else refused by
    name). Returns (the new vertex count, the case)."""
    count, case = _kernel.clip_outer(vertices, kinds, nx, ny, offset, kind, tolerance,
                                     out_vertices, out_kinds)
    return count, _CLIP_CASE[case]


def chord_region(vertices, kinds, snap: float, slack: float):
    """The chord rule of Section III-B on Y_out and its polygon (methods/ipr.py).

    Args:
        vertices: (v, 2) Y_out's counter-clockwise vertices [m]; kinds: (v,) edge kinds.
        snap [m]: vertices this close to their predecessor are made equal first.
        slack [m]: how far a corner may lie beyond another chord's line.
    Returns:
        (normals (e, 2), offsets (e,), corners): the chord half-planes normals . c <=
        offsets (e = 0: the rule does not apply), and their polygon's CCW corners (e, 2)
        from consecutive intersections, or None: fewer than 3 chords, or those
        intersections are not the polygon (then intersect the half-planes in general).
    """
    vertices, kinds = _float64(vertices, "vertices"), _int64(kinds, "kinds")
    v = vertices.shape[0] if vertices.ndim else 0
    normals, offsets, corners = np.empty((v, 2)), np.empty(v), np.empty((v, 2))
    chords, count = _kernel.chord_region(vertices, kinds, float(snap), float(slack),
                                         normals, offsets, corners)
    return normals[:chords], offsets[:chords], corners[:count] if count > 0 else None


def chord_region_into(vertices: np.ndarray, kinds: np.ndarray, snap: float, slack: float,
                      normals: np.ndarray, offsets: np.ndarray,
                      corners: np.ndarray) -> tuple[int, int]:
    """:func:`chord_region` into the caller's normals (v, 2), offsets (v,), corners (v, 2)
    (no conversion). Returns (chords, corner count: 0 below 3 chords, -1 when the
    consecutive intersections are not the polygon)."""
    return _kernel.chord_region(vertices, kinds, snap, slack, normals, offsets, corners)


def beyond_bounds(normals, offsets, points, tolerance: float) -> np.ndarray:
    """(n,) bool: point i has normals[k] . points[i] - offsets[k] > tolerance for some k.

    normals: (k, 2); offsets: (k,) [m]; points: (n, 2) [m]; tolerance [m].
    """
    normals, offsets = _float64(normals, "normals"), _float64(offsets, "offsets")
    points = _float64(points, "points")
    out = np.empty(points.shape[0] if points.ndim else 0, dtype=bool)
    _kernel.beyond_bounds(normals, offsets, points, float(tolerance), out)
    return out


def beyond_bounds_into(normals: np.ndarray, offsets: np.ndarray, points: np.ndarray,
                       tolerance: float, out: np.ndarray) -> int:
    """:func:`beyond_bounds` into the caller's out (n,) bool (no conversion). Returns how
    many points are beyond."""
    return _kernel.beyond_bounds(normals, offsets, points, tolerance, out)


def settle(distance, normals, offsets, points,
           tolerance: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The verdicts of the CoMs that need no LP in the incremental methods (IP, IPR).

    Args:
        distance: (n,) signed distance [m] of each point to Y_in (-inf while Y_in is
            empty, +inf for the whole plane; NaN refused).
        normals (k, 2), offsets (k,) [m]: the tight bounds of Y_out; points (n, 2) [m].
        tolerance [m] >= 0.
    Returns:
        (equilibrium (n,) bool, margin (n,) [m], undecided (n,) bool): distance >=
        -tolerance: in Y_in, equilibrium, margin max(distance, 0); else beyond a tight
        bound by more than tolerance: not in equilibrium, margin min(distance, 0); else
        undecided, margin = distance.
    """
    distance, points = _float64(distance, "distance"), _float64(points, "points")
    normals, offsets = _float64(normals, "normals"), _float64(offsets, "offsets")
    n = distance.shape[0] if distance.ndim else 0
    equilibrium, margin = np.empty(n, dtype=bool), np.empty(n)
    undecided = np.empty(n, dtype=bool)
    _kernel.settle(distance, normals, offsets, points, float(tolerance), equilibrium, margin,
                   undecided)
    return equilibrium, margin, undecided


def settle_into(distance: np.ndarray, normals: np.ndarray, offsets: np.ndarray,
                points: np.ndarray, tolerance: float, equilibrium: np.ndarray,
                margin: np.ndarray, undecided: np.ndarray) -> int:
    """:func:`settle` into the caller's equilibrium (n,) bool, margin (n,), undecided (n,)
    bool (no conversion: C-contiguous arrays, else refused by name). Returns how many are
    undecided."""
    return _kernel.settle(distance, normals, offsets, points, tolerance, equilibrium, margin,
                          undecided)


# --------------------------------------------------------------------------- force margin
class MarginKernel:
    """The force-margin LP of one stance by warm primal simplex pivots on its dual, its
    state (the rows, the current basis, the optimal bases seen with their inverses) owned
    by C (_margin_kernel.c writes the LP out). The batch methods take C-contiguous arrays
    of the right dtype and their own outputs (anything else is refused by name)."""

    def __init__(self, rows, shift, weight: float, origin, capacity: int):
        """rows (M, 6) the unit generators' wrenches g_j (copied), shift (6,) u = A l^1,
        weight W [N], origin (3,) o [m], capacity: optimal bases to remember."""
        self._state = _kernel.margin_state(_float64(rows, "rows"), _float64(shift, "shift"),
                                           float(weight), _float64(origin, "origin"),
                                           int(capacity))
        self.has_basis = False

    def start_from(self, basis) -> None:
        """Start from a first solve's optimal basis (5,) ([u; rows[basis]] invertible)."""
        _kernel.margin_state_basis(self._state, np.ascontiguousarray(basis, dtype=np.int64))
        self.has_basis = True

    def wrenches(self, wrenches, margins, status, max_pivots: int) -> tuple[int, int, int]:
        """e* [N] of each wrench (n, 6) [N, N m] into margins (n,) (-inf: no emax balances
        it; NaN: gave up), a MarginStatus into status (n,) int64: (pivots, gave up, 0)."""
        return _kernel.margin_state_wrenches(self._state, wrenches, margins, status, max_pivots)

    def static_coms(self, coms, margins, status, max_pivots: int) -> tuple[int, int, int]:
        """:meth:`wrenches` of static CoMs (n, c >= 2) [m] (x, y first; one with a NaN or
        inf gets NaN and NOT_FINITE): (pivots, gave up, skipped)."""
        return _kernel.margin_state_coms(self._state, coms, margins, status, max_pivots)


# ------------------------------------------------------------ contact forces (_force_qp.c)
class ForceQPStatus(enum.IntEnum):
    """How ``ForceQP.solve`` ended."""
    OPTIMAL = _kernel.FORCE_QP_OPTIMAL
    INFEASIBLE = _kernel.FORCE_QP_INFEASIBLE   # a violated face no step reaches: no forces
    GAVE_UP = _kernel.FORCE_QP_GAVE_UP         # step limit or a non-finite value: elsewhere


def face_normals(generators) -> np.ndarray:
    """The inward unit face normals (k, m, 3) of each linearized cone from its (k, m, 3)
    unit generators counter-clockwise about the normal: g_ij x g_i,j+1 / |g_ij x g_i,j+1|
    (one C loop, _force_check.c; forces.face_normals says why they point inward);
    ValueError naming ``generators`` (shape, m < 3, NaN, inf, two parallel in a row)."""
    generators = _float64(generators, "generators")
    if generators.ndim != 3 or generators.shape[2] != 3 or generators.shape[1] < 3 \
            or generators.shape[0] < 1:
        raise ValueError(f"generators: expected shape (k, m, 3) with m >= 3, got "
                         f"{generators.shape}")
    faces = np.empty(generators.shape)
    _kernel.force_faces(generators.reshape(-1, 3), generators.shape[1], faces.reshape(-1, 3))
    return faces


class ForceQP:
    """The minimum-norm contact forces of one stance in C (_force_qp.c: Goldfarb and
    Idnani's dual active-set method on the face form of force_qp.ContactForceQP's QP:
    min sum_i |f_i|^2 s.t. sum_i f_i = w_F, sum_i a_i x f_i = w_M, n_ij . (f_i - l_i)
    >= 0), warm-started from the previous optimum's active faces. The problem is a
    C-owned object (_force_problem.c) set up in one call from the arms and faces or from
    a stance's contact frames (:meth:`from_frames`); a solve hands in only the wrench (or
    a static CoM), the apexes and the scale."""

    #: steps (adds and drops of rows) before the C solver gives up on one CoM
    MAX_ITERATIONS = 100_000

    def __init__(self, arms, faces):
        """arms: (k, 3) p_i - o [m]; faces: (k, m, 3) inward unit face normals, m >= 3."""
        arms, faces = _float64(arms, "arms"), _float64(faces, "faces")
        if arms.ndim != 2 or arms.shape[1] != 3 or \
                not 1 <= arms.shape[0] <= _kernel.FORCE_QP_MAX_POINTS:
            raise ValueError(f"arms: expected shape (k, 3), 1 <= k <= "
                             f"{_kernel.FORCE_QP_MAX_POINTS}, got {arms.shape}")
        k = arms.shape[0]
        if faces.ndim != 3 or faces.shape[0] != k or faces.shape[2] != 3 or faces.shape[1] < 3:
            raise ValueError(f"faces: expected shape ({k}, m, 3) with m >= 3, got "
                             f"{faces.shape}")
        self._set_up(_kernel.force_problem(arms, faces.reshape(-1, 3)), k, faces.shape[1])

    @classmethod
    def from_frames(cls, stance, friction, generators: int) -> ForceQP:
        """The problem of a stance in one C call: the moment origin o (wrench.moment_origin,
        the same float operations), the arms p_i - o and the inward unit faces of its
        m-sided pyramids with coefficients ``friction`` (k,) mu' > 0 (those of
        cones.cone_generators' generators, to rounding: :func:`face_normals`)."""
        friction = _float64(friction, "friction").reshape(-1)
        solver = object.__new__(cls)
        solver._set_up(_kernel.force_problem_frames(
            stance.points, stance.normals, stance.tangents, stance.bitangents, friction,
            int(generators)), stance.points.shape[0], int(generators))
        return solver

    def _set_up(self, problem, k: int, m: int) -> None:
        self._problem, self._arrays, self.iterations = problem, None, 0
        self.points, self.faces_per_point = k, m

    def _copies(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self._arrays is None:
            origin, arms, faces, k, m = _kernel.force_problem_arrays(self._problem)
            self._arrays = (np.frombuffer(origin).copy(), np.frombuffer(arms).reshape(k, 3),
                            np.frombuffer(faces).reshape(k, m, 3))
        return self._arrays

    origin = property(lambda self: self._copies()[0], doc="o (3,) [m] (from_frames; else 0)")
    arms = property(lambda self: self._copies()[1], doc="(k, 3) p_i - o [m], read-only")
    faces = property(lambda self: self._copies()[2], doc="(k, m, 3) inward unit faces")

    @property
    def active_faces(self) -> np.ndarray:
        """The face rows (i m + j) active at the last optimum: the next call's start."""
        return np.array(_kernel.force_problem_warm(self._problem, None), dtype=np.int64)

    def forget(self) -> None:
        """Start the next solve cold (from the equalities alone)."""
        _kernel.force_problem_warm(self._problem, ())

    def solve(self, wrench, offsets, scale: float) -> tuple[ForceQPStatus, np.ndarray]:
        """:meth:`solve_checked` without the check."""
        return self.solve_checked(wrench, offsets, scale)[:2]

    def solve_checked(self, wrench, offsets, scale: float):
        """The minimum-norm forces for the wrench (6,) (sum f [N], moment about o [N m]),
        apexes l_i (k, 3) [N] and scale W > 0 [N] (the unit of the solver's tolerances):
        (status, forces (k, 3) [N], their :meth:`check`), meaningful when OPTIMAL (the
        active faces are then kept for the next call); ValueError naming the argument."""
        wrench = _float64(wrench, "wrench")
        offsets = _float64(offsets, "offsets")
        if wrench.shape != (6,):
            raise ValueError(f"wrench: expected shape (6,), got {wrench.shape}")
        if offsets.shape != (self.points, 3):
            raise ValueError(f"offsets: expected shape ({self.points}, 3), got "
                             f"{offsets.shape}")
        forces = np.empty((self.points, 3))
        status, iterations, *check = _kernel.force_problem_solve(
            self._problem, wrench, offsets, float(scale), forces, self.MAX_ITERATIONS)
        self.iterations += iterations
        return ForceQPStatus(status), forces, check

    def solve_static(self, com_x: float, com_y: float, offsets: np.ndarray, scale: float):
        """:meth:`solve_checked` of a static CoM [m] (from_frames): the wrench (0, 0, W,
        W (c_y - o_y), -W (c_x - o_x), 0), W = scale, made in C; offsets C-contiguous."""
        forces = np.empty((self.points, 3))
        status, iterations, *check = _kernel.force_problem_static(
            self._problem, com_x, com_y, offsets, scale, forces, self.MAX_ITERATIONS)
        self.iterations += iterations
        return status, forces, check

    def check(self, wrench, offsets, forces) -> tuple[float, float, float]:
        """How well forces (k, 3) [N] satisfy the problem, from them and its data alone:
        (|sum f - w_F|_inf [N], |sum a_i x f_i - w_M|_inf [N m], min n_ij . (f_i - l_i)
        [N]); a NaN in the forces gives NaN (a failed check), bad input a ValueError."""
        return _kernel.force_check(self.arms, self.faces.reshape(-1, 3),
                                   _float64(wrench, "wrench"), _float64(offsets, "offsets"),
                                   _float64(forces, "forces"))
