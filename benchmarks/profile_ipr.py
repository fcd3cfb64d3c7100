#!/usr/bin/env python3
"""Where ip's and ipr's time goes on the Test 2 protocol (4 contacts x 8 generators).

    .venv/bin/python -m benchmarks.profile_ipr [--stances 40] [--seed 2016] [--method ipr]

Same protocol as bench_test2.py (random stances, 100 random CoMs each, one
``model.check(one_com)`` at a time, build included): first the wall time per stance and
the LPs, then one cProfile run grouped into the pieces of issue 11 (LP solves, Y_out
clip, chord rule / inner region, inner polygon builds, per-CoM decision without an LP).
cProfile inflates Python-heavy code, so compare shares, not absolute times.
"""
from __future__ import annotations

import argparse
import cProfile
import pstats
import time

import numpy as np

from robust_equilibrium_ros import build_model
from robust_equilibrium_ros.examples import random_coms, random_stance

#: (label, (file name, function) whose cumulative time it is)
PIECES = (
    ("LP solves (_bound)", ("ipr.py", "_bound"), ("ip.py", "_bound")),
    ("Y_out clip (OuterApproximation.add)", ("approximations.py", "add")),
    ("Y_in half-planes (chord rule / hull)", ("ipr.py", "_inner_region"),
     ("ip.py", "_inner_region")),
    ("inner polygon builds (SupportPolygon)", ("polygon.py", "from_chain")),
    ("refinement loop (_decide, LPs included)", ("incremental.py", "_decide")),
    ("whole check() calls", ("base.py", "check")),
)


def run(method, stances, coms):
    seconds, lps = 0.0, 0
    for stance, points in zip(stances, coms):
        started = time.perf_counter()
        model = build_model(stance, method, 8)
        for i in range(points.shape[0]):
            model.check(points[i:i + 1])
        seconds += time.perf_counter() - started
        lps += model.stats.lps
    return seconds / len(stances), lps / len(stances)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--stances", type=int, default=40)
    parser.add_argument("--seed", type=int, default=2016)
    parser.add_argument("--method", default="ipr", choices=("ip", "ipr"))
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    stances = [random_stance(rng, 4) for _ in range(args.stances)]
    coms = [random_coms(rng, stance, 100) for stance in stances]
    for method in ("ip", "ipr"):
        run(method, stances[:3], coms[:3])                       # warm-up
        seconds, lps = run(method, stances, coms)
        print(f"{method}: {seconds * 1e3:.2f} ms per stance (100 checks, build included), "
              f"{lps:.2f} LPs")
    profile = cProfile.Profile()
    profile.enable()
    run(args.method, stances, coms)
    profile.disable()
    stats = pstats.Stats(profile).stats
    total = sum(entry[2] for entry in stats.values())            # all own times
    print(f"\ncProfile of {args.method} ({args.stances} stances), cumulative per stance:")
    for label, *functions in PIECES:
        cumulative = sum(entry[3] for (path, _, name), entry in stats.items()
                         if any(path.endswith("/" + file) and name == function
                                for file, function in functions))
        print(f"  {label:45s} {cumulative / args.stances * 1e3:7.2f} ms "
              f"({100 * cumulative / total:4.1f} %)")
    print(f"  {'total (profiled)':45s} {total / args.stances * 1e3:7.2f} ms")


if __name__ == "__main__":
    main()
