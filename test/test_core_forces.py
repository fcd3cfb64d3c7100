"""contact_forces and force_margin (issue 19) against independent references.

References written here from the paper's equations (eq. 2 with zero angular-momentum rate,
Section V-B's apex shift l_i = emax (sqrt(2) + mu_i) / mu_i n_i), with the generators of
test/stances.py (a plain loop over the contract's formula):

- the minimum-norm QP in span form (unknowns beta >= 0, f_i = l_i + G_i beta_i) with
  Clarabel; the package solves the face form with proxsuite, so the two share no code;
- the force-margin LP with scipy's linprog, unknowns (f, beta, e):
  f_i - e l_i^1 - G_i beta_i = 0, A f = w, beta >= 0, e free, maximize e;
- hand-derived cases: a flat square foot (forces W/4, margin W mu / (4 (sqrt 2 + mu))),
  facing walls (margin +inf), two points (margin -inf off their vertical plane).
"""
from __future__ import annotations

import clarabel
import numpy as np
import pytest
from scipy import sparse
from scipy.optimize import linprog

from robust_equilibrium_ros import ContactSet, build_model
from stances import (GRAVITY, facing_walls, flat_biped, random_rectangles_stance,
                     reference_generators)

RESIDUAL = 1e-6          # [N], [N m]
SLACK = -1e-9            # [N]


# ------------------------------------------------------------------ the references

def skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def target_wrench(stance: ContactSet, com, acceleration):
    """(m (a - g), c x m (a - g)) about the world origin, eq. (2) with L' = 0."""
    a = np.zeros(3) if acceleration is None else np.asarray(acceleration, float)
    inertial = stance.mass * (a - np.array([0.0, 0.0, -stance.gravity]))
    return np.concatenate([inertial, np.cross(com, inertial)])


def wrench_matrix(points):
    """A of eq. (2): (6, 3k), moments about the world origin."""
    return np.vstack([np.hstack([np.eye(3)] * len(points)),
                      np.hstack([skew(p) for p in points])])


def unit_shift(stance: ContactSet):
    mu = stance.friction
    return ((np.sqrt(2) + mu) / mu)[:, None] * stance.normals


def generators_of(stance: ContactSet, m: int):
    return reference_generators(stance.normals, stance.tangents, stance.friction, m)


def reference_qp(stance: ContactSet, m: int, com, acceleration, emax):
    """Clarabel: min sum |f_i|^2, f_i = l_i + G_i beta_i, beta >= 0, A f = w.
    Returns (forces (k, 3) [N], objective [N^2]) or None when Clarabel says infeasible."""
    G = generators_of(stance, m)                      # (k, m, 3)
    k = G.shape[0]
    W = stance.mass * stance.gravity
    block = sparse.block_diag([G[i].T for i in range(k)]).toarray()   # (3k, km)
    shift = (emax * unit_shift(stance)).reshape(-1) / W
    A = wrench_matrix(stance.points)
    w = target_wrench(stance, com, acceleration) / W
    P = sparse.csc_matrix(2 * block.T @ block)
    q = 2 * block.T @ shift
    constraints = sparse.csc_matrix(np.vstack([A @ block, -np.eye(k * m)]))
    rhs = np.concatenate([w - A @ shift, np.zeros(k * m)])
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    for name in ("tol_gap_abs", "tol_gap_rel", "tol_feas"):
        setattr(settings, name, 1e-11)
    solver = clarabel.DefaultSolver(P, q, constraints, rhs,
                                    [clarabel.ZeroConeT(6), clarabel.NonnegativeConeT(k * m)],
                                    settings)
    solution = solver.solve()
    status = str(solution.status)
    if "Infeasible" in status:
        return None
    assert status in ("Solved", "AlmostSolved"), status
    forces = (shift + block @ np.array(solution.x)).reshape(k, 3) * W
    return forces, float(np.sum(forces ** 2))


