"""The C kernel at its limit (issue 17): raw arrays -> polygon, the tracer's pricing, the
exact-margin check.

    LD_LIBRARY_PATH=<site-packages>/cmeel.prefix/lib PYTHONPATH=. \
        python -m benchmarks.bench_kernel [--quick] [--part build,pricing,check] [--baseline SO]

build: raw float64 arrays (points, normals, mu) -> model -> polygon, the ContactSet inside
the clock: ``build_from_arrays`` (one C call) and the general ``ContactSet`` +
``build_model``, against hpp's one-shot DLP (setNewContacts from the same raw arrays + one
LP at a CoM, after an untimed decoy stance on the same object: see bench_pp.Hpp) and
hpp's PP build, on held-out stances (bipeds, 4 contacts) with 4/8/16/32/64 generators.
Cold: per repeat each task runs once, all tasks in a fresh random order (each build
follows other work); warm: 3 back-to-back calls per sample (3 x repeats samples).
"After a decoy": ours in hpp's DLP protocol, the timed build right after an untimed one
of the decoy stance (hpp's one-shot DLP is timed right after its decoy's setNewContacts +
LP, which leaves its code and data in cache; a cold build of ours follows whatever task
came before, e.g. hpp's PP build, after which the same call costs ~2-4x more). qf in
the paper's Table I protocol: one cold build per quasi-flat stance, interleaved with pp's.
Medians per stance, then the median over stances of the per-stance ratios.

pricing: one C trace (``_kernel.trace`` from (1, 0)) of pp's system on held-out stances
(examples.random_stance, seed 170017: bipeds and 4 contacts, and the flat biped) with
4/8/16/32/64 generators; ns per column per pivot = the trace's time / (pivots x columns),
pivots counted as the kernel counts them (phase 1 included). Medians over 31 short
samples (2-5 calls each: a sample another process preempts is an outlier the median
drops), then over stances. The time is the whole call, so the figure also spreads over
the columns what does not grow with them: the call itself (a 1 x 1 trace, ~0.7 us) and
each pivot's fixed work (ratio test, basis update, vertex, refactorization, phase 1); a
least-squares split of the times into per call + per pivot + per column-pivot is printed
under the table. ``--baseline FILE`` (another build's ``_kernel`` extension, e.g. main's)
times that build alternately with ours on every system in the same run, after checking
that both trace it bit for bit alike.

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
import time

import numpy as np

from benchmarks.common import (machine, machine_line, markdown_table, median, paused_gc, time_call,
                               write_results)
from robust_equilibrium_ros import _kernel
from robust_equilibrium_ros.examples import random_stance
from robust_equilibrium_ros.polygon import SupportPolygon
from robust_equilibrium_ros.tracing import PIVOTS_PER_COLUMN, SupportSystem, trace_system
from benchmarks.bench_pp import Hpp, as_decoy, flat_biped
from benchmarks.hpp_reference import load_hpp
from robust_equilibrium_ros import ContactSet, build_from_arrays, build_model
from robust_equilibrium_ros.examples import FRICTION, MASS, random_coms

SEED = 170017
GENERATORS = (4, 8, 16, 32, 64)
EDGES = (4, 8, 16, 34, 64, 128)
BATCHES = (1, 100, 10_000)
PRICING_TARGET = 3e-9
CHECK_TARGETS = ((34, 30e-9), (128, 50e-9))


def held_out(contacts, count, max_tilt=None):
    if contacts is None:
        return [flat_biped()]
    if max_tilt is not None:
        rng = np.random.default_rng([SEED, contacts, 1])
        return [random_stance(rng, contacts, max_tilt=max_tilt) for _ in range(count)]
    rng = np.random.default_rng([SEED, contacts])
    return [random_stance(rng, contacts) for _ in range(count)]


def timed(function):
    with paused_gc():
        started = time.perf_counter()
        function()
        return time.perf_counter() - started


BUILD_TARGET, PP64_TARGET, QF_TARGET = 0.25, 0.02, 50e-6


def measure_build_stance(stance, hpp, rng, repeats, method="pp"):
    """Cold and warm medians [s] of one stance's tasks (see the module docstring)."""
    points = np.ascontiguousarray(stance.points)
    normals = np.ascontiguousarray(stance.normals)
    mu = float(stance.friction[0])
    com = random_coms(rng, stance, 1)[0]
    decoy = as_decoy(held_out(2, 1)[0], com)
    gens = (8,) if method == "qf" else GENERATORS

    def direct(m):
        return lambda: build_from_arrays(points, normals, mu, MASS, None, 9.81, method,
                                         m).support_polygon()

    def general(m):
        return lambda: build_model(ContactSet(points, normals, friction=mu, mass=MASS),
                                   method, m).support_polygon()

    def after_decoy(m):
        # hpp's DLP protocol for ours: the untimed decoy stance first, through the same
        # call, then the timed build (what that protocol keeps warm, it keeps warm here)
        def run():
            build_from_arrays(decoy[0], decoy[1], decoy[2], MASS, None, 9.81, method,
                              m).support_polygon()
            return timed(direct(m))
        return run

    tasks = {("direct", m): direct(m) for m in gens}
    if method == "pp":
        tasks.update({("decoy", m): after_decoy(m) for m in gens})
    tasks.update({("general", m): general(m) for m in (8,)})
    if method == "qf":
        tasks[("direct_pp", 8)] = lambda: build_from_arrays(points, normals, mu, MASS, None,
                                                            9.81, "pp", 8).support_polygon()
    if hpp is not None and method == "pp":
        arrays = (points, normals, mu)
        for m in gens:
            tasks[("hpp_dlp", m)] = (lambda m=m: hpp.one_shot_dlp(arrays, m, com, decoy)[0])
        for m in (4, 8):
            tasks[("hpp_pp", m)] = (lambda m=m: hpp.pp_build(stance, m))
    cold = {task: [] for task in tasks}
    names = list(tasks)
    for _ in range(repeats):
        for index in rng.permutation(len(names)):
            task = names[index]
            result = tasks[task]() if task[0] in ("hpp_dlp", "hpp_pp", "decoy") else None
            cold[task].append(result if result is not None else timed(tasks[task]))
    out = {f"cold_{kind}_{m}": median(v) for (kind, m), v in cold.items()}
    for (kind, m), function in tasks.items():
        if kind in ("direct", "general"):
            out[f"warm_{kind}_{m}"] = median(time_call(function, 3) for _ in range(3 * repeats))
    return out


