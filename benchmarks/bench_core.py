#!/usr/bin/env python3
"""Issue 2's measurements: pp build, pp batch check, lp per CoM, next to hpp's PP and DLP,
and the LP backend choice for LP (5).

    .venv/bin/python -m benchmarks.bench_core [--stances 8] [--repeats 7] [--quick]
    (make bench runs it with LD_LIBRARY_PATH set for hpp-centroidal-dynamics)

For each stance kind (biped: 2 rectangular contacts = 8 points; 4 contacts = 16 points)
and each linearization (4, 8 generators) it draws ``--stances`` random stances
(common.stances_of) and measures, interleaved (ours, hpp, ours, hpp, ... in alternating
order) and repeated ``--repeats`` times, the median per stance of:
- pp build (build_model(stance, "pp")) vs hpp setNewContacts(PP) on a reused Equilibrium;
- pp check per CoM for batches of 1, 100 and 10^4 CoMs (one model.check(batch) call) vs hpp
  PP (checkRobustEquilibrium, one call per CoM: hpp has no batch call);
- lp per CoM (model.check(batch of 100), one LP each) vs hpp DLP
  (computeEquilibriumRobustness, qpOASES, warm start: the library's defaults);
then reports the median over stances of those medians and of the per-stance ratios.
LP backends for LP (5), per CoM: the persistent HiGHS model (solvers/highs.py, what lp uses),
the same persistent HiGHS on the dual of (5) (hpp's DLP: 6 variables, the CoM in the cost),
scipy.optimize.linprog(method="highs") (a fresh model per CoM) and proxsuite's dense proxqp
with H = 0 (kept initialized, only b updated per CoM; its warm-start mode crashes, see README),
with verdict agreement.
Writes benchmarks/results/core.{json,md}.
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from benchmarks.common import (fmt_ratio, fmt_time, machine, machine_line, markdown_table, median,
                               paused_gc, time_call, write_results)
from benchmarks import hpp_reference
from benchmarks.hpp_reference import HppEquilibrium, load_hpp, loaded_cdd_library
from robust_equilibrium_ros.examples import random_coms, random_stance

from robust_equilibrium_ros import build_model
from robust_equilibrium_ros.solvers import LinearProgram, LPStatus

KINDS = ((2, "biped (2 contacts, 8 points)"), (4, "4 contacts (16 points)"))
GENERATORS = (4, 8)
BATCHES = (1, 100, 10_000)


def _loops_for(seconds_per_call: float, budget: float = 0.02) -> int:
    return int(max(1, min(2000, budget / max(seconds_per_call, 1e-9))))


def measure_stance(stance, generators, repeats, rng, hpp_available, equilibria):
    """Interleaved medians for one stance and one linearization."""
    out = {}
    coms = {n: random_coms(rng, stance, n) for n in BATCHES}
    coms_lp = random_coms(rng, stance, 100)
    # --- builds, interleaved
    ours, theirs = [], []
    for r in range(repeats):
        order = (0, 1) if r % 2 == 0 else (1, 0)
        for who in order:
            if who == 0:
                with paused_gc():
                    started = time.perf_counter()
                    model = build_model(stance, "pp", generators)
                    ours.append(time.perf_counter() - started)
            elif hpp_available:
                with paused_gc():
                    reference = HppEquilibrium(stance, generators, "PP",
                                               equilibrium=equilibria[("PP", generators)])
                theirs.append(reference.build_seconds)
    out["pp_build"] = median(ours)
    out["hpp_pp_build"] = median(theirs) if hpp_available else float("nan")
    out["pp_edges"] = int(model.support_polygon().normals.shape[0])
    out["pp_empty"] = bool(model.support_polygon().empty)
    # --- pp batch checks (and hpp PP per CoM, one call each)
    for n in BATCHES:
        batch = coms[n]
        once = time_call(lambda: model.check(batch))
        loops = _loops_for(once)
        out[f"pp_check_{n}"] = median(time_call(lambda: model.check(batch), loops) / n
                                      for _ in range(repeats))
    # the floor of a verdict-only batch test (no margins): all(N c <= b) on pp's edges
    polygon = model.support_polygon()
    normals_t, offsets = np.ascontiguousarray(polygon.normals.T), polygon.offsets + 1e-9
    big = np.ascontiguousarray(coms[BATCHES[-1]][:, :2])
    out["verdict_only_10000"] = median(
        time_call(lambda: np.all(big @ normals_t <= offsets, axis=1), 20) / big.shape[0]
        for _ in range(repeats))
    if hpp_available:
        batch = coms[100]
        hpp_check = reference.check_one
        out["hpp_pp_check"] = median(time_call(lambda: [hpp_check(c) for c in batch]) / 100
                                     for _ in range(repeats))
        verdict_ours = model.check(batch).equilibrium
        out["pp_vs_hpp_disagree"] = int(np.sum(verdict_ours != reference.check(batch)))
    # --- lp per CoM vs hpp DLP per CoM, interleaved
    lp = build_model(stance, "lp", generators)
    dlp = (HppEquilibrium(stance, generators, "DLP", equilibrium=equilibria[("DLP", generators)])
           if hpp_available else None)
    lp_times, dlp_times = [], []
    for r in range(repeats):
        order = (0, 1) if r % 2 == 0 else (1, 0)
        for who in order:
            if who == 0:
                lp_times.append(time_call(lambda: lp.check(coms_lp)) / 100)
            elif dlp is not None:
                dlp_one = dlp.check_one
                dlp_times.append(time_call(lambda: [dlp_one(c) for c in coms_lp]) / 100)
    out["lp_per_com"] = median(lp_times)
    out["hpp_dlp_per_com"] = median(dlp_times) if dlp is not None else float("nan")
    out["lp_single_call"] = median(time_call(lambda: lp.check(coms_lp[:1]), 20)
                                   for _ in range(repeats))
    truth = model.check(coms_lp)
    far = np.abs(truth.margin) > 1e-6
    disagree = lp.check(coms_lp).equilibrium != truth.equilibrium
    out["lp_vs_pp_disagree"] = int(np.sum(disagree & far))
    if dlp is not None:
        out["dlp_vs_pp_disagree"] = int(np.sum((dlp.check(coms_lp) != truth.equilibrium) & far))
    out["lp_backends"] = lp_backends(lp, coms_lp, truth, far, repeats)
    return out


# ----------------------------------------------------------------------------- LP backends
def lp_backends(lp_model, coms, truth, far, repeats):
    """LP (5) per CoM with three backends; verdicts compared with pp away from the boundary."""
    wrench = lp_model.wrench                     # rows scaled by m|g|, as lp.py does
    V, D, d = (wrench.wrench_generators / wrench.weight, wrench.D_xy / wrench.weight,
               wrench.d / wrench.weight)
    rhs = coms[:, :2] @ D.T + d
    n = V.shape[1]
    results = {}

    highs = LinearProgram(np.zeros(n), V, d, d)
    rows = np.arange(6)

    def run_highs():
        verdict = np.zeros(rhs.shape[0], dtype=bool)
        for i, row in enumerate(rhs):
            highs.set_row_bounds(rows, row, row)
            verdict[i] = highs.solve().status == LPStatus.OPTIMAL
        return verdict

    from scipy.optimize import linprog

    def run_scipy():
        verdict = np.zeros(rhs.shape[0], dtype=bool)
        for i, row in enumerate(rhs):
            verdict[i] = linprog(np.zeros(n), A_eq=V, b_eq=row, bounds=(0, None),
                                 method="highs").status == 0
        return verdict

    # the dual of (5), hpp's DLP: min (D c + d).v  s.t.  V^T v >= 0, 1^T V^T v = 1 (6 columns);
    # (5) is feasible iff its optimum is >= 0 (Farkas); infeasible dual = every CoM feasible
    dual_rows = np.vstack([V.T, V.sum(axis=1)[None, :]])
    dual_lower = np.concatenate([np.zeros(n), [1.0]])
    dual_upper = np.concatenate([np.full(n, np.inf), [1.0]])
    dual = LinearProgram(d, dual_rows, dual_lower, dual_upper, np.full(6, -np.inf),
                         np.full(6, np.inf))
    columns = np.arange(6)

    def run_highs_dual():
        verdict = np.zeros(rhs.shape[0], dtype=bool)
        for i, row in enumerate(rhs):
            dual.set_cost(columns, row)
            solution = dual.solve()
            if solution.status == LPStatus.OPTIMAL:
                verdict[i] = solution.objective >= -1e-9
            else:
                verdict[i] = solution.status == LPStatus.INFEASIBLE
        return verdict

    runners = {"highs_persistent": run_highs, "highs_persistent_dual (DLP)": run_highs_dual,
               "scipy_linprog_highs": run_scipy}
    try:
        from proxsuite import proxqp

        qp = proxqp.dense.QP(n, 6, 0, True)
        qp.settings.eps_abs = 1e-9
        qp.settings.verbose = False
        # WARM_START_WITH_PREVIOUS_RESULT segfaults in proxsuite 0.8.0 after an
        # infeasible solve followed by update(); the default initial guess is used.
        qp.init(np.zeros((n, n)), np.zeros(n), V, d, None, None, None,
                np.zeros(n), np.full(n, 1e20))
        solved = proxqp.QPSolverOutput.PROXQP_SOLVED

        def run_proxsuite():
            verdict = np.zeros(rhs.shape[0], dtype=bool)
            for i, row in enumerate(rhs):
                qp.update(b=row)
                qp.solve()
                verdict[i] = qp.results.info.status == solved
            return verdict

        runners["proxsuite_proxqp_dense"] = run_proxsuite
    except Exception as error:          # noqa: BLE001 - reported, not fatal
        results["proxsuite_error"] = str(error)
    for name, runner in runners.items():
        verdict = runner()
        results[name] = {
            "per_com": median(time_call(runner) / rhs.shape[0]
                              for _ in range(max(1, repeats // 2))),
            "disagree_with_pp": int(np.sum((verdict != truth.equilibrium) & far)),
            "checked": int(far.sum()),
        }
    return results


# ----------------------------------------------------------------------------- report
def summarize(per_stance):
    """Median over stances of the per-stance medians, and of the per-stance ratios."""
    keys = [k for k in per_stance[0] if not isinstance(per_stance[0][k], dict)]
    summary = {k: median([s[k] for s in per_stance]) for k in keys
               if not isinstance(per_stance[0][k], bool)}
    summary["pp_build_ratio"] = median([s["pp_build"] / s["hpp_pp_build"] for s in per_stance])
    summary["lp_dlp_ratio"] = median([s["lp_per_com"] / s["hpp_dlp_per_com"] for s in per_stance])
    summary["pp_empty_stances"] = int(sum(s["pp_empty"] for s in per_stance))
    for key in ("pp_vs_hpp_disagree", "lp_vs_pp_disagree", "dlp_vs_pp_disagree"):
        if key in per_stance[0]:
            summary[key] = int(sum(s[key] for s in per_stance))
    backends = {}
    for name in per_stance[0]["lp_backends"]:
        if name.endswith("_error"):
            backends[name] = per_stance[0]["lp_backends"][name]
            continue
        rows = [s["lp_backends"][name] for s in per_stance]
        backends[name] = {"per_com": median([r["per_com"] for r in rows]),
                          "disagree_with_pp": int(sum(r["disagree_with_pp"] for r in rows)),
                          "checked": int(sum(r["checked"] for r in rows))}
    summary["lp_backends"] = backends
    return summary


def render(info, args, summaries, hpp_note):
    lines = ["# Core benchmark (issue 2)", "",
             f"Command: `{' '.join(['python -m benchmarks.bench_core'] + sys.argv[1:])}` "
             f"({args.stances} random stances per row, {args.repeats} interleaved repeats, "
             f"medians over repeats then over stances).", "",
             f"Machine: {machine_line(info)}.", f"libcdd in this process: {info['libcdd']}.", ""]
    if hpp_note:
        lines += [f"**hpp skipped**: {hpp_note}", ""]
    header = ["stance", "gens", "pp edges", "pp build", "hpp PP build", "ratio (<= 1.1)",
              "pp check n=1", "n=100 /CoM", "n=10^4 /CoM (<= 50 ns)", "verdict-only floor n=10^4",
              "hpp PP check /CoM",
              "lp /CoM", "lp 1-CoM call", "hpp DLP /CoM", "lp / DLP"]
    rows = []
    for (kind, label, gens), s in summaries.items():
        rows.append([label, gens, f"{s['pp_edges']:.0f}", fmt_time(s["pp_build"]),
                     fmt_time(s["hpp_pp_build"]), fmt_ratio(s["pp_build_ratio"]),
                     fmt_time(s["pp_check_1"]), fmt_time(s["pp_check_100"]),
                     fmt_time(s["pp_check_10000"]), fmt_time(s["verdict_only_10000"]),
                     fmt_time(s.get("hpp_pp_check")),
                     fmt_time(s["lp_per_com"]), fmt_time(s["lp_single_call"]),
                     fmt_time(s["hpp_dlp_per_com"]), fmt_ratio(s["lp_dlp_ratio"])])
    lines += [markdown_table(header, rows), "",
              "pp check = `model.check(batch)` (verdicts and exact signed margins) per CoM; "
              "the verdict-only floor is numpy's `all(xy @ N.T <= b)` on pp's edges, without "
              "margins (what a check without margins could cost); hpp PP check is one "
              "`checkRobustEquilibrium` call per CoM (hpp has no batch call). lp /CoM = "
              "`check(batch of 100)`; lp 1-CoM call = `check(one CoM)` including the call "
              "overhead.", ""]
    lines += ["Agreement (CoMs farther than 1e-6 m from pp's boundary; 100 CoMs per stance):", ""]
    rows = []
    for (kind, label, gens), s in summaries.items():
        n = args.stances * 100
        rows.append([label, gens, s.get("pp_vs_hpp_disagree", "n/a"), s["lp_vs_pp_disagree"],
                     s.get("dlp_vs_pp_disagree", "n/a"), n, s["pp_empty_stances"]])
    lines += [markdown_table(["stance", "gens", "pp vs hpp PP", "lp vs pp", "hpp DLP vs pp",
                              "CoMs", "empty-region stances"], rows), ""]
    lines += ["LP backend for LP (5) (same stances, 100 CoMs each, per CoM; disagreements "
              "with pp away from the boundary):", ""]
    rows = []
    for (kind, label, gens), s in summaries.items():
        for name, b in s["lp_backends"].items():
            if name.endswith("_error"):
                rows.append([label, gens, name, b, "", ""])
            else:
                rows.append([label, gens, name, fmt_time(b["per_com"]),
                             b["disagree_with_pp"], b["checked"]])
    lines += [markdown_table(["stance", "gens", "backend", "time / CoM", "disagree", "of"],
                             rows), ""]
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--stances", type=int, default=8, help="random stances per row")
    parser.add_argument("--repeats", type=int, default=7, help="interleaved repeats")
    parser.add_argument("--seed", type=int, default=2016)
    parser.add_argument("--quick", action="store_true", help="smoke run: 2 stances, 3 repeats")
    args = parser.parse_args(argv)
    if args.quick:
        args.stances, args.repeats = 2, 3
    hpp = load_hpp()
    hpp_note = None if hpp else hpp_reference.HPP_IMPORT_ERROR
    if hpp_note:
        print(f"bench_core: skipping hpp columns: {hpp_note}", file=sys.stderr)
    equilibria = {}
    if hpp:
        for algorithm in ("PP", "DLP"):
            for gens in GENERATORS:
                equilibria[(algorithm, gens)] = hpp.Equilibrium(f"bench_{algorithm}{gens}", 54.0,
                                                                gens)
    rng = np.random.default_rng(args.seed)
    summaries, raw = {}, {}
    started = time.perf_counter()
    for kind, label in KINDS:
        stances = [random_stance(rng, kind) for _ in range(args.stances)]
        for gens in GENERATORS:
            per_stance = [measure_stance(st, gens, args.repeats, rng, hpp is not None, equilibria)
                          for st in stances]
            summaries[(kind, label, gens)] = summarize(per_stance)
            raw[f"{kind}x{gens}"] = per_stance
            s = summaries[(kind, label, gens)]
            print(f"{label:30s} m={gens}: pp build {fmt_time(s['pp_build'])} "
                  f"(hpp {fmt_time(s['hpp_pp_build'])}, {fmt_ratio(s['pp_build_ratio'])}), "
                  f"check@1e4 {fmt_time(s['pp_check_10000'])}/CoM, lp {fmt_time(s['lp_per_com'])}"
                  f" (DLP {fmt_time(s['hpp_dlp_per_com'])}, {fmt_ratio(s['lp_dlp_ratio'])})",
                  flush=True)
    info = machine()
    info["libcdd"] = loaded_cdd_library()
    info["seconds"] = time.perf_counter() - started
    markdown = render(info, args, summaries, hpp_note)
    data = {"machine": info, "args": vars(args),
            "summary": {f"{k[0]}x{k[2]}": v for k, v in summaries.items()}, "per_stance": raw}
    json_path, md_path = write_results("core", data, markdown)
    print(f"bench_core: wrote {md_path} and {json_path} in {info['seconds']:.0f} s")
    return data


if __name__ == "__main__":
    main()