def reference_margin(stance: ContactSet, m: int, com, acceleration) -> float:
    """linprog: maximize e s.t. f_i - e l_i^1 - G_i beta_i = 0, A f = w, beta >= 0
    (unknowns and rows in units of the weight W)."""
    G = generators_of(stance, m)
    k = G.shape[0]
    W = stance.mass * stance.gravity
    n_f, n_b = 3 * k, k * m
    rows = []
    eq_rhs = []
    # per point: f_i - e l1_i - G_i beta_i = 0  (3 rows each)
    coupling = np.zeros((3 * k, n_f + n_b + 1))
    coupling[:, :n_f] = np.eye(n_f)
    for i in range(k):
        coupling[3 * i:3 * i + 3, n_f + i * m:n_f + (i + 1) * m] = -G[i].T
    coupling[:, -1] = -unit_shift(stance).reshape(-1)
    rows.append(coupling)
    eq_rhs.append(np.zeros(3 * k))
    balance = np.zeros((6, n_f + n_b + 1))
    balance[:, :n_f] = wrench_matrix(stance.points)     # unknowns in units of W
    rows.append(balance)
    eq_rhs.append(target_wrench(stance, com, acceleration) / W)
    cost = np.zeros(n_f + n_b + 1)
    cost[-1] = -1.0
    bounds = [(None, None)] * n_f + [(0, None)] * n_b + [(None, None)]
    result = linprog(cost, A_eq=np.vstack(rows), b_eq=np.concatenate(eq_rhs), bounds=bounds,
                     method="highs", options={"primal_feasibility_tolerance": 1e-10,
                                              "dual_feasibility_tolerance": 1e-10})
    if result.status == 2:
        return -np.inf
    if result.status == 3:
        return np.inf
    assert result.status == 0, result.message
    # linprog's optimum is e / W; the exact vertex: the equalities restricted to the free
    # columns and the positive beta (the simplex leaves ~1e-11 W of rounding in e)
    x = result.x
    column = np.arange(x.size)
    support = np.flatnonzero((x > 1e-13) | (column < n_f) | (column == x.size - 1))
    exact = np.linalg.lstsq(np.vstack(rows)[:, support], np.concatenate(eq_rhs), rcond=None)[0]
    return float(exact[-1] * W)


def residuals(stance: ContactSet, forces, com, acceleration, emax, m):
    """(force residual [N], moment residual [N m], cone slack [N]) from the references'
    own construction: slack = min over the pyramid's faces (g_j x g_{j+1}, unit)."""
    produced = wrench_matrix(stance.points) @ forces.reshape(-1)
    error = np.abs(produced - target_wrench(stance, com, acceleration))
    G = generators_of(stance, m)
    faces = np.cross(G, np.roll(G, -1, axis=1))
    faces /= np.linalg.norm(faces, axis=2, keepdims=True)
    slack = np.einsum("ijc,ic->ij", faces, forces - emax * unit_shift(stance))
    return error[:3].max(), error[3:].max(), slack.min()


# ------------------------------------------------------------------- the seeded suite

def random_point_stance(rng, k: int) -> ContactSet:
    """k point contacts, normals tilted up to 30 deg, mu in [0.3, 1], in a 1 x 1 x 0.5 m box."""
    from robust_equilibrium_ros.examples import random_tilted_rotation
    points = rng.uniform([-0.5, -0.5, 0.0], [0.5, 0.5, 0.5], size=(k, 3))
    normals = np.array([random_tilted_rotation(rng, np.radians(30))[:, 2] for _ in range(k)])
    return ContactSet(points, normals, friction=rng.uniform(0.3, 1.0, size=k), mass=54.0)


