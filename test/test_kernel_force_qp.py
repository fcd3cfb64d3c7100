"""The C force QP (_force_qp.c through kernel.ForceQP) on its own, against Clarabel.

Raw problems, no model and no verdict: random point contacts, the contract's generators
(test/stances.py, a plain loop), apex shifts l_i, and a target wrench, either produced by
forces inside the shifted cones (feasible by construction) or drawn at random (feasible or
not). The reference is Clarabel on the span form

    minimize sum_i |l_i + G_i beta_i|^2  s.t.  A (l + G beta) = w,  beta >= 0

which shares no code with the C solver's face form. Also: the C re-check and the face
normals against numpy, the fallback behind the C solver, and hostile arguments.
"""
from __future__ import annotations

import clarabel
import numpy as np
import pytest
from scipy import sparse

from robust_equilibrium_ros import ContactSet, _kernel, build_model, kernel
from robust_equilibrium_ros.cones import cone_generators, outer_friction
from robust_equilibrium_ros.examples import random_tilted_rotation
from stances import reference_generators


def skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def wrench_matrix(arms):
    return np.vstack([np.hstack([np.eye(3)] * len(arms)), np.hstack([skew(a) for a in arms])])


def numpy_faces(generators):
    """g_j x g_{j+1}, normalized (the twin of kernel.face_normals)."""
    faces = np.cross(generators, np.roll(generators, -1, axis=1))
    return faces / np.linalg.norm(faces, axis=2, keepdims=True)


def clarabel_span_qp(arms, generators, wrench, offsets, weight):
    """(forces (k, 3), objective) or None when Clarabel says infeasible."""
    k, m, _ = generators.shape
    block = sparse.block_diag([generators[i].T for i in range(k)]).toarray()   # (3k, km)
    shift = offsets.reshape(-1) / weight
    A = wrench_matrix(arms)
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    for name in ("tol_gap_abs", "tol_gap_rel", "tol_feas"):
        setattr(settings, name, 1e-11)
    solver = clarabel.DefaultSolver(
        sparse.csc_matrix(2 * block.T @ block), 2 * block.T @ shift,
        sparse.csc_matrix(np.vstack([A @ block, -np.eye(k * m)])),
        np.concatenate([wrench / weight - A @ shift, np.zeros(k * m)]),
        [clarabel.ZeroConeT(6), clarabel.NonnegativeConeT(k * m)], settings)
    solution = solver.solve()
    status = str(solution.status)
    if "Infeasible" in status:
        return None
    if status not in ("Solved", "AlmostSolved"):
        return "unsure"
    forces = (shift + block @ np.array(solution.x)).reshape(k, 3) * weight
    return forces, float(np.sum(forces ** 2))


def random_problem(rng):
    """(arms, generators, faces, offsets, weight, feasible wrench, random wrench)."""
    k = int(rng.integers(1, 7))
    m = int(rng.choice([3, 4, 6, 8, 16, 64]))
    points = rng.uniform([-0.5, -0.5, 0.0], [0.5, 0.5, 0.4], size=(k, 3))
    normals = np.array([random_tilted_rotation(rng, np.radians(40))[:, 2] for _ in range(k)])
    friction = rng.uniform(0.2, 1.2, size=k)
    stance = ContactSet(points, normals, friction=friction, mass=float(rng.uniform(5, 120)))
    generators = reference_generators(stance.normals, stance.tangents, friction, m)
    weight = stance.mass * stance.gravity
    arms = stance.points - stance.points.mean(axis=0)
    emax = float(rng.choice([0.0, rng.uniform(0, 10)]))
    offsets = emax * ((np.sqrt(2) + friction) / friction)[:, None] * stance.normals
    # feasible: forces inside the shifted cones, some weights zero (active faces)
    beta = rng.exponential(weight / (k * m), size=(k, m)) * (rng.random((k, m)) < 0.5)
    forces = offsets + np.einsum("ijc,ij->ic", generators, beta)
    feasible = wrench_matrix(arms) @ forces.reshape(-1)
    drawn = np.concatenate([rng.normal(0, 0.2, 2) * weight, [weight * rng.uniform(0.5, 1.5)],
                            rng.normal(0, 0.1, 3) * weight])
    return arms, generators, numpy_faces(generators), offsets, weight, feasible, drawn


