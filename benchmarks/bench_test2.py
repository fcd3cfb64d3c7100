#!/usr/bin/env python3
"""The paper's Test 2 (Section VI-B, Figs. 4 and 5): LP, PP, IP, IPR and hpp's DLP and PP.

    .venv/bin/python -m benchmarks.bench_test2 [--stances 250] [--quick] [--seed 2016]
    (make bench runs it with LD_LIBRARY_PATH set for hpp-centroidal-dynamics)

Protocol: for 2 and 4 rectangular contacts, ``--stances`` random stances
(common.stances_of); per stance 100 random CoMs in a box slightly bigger than the
contacts' hull; for 4 and 8 generators, every method builds its model for the stance and
then tests the CoMs one at a time (``model.check(one_com)``), and the cumulative time after
1..100 tests (build included) is recorded, like the paper's Fig. 4; the number of LPs solved
so far by ip and ipr (``model.stats.lps``) gives Fig. 5. The methods run in a random
order per stance (the machine is shared: no method always runs first or last). ip and ipr
are included whenever ``available_methods()`` lists them. hpp-centroidal-dynamics runs on
the same stances and CoMs: DLP (``computeEquilibriumRobustness``, qpOASES, the library's
default) and PP (``checkRobustEquilibrium``), both timed from ``setNewContacts`` on a
reused Equilibrium object.

Also: verdict agreement of every method with pp away from pp's boundary (|margin| > 1e-6 m),
and the false negatives of 4 generators against 8 (CoMs that pp8 accepts and pp4 rejects,
over pp8's positives; the paper's 19 % / 14 %), plus both against a 64-generator lp.
Writes benchmarks/results/test2.{json,md}, test2_fig4_time.png, test2_fig5_lps.png.
"""
from __future__ import annotations

import argparse
import sys
import time
import traceback

import numpy as np

from benchmarks.common import (RESULTS, fmt_time, machine, machine_line, markdown_table,
                               paused_gc, write_results)
from benchmarks import hpp_reference
from benchmarks.hpp_reference import HppEquilibrium, load_hpp, loaded_cdd_library
from robust_equilibrium_ros.examples import MAX_TILT, random_coms, random_stance

from robust_equilibrium_ros import available_methods, build_model

OUR_METHODS = ("lp", "pp", "ip", "ipr")
HPP_METHODS = ("hpp_dlp", "hpp_pp")
TESTS = 100
NEAR_BOUNDARY = 1e-6
PAPER = {
    "ipr_vs_ip_4x8": "IPR about 3x faster than IP with 4 contacts and 8 generators",
    "lps": "IPR solves 50-60 % more LPs than IP (ratio 1.5-1.6, nearly constant in the "
           "number of tests)",
    "fn": "4 generators: 19 % / 14 % false negatives with two / four contacts",
    "lp_vs_pp": "LP beats PP below 5-20 tests; PP appealing only above ~100 tests",
}


def run_our_method(method, stance, generators, coms):
    """Cumulative seconds after each test (build included), LPs after each, verdicts."""
    cumulative = np.empty(coms.shape[0])
    lps = np.full(coms.shape[0], np.nan)
    verdicts = np.empty(coms.shape[0], dtype=bool)
    counting = method in ("ip", "ipr")
    with paused_gc():
        started = time.perf_counter()
        model = build_model(stance, method, generators)
        elapsed = time.perf_counter() - started
        for i in range(coms.shape[0]):
            one = coms[i:i + 1]
            started = time.perf_counter()
            result = model.check(one)
            elapsed += time.perf_counter() - started
            cumulative[i] = elapsed
            verdicts[i] = result.equilibrium[0]
            if counting:
                lps[i] = model.stats.lps
    margins = model.check(coms).margin if method == "pp" else None
    return cumulative, lps, verdicts, margins