def suite_cases(stances: int, coms_per_stance: int, seed: int):
    """(stance, m, emax, coms (n, 3), accelerations (n, 3) or None) per stance."""
    rng = np.random.default_rng(seed)
    for index in range(stances):
        if index % 4 == 3:
            stance = random_rectangles_stance(rng, contacts=1 + index % 2,
                                              friction=0.5).contact_set()
        else:
            stance = random_point_stance(rng, int(rng.integers(2, 7)))
        m = int(rng.choice([4, 6, 8, 16, 64]))
        emax = float(rng.choice([0.0, rng.uniform(0, 5)]))
        xy = stance.points[:, :2]
        low, high = xy.min(axis=0) - 0.05, xy.max(axis=0) + 0.05
        coms = np.column_stack([rng.uniform(low, high, size=(coms_per_stance, 2)),
                                stance.points[:, 2].max() + rng.uniform(0.5, 1.0, coms_per_stance)])
        accelerations = None
        if index % 2:
            accelerations = np.column_stack([rng.uniform(-3, 3, (coms_per_stance, 2)),
                                             rng.uniform(-3, 3, coms_per_stance)])
        yield stance, m, emax, coms, accelerations


def run_suite(stances, coms_per_stance, seed):
    counted = balanced = 0
    for stance, m, emax, coms, accelerations in suite_cases(stances, coms_per_stance, seed):
        model = build_model(stance, "pp", m, emax)
        margins = model.force_margin(coms, accelerations)
        verdicts = model.check(coms, accelerations=accelerations).equilibrium
        for index, com in enumerate(coms):
            acceleration = None if accelerations is None else accelerations[index]
            margin_ref = reference_margin(stance, m, com, acceleration)
            if np.isfinite(margin_ref):
                assert margins[index] == pytest.approx(margin_ref, abs=1e-9), (index, m, emax)
            else:
                assert margins[index] == margin_ref
            forces = model.contact_forces(com, acceleration)
            counted += 1
            assert (forces is not None) == verdicts[index], (index, margins[index], emax)
            if abs(margin_ref - emax) > 1e-7:
                assert (forces is not None) == (margin_ref > emax), (index, margin_ref, emax)
            if forces is None:
                continue
            balanced += 1
            force_error, moment_error, slack = residuals(stance, forces, com, acceleration,
                                                         emax, m)
            assert force_error <= RESIDUAL and moment_error <= RESIDUAL and slack >= SLACK, \
                (force_error, moment_error, slack)
            reference = reference_qp(stance, m, com, acceleration, emax)
            if reference is None:          # Clarabel's boundary call: ours passed the checks
                assert abs(margin_ref - emax) < 1e-6
                continue
            assert np.sum(forces ** 2) == pytest.approx(reference[1], rel=1e-6)
            assert np.allclose(forces, reference[0], atol=1e-4 * stance.mass * GRAVITY)
    return counted, balanced


def test_forces_and_margins_match_the_references_on_seeded_coms():
    """2,000 CoMs: 200 stances (2-6 point contacts or 1-2 rectangles, 4-64 generators,
    emax 0-5 N, half of them with accelerations), 10 CoMs each."""
    counted, balanced = run_suite(200, 10, seed=19)
    assert counted == 2000
    assert balanced > 300          # the suite exercises the QP, not only the None path


@pytest.mark.long
def test_forces_and_margins_long_suite():
    counted, balanced = run_suite(1000, 10, seed=1919)
    assert counted == 10000


# ---------------------------------------------------------------- hand-derived cases

def square_foot(mu=0.5):
    points = np.array([[0.1, 0.1, 0], [-0.1, 0.1, 0], [-0.1, -0.1, 0], [0.1, -0.1, 0]])
    return ContactSet(points, np.tile([0, 0, 1.0], (4, 1)), friction=mu, mass=54.0)


def test_square_foot_centre_shares_the_weight_equally():
    stance = square_foot()
    W = 54.0 * GRAVITY
    for emax in (0.0, 2.0):
        forces = build_model(stance, "pp", 8, emax).contact_forces([0.0, 0.0, 0.9])
        assert np.allclose(forces, np.tile([0, 0, W / 4], (4, 1)), atol=1e-9)


def test_square_foot_centre_margin_is_the_quarter_weight_over_the_shift():
    """sum_i n . (f_i - e l_i^1) = W - 4 e (sqrt 2 + mu) / mu >= 0 at every CoM, with
    equality reachable at the centre by symmetric vertical forces."""
    mu = 0.5
    W = 54.0 * GRAVITY
    model = build_model(square_foot(mu), "pp", 8)
    margin = model.force_margin([[0.0, 0.0, 0.9], [0.05, 0.0, 0.9]])
    assert margin[0] == pytest.approx(W * mu / (4 * (np.sqrt(2) + mu)), abs=1e-9)
    assert 0 < margin[1] < margin[0]


