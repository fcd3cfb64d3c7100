"""PP's exact support polygon by boundary tracing (C kernel), in microseconds.

With gravity along -z, the CoM's x and y enter eq. (3) only through the two horizontal
moment rows: V_w beta = D_xy c + d with D_xy[3, 1] = W, D_xy[4, 0] = -W (W = m|g|). With
beta' = beta / W (forces per unit weight), the other four rows and the two moment rows
read

    M beta' = b,   M = V_w[[0, 1, 2, 5]],  b = d[[0, 1, 2, 5]] / W   (3 forces, moment z)
    c_x = d_4 / W - V_4 beta',   c_y = V_3 beta' - d_3 / W,

so the support region is Y = c0 + {L beta' : M beta' = b, beta' >= 0} with
L = [-V_4; V_3] and c0 = (d_4, -d_3) / W; d is already robust (d - A l, Section V-C), and
the moment rows are taken about the stance's reference point (wrench.py). Its support
function is the 4-row standard-form LP

    h(a) = a . c0 + max (a_x L_x + a_y L_y) . beta'   s.t.  M beta' = b,  beta' >= 0,

the primal of the paper's 4-variable LP (9). Rotating a through 2 pi, the optimal basis
changes only at the vertices of Y: the kernel (_tracer.c) traces the whole boundary with
one simplex pivot per vertex, plus degenerate ones. Where Y is unbounded the trace ends
in a ray; it is then traced the other way (the mirror image, y -> -y) from the same start
to find the other ray. A region without any bounded direction from the start is searched
for one; if its recession cone holds a line (whole plane, half-plane, strip, line), Y is
{lower <= a . c <= upper} and two support values give it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kernel
from .errors import EquilibriumError
from .kernel import TraceStatus
from .cones import INNER, OUTER, generator_count, outer_friction, robust_force_offsets
from .contacts import ContactSet
from .polygon import SupportPolygon
from .wrench import WrenchModel, check_emax_against_weight, moment_origin

#: Bound on the simplex pivots of one trace: generous (a trace took at most ~0.2 pivots per
#: column, measured on 3..256 generators), finite so that a numerical cycle ends. (The C
#: set-up's bound, read from the kernel, as MAX_VERTEX_DISTANCE.)
PIVOTS_PER_COLUMN = kernel.PIVOTS_PER_COLUMN
#: Start directions [rad] tried in turn when a trace fails numerically: every start traces
#: the same boundary, and a cycle of pivots depends on where the sweep meets a tie.
START_ANGLES = (0.0, 1.9, 3.7, 5.3)
#: Directions tried when looking for one in which an unbounded region is bounded.
MAX_DIRECTION_SEARCH = 32
#: [m] A traced vertex this far from the stance means a pivot too small to tell from a
#: ray (grasp-like stances at ~1000 generators per cone put one at 1.3e5 m where the region
#: is unbounded): such a trace is refused rather than answered.
MAX_VERTEX_DISTANCE = kernel.MAX_VERTEX_DISTANCE
#: Rays closer than this [rad] to a half-turn apart count as a line of the region: a
#: wedge that open is a half-plane to 1e-6 m at 1 m from its apex.
_LINE_TOLERANCE = 1e-6
_MIRROR = np.array([1.0, -1.0])


@dataclass(frozen=True)
class SupportSystem:
    """Y = offset + {L beta : M beta = b, beta >= 0} for one stance (module docstring).

    Attributes:
        M: (p, n) equality rows; L: (2, n); b: (p,); offset: (2,) c0 [m].
    """

    M: np.ndarray
    L: np.ndarray
    b: np.ndarray
    offset: np.ndarray

    @classmethod
    def of(cls, wrench: WrenchModel) -> SupportSystem:
        """From a stance's numpy wrench model of eqs. (2)-(3): the twin of
        :meth:`of_stance` in the tests."""
        V, d = wrench.wrench_generators, wrench.d / wrench.weight
        return cls(np.ascontiguousarray(V[[0, 1, 2, 5]]),
                   np.ascontiguousarray(np.vstack([-V[4], V[3]])),
                   np.ascontiguousarray(d[[0, 1, 2, 5]]), np.array([d[4], -d[3]]))

    @classmethod
    def of_stance(cls, stance: ContactSet, generators: int, emax: float,
                  friction=None) -> SupportSystem:
        """Straight from the stance, in one C call (kernel.support_system; its twin is
        :meth:`of` on the wrench model, test_kernel_trace_distance.py).

        Args:
            friction: (k,) the pyramids' coefficients (default the stance's own: the
                inscribed pyramids; certified.py also passes mu / cos(pi/m)).
        """
        friction = stance.friction if friction is None else friction
        offsets = robust_force_offsets(stance, emax)
        check_emax_against_weight(emax, stance.mass * stance.gravity)
        return cls(*kernel.support_system(stance, friction, generator_count(generators),
                                          offsets, moment_origin(stance.points)))


@dataclass(frozen=True)
class TracedPolygon:
    """The exact region and what tracing it cost (pivots, kernel calls)."""

    polygon: SupportPolygon
    pivots: int
    traces: int


class _Tracer:
    """Runs kernel traces on one system and counts them."""

    def __init__(self, system: SupportSystem):
        self.system = system
        self.max_pivots = PIVOTS_PER_COLUMN * (system.M.shape[1] + system.M.shape[0]) + 1000
        self.pivots = 0
        self.traces = 0

    def run(self, direction: np.ndarray, mirrored: bool = False) -> kernel.Trace:
        system = self.system
        L = system.L * _MIRROR[:, None] if mirrored else system.L
        start = direction * _MIRROR if mirrored else direction
        trace = kernel.trace(system.M, L, system.b, start, self.max_pivots)
        self.pivots += trace.pivots
        self.traces += 1
        if trace.status.failed:
            raise EquilibriumError(f"pp: boundary tracing failed ({trace.status.name.lower()}"
                                   f" after {trace.pivots} pivots)")
        if mirrored:
            return kernel.Trace(trace.status, trace.vertices * _MIRROR, trace.ray * _MIRROR,
                                trace.pivots, trace.passes)
        return trace

    def result(self, polygon: SupportPolygon) -> TracedPolygon:
        return TracedPolygon(polygon, self.pivots, self.traces)


def trace_system(system: SupportSystem) -> TracedPolygon:
    """The exact region offset + {L beta : M beta = b, beta >= 0} (module docstring).

    Raises:
        EquilibriumError when the kernel reports numerical trouble (pivot limit, a
        singular basis, lost feasibility, a vertex beyond MAX_VERTEX_DISTANCE) from every
        START_ANGLES in turn, or the traces disagree."""
    tracer = _Tracer(system)
    for attempt, angle in enumerate(START_ANGLES):
        try:
            return _trace_from(tracer, np.array([np.cos(angle), np.sin(angle)]))
        except EquilibriumError:
            if attempt == len(START_ANGLES) - 1:
                raise
    raise AssertionError("unreachable")


def trace_stance(stance: ContactSet, generators: int, emax: float,
                 linearization: str = INNER) -> TracedPolygon:
    """The exact support region of ``stance`` with its cones linearized by ``generators``
    generators (inner or outer pyramids, Section II-C), robust to ``emax`` [N] (Section
    V): eqs. (2)-(3) traced as in the module docstring.

    pp answers from it; ip and ipr fall back to it for a region of zero area (their inner
    approximation has none to grow). Raises EquilibriumError as :func:`trace_system`."""
    friction = stance.friction
    if linearization == OUTER:
        friction = outer_friction(friction, generators)
    return trace_system(SupportSystem.of_stance(stance, generators, emax, friction))


def _trace_from(tracer: _Tracer, direction: np.ndarray) -> TracedPolygon:
    system = tracer.system
    rays: list[np.ndarray] = []
    for _ in range(MAX_DIRECTION_SEARCH):
        trace = tracer.run(direction)
        _check_reach(trace, system)
        if trace.status == TraceStatus.EMPTY:
            return tracer.result(SupportPolygon.empty_region())
        if trace.status == TraceStatus.CLOSED:
            return tracer.result(SupportPolygon.from_chain(trace.vertices + system.offset))
        if trace.status == TraceStatus.OPEN:
            return tracer.result(_open_region(tracer, direction, trace))
        rays.append(trace.ray / np.hypot(*trace.ray))     # RAY_AT_START
        direction = _direction_away_from(rays)
        if direction is None:
            return tracer.result(_region_with_a_line(tracer, rays))
    raise EquilibriumError(f"pp: no bounded direction found after {MAX_DIRECTION_SEARCH} "
                           "traces of an unbounded region")


def _open_region(tracer: _Tracer, direction: np.ndarray, forward: kernel.Trace):
    """Y unbounded, bounded along ``direction``: the chain counter-clockwise from the
    start to one ray, and (mirrored) clockwise from the start to the other."""
    backward = tracer.run(direction, mirrored=True)
    _check_reach(backward, tracer.system)
    if backward.status != TraceStatus.OPEN:
        raise EquilibriumError(f"pp: boundary traces disagree (forward open, backward "
                               f"{backward.status.name.lower()})")
    chain = np.vstack([backward.vertices[::-1], forward.vertices]) + tracer.system.offset
    return SupportPolygon.from_chain(chain, ray_in=backward.ray, ray_out=forward.ray)


def _check_reach(trace: kernel.Trace, system: SupportSystem) -> None:
    """EquilibriumError when a vertex lies beyond MAX_VERTEX_DISTANCE from the stance."""
    if trace.vertices.shape[0] and np.abs(trace.vertices).max() > MAX_VERTEX_DISTANCE:
        raise EquilibriumError(f"pp: a traced vertex lies {np.abs(trace.vertices).max():.3g} m "
                               f"out (more than {MAX_VERTEX_DISTANCE:g} m): too far to tell an "
                               "edge from a ray in float64; use fewer generators")


def _direction_away_from(rays: list[np.ndarray]) -> np.ndarray | None:
    """A unit direction a with a . u < 0 for every ray u found, or None when the rays
    span a half-turn or more (then no direction has a bounded support value... except
    the normals of a line that the region contains)."""
    start, span = _angular_span(rays)
    if span >= np.pi - _LINE_TOLERANCE:
        return None
    middle = start + 0.5 * span
    return -np.array([np.cos(middle), np.sin(middle)])


def _angular_span(rays: list[np.ndarray]) -> tuple[float, float]:
    """(start angle, width) [rad] of the smallest arc holding every ray direction."""
    angles = np.sort(np.arctan2([u[1] for u in rays], [u[0] for u in rays]))
    gaps = np.diff(np.concatenate([angles, [angles[0] + 2 * np.pi]]))
    widest = int(np.argmax(gaps))
    return float(angles[(widest + 1) % len(angles)]), float(2 * np.pi - gaps[widest])


def _region_with_a_line(tracer: _Tracer, rays: list[np.ndarray]) -> SupportPolygon:
    """Rays spanning a half-turn: the recession cone holds a line (or is the plane).

    Clearly more than a half-turn: the rays lie in no half-plane, so the recession cone,
    a convex cone, is the whole plane, and so is Y. About a half-turn (the rays come from
    reduced costs, accurate to ~1e-9 rad): its two ends are a line l of the cone, so
    Y = Y + l = {lower <= a . c <= upper} with a normal to l, and Y's support values in a
    and -a give the bounds (infinite where Y is unbounded that way).
    """
    start, span = _angular_span(rays)
    if span > np.pi + _LINE_TOLERANCE:
        return SupportPolygon.whole_plane()
    end = start + span
    line = np.array([np.cos(start) - np.cos(end), np.sin(start) - np.sin(end)])
    normal = np.array([-line[1], line[0]]) / np.hypot(*line)
    upper = _support_value(tracer, normal)
    lower = -_support_value(tracer, -normal)
    return SupportPolygon.from_strip(normal, lower, upper)


def _support_value(tracer: _Tracer, direction: np.ndarray) -> float:
    """h(direction) = max direction . c over Y [m], inf when unbounded that way."""
    trace = tracer.run(direction)
    if trace.status == TraceStatus.RAY_AT_START:
        return np.inf
    if trace.status == TraceStatus.EMPTY or trace.vertices.shape[0] == 0:
        raise EquilibriumError("pp: a non-empty region became empty while tracing")
    return float(direction @ (trace.vertices[0] + tracer.system.offset))