def measure_build(quick):
    hpp_module = load_hpp()
    hpp = Hpp(hpp_module) if hpp_module is not None else None
    rng = np.random.default_rng(SEED + 1)
    count, repeats = (3, 5) if quick else (8, 11)
    data, rows = {}, []
    for key, contacts, label in (("2", 2, "biped"), ("4", 4, "4 contacts"),
                                 ("flat", None, "flat biped")):
        per_stance = [measure_build_stance(st, hpp, rng, repeats)
                      for st in held_out(contacts, count)]
        entry = {name: median(r[name] for r in per_stance) for name in per_stance[0]}
        for m in GENERATORS:
            entry[f"ratio_dlp_{m}"] = median(r[f"cold_direct_{m}"] / r[f"cold_hpp_dlp_{m}"]
                                             for r in per_stance) if hpp else float("nan")
            entry[f"ratio_decoy_dlp_{m}"] = median(
                r[f"cold_decoy_{m}"] / r[f"cold_hpp_dlp_{m}"]
                for r in per_stance) if hpp else float("nan")
        entry["ratio_pp64_hpp_pp8"] = median(r["cold_direct_64"] / r["cold_hpp_pp_8"]
                                             for r in per_stance) if hpp else float("nan")
        data[key] = entry
        for m in GENERATORS:
            targeted = m == 8 or key in ("2", "flat")
            ratio = entry[f"ratio_dlp_{m}"]
            rows.append([label, m, fmt_us(entry[f"cold_direct_{m}"]),
                         fmt_us(entry[f"cold_decoy_{m}"]),
                         fmt_us(entry[f"warm_direct_{m}"]),
                         fmt_us(entry.get(f"cold_general_{m}")),
                         fmt_us(entry.get(f"cold_hpp_dlp_{m}")), f"{ratio:.2f}x",
                         ("met" if ratio <= BUILD_TARGET else "missed") if targeted else "-",
                         f"{entry[f'ratio_decoy_dlp_{m}']:.2f}x"])
    table = markdown_table(["stances", "m", "one C call, cold", "after a decoy", "warm",
                            "ContactSet + build_model, cold", "hpp one-shot DLP, cold",
                            "ratio to DLP", "<= 0.25x", "after a decoy / DLP"], rows)
    rows64 = [[label, fmt_us(data[key]["cold_direct_64"]),
               fmt_us(data[key].get("cold_hpp_pp_8")),
               f"{data[key]['ratio_pp64_hpp_pp8']:.3f}x",
               "met" if data[key]["ratio_pp64_hpp_pp8"] <= PP64_TARGET else "missed"]
              for key, label in (("2", "biped"), ("4", "4 contacts"), ("flat", "flat biped"))]
    table64 = markdown_table(["stances", "pp x 64, one C call", "hpp PP build x 8",
                              "ratio", "<= 0.02x"], rows64)
    qf_rows, qf = [], {}
    for key, contacts, label in (("2", 2, "quasi-flat biped"), ("4", 4, "quasi-flat 4 contacts"),
                                 ("flat", None, "flat biped")):
        stances = held_out(contacts, count, max_tilt=0.9 * np.arctan(FRICTION))
        per_stance = [measure_build_stance(st, None, rng, repeats, "qf") for st in stances]
        qf[key] = {name: median(r[name] for r in per_stance) for name in per_stance[0]}
        cold = qf[key]["cold_direct_8"]
        qf_rows.append([label, fmt_us(cold), fmt_us(qf[key]["warm_direct_8"]),
                        fmt_us(qf[key]["cold_general_8"]), "met" if cold <= QF_TARGET
                        else "missed"])
    data["qf"] = qf
    qf_table = markdown_table(["stances", "qf one C call, cold (Table I)", "warm",
                               "ContactSet + build_model, cold", "<= 50 us"], qf_rows)
    return data, table, table64, qf_table