def test_force_margin_sign_is_the_verdict_and_negative_is_the_outward_shift():
    model = build_model(square_foot(), "pp", 8)
    coms = np.array([[0.0, 0.0, 1.0], [0.3, 0.0, 1.0]])
    margin = model.force_margin(coms)
    assert margin[0] > 0 > margin[1]
    # the outside CoM is balanced when the cones' apexes move down by -margin (emax < 0
    # is what that means): check with the reference LP's own construction
    assert margin[1] == pytest.approx(reference_margin(model.stance, 8, coms[1], None),
                                      abs=1e-9)


def test_facing_walls_margin_is_unbounded_and_two_points_have_none():
    walls = facing_walls().contact_set()
    model = build_model(walls, "lp", 8)
    com = np.array([0.0, 0.0, 1.0])
    assert model.check(com[None]).equilibrium[0]
    assert model.force_margin(com[None])[0] == np.inf
    forces = model.contact_forces(com, emax=50.0)
    assert forces is not None
    two = ContactSet([[0, 0, 0], [0.3, 0, 0]], [[0, 0, 1.0], [0, 0, 1.0]], friction=0.5)
    assert build_model(two, "lp", 8).force_margin([[0.1, 0.2, 1.0]])[0] == -np.inf


def test_verdict_follows_the_model_for_every_method():
    """None exactly where each method says not balanced (qf: the pyramids' LP (5))."""
    stance = flat_biped().contact_set()
    rng = np.random.default_rng(4)
    coms = np.column_stack([rng.uniform(-0.3, 0.3, (40, 2)), np.full(40, 0.9)])
    lp = build_model(stance, "lp", 8)
    for method in ("pp", "lp", "ip", "ipr", "qf"):
        model = build_model(stance, method, 8)
        reference = (lp if method == "qf" else model).check(coms).equilibrium
        answers = np.array([model.contact_forces(c) is not None for c in coms])
        assert np.array_equal(answers, reference), method


def test_accelerations_on_methods_that_refuse_them_come_from_the_lp():
    stance = square_foot()
    com, acceleration = np.array([0.0, 0.0, 0.9]), np.array([0.5, 0.0, 0.0])
    reference = reference_qp(stance, 8, com, acceleration, 0.0)
    for method in ("ipr", "qf", "lp"):
        forces = build_model(stance, method, 8).contact_forces(com, acceleration)
        assert np.sum(forces ** 2) == pytest.approx(reference[1], rel=1e-6)
    # far beyond the friction the cones allow: no forces
    assert build_model(stance, "ipr", 8).contact_forces(com, [5.0, 0, 0]) is None


def test_warm_calls_on_the_same_com_give_the_same_forces():
    model = build_model(square_foot(), "pp", 16, 1.0)
    first = model.contact_forces([0.06, 0.02, 0.9])
    again = model.contact_forces([0.06, 0.02, 0.9])
    assert np.array_equal(first, again)


