#!/usr/bin/env python3
"""Reproducer: pp misses facets of the GIW cone on some stances, so it accepts CoMs that
are not in equilibrium (false positives, up to 0.1 m inside its polygon).

    .venv/bin/python benchmarks/repro_pp_missing_facets.py

Two stances from bench_test2.py (seed 2016): BIPED = 2 contacts, stance 201; QUAD = 4
contacts, stance 186; mu = 0.3, 54 kg, 8 generators. For 3000 CoMs on each stance it
compares pp with lp (LP (5), the ground truth of the same linearization) and with hpp's PP,
and checks the vertices of pp's polygon with LP (5). Seen on 5b2350c: pp's face matrix has
377 rows (BIPED) and 932 (QUAD), while exact arithmetic (cdd.gmp) gives 1843 for QUAD and hpp
gives 717 / 1468. pp accepts 37 / 240 CoMs that lp and hpp reject, and 16 of the 18 QUAD
polygon vertices fail LP (5). Feeding cdd -V_w instead of V_w (hpp's sign convention) gives
717 / 1468 rows and no false positives on both stances, but that is luck of cdd's
floating-point pivoting, not a fix. A fix that holds is to verify the polygon's vertices with
LP (5) (~20 LPs) and, on failure, rebuild differently (another row order, -V_w, or the ipr
LPs). On 4593d47 (cdd with a random row order first, 7d659dd) both stances come out right
(717 / 1468 rows, no false positives), but nothing checks the result yet. Exits 0 whatever
happens.
"""
import numpy as np

import common  # noqa: F401  (sys.path)
from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.examples import random_coms

BIPED_POINTS = np.array([[ 0.5297016107068094 ,  0.30839675130601496,  0.22269301872138084],
       [ 0.40083909890785635,  0.46134917672437165,  0.22260022051705644],
       [ 0.32436291462076416,  0.3969179045264529 ,  0.22253388919392522],
       [ 0.45322542641971725,  0.24396547910809624,  0.22262668739824962],
       [ 0.35287438729864484, -0.31342644014181265,  0.32411924306801027],
       [ 0.28483893608999034, -0.12777415635688516,  0.2940458843550974 ],
       [ 0.1930497520887238 , -0.16402644042110345,  0.27790532672814844],
       [ 0.2610852032973783 , -0.34967872420603097,  0.30797868544106133]])
BIPED_NORMALS = np.array([[-8.0623215582149236e-04, -7.2538416710549655e-05,  9.9999967236389087e-01],
       [-8.0623215582149236e-04, -7.2538416710549655e-05,  9.9999967236389087e-01],
       [-8.0623215582149236e-04, -7.2538416710549655e-05,  9.9999967236389087e-01],
       [-8.0623215582149236e-04, -7.2538416710549655e-05,  9.9999967236389087e-01],
       [-2.0433796639154775e-01,  8.3113946776344788e-02,  9.7536560701217345e-01],
       [-2.0433796639154775e-01,  8.3113946776344788e-02,  9.7536560701217345e-01],
       [-2.0433796639154775e-01,  8.3113946776344788e-02,  9.7536560701217345e-01],
       [-2.0433796639154775e-01,  8.3113946776344788e-02,  9.7536560701217345e-01]])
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


def main():
    try:
        from hpp_reference import HppEquilibrium, load_hpp
        hpp = load_hpp() is not None
    except Exception:  # noqa: BLE001
        hpp = False
    for name, points, normals in (("BIPED", BIPED_POINTS, BIPED_NORMALS),
                                  ("QUAD", QUAD_POINTS, QUAD_NORMALS)):
        stance = ContactSet(points, normals, friction=0.3, mass=54.0)
        coms = random_coms(np.random.default_rng(0), stance, 3000)
        pp = build_model(stance, "pp", 8)
        result = pp.check(coms)
        truth = build_model(stance, "lp", 8).check(coms).equilibrium
        false_pos = result.equilibrium & ~truth
        line = (f"{name}: pp faces {getattr(pp, 'face_matrix', np.zeros((0, 6))).shape[0]}, "
                f"pp yes & lp no: {int(false_pos.sum())} (max pp margin there "
                f"{result.margin[false_pos].max() if false_pos.any() else 0:.3f} m), "
                f"pp no & lp yes: {int((~result.equilibrium & truth).sum())}")
        if hpp:
            reference = HppEquilibrium(stance, 8, "PP").check(coms)
            line += f", hpp PP vs lp: {int((reference != truth).sum())}"
        polygon = pp.support_polygon()
        if not polygon.empty and polygon.vertices.shape[0]:
            centre = polygon.vertices.mean(axis=0)
            shrunk = centre + (polygon.vertices - centre) * (1 - 1e-6)
            bad = ~build_model(stance, "lp", 8).check(shrunk).equilibrium
            line += f"; pp polygon vertices failing LP (5): {int(bad.sum())} of {len(bad)}"
        print(line)


if __name__ == "__main__":
    main()
