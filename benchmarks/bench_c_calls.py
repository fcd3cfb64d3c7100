"""The package's hot paths into C, per call, and side by side against another tree.

    PYTHONPATH=. python benchmarks/bench_c_calls.py                  # this tree
    PYTHONPATH=. python benchmarks/bench_c_calls.py --against DIR [--rounds 5]

Why: issue 16 put every C entry point behind kernel.py's wrappers (the ``*_into`` ones on
the hot paths, without a copy), split the C files and let the GIL go around the long
loops; this measures that nothing got slower. Each task goes through the public API, so
the same code runs on a tree from before the change (DIR, e.g. ``git archive 19ea69e``
built in place): with ``--against``, the two trees run one after the other in fresh
interpreters, alternating, ``--rounds`` times, and the ratio of the medians is this tree's
time over DIR's (< 1: faster here).

Tasks (median CPU seconds of the calling thread per call, over repeats of a few
back-to-back calls):
    ipr check 1 / 1000 CoMs   a converged ipr model's check (signed_distance, settle)
    ipr build + converge      LP (9)'s warm dual simplex, Y_out's clip, the chord rule
    ip check 200 fresh CoMs   new ip models: LPs, clips, beyond_bounds
    dynamic check 100         pp, one acceleration per CoM (a trace per CoM)
    force_margin 400 CoMs     the margin kernel's batch
    build_from_arrays pp 8    raw arrays -> polygon in one C call
    trace via build_model pp 16   support_system + the tracer
    signed_distance 10^4      the exact distances of a pp polygon
    engine query 100 CoMs     the node's one-call answer (the result writer)

Results: benchmarks/results/c_calls.{md,json} (c_calls_quick with --quick).
"""
from __future__ import annotations

import argparse
import gc
import json
import os
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def _seconds(function, loops: int, repeats: int) -> float:
    """Median CPU seconds of this thread per call (time.thread_time: the time another
    process takes the core away is not counted, which wall clock on a shared machine
    would add at random)."""
    samples = []
    for _ in range(repeats):
        gc.disable()
        started = time.thread_time()
        for _ in range(loops):
            function()
        samples.append((time.thread_time() - started) / loops)
        gc.enable()
    return float(np.median(samples))


def measure(quick: bool) -> dict:
    """Every task in this interpreter (the package on its path): {task: seconds}."""
    from robust_equilibrium_ros import ContactSet, build_from_arrays, build_model
    from robust_equilibrium_ros.examples import biped_stance, random_coms, random_stance

    repeats = 5 if quick else 15
    rng = np.random.default_rng(160016)
    points, normals, tangents = biped_stance()
    biped = ContactSet(points, normals, 0.5, tangents=tangents)
    coms = random_coms(rng, biped, 1000)
    out = {}

    ipr = build_model(biped, "ipr", 8)
    ipr.converge()
    ipr.check(coms)
    out["ipr check 1 CoM"] = _seconds(lambda: ipr.check(coms[:1]), 200, repeats)
    out["ipr check 1000 CoMs"] = _seconds(lambda: ipr.check(coms), 5, repeats)
    out["ipr build + converge"] = _seconds(lambda: build_model(biped, "ipr", 8).converge(),
                                           2, repeats)
    fresh = random_coms(rng, biped, 200)
    out["ip check 200 fresh CoMs"] = _seconds(lambda: build_model(biped, "ip", 8).check(fresh),
                                              1, repeats)
    pp = build_model(biped, "pp", 8)
    accelerations = rng.uniform(-2.0, 2.0, (100, 3))
    out["dynamic check 100 CoMs"] = _seconds(
        lambda: pp.check(coms[:100], accelerations=accelerations), 2, repeats)
    pp.force_margin(coms[:400])
    out["force_margin 400 CoMs"] = _seconds(lambda: pp.force_margin(coms[:400]), 2, repeats)
    raw = (np.ascontiguousarray(points), np.ascontiguousarray(normals))
    out["build_from_arrays pp 8"] = _seconds(lambda: build_from_arrays(*raw, 0.5), 50,
                                             repeats)
    four = random_stance(np.random.default_rng(7), 4)
    out["build_model pp 16 (trace)"] = _seconds(lambda: build_model(four, "pp", 16), 10,
                                                repeats)
    polygon = pp.support_polygon()
    many = np.ascontiguousarray(random_coms(rng, biped, 10_000)[:, :2])
    out["signed_distance 10^4"] = _seconds(lambda: polygon.signed_distance(many), 20, repeats)
    out["engine query 100 CoMs"] = _engine_query(biped, coms[:100], repeats)
    return out


def _engine_query(biped, coms, repeats: int) -> float:
    from robust_equilibrium_ros.ros import cdr
    from robust_equilibrium_ros.ros.conversions import contact_poses
    from robust_equilibrium_ros.ros.engine import EquilibriumEngine
    try:
        from robust_equilibrium_ros.ros.engine import NodeConfig
    except ImportError:                  # the params split of issue 16
        from robust_equilibrium_ros.ros.params import NodeConfig
    engine = EquilibriumEngine(NodeConfig(method="pp"))
    engine.on_contacts(cdr.encode_pose_array(cdr.Header(1, 0, "world"),
                                             contact_poses(biped.points, biped.normals,
                                                           biped.tangents)))
    query = cdr.encode_pose_array(cdr.Header(2, 0, "world"), coms)
    engine.on_query(query)
    return _seconds(lambda: engine.on_query(query), 200, repeats)


def _worker(tree: str, quick: bool) -> dict:
    env = dict(os.environ, PYTHONPATH=tree)
    done = subprocess.run([sys.executable, os.path.abspath(__file__), "--worker"]
                          + (["--quick"] if quick else []), cwd=tree, env=env,
                          capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--against", help="another tree (its package built in place)")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        print(json.dumps(measure(args.quick)))
        return 0
    sys.path.insert(0, HERE)
    from common import fmt_ratio, fmt_time, machine, machine_line, markdown_table, write_results

    here = os.path.dirname(HERE)
    trees = [here] + ([os.path.abspath(args.against)] if args.against else [])
    runs = {tree: [] for tree in trees}
    for _ in range(args.rounds if args.against else 1):
        for tree in trees:
            runs[tree].append(_worker(tree, args.quick))
    info = machine()
    tasks = list(runs[here][0])
    medians = {tree: {task: float(np.median([run[task] for run in runs[tree]]))
                      for task in tasks} for tree in trees}
    header = ["task", "this tree"]
    if args.against:
        header += [f"against {os.path.basename(args.against.rstrip('/'))}", "ratio"]
    rows = []
    for task in tasks:
        row = [task, fmt_time(medians[here][task])]
        if args.against:
            other = medians[trees[1]][task]
            row += [fmt_time(other), fmt_ratio(medians[here][task] / other)]
        rows.append(row)
    text = (f"{machine_line(info)}\n\nCommand: `benchmarks/bench_c_calls.py"
            + (f" --against {args.against} --rounds {args.rounds}" if args.against else "")
            + (" --quick" if args.quick else "") + "` (medians of the rounds' medians; "
            "ratio = this tree / the other, alternating fresh interpreters)\n\n"
            + markdown_table(header, rows))
    print(text)
    name = "c_calls_quick" if args.quick else "c_calls"
    paths = write_results(name, {"machine": info, "trees": trees, "runs": runs,
                                 "medians": medians}, text)
    print("\n".join(paths))
    return 0


if __name__ == "__main__":
    sys.exit(main())
