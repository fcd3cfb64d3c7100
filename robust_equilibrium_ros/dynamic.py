"""Dynamic equilibrium: CoM accelerations, zero angular-momentum rate (the paper's future
work, Section VII), as the same affine planar projection that pp traces (tracing.py).

Newton-Euler with zero angular-momentum rate generalizes eqs. (2)-(3): with
F = m (a - g) [N] the contact forces f = V_f beta (beta >= 0, Section II-E) must give

    V_w beta = (F, (c - o) x F) - A l                                      (N-E)

(moments about the stance's reference point o, wrench.py; -A l the robust shift of
Section V-C, r_l below). Write c' = c - o and r = (F, w_0) + r_l.

Dynamic region (CoM xy at height z for a fixed acceleration). (c' x F) is affine in
(c'_x, c'_y): (c' x F) = w_0(z) + J c'_xy with w_0 = (-c'_z F_y, c'_z F_x, 0) and
J = [[0, F_z], [-F_z, 0], [F_y, -F_x]]. For F_z != 0 the two rows with J invertible
(moments x and y) give c'_xy from beta, and the z-moment row becomes a constraint:

    c'_y = (V_3 beta - r_3) / F_z,    c'_x = -(V_4 beta - r_4) / F_z,
    (V_5 + (F_y V_4 + F_x V_3) / F_z) beta = r_5 + (F_y r_4 + F_x r_3) / F_z.

With beta = s beta', s = |F_z| (forces per unit vertical load, O(1) rows):

    M = [V_0; V_1; V_2; V_5 + (F_y V_4 + F_x V_3) / F_z],
    b = [r_0, r_1, r_2, r_5 + (F_y r_4 + F_x r_3) / F_z] / s,
    L = (s / F_z) [-V_4; V_3],   offset = o_xy + (r_4, -r_3) / F_z,

the static system of tracing.py when F = (0, 0, m|g|). F_z = 0 (a_z = -|g|: free fall)
leaves c only in the z-moment row, F_y c'_x - F_x c'_y = V_5 beta - r_5: the region is
the strip {lower <= n . c <= upper} (n = (F_y, -F_x) / |F_xy|) whose bounds are two LPs
over the other five rows, or, with F = 0, the whole plane or nothing.

Acceleration polygon (feasible (a_x, a_y) at a fixed CoM c and vertical acceleration a_z).
With F_z = m (a_z + |g|) fixed and u = (F_x, F_y) = m (a_x, a_y), (N-E) reads
V_w beta = w_0 + K u + r_l, w_0 = (0, 0, F_z, c'_y F_z, -c'_x F_z, 0),
K = [e_x e_y; c' x e_x  c' x e_y]: the force rows 0, 1 give u = V_01 beta - r_01 and

    M_i = V_i - K_i0 V_0 - K_i1 V_1,   b_i = (r_i - K_i0 r_0 - K_i1 r_1) / W  (i = 2..5),
    L = |g| V_01,   offset = -r_01 / m                                   [m/s^2]

with beta = W beta', W = m|g|. Both are traced exactly by ``trace_system``.

Maximum acceleration along a direction d: with a = alpha d, F = W e_z + alpha m d, so
(N-E) is linear in (beta, alpha):

    maximize alpha  s.t.  V_w beta' - alpha (d, c' x d) / |g| = r_static(c) / W,
                          beta' >= 0, alpha >= 0,

one LP (HiGHS); -1 when a = 0 is already infeasible, inf when unbounded.
"""
from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .contacts import as_float_array
from .errors import EquilibriumError
from .kernel import (REGION_EMPTY, REGION_POLYGON, REGION_TABLE_WIDTH, dynamic_region,
                     pair_library, pair_margins, signed_distance_into)
from .polygon import MIN_EDGE_LENGTH, SupportPolygon
from .solvers import LinearProgram, LPStatus, feasible, solve_lp
from .tracing import MAX_VERTEX_DISTANCE, PIVOTS_PER_COLUMN, SupportSystem, trace_system
from .wrench import WrenchModel, wrench_of_forces

