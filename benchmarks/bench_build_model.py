"""build_model(ContactSet(...), "pp", 8).support_polygon(): the numpy path (trace_stance:
support_system, kernel trace, polygon.py) beside the one C call (methods/pp.py,
kernel.stance_polygon_framed) in one process, with build_from_arrays for reference.

Stances: the flat biped, held-out bipeds and 4 contacts (examples.random_stance, seed
170017, 5 each), 8 generators, inner pyramids. "numpy path" is the same code with
PPModel._build_in_one_call disabled. Cold: per repeat every task runs once, all tasks in a
fresh random order (each build follows other work); warm: the third of 3 back-to-back
calls. Each timed with the ContactSet in the clock ("+ ContactSet") and on a built one.
Medians per stance, then over stances.

    PYTHONPATH=$PWD python -m benchmarks.bench_build_model [--repeats 60]
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np

from benchmarks.common import flat_biped
from robust_equilibrium_ros import ContactSet, build_from_arrays, build_model
from robust_equilibrium_ros.examples import MASS, random_stance
from robust_equilibrium_ros.methods import pp

SEED = 170017
_one_call = pp.PPModel._build_in_one_call


def _set_one_call(enabled: bool) -> None:
    pp.PPModel._build_in_one_call = _one_call if enabled else (lambda self: False)


def stances():
    yield "flat biped x 8", [flat_biped()]
    for name, contacts in (("biped x 8", 2), ("4 contacts x 8", 4)):
        rng = np.random.default_rng([SEED, contacts])
        yield name, [random_stance(rng, contacts) for _ in range(5)]


def tasks(stance: ContactSet) -> dict:
    points, normals, mu = stance.points, stance.normals, stance.friction

    def full(enabled):
        def run():
            _set_one_call(enabled)
            build_model(ContactSet(points, normals, friction=mu, mass=MASS), "pp",
                        8).support_polygon()
        return run

    def built(enabled):
        def run():
            _set_one_call(enabled)
            build_model(stance, "pp", 8).support_polygon()
        return run

    def direct():
        build_from_arrays(points, normals, mu, MASS, None, 9.81, "pp", 8).support_polygon()
    return {"numpy path + ContactSet": full(False), "one C call + ContactSet": full(True),
            "numpy path": built(False), "one C call": built(True),
            "build_from_arrays": direct}


def timed(function) -> float:
    started = time.perf_counter()
    function()
    return time.perf_counter() - started


def measure(stance_list, repeats: int, rng) -> dict:
    per_stance = []
    for stance in stance_list:
        jobs = tasks(stance)
        cold = {name: [] for name in jobs}
        warm = {name: [] for name in jobs}
        for _ in range(repeats):
            for name in rng.permutation(list(jobs)):
                cold[name].append(timed(jobs[name]))
        for _ in range(repeats):
            for name, job in jobs.items():
                job(), job()
                warm[name].append(timed(job))
        per_stance.append({name: (np.median(cold[name]), np.median(warm[name]))
                           for name in jobs})
    _set_one_call(True)
    return {name: tuple(float(np.median([s[name][i] for s in per_stance])) for i in (0, 1))
            for name in per_stance[0]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=60)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(1)
    print(f"load average {os.getloadavg()[0]:.2f}")
    print(f"{'stance':16} {'task':26} {'cold us':>8} {'warm us':>8}")
    for label, stance_list in stances():
        for name, (cold, warm) in measure(stance_list, args.repeats, rng).items():
            print(f"{label:16} {name:26} {cold * 1e6:8.1f} {warm * 1e6:8.1f}")
    print(f"load average {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
