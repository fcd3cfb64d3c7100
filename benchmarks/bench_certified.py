#!/usr/bin/env python3
"""Issue 9's measurements: certified answers for the true Coulomb cones, in one run.

    LD_LIBRARY_PATH=.venv/lib/python3.11/site-packages/cmeel.prefix/lib \\
        .venv/bin/python -m benchmarks.bench_certified [--stances 20] [--repeats 7]
        [--fn-stances 100] [--quick]

1. Build time per stance, interleaved (every repeat runs every task once in a fresh random
   order, GC paused in the timed regions), median per stance then over stances:
   - certified: ``build_model(stance, "pp", 8, linearization="certified", tolerance=t)``,
     t = 1 mm and 0.1 mm (the whole refinement; the model answers right after);
   - hpp PP, 8 generators: ``setNewContacts(..., EQUILIBRIUM_ALGORITHM_PP)`` on a reused
     Equilibrium object (hpp_reference.py), the authors' approximation;
   - our pp with 8 inner generators, for context.
   Stances: the flat biped of ``examples.biped_stance`` (default tangents), and
   ``--stances`` held-out random stances (``examples.random_stance``, plain) with 2 and 4
   rectangles; also the generators per cone the certified models used.
2. The paper's Table I question for the real friction: on ``--fn-stances`` random stances
   per contact count (2, 4; half plain, half emax 2 N), CoMs sampled near the true
   boundary (uniform in the band from 20 mm inside the certified inner polygon to 5 mm
   outside the certified outer one) and, separately, uniform in the protocol's CoM box.
   Truth: the conic reference (test/conic_reference.py, Clarabel, verified answers;
   unclear answers are left out and counted). False negatives (truly feasible, rejected)
   of pp with 4 and 8 inner generators and of certified 1 mm; optimistic answers (accepted,
   truly infeasible) of the same and, for contrast, of outer pyramids with 4 and 8.
Writes benchmarks/results/certified.{json,md}.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import time

import numpy as np

from benchmarks import hpp_reference
from benchmarks.common import (fmt_time, load_test_helper, machine, machine_line, markdown_table,
                               median, paused_gc, stances_of, write_results)
from benchmarks.hpp_reference import HppEquilibrium, load_hpp
from robust_equilibrium_ros import build_model
from robust_equilibrium_ros.examples import MASS, com_box, random_stance

conic_reference = load_test_helper("conic_reference")   # the tests' true-cone reference
FEASIBLE, INFEASIBLE = conic_reference.FEASIBLE, conic_reference.INFEASIBLE
ConicEquilibrium = conic_reference.ConicEquilibrium

SEED = 90316                       # held out: the tests use other seeds
TOLERANCES = (1e-3, 1e-4)
TARGET_RATIO = 1.0
KINDS = (("flat", None, "flat biped (examples.biped_stance)"),
         ("2", 2, "biped (2 random rectangles, 8 points)"),
         ("4", 4, "4 contacts (16 points)"))
BAND_INSIDE, BAND_OUTSIDE = 20e-3, 5e-3
FN_METHODS = (("inner4", "pp inner, 4 generators"), ("inner8", "pp inner, 8 generators"),
              ("certified", "certified, 1 mm"), ("outer4", "pp outer, 4 generators"),
              ("outer8", "pp outer, 8 generators"))


def uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True,
                              timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "n/a"


# ----------------------------------------------------------------------- build times
def certified_build(stance, tolerance, emax=0.0):
    with paused_gc():
        started = time.perf_counter()
        model = build_model(stance, "pp", 8, emax, linearization="certified",
                            tolerance=tolerance)
        elapsed = time.perf_counter() - started
    return elapsed, model


def pp_build(stance, generators):
    with paused_gc():
        started = time.perf_counter()
        build_model(stance, "pp", generators)
        return time.perf_counter() - started


def measure_stance(stance, repeats, order_rng, hpp_object):
    tasks = [("certified", t) for t in TOLERANCES] + [("pp8", None)]
    if hpp_object is not None:
        tasks.append(("hpp_pp8", None))
    times = {task: [] for task in tasks}
    stats, failed = {}, {}
    for _ in range(repeats):
        for index in order_rng.permutation(len(tasks)):
            task = tasks[index]
            if task in failed:
                continue
            kind, tolerance = task
            try:
                if kind == "certified":
                    elapsed, model = certified_build(stance, tolerance)
                    s = model.stats
                    stats[tolerance] = (s.generators_used, s.bound_achieved, s.tolerance_met,
                                        s.certify_rounds, s.pivots)
                elif kind == "pp8":
                    elapsed = pp_build(stance, 8)
                else:
                    with paused_gc():
                        elapsed = HppEquilibrium(stance, 8, "PP",
                                                 equilibrium=hpp_object).build_seconds
            except Exception as error:      # noqa: BLE001 - reported per stance
                failed[task] = f"{type(error).__name__}: {error}"
                continue
            times[task].append(elapsed)
    return {f"{k}{'' if t is None else f'_{t:g}'}": median(v) for (k, t), v in times.items()}, \
        stats, {f"{k}{'' if t is None else f'_{t:g}'}": e for (k, t), e in failed.items()}


def timing_section(args, hpp):
    order_rng = np.random.default_rng(SEED + 1)
    hpp_object = hpp.Equilibrium("bench_certified", MASS, 8) if hpp is not None else None
    out = {}
    for key, contacts, label in KINDS:
        rows, errors = [], []
        for number, stance in enumerate(stances_of(contacts, args.stances, SEED)):
            medians, stats, failed = measure_stance(stance, args.repeats, order_rng,
                                                    hpp_object)
            rows.append({"medians": medians, "stats": {f"{t:g}": v for t, v in stats.items()}})
            errors += [f"stance {number}, {task}: {error}" for task, error in failed.items()]
        summary = {}
        for task in rows[0]["medians"]:
            summary[task] = median([r["medians"].get(task) for r in rows])
        for tolerance in TOLERANCES:
            name = f"{tolerance:g}"
            used = [r["stats"][name][0] for r in rows if name in r["stats"]]
            met = [r["stats"][name][2] for r in rows if name in r["stats"]]
            bound = [r["stats"][name][1] for r in rows if name in r["stats"]]
            summary[f"generators_{name}"] = (median(used), float(np.max(used)) if used else None)
            summary[f"met_{name}"] = (int(sum(met)), len(met))
            summary[f"bound_max_{name}"] = float(np.max(bound)) if bound else None
            ratios = [r["medians"].get(f"certified_{name}") / r["medians"]["hpp_pp8"]
                      for r in rows if r["medians"].get("hpp_pp8")]
            summary[f"ratio_{name}_median_of_ratios"] = median(ratios)
            if summary.get("hpp_pp8"):
                summary[f"ratio_{name}"] = summary[f"certified_{name}"] / summary["hpp_pp8"]
        out[key] = {"label": label, "stances": len(rows), "summary": summary, "rows": rows,
                    "errors": errors}
        print(f"  {label}: certified 1 mm {fmt_time(summary.get('certified_0.001'))}, "
              f"0.1 mm {fmt_time(summary.get('certified_0.0001'))}, hpp PP8 "
              f"{fmt_time(summary.get('hpp_pp8'))}", flush=True)
    return out


# ------------------------------------------------------------- false negatives (Table I)
def band_coms(inner, outer, stance, rng, count):
    """Uniform in {c : at most BAND_INSIDE inside the inner polygon, at most BAND_OUTSIDE
    outside the outer one} (polygons only choose where to sample; truth is conic)."""
    if outer.empty:
        return np.zeros((0, 2))
    if outer.bounded:
        low = outer.vertices.min(axis=0) - 2 * BAND_OUTSIDE
        high = outer.vertices.max(axis=0) + 2 * BAND_OUTSIDE
    else:
        low, high = stance.points[:, :2].min(axis=0) - 1, stance.points[:, :2].max(axis=0) + 1
    candidates = rng.uniform(low, high, size=(40 * count + 2000, 2))
    keep = outer.signed_distance(candidates) >= -BAND_OUTSIDE
    if not inner.empty:
        keep &= inner.signed_distance(candidates) <= BAND_INSIDE
    return candidates[keep][:count]


def fn_section(args):
    out = {}
    for contacts in (2, 4):
        rng = np.random.default_rng([SEED, contacts, 2])
        tallies = {sample: {name: {"fn": 0, "optimistic": 0, "accepted": 0}
                            for name, _ in FN_METHODS} for sample in ("band", "uniform")}
        truth = {sample: {"feasible": 0, "infeasible": 0, "unclear": 0}
                 for sample in ("band", "uniform")}
        examples = []
        for number in range(args.fn_stances):
            stance = random_stance(rng, contacts)
            emax = 2.0 if number % 2 else 0.0
            certified = build_model(stance, "pp", 8, emax, linearization="certified",
                                    tolerance=1e-3)
            models = {"certified": certified}
            for m in (4, 8):
                models[f"inner{m}"] = build_model(stance, "pp", m, emax)
                models[f"outer{m}"] = build_model(stance, "pp", m, emax, linearization="outer")
            ref = ConicEquilibrium.of(stance, emax)
            low, high, z = com_box(stance)
            samples = {"band": band_coms(certified.support_polygon(), certified.certified.outer,
                                         stance, rng, args.band_coms),
                       "uniform": rng.uniform(low, high, size=(args.uniform_coms, 2))}
            for sample, coms in samples.items():
                if coms.shape[0] == 0:
                    continue
                verdicts = ref.verdicts(coms)
                xyz = np.column_stack([coms, np.full(len(coms), z)])
                for answer in (FEASIBLE, INFEASIBLE):
                    truth[sample][answer] += int(np.sum(verdicts == answer))
                truth[sample]["unclear"] += int(np.sum((verdicts != FEASIBLE)
                                                       & (verdicts != INFEASIBLE)))
                for name, _ in FN_METHODS:
                    accepted = models[name].check(xyz).equilibrium
                    t = tallies[sample][name]
                    t["accepted"] += int(accepted.sum())
                    t["fn"] += int(np.sum(~accepted & (verdicts == FEASIBLE)))
                    bad = accepted & (verdicts == INFEASIBLE)
                    t["optimistic"] += int(bad.sum())
                    if bad.any() and name in ("certified", "inner4", "inner8"):
                        examples.append({"contacts": contacts, "stance": number,
                                         "emax": emax, "method": name,
                                         "coms": coms[bad].tolist()})
        out[str(contacts)] = {"stances": args.fn_stances, "truth": truth, "tallies": tallies,
                              "unsafe_examples": examples}
        band = tallies["band"]
        print(f"  {contacts} contacts, band: FN inner4 {band['inner4']['fn']}, inner8 "
              f"{band['inner8']['fn']}, certified {band['certified']['fn']} of "
              f"{truth['band']['feasible']} feasible; optimistic certified "
              f"{band['certified']['optimistic']}, outer8 {band['outer8']['optimistic']}",
              flush=True)
    return out


# ----------------------------------------------------------------------- report
def pct(part, whole) -> str:
    return f"{100.0 * part / whole:.1f} %" if whole else "n/a"


def markdown(info, timing, fns, args, loads, elapsed) -> str:
    lines = ["# Certified cones (issue 9): build time and false negatives for the true cones",
             "", "Command: `python -m benchmarks.bench_certified"
             + (" --quick" if args.quick else "") + f" --stances {args.stances} --repeats "
             f"{args.repeats} --fn-stances {args.fn_stances}` (make bench sets LD_LIBRARY_PATH "
             "for hpp).", "", f"Machine: {machine_line(info)}; run took {elapsed:.0f} s.",
             f"Load (`uptime`): before `{loads[0]}`; after `{loads[1]}`.",
             f"libcdd in this process: {hpp_reference.loaded_cdd_library()}.", "",
             "## Build time per stance (medians per stance over interleaved repeats, then "
             "over stances)", ""]
    rows = []
    for key, _, _ in KINDS:
        entry = timing[key]
        s = entry["summary"]
        for tolerance in TOLERANCES:
            name = f"{tolerance:g}"
            gens = s[f"generators_{name}"]
            met = s[f"met_{name}"]
            ratio = s.get(f"ratio_{name}")
            target = ""
            if tolerance == 1e-3 and ratio is not None:
                target = "PASS" if ratio <= TARGET_RATIO else "FAIL"
            rows.append([entry["label"], entry["stances"], f"{tolerance * 1e3:g} mm",
                         fmt_time(s.get(f"certified_{name}")), fmt_time(s.get("hpp_pp8")),
                         "n/a" if ratio is None else f"{ratio:.2f}x",
                         f"{s.get(f'ratio_{name}_median_of_ratios', float('nan')):.2f}x",
                         target, f"{gens[0]:.0f} / {gens[1]:.0f}", f"{met[0]} of {met[1]}",
                         f"{1e3 * s[f'bound_max_{name}']:.3f} mm",
                         fmt_time(s.get("pp8"))])
    lines.append(markdown_table(
        ["stance", "stances", "tolerance", "certified build", "hpp PP build, 8 gens",
         "ratio (<= 1.0 at 1 mm)", "median of per-stance ratios", "target",
         "generators per cone: median / max", "tolerance met", "largest bound",
         "our pp build, 8 inner gens"], rows))
    errors = [e for key, _, _ in KINDS for e in timing[key]["errors"]]
    if errors:
        lines += ["", "Errors (the task is left out of its stance's medians):", ""]
        lines += [f"- {e}" for e in errors]
    lines += ["", "## False negatives and optimistic answers for the true cones (Table I)", "",
              f"{args.fn_stances} random stances per contact count (`examples.random_stance`, "
              "half plain, half emax = 2 N). Truth: the conic reference "
              "(`test/conic_reference.py`). *band*: "
              f"{args.band_coms} CoMs per stance uniform from {BAND_INSIDE * 1e3:g} mm inside "
              f"the certified inner polygon to {BAND_OUTSIDE * 1e3:g} mm outside the "
              f"certified outer one (near the true boundary); *uniform*: {args.uniform_coms} "
              "CoMs per stance in the protocol's box (10 % beyond the contacts' xy extent). "
              "False negatives = truly feasible CoMs rejected / truly feasible CoMs; "
              "optimistic = accepted CoMs that are truly infeasible.", ""]
    rows = []
    for contacts in ("2", "4"):
        entry = fns[contacts]
        for sample in ("band", "uniform"):
            truth = entry["truth"][sample]
            for name, label in FN_METHODS:
                t = entry["tallies"][sample][name]
                target = ""
                if name in ("certified", "inner4", "inner8"):
                    target = "PASS" if t["optimistic"] == 0 else "FAIL"
                rows.append([contacts, sample, label, f"{t['fn']} of {truth['feasible']}",
                             pct(t["fn"], truth["feasible"]), t["optimistic"], target,
                             truth["infeasible"], truth["unclear"]])
    lines.append(markdown_table(
        ["contacts", "CoMs", "method", "false negatives", "FN rate", "optimistic answers",
         "target 0", "truly infeasible CoMs", "unclear (left out)"], rows))
    lines += ["", "Paper, Table I (pp 4 vs 8 generators, both pyramids): 19 % (2 contacts), "
              "14 % (4 contacts)."]
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--stances", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--fn-stances", type=int, default=100)
    parser.add_argument("--band-coms", type=int, default=60)
    parser.add_argument("--uniform-coms", type=int, default=40)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    if args.quick:
        args.stances, args.repeats, args.fn_stances = 2, 2, 4
        args.band_coms, args.uniform_coms = 10, 10
    started = time.perf_counter()
    loads = [uptime()]
    info = machine()
    hpp = load_hpp()
    if hpp is None:
        print(f"bench_certified: {hpp_reference.HPP_IMPORT_ERROR}", file=sys.stderr)
    print("== build times", flush=True)
    timing = timing_section(args, hpp)
    print("== false negatives against the true cones", flush=True)
    fns = fn_section(args)
    loads.append(uptime())
    elapsed = time.perf_counter() - started
    data = {"machine": info, "uptime": loads, "args": vars(args), "timing": timing,
            "false_negatives": fns, "seconds": elapsed}
    text = markdown(info, timing, fns, args, loads, elapsed)
    if not args.quick:
        paths = write_results("certified", data, text)
        print(f"bench_certified: wrote {', '.join(paths)}")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