@pytest.mark.parametrize("call, field", [
    (lambda m: m.contact_forces([np.nan, 0, 0]), "com"),
    (lambda m: m.contact_forces([0, 0]), None),
    (lambda m: m.contact_forces([[0, 0, 0], [1, 1, 1]]), "com"),
    (lambda m: m.contact_forces("abc"), "com"),
    (lambda m: m.contact_forces([0, 0, 1], acceleration=[0, np.inf, 0]), "acceleration"),
    (lambda m: m.contact_forces([0, 0, 1], acceleration=[0, 0]), "acceleration"),
    (lambda m: m.contact_forces([0, 0], acceleration=[1, 0, 0]), "com"),
    (lambda m: m.contact_forces([0, 0, 1], emax=-1.0), "emax"),
    (lambda m: m.contact_forces([0, 0, 1], emax=float("nan")), "emax"),
    (lambda m: m.contact_forces([0, 0, 1], emax="big"), "emax"),
    (lambda m: m.contact_forces([0, 0, 1], emax=1e12), "emax"),
    (lambda m: m.force_margin([[np.nan, 0, 0]]), "coms"),
    (lambda m: m.force_margin(np.zeros((2, 4))), "coms"),
    (lambda m: m.force_margin(np.zeros((2, 3)), np.zeros((3, 3))), "accelerations"),
    (lambda m: m.force_margin(np.zeros((2, 3)), [[0, 0, np.nan]] * 2), "accelerations"),
    (lambda m: m.force_margin(np.zeros((2, 2)), np.zeros((2, 3))), "coms"),
])
def test_hostile_inputs_raise_value_errors_naming_the_field(call, field):
    model = build_model(square_foot(), "pp", 8)
    if field is None:          # a (2,) CoM is a valid static query (c_z plays no role)
        assert call(model) is not None
        return
    with pytest.raises(ValueError, match=field):
        call(model)


def test_empty_batch_and_unbalanced_stance_are_answers():
    model = build_model(square_foot(), "pp", 8)
    assert model.force_margin(np.zeros((0, 3))).shape == (0,)
    tilted = ContactSet([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]],
                        np.tile([np.sin(1.2), 0, np.cos(1.2)], (3, 1)), friction=0.3)
    model = build_model(tilted, "pp", 8)
    assert model.contact_forces([0.03, 0.03, 1.0]) is None
    assert model.force_margin([[0.03, 0.03, 1.0]])[0] < 0


# ------------------------------------------------------- the C kernel of force_margin

def highs_margins(model, coms, accelerations=None):
    """The twin: one persistent-HiGHS LP per CoM (force_margin.WrenchLP.margin, no kernel)."""
    tools = model._forces
    wrenches = tools.wrenches(np.asarray(coms, float), accelerations)
    return np.array([tools.lp.margin(w) for w in wrenches])


@pytest.mark.parametrize("contacts, m", [(2, 8), (4, 8), (2, 64), (4, 16)])
def test_margin_kernel_matches_highs_on_large_batches(contacts, m):
    """The kernel's batch (serpentine order, warm vertex) against HiGHS per CoM, on CoMs
    inside and outside, static and with accelerations."""
    from robust_equilibrium_ros.examples import random_coms, random_stance
    rng = np.random.default_rng([contacts, m])
    stance = random_stance(rng, contacts)
    coms = random_coms(rng, stance, 400)
    batch_model, twin_model = build_model(stance, "pp", m), build_model(stance, "lp", m)
    margins = batch_model.force_margin(coms)
    reference = highs_margins(twin_model, coms[:, :2])
    finite = np.isfinite(reference)
    assert np.array_equal(np.isfinite(margins), finite)
    # HiGHS keeps ~1e-11 W of its 1e-10 tolerances in e: the twin agrees to 1e-8 N, the
    # exact reference LP (its vertex recomputed) to 1e-9 N
    assert np.allclose(margins[finite], reference[finite], rtol=0, atol=1e-8)
    assert batch_model._forces.lp.kernel_pivots > 0         # the kernel answered them
    accelerations = rng.uniform(-2, 2, size=coms.shape)
    margins = batch_model.force_margin(coms, accelerations)
    reference = highs_margins(twin_model, coms, accelerations)
    assert np.allclose(margins, reference, rtol=0, atol=1e-8)
    for index in range(0, 400, 20):
        assert margins[index] == pytest.approx(
            reference_margin(stance, m, coms[index], accelerations[index]), abs=1e-9)


