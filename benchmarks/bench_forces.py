#!/usr/bin/env python3
"""Issue 19's measurements: contact_forces and force_margin, side by side with hpp's DLP
(``computeEquilibriumRobustness``) on the same CoMs, in one run.

    .venv/bin/python -m benchmarks.bench_forces [--stances 5] [--coms 40] [--quick]
    (make bench runs it with LD_LIBRARY_PATH set for hpp-centroidal-dynamics)

Kinds: the flat biped of ``examples.biped_stance`` (default tangents, so hpp's generators
are ours), random bipeds (2 rectangles, 8 points) and random 4-contact stances (16 points)
of ``examples.random_stance``, with m = 8 and m = 64 generators; ``--stances`` stances per
random kind, seeds default_rng([SEED, contacts, index]). emax = 0 (hpp's DLP has none).
CoMs: ``random_coms``; contact_forces and hpp's DLP are timed on the CoMs that pp accepts
(forces exist), force_margin and the DLP on all of them.

Per stance, GC paused in the timed regions, each call timed alone (perf_counter), medians:
- contact_forces cold: the first call on a freshly built pp model (model build untimed:
  the call includes the pp verdict, the QP objects' set-up and the solve), the median
  over COLD_MODELS = 5 new models per stance;
- contact_forces warm: the following calls, each on the next CoM (the C QP warm-started
  from the previous CoM's active faces); "repeat": the same CoM again; "path":
  20 CoMs 1 mm apart on a line from a balanced one (a controller's sequence);
- hpp DLP: one ``computeEquilibriumRobustness`` per CoM, in the same CoM order, on an
  Equilibrium whose setNewContacts(DLP) ran before (qpOASES warm-starts from the last LP);
- force_margin per CoM: n = 1: one call per CoM on 40 successive CoMs (after an untimed
  first call: HiGHS's solve that gives the kernel its basis; that first call is reported
  apart, model build included); n = 100, 10^4: ``model.force_margin(coms[:n]) / n`` after
  an untimed one-CoM call (10^4: the first stance of each kind only).
Ratios = ours / hpp's DLP per call, median over stances of the per-stance ratios.
Targets (issue 19): contact_forces <= 1.0x hpp's DLP per call; force_margin <= 0.2x.
Writes benchmarks/results/forces.{json,md} (--quick: forces_quick.*, not kept in git).
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np

from benchmarks.common import (fmt_ratio, fmt_time, machine, machine_line, markdown_table, median,
                               paused_gc, write_results)
from benchmarks.hpp_reference import HppEquilibrium, load_hpp
from benchmarks import hpp_reference
from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.examples import biped_stance, random_coms, random_stance

SEED = 190019
GENERATORS = (8, 64)
BATCHES = (1, 100, 10_000)
COLD_MODELS = 5


def kinds(stances: int):
    points, normals, _ = biped_stance()
    yield "flat biped (examples.biped_stance)", [ContactSet(points, normals)]
    for contacts, label in ((2, "biped (2 contacts, 8 points)"), (4, "4 contacts (16 points)")):
        yield label, [random_stance(np.random.default_rng([SEED, contacts, i]), contacts)
                      for i in range(stances)]


def timed(call):
    with paused_gc():
        started = time.perf_counter()
        value = call()
        return time.perf_counter() - started, value


def measure_stance(stance, m: int, coms_count: int, rng, hpp_ok: bool, big_batch: bool):
    coms = random_coms(rng, stance, max(coms_count, 100))
    model = build_model(stance, "pp", m)
    inside = coms[model.check(coms).equilibrium][:coms_count]
    row = {"balanced_coms": int(inside.shape[0])}
    if inside.shape[0]:
        # cold: the first call on each of COLD_MODELS new models (built untimed), median
        # (one sample per stance was at the mercy of the shared machine's preemptions)
        cold = []
        for _ in range(COLD_MODELS):
            new = build_model(stance, "pp", m)
            cold.append(timed(lambda: new.contact_forces(inside[0]))[0])
        row["forces_cold"] = median(cold)
        fresh = build_model(stance, "pp", m)
        fresh.contact_forces(inside[0])
        warm = [timed(lambda c=c: fresh.contact_forces(c))[0] for c in inside[1:]]
        row["forces_warm"] = median(warm)
        row["forces_repeat"] = median([timed(lambda: fresh.contact_forces(inside[-1]))[0]
                                       for _ in range(5)])
        # a controller's use: CoMs 1 mm apart on a line from a balanced CoM
        start = inside[0]
        heading = rng.uniform(-np.pi, np.pi)
        step = 1e-3 * np.array([np.cos(heading), np.sin(heading), 0.0])
        path = [start + i * step for i in range(20)]
        path_times = []
        for com in path:
            seconds, forces = timed(lambda c=com: fresh.contact_forces(c))
            if forces is None:
                break
            path_times.append(seconds)
        row["forces_path"] = median(path_times[1:]) if len(path_times) > 2 else None
        qp = fresh._forces.qp
        row["qp_paths"] = {"c_qp": qp.c_solves, "proxqp": qp.proxqp_solves,
                           "highs_fallback": qp.fallbacks}
    if hpp_ok:
        reference = HppEquilibrium(stance, m, "DLP")
        for c in coms[:3]:
            reference.robustness(c)                      # qpOASES's first solves untimed
        if inside.shape[0]:
            row["dlp_on_balanced"] = median([timed(lambda c=c: reference.robustness(c))[0]
                                             for c in inside])
        row["dlp_all"] = median([timed(lambda c=c: reference.robustness(c))[0]
                                 for c in coms[:100]])
    margins = {}
    single = build_model(stance, "pp", m)
    single.force_margin(coms[:1])              # HiGHS's first solve (the basis) untimed
    margins[1] = median([timed(lambda c=c: single.force_margin(c[None]))[0]
                         for c in coms[1:41]])
    row["margin_first_call"], _ = timed(lambda: build_model(stance, "pp", m)
                                        .force_margin(coms[:1]))
    for n in BATCHES[1:]:
        if n > 100 and not big_batch:
            continue
        batch = coms[:n] if n <= coms.shape[0] else random_coms(rng, stance, n)
        margin_model = build_model(stance, "pp", m)
        margin_model.force_margin(batch[:1])                    # the LP's set-up untimed
        seconds, _ = timed(lambda: margin_model.force_margin(batch))
        margins[n] = seconds / n
    row["margin_per_com"] = margins
    return row


def ratio(a, b):
    return a / b if a is not None and b and np.isfinite(a) and np.isfinite(b) else float("nan")


def summarize(label, m, rows):
    def med(key, sub=None):
        values = [(r[key] if sub is None else r[key].get(sub)) for r in rows if key in r]
        return median([v for v in values if v is not None])

    def med_ratio(key, ref, sub=None):
        values = []
        for r in rows:
            if key in r and ref in r:
                value = r[key] if sub is None else r[key].get(sub)
                if value is not None:
                    values.append(ratio(value, r[ref]))
        return median(values)

    return {"kind": label, "m": m, "stances": len(rows),
            "balanced_coms": sum(r["balanced_coms"] for r in rows),
            "forces_cold": med("forces_cold"), "forces_warm": med("forces_warm"),
            "forces_repeat": med("forces_repeat"), "forces_path": med("forces_path"),
            "dlp_on_balanced": med("dlp_on_balanced"), "dlp_all": med("dlp_all"),
            "cold_vs_dlp": med_ratio("forces_cold", "dlp_on_balanced"),
            "warm_vs_dlp": med_ratio("forces_warm", "dlp_on_balanced"),
            "repeat_vs_dlp": med_ratio("forces_repeat", "dlp_on_balanced"),
            "path_vs_dlp": med_ratio("forces_path", "dlp_on_balanced"),
            "margin": {n: med("margin_per_com", n) for n in BATCHES},
            "margin_first_call": med("margin_first_call"),
            "margin_vs_dlp": {n: med_ratio("margin_per_com", "dlp_all", n) for n in BATCHES},
            "qp_paths": {path: int(sum(r.get("qp_paths", {}).get(path, 0) for r in rows))
                         for path in ("c_qp", "proxqp", "highs_fallback")}}


def verdict(value, target):
    if not np.isfinite(value):
        return "n/a"
    return "met" if value <= target else "**not met**"


def report(summaries, info, hpp_message, args) -> str:
    lines = ["# Contact forces and force margins (issue 19)", "",
             f"Command: `python -m benchmarks.bench_forces --stances {args.stances} "
             f"--coms {args.coms}{' --quick' if args.quick else ''}`", "",
             f"Machine: {machine_line(info)}.", ""]
    if hpp_message:
        lines += [f"hpp: {hpp_message}", ""]
    header = ["stance", "m", "stances", "balanced CoMs", "forces cold", "forces warm",
              "forces on a 1 mm path", "forces repeat", "hpp DLP /call", "warm / DLP (<= 1.0)",
              "cold / DLP", "path / DLP", "QP paths (C QP / proxqp / HiGHS)"]
    rows = []
    for s in summaries:
        paths = s["qp_paths"]
        rows.append([s["kind"], s["m"], s["stances"], s["balanced_coms"],
                     fmt_time(s["forces_cold"]), fmt_time(s["forces_warm"]),
                     fmt_time(s["forces_path"]), fmt_time(s["forces_repeat"]),
                     fmt_time(s["dlp_on_balanced"]), fmt_ratio(s["warm_vs_dlp"]),
                     fmt_ratio(s["cold_vs_dlp"]), fmt_ratio(s["path_vs_dlp"]),
                     f"{paths['c_qp']} / {paths['proxqp']} / {paths['highs_fallback']}"])
    lines += ["## contact_forces", "", markdown_table(header, rows), ""]
    header = ["stance", "m", "first call (new model)", "n=1 /CoM", "n=100 /CoM",
              "n=10^4 /CoM", "hpp DLP /call", "n=1 / DLP", "n=100 / DLP", "n=10^4 / DLP"]
    rows = []
    for s in summaries:
        margin, ratios = s["margin"], s["margin_vs_dlp"]
        rows.append([s["kind"], s["m"], fmt_time(s["margin_first_call"])]
                    + [fmt_time(margin[n]) for n in BATCHES]
                    + [fmt_time(s["dlp_all"])] + [fmt_ratio(ratios[n]) for n in BATCHES])
    lines += ["## force_margin", "", markdown_table(header, rows), ""]
    header = ["target", "stance", "m", "ratio", "verdict"]
    rows = []
    for s in summaries:
        rows.append(["contact_forces warm <= 1.0x DLP", s["kind"], s["m"],
                     fmt_ratio(s["warm_vs_dlp"]), verdict(s["warm_vs_dlp"], 1.0)])
        rows.append(["contact_forces cold <= 1.0x DLP", s["kind"], s["m"],
                     fmt_ratio(s["cold_vs_dlp"]), verdict(s["cold_vs_dlp"], 1.0)])
        for n in BATCHES:
            value = s["margin_vs_dlp"][n]
            rows.append([f"force_margin n={n} <= 0.2x DLP", s["kind"], s["m"],
                         fmt_ratio(value), verdict(value, 0.2)])
    lines += ["## Targets", "", markdown_table(header, rows), ""]
    lines += ["Each call is timed alone; medians per stance, then over stances (ratios: median "
              "of the per-stance ratios). contact_forces includes pp's verdict. "
              "'warm' = the next random CoM, the C QP starting from the previous CoM's "
              "active faces; 'repeat' = the same CoM again (its own active faces: no "
              "step); '1 mm path' = 20 CoMs 1 mm apart on a line from a balanced one (a "
              "controller's sequence; median of the calls after the first); 'cold' = the "
              "first call on a new model, median over 5 new models per stance (the faces' "
              "set-up, pp's first verdict, a QP from the equalities alone). QP paths: how "
              "all calls were answered, summed over stances (forces.ContactForceQP: the C "
              "QP, or its fallbacks proxqp and HiGHS)."]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--stances", type=int, default=5)
    parser.add_argument("--coms", type=int, default=40)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    if args.quick:
        args.stances, args.coms = 1, 5
    hpp_ok = load_hpp() is not None
    hpp_message = None if hpp_ok else hpp_reference.HPP_IMPORT_ERROR
    info = machine()
    load_before = list(os.getloadavg())
    summaries, raw = [], []
    rng = np.random.default_rng(SEED)
    for label, stances in kinds(args.stances):
        for m in GENERATORS:
            rows = []
            for index, stance in enumerate(stances):
                big = index == 0 and not args.quick
                rows.append(measure_stance(stance, m, args.coms, rng, hpp_ok, big))
            summaries.append(summarize(label, m, rows))
            raw.append({"kind": label, "m": m, "rows": rows})
            print(f"{label} m={m}: forces warm {fmt_time(summaries[-1]['forces_warm'])}, "
                  f"DLP {fmt_time(summaries[-1]['dlp_on_balanced'])}, margin n=100 "
                  f"{fmt_time(summaries[-1]['margin'][100])}", flush=True)
    info["load_average_before"] = load_before
    info["load_average"] = os.getloadavg()
    data = {"machine": info, "summaries": summaries, "raw": raw, "hpp": hpp_message}
    name = "forces_quick" if args.quick else "forces"
    paths = write_results(name, data, report(summaries, info, hpp_message, args))
    print("wrote", *paths)


if __name__ == "__main__":
    main()
