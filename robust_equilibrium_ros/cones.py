"""Linearized friction cones (paper Section II-C) and their robust shift (Section V-B)."""
from __future__ import annotations

import numpy as np

from .contacts import ContactSet

INNER = "inner"
OUTER = "outer"
#: pp only: refine inner and outer pyramids until they bracket the true cones (issue 9)
CERTIFIED = "certified"


def generator_angles(generators: int) -> np.ndarray:
    """phi_j = pi/4 + 2 pi j / m, j = 0..m-1 (the authors' reference convention)."""
    return np.pi / 4 + 2 * np.pi * np.arange(generators) / generators


def _generator_count(generators) -> int:
    """An integer >= 3, or ValueError naming ``generators`` (NaN, inf, strings, 2.5...)."""
    try:
        count = int(generators)
        valid = count == generators and count >= 3
    except (TypeError, ValueError, OverflowError):
        valid = False
    if not valid or isinstance(generators, bool):
        raise ValueError(f"generators: need an integer >= 3, got {generators!r}")
    return count


def cone_generators(stance: ContactSet, generators: int = 8,
                    linearization: str = INNER) -> np.ndarray:
    """Unit generators of the linearized friction cones, V_f of Section II-E.

    Generator j of point i is ``normalize(n_i + mu' (cos phi_j t1_i + sin phi_j t2_i))``
    with ``t2 = n x t1``. ``inner`` (default, safe) puts the generators on the true cone,
    mu' = mu; ``outer`` circumscribes it, mu' = mu / cos(pi / m), so that the pyramid's
    faces are tangent to the true cone.

    Args:
        stance: the contacts.
        generators: m >= 3 generators per point.
        linearization: ``"inner"`` or ``"outer"``.
    Returns:
        (k, m, 3) unit force directions, in the world frame.
    """
    generators = _generator_count(generators)
    if linearization not in (INNER, OUTER):
        raise ValueError(f"linearization: expected 'inner' or 'outer', got {linearization!r}")
    mu = stance.friction
    if linearization == OUTER:
        mu = mu / np.cos(np.pi / generators)
    phi = generator_angles(generators)
    tangential = (np.cos(phi)[None, :, None] * stance.tangents[:, None, :]
                  + np.sin(phi)[None, :, None] * stance.bitangents[:, None, :])
    directions = stance.normals[:, None, :] + mu[:, None, None] * tangential
    return directions / np.linalg.norm(directions, axis=2, keepdims=True)


def robust_force_offsets(stance: ContactSet, force_error_bound: float) -> np.ndarray:
    """The shift l_i = emax (sqrt(2) + mu_i) / mu_i n_i of the cone apexes (Section V-B).

    A force f_i is robust to every tracking error |R_i e_i| <= emax (componentwise in the
    contact frame) iff f_i - l_i lies in the (4-sided) linearized cone.

    Args:
        force_error_bound: emax [N], >= 0.
    Returns:
        (k, 3) offsets l_i [N].
    """
    try:
        if np.iscomplexobj(force_error_bound):
            raise TypeError("complex")
        emax = float(force_error_bound)
    except (TypeError, ValueError):
        raise ValueError(f"emax: expected a number of newtons, got {force_error_bound!r}") from None
    if not np.isfinite(emax) or emax < 0:
        raise ValueError(f"emax: must be finite and >= 0 N, got {force_error_bound}")
    scale = emax * (np.sqrt(2.0) + stance.friction) / stance.friction
    return scale[:, None] * stance.normals
