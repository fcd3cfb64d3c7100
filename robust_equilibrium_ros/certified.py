"""Certified answers for the true (circular) Coulomb cones: ``linearization="certified"``.

Every method answers for a friction pyramid. The m-sided pyramid inscribed in the true
cone (coefficient mu, Section II-C) lies inside it, and the one circumscribed about it
(mu / cos(pi/m), faces tangent to the cone) contains it. The support region is monotone in
the cones, and the robust shift l_i of Section V is derived for the true cone, so for
every stance and every emax

    Y_inner(m) <= Y_true <= Y_outer(m).

Both polygons are traced exactly (tracing.py). If their Hausdorff distance H is at most
the tolerance, the inner polygon is a certified answer:

- an accepted CoM (in Y_inner) is in equilibrium for the true cones;
- a rejected CoM that is in equilibrium lies within H of the true boundary: were it
  deeper than H inside Y_true (so inside Y_outer), the point H beyond it, away from
  Y_inner, would be in Y_outer farther than H from Y_inner;
- the inner polygon's support function lies in [h_true - H, h_true].

Refinement: the pyramid's error shrinks like 1/m^2 (1/cos(pi/m) - 1 ~ pi^2 / 2m^2), so
after a round with gap H > tolerance the next m is m sqrt(H / tolerance) (at least 2m),
capped at MAX_GENERATORS per cone. At the cap, or when a finer round fails numerically
(tracing.py refuses vertices beyond 10 km), the model answers from the last bracket and
says so (``tolerance_met`` False, the bound it did reach); it never claims the tolerance.

Unbounded regions: the inner and outer recession cones differ by the pyramid's angle, so
their Hausdorff distance is infinite; it is measured inside a square of half-side REACH
around the contacts, and the certificate holds there (CoMs beyond it are no posture of a
legged robot). Empty: when the outer polygon is empty, or when its half-diameter is at
most the tolerance (then every CoM that the true cones allow is within the tolerance of
the true boundary).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .cones import INNER, OUTER, outer_friction
from .errors import EquilibriumError
from .contacts import ContactSet
from .halfplanes import clip_square
from .polygon import SupportPolygon
from .tracing import SupportSystem, trace_system

#: Generators per cone at most; the pyramid is then within 1/cos(pi/1024) - 1 = 4.7e-6 of
#: the true cone (5 um per metre of lever).
MAX_GENERATORS = 1024
#: Half-side [m] of the square around the contacts in which an unbounded region is
#: certified.
REACH = 10.0


@dataclass(frozen=True)
class CertifiedRegion:
    """The result of :func:`certify`.

    Attributes:
        polygon: the answer: the inner polygon, or empty (see the module docstring).
        outer: the outer polygon of the last round.
        generators: generators per cone of the last round.
        bound: the Hausdorff distance [m] between inner and outer polygons reached (the
            guaranteed bound when ``tolerance_met``); inf when the inner one is empty.
        tolerance_met: bound <= tolerance (or a certified empty answer).
        rounds: refinement rounds (each traces two polygons).
        pivots: simplex pivots over all traces.
    """

    polygon: SupportPolygon
    outer: SupportPolygon
    generators: int
    bound: float
    tolerance_met: bool
    rounds: int
    pivots: int


def certify(stance: ContactSet, emax: float, tolerance: float, generators: int = 8,
            max_generators: int = MAX_GENERATORS, systems=None,
            centre=None) -> CertifiedRegion:
    """Refine inner and outer pyramids until their polygons are within ``tolerance``.

    Args:
        stance: the contacts (per-point friction allowed).
        emax: force-tracking error bound [N] (Section V), >= 0.
        tolerance: the bound [m] to reach, > 0.
        generators: generators per cone of the first round (>= 3).
        max_generators: the cap on generators per cone.
        systems: optional ``systems(m, linearization) -> SupportSystem`` for another
            planar projection of the same cones (``"inner"`` or ``"outer"`` pyramids of
            m generators), e.g. a dynamic region (dynamic.py); default the stance's
            static support region.
        centre: (2,) the centre of the REACH square of unbounded regions (default the
            contacts' mean xy).
    Raises:
        ValueError for a tolerance that is not a positive number of metres.
        EquilibriumError when tracing fails numerically.
    """
    tolerance = _positive_metres(tolerance)
    centre = stance.points[:, :2].mean(axis=0) if centre is None else np.asarray(centre)
    if systems is None:
        def systems(m: int, linearization: str) -> SupportSystem:
            friction = stance.friction if linearization == INNER else \
                outer_friction(stance.friction, m)
            return SupportSystem.of_stance(stance, m, emax, friction)
    m, rounds, pivots = int(generators), 0, 0
    last = None
    while True:
        rounds += 1
        try:
            inner, outer, cost = _bracket(systems, m)
        except EquilibriumError:
            if last is None:
                raise
            if m > 2 * last[2]:              # a smaller step may still trace
                m = max(2 * last[2], int(np.sqrt(m * last[2])))
                continue
            # finer pyramids fail numerically (vertices too far out): the last bracket
            # stands, and says that it did not reach the tolerance
            inner, outer, m, bound = last
            return CertifiedRegion(inner, outer, m, bound, False, rounds - 1, pivots)
        pivots += cost
        if outer.empty:
            return CertifiedRegion(outer, outer, m, 0.0, True, rounds, pivots)
        bound = _gap(inner, outer, centre)
        if bound <= tolerance:
            return CertifiedRegion(inner, outer, m, bound, True, rounds, pivots)
        if inner.empty and outer.bounded and _half_diameter(outer) <= tolerance:
            return CertifiedRegion(SupportPolygon.empty_region(), outer, m, bound, True,
                                   rounds, pivots)
        if m >= max_generators:
            return CertifiedRegion(inner, outer, m, bound, False, rounds, pivots)
        last = (inner, outer, m, bound)
        m = _next_generators(m, bound, tolerance, max_generators)


def _positive_metres(tolerance) -> float:
    try:
        value = float(tolerance)
    except (TypeError, ValueError):
        raise ValueError(f"tolerance: expected metres, got {tolerance!r}") from None
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"tolerance: must be a finite number of metres > 0, got {tolerance}")
    return value


def _bracket(systems, m: int):
    """(inner, outer, pivots): the two polygons with m-sided pyramids."""
    polygons, pivots = [], 0
    for linearization in (INNER, OUTER):
        traced = trace_system(systems(m, linearization))
        polygons.append(traced.polygon)
        pivots += traced.pivots
    return polygons[0], polygons[1], pivots


def _next_generators(m: int, bound: float, tolerance: float, cap: int) -> int:
    """The error falls like 1/m^2: aim at the tolerance with 10 % to spare."""
    target = 2 * m if not np.isfinite(bound) else int(np.ceil(1.1 * m * np.sqrt(bound / tolerance)))
    return int(min(cap, max(2 * m, target)))


def _gap(inner: SupportPolygon, outer: SupportPolygon, centre: np.ndarray) -> float:
    """Hausdorff distance [m] of inner <= outer (within the REACH square when unbounded):
    the farthest vertex of outer from inner (distance to a convex set is convex, so its
    maximum over a polygon is at a vertex)."""
    if inner.empty:
        return np.inf
    vertices = outer.vertices if outer.bounded else _clipped_vertices(outer, centre)
    if vertices.shape[0] == 0:
        return np.inf if outer.bounded else _gap_without_vertices(inner, outer, centre)
    return float(np.maximum(-inner.signed_distance(vertices), 0.0).max())


def _clipped_vertices(region: SupportPolygon, centre: np.ndarray) -> np.ndarray:
    """Vertices of region intersected with the REACH square around ``centre``."""
    if region.normals.shape[0] == 0:           # the whole plane
        corners = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
        return centre + REACH * corners
    offsets = region.offsets - region.normals @ centre
    square = clip_square(region.normals, offsets, REACH, tolerance=1e-12)
    return square + centre


def _gap_without_vertices(inner, outer, centre) -> float:
    """outer has no vertex within the square: compare the regions on its corners."""
    corners = centre + REACH * np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    inside_outer = outer.signed_distance(corners) >= 0.0
    if not inside_outer.any():
        return 0.0                              # outer misses the square altogether
    return float(np.maximum(-inner.signed_distance(corners[inside_outer]), 0.0).max())


def _half_diameter(region: SupportPolygon) -> float:
    vertices = region.vertices
    if vertices.shape[0] <= 1:
        return 0.0
    spread = vertices[:, None, :] - vertices[None, :, :]
    return 0.5 * float(np.hypot(spread[..., 0], spread[..., 1]).max())
