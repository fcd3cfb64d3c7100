"""Friction-cone linearization (README "Use: the library", paper II-C) and robust offsets (V-B).

Generator j of point i is normalize(n + mu (cos phi_j t1 + sin phi_j t2)), phi_j = pi/4 +
2 pi j / m, t2 = n x t1: inner pyramids have their generators on the true cone, outer
pyramids contain it. l_i = emax (sqrt(2) + mu_i) / mu_i n_i makes a 4-sided pyramid robust
to every force error with |R_i e_i| <= emax componentwise.
"""
import itertools

import numpy as np
import pytest

from robust_equilibrium_ros import ContactSet
from robust_equilibrium_ros.cones import cone_generators, robust_force_offsets

from stances import reference_generators


def random_stance(rng, k=6, friction=None):
    normals = rng.standard_normal((k, 3))
    tangents = rng.standard_normal((k, 3))
    mu = rng.uniform(0.1, 1.5, k) if friction is None else friction
    return ContactSet(rng.standard_normal((k, 3)), normals, friction=mu, tangents=tangents)


def frames(s):
    return s.normals, s.tangents, np.cross(s.normals, s.tangents)


@pytest.mark.parametrize("m", [3, 4, 5, 8, 16])
def test_inner_generators_follow_the_contract_convention(m):
    rng = np.random.default_rng(m)
    s = random_stance(rng)
    V = cone_generators(s, m)
    assert V.shape == (s.size, m, 3)
    np.testing.assert_allclose(np.linalg.norm(V, axis=2), 1.0, atol=1e-12)
    # same as an independent implementation of the formula
    np.testing.assert_allclose(V, reference_generators(s.normals, s.tangents, s.friction, m),
                               atol=1e-12)
    n, t1, t2 = frames(s)
    normal = np.einsum("kmj,kj->km", V, n)
    c1 = np.einsum("kmj,kj->km", V, t1)
    c2 = np.einsum("kmj,kj->km", V, t2)
    # on the surface of the true cone: |tangential| = mu * normal component
    np.testing.assert_allclose(np.hypot(c1, c2), s.friction[:, None] * normal, atol=1e-12)
    assert np.all(normal > 0)
    # angle in the (t1, t2) plane is pi/4 + 2 pi j / m
    phi = np.pi / 4 + 2 * np.pi * np.arange(m) / m
    angle = np.arctan2(c2, c1)
    np.testing.assert_allclose(np.angle(np.exp(1j * (angle - phi[None]))), 0.0, atol=1e-12)


def test_first_generator_of_a_flat_contact_is_at_45_degrees():
    s = ContactSet([[0, 0, 0]], [[0, 0, 1]], friction=0.5, tangents=[[1, 0, 0]])
    v = cone_generators(s, 4)[0]
    expected = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * 0.5 / np.sqrt(2)
    expected = np.column_stack([expected, np.ones(4)])
    np.testing.assert_allclose(v, expected / np.linalg.norm(expected, axis=1)[:, None],
                               atol=1e-12)


@pytest.mark.parametrize("m", [3, 4, 6, 8])
def test_outer_pyramid_contains_the_true_cone_and_touches_it(m):
    rng = np.random.default_rng(10 + m)
    s = random_stance(rng)
    V = cone_generators(s, m, "outer")
    np.testing.assert_allclose(np.linalg.norm(V, axis=2), 1.0, atol=1e-12)
    n, t1, t2 = frames(s)
    theta = np.linspace(0, 2 * np.pi, 721)
    for i in range(s.size):
        # faces of the pyramid spanned by consecutive generators, oriented inward
        faces = np.cross(V[i], np.roll(V[i], -1, axis=0))
        faces *= np.sign(faces @ n[i])[:, None]
        assert np.all(faces @ n[i] > 0)
        # every direction on the true cone satisfies face . x >= 0
        cone = (n[i][None] + s.friction[i] * (np.cos(theta)[:, None] * t1[i]
                                              + np.sin(theta)[:, None] * t2[i]))
        values = cone @ faces.T / np.linalg.norm(faces, axis=1)
        assert values.min() >= -1e-12
        # circumscribed: each face is tangent to the true cone (min over the cone is 0)
        np.testing.assert_allclose(values.min(axis=0), 0.0, atol=1e-4)


@pytest.mark.parametrize("m", [3, 4, 8])
def test_inner_pyramid_lies_inside_the_true_cone(m):
    rng = np.random.default_rng(20 + m)
    s = random_stance(rng)
    V = cone_generators(s, m)
    n, t1, t2 = frames(s)
    weights = rng.exponential(size=(s.size, 500, m))
    forces = np.einsum("kpm,kmj->kpj", weights, V)
    normal = np.einsum("kpj,kj->kp", forces, n)
    tangential = np.hypot(np.einsum("kpj,kj->kp", forces, t1), np.einsum("kpj,kj->kp", forces, t2))
    assert np.all(tangential <= s.friction[:, None] * normal + 1e-12)


def test_bad_generator_counts_raise():
    s = random_stance(np.random.default_rng(0))
    for m in (0, 2, 2.5, -4):
        with pytest.raises(ValueError, match="generators"):
            cone_generators(s, m)
    with pytest.raises(ValueError, match="linearization"):
        cone_generators(s, 4, "middle")


def test_robust_offsets_formula():
    rng = np.random.default_rng(5)
    s = random_stance(rng)
    for emax in (0.0, 1.0, 12.5):
        l = robust_force_offsets(s, emax)
        expected = np.array([emax * (np.sqrt(2) + mu) / mu * n
                             for mu, n in zip(s.friction, s.normals)])
        np.testing.assert_allclose(l, expected, atol=1e-12)
    np.testing.assert_array_equal(robust_force_offsets(s, 0.0), 0.0)
    for bad in (-1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="emax"):
            robust_force_offsets(s, bad)


def _in_pyramid(force, V, tol=1e-9):
    """Is force a non-negative combination of the 4 generators (face test)?"""
    faces = np.cross(V, np.roll(V, -1, axis=0))
    faces *= np.sign(faces @ V.sum(axis=0))[:, None]
    faces /= np.linalg.norm(faces, axis=1, keepdims=True)
    return bool(np.all(faces @ force >= -tol))


def test_robust_offset_is_exactly_the_worst_case_error_box_for_four_generators():
    """Section V-B: f - l in the 4-sided cone  <=>  f + e in the cone for every e with
    |R e| <= emax (R = [t1 t2 n]^T). The box is the hull of its 8 corners."""
    rng = np.random.default_rng(7)
    for _ in range(30):
        s = random_stance(rng, k=1)
        V = cone_generators(s, 4)[0]
        n, t1, t2 = (a[0] for a in frames(s))
        emax = rng.uniform(0.5, 20)
        l = robust_force_offsets(s, emax)[0]
        R_T = np.column_stack([t1, t2, n])
        corners = np.array(list(itertools.product([-1, 1], repeat=3))) * emax @ R_T.T
        for _ in range(20):
            inside = l + V.T @ rng.exponential(size=4)
            assert all(_in_pyramid(inside + e, V) for e in corners)
        # a force whose shifted version sits just outside the cone is not robust
        for _ in range(20):
            j = rng.integers(4)                            # face spanned by v_j, v_j+1
            on_face = V[j] * rng.exponential() + V[(j + 1) % 4] * rng.exponential()
            face = np.cross(V[j], V[(j + 1) % 4])
            face *= np.sign(face @ V.sum(axis=0)) / np.linalg.norm(face)   # inward unit
            outside = l + on_face - 1e-3 * emax * face
            assert not all(_in_pyramid(outside + e, V) for e in corners)
