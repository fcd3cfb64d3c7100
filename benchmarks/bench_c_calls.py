"""The package's hot paths into C, per call, and side by side against another tree.

    python -m benchmarks.bench_c_calls                  # this tree
    python -m benchmarks.bench_c_calls --against DIR [--rounds 41]

Why: issue 16 put every C entry point behind kernel.py's wrappers (the ``*_into`` ones on
the hot paths, without a copy), split the C files and let the GIL go around the long
loops; this measures that nothing got slower. Each task goes through the public API, so
the same code runs on a tree from before the change (DIR, e.g. ``git archive 19ea69e``
with its extensions built in place). With ``--against``, both trees are loaded into this
one interpreter (the package imported from one tree, its modules dropped, imported again
from the other: two C extensions from two paths) and their samples interleave, round
after round in alternating order, so that both see the same machine: on a shared
machine, separate processes differed by 2x from run to run, this by about 1 %.

Tasks (CPU seconds of the calling thread per call, time.thread_time: the time another
process takes the core away is not counted; min and median over the rounds):
    ipr check 1 / 1000 CoMs   a converged ipr model's check (signed_distance, settle)
    ipr build + converge      LP (9)'s warm dual simplex, Y_out's clip, the chord rule
    ip check 200 fresh CoMs   new ip models: LPs, clips, beyond_bounds
    dynamic check 100 CoMs    pp, one acceleration per CoM (a trace per CoM)
    force_margin 400 CoMs     the margin kernel's batch
    build_from_arrays pp 8    raw arrays -> polygon in one C call
    build_model pp 16         support_system + the tracer
    signed_distance 10^4      the exact distances of a pp polygon (16 edges), of a regular
                              128-gon (CoMs in 1.5 x its extent)
    kernel.trace              the tracer on 4 contacts x 64 generators (1024 columns)
    _kernel.trace biped x 4/8 the C tracer's entry on a held-out biped (32/64 columns)
    build_from_arrays + polygon   flat biped x 8 (default tangents), 4 contacts x 8
    engine query 100 CoMs     the node's one-call answer (the result writer)

Results: benchmarks/results/c_calls.{md,json} (c_calls_quick with --quick).
"""
from __future__ import annotations

import argparse
import gc
import importlib
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


PACKAGE = "robust_equilibrium_ros"


def tasks(tree: str) -> dict:
    """The package imported from ``tree`` (dropping any other copy first) and its tasks:
    {name: (function, calls per sample)}, each warmed up once."""
    for name in [name for name in sys.modules if name.split(".")[0] == PACKAGE]:
        del sys.modules[name]
    sys.path[:] = [tree] + [path for path in sys.path if os.path.abspath(path or ".") != tree]
    importlib.invalidate_caches()
    package = importlib.import_module(PACKAGE)
    if not os.path.abspath(package.__file__).startswith(tree):
        raise RuntimeError(f"{PACKAGE} came from {package.__file__}, not {tree}")
    from robust_equilibrium_ros import ContactSet, build_from_arrays, build_model, kernel
    from robust_equilibrium_ros.examples import biped_stance, random_coms, random_stance
    from robust_equilibrium_ros.polygon import SupportPolygon
    from robust_equilibrium_ros.tracing import SupportSystem

    rng = np.random.default_rng(160016)
    points, normals, tangents = biped_stance()
    biped = ContactSet(points, normals, 0.5, tangents=tangents)
    coms = random_coms(rng, biped, 1000)
    ipr = build_model(biped, "ipr", 8)
    ipr.converge()
    fresh = random_coms(rng, biped, 200)
    pp = build_model(biped, "pp", 8)
    accelerations = rng.uniform(-2.0, 2.0, (100, 3))
    raw = (np.ascontiguousarray(points), np.ascontiguousarray(normals))
    four = random_stance(np.random.default_rng(7), 4)
    polygon = pp.support_polygon()
    many = np.ascontiguousarray(random_coms(rng, biped, 10_000)[:, :2])
    angles = np.linspace(0.0, 2.0 * np.pi, 128, endpoint=False) + 0.3
    regular = SupportPolygon.from_chain(np.column_stack([np.cos(angles), np.sin(angles)]))
    wide = np.ascontiguousarray(rng.uniform(-1.5, 1.5, (10_000, 2)))
    system = SupportSystem.of_stance(four, 64, 0.0)
    from robust_equilibrium_ros import _kernel
    held = random_stance(np.random.default_rng([170017, 2]), 2)    # bench_kernel's first
    small, medium = ((s.M, s.L, s.b) for s in (SupportSystem.of_stance(held, m, 0.0)
                                               for m in (4, 8)))
    raw_four = (np.ascontiguousarray(four.points), np.ascontiguousarray(four.normals))
    out = {
        "ipr check 1 CoM": (lambda: ipr.check(coms[:1]), 200),
        "ipr check 1000 CoMs": (lambda: ipr.check(coms), 10),
        "ipr build + converge": (lambda: build_model(biped, "ipr", 8).converge(), 2),
        "ip check 200 fresh CoMs": (lambda: build_model(biped, "ip", 8).check(fresh), 1),
        "dynamic check 100 CoMs": (lambda: pp.check(coms[:100], accelerations=accelerations),
                                   2),
        "force_margin 400 CoMs": (lambda: pp.force_margin(coms[:400]), 5),
        "build_from_arrays pp 8": (lambda: build_from_arrays(*raw, 0.5), 100),
        "build_model pp 16": (lambda: build_model(four, "pp", 16), 10),
        "signed_distance 10^4": (lambda: polygon.signed_distance(many), 20),
        "signed_distance 10^4, 128 edges": (lambda: regular.signed_distance(wide), 5),
        "kernel.trace 4 contacts x 64": (lambda: kernel.trace(system.M, system.L, system.b,
                                                              (1.0, 0.0), 100_000), 2),
        "_kernel.trace biped x 4": (lambda: _kernel.trace(*small, 1.0, 0.0, 2000), 50),
        "_kernel.trace biped x 8": (lambda: _kernel.trace(*medium, 1.0, 0.0, 2000), 30),
        "build_from_arrays + polygon, flat biped x 8":
            (lambda: build_from_arrays(*raw, 0.5).support_polygon(), 100),
        "build_from_arrays + polygon, 4 contacts x 8":
            (lambda: build_from_arrays(*raw_four, 0.3).support_polygon(), 50),
        "engine query 100 CoMs": (_engine_query(biped, coms[:100]), 200),
    }
    for function, _ in out.values():
        function()
    return out


