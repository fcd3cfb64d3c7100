"""pp is safe even when floating-point cdd drops facets of the GIW cone.

Spec: pp never accepts a CoM that LP (5) (the same linearization) rejects. cdd in floating
point can return an incomplete face list for some stances with its default row order (this
4-contact stance: 932 of 1843 rows, a region 0.1 m too large, found by
benchmarks/bench_test2.py); pp must notice (its polygon's vertices fail LP (5)) and rebuild.
"""
import numpy as np
import pytest

from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.methods import pp as pp_module

QUAD_POINTS = np.array([[-0.5337515647089758  , -0.06729802523183664 , -0.01635620253460543 ],
       [-0.36671199690811057 , -0.17357562618480626 ,  0.011978481592475922],
       [-0.32310142507169737 , -0.09388594880758877 ,  0.05378366480719263 ],
       [-0.4901409928725626  ,  0.012391652145380863,  0.025448980680111276],
       [-0.11302503069157188 , -0.5961420699838309  ,  0.49813192393920924 ],
       [-0.041170416413777014, -0.41190129901100514 ,  0.46826132437495377 ],
       [-0.1344743503061212  , -0.37611882562130045 ,  0.4645209342444805  ],
       [-0.20632896458391609 , -0.5603595965941262  ,  0.49439153380873596 ],
       [ 0.15936195494139171 , -0.5456098745822694  ,  0.4380122089884738  ],
       [ 0.3554843792617357  , -0.5164621145082415  ,  0.4642114983181074  ],
       [ 0.34243352959857243 , -0.41802448881241927 ,  0.4523916349331649  ],
       [ 0.14631110527822844 , -0.44717224888644713 ,  0.42619234560353136 ],
       [-0.5598904426879697  ,  0.3602105241167328  , -0.041312453530310274],
       [-0.4610265941622305  ,  0.20761429985753566 ,  0.04199620026097659 ],
       [-0.3844041439119833  ,  0.2684887387992283  ,  0.06257052409391278 ],
       [-0.4832679924377225  ,  0.42108496305842547 , -0.020738129697374076]])
QUAD_NORMALS = np.array([[-0.33504682080659626, -0.2873713979218054 ,  0.8973078109120972 ],
       [-0.33504682080659626, -0.2873713979218054 ,  0.8973078109120972 ],
       [-0.33504682080659626, -0.2873713979218054 ,  0.8973078109120972 ],
       [-0.33504682080659626, -0.2873713979218054 ,  0.8973078109120972 ],
       [ 0.01898557863324797,  0.1527904368570801 ,  0.9880762269222872 ],
       [ 0.01898557863324797,  0.1527904368570801 ,  0.9880762269222872 ],
       [ 0.01898557863324797,  0.1527904368570801 ,  0.9880762269222872 ],
       [ 0.01898557863324797,  0.1527904368570801 ,  0.9880762269222872 ],
       [-0.1461759189289555 ,  0.09881086379337094,  0.984311441527367  ],
       [-0.1461759189289555 ,  0.09881086379337094,  0.984311441527367  ],
       [-0.1461759189289555 ,  0.09881086379337094,  0.984311441527367  ],
       [-0.1461759189289555 ,  0.09881086379337094,  0.984311441527367  ],
       [-0.4105465846062189 ,  0.21746281727995181,  0.8855288956148383 ],
       [-0.4105465846062189 ,  0.21746281727995181,  0.8855288956148383 ],
       [-0.4105465846062189 ,  0.21746281727995181,  0.8855288956148383 ],
       [-0.4105465846062189 ,  0.21746281727995181,  0.8855288956148383 ]])


@pytest.mark.parametrize("first_order", ["LEX_MIN", "RANDOM_ROW"])
def test_pp_never_accepts_what_lp_rejects(monkeypatch, first_order):
    orders = (first_order,) + tuple(o for o in pp_module._ROW_ORDERS if o != first_order)
    monkeypatch.setattr(pp_module, "_ROW_ORDERS", orders)
    stance = ContactSet(QUAD_POINTS, QUAD_NORMALS, friction=0.3, mass=54.0)
    pp = build_model(stance, "pp", 8)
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