def test_c_qp_matches_clarabel_on_raw_problems_warm_and_cold():
    """600 raw problems (1-6 points, 3-64 generators, emax 0-10 N, 5-120 kg), each solved
    cold and then warm from another problem's active faces on the same stance: optimal
    where Clarabel finds forces, with its objective to 1e-9 (relative) and its forces;
    infeasible exactly where Clarabel says infeasible."""
    rng = np.random.default_rng(1919)
    counts = {"optimal": 0, "infeasible": 0}
    for _ in range(300):
        arms, generators, faces, offsets, weight, feasible, drawn = random_problem(rng)
        solver = kernel.ForceQP(arms, faces)
        for wrench in (feasible, drawn, feasible * (1 + 1e-3)):
            reference = clarabel_span_qp(arms, generators, wrench, offsets, weight)
            if isinstance(reference, str):
                continue
            for warm in (False, True):
                if not warm:
                    solver.forget()
                status, forces = solver.solve(wrench, offsets, weight)
                if reference is None:
                    assert status == kernel.ForceQPStatus.INFEASIBLE
                    counts["infeasible"] += 1
                    continue
                assert status == kernel.ForceQPStatus.OPTIMAL
                counts["optimal"] += 1
                assert np.sum(forces ** 2) == pytest.approx(reference[1], rel=1e-9)
                assert np.allclose(forces, reference[0], atol=1e-6 * weight)
                force_error, moment_error, slack = solver.check(wrench, offsets, forces)
                assert force_error <= 1e-6 and moment_error <= 1e-6 and slack >= -1e-9
    assert counts["optimal"] > 600 and counts["infeasible"] > 100


def test_c_qp_warm_start_on_a_path_keeps_the_answers_of_cold_solves():
    """A controller's sequence: 1 mm steps of the CoM. Warm and cold solves agree to
    rounding, and the warm ones start from the previous active faces."""
    rng = np.random.default_rng(7)
    arms, generators, faces, offsets, weight, feasible, _ = random_problem(rng)
    warm, cold = kernel.ForceQP(arms, faces), kernel.ForceQP(arms, faces)
    for step in range(30):
        wrench = feasible + step * 1e-3 * weight * np.array([0, 0, 0, 1.0, -0.5, 0])
        status_warm, forces_warm = warm.solve(wrench, offsets, weight)
        cold.forget()
        status_cold, forces_cold = cold.solve(wrench, offsets, weight)
        assert status_warm == status_cold
        if status_warm == kernel.ForceQPStatus.OPTIMAL:
            assert np.allclose(forces_warm, forces_cold, rtol=0, atol=1e-9 * weight)


@pytest.mark.parametrize("direction", [(1.0, 0.0), (0.6, 0.8)])
def test_c_qp_handles_collinear_points_whose_moment_rows_are_dependent(direction):
    """Two points on a horizontal line through the origin along d: the moment of any
    forces at them is orthogonal to d, so A has rank 5 (along the x axis the moment-x row
    is zero; along (0.6, 0.8) two rows are dependent). A wrench with no moment along d
    gets the reference's forces, one with such a moment none."""
    d = np.array([*direction, 0.0])
    arms = np.array([-0.2 * d, 0.2 * d])
    stance = ContactSet(arms, np.tile([0, 0, 1.0], (2, 1)), friction=0.5)
    generators = reference_generators(stance.normals, stance.tangents, 0.5, 8)
    solver = kernel.ForceQP(arms, numpy_faces(generators))
    offsets = np.zeros((2, 3))
    weight = 100.0
    across = np.cross([0, 0, 1.0], d)                     # horizontal, orthogonal to d
    balanced = np.concatenate([[0, 0, weight], 0.05 * weight * across])
    status, forces = solver.solve(balanced, offsets, weight)
    reference = clarabel_span_qp(arms, generators, balanced, offsets, weight)
    assert status == kernel.ForceQPStatus.OPTIMAL
    assert np.sum(forces ** 2) == pytest.approx(reference[1], rel=1e-9)
    twisted = np.concatenate([[0, 0, weight], 0.05 * weight * d])
    assert clarabel_span_qp(arms, generators, twisted, offsets, weight) is None
    assert solver.solve(twisted, offsets, weight)[0] == kernel.ForceQPStatus.INFEASIBLE


