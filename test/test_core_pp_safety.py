"""pp is safe even when floating-point cdd drops facets of the GIW cone.

Spec: pp never accepts a CoM that LP (5) (the same linearization) rejects. cdd in floating
point can return an incomplete face list for some stances with its default row order (this
4-contact stance: 932 of 1843 rows, a region 0.1 m too large, found by
benchmarks/bench_test2.py); pp must notice (its polygon's vertices fail LP (5)) and rebuild.
"""
import json
import os

import numpy as np
import pytest

from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.methods import pp_cdd as pp_module

with open(os.path.join(os.path.dirname(__file__), "data", "regression_stances.json")) as _f:
    _QUAD = json.load(_f)["pp_missing_facets_quad"]   # shared with test_core_regressions.py
QUAD_POINTS = np.array(_QUAD["points"])
QUAD_NORMALS = np.array(_QUAD["normals"])


@pytest.mark.parametrize("projection, first_order",
                         [("cdd", "LEX_MIN"), ("cdd", "RANDOM_ROW"), ("trace", None)])
def test_pp_never_accepts_what_lp_rejects(monkeypatch, projection, first_order):
    if first_order is not None:
        orders = (first_order,) + tuple(o for o in pp_module._ROW_ORDERS if o != first_order)
        monkeypatch.setattr(pp_module, "_ROW_ORDERS", orders)
    stance = ContactSet(QUAD_POINTS, QUAD_NORMALS, friction=0.3, mass=54.0)
    pp = build_model(stance, "pp", 8, projection=projection)
    lp = build_model(stance, "lp", 8)
    points = stance.points[:, :2]
    low, high = points.min(axis=0), points.max(axis=0)
    coms = np.random.default_rng(0).uniform(low - 0.1 * (high - low), high + 0.1 * (high - low),
                                            (600, 2))
    result = pp.check(coms)
    truth = lp.check(coms).equilibrium
    far = np.abs(result.margin) > 1e-6
    assert not np.any(result.equilibrium & ~truth & far)
    assert np.array_equal(result.equilibrium[far], truth[far])
    vertices = pp.support_polygon().vertices
    centre = vertices.mean(axis=0)
    assert lp.check(centre + (vertices - centre) * (1 - 1e-6)).equilibrium.all()