def _engine_query(biped, coms):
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
    return lambda: engine.on_query(query)


def _sample(function, calls: int) -> float:
    gc.disable()
    started = time.thread_time()
    for _ in range(calls):
        function()
    seconds = (time.thread_time() - started) / calls
    gc.enable()
    return seconds


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--against", help="another tree (its extensions built in place)")
    parser.add_argument("--rounds", type=int, default=41)
    parser.add_argument("--quick", action="store_true", help="5 rounds")
    args = parser.parse_args(argv)
    from benchmarks.common import (fmt_ratio, fmt_time, machine, machine_line, markdown_table,
                                   write_results)

    rounds = 5 if args.quick else args.rounds
    here = os.path.dirname(HERE)
    trees = [here] + ([os.path.abspath(args.against)] if args.against else [])
    info = machine()              # before the package moves between trees
    loaded = {tree: tasks(tree) for tree in trees}
    names = list(loaded[here])
    samples = {tree: {name: [] for name in names} for tree in trees}
    for round_ in range(rounds):
        for tree in trees if round_ % 2 == 0 else trees[::-1]:
            for name, (function, calls) in loaded[tree].items():
                samples[tree][name].append(_sample(function, calls))
    stats = {tree: {name: {"min": min(values), "median": float(np.median(values))}
                    for name, values in samples[tree].items()} for tree in trees}
    header = ["task", "this tree: min", "median"]
    if args.against:
        header += [f"{os.path.basename(args.against.rstrip('/'))}: min", "median",
                   "ratio of medians", "ratio of minima"]
    rows = []
    for name in names:
        mine = stats[here][name]
        row = [name, fmt_time(mine["min"]), fmt_time(mine["median"])]
        if args.against:
            other = stats[trees[1]][name]
            row += [fmt_time(other["min"]), fmt_time(other["median"]),
                    fmt_ratio(mine["median"] / other["median"]),
                    fmt_ratio(mine["min"] / other["min"])]
        rows.append(row)
    info["load_average_after"] = os.getloadavg()
    text = (f"{machine_line(info)}; load avg after {info['load_average_after'][0]:.2f}\n\n"
            f"Command: `python -m benchmarks.bench_c_calls"
            + (f" --against {args.against}" if args.against else "")
            + f" --rounds {rounds}` (CPU time of the calling thread per call over {rounds} "
            "interleaved rounds; ratio = this tree / the other)\n\n"
            + markdown_table(header, rows))
    print(text)
    name = "c_calls_quick" if args.quick else "c_calls"
    paths = write_results(name, {"machine": info, "trees": trees, "samples": samples,
                                 "stats": stats}, text)
    print("\n".join(paths))
    return 0


if __name__ == "__main__":
    sys.exit(main())