#: |F_z| at most this many weights counts as F_z = 0 (free fall): the region is then a
#: strip (module docstring). A tracer on F_z ~ 1e-12 W would put vertices 1e12 m out.
FREE_FALL_TOLERANCE = 1e-9
#: Dynamic regions kept per model, one per distinct (acceleration, height).
REGION_CACHE_SIZE = 1024
#: [m/s^2] accelerations beyond this are refused (1e3 g: no legged robot; the rows of the
#: projection lose their digits far beyond it).
MAX_ACCELERATION = 1e4


def accelerations_array(accelerations, count: int) -> np.ndarray:
    """(n, 3) finite float accelerations [m/s^2] for ``count`` CoMs, or ValueError
    naming ``accelerations`` (NaN, inf, wrong shape, beyond MAX_ACCELERATION)."""
    array = as_float_array(accelerations, "accelerations", copy=False)
    if array.ndim == 1 and array.shape == (3,) and count == 1:
        array = array[None, :]
    if array.ndim != 2 or array.shape[1] != 3 or array.shape[0] != count:
        raise ValueError(f"accelerations: expected shape ({count}, 3), one per CoM, got "
                         f"{array.shape}")
    if array.size and np.abs(array).max() > MAX_ACCELERATION:
        raise ValueError(f"accelerations: more than {MAX_ACCELERATION:g} m/s^2")
    return np.ascontiguousarray(array)


def acceleration_vector(acceleration, name: str = "acceleration") -> np.ndarray:
    """One (3,) finite acceleration [m/s^2], or ValueError naming ``name``."""
    array = as_float_array(acceleration, name, copy=False).reshape(-1)
    if array.shape != (3,):
        raise ValueError(f"{name}: expected 3 values (ax, ay, az) [m/s^2], got {array.shape}")
    if np.abs(array).max() > MAX_ACCELERATION:
        raise ValueError(f"{name}: more than {MAX_ACCELERATION:g} m/s^2")
    return array.astype(float)