def run_hpp_method(method, stance, generators, coms, equilibria):
    algorithm = "DLP" if method == "hpp_dlp" else "PP"
    cumulative = np.empty(coms.shape[0])
    verdicts = np.empty(coms.shape[0], dtype=bool)
    with paused_gc():
        reference = HppEquilibrium(stance, generators, algorithm,
                                   equilibrium=equilibria[(algorithm, generators)])
        elapsed = reference.build_seconds
        check_one = reference.check_one
        for i in range(coms.shape[0]):
            com = coms[i]
            started = time.perf_counter()
            verdicts[i] = check_one(com)
            elapsed += time.perf_counter() - started
            cumulative[i] = elapsed
    return cumulative, np.full(coms.shape[0], np.nan), verdicts, None


def reference_verdicts(stance, coms, generators=64):
    """A fine linearization (64 generators) via lp: the reference for false negatives.

    (n,) float: 1.0 / 0.0, NaN where LP (5) failed (those CoMs are left out and counted).
    """
    model = build_model(stance, "lp", generators)
    out = np.full(coms.shape[0], np.nan)
    for i in range(coms.shape[0]):
        try:
            out[i] = float(model.check(coms[i:i + 1]).equilibrium[0])
        except Exception:                   # noqa: BLE001 - counted in the report
            pass
    return out


