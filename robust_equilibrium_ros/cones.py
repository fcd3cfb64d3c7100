"""Linearized friction cones (paper Section II-C) and their robust shift (Section V-B)."""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from . import kernel
from .contacts import ContactSet

INNER = "inner"
OUTER = "outer"
#: pp only: refine inner and outer pyramids until they bracket the true cones (issue 9)
CERTIFIED = "certified"


def generator_angles(generators: int) -> np.ndarray:
    """phi_j = pi/4 + 2 pi j / m, j = 0..m-1 (the authors' reference convention; the
    phase pi/4 is the C set-up's GENERATOR_PHASE, read from the kernel)."""
    return kernel.GENERATOR_PHASE + 2 * np.pi * np.arange(generators) / generators


@lru_cache(maxsize=64)
def _angle_cosines(generators: int) -> tuple[np.ndarray, np.ndarray]:
    """(cos phi_j, sin phi_j), shaped (1, m, 1) to broadcast over points and axes."""
    phi = generator_angles(generators)
    cosines, sines = np.cos(phi)[None, :, None], np.sin(phi)[None, :, None]
    cosines.setflags(write=False)
    sines.setflags(write=False)
    return cosines, sines


def generator_count(generators) -> int:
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
    generators = generator_count(generators)
    if linearization not in (INNER, OUTER):
        raise ValueError(f"linearization: expected 'inner' or 'outer', got {linearization!r}")
    mu = stance.friction
    if linearization == OUTER:
        mu = outer_friction(mu, generators)
    # n, t1, t2 are orthonormal (ContactSet), so |n + mu (cos t1 + sin t2)| is exactly
    # sqrt(1 + mu^2): no norm to compute
    cosines, sines = _angle_cosines(generators)
    tangential = cosines * stance.tangents[:, None, :] + sines * stance.bitangents[:, None, :]
    directions = stance.normals[:, None, :] + mu[:, None, None] * tangential
    directions /= np.sqrt(1.0 + mu * mu)[:, None, None]
    return directions


def outer_friction(friction, generators: int):
    """mu / cos(pi / m): the coefficient whose m-sided pyramid circumscribes the true
    cone of coefficient mu (its faces are tangent to it)."""
    return friction / np.cos(np.pi / generators)


def force_error_bound(value) -> float:
    """emax [N] as a float >= 0, or ValueError naming ``emax``."""
    if type(value) is float and 0.0 <= value < float("inf"):
        return value                      # the common case, without inspection
    try:
        if np.iscomplexobj(value):
            raise TypeError("complex")
        emax = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"emax: expected a number of newtons, got {value!r}") from None
    if not np.isfinite(emax) or emax < 0:
        raise ValueError(f"emax: must be finite and >= 0 N, got {value}")
    return emax


def robust_force_offsets(stance: ContactSet, emax: float) -> np.ndarray:
    """The shift l_i = emax (sqrt(2) + mu_i) / mu_i n_i of the cone apexes (Section V-B).

    A force f_i is robust to every tracking error |R_i e_i| <= emax (componentwise in the
    contact frame) iff f_i - l_i lies in the (4-sided) linearized cone.

    Args:
        emax: the force-tracking error bound [N], >= 0.
    Returns:
        (k, 3) offsets l_i [N].
    """
    scale = force_error_bound(emax) * (np.sqrt(2.0) + stance.friction) / stance.friction
    return scale[:, None] * stance.normals