def test_margin_kernel_answers_a_repeated_batch_as_it_did_the_first_time():
    """The node's use: the same 100 CoMs again and again on one stance. Once the kernel
    has cached the optimal bases it starts each CoM from one that is optimal as it stands
    (no pivots), and the margins stay those of the first pass and of the reference LP."""
    from robust_equilibrium_ros.examples import biped_stance
    points, normals, tangents = biped_stance(step_length=0.1)
    stance = ContactSet(points, normals, tangents=tangents)
    rng = np.random.default_rng(0)
    coms = np.column_stack([rng.uniform(-0.3, 0.3, (100, 2)), np.full(100, 0.9)])
    model = build_model(stance, "pp", 8)
    first = model.force_margin(coms)
    for _ in range(5):
        again = model.force_margin(coms)
    lp = model._forces.lp
    pivots = lp.kernel_pivots
    assert np.array_equal(model.force_margin(coms), first) and np.array_equal(again, first)
    assert lp.kernel_pivots - pivots <= 5        # a start optimal as it stands, nearly always
    for index in range(0, 100, 9):
        assert first[index] == pytest.approx(reference_margin(stance, 8, coms[index], None),
                                             abs=1e-9)


def margin_state_arguments():
    rows = np.ascontiguousarray(np.random.default_rng(0).normal(size=(12, 6)))
    return dict(rows=rows, shift=np.ones(6), weight=500.0, origin=np.zeros(3), capacity=4)


def margin_batch_arguments(state):
    return dict(state=state, wrenches=np.zeros((2, 6)), margins=np.zeros(2),
                status=np.zeros(2, dtype=np.int64), max_pivots=10)


def warm_margin_state():
    from robust_equilibrium_ros import _kernel
    state = _kernel.margin_state(*margin_state_arguments().values())
    _kernel.margin_state_basis(state, np.arange(5, dtype=np.int64))
    return state


@pytest.mark.parametrize("field, value", [
    ("rows", np.zeros((12, 5))), ("rows", np.zeros((3, 6))), ("rows", "text"),
    ("rows", np.full((12, 6), np.nan)), ("shift", np.zeros(5)), ("shift", np.full(6, np.nan)),
    ("weight", 0.0), ("weight", np.nan), ("origin", np.zeros(2)), ("origin", np.full(3, np.inf)),
    ("capacity", 0),
])
def test_margin_kernel_state_refuses_hostile_arguments(field, value):
    from robust_equilibrium_ros import _kernel
    arguments = margin_state_arguments()
    arguments[field] = value
    with pytest.raises(ValueError, match=field):
        _kernel.margin_state(*arguments.values())


@pytest.mark.parametrize("basis", [np.array([0, 1, 2, 3, 99], dtype=np.int64),
                                   np.array([0, 1, 2, 3, 3], dtype=np.int64),
                                   np.array([0, 1, 2, 3, -1], dtype=np.int64),
                                   np.arange(5, dtype=np.int32), np.arange(4, dtype=np.int64)])
def test_margin_kernel_refuses_a_hostile_basis(basis):
    from robust_equilibrium_ros import _kernel
    state = _kernel.margin_state(*margin_state_arguments().values())
    with pytest.raises(ValueError, match="basis"):
        _kernel.margin_state_basis(state, basis)


@pytest.mark.parametrize("field, value", [
    ("state", np.zeros(3)), ("wrenches", np.zeros((2, 6), dtype=np.float32)),
    ("wrenches", np.full((2, 6), np.inf)), ("wrenches", np.zeros((2, 5))),
    ("margins", np.zeros(3)), ("status", np.zeros(2)), ("max_pivots", -1),
])
def test_margin_kernel_batch_refuses_hostile_arguments(field, value):
    from robust_equilibrium_ros import _kernel
    arguments = margin_batch_arguments(warm_margin_state())
    arguments[field] = value
    with pytest.raises(ValueError, match=field):
        _kernel.margin_state_wrenches(*arguments.values())


def test_margin_kernel_refuses_a_singular_basis_and_a_batch_before_any_basis():
    from robust_equilibrium_ros import _kernel
    arguments = margin_state_arguments()
    arguments["rows"] = np.ascontiguousarray(np.tile(np.ones(6), (12, 1)))
    state = _kernel.margin_state(*arguments.values())
    with pytest.raises(ValueError, match="basis"):
        _kernel.margin_state_basis(state, np.arange(5, dtype=np.int64))
    with pytest.raises(ValueError, match="no basis"):
        _kernel.margin_state_wrenches(*margin_batch_arguments(state).values())
    batch = margin_batch_arguments(warm_margin_state())
    batch["coms"] = np.zeros((2, 1))                         # x without y
    del batch["wrenches"]
    with pytest.raises(ValueError, match="coms"):
        _kernel.margin_state_coms(batch["state"], batch["coms"], batch["margins"],
                                  batch["status"], batch["max_pivots"])


