"""The C kernel at its limit (issue 17): the tracer's pricing, and the exact-margin check.

    PYTHONPATH=. python benchmarks/bench_kernel.py [--quick] [--part pricing,check]

pricing: one C trace (``_kernel.trace`` from (1, 0)) of pp's system on held-out stances
(examples.random_stance, seed 170017: bipeds and 4 contacts, and the flat biped) with
4/8/16/32/64 generators; ns per column per pivot = the trace's time / (pivots x columns),
pivots counted as the kernel counts them (phase 1 included). Medians over repeats of the
mean of back-to-back calls, then over stances.

check: ``SupportPolygon.signed_distance`` (the C kernel's exact margins, no Python model
around it) per CoM at 1, 100 and 10^4 CoMs, on polygons of 4..128 edges (regular polygons
with a random rotation, and the held-out stances' pp polygons), CoMs drawn in the box
1.5 x the polygon's extent (about half outside).

Results: benchmarks/results/kernel.{md,json} (kernel_<part>* for one part, *_quick with --quick).
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np

import common  # noqa: F401  (sets sys.path)
from common import machine, machine_line, markdown_table, median, time_call, write_results
from robust_equilibrium_ros import _kernel
from robust_equilibrium_ros.examples import random_stance
from robust_equilibrium_ros.polygon import SupportPolygon
from robust_equilibrium_ros.tracing import PIVOTS_PER_COLUMN, SupportSystem, trace_system
from bench_pp import flat_biped

SEED = 170017
GENERATORS = (4, 8, 16, 32, 64)
EDGES = (4, 8, 16, 34, 64, 128)
BATCHES = (1, 100, 10_000)
PRICING_TARGET = 3e-9
CHECK_TARGETS = ((34, 30e-9), (128, 50e-9))


def held_out(contacts, count):
    if contacts is None:
        return [flat_biped()]
    rng = np.random.default_rng([SEED, contacts])
    return [random_stance(rng, contacts) for _ in range(count)]


def trace_cost(system, repeats, loops):
    max_pivots = PIVOTS_PER_COLUMN * (system.M.shape[1] + system.M.shape[0]) + 100
    args = (system.M, system.L, system.b, 1.0, 0.0, max_pivots)
    status, _, _, pivots, passes = _kernel.trace(*args)
    seconds = median(time_call(lambda: _kernel.trace(*args), loops) for _ in range(repeats))
    return seconds, pivots, passes, status


def measure_pricing(quick):
    rows, data = [], {}
    count, repeats = (3, 5) if quick else (10, 15)
    for key, contacts, label in (("2", 2, "biped"), ("4", 4, "4 contacts"),
                                 ("flat", None, "flat biped")):
        stances = held_out(contacts, count)
        for m in GENERATORS:
            per, secs, pivots, columns, passes = [], [], [], [], []
            for stance in stances:
                try:
                    system = SupportSystem.of_stance(stance, m, 0.0)
                    trace_system(system)
                except Exception:          # an empty region: nothing to trace
                    continue
                seconds, p, q, status = trace_cost(system, repeats, 20 if m <= 16 else 5)
                if status < 0 or p == 0:
                    continue
                n = system.M.shape[1]
                per.append(seconds / (p * n))
                secs.append(seconds)
                pivots.append(p)
                passes.append(q)
                columns.append(n)
            entry = {"ns_per_column_pivot": median(per) * 1e9, "trace_us": median(secs) * 1e6,
                     "pivots": median(pivots), "passes": median(passes),
                     "columns": median(columns), "stances": len(per)}
            data[f"{key}_{m}"] = entry
            rows.append([label, m, f"{entry['columns']:.0f}", f"{entry['pivots']:.0f}",
                         f"{entry['passes']:.0f}", f"{entry['trace_us']:.1f} us",
                         f"{entry['ns_per_column_pivot']:.2f} ns",
                         "met" if median(per) <= PRICING_TARGET else "missed"])
    table = markdown_table(["stances", "m", "columns", "pivots", "passes", "C trace",
                            "ns / column / pivot", "<= 3 ns"], rows)
    return data, table


def regular_polygon(edges, rng):
    angles = rng.uniform(0, 2 * np.pi) + 2 * np.pi * np.arange(edges) / edges
    radius = rng.uniform(0.1, 0.4)
    vertices = radius * np.column_stack([np.cos(angles), np.sin(angles)])
    return SupportPolygon.from_ccw_vertices(vertices + rng.uniform(-0.2, 0.2, 2))


def batch_around(polygon, n, rng):
    low, high = polygon.vertices.min(axis=0), polygon.vertices.max(axis=0)
    middle, half = 0.5 * (low + high), 0.75 * (high - low)
    return np.ascontiguousarray(rng.uniform(middle - half, middle + half, size=(n, 2)))


def check_cost(polygon, rng, repeats):
    out = {}
    for n in BATCHES:
        points = batch_around(polygon, n, rng)
        loops = {1: 3000, 100: 1000, 10_000: 20}[n]
        out[n] = median(time_call(lambda: polygon.signed_distance(points), loops) / n
                        for _ in range(repeats))
    return out


def measure_check(quick):
    rng = np.random.default_rng(SEED)
    repeats = 5 if quick else 15
    rows, data = [], {}
    for edges in EDGES:
        samples = [check_cost(regular_polygon(edges, rng), rng, repeats)
                   for _ in range(3 if quick else 5)]
        entry = {str(n): median(s[n] for s in samples) * 1e9 for n in BATCHES}
        data[f"regular_{edges}"] = entry
        target = next(t for e, t in CHECK_TARGETS if edges <= e)
        rows.append([f"regular, {edges} edges", *(f"{entry[str(n)]:.1f} ns" for n in BATCHES),
                     f"{target * 1e9:.0f} ns", "met" if entry["10000"] <= target * 1e9
                     else "missed"])
    for contacts, label in ((2, "biped"), (4, "4 contacts")):
        for m in (8, 64):
            samples, sizes = [], []
            for stance in held_out(contacts, 3 if quick else 6):
                polygon = trace_system(SupportSystem.of_stance(stance, m, 0.0)).polygon
                if polygon.empty or not polygon.bounded:
                    continue
                samples.append(check_cost(polygon, rng, repeats))
                sizes.append(polygon.normals.shape[0])
            entry = {str(n): median(s[n] for s in samples) * 1e9 for n in BATCHES}
            entry["edges"] = [int(min(sizes)), int(max(sizes))]
            data[f"pp_{contacts}_{m}"] = entry
            target = next((t for e, t in CHECK_TARGETS if max(sizes) <= e), float("nan"))
            rows.append([f"pp {label} x {m} ({min(sizes)}-{max(sizes)} edges)",
                         *(f"{entry[str(n)]:.1f} ns" for n in BATCHES),
                         f"{target * 1e9:.0f} ns",
                         "met" if entry["10000"] <= target * 1e9 else "missed"])
    table = markdown_table(["polygon", "n=1 per call", "n=100 per CoM", "n=10^4 per CoM",
                            "target at 10^4", "met"], rows)
    return data, table


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--part", default="pricing,check")
    args = parser.parse_args(argv)
    info = machine()
    data, lines = {"machine": info}, ["# C kernel: pricing and exact-margin check", "",
                                      machine_line(info), "",
                                      "Command: `" + " ".join(["python",
                                                               "benchmarks/bench_kernel.py",
                                                               *(argv or sys.argv[1:])]) + "`",
                                      ""]
    parts = args.part.split(",")
    if "pricing" in parts:
        data["pricing"], table = measure_pricing(args.quick)
        lines += ["## Tracer pricing", "", table, ""]
        print(table)
    if "check" in parts:
        data["check"], table = measure_check(args.quick)
        lines += ["## Exact-margin check (SupportPolygon.signed_distance)", "", table, ""]
        print(table)
    data["load_after"] = os.getloadavg()
    lines.append(f"Load average after: {data['load_after'][0]:.2f}")
    name = "kernel" if set(parts) >= {"pricing", "check"} else "kernel_" + "_".join(parts)
    paths = write_results(name + ("_quick" if args.quick else ""), data, "\n".join(lines))
    print("\n".join(paths))


if __name__ == "__main__":
    main()