def run(args):
    methods = [m for m in OUR_METHODS if m in available_methods()]
    missing = [m for m in OUR_METHODS if m not in methods]
    hpp = None if args.no_hpp else load_hpp()
    hpp_note = "disabled (--no-hpp)" if args.no_hpp else (
        None if hpp else hpp_reference.HPP_IMPORT_ERROR)
    if hpp_note:
        print(f"bench_test2: skipping hpp: {hpp_note}", file=sys.stderr)
    all_methods = methods + (list(HPP_METHODS) if hpp else [])
    equilibria = {}
    if hpp:
        for algorithm in ("PP", "DLP"):
            for gens in args.generators:
                equilibria[(algorithm, gens)] = hpp.Equilibrium(f"t2_{algorithm}{gens}", 54.0, gens)
    rng = np.random.default_rng(args.seed)
    order_rng = np.random.default_rng(args.seed + 1)
    data = {}
    errors = []
    for contacts in args.contacts:
        stances = [random_stance(rng, contacts, np.radians(args.max_tilt))
                   for _ in range(args.stances)]
        coms_list = [random_coms(rng, st, args.tests) for st in stances]
        per = {gens: {m: {"time": [], "lps": [], "verdict": []} for m in all_methods}
               for gens in args.generators}
        for gens in args.generators:
            per[gens]["margin"] = []
            per[gens]["ok"] = []
        reference64 = []
        started = time.perf_counter()
        for index, (stance, coms) in enumerate(zip(stances, coms_list)):
            for gens in args.generators:
                row = {}
                ok = True
                for method in order_rng.permutation(all_methods):
                    try:
                        if method.startswith("hpp_"):
                            row[method] = run_hpp_method(method, stance, gens, coms, equilibria)
                        else:
                            row[method] = run_our_method(method, stance, gens, coms)
                    except Exception as error:   # noqa: BLE001 - recorded, stance dropped
                        ok = False
                        errors.append({"contacts": contacts, "generators": gens,
                                       "stance": index, "method": str(method),
                                       "error": f"{type(error).__name__}: {error}",
                                       "trace": traceback.format_exc(limit=3)})
                        row[method] = (np.full(args.tests, np.nan), np.full(args.tests, np.nan),
                                       np.zeros(args.tests, dtype=bool), None)
                for method in all_methods:
                    cumulative, lps, verdicts, margins = row[method]
                    per[gens][method]["time"].append(cumulative)
                    per[gens][method]["lps"].append(lps)
                    per[gens][method]["verdict"].append(verdicts)
                    if margins is not None:
                        per[gens]["margin"].append(margins)
                if "pp" not in methods or row["pp"][3] is None:
                    per[gens]["margin"].append(np.full(args.tests, np.nan))
                per[gens]["ok"].append(ok)
            if not args.no_reference:
                reference64.append(reference_verdicts(stance, coms))
            if (index + 1) % max(1, args.stances // 5) == 0:
                print(f"  {contacts} contacts: {index + 1}/{args.stances} stances, "
                      f"{time.perf_counter() - started:.0f} s", flush=True)
        data[contacts] = {"per": per, "reference64": reference64}
    return methods, missing, all_methods, data, errors, hpp_note


# ----------------------------------------------------------------------------- analysis
def analyse(methods, all_methods, data, args):
    summary = {}
    for contacts, block in data.items():
        per = block["per"]
        for gens in args.generators:
            ok = np.array(per[gens]["ok"], dtype=bool)
            entry = {"stances": int(ok.sum()), "dropped": int((~ok).sum())}
            for method in all_methods:
                times = np.array(per[gens][method]["time"])[ok]
                entry[f"{method}_mean_time"] = times.mean(axis=0) if times.size else None
                entry[f"{method}_median_time"] = np.median(times, axis=0) if times.size else None
                lps = np.array(per[gens][method]["lps"])[ok]
                if method in ("ip", "ipr") and lps.size:
                    entry[f"{method}_mean_lps"] = lps.mean(axis=0)
            # agreement with pp away from the boundary
            if "pp" in methods:
                margin = np.array(per[gens]["margin"])[ok]
                far = np.abs(margin) > NEAR_BOUNDARY
                pp_verdict = np.array(per[gens]["pp"]["verdict"])[ok]
                entry["pp_positive_fraction"] = (float(pp_verdict.mean()) if pp_verdict.size
                                                 else None)
                entry["far_coms"] = int(far.sum())
                entry["near_coms"] = int((~far).sum())
                for method in all_methods:
                    if method == "pp":
                        continue
                    verdict = np.array(per[gens][method]["verdict"])[ok]
                    entry[f"{method}_disagree"] = int(np.sum((verdict != pp_verdict) & far))
                    disagreements = np.argwhere((verdict != pp_verdict) & far)
                    entry[f"{method}_disagree_examples"] = disagreements[:5].tolist()
            summary[(contacts, gens)] = entry
        # false negatives: 4 generators vs 8 (pp verdicts on the same CoMs)
        if "pp" in methods and 4 in args.generators and 8 in args.generators:
            ok = np.array(per[4]["ok"]) & np.array(per[8]["ok"])
            v4 = np.array(per[4]["pp"]["verdict"])[ok]
            v8 = np.array(per[8]["pp"]["verdict"])[ok]
            positives = v8.sum()
            fn = (v8 & ~v4).sum()
            per_stance = [(a & ~b).sum() / a.sum() for a, b in zip(v8, v4) if a.sum()]
            fn_entry = {"pp8_positives": int(positives), "fn4_vs_8": int(fn),
                        "fn4_vs_8_rate": float(fn / positives) if positives else float("nan"),
                        "fn4_vs_8_mean_per_stance": (float(np.mean(per_stance)) if per_stance
                                                     else float("nan")),
                        "fp4_vs_8": int((~v8 & v4).sum())}
            if block["reference64"]:
                ref_values = np.array(block["reference64"])[ok]
                known = np.isfinite(ref_values)
                ref = (ref_values == 1.0) & known
                fn_entry["ref64_failed_lps"] = int((~known).sum())
                if ref.sum():
                    fn_entry["ref64_positives"] = int(ref.sum())
                    fn_entry["fn4_vs_64_rate"] = float((ref & ~v4).sum() / ref.sum())
                    fn_entry["fn8_vs_64_rate"] = float((ref & ~v8).sum() / ref.sum())
                    fn_entry["fp8_vs_64"] = int((known & ~ref & v8).sum())
            summary[(contacts, "fn")] = fn_entry
    return summary


def _at(curve, tests):
    return None if curve is None else float(curve[tests - 1])


def render(info, args, methods, missing, all_methods, summary, hpp_note, errors, plots):
    lines = ["# Test 2 of the paper (Section VI-B): LP, PP, IP, IPR vs hpp-centroidal-dynamics",
             "", f"Command: `{' '.join(['python -m benchmarks.bench_test2'] + sys.argv[1:])}`",
             "", f"Machine: {machine_line(info)}; run took {info['seconds']:.0f} s.",
             f"libcdd in this process: {info['libcdd']}.", "",
             f"Protocol: {args.stances} random stances per contact count (seed {args.seed}), "
             f"rectangles 0.2 x 0.1 m centred in a 1 x 1 x 0.5 m box, normal tilt uniform in "
             f"[0, {args.max_tilt:g} deg], mu = 0.3, 54 kg; {args.tests} CoMs per stance "
             f"uniform in the contacts' xy bounding box enlarged by 10 % per side; each method "
             f"builds then tests the CoMs one at a time; times are means over stances of the "
             f"cumulative time (build included). Methods run in random order per stance.", ""]
    if missing:
        lines += ["Not measured (not in available_methods() at run time): "
                  f"{', '.join(missing)}.", ""]
    if hpp_note:
        lines += [f"**hpp skipped**: {hpp_note}", ""]
    checkpoints = [n for n in (1, 5, 10, 20, 50, 100) if n <= args.tests]
    lines += ["## Mean total time for the first N tests (Fig. 4)", ""]
    for (contacts, gens), entry in summary.items():
        if gens == "fn":
            continue
        rows = []
        for method in all_methods:
            curve = entry.get(f"{method}_mean_time")
            rows.append([f"{method}{gens}"] + [fmt_time(_at(curve, n)) for n in checkpoints])
        lines += [f"**{contacts} contacts ({4 * contacts} points), {gens} generators** "
                  f"({entry['stances']} stances, {entry['dropped']} dropped)", "",
                  markdown_table(["method"] + [f"N={n}" for n in checkpoints], rows), ""]
    if plots:
        lines += [f"![Fig. 4]({plots[0]})", "", f"![Fig. 5]({plots[1]})", ""]
    # LPs
    if "ip" in methods and "ipr" in methods:
        lines += ["## Mean number of LPs of IP and IPR (Fig. 5)", ""]
        rows = []
        for (contacts, gens), entry in summary.items():
            if gens == "fn":
                continue
            ip_lps, ipr_lps = entry.get("ip_mean_lps"), entry.get("ipr_mean_lps")
            if ip_lps is None or ipr_lps is None:
                continue
            ratio = ipr_lps / np.where(ip_lps > 0, ip_lps, np.nan)
            rows.append([f"{contacts} x {gens}"]
                        + [f"{_at(ip_lps, n):.2f} / {_at(ipr_lps, n):.2f}" for n in checkpoints]
                        + [f"{np.nanmean(ratio):.2f} "
                           f"({np.nanmin(ratio):.2f}-{np.nanmax(ratio):.2f})"])
        lines += [markdown_table(["contacts x gens"] + [f"N={n} ip / ipr" for n in checkpoints]
                                 + ["LPs ipr/ip over N=1..100: mean (min-max)"], rows),
                  "", f"Paper: {PAPER['lps']}.", ""]
    # targets
    lines += ["## Targets (4 contacts x 8 generators, 100 tests per stance)", ""]
    entry = summary.get((4, 8))
    rows = []
    if entry is not None:
        t = {m: _at(entry.get(f"{m}_mean_time"), args.tests) for m in all_methods}
        tm = {m: _at(entry.get(f"{m}_median_time"), args.tests) for m in all_methods}

        def ratio_row(name, a, b, target, passes, paper=""):
            if not (t.get(a) and t.get(b)):
                return
            value, robust = t[a] / t[b], tm[a] / tm[b]
            verdict = "" if passes is None else ("PASS" if passes(value) else "FAIL")
            rows.append([name, f"{value:.2f}", f"{robust:.2f}", target, verdict, paper])

        ratio_row("time(ipr) / time(ip)", "ipr", "ip", "<= 0.5", lambda v: v <= 0.5,
                  PAPER["ipr_vs_ip_4x8"])
        ratio_row("time(ipr) / time(hpp DLP)", "ipr", "hpp_dlp", "<= 1.0", lambda v: v <= 1.0)
        if entry.get("ip_mean_lps") is not None and entry.get("ipr_mean_lps") is not None:
            r = _at(entry["ipr_mean_lps"], args.tests) / _at(entry["ip_mean_lps"], args.tests)
            rows.append(["LPs(ipr) / LPs(ip)", f"{r:.2f}", "", "1.2-2.0",
                         "PASS" if 1.2 <= r <= 2.0 else "FAIL", PAPER["lps"]])
        for m in ("lp", "pp", "hpp_pp"):
            ratio_row(f"time(ipr) / time({m})", "ipr", m, "", None)
        ratio_row("time(ip) / time(hpp DLP)", "ip", "hpp_dlp", "", None)
        ratio_row("time(lp) / time(hpp DLP)", "lp", "hpp_dlp", "", None)
    if rows:
        lines += ["Ratios of the mean total times after 100 tests (the paper's measure) and, "
                  "as a check against outliers of the shared machine, of the medians:", "",
                  markdown_table(["quantity", "mean-based", "median-based", "target", "",
                                  "paper"], rows), ""]
    else:
        lines += ["(ip/ipr or hpp not measured in this run)", ""]
    # false negatives
    lines += ["## False negatives of 4 generators (pp4 vs pp8 on the same CoMs)", ""]
    rows = []
    for (contacts, gens), entry in summary.items():
        if gens != "fn":
            continue
        rows.append([contacts, entry["pp8_positives"],
                     f"{100 * entry['fn4_vs_8_rate']:.1f} %",
                     f"{100 * entry['fn4_vs_8_mean_per_stance']:.1f} %", entry["fp4_vs_8"],
                     f"{100 * entry.get('fn4_vs_64_rate', float('nan')):.1f} %",
                     f"{100 * entry.get('fn8_vs_64_rate', float('nan')):.1f} %",
                     entry.get("ref64_failed_lps", ""),
                     "19 %" if contacts == 2 else "14 %" if contacts == 4 else ""])
    lines += [markdown_table(["contacts", "pp8 positives", "FN4 vs 8 (pooled)",
                              "FN4 vs 8 (mean per stance)", "pp4 yes & pp8 no",
                              "FN4 vs lp64", "FN8 vs lp64", "lp64 LP failures (CoMs left out)",
                              "paper (4 vs 8)"], rows), ""]
    # agreement
    lines += ["## Verdict agreement with pp (CoMs farther than 1e-6 m from pp's boundary)", ""]
    rows = []
    for (contacts, gens), entry in summary.items():
        if gens == "fn" or "far_coms" not in entry:
            continue
        rows.append([f"{contacts} x {gens}", entry["far_coms"], entry["near_coms"],
                     f"{100 * entry['pp_positive_fraction']:.1f} %"]
                    + [entry.get(f"{m}_disagree", "") for m in all_methods if m != "pp"])
    lines += [markdown_table(["contacts x gens", "CoMs compared", "near boundary",
                              "pp positives"] + [f"{m} vs pp" for m in all_methods if m != "pp"],
                             rows), ""]
    if errors:
        lines += [f"## Errors ({len(errors)}; each drops its stance from that row)", ""]
        for e in errors[:10]:
            lines.append(f"- {e['contacts']} contacts x {e['generators']}, stance {e['stance']}, "
                         f"{e['method']}: {e['error']}")
        lines.append("")
    return "\n".join(lines)


def plot(all_methods, summary, args):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as error:
        print(f"bench_test2: no plots ({error})", file=sys.stderr)
        return None
    import os
    os.makedirs(RESULTS, exist_ok=True)
    tests = np.arange(1, args.tests + 1)
    colours = {"pp": "tab:blue", "lp": "tab:orange", "ip": "tab:green", "ipr": "tab:red",
               "hpp_dlp": "tab:purple", "hpp_pp": "tab:brown"}
    styles = {4: "--", 8: "-"}
    contacts_list = list(args.contacts)
    names = []
    for figure_kind in ("time", "lps"):
        scales = ("linear", "log") if figure_kind == "time" else ("linear",)
        fig, axes = plt.subplots(len(scales), len(contacts_list),
                                 figsize=(6 * len(contacts_list), 4.5 * len(scales)),
                                 squeeze=False)
        for row, yscale in enumerate(scales):
            for ax, contacts in zip(axes[row], contacts_list):
                for gens in args.generators:
                    entry = summary.get((contacts, gens))
                    if entry is None:
                        continue
                    for method in all_methods:
                        key = (f"{method}_mean_time" if figure_kind == "time"
                               else f"{method}_mean_lps")
                        curve = entry.get(key)
                        if curve is None:
                            continue
                        scale = 1e3 if figure_kind == "time" else 1.0
                        ax.plot(tests, curve * scale, styles.get(gens, ":"),
                                color=colours.get(method), label=f"{method.upper()}{gens}")
                ax.set_yscale(yscale)
                ax.set_xlabel("Number of tests")
                ax.set_ylabel(("Computation time [ms]" if figure_kind == "time"
                               else "Number of LPs") + (" (log)" if yscale == "log" else ""))
                ax.set_title(f"{contacts} contacts ({4 * contacts} contact points)")
                ax.grid(alpha=0.3, which="both")
                ax.legend(fontsize=8, ncol=2)
        fig.suptitle("Mean total time to test 1-N CoMs (build included)" if figure_kind == "time"
                     else "Mean number of LPs solved to test 1-N CoMs")
        fig.tight_layout()
        name = f"test2_fig{4 if figure_kind == 'time' else 5}_{figure_kind}.png"
        fig.savefig(os.path.join(RESULTS, name), dpi=110)
        plt.close(fig)
        names.append(name)
    return names


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--stances", type=int, default=250,
                        help="random stances per contact count (paper: 1000)")
    parser.add_argument("--tests", type=int, default=TESTS, help="CoMs per stance")
    parser.add_argument("--contacts", type=lambda s: [int(x) for x in s.split(",")],
                        default=[2, 4])
    parser.add_argument("--generators", type=lambda s: [int(x) for x in s.split(",")],
                        default=[4, 8])
    parser.add_argument("--max-tilt", type=float, default=float(np.degrees(MAX_TILT)),
                        help="max contact tilt [deg]")
    parser.add_argument("--seed", type=int, default=2016)
    parser.add_argument("--no-hpp", action="store_true")
    parser.add_argument("--no-reference", action="store_true",
                        help="skip the 64-generator lp reference")
    parser.add_argument("--quick", action="store_true", help="smoke run: 6 stances")
    args = parser.parse_args(argv)
    if args.quick:
        args.stances = min(args.stances, 6)
    started = time.perf_counter()
    methods, missing, all_methods, data, errors, hpp_note = run(args)
    summary = analyse(methods, all_methods, data, args)
    plots = plot(all_methods, summary, args)
    info = machine()
    info["libcdd"] = loaded_cdd_library()
    info["seconds"] = time.perf_counter() - started
    markdown = render(info, args, methods, missing, all_methods, summary, hpp_note, errors, plots)
    out = {"machine": info, "args": vars(args), "methods": all_methods, "missing": missing,
           "paper": PAPER, "errors": errors,
           "summary": {f"{k[0]}x{k[1]}": v for k, v in summary.items()}}
    json_path, md_path = write_results("test2", out, markdown)
    print(markdown)
    print(f"bench_test2: wrote {md_path} and {json_path} in {info['seconds']:.0f} s")
    return out


if __name__ == "__main__":
    main()
