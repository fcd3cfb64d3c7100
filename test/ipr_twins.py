"""The numpy twins of _ipr_kernel.c (robust_equilibrium_ros/kernel.py's IPR functions).

These are the numpy implementations that methods/incremental.py, methods/ipr.py and
solvers/dual_simplex4.py used before their hot pieces moved to C, kept operation for
operation so that test/test_kernel_ipr.py can hold the C functions to them.
"""
from __future__ import annotations

import numpy as np

from robust_equilibrium_ros.polygon import cyclic_shift

OPTIMAL, INFEASIBLE, GAVE_UP = 0, 1, 2
ALONG, TOUCH, ALL_OUTSIDE, CUT = 0, 1, 2, 3


def dual_simplex(G, q, r, row_scale, real_rows, basis, inverse, max_pivots):
    """Twin of kernel.dual_simplex: (status, z, objective, basis, inverse, pivots, on_box)."""
    basis = np.array(basis, dtype=np.int64)
    multipliers = inverse.T @ q
    tolerance = 1e-9 * max(1.0, float(np.abs(r[:real_rows]).max(initial=0.0)))
    z = np.full(G.shape[1], np.nan)
    pivots = 0
    for _ in range(max_pivots):
        z = inverse @ r[basis]
        slack = (r - G @ z) / row_scale
        entering = int(np.argmin(slack))
        if slack[entering] >= -tolerance:
            on_box = bool(np.any((basis >= real_rows) & (multipliers > 1e-12)))
            return OPTIMAL, z, float(q @ z), basis, inverse, pivots, on_box
        alpha = inverse.T @ G[entering]
        candidates = np.flatnonzero(alpha > 1e-12)
        if candidates.size == 0:
            return INFEASIBLE, z, 0.0, basis, inverse, pivots, False
        ratios = multipliers[candidates] / alpha[candidates]
        leaving = int(candidates[np.argmin(ratios)])
        if abs(alpha[leaving]) < 1e-9 * np.abs(alpha).max():
            return GAVE_UP, z, 0.0, basis, inverse, pivots, False
        step = float(ratios.min())
        multipliers = multipliers - step * alpha
        multipliers[leaving] = step
        column = inverse[:, leaving] / alpha[leaving]
        alpha[leaving] -= 1.0
        inverse = inverse - column[:, None] * alpha[None, :]
        basis[leaving] = entering
        pivots += 1
    return GAVE_UP, z, 0.0, basis, inverse, pivots, False


def clip_outer(vertices, kinds, normal, offset, kind, tolerance):
    """Twin of kernel.clip_outer: (vertices, kinds, case)."""
    kinds = np.array(kinds, dtype=np.int64)
    values = vertices @ normal - offset
    outside = values > tolerance
    if not np.any(outside):
        on_line = np.abs(values) <= tolerance
        along = np.flatnonzero(on_line & cyclic_shift(on_line, 1))
        if along.size:
            kinds[along] = np.minimum(kinds[along], kind)
            return vertices.copy(), kinds, ALONG
        vertex = int(np.argmax(values))
        return (np.insert(vertices, vertex + 1, vertices[vertex], axis=0),
                np.insert(kinds, vertex, kind), TOUCH)
    if np.all(outside):
        best = int(np.argmin(values))
        return vertices[[best, best, best]], np.array([kinds[best], kind, kinds[best - 1]]), \
            ALL_OUTSIDE
    n = vertices.shape[0]
    first = int(np.flatnonzero(outside & ~cyclic_shift(outside, -1))[0])
    last = int(np.flatnonzero(outside & ~cyclic_shift(outside, 1))[0])
    before, after = (first - 1) % n, (last + 1) % n
    v = vertices
    t_entry = values[before] / (values[before] - values[first])
    t_leave = values[last] / (values[last] - values[after])
    entry = v[before] + t_entry * (v[first] - v[before])
    leave = v[last] + t_leave * (v[after] - v[last])
    keep = (after + np.arange((before - after) % n + 1)) % n
    return (np.vstack([v[keep], entry, leave]),
            np.concatenate([kinds[keep[:-1]], [kinds[before], kind, kinds[last]]]), CUT)


def snap_coincident(vertices, tolerance):
    """Vertices closer than ``tolerance`` to their predecessor made exactly equal."""
    step = np.linalg.norm(np.diff(vertices, axis=0), axis=1) > tolerance
    group = np.concatenate([[0], np.cumsum(step)])
    first = np.concatenate([[0], np.flatnonzero(step) + 1])
    snapped = vertices[first[group]]
    if np.linalg.norm(snapped[-1] - snapped[0]) <= tolerance:
        snapped[group == group[-1]] = snapped[0]
    return snapped


def chord_region(vertices, kinds, snap, slack):
    """Twin of kernel.chord_region: (normals, offsets, corners or None)."""
    none = (np.zeros((0, 2)), np.zeros(0), None)
    kinds = np.asarray(kinds)
    if vertices.shape[0] < 5 or np.any(kinds == 2):
        return none
    touched = kinds == 1
    if np.any(touched & cyclic_shift(touched, 1)):
        return none
    vertices = snap_coincident(vertices, snap)
    chord = cyclic_shift(vertices, 2) - vertices
    length = np.linalg.norm(chord, axis=1)
    keep = length > 0.0
    if not np.any(keep):
        return none
    normals = np.column_stack([chord[keep, 1], -chord[keep, 0]]) / length[keep, None]
    offsets = np.einsum("ij,ij->i", normals, vertices[keep])
    if offsets.size < 3:
        return normals, offsets, None
    a1, a2 = normals, cyclic_shift(normals, 1)
    b1, b2 = offsets, cyclic_shift(offsets, 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        det = a1[:, 0] * a2[:, 1] - a1[:, 1] * a2[:, 0]
        x = (b1 * a2[:, 1] - b2 * a1[:, 1]) / det
        y = (a1[:, 0] * b2 - a2[:, 0] * b1) / det
    if np.any(np.abs(det) < 1e-12):
        return normals, offsets, None
    corners = np.column_stack([x, y])
    if not np.all(corners @ normals.T - offsets <= slack):
        return normals, offsets, None
    return normals, offsets, corners


def beyond_bounds(normals, offsets, points, tolerance):
    """Twin of kernel.beyond_bounds."""
    if offsets.size == 0:
        return np.zeros(points.shape[0], dtype=bool)
    return np.any(points @ normals.T - offsets > tolerance, axis=1)


def settle(distance, normals, offsets, points, tolerance):
    """Twin of _kernel.settle: (equilibrium, margin, undecided), as incremental.py's
    numpy decision loop did it (in Y_in, else beyond a tight bound, else undecided)."""
    inside = distance >= -tolerance
    beyond = ~inside & beyond_bounds(normals, offsets, points, tolerance)
    margin = np.where(inside, np.maximum(distance, 0.0), np.minimum(distance, 0.0))
    return inside, margin, ~inside & ~beyond