def finite_scalar(value, name: str) -> float:
    """A finite float, or ValueError naming ``name``."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a number, got {value!r}") from None
    if not np.isfinite(number):
        raise ValueError(f"{name}: must be finite, got {value!r}")
    return number


def com_vector(com) -> np.ndarray:
    """One (3,) finite CoM position [m], or ValueError naming ``com``."""
    array = as_float_array(com, "com", copy=False).reshape(-1)
    if array.shape != (3,):
        raise ValueError(f"com: expected 3 values (x, y, z) [m], got {array.shape}")
    return array.astype(float)


def region_keys(coms: np.ndarray, accelerations: np.ndarray) -> np.ndarray:
    """(n, 4) rows (a_x, a_y, a_z, z) that identify each pair's dynamic region: the height
    z matters only with a horizontal acceleration (w_0 = (-c'_z F_y, c'_z F_x, 0)), so it
    is 0 without one. ValueError naming ``coms`` when a needed height is missing."""
    keys = np.empty((accelerations.shape[0], 4))
    keys[:, :3] = accelerations
    horizontal = (accelerations[:, 0] != 0.0) | (accelerations[:, 1] != 0.0)
    if not horizontal.any():
        keys[:, 3] = 0.0
        return keys
    if coms.shape[1] != 3:
        raise ValueError("coms: horizontal accelerations need the CoM height: expected "
                         "shape (n, 3)")
    if horizontal.all():
        keys[:, 3] = coms[:, 2]
    else:
        keys[:, 3] = np.where(horizontal, coms[:, 2], 0.0)
    if not np.isfinite(keys[:, 3]).all():
        raise ValueError("coms: a CoM height is NaN or inf")
    return keys


@dataclass(frozen=True)
class DynamicWrench:
    """What the dynamic systems need of one stance and linearization.

    Attributes:
        V: (6, k m) V_w, moments about ``origin`` [N, N m per N of generator].
        robust: (6,) r_l = -A l, the robust shift of Section V-C [N, N m].
        origin: (3,) o [m]; mass [kg]; gravity |g| [m/s^2].
    """

    V: np.ndarray
    robust: np.ndarray
    origin: np.ndarray
    mass: float
    gravity: float

    @classmethod
    def of(cls, wrench: WrenchModel) -> DynamicWrench:
        arms = wrench.stance.points - wrench.origin
        robust = -wrench_of_forces(arms, wrench.force_offsets)
        # C-contiguous float64: what the C calls of region() and PairMargins read
        return cls(np.ascontiguousarray(wrench.wrench_generators, dtype=float),
                   np.ascontiguousarray(robust, dtype=float),
                   np.ascontiguousarray(wrench.origin, dtype=float),
                   float(wrench.stance.mass), float(wrench.stance.gravity))

    @property
    def weight(self) -> float:
        return self.mass * self.gravity

    @cached_property
    def _alpha_lp(self) -> LinearProgram:
        return _alpha_program(self.V)

    # ------------------------------------------------------------------ CoM region
    def net_force(self, acceleration: np.ndarray) -> np.ndarray:
        """F = m (a - g) [N]."""
        force = self.mass * acceleration
        force[2] += self.weight
        return force

    def region_system(self, acceleration: np.ndarray, height: float) -> SupportSystem | None:
        """The CoMs at ``height`` [m] that balance ``acceleration``: the SupportSystem of
        the module docstring, None when F_z is 0 (free fall: :meth:`free_fall_region`)."""
        F = self.net_force(acceleration)
        if abs(F[2]) <= FREE_FALL_TOLERANCE * self.weight:
            return None
        V, Fz = self.V, F[2]
        arm_z = height - self.origin[2]
        r = self.robust.copy()
        r[:3] += F
        r[3] += -arm_z * F[1]
        r[4] += arm_z * F[0]
        scale = abs(Fz)
        M = np.empty((4, V.shape[1]))
        M[:3] = V[:3]
        M[3] = V[5] + (F[1] * V[4] + F[0] * V[3]) / Fz
        b = np.array([r[0], r[1], r[2], r[5] + (F[1] * r[4] + F[0] * r[3]) / Fz]) / scale
        L = np.empty((2, V.shape[1]))
        sign = scale / Fz
        np.multiply(V[4], -sign, out=L[0])
        np.multiply(V[3], sign, out=L[1])
        offset = self.origin[:2] + np.array([r[4], -r[3]]) / Fz
        return SupportSystem(M, L, b, offset)

    def region(self, acceleration: np.ndarray, height: float) -> SupportPolygon:
        """The exact dynamic region: in one C call where its trace from (1, 0) closes
        (kernel.dynamic_region: the tables ``traced_region`` builds, the same bits),
        else ``traced_region``."""
        return self.region_of(float(acceleration[0]), float(acceleration[1]),
                              float(acceleration[2]), float(height))

    def region_of(self, ax: float, ay: float, az: float, height: float) -> SupportPolygon:
        """:meth:`region` of the acceleration (ax, ay, az) [m/s^2] at ``height`` [m]."""
        answer = dynamic_region(self.V, self.robust, self.origin, self.mass, self.weight,
                                ax, ay, az, height, FREE_FALL_TOLERANCE, MAX_VERTEX_DISTANCE)
        if answer is None:
            return self.traced_region(np.array([ax, ay, az]), height)
        code, tables, count = answer
        if code == REGION_EMPTY:
            return SupportPolygon.empty_region()
        return polygon_of_tables(tables, count)

    def measured_region(self, ax: float, ay: float, az: float, height: float,
                        xy: np.ndarray):
        """The signed distances [m] of CoMs xy (n, 2) (C-contiguous float64, finite) to
        :meth:`region_of`, and that region for RegionCache.store: measured in the C call
        that traces it where it can be (kernel.dynamic_region, then the region is its
        (tables, count)), else on the SupportPolygon of :meth:`traced_region`."""
        out = np.empty(xy.shape[0])
        answer = dynamic_region(self.V, self.robust, self.origin, self.mass, self.weight,
                                ax, ay, az, height, FREE_FALL_TOLERANCE, MAX_VERTEX_DISTANCE,
                                xy, out)
        if answer is None:
            region = self.traced_region(np.array([ax, ay, az]), height)
            return region_margins(region, xy), region
        code, tables, count = answer
        if code == REGION_EMPTY:
            out.fill(-np.inf)
            return out, SupportPolygon.empty_region()
        return out, (tables, count)

    def traced_region(self, acceleration: np.ndarray, height: float) -> SupportPolygon:
        """The exact dynamic region in numpy (:meth:`region`'s twin): the system of
        :meth:`region_system` traced by tracing.trace_system, or the free-fall strip."""
        system = self.region_system(acceleration, height)
        if system is None:
            return self.free_fall_region(acceleration, height)
        return trace_system(system).polygon

    def free_fall_region(self, acceleration: np.ndarray, height: float) -> SupportPolygon:
        """F_z = 0: two LPs over rows 0-4 bound F_y c'_x - F_x c'_y = V_5 beta - r_5
        (module docstring); with F = 0 too, one feasibility LP decides plane or nothing.

            extremize (V_5 beta' - r_5 / W)   s.t.  V_i beta' = r_i / W (i = 0..4),
                                                    beta' >= 0   (beta' = beta / W)
        """
        F = self.net_force(acceleration)
        F[2] = 0.0
        arm_z = height - self.origin[2]
        r = self.robust.copy()
        r[:3] += F
        r[3] += -arm_z * F[1]
        r[4] += arm_z * F[0]
        W = self.weight
        horizontal = float(np.hypot(F[0], F[1]))
        if horizontal <= FREE_FALL_TOLERANCE * W:
            solution = solve_lp(np.zeros(self.V.shape[1]), A_eq=self.V, b_eq=r / W)
            return (SupportPolygon.whole_plane() if feasible(solution, "dynamic: free-fall LP")
                    else SupportPolygon.empty_region())
        bounds = []
        for sense in (1.0, -1.0):            # max then min of V_5 beta'
            solution = solve_lp(-sense * self.V[5], A_eq=self.V[:5], b_eq=r[:5] / W)
            if solution.status == LPStatus.UNBOUNDED:       # (feasible, then)
                bounds.append(sense * np.inf)
                continue
            if not feasible(solution, "dynamic: free-fall LP"):
                return SupportPolygon.empty_region()
            bounds.append(-solution.objective)
        upper_moment, lower_moment = bounds[0], -bounds[1]
        # n . c' = (V_5 beta - r_5) / |F_xy|, n = (F_y, -F_x) / |F_xy|
        normal = np.array([F[1], -F[0]]) / horizontal
        shift = float(normal @ self.origin[:2])
        to_metres = W / horizontal
        lower = (lower_moment - r[5] / W) * to_metres + shift
        upper = (upper_moment - r[5] / W) * to_metres + shift
        return SupportPolygon.from_strip(normal, lower, upper)

    # ------------------------------------------------------------------ accelerations
    def acceleration_system(self, com: np.ndarray, vertical_acceleration: float) -> SupportSystem:
        """The feasible (a_x, a_y) [m/s^2] at ``com`` for a_z (module docstring)."""
        V, W = self.V, self.weight
        arm = com - self.origin
        Fz = self.mass * (vertical_acceleration + self.gravity)
        r = self.robust.copy()
        r[2] += Fz
        r[3] += arm[1] * Fz
        r[4] += -arm[0] * Fz
        # K's columns: (e_x, c' x e_x), (e_y, c' x e_y) on rows 2..5
        Kx = np.array([0.0, 0.0, arm[2], -arm[1]])
        Ky = np.array([0.0, -arm[2], 0.0, arm[0]])
        M = V[2:] - np.outer(Kx, V[0]) - np.outer(Ky, V[1])
        b = (r[2:] - Kx * r[0] - Ky * r[1]) / W
        L = V[:2] * self.gravity
        offset = -r[:2] / self.mass
        return SupportSystem(np.ascontiguousarray(M), np.ascontiguousarray(L), b, offset)

    def acceleration_polygon(self, com: np.ndarray, vertical_acceleration: float) -> SupportPolygon:
        return trace_system(self.acceleration_system(com, vertical_acceleration)).polygon

    def max_acceleration(self, com: np.ndarray, direction: np.ndarray) -> float:
        """The LP of the module docstring; call only where a = 0 is feasible. Returns
        alpha* >= 0, inf when unbounded, -1.0 when no alpha >= 0 is feasible."""
        W = self.weight
        arm = com - self.origin
        static = self.robust.copy()
        static[2] += W
        static[3] += arm[1] * W
        static[4] += -arm[0] * W
        column = np.concatenate([direction, np.cross(arm, direction)]) / self.gravity
        lp = self._alpha_lp
        rows = np.arange(6)
        lp.set_coefficients(rows, self.V.shape[1], -column)
        lp.set_row_bounds(rows, static / W, static / W)
        solution = lp.solve()
        if solution.status == LPStatus.UNBOUNDED:
            return float("inf")
        if solution.status == LPStatus.INFEASIBLE:
            return -1.0
        if solution.status != LPStatus.OPTIMAL:
            raise EquilibriumError(f"max_acceleration: LP failed ({solution.status.value})")
        return max(float(solution.x[-1]), 0.0)


def polygon_of_tables(tables: bytes, count: int) -> SupportPolygon:
    """The SupportPolygon of kernel.dynamic_region's tables (``count`` vertices): views
    of the bytes, no copy."""
    values = np.frombuffer(tables)
    if values.shape[0] != REGION_TABLE_WIDTH * count:
        raise ValueError(f"tables: expected {REGION_TABLE_WIDTH * count} values, got "
                         f"{values.shape[0]}")
    vertices = values[:2 * count].reshape(count, 2)
    normals = values[2 * count:4 * count].reshape(count, 2)
    offsets = values[4 * count:5 * count]
    pieces = values[5 * count:11 * count].reshape(count, 6)
    rows = values[11 * count:].reshape(count, 3)
    return SupportPolygon._closed(normals, offsets, vertices, pieces, rows)


def _alpha_program(V: np.ndarray) -> LinearProgram:
    """The persistent LP of max_acceleration: columns beta' (k m) and alpha, cost -alpha;
    each call writes alpha's column and the right-hand side, and re-solves warm."""
    A = np.hstack([V, np.ones((6, 1))])          # alpha's column is set per call
    cost = np.zeros(A.shape[1])
    cost[-1] = -1.0
    return LinearProgram(cost, A, np.zeros(6), np.zeros(6))


class RegionCache:
    """Dynamic regions by (a_x, a_y, a_z, z) key (:func:`region_keys`; the key's bytes
    tag it), least recently used dropped beyond ``size``. A region is kept as a
    SupportPolygon, or as kernel.dynamic_region's (tables, count) until it is looked up."""

    def __init__(self, size: int = REGION_CACHE_SIZE):
        self._regions: OrderedDict[bytes, SupportPolygon | tuple[bytes, int]] = OrderedDict()
        self._size = size
        self.hits = 0
        self.misses = 0

    def __contains__(self, key: np.ndarray) -> bool:
        return key.tobytes() in self._regions

    def all_new_and_distinct(self, keys: np.ndarray) -> bool:
        """True when the rows of ``keys`` (n, 4) differ from each other (as ``grouped``
        compares them) and none is cached: then each is a region of one pair alone."""
        if keys.shape[0] > 1:
            ordered = keys[np.lexsort(keys.T[::-1])]
            if (ordered[1:] == ordered[:-1]).all(axis=1).any():
                return False
        regions = self._regions
        return not regions or not any(row.tobytes() in regions for row in keys)

    def any_cached(self, keys: np.ndarray) -> bool:
        """True when a row of ``keys`` (n, 4) is cached (as ``all_new_and_distinct``
        looks them up)."""
        regions = self._regions
        return bool(regions) and any(row.tobytes() in regions for row in keys)

    def get(self, key: np.ndarray, build) -> SupportPolygon:
        """The region of ``key``, else ``build(key)`` cached under it."""
        tag = key.tobytes()
        region = self.lookup(tag)
        if region is None:
            self.misses += 1
            region = build(key)
            self.store(tag, region)
        return region

    def lookup(self, tag: bytes) -> SupportPolygon | None:
        """The cached region of ``tag`` (a key's bytes) as a polygon (a hit), or None."""
        region = self._regions.get(tag)
        if region is None:
            return None
        self._regions.move_to_end(tag)
        self.hits += 1
        if type(region) is tuple:           # tables stored by a batch: a polygon now
            region = polygon_of_tables(*region)
            self._regions[tag] = region
        return region

    def store(self, tag: bytes, region) -> None:
        """Cache ``region`` under ``tag``: a SupportPolygon, or kernel.dynamic_region's
        (tables, count), made a polygon when it is first looked up (a batch that
        measured its CoMs on the tables in C needs none)."""
        self._regions[tag] = region
        if len(self._regions) > self._size:
            self._regions.popitem(last=False)


def region_margins(region: SupportPolygon, xy: np.ndarray) -> np.ndarray:
    """``region.signed_distance(xy)`` [m] for xy (n, 2) C-contiguous float64, without
    its conversions (the same C kernel on the same tables)."""
    rows, pieces, aligned, code = region.distance_tables()
    if code == REGION_POLYGON:
        out = np.empty(xy.shape[0])
        signed_distance_into(rows, pieces, xy, aligned, out)
        return out
    return np.full(xy.shape[0], -np.inf if code == REGION_EMPTY else np.inf)


def grouped(keys: np.ndarray):
    """Yield (key, row indices) for each distinct row of ``keys`` (n, 4)."""
    if keys.shape[0] == 1 or (keys == keys[0]).all():    # one acceleration: no sort
        yield keys[0], np.arange(keys.shape[0])
        return
    unique, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    order = np.argsort(inverse, kind="stable")
    ends = np.cumsum(np.bincount(inverse, minlength=unique.shape[0]))
    start = 0
    for index, end in enumerate(ends):
        yield unique[index], order[start:end]
        start = end


class PairMargins:
    """Exact signed margins of (CoM, acceleration) pairs that each have a region of their
    own (a trajectory's points): each region's vertex chain and the margin measured
    straight on it, all pairs in one C call (kernel.pair_margins, _dynamic.c), without
    building SupportPolygons. A stance's regions take few combinatorial shapes and a
    trajectory's consecutive points have close accelerations, so a region is first sought
    as a chain of vertex bases from the chain library (``library``: the last regions of
    this model's calls, kept across them), nearest first, confirmed exactly by LP duality
    for the pair at hand (or walked round, traced only across the vertices where it
    breaks: _pair_chain.c), and traced where that does not pay; each vertex is computed
    from its basis alone, so the margins do not depend on which way found them, except in
    the last bits where a vertex has several optimal bases (and so, in those bits, on
    what the model answered before).

    Only the z-moment row, b and the offset of a pair's region system depend on its
    acceleration, L only through the sign of F_z (module docstring). A pair whose trace is
    not a closed polygon of positive area (unbounded, degenerate, failed, free fall) goes
    through the caller's ``region(key)`` (a SupportPolygon) instead; an empty region is
    -inf.
    """

    def __init__(self, wrench: DynamicWrench):
        self.wrench = wrench
        self._max_pivots = PIVOTS_PER_COLUMN * (wrench.V.shape[1] + 4) + 1000
        self.fallbacks = 0
        #: False: trace every region (the cold path the warm chains are tested against)
        self.warm = True
        #: regions confirmed from a nearby pair's chain of bases / that chain repaired
        #: by a partial trace / traced, and the traces' simplex pivots
        self.checked = 0
        self.repaired = 0
        self.traced = 0
        self.pivots = 0
        self._library = None
        self._library_lock = threading.Lock()

    def __getstate__(self) -> dict:
        # a copy (pickle) starts with an empty library of its own and its own lock
        state = dict(self.__dict__)
        state["_library"], state["_library_lock"] = None, None
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._library_lock = threading.Lock()

    @property
    def library(self) -> np.ndarray:
        """The chain library every call of this model shares (kernel.pair_library), made
        on first use."""
        if self._library is None:
            self._library = pair_library()
        return self._library

    def margins(self, xy: np.ndarray, keys: np.ndarray, region) -> np.ndarray:
        """(n,) signed distances [m] of xy (n, 2) to the regions of keys (n, 4);
        ``region(key)`` gives a SupportPolygon where the chain does not apply."""
        w = self.wrench
        # one call at a time writes the library (the C loop runs without the GIL on big
        # batches); a call that finds it in use goes with its own, empty one: the same
        # verdicts and margins to the last bits that a vertex's bases decide
        shared = self.warm and self._library_lock.acquire(blocking=False)
        try:
            out, fallback, (checked, repaired, traced, pivots) = pair_margins(
                w.V, w.robust, w.origin, w.mass, w.weight, xy, keys, self._max_pivots,
                FREE_FALL_TOLERANCE, MAX_VERTEX_DISTANCE, MIN_EDGE_LENGTH, self.warm,
                self.library if shared else None)
        finally:
            if shared:
                self._library_lock.release()
        self.checked += checked
        self.repaired += repaired
        self.traced += traced
        self.pivots += pivots
        for i in np.flatnonzero(fallback):
            self.fallbacks += 1
            out[i] = region(keys[i]).signed_distance(xy[i:i + 1])[0]
        return out
