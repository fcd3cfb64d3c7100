"""PP's double description (Section II-E): the GIW cone in face form via pycddlib.

The span form of the force cones maps straight to the span form of the GIW cone,
V_w = A V_f; cdd's double description converts it to the face form H w <= 0 (eq. 6).
With w0 = D_xy c + d (eq. 3, robust d - A l of Section V-C) the support region is
{c : (H D_xy) c <= -H d}, reduced to its non-redundant edges. The paper's projection,
kept as ``build_model(stance, "pp", projection="cdd")`` and as the tests' cross-check of
boundary tracing (tracing.py).
"""
from __future__ import annotations

import numpy as np
import cdd

from ..halfplanes import polygon_from_halfplanes
from ..errors import EquilibriumError
from ..polygon import SupportPolygon
from ..wrench import WrenchModel
from .lp import FeasibilityLP

_PERTURBATIONS = (0.0, 1e-9, 1e-7, 1e-5)
#: cdd row orders tried in turn, unperturbed. Random (fixed seed: deterministic) first:
#: it ran 1.6x faster than cdd's default lexicographic order on 4-contact, 8-generator
#: stances (median 54 vs 88 ms; benchmarks/README.md); the others when it fails.
_ROW_ORDERS = ("RANDOM_ROW", "LEX_MIN", "LEX_MAX", "MAX_INDEX", "MIN_INDEX", "MAX_CUTOFF",
               "MIX_CUTOFF", "MIN_CUTOFF")


def _attempts(wrench_generators: np.ndarray, seed: int):
    """(generators, row order) to try in turn: as given with each row order, then with
    growing random perturbations (default order)."""
    for name in _ROW_ORDERS:
        order = getattr(cdd.RowOrderType, name, None)
        if order is not None:
            yield wrench_generators, order
    rng = np.random.default_rng(seed)
    scale = max(float(np.abs(wrench_generators).max()), 1.0)
    for epsilon in _PERTURBATIONS[1:]:
        yield wrench_generators + epsilon * scale * rng.standard_normal(
            wrench_generators.shape), None


def giw_face_matrix(wrench_generators: np.ndarray, seed: int = 0, accept=None) -> np.ndarray:
    """Face form H (r, 6) of the cone spanned by the columns of V_w: {H w <= 0}.

    cdd in floating point can fail on degenerate input ("numerical inconsistency"); we
    then retry with other row orders and, like the authors' library, with tiny random
    perturbations of the generators, then give up clearly. A retry can also *succeed*
    with an incomplete face list (too few facets: a too large region), so every retry's
    result must pass ``accept(H)`` when it is given.
    """
    last_error = None
    for attempt, (generators, order) in enumerate(_attempts(wrench_generators, seed)):
        try:
            H = _face_matrix(generators, order)
        except (RuntimeError, ValueError) as error:
            last_error = error
            continue
        # cdd in floating point can also *succeed* with facets missing (a too large,
        # unsafe region: test/test_core_regressions.py), first attempt included
        if accept is None or accept(H):
            return H
        last_error = RuntimeError("a retry gave an incomplete face list")
    raise EquilibriumError(f"pp: cdd failed on this stance after perturbation ({last_error})")


def _face_matrix(generators: np.ndarray, row_order=None) -> np.ndarray:
    rays = np.hstack([np.zeros((generators.shape[1], 1)), generators.T])
    matrix = cdd.matrix_from_array(rays, rep_type=cdd.RepType.GENERATOR)
    polyhedron = (cdd.polyhedron_from_matrix(matrix) if row_order is None
                  else cdd.polyhedron_from_matrix(matrix, row_order=row_order))
    inequalities = cdd.copy_inequalities(polyhedron)
    rows = np.array(inequalities.array, dtype=float).reshape(-1, 7)
    if rows.shape[0] and np.any(np.abs(rows[:, 0]) > 1e-6 * max(1.0, np.abs(rows).max())):
        raise RuntimeError("cdd returned a non-homogeneous inequality for a cone")
    faces = -rows[:, 1:]                        # cdd: b + a.w >= 0  ->  -a.w <= 0
    linear = sorted(inequalities.lin_set)
    if linear:
        faces = np.vstack([faces, -faces[linear]])
    faces = faces[np.linalg.norm(faces, axis=1) > 1e-12]
    return faces / np.linalg.norm(faces, axis=1, keepdims=True)


def cdd_support_polygon(wrench: WrenchModel, scale: float) -> SupportPolygon:
    """The exact support polygon of a stance by cdd, every face list verified.

    Args:
        wrench: the stance's GIW matrices (robust d included).
        scale: a length [m] typical of the stance (its extent), for tolerances.
    Raises:
        EquilibriumError when no attempt gives a verified face list.
    """
    tried = []   # polygons of the face lists tried; the returned one's is the last

    def accept(H: np.ndarray) -> bool:
        tried.append(_verified_polygon(wrench, H, scale))
        return tried[-1] is not None

    giw_face_matrix(wrench.wrench_generators, accept=accept)
    return tried[-1]


def _polygon_of(wrench: WrenchModel, H: np.ndarray, scale: float) -> SupportPolygon:
    weight = wrench.weight
    normals = H @ wrench.D_xy / weight
    offsets = -H @ wrench.d / weight
    points = wrench.stance.points[:, :2]
    centre = points.mean(axis=0)
    candidates = 0.5 * (np.vstack([centre, points]) + centre)   # likely inside Y
    return polygon_from_halfplanes(normals, offsets, scale, candidates)


def _verified_polygon(wrench: WrenchModel, H: np.ndarray, scale: float):
    """The polygon of a face list H if H is exact, else None.

    Every H satisfies H V_w <= 0 (so its region holds the true one); if also every
    vertex of its polygon (pulled 1e-6 m inwards) passes the feasibility LP (5), the
    polygon is inside the true region: it is exact. An unbounded polygon must also
    pass (5) 100 scales out along each of its rays."""
    size = max(1.0, float(np.abs(wrench.wrench_generators).max()))
    if np.any(H @ wrench.wrench_generators > 1e-6 * size):
        return None
    polygon = _polygon_of(wrench, H, scale)
    if polygon.empty:
        return polygon
    lp = FeasibilityLP(wrench)
    if not polygon.bounded:
        # an unbounded region (possibly without any vertex: everything balanced) must
        # also hold far out along each of its rays, or faces are missing
        base = (polygon.vertices.mean(axis=0) if polygon.vertices.shape[0]
                else polygon.pieces[:, :2].mean(axis=0) if polygon.pieces.shape[0]
                else wrench.stance.points[:, :2].mean(axis=0))
        far = base + 100.0 * scale * polygon.unbounded_directions
        if not all(lp.feasible(c) for c in far):
            return None
    if polygon.vertices.shape[0] == 0:
        return polygon
    vertices = polygon.vertices
    centre = vertices.mean(axis=0)
    towards = centre - vertices
    length = np.linalg.norm(towards, axis=1, keepdims=True)
    inside = vertices + np.where(length > 1e-6, 1e-6 * towards / np.maximum(length, 1e-300),
                                 0.0)
    return polygon if all(lp.feasible(v) for v in inside) else None
