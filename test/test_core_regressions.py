"""Regression tests of past bugs (they were benchmarks/repro_*.py scripts).

The stances live in test/data/regression_stances.json (shared with test_core_pp_safety.py).
Each test states the behaviour the bug broke and checks it against an independent
computation (scipy's LP of test/stances.py) or the same linearization's LP (5).
"""
import json
import os

import numpy as np
import pytest

from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.examples import random_coms

import stances as S

DATA = os.path.join(os.path.dirname(__file__), "data", "regression_stances.json")


def load_stance(name: str) -> tuple[ContactSet, dict]:
    with open(DATA) as handle:
        entry = json.load(handle)[name]
    return ContactSet(np.array(entry["points"]), np.array(entry["normals"]), friction=0.3,
                      mass=54.0), entry


def reference(stance: ContactSet, generators: int) -> S.ReferenceLP:
    return S.ReferenceLP(stance.points, stance.normals, stance.tangents, stance.friction,
                         generators, stance.mass)


def test_highs_unknown_lp5_with_64_generators_gets_a_verdict():
    """HiGHS's dual simplex answered "Unknown" on this LP (5); the backend retries (primal
    simplex, no scaling), so lp answers, and its answer is scipy's: not in equilibrium (the
    CoM is also 0.12 m outside pp's 8-generator polygon)."""
    stance, entry = load_stance("highs_unknown")
    com = np.array(entry["com"])[None]
    verdict = build_model(stance, "lp", 64).check(com).equilibrium
    truth = reference(stance, 64).feasible_many(com)
    assert verdict.tolist() == truth.tolist() == [False]
    assert build_model(stance, "pp", 8).check(com).margin[0] == pytest.approx(-0.12, abs=0.01)


def test_ipr_learns_a_whole_plane_region_once():
    """Six contacts on a sphere, normals inwards (a grasp): every CoM is in equilibrium, the
    region is the whole plane. ipr kept solving ~13 LPs per CoM on every query (seconds per
    batch in the node); now a whole plane is learnt once and later batches solve no LP."""
    points = np.array([[0.2, 0, 0], [-0.2, 0, 0], [0, 0.2, 0], [0, -0.2, 0], [0, 0, 0.2],
                       [0, 0, -0.2]])
    stance = ContactSet(points, -points / 0.2, 0.3, 54.0)
    polygon = build_model(stance, "pp").support_polygon()
    assert not polygon.empty and not polygon.bounded and len(polygon.vertices) == 0
    rng = np.random.default_rng(0)
    batches = [np.column_stack([rng.uniform(-0.6, 0.6, (100, 2)), np.ones(100)])
               for _ in range(5)]
    truth = reference(stance, 8).feasible_many(batches[0][:10])
    assert truth.all()
    for method in ("ip", "ipr"):
        model = build_model(stance, method)
        assert model.check(batches[0]).equilibrium.all()
        learnt = model.stats.lps
        assert learnt <= 20, method
        for coms in batches[1:]:
            assert model.check(coms).equilibrium.all()
        assert model.stats.lps == learnt, method


@pytest.mark.parametrize("name", ["pp_missing_facets_biped", "pp_missing_facets_quad"])
def test_pp_with_default_settings_never_accepts_what_lp_rejects(name):
    """Floating-point cdd dropped facets of these GIW cones, so pp accepted CoMs that LP (5)
    rejects (37 and 240 of 3000). pp now verifies its polygon with LP (5) and rebuilds."""
    stance, _ = load_stance(name)
    coms = random_coms(np.random.default_rng(0), stance, 3000)
    pp = build_model(stance, "pp", 8)
    lp = build_model(stance, "lp", 8)
    result = pp.check(coms)
    truth = lp.check(coms).equilibrium
    far = np.abs(result.margin) > 1e-6
    assert not np.any(result.equilibrium & ~truth & far)
    assert np.array_equal(result.equilibrium[far], truth[far])
    polygon = pp.support_polygon()
    if not polygon.empty and len(polygon.vertices):
        centre = polygon.vertices.mean(axis=0)
        assert lp.check(centre + (polygon.vertices - centre) * (1 - 1e-6)).equilibrium.all()


def test_the_tracer_does_not_cycle_at_256_generators():
    """Every start direction traces the same 256-generator polygon, whose edges the
    independent LP confirms (the tracer once cycled from half of them)."""
    from robust_equilibrium_ros import kernel
    from robust_equilibrium_ros.tracing import SupportSystem
    from robust_equilibrium_ros.wrench import build_wrench_model

    with open(DATA) as handle:
        case = json.load(handle)["tracer_cycle_256_generators"]
    stance = ContactSet(np.array(case["points"]), np.array(case["normals"]),
                        friction=case["friction"], mass=case["mass"])
    system = SupportSystem.of(build_wrench_model(stance, 256))
    areas = []
    for angle in np.linspace(0.0, 2 * np.pi, 12, endpoint=False):
        trace = kernel.trace(system.M, system.L, system.b, (np.cos(angle), np.sin(angle)),
                             20_000)
        assert trace.status == kernel.TraceStatus.CLOSED
        x, y = trace.vertices.T
        areas.append(0.5 * (x @ np.roll(y, -1) - y @ np.roll(x, -1)))
    assert np.ptp(areas) <= 1e-9 * max(areas)
    polygon = build_model(stance, "pp", 256).support_polygon()
    lp = reference(stance, 256)
    for index in range(0, len(polygon.normals), len(polygon.normals) // 8):
        normal, offset = polygon.normals[index], polygon.offsets[index]
        assert abs(lp.support(normal) - offset) <= 1e-9
