"""ContactSet validation and the rectangular-contact helpers (README, "Use: the library").

Bad input raises ValueError naming the field; good input is normalized (unit normals,
orthonormal right-handed contact frames, friction broadcast per point).
"""
import numpy as np
import pytest

from robust_equilibrium_ros import ContactSet, rectangle_contact_points, rectangle_contacts

from stances import rotation_about

POINTS = np.array([[0.1, 0.05, 0.0], [-0.1, 0.05, 0.0], [-0.1, -0.05, 0.0], [0.1, -0.05, 0.0]])
UP = np.tile([0.0, 0.0, 1.0], (4, 1))


def stance(**overrides):
    args = dict(points=POINTS, normals=UP, friction=0.3, mass=54.0, tangents=None)
    args.update(overrides)
    return ContactSet(**args)


def raises_naming(field):
    return pytest.raises(ValueError, match=rf"\b{field}\b")


# ------------------------------------------------------------------ valid input

def test_valid_stance_is_normalized():
    normals = np.array([[0, 0, 2.0], [0, 0.1, 1.0], [0.2, 0, 1.0], [0, 0, 5.0]])
    s = stance(normals=normals, friction=[0.3, 0.4, 0.5, 0.6], mass=60)
    assert s.size == 4
    np.testing.assert_allclose(np.linalg.norm(s.normals, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(s.normals, normals / np.linalg.norm(normals, axis=1)[:, None])
    np.testing.assert_allclose(s.friction, [0.3, 0.4, 0.5, 0.6])
    assert s.mass == 60.0


def test_scalar_friction_is_broadcast_per_point():
    s = stance(friction=0.7)
    np.testing.assert_array_equal(s.friction, np.full(4, 0.7))


def test_default_tangents_give_orthonormal_right_handed_frames():
    rng = np.random.default_rng(3)
    normals = rng.standard_normal((50, 3))
    normals[0] = [0, 1, 0]          # along e_y: the usual rule n x e_y degenerates
    normals[1] = [0, -1, 0]
    normals[2] = [0, 0, 1]
    normals[3] = [1e-7, 1, 0]
    s = ContactSet(rng.standard_normal((50, 3)), normals)
    n, t1, t2 = s.normals, s.tangents, s.bitangents
    for a, b in ((n, t1), (n, t2), (t1, t2)):
        np.testing.assert_allclose(np.sum(a * b, axis=1), 0.0, atol=1e-9)
    for a in (t1, t2):
        np.testing.assert_allclose(np.linalg.norm(a, axis=1), 1.0, atol=1e-9)
    np.testing.assert_allclose(t2, np.cross(n, t1), atol=1e-12)           # t2 = n x t1


def test_given_tangents_are_used_after_removing_their_normal_part():
    tangents = np.tile([1.0, 0.0, 0.3], (4, 1))  # not orthogonal to e_z
    s = stance(tangents=tangents)
    np.testing.assert_allclose(s.tangents, np.tile([1.0, 0, 0], (4, 1)), atol=1e-12)
    np.testing.assert_allclose(s.bitangents, np.tile([0, 1.0, 0], (4, 1)), atol=1e-12)


def test_single_point_stance_is_valid():
    s = ContactSet([[0, 0, 0]], [[0, 0, 1]])
    assert s.size == 1


def test_quasi_flat_flag():
    # tilt just below / above atan(mu) about the x axis
    mu = 0.3
    below = rotation_about([1, 0, 0], np.arctan(mu) - 1e-3)[:, 2]
    above = rotation_about([1, 0, 0], np.arctan(mu) + 1e-3)[:, 2]
    assert stance(normals=np.tile(below, (4, 1)), friction=mu).is_quasi_flat()
    assert not stance(normals=np.tile(above, (4, 1)), friction=mu).is_quasi_flat()
    mixed = np.vstack([UP[:3], above])
    assert not stance(normals=mixed, friction=mu).is_quasi_flat()


# ---------------------------------------------------------------- invalid input

@pytest.mark.parametrize("field, tangents_given", [("points", False), ("points", True),
                                                   ("normals", False), ("normals", True),
                                                   ("tangents", True)])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_arrays_name_the_field(field, tangents_given, bad):
    arrays = dict(points=POINTS.copy(), normals=UP.copy(),
                  tangents=np.tile([1.0, 0.0, 0.0], (4, 1)) if tangents_given else None)
    arrays[field][2, 1] = bad
    with raises_naming(field):
        stance(**arrays)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
@pytest.mark.parametrize("field", ["friction", "mass", "gravity"])
def test_non_finite_scalars_name_the_field(field, bad):
    with raises_naming(field):
        stance(**{field: bad})


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_friction_in_a_per_point_array_names_friction(bad):
    with raises_naming("friction"):
        stance(friction=[0.3, 0.3, bad, 0.3])


@pytest.mark.parametrize("offset", [1e7, 1e9, -1e12])
def test_points_beyond_a_thousand_kilometres_are_refused_naming_points(offset):
    with raises_naming("points"):
        ContactSet(POINTS + [offset, 0.0, 0.0], UP)
    with raises_naming("points"):
        ContactSet(POINTS + [0.0, 0.0, offset], UP)


@pytest.mark.parametrize("row", [0, 3])
def test_zero_normal_names_normals(row):
    normals = UP.copy()
    normals[row] = 0.0
    with raises_naming("normals"):
        stance(normals=normals)


def test_tiny_normal_names_normals():
    normals = UP.copy()
    normals[1] = [1e-15, 0, 0]
    with raises_naming("normals"):
        stance(normals=normals)


def test_no_contact_points_names_points():
    with raises_naming("points"):
        ContactSet(np.zeros((0, 3)), np.zeros((0, 3)))


@pytest.mark.parametrize("friction", [0.0, -1e-9, -0.3, [0.3, 0.3, 0.0, 0.3],
                                      [0.3, -1e-3, 0.3, 0.3]])
def test_non_positive_friction_names_friction(friction):
    with raises_naming("friction"):
        stance(friction=friction)


@pytest.mark.parametrize("field, bad", [("mass", 0.0), ("mass", -1.0), ("mass", -54.0),
                                        ("gravity", 0.0), ("gravity", -9.81)])
def test_non_positive_mass_or_gravity_names_the_field(field, bad):
    with raises_naming(field):
        stance(**{field: bad})


@pytest.mark.parametrize("points", [POINTS[:, :2], POINTS.reshape(-1), POINTS[None]])
def test_points_of_wrong_shape_name_points(points):
    with raises_naming("points"):
        ContactSet(points, UP)


@pytest.mark.parametrize("normals", [UP[:3], UP[:, :2], np.vstack([UP, UP[:1]])])
def test_normals_not_matching_points_name_normals(normals):
    with raises_naming("normals"):
        stance(normals=normals)


@pytest.mark.parametrize("friction", [[0.3, 0.3, 0.3], [0.3] * 5, [[0.3] * 4]])
def test_friction_not_matching_points_names_friction(friction):
    with raises_naming("friction"):
        stance(friction=friction)


@pytest.mark.parametrize("tangents", [
    np.tile([1.0, 0, 0], (3, 1)),                       # wrong count
    np.tile([1.0, 0], (4, 1)),                          # wrong width
    np.zeros((4, 3)),                                   # zero
    np.tile([0, 0, 2.0], (4, 1)),                       # parallel to the normal
    np.vstack([np.tile([1.0, 0, 0], (3, 1)), [[0, 0, -1.0]]]),   # one row anti-parallel
])
def test_bad_tangents_name_tangents(tangents):
    with raises_naming("tangents"):
        stance(tangents=tangents)


def test_non_numeric_input_names_the_field():
    with raises_naming("points"):
        ContactSet([["a", "b", "c"]], [[0, 0, 1]])
    with raises_naming("friction"):
        ContactSet([[0, 0, 0]], [[0, 0, 1]], friction="high")


@pytest.mark.parametrize("field, bad", [("mass", [54.0, 3.0]), ("gravity", [9.81, 1.0]),
                                        ("mass", None), ("gravity", "heavy"),
                                        ("mass", 54.0 + 1j), ("points", POINTS + 0j),
                                        ("friction", [0.3j] * 4)])
def test_non_scalar_complex_or_non_numeric_stance_values_name_the_field(field, bad):
    """A ValueError naming the field, not a TypeError from deep inside numpy."""
    arrays = dict(points=POINTS, normals=UP)
    arrays[field] = bad
    with raises_naming(field):
        ContactSet(**arrays)


def test_one_element_mass_and_gravity_arrays_are_scalars():
    s = stance(mass=np.array([54.0]), gravity=[9.81])
    assert s.mass == 54.0 and s.gravity == 9.81


# ---------------------------------------------------------- rectangle helpers

def test_rectangle_corners_in_the_contact_plane():
    rotation = rotation_about([1, 2, 0.5], 0.7)
    position = np.array([0.3, -0.2, 0.1])
    half = (0.1, 0.05)
    corners = rectangle_contact_points(position, rotation, half)
    assert corners.shape == (4, 3)
    np.testing.assert_allclose(corners.mean(axis=0), position, atol=1e-12)
    local = (corners - position) @ rotation          # coordinates in the contact frame
    np.testing.assert_allclose(local[:, 2], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.sort(np.abs(local[:, 0])), [0.1] * 4, atol=1e-12)
    np.testing.assert_allclose(np.sort(np.abs(local[:, 1])), [0.05] * 4, atol=1e-12)
    # the four sign combinations, each once
    signs = {tuple(np.sign(row[:2]).astype(int)) for row in local}
    assert signs == {(1, 1), (-1, 1), (-1, -1), (1, -1)}
    # counter-clockwise seen from the normal: positive signed area in the frame's xy
    x, y = local[:, 0], local[:, 1]
    area = 0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    assert area == pytest.approx(4 * 0.1 * 0.05)


def test_rectangle_contacts_share_normal_and_tangent():
    rotation = rotation_about([0, 1, 0], 0.4)
    points, normals, tangents = rectangle_contacts([0, 0, 0.2], rotation, (0.1, 0.05))
    np.testing.assert_allclose(points, rectangle_contact_points([0, 0, 0.2], rotation, (0.1, 0.05)))
    np.testing.assert_allclose(normals, np.tile(rotation[:, 2], (4, 1)))
    np.testing.assert_allclose(tangents, np.tile(rotation[:, 0], (4, 1)))
    s = ContactSet(points, normals, tangents=tangents)
    np.testing.assert_allclose(s.tangents, tangents, atol=1e-12)


def test_rectangle_helper_rejects_bad_input():
    with raises_naming("rotation"):
        rectangle_contact_points([0, 0, 0], np.diag([1.0, 1.0, 2.0]), (0.1, 0.05))
    with raises_naming("rotation"):
        rectangle_contact_points([0, 0, 0], np.eye(2), (0.1, 0.05))
    with raises_naming("half_sizes"):
        rectangle_contact_points([0, 0, 0], np.eye(3), (0.1, 0.0))
    with raises_naming("half_sizes"):
        rectangle_contact_points([0, 0, 0], np.eye(3), (-0.1, 0.05))
    with raises_naming("position"):
        rectangle_contact_points([0, np.nan, 0], np.eye(3), (0.1, 0.05))
