"""PP: polytope projection (Section II-E), the GIW cone in face form via pycddlib.

The span form of the force cones maps straight to the span form of the GIW cone,
V_w = A V_f; cdd's double description converts it to the face form H w <= 0 (eq. 6).
With w0 = D_xy c + d (eq. 3, robust d - A l of Section V-C) the support region is
{c : (H D_xy) c <= -H d}, reduced to its non-redundant edges.
"""
from __future__ import annotations

import numpy as np
import cdd

from ..polygon import polygon_from_halfplanes
from .base import EquilibriumError, PolygonModel

_PERTURBATIONS = (0.0, 1e-9, 1e-7, 1e-5)


def giw_face_matrix(wrench_generators: np.ndarray, seed: int = 0) -> np.ndarray:
    """Face form H (r, 6) of the cone spanned by the columns of V_w: {H w <= 0}.

    cdd in floating point can fail on degenerate input; like the authors' library we
    retry with tiny random perturbations of the generators, then give up clearly.
    """
    rng = np.random.default_rng(seed)
    scale = max(float(np.abs(wrench_generators).max()), 1.0)
    last_error = None
    for epsilon in _PERTURBATIONS:
        generators = wrench_generators
        if epsilon:
            generators = generators + epsilon * scale * rng.standard_normal(generators.shape)
        try:
            return _face_matrix(generators)
        except (RuntimeError, ValueError) as error:
            last_error = error
    raise EquilibriumError(f"pp: cdd failed on this stance after perturbation ({last_error})")


def _face_matrix(generators: np.ndarray) -> np.ndarray:
    rays = np.hstack([np.zeros((generators.shape[1], 1)), generators.T])
    matrix = cdd.matrix_from_array(rays, rep_type=cdd.RepType.GENERATOR)
    polyhedron = cdd.polyhedron_from_matrix(matrix)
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


class PPModel(PolygonModel):
    """Build once (cdd), then a batch check touches only the polygon's edges."""

    name = "pp"

    def _build(self) -> None:
        H = giw_face_matrix(self.wrench.wrench_generators)
        self.face_matrix = H
        weight = self.wrench.weight
        normals = H @ self.wrench.D_xy / weight
        offsets = -H @ self.wrench.d / weight
        self._polygon = polygon_from_halfplanes(normals, offsets, self._scale)