def test_c_check_matches_numpy_residuals():
    rng = np.random.default_rng(3)
    for _ in range(50):
        arms, generators, faces, offsets, weight, wrench, _ = random_problem(rng)
        forces = rng.normal(size=arms.shape) * weight
        solver = kernel.ForceQP(arms, faces)
        error = np.abs(wrench_matrix(arms) @ forces.reshape(-1) - wrench)
        slack = np.einsum("ijc,ic->ij", faces, forces - offsets).min()
        ours = solver.check(wrench, offsets, forces)
        assert ours == pytest.approx((error[:3].max(), error[3:].max(), slack), rel=1e-12,
                                     abs=1e-12 * weight)
    forces[0, 1] = np.nan
    assert not all(value == value for value in solver.check(wrench, offsets, forces))


def test_face_normals_match_numpy_and_the_contact_frames():
    """kernel.face_normals (from generators) against numpy's cross products, and the
    faces ForceQP.from_frames makes from the frames against both, inner and outer
    pyramids."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        arms, generators, faces, *_ = random_problem(rng)
        assert np.allclose(kernel.face_normals(generators), faces, rtol=0, atol=1e-15)
    from robust_equilibrium_ros.examples import random_stance
    stance = random_stance(rng, 4)
    for m in (3, 4, 8, 64):
        for linearization in ("inner", "outer"):
            friction = stance.friction if linearization == "inner" else \
                outer_friction(stance.friction, m)
            generators = cone_generators(stance, m, linearization)
            faces = kernel.ForceQP.from_frames(stance, friction, m).faces
            assert np.allclose(faces, numpy_faces(generators), rtol=0, atol=1e-14)
            assert np.allclose(faces, kernel.face_normals(generators), rtol=0, atol=1e-14)
            # every generator lies on its two faces: the pyramid is the one of the generators
            assert np.abs(np.einsum("ijc,ijc->ij", faces, generators)).max() < 1e-14
            assert np.abs(np.einsum("ijc,ijc->ij", np.roll(faces, 1, axis=1),
                                    generators)).max() < 1e-14


def test_contact_forces_fall_back_to_proxqp_when_the_c_solver_gives_up():
    """The C solver held to one step per CoM gives up: proxqp (polished) answers, with
    the objective of the C path."""
    points = np.array([[0.1, 0.1, 0], [-0.1, 0.1, 0], [-0.1, -0.1, 0], [0.1, -0.1, 0]])
    stance = ContactSet(points, np.tile([0, 0, 1.0], (4, 1)), friction=0.5)
    com = np.array([0.09, 0.08, 0.9])             # near a corner: faces bind
    reference = build_model(stance, "pp", 8, 1.0).contact_forces(com)
    model = build_model(stance, "pp", 8, 1.0)
    qp = model._forces.qp
    qp._solver.MAX_ITERATIONS = 1
    forces = model.contact_forces(com)
    assert qp.c_failures == 1 and qp.proxqp_solves == 1 and qp.c_solves == 0
    assert np.sum(forces ** 2) == pytest.approx(np.sum(reference ** 2), rel=1e-9)


# ---------------------------------------------------------------- hostile arguments

def force_problem_arguments():
    rng = np.random.default_rng(0)
    arms, generators, faces, offsets, weight, wrench, _ = random_problem(rng)
    k = arms.shape[0]
    problem = _kernel.force_problem(arms, np.ascontiguousarray(faces.reshape(-1, 3)))
    return dict(problem=problem, wrench=wrench, offsets=offsets, scale=weight,
                forces=np.zeros((k, 3)), max_iterations=1000)


@pytest.mark.parametrize("field, value", [
    ("arms", np.zeros((0, 3))), ("arms", np.zeros((3, 2))), ("arms", "text"),
    ("arms", np.zeros((300, 3))), ("arms", np.full((4, 3), np.nan)),
    ("faces", np.zeros((5, 3))), ("faces", np.zeros((7, 2))),
    ("faces", np.zeros((12, 3), dtype=np.float32)), ("faces", np.full((12, 3), np.inf)),
])
def test_force_problem_refuses_hostile_arrays(field, value):
    arguments = {"arms": np.zeros((4, 3)), "faces": np.ones((16, 3))}
    arguments[field] = value
    with pytest.raises(ValueError, match=field):
        _kernel.force_problem(*arguments.values())


@pytest.mark.parametrize("field, value", [
    ("problem", np.zeros(3)), ("problem", None),
    ("wrench", np.zeros(5)), ("wrench", np.full(6, np.nan)),
    ("wrench", np.zeros(12)[::2]),                                  # not contiguous
    ("offsets", np.zeros((2, 3))), ("offsets", np.full((1, 3), np.inf)),
    ("scale", 0.0), ("scale", float("nan")), ("scale", -1.0),
    ("forces", np.zeros((3, 3))[:, :1]), ("max_iterations", 0),
])
def test_force_problem_solve_refuses_hostile_arguments(field, value):
    arguments = force_problem_arguments()
    arguments[field] = value
    with pytest.raises(ValueError, match=field):
        _kernel.force_problem_solve(*arguments.values())


def frames_arguments():
    stance = ContactSet(np.array([[0.1, 0.1, 0], [-0.1, 0.1, 0], [-0.1, -0.1, 0.0]]),
                        np.tile([0, 0, 1.0], (3, 1)))
    return dict(points=stance.points, normals=stance.normals, tangents=stance.tangents,
                bitangents=stance.bitangents, friction=stance.friction, m=8)


@pytest.mark.parametrize("field, value", [
    ("points", np.zeros((0, 3))), ("points", np.zeros((300, 3))),
    ("points", np.full((3, 3), np.nan)), ("normals", np.zeros((2, 3))),
    ("tangents", np.zeros((3, 2))), ("bitangents", np.full((3, 3), np.inf)),
    ("friction", np.zeros(3)), ("friction", np.ones(2)), ("friction", np.full(3, np.nan)),
    ("m", 2),
])
def test_force_problem_frames_refuses_hostile_arrays(field, value):
    arguments = frames_arguments()
    arguments[field] = value
    with pytest.raises(ValueError, match=field):
        _kernel.force_problem_frames(*arguments.values())


def test_force_problem_static_and_warm_refuse_hostile_arguments():
    problem = _kernel.force_problem_frames(*frames_arguments().values())
    offsets, forces = np.zeros((3, 3)), np.zeros((3, 3))
    with pytest.raises(ValueError, match="com"):
        _kernel.force_problem_static(problem, np.nan, 0.0, offsets, 500.0, forces, 100)
    with pytest.raises(ValueError, match="offsets"):
        _kernel.force_problem_static(problem, 0.0, 0.0, np.zeros((2, 3)), 500.0, forces, 100)
    with pytest.raises(ValueError, match="problem"):
        _kernel.force_problem_static(object(), 0.0, 0.0, offsets, 500.0, forces, 100)
    with pytest.raises(ValueError, match="active"):
        _kernel.force_problem_warm(problem, [1, 2])


def test_force_problem_from_frames_holds_the_origin_arms_and_faces_of_the_python_set_up():
    """kernel.ForceQP.from_frames, one C call, against its Python twins: the origin bit
    for bit wrench.moment_origin (the static wrench and the margins depend on it), the
    arms p - o, and, to rounding, the faces of numpy's cross products of the generators;
    its static solve equals, bit for bit, a solve of kernel.ForceQP(arms, faces) on the
    wrench forces.target_wrench makes."""
    from robust_equilibrium_ros.forces import target_wrench
    from robust_equilibrium_ros.wrench import moment_origin
    rng = np.random.default_rng(1990)
    optimal = 0
    for _ in range(200):
        k = int(rng.integers(1, 40))
        centre = rng.choice([0.0, 4.0, -4.0, 12.0, 1e3]) + rng.normal(0, 3, 3)
        points = centre + rng.uniform(-0.5, 0.5, size=(k, 3))
        normals = np.array([random_tilted_rotation(rng, np.radians(40))[:, 2] for _ in range(k)])
        stance = ContactSet(points, normals, friction=rng.uniform(0.2, 1.2, size=k))
        m = int(rng.choice([3, 4, 8, 16]))
        solver = kernel.ForceQP.from_frames(stance, stance.friction, m)
        origin = moment_origin(stance.points)
        assert np.array_equal(solver.origin, origin)
        assert np.array_equal(solver.arms, stance.points - origin)
        generators = reference_generators(stance.normals, stance.tangents, stance.friction, m)
        assert np.allclose(solver.faces, numpy_faces(generators), rtol=0, atol=1e-12)
        com = np.append(stance.points[:, :2].mean(axis=0) + rng.normal(0, 0.05, 2), 1.0)
        weight = stance.mass * stance.gravity
        offsets = np.zeros((k, 3))
        twin = kernel.ForceQP(stance.points - origin, solver.faces)
        status, forces, check = solver.solve_static(float(com[0]), float(com[1]), offsets, weight)
        wrench = target_wrench(stance, origin, com[None, :2], None)[0]
        status_twin, forces_twin, check_twin = twin.solve_checked(wrench, offsets, weight)
        assert status == status_twin
        if status == kernel.ForceQPStatus.OPTIMAL:
            optimal += 1
            assert np.array_equal(forces, forces_twin) and check == check_twin
            assert tuple(check) == pytest.approx(twin.check(wrench, offsets, forces), abs=0)
            assert np.array_equal(solver.active_faces, twin.active_faces)
    assert optimal > 50


@pytest.mark.parametrize("call, field", [
    (lambda: kernel.ForceQP(np.zeros((2, 2)), np.zeros((2, 4, 3))), "arms"),
    (lambda: kernel.ForceQP(np.zeros((2, 3)), np.zeros((2, 2, 3))), "faces"),
    (lambda: kernel.ForceQP(np.zeros((2, 3)), np.full((2, 4, 3), np.nan)).solve(
        np.zeros(6), np.zeros((2, 3)), 1.0), "faces"),
    (lambda: kernel.ForceQP(np.full((2, 3), np.inf), np.ones((2, 4, 3))).check(
        np.zeros(6), np.zeros((2, 3)), np.zeros((2, 3))), "arms"),
    (lambda: kernel.ForceQP(np.zeros((2, 3)), np.ones((2, 4, 3))).solve(np.zeros(5),
                                                                         np.zeros((2, 3)), 1.0),
     "wrench"),
    (lambda: kernel.ForceQP(np.zeros((2, 3)), np.ones((2, 4, 3))).solve(np.zeros(6),
                                                                         np.zeros((3, 3)), 1.0),
     "offsets"),
    (lambda: kernel.ForceQP(np.zeros((2, 3)), np.ones((2, 4, 3))).solve(np.zeros(6),
                                                                         np.zeros((2, 3)), 0.0),
     "scale"),
    (lambda: kernel.face_normals(np.zeros((2, 2, 3))), "generators"),
    (lambda: kernel.face_normals(np.zeros((2, 4, 3))), "generators"),     # parallel
    (lambda: kernel.face_normals(np.full((1, 4, 3), np.inf)), "generators"),
    (lambda: _kernel.force_faces(np.zeros((8, 3)), 3, np.zeros((8, 3))), "m"),
    (lambda: _kernel.force_faces(np.ones((8, 3)), 4, np.zeros((8, 3))[:, ::-1]), "faces"),
])
def test_force_wrappers_refuse_hostile_arguments(call, field):
    with pytest.raises(ValueError, match=field):
        call()
