#!/usr/bin/env python3
"""Reproducer: HiGHS answers "Unknown" for one feasibility LP (5) (64 generators).

    .venv/bin/python benchmarks/repro_highs_unknown.py

A 4-contact stance (16 points, from bench_test2.py's seed 2016, 4 contacts, stance 4,
CoM 30; the CoM is outside the region, pp8 margin -0.12 m), linearized with 64
generators, mu = 0.3, 54 kg. build_model(stance, "lp", 64).check(com) raises
EquilibriumError "feasibility LP (5) failed (error: Unknown)", also on a fresh model (cold
start). Plain highspy on the same LP: dual simplex (default) -> Unknown, with or without
presolve; primal simplex (simplex_strategy=4) -> Infeasible; no scaling
(simplex_scale_strategy=0) -> Infeasible; IPM -> Infeasible. So a retry with the primal
simplex or without scaling in robust_equilibrium_ros/solvers/highs.py would settle it.
Exits 0 whatever happens; prints what each variant answers.
"""
import numpy as np

import common  # noqa: F401  (sys.path)
from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.wrench import build_wrench_model

POINTS = np.array([[ 0.47515528074564517  ,  0.4238792264148379   ,  0.18469030706838138  ],
       [ 0.40092449994040646  ,  0.238643652185419    ,  0.19801596731251425  ],
       [ 0.49268592881946716  ,  0.2031598000328605   ,  0.21592508249134026  ],
       [ 0.5669167096247059   ,  0.3883953742622794   ,  0.2025994222472074   ],
       [-0.13635094300969647  ,  0.2426504884196733   ,  0.4122650938597461   ],
       [-0.07120064337144634  ,  0.05608644134806938  ,  0.38145446586694814  ],
       [ 0.02331182299972928  ,  0.08864597525605013  ,  0.38415084346150885  ],
       [-0.04183847663852085  ,  0.275210022327654    ,  0.4149614714543068   ],
       [-0.3462978583608761   , -0.0895371505393642   ,  0.25593128727241793  ],
       [-0.5391899795030186   , -0.14206730836321574  ,  0.2616942830459944   ],
       [-0.513039543314869    , -0.23851180107159883  ,  0.2578713897186629   ],
       [-0.3201474221727265   , -0.1859816432477473   ,  0.25210839394508644  ],
       [ 0.44919692500246117  ,  0.1864292503801139   ,  0.008810048569680312 ],
       [ 0.3793984194233518   ,  0.37073561627227813  ,  0.042859014935000925 ],
       [ 0.28574998880550934  ,  0.33711248106739     ,  0.03288624090723042  ],
       [ 0.3555484943846187   ,  0.15280611517522583  , -0.0011627254580901941]])
NORMALS = np.array([[-0.14222797380762997 ,  0.12760946140068666 ,  0.9815737510893426  ],
       [-0.14222797380762997 ,  0.12760946140068666 ,  0.9815737510893426  ],
       [-0.14222797380762997 ,  0.12760946140068666 ,  0.9815737510893426  ],
       [-0.14222797380762997 ,  0.12760946140068666 ,  0.9815737510893426  ],
       [ 0.025006628519162365, -0.15438291251338052 ,  0.9876945807556051  ],
       [ 0.025006628519162365, -0.15438291251338052 ,  0.9876945807556051  ],
       [ 0.025006628519162365, -0.15438291251338052 ,  0.9876945807556051  ],
       [ 0.025006628519162365, -0.15438291251338052 ,  0.9876945807556051  ],
       [ 0.03783131968458063 , -0.029335057478981668,  0.9988534655561986  ],
       [ 0.03783131968458063 , -0.029335057478981668,  0.9988534655561986  ],
       [ 0.03783131968458063 , -0.029335057478981668,  0.9988534655561986  ],
       [ 0.03783131968458063 , -0.029335057478981668,  0.9988534655561986  ],
       [-0.034660636961714064, -0.1942358493944257  ,  0.9803423254432271  ],
       [-0.034660636961714064, -0.1942358493944257  ,  0.9803423254432271  ],
       [-0.034660636961714064, -0.1942358493944257  ,  0.9803423254432271  ],
       [-0.034660636961714064, -0.1942358493944257  ,  0.9803423254432271  ]])
COM = np.array([0.1579030693855462 , 0.45804537267366396, 1.3149614714543068 ])


def main():
    stance = ContactSet(POINTS, NORMALS, friction=0.3, mass=54.0)
    try:
        print("lp64 verdict:", build_model(stance, "lp", 64).check(COM[None]).equilibrium)
    except Exception as error:  # noqa: BLE001
        print("lp64:", type(error).__name__, error)
    print("pp8 margin:", build_model(stance, "pp", 8).check(COM[None]).margin)
    import highspy
    w = build_wrench_model(stance, 64)
    V, rhs = w.wrench_generators / w.weight, (w.D_xy @ COM[:2] + w.d) / w.weight
    n = V.shape[1]
    for options in ({}, {"simplex_strategy": 4}, {"simplex_scale_strategy": 0},
                    {"solver": "ipm"}):
        highs = highspy.Highs()
        highs.setOptionValue("output_flag", False)
        highs.setOptionValue("presolve", "off")
        for key, value in options.items():
            highs.setOptionValue(key, value)
        highs.addVars(n, np.zeros(n), np.full(n, highspy.kHighsInf))
        for row in range(6):
            highs.addRow(rhs[row], rhs[row], n, np.arange(n, dtype=np.int32), V[row])
        highs.run()
        print("highspy", options or "defaults", "->",
              highs.modelStatusToString(highs.getModelStatus()))


if __name__ == "__main__":
    main()