def test_static_force_margins_give_nan_for_nan_coms_and_the_others_force_margin():
    """The node's call (model.static_force_margins, no validation): a CoM with a NaN or
    inf anywhere gets NaN and is not counted; the others get what force_margin gives on
    a fresh model of the same stance (the same kernel on the same CoMs in order), which
    the independent LP confirms."""
    from robust_equilibrium_ros.examples import random_coms, random_stance
    rng = np.random.default_rng(1919)
    stance = random_stance(rng, 2)
    coms = random_coms(rng, stance, 60)
    coms[[3, 17, 40], [0, 2, 1]] = [np.nan, np.inf, -np.inf]
    finite = np.isfinite(coms).all(axis=1)
    node_model, api_model = build_model(stance, "pp", 8), build_model(stance, "pp", 8)
    for batch in (coms[:1], coms):              # the first one gives the kernel its basis
        before = node_model.stats.lps
        values = node_model.static_force_margins(np.ascontiguousarray(batch))
        assert node_model.stats.lps - before == np.isfinite(batch).all(axis=1).sum()
        expected = api_model.force_margin(batch[np.isfinite(batch).all(axis=1)])
        assert np.isnan(values[~np.isfinite(batch).all(axis=1)]).all()
        assert np.array_equal(values[np.isfinite(batch).all(axis=1)], expected)
    for index in np.flatnonzero(finite)[::10]:
        assert values[index] == pytest.approx(reference_margin(stance, 8, coms[index], None),
                                              abs=1e-9)


def test_another_emax_than_the_models_is_decided_by_the_lp_and_matches_the_reference():
    rng = np.random.default_rng(77)
    stance = random_rectangles_stance(rng, contacts=2, friction=0.5).contact_set()
    model = build_model(stance, "pp", 8, emax=0.0)
    xy = stance.points[:, :2]
    coms = np.column_stack([rng.uniform(xy.min(axis=0), xy.max(axis=0), (30, 2)),
                            np.full(30, 1.0)])
    emax = 3.0
    for com in coms:
        margin = reference_margin(stance, 8, com, None)
        forces = model.contact_forces(com, emax=emax)
        if abs(margin - emax) > 1e-7:
            assert (forces is not None) == (margin > emax)
        if forces is not None:
            assert residuals(stance, forces, com, None, emax, 8)[2] >= SLACK
            assert np.sum(forces ** 2) == pytest.approx(
                reference_qp(stance, 8, com, None, emax)[1], rel=1e-6)


def test_outer_and_certified_models_give_forces_in_their_own_pyramids():
    """outer: the pyramid circumscribing the true cone (mu / cos(pi / m)); certified: the
    inner pyramid with the generators it answered from (stats.generators_used)."""
    stance = flat_biped(friction=0.4).contact_set()
    com = np.array([0.08, 0.0, 0.9])
    outer = build_model(stance, "pp", 4, linearization="outer")
    widened = ContactSet(stance.points, stance.normals, friction=0.4 / np.cos(np.pi / 4),
                         tangents=stance.tangents)
    forces = outer.contact_forces(com)
    assert residuals(widened, forces, com, None, 0.0, 4)[2] >= SLACK
    assert np.sum(forces ** 2) == pytest.approx(reference_qp(widened, 4, com, None, 0.0)[1],
                                                rel=1e-6)
    certified = build_model(stance, "pp", 8, linearization="certified", tolerance=1e-3)
    m = certified.stats.generators_used
    forces = certified.contact_forces(com)
    assert residuals(stance, forces, com, None, 0.0, m)[2] >= SLACK
    assert np.sum(forces ** 2) == pytest.approx(reference_qp(stance, m, com, None, 0.0)[1],
                                                rel=1e-6)