def fmt_us(seconds):
    return "n/a" if seconds is None or not np.isfinite(seconds) else f"{seconds * 1e6:.1f} us"


def load_baseline_kernel(path):
    """Another build's ``_kernel`` extension (e.g. main's), as a second module in this
    process: a copy of the file under another name, so that the dynamic loader maps it apart
    from ours (its init function is the same ``PyInit__kernel``)."""
    import importlib.machinery
    import importlib.util
    import shutil
    import tempfile
    copy = os.path.join(tempfile.mkdtemp(prefix="baseline_kernel_"), os.path.basename(path))
    shutil.copy(path, copy)
    loader = importlib.machinery.ExtensionFileLoader("baseline._kernel", copy)
    spec = importlib.util.spec_from_file_location("baseline._kernel", copy, loader=loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


def trace_cost(system, repeats, loops, baseline=None):
    """Median seconds of one ``_kernel.trace`` of the system, pivots, passes, status; with a
    baseline kernel, its median too, timed alternately with ours (same samples, same load),
    after checking that both give the same answer, bit for bit."""
    max_pivots = PIVOTS_PER_COLUMN * (system.M.shape[1] + system.M.shape[0]) + 100
    args = (system.M, system.L, system.b, 1.0, 0.0, max_pivots)
    answer = _kernel.trace(*args)
    status, _, _, pivots, passes = answer
    ours, theirs = [], []
    if baseline is not None and baseline.trace(*args) != answer:
        raise AssertionError("the baseline kernel traces this system differently")
    for _ in range(repeats):
        ours.append(time_call(lambda: _kernel.trace(*args), loops))
        if baseline is not None:
            theirs.append(time_call(lambda: baseline.trace(*args), loops))
    return median(ours), pivots, passes, status, (median(theirs) if theirs else None)


def entry_cost(kernel, repeats):
    """Median seconds of ``_kernel.trace`` on a 1 x 1 system (one phase-1 pivot, a point):
    what a call costs whatever the system, the Python entry (argument checks, buffer views,
    the answer's objects) and the trace's set-up."""
    args = (np.ones((1, 1)), np.zeros((2, 1)), np.ones(1), 1.0, 0.0, 100)
    return median(time_call(lambda: kernel.trace(*args), 20) for _ in range(repeats))


def cost_split(samples, entry):
    """Least-squares split of the trace times [s] less the entry cost (a 1 x 1 trace,
    entry_cost) into per pivot x pivots + per column-pivot x pivots x columns, weighted by
    1 / time, over samples of (seconds, pivots, columns): the fixed costs of a pivot that the
    ns per column per pivot spreads over the columns (ratio test, basis update, vertex,
    event, refactorization, phase 1) and the part that grows with the columns (the pricing
    pass and the rank-one update of the reduced costs)."""
    t = np.array([x[0] for x in samples])
    pivots = np.array([x[1] for x in samples], float)
    columns = np.array([x[2] for x in samples], float)
    design = np.stack([pivots, pivots * columns], 1) / t[:, None]
    coefficients, *_ = np.linalg.lstsq(design, (t - entry) / t, rcond=None)
    residual = design @ coefficients - (t - entry) / t
    return {"entry_us": entry * 1e6, "per_pivot_ns": coefficients[0] * 1e9,
            "per_column_pivot_ns": coefficients[1] * 1e9,
            "rms_relative_residual": float(np.sqrt(np.mean(residual ** 2)))}


def measure_pricing(quick, baseline=None):
    rows, data, samples, base_samples = [], {}, [], []
    count, repeats = (3, 7) if quick else (10, 31)
    for key, contacts, label in (("2", 2, "biped"), ("4", 4, "4 contacts"),
                                 ("flat", None, "flat biped")):
        stances = held_out(contacts, count)
        for m in GENERATORS:
            per, secs, pivots, columns, passes, base_per = [], [], [], [], [], []
            for stance in stances:
                try:
                    system = SupportSystem.of_stance(stance, m, 0.0)
                    trace_system(system)
                except Exception:          # an empty region: nothing to trace
                    continue
                seconds, p, q, status, base = trace_cost(system, repeats,
                                                         5 if m <= 16 else 2, baseline)
                if status < 0 or p == 0:
                    continue
                n = system.M.shape[1]
                per.append(seconds / (p * n))
                secs.append(seconds)
                pivots.append(p)
                passes.append(q)
                columns.append(n)
                samples.append((seconds, p, n))
                if base is not None:
                    base_per.append(base / (p * n))
                    base_samples.append((base, p, n))
            entry = {"ns_per_column_pivot": median(per) * 1e9, "trace_us": median(secs) * 1e6,
                     "pivots": median(pivots), "passes": median(passes),
                     "columns": median(columns), "stances": len(per)}
            row = [label, m, f"{entry['columns']:.0f}", f"{entry['pivots']:.0f}",
                   f"{entry['passes']:.0f}", f"{entry['trace_us']:.1f} us",
                   f"{entry['ns_per_column_pivot']:.2f} ns",
                   "met" if median(per) <= PRICING_TARGET else "missed"]
            if baseline is not None:
                entry["baseline_ns_per_column_pivot"] = median(base_per) * 1e9
                entry["ratio_to_baseline"] = median(a / b for a, b in zip(per, base_per))
                row += [f"{entry['baseline_ns_per_column_pivot']:.2f} ns",
                        f"{entry['ratio_to_baseline']:.3f}x"]
            data[f"{key}_{m}"] = entry
            rows.append(row)
    header = ["stances", "m", "columns", "pivots", "passes", "C trace",
              "ns / column / pivot", "<= 3 ns"]
    if baseline is not None:
        header += ["baseline, same run", "ratio"]
    table = markdown_table(header, rows)
    data["split"] = cost_split(samples, entry_cost(_kernel, repeats))
    lines = [table, "", split_line("This build", data["split"])]
    if baseline is not None:
        data["baseline_split"] = cost_split(base_samples, entry_cost(baseline, repeats))
        lines += ["", split_line("Baseline", data["baseline_split"])]
    return data, "\n".join(lines)


def split_line(name, split):
    """The cost split in words, with what the fixed part per pivot alone amounts to in ns
    per column per pivot at 32 columns (a biped x 4) and at 64."""
    return (f"{name}: trace time ~ {split['entry_us']:.2f} us per call (a 1 x 1 trace: the "
            f"Python entry and set-up) + {split['per_pivot_ns']:.1f} ns per pivot + "
            f"{split['per_column_pivot_ns']:.2f} ns per column per pivot (least squares over "
            f"every stance and m, rms relative residual {split['rms_relative_residual']:.2f}); "
            f"the fixed part per pivot alone is {split['per_pivot_ns'] / 32:.2f} ns per column "
            f"per pivot at 32 columns (biped x 4), {split['per_pivot_ns'] / 64:.2f} at 64.")


def regular_polygon(edges, rng):
    angles = rng.uniform(0, 2 * np.pi) + 2 * np.pi * np.arange(edges) / edges
    radius = rng.uniform(0.1, 0.4)
    vertices = radius * np.column_stack([np.cos(angles), np.sin(angles)])
    return SupportPolygon.from_chain(vertices + rng.uniform(-0.2, 0.2, 2))


def batch_around(polygon, n, rng):
    low, high = polygon.vertices.min(axis=0), polygon.vertices.max(axis=0)
    middle, half = 0.5 * (low + high), 0.75 * (high - low)
    return np.ascontiguousarray(rng.uniform(middle - half, middle + half, size=(n, 2)))


def check_cost(polygon, rng, repeats):
    """Per CoM [s] at each batch size (medians over repeats), and the fastest repeat at
    10^4 ("best": what the machine does between other agents' work)."""
    out = {}
    for n in BATCHES:
        points = batch_around(polygon, n, rng)
        # short samples (~0.5 ms), many of them: on a shared machine a sample that another
        # process preempts is an outlier the median ignores
        loops = {1: 300, 100: 50, 10_000: 2}[n]
        samples = [time_call(lambda: polygon.signed_distance(points), loops) / n
                   for _ in range(repeats)]
        out[n] = median(samples)
        if n == BATCHES[-1]:
            out["best"] = min(samples)
    return out


def measure_check(quick):
    rng = np.random.default_rng(SEED)
    repeats = 7 if quick else 31
    rows, data = [], {}
    for edges in EDGES:
        samples = [check_cost(regular_polygon(edges, rng), rng, repeats)
                   for _ in range(3 if quick else 5)]
        entry = {str(n): median(s[n] for s in samples) * 1e9 for n in BATCHES}
        entry["best"] = median(s["best"] for s in samples) * 1e9
        data[f"regular_{edges}"] = entry
        target = next(t for e, t in CHECK_TARGETS if edges <= e)
        rows.append([f"regular, {edges} edges", *(f"{entry[str(n)]:.1f} ns" for n in BATCHES),
                     f"{entry['best']:.1f} ns", f"{target * 1e9:.0f} ns",
                     "met" if entry["10000"] <= target * 1e9 else "missed"])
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
            entry["best"] = median(s["best"] for s in samples) * 1e9
            entry["edges"] = [int(min(sizes)), int(max(sizes))]
            data[f"pp_{contacts}_{m}"] = entry
            target = next((t for e, t in CHECK_TARGETS if max(sizes) <= e), float("nan"))
            rows.append([f"pp {label} x {m} ({min(sizes)}-{max(sizes)} edges)",
                         *(f"{entry[str(n)]:.1f} ns" for n in BATCHES),
                         f"{entry['best']:.1f} ns",
                         f"{target * 1e9:.0f} ns" if np.isfinite(target) else "none (> 128 edges)",
                         ("met" if entry["10000"] <= target * 1e9 else "missed")
                         if np.isfinite(target) else "-"])
    table = markdown_table(["polygon", "n=1 per call", "n=100 per CoM", "n=10^4 per CoM",
                            "n=10^4, fastest repeat", "target at 10^4", "met (median)"],
                           rows)
    return data, table


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--part", default="build,pricing,check")
    parser.add_argument("--baseline", default=None,
                        help="another build's _kernel extension file (e.g. main's): the "
                             "pricing part times it alternately with ours in this run")
    args = parser.parse_args(argv)
    info = machine()
    title = "# C kernel: raw arrays -> polygon, pricing, exact-margin check"
    data, lines = {"machine": info}, [title, "",
                                      machine_line(info), "",
                                      "Command: `" + " ".join(["python -m benchmarks.bench_kernel",
                                                               *(argv or sys.argv[1:])]) + "`",
                                      ""]
    parts = args.part.split(",")
    data["load_before"] = os.getloadavg()
    if "build" in parts:
        data["build"], table, table64, qf_table = measure_build(args.quick)
        lines += ["## Raw arrays -> polygon, ContactSet inside the clock", "", table, "",
                  "64 generators against hpp's PP build at 8:", "", table64, "",
                  "## qf build (Table I protocol: one cold build per stance, interleaved "
                  "with pp)", "", qf_table, ""]
        print(table, table64, qf_table, sep="\n\n")
    if "pricing" in parts:
        baseline = load_baseline_kernel(args.baseline) if args.baseline else None
        data["pricing"], table = measure_pricing(args.quick, baseline)
        lines += ["## Tracer pricing", "", table, ""]
        print(table)
    if "check" in parts:
        data["check"], table = measure_check(args.quick)
        lines += ["## Exact-margin check (SupportPolygon.signed_distance)", "", table, ""]
        print(table)
    data["load_after"] = os.getloadavg()
    lines.append(f"Load average (1 min) before {data['load_before'][0]:.2f}, after "
                 f"{data['load_after'][0]:.2f}")
    name = "kernel" if set(parts) >= {"build", "pricing", "check"} else \
        "kernel_" + "_".join(parts)
    paths = write_results(name + ("_quick" if args.quick else ""), data, "\n".join(lines))
    print("\n".join(paths))


if __name__ == "__main__":
    main()
