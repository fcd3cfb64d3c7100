#!/usr/bin/env python3
"""Issue 8's measurements: pp's exact polygon by boundary tracing (C kernel), side by side
with cdd's double description and hpp-centroidal-dynamics, in one run.

    .venv/bin/python -m benchmarks.bench_pp [--stances 8] [--repeats 9] [--quick] [--asan]
    (make bench runs it with LD_LIBRARY_PATH set for hpp-centroidal-dynamics)

Stances: ``--stances`` held-out random stances per kind (robust_equilibrium_ros/examples.py's
protocol, ``random_stance(rng, contacts)`` with rng = default_rng([--seed, contacts]); the
tests draw from other seeds) for bipeds (2 rectangles, 8 points) and 4 contacts (16
points), and the flat biped of ``examples.biped_stance`` (default tangents, so that hpp's
generators are ours). Every ContactSet is made before any clock starts.

Per stance, interleaved (every repeat runs every method once, in a fresh random order) and
repeated ``--repeats`` times, GC paused in the timed regions, the median per stance of:
- pp: ``build_model(stance, "pp", m)`` + ``support_polygon()``, m = 4, 8, 16, 32, 64, and
  its pivots (``model.stats.pivots``, phase 1 included, every trace of the stance);
- cdd: the same with ``projection="cdd"``, m = 4, 8 (dropped for a stance whose first
  build takes more than --cdd-limit s);
- hpp PP: ``setNewContacts(..., EQUILIBRIUM_ALGORITHM_PP)`` on a reused Equilibrium
  (hpp_reference.py), m = 4, 8; m = 64 once per kind, on the first stance, in a child
  process with a timeout (--hpp64-timeout), not interleaved: it takes tens of seconds;
- hpp one-shot DLP: ``setNewContacts(DLP)`` + one ``computeEquilibriumRobustness`` (the
  authors' price of testing one CoM on a new stance), m = 4, 8, 16, 32, 64.
Then the median over stances of those medians and of the per-stance ratios.
Also: qf builds on quasi-flat stances (normals within 0.9 atan(mu) of the vertical, the
tests' rule, plus the flat biped); ``model.check(coms)`` (verdicts + exact margins) on pp
models in batches of 1, 100 and 10^4 CoMs (``random_coms``); and where a build's time goes
(the wrench model, one raw C trace) as a diagnostic.
--asan runs benchmarks/asan_kernel.py afterwards (the kernel built with AddressSanitizer,
its hostile-input tests run against it).
Writes benchmarks/results/pp.{json,md} (--quick: pp_quick.{json,md}, not kept in git).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from benchmarks.common import (ROOT, fmt_ratio, fmt_time, machine, machine_line, markdown_table,
                               median, module_command, paused_gc, time_call, write_results)
from benchmarks import hpp_reference
from benchmarks.hpp_reference import HppEquilibrium, load_hpp
from robust_equilibrium_ros import ContactSet, _kernel, build_model
from robust_equilibrium_ros.examples import (FRICTION, MASS, biped_stance, random_coms,
                                             random_stance)
from robust_equilibrium_ros.tracing import PIVOTS_PER_COLUMN, SupportSystem, trace_system

HERE = os.path.dirname(os.path.abspath(__file__))
SEED = 160516                      # ICRA 2016, May 16; the tests use other seeds
GENERATORS = (4, 8, 16, 32, 64)
CDD_GENERATORS = (4, 8)
HPP_PP_GENERATORS = (4, 8)
DLP_GENERATORS = GENERATORS
CHECK_GENERATORS = (8, 64)
WARM_GENERATORS = (4, 8, 64)
BATCHES = (1, 100, 10_000)
#: (key, contacts or None for the flat biped, label)
KINDS = (("2", 2, "biped (2 contacts, 8 points)"), ("4", 4, "4 contacts (16 points)"),
         ("flat", None, "flat biped (examples.biped_stance)"))
#: the rows the issue's targets are judged on (bipeds and 4 contacts x 8)
TARGET_ROWS = (("2", 4), ("2", 8), ("flat", 4), ("flat", 8), ("4", 8))
PP_HPP_TARGET, DLP_TARGET, PP64_TARGET = 0.05, 1.0, 0.1
CHECK_TARGET, QF_TARGET = 50e-9, 50e-6


def flat_biped() -> ContactSet:
    points, normals, _ = biped_stance()
    # default tangents (hpp's rule); biped_stance's (1, 0, 0) give the same generator set
    # for an even m, but HppEquilibrium insists on the default rule
    return ContactSet(points, normals, friction=FRICTION, mass=MASS)


def stances_of(key, contacts, count, seed, max_tilt=None):
    if contacts is None:
        return [flat_biped()]
    rng = np.random.default_rng([seed, contacts] if max_tilt is None else [seed, contacts, 1])
    options = {} if max_tilt is None else {"max_tilt": max_tilt}
    return [random_stance(rng, contacts, **options) for _ in range(count)]


# ----------------------------------------------------------------------------- tasks
class Hpp:
    """Reused hpp Equilibrium objects, one per (algorithm, generators), as a planner would."""

    def __init__(self, module):
        self.module = module
        self.objects = {}
        for gens in sorted(set(HPP_PP_GENERATORS) | set(DLP_GENERATORS)):
            for algorithm in ("PP", "DLP"):
                self.objects[(algorithm, gens)] = module.Equilibrium(
                    f"bench_pp_{algorithm}{gens}", MASS, gens)
        self.dlp = module.EquilibriumAlgorithm.EQUILIBRIUM_ALGORITHM_DLP
        self.optimal = module.LP_status.LP_STATUS_OPTIMAL

    def pp_build(self, stance, gens):
        with paused_gc():
            return HppEquilibrium(stance, gens, "PP",
                                  equilibrium=self.objects[("PP", gens)]).build_seconds

    def one_shot_dlp(self, arrays, gens, com, decoy):
        """setNewContacts(DLP) + one computeEquilibriumRobustness: (seconds, robustness).

        ``decoy`` (points, normals, mu, com) is another stance, solved first (untimed) on the
        same object: qpOASES warm-starts from the object's last LP, so repeating the very
        same stance and CoM would be ~7x faster (9.6 vs 67 us, biped x 8) than the one-shot
        on a new stance that this measures."""
        points, normals, mu = arrays
        equilibrium = self.objects[("DLP", gens)]
        equilibrium.setNewContacts(decoy[0], decoy[1], decoy[2], self.dlp)
        equilibrium.computeEquilibriumRobustness(decoy[3])
        with paused_gc():
            started = time.perf_counter()
            ok = equilibrium.setNewContacts(points, normals, mu, self.dlp)
            status, robustness = equilibrium.computeEquilibriumRobustness(com)
            elapsed = time.perf_counter() - started
        if not ok:
            raise RuntimeError("hpp setNewContacts(DLP) failed")
        return elapsed, (robustness if status == self.optimal else float("nan"))


def as_decoy(stance, com):
    return (np.ascontiguousarray(stance.points), np.ascontiguousarray(stance.normals),
            float(stance.friction[0]), com)


def pp_build(stance, gens, projection="trace"):
    with paused_gc():
        started = time.perf_counter()
        model = build_model(stance, "pp", gens, projection=projection)
        model.support_polygon()
        elapsed = time.perf_counter() - started
    return elapsed, model


def measure_builds(stance, args, order_rng, com, hpp, decoy):
    """Interleaved build timings of one stance: {task: median seconds}, plus stats."""
    arrays = (np.ascontiguousarray(stance.points), np.ascontiguousarray(stance.normals),
              float(stance.friction[0]))
    tasks = [("pp", m) for m in GENERATORS] + [("cdd", m) for m in CDD_GENERATORS]
    if hpp is not None:
        tasks += [("hpp_pp", m) for m in HPP_PP_GENERATORS]
        tasks += [("hpp_dlp", m) for m in DLP_GENERATORS]
    times = {task: [] for task in tasks}
    models, dlp_robustness, skipped = {}, {}, {}
    failed = {}
    for _ in range(args.repeats):
        for index in order_rng.permutation(len(tasks)):
            task = tasks[index]
            if task in skipped or task in failed:
                continue
            kind, m = task
            try:
                if kind in ("pp", "cdd"):
                    elapsed, model = pp_build(stance, m, "trace" if kind == "pp" else "cdd")
                    models.setdefault(task, model)
                elif kind == "hpp_pp":
                    elapsed = hpp.pp_build(stance, m)
                else:
                    elapsed, dlp_robustness[m] = hpp.one_shot_dlp(arrays, m, com,
                                                                  decoy)
            except Exception as error:      # noqa: BLE001 - reported per stance
                failed[task] = f"{type(error).__name__}: {error}"
                continue
            times[task].append(elapsed)
            if kind == "cdd" and elapsed > args.cdd_limit:
                skipped[task] = elapsed
    out = {f"{kind}_{m}": median(values) for (kind, m), values in times.items()}
    for m in GENERATORS:
        model = models.get(("pp", m))
        if model is None:
            continue
        polygon = model.support_polygon()
        out[f"pivots_{m}"] = int(model.stats.pivots)
        out[f"traces_{m}"] = int(model.stats.traces)
        out[f"vertices_{m}"] = int(polygon.vertices.shape[0])
        out[f"bounded_{m}"] = bool(polygon.bounded)
        out[f"empty_{m}"] = bool(polygon.empty)
        if m in dlp_robustness and np.isfinite(dlp_robustness[m]):
            margin = float(model.check(com[None]).margin[0])
            # hpp's robustness and our margin are different measures; compare signs only,
            # away from the boundary
            out[f"dlp_disagree_{m}"] = bool(abs(margin) > 1e-6
                                            and (margin > 0) != (dlp_robustness[m] > 0))
    for m in CDD_GENERATORS:
        model = models.get(("cdd", m))
        if model is not None:
            out[f"cdd_vertices_{m}"] = int(model.support_polygon().vertices.shape[0])
    out["cdd_skipped"] = {f"{k}_{m}": v for (k, m), v in skipped.items()}
    out["failed"] = {f"{k}_{m}": v for (k, m), v in failed.items()}
    return out


def build_breakdown(stance, gens, repeats, order_rng, loops=10):
    """Where a trace build's time goes, warm (``loops`` back-to-back calls per sample, the
    parts interleaved in a random order per repeat, medians): the whole pp build, its set-up
    (``SupportSystem.of_stance``: generators, M, L, b), tracing.py on it, and one raw C trace
    from (1, 0)."""
    system = SupportSystem.of_stance(stance, gens, 0.0, stance.friction)
    max_pivots = PIVOTS_PER_COLUMN * (system.M.shape[1] + system.M.shape[0]) + 100
    raw = _kernel.trace(system.M, system.L, system.b, 1.0, 0.0, max_pivots)
    parts = {"pp": lambda: build_model(stance, "pp", gens).support_polygon(),
             "setup": lambda: SupportSystem.of_stance(stance, gens, 0.0, stance.friction),
             "tracing": lambda: trace_system(system),
             "kernel": lambda: _kernel.trace(system.M, system.L, system.b, 1.0, 0.0,
                                             max_pivots)}
    samples = {name: [] for name in parts}
    names = list(parts)
    for _ in range(repeats):
        for index in order_rng.permutation(len(names)):
            samples[names[index]].append(time_call(parts[names[index]], loops))
    out = {name: median(values) for name, values in samples.items()}
    out.update(kernel_pivots=int(raw[3]), columns=int(system.M.shape[1]))
    return out


def measure_warm(stance, gens, repeats, order_rng, com, hpp, decoy, loops=10):
    """pp build and hpp's one-shot DLP with their code warm: per sample, ``loops`` calls
    back to back (pp: the same stance again; DLP: each after an untimed decoy solve, see
    Hpp.one_shot_dlp), the two alternated in a random order, medians of the means."""
    arrays = (np.ascontiguousarray(stance.points), np.ascontiguousarray(stance.normals),
              float(stance.friction[0]))
    parts = {"pp": lambda: time_call(lambda: build_model(stance, "pp", gens).support_polygon(),
                                     loops)}
    if hpp is not None:
        parts["hpp_dlp"] = lambda: float(np.mean(
            [hpp.one_shot_dlp(arrays, gens, com, decoy)[0] for _ in range(loops)]))
    samples = {name: [] for name in parts}
    names = list(parts)
    for _ in range(repeats):
        for index in order_rng.permutation(len(names)):
            samples[names[index]].append(parts[names[index]]())
    return {f"warm_{name}_{gens}": median(values) for name, values in samples.items()}


def measure_checks(stance, gens, repeats, rng):
    """model.check(batch) per CoM (n = 1: per call), medians over repeats."""
    model = build_model(stance, "pp", gens)
    out = {}
    for n in BATCHES:
        batch = random_coms(rng, stance, n)
        loops = {1: 2000, 100: 500, 10_000: 20}[n]
        out[f"check_{n}"] = median(time_call(lambda: model.check(batch), loops) / n
                                   for _ in range(repeats))
        if n == BATCHES[-1]:
            out["outside"] = float(np.mean(~model.check(batch).equilibrium))
    out["edges"] = int(model.support_polygon().normals.shape[0])
    return out


def measure_qf(stance, repeats):
    try:
        build_model(stance, "qf")
    except ValueError as error:
        return {"error": str(error)}
    return {"qf": median(time_call(lambda: build_model(stance, "qf"), 200)
                         for _ in range(repeats))}


def hpp_pp_child(stance, gens, timeout):
    """hpp's PP build in a child process (killable): seconds, or None after ``timeout``."""
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as handle:
        json.dump({"points": stance.points.tolist(), "normals": stance.normals.tolist(),
                   "mu": float(stance.friction[0]), "mass": float(stance.mass),
                   "gens": gens}, handle)
        path = handle.name
    try:
        done = subprocess.run(module_command(__file__, "--hpp-pp-child", path), cwd=ROOT,
                              capture_output=True, text=True, timeout=timeout)
        if done.returncode != 0:
            return {"error": (done.stderr.strip().splitlines() or ["exit"])[-1]}
        return {"seconds": float(done.stdout.strip().splitlines()[-1])}
    except subprocess.TimeoutExpired:
        return {"timeout": timeout}
    finally:
        os.unlink(path)


def run_hpp_pp_child(path):
    with open(path) as handle:
        spec = json.load(handle)
    stance = ContactSet(np.array(spec["points"]), np.array(spec["normals"]),
                        friction=spec["mu"], mass=spec["mass"])
    print(HppEquilibrium(stance, spec["gens"], "PP").build_seconds)


# ----------------------------------------------------------------------------- report
def _ratios(per_stance, top, bottom):
    return median([s[top] / s[bottom] for s in per_stance
                   if np.isfinite(s.get(top, np.nan)) and np.isfinite(s.get(bottom, np.nan))])


def summarize(per_stance):
    keys = {k for s in per_stance for k, v in s.items()
            if isinstance(v, (int, float)) and not isinstance(v, bool)}
    summary = {k: median([s.get(k, np.nan) for s in per_stance]) for k in sorted(keys)}
    for m in GENERATORS:
        pivots = [s[f"pivots_{m}"] for s in per_stance if f"pivots_{m}" in s]
        if pivots:
            summary[f"pivots_{m}_range"] = [int(min(pivots)), int(max(pivots))]
        summary[f"empty_{m}_count"] = int(sum(s.get(f"empty_{m}", False) for s in per_stance))
        summary[f"unbounded_{m}_count"] = int(sum(not s.get(f"bounded_{m}", True)
                                                  and not s.get(f"empty_{m}", False)
                                                  for s in per_stance))
        summary[f"dlp_disagree_{m}_count"] = int(sum(s.get(f"dlp_disagree_{m}", False)
                                                     for s in per_stance))
        summary[f"pp_{m}_over_dlp"] = _ratios(per_stance, f"pp_{m}", f"hpp_dlp_{m}")
        if m in HPP_PP_GENERATORS:
            summary[f"pp_{m}_over_hpp_pp"] = _ratios(per_stance, f"pp_{m}", f"hpp_pp_{m}")
        if m in CDD_GENERATORS:
            summary[f"pp_{m}_over_cdd"] = _ratios(per_stance, f"pp_{m}", f"cdd_{m}")
    summary["pp_64_over_hpp_pp_8"] = _ratios(per_stance, "pp_64", "hpp_pp_8")
    for m in WARM_GENERATORS:
        summary[f"warm_pp_{m}_over_dlp"] = _ratios(per_stance, f"warm_pp_{m}",
                                                   f"warm_hpp_dlp_{m}")
    summary["cdd_skipped"] = sum(len(s["cdd_skipped"]) for s in per_stance)
    summary["failed"] = [f for s in per_stance for f in s["failed"].items()]
    summary["stances"] = len(per_stance)
    return summary


def verdict(value, target):
    if value is None or not np.isfinite(value):
        return "n/a"
    return "met" if value <= target else "**not met**"


def targets(results):
    """The issue's targets, row by row: (target, stance, measured, ratio, verdict)."""
    rows = []
    s = results["summary"]
    labels = {key: label for key, _, label in KINDS}
    for key, m in TARGET_ROWS:
        k = s[key]
        rows.append([f"pp build <= {PP_HPP_TARGET}x hpp PP build", f"{labels[key]}, m={m}",
                     f"{fmt_time(k[f'pp_{m}'])} / {fmt_time(k.get(f'hpp_pp_{m}'))}",
                     fmt_ratio(k.get(f"pp_{m}_over_hpp_pp")),
                     verdict(k.get(f"pp_{m}_over_hpp_pp"), PP_HPP_TARGET)])
    for key, m in TARGET_ROWS:
        k = s[key]
        rows.append([f"pp build <= {DLP_TARGET}x hpp one-shot DLP", f"{labels[key]}, m={m}",
                     f"{fmt_time(k[f'pp_{m}'])} / {fmt_time(k.get(f'hpp_dlp_{m}'))}",
                     fmt_ratio(k.get(f"pp_{m}_over_dlp")),
                     verdict(k.get(f"pp_{m}_over_dlp"), DLP_TARGET)])
    for key, m in TARGET_ROWS:
        k = s[key]
        rows.append([f"(warm) pp build <= {DLP_TARGET}x hpp one-shot DLP",
                     f"{labels[key]}, m={m}",
                     f"{fmt_time(k.get(f'warm_pp_{m}'))} / {fmt_time(k.get(f'warm_hpp_dlp_{m}'))}",
                     fmt_ratio(k.get(f"warm_pp_{m}_over_dlp")),
                     verdict(k.get(f"warm_pp_{m}_over_dlp"), DLP_TARGET)])
    for key, _, label in KINDS:
        k = s[key]
        rows.append([f"pp at 64 <= {PP64_TARGET}x hpp PP at 8", label,
                     f"{fmt_time(k['pp_64'])} / {fmt_time(k.get('hpp_pp_8'))}",
                     fmt_ratio(k.get("pp_64_over_hpp_pp_8")),
                     verdict(k.get("pp_64_over_hpp_pp_8"), PP64_TARGET)])
    for key, _, label in KINDS:
        for m in CHECK_GENERATORS:
            c = results["checks"][key][str(m)]
            rows.append([f"check <= {CHECK_TARGET * 1e9:.0f} ns/CoM at 10^4", f"{label}, m={m}",
                         fmt_time(c["check_10000"]), f"{c['check_10000'] / CHECK_TARGET:.2f}x",
                         verdict(c["check_10000"], CHECK_TARGET)])
    for key, label in results["qf_labels"].items():
        q = results["qf"][key]
        rows.append([f"qf build <= {QF_TARGET * 1e6:.0f} us", label, fmt_time(q.get("qf")),
                     fmt_ratio(q.get("qf", np.nan) / QF_TARGET),
                     verdict(q.get("qf"), QF_TARGET)])
    return rows


def render(results, args):
    info = results["machine"]
    s = results["summary"]
    lines = ["# pp by boundary tracing (issue 8)", "",
             f"Command: `{results['command']}` ({args.stances} held-out random stances per "
             f"kind, seed {args.seed}, plus the flat biped; {args.repeats} interleaved repeats "
             "in a random order per repeat; medians over repeats, then over stances).", "",
             f"Machine: {machine_line(info)}. Load average before / after the run: "
             f"{' '.join(f'{x:.2f}' for x in results['load_before'])} / "
             f"{' '.join(f'{x:.2f}' for x in info['load_average'])}; the run took "
             f"{info['seconds']:.0f} s.", ""]
    if results.get("hpp_note"):
        lines += [f"**hpp skipped**: {results['hpp_note']}", ""]
    lines += ["## Targets", "", "Ratio = measured / reference (or / target); median of the "
              "per-stance ratios. Builds are cold unless marked warm: one call per method per "
              "repeat, the methods interleaved, so each build finds the caches as the other "
              "methods left them (a node receiving a new stance). Warm = 10 back-to-back "
              "builds per sample (pp: the same stance; hpp DLP: each one-shot after an untimed "
              "solve of another stance), pp and hpp's DLP alternated: code and data caches "
              "hot, the best case of both. Every hpp DLP one-shot follows an untimed solve of "
              "another stance on the same object (qpOASES warm-starts from the last LP: the "
              "very same stance and CoM again would cost ~10 us instead of ~65 us, biped x 8)."
              " qf is measured warm.", ""]
    lines += [markdown_table(["target", "stance", "measured", "ratio", "verdict"],
                             targets(results)), ""]
    lines += ["## Build per stance (ContactSet made before the clock)", "",
              "pp = `build_model(stance, \"pp\", m)` + `support_polygon()`; cdd = the same with "
              "`projection=\"cdd\"`; hpp PP = `setNewContacts(PP)`; hpp DLP = `setNewContacts(DLP)`"
              " + one `computeEquilibriumRobustness`. Pivots: median [min-max] over stances, "
              "every trace of the stance (phase 1 included).", ""]
    header = ["stance", "m", "pp", "pivots", "traces", "vertices", "cdd", "pp / cdd",
              "hpp PP", "pp / hpp PP", "hpp one-shot DLP", "pp / DLP", "warm: pp / DLP"]
    rows = []
    for key, _, label in KINDS:
        k = s[key]
        for m in GENERATORS:
            low, high = k.get(f"pivots_{m}_range", (0, 0))
            rows.append([label, m, fmt_time(k[f"pp_{m}"]),
                         f"{k[f'pivots_{m}']:.0f} [{low}-{high}]", f"{k[f'traces_{m}']:.0f}",
                         f"{k[f'vertices_{m}']:.0f}", fmt_time(k.get(f"cdd_{m}")),
                         fmt_ratio(k.get(f"pp_{m}_over_cdd")), _hpp_pp_cell(results, key, m),
                         fmt_ratio(k.get(f"pp_{m}_over_hpp_pp")),
                         fmt_time(k.get(f"hpp_dlp_{m}")), fmt_ratio(k.get(f"pp_{m}_over_dlp")),
                         _warm_cell(k, m)])
    lines += [markdown_table(header, rows), ""]
    notes = []
    for key, _, label in KINDS:
        k = s[key]
        counts = ", ".join(f"m={m}: {k[f'empty_{m}_count']} empty, "
                           f"{k[f'unbounded_{m}_count']} unbounded" for m in (4, 64))
        notes.append(f"- {label}: {k['stances']} stances ({counts}); hpp DLP's verdict on "
                     f"the one-shot CoM against pp's, away from the boundary: "
                     f"{sum(k[f'dlp_disagree_{m}_count'] for m in GENERATORS)} disagreements; "
                     f"cdd dropped (> {args.cdd_limit:g} s): {k['cdd_skipped']}"
                     + (f"; failures: {k['failed']}" if k["failed"] else "")
                     + f"; 1-min load average before / after its builds: "
                     f"{results['loads'][key][0]:.2f} / {results['loads'][key][1]:.2f}.")
    h64 = results.get("hpp_pp_64", {})
    if h64:
        parts = []
        for key, _, label in KINDS:
            r = h64.get(key)
            if r is None:
                continue
            if "seconds" in r:
                parts.append(f"{label}: {fmt_time(r['seconds'])}")
            elif "timeout" in r:
                parts.append(f"{label}: did not finish in {r['timeout']:g} s (killed)")
            else:
                parts.append(f"{label}: failed ({r['error']})")
        notes.append("- hpp PP at m=64 (first stance of each kind, once, child process, not "
                     "interleaved): " + "; ".join(parts) + ".")
    lines += notes + [""]
    lines += ["Where a trace build's time goes (first stance of each kind, warm: 10 "
              "back-to-back calls per sample, the parts interleaved, medians): pp = the whole "
              "build as above; set-up = `SupportSystem.of_stance` (generators, M, L, b: what "
              "pp's build runs first); tracing.py = `trace_system(system)` (the kernel's Python"
              " wrapper, every trace, the polygon's assembly); one C trace = the raw "
              "`_kernel.trace` from direction (1, 0); rest = pp - set-up - tracing.py "
              "(build_model, the model object).", ""]
    rows = []
    for key, _, label in KINDS:
        for m in GENERATORS:
            b = results["breakdown"][key][str(m)]
            per = b["kernel"] / max(b["kernel_pivots"] * b["columns"], 1)
            rest = b["pp"] - b["setup"] - b["tracing"]
            rows.append([label, m, fmt_time(b["pp"]), fmt_time(b["setup"]),
                         fmt_time(b["tracing"]), fmt_time(b["kernel"]),
                         fmt_time(rest) if rest > 0 else "~0",
                         b["kernel_pivots"], b["columns"], f"{per * 1e9:.1f} ns"])
    lines += [markdown_table(["stance", "m", "pp", "set-up", "tracing.py",
                              "one C trace", "rest", "its pivots", "columns",
                              "C per column per pivot"], rows), ""]
    lines += ["## Check with exact margins", "",
              "`model.check(coms)` on a pp model (verdicts and signed distances, C kernel); "
              "n = 1 is per call, the others per CoM; CoMs from `random_coms`.", ""]
    rows = []
    for key, _, label in KINDS:
        for m in CHECK_GENERATORS:
            c = results["checks"][key][str(m)]
            rows.append([label, m, f"{c['edges']:.0f}", f"{100 * c['outside']:.0f} %",
                         fmt_time(c["check_1"]), fmt_time(c["check_100"]),
                         fmt_time(c["check_10000"])])
    lines += [markdown_table(["stance", "m", "edges", "CoMs outside", "n=1 per call",
                              "n=100 per CoM", "n=10^4 per CoM (<= 50 ns)"], rows), ""]
    lines += ["## qf build", "", "`build_model(stance, \"qf\")` on quasi-flat stances (random "
              "stances with normals within 0.9 atan(mu) of the vertical, mu = 0.3, the tests' "
              "rule; and the flat biped).", ""]
    rows = [[label, results["qf"][key]["stances"], fmt_time(results["qf"][key].get("qf"))]
            for key, label in results["qf_labels"].items()]
    lines += [markdown_table(["stance", "stances", "qf build"], rows), ""]
    asan = results.get("asan")
    if asan:
        lines += ["## AddressSanitizer", "", asan["summary"], ""]
    return "\n".join(lines)


def _warm_cell(k, m):
    if f"warm_pp_{m}" not in k:
        return "-"
    return (f"{fmt_time(k[f'warm_pp_{m}'])} / {fmt_time(k.get(f'warm_hpp_dlp_{m}'))} = "
            f"{fmt_ratio(k.get(f'warm_pp_{m}_over_dlp'))}")


def _hpp_pp_cell(results, key, m):
    k = results["summary"][key]
    if m in HPP_PP_GENERATORS:
        return fmt_time(k.get(f"hpp_pp_{m}"))
    r = results.get("hpp_pp_64", {}).get(key) if m == 64 else None
    if r and "seconds" in r:
        return f"{fmt_time(r['seconds'])} (1 stance)"
    if r and "timeout" in r:
        return f"> {r['timeout']:g} s (1 stance)"
    return "-"


# ----------------------------------------------------------------------------- main
def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--stances", type=int, default=8, help="random stances per kind")
    parser.add_argument("--repeats", type=int, default=9, help="interleaved repeats")
    parser.add_argument("--seed", type=int, default=SEED)
    parser.add_argument("--cdd-limit", type=float, default=1.0,
                        help="[s] drop cdd for a stance whose build takes longer")
    parser.add_argument("--hpp64-timeout", type=float, default=120.0,
                        help="[s] for hpp's PP at m=64 (0: skip it)")
    parser.add_argument("--quick", action="store_true",
                        help="smoke run: 2 stances, 3 repeats, no hpp PP at 64")
    parser.add_argument("--asan", action="store_true",
                        help="also run benchmarks/asan_kernel.py and report it")
    parser.add_argument("--hpp-pp-child", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.hpp_pp_child:
        load_hpp()
        run_hpp_pp_child(args.hpp_pp_child)
        return None
    if args.quick:
        args.stances, args.repeats, args.hpp64_timeout = 2, 3, 0.0
    load_before = list(os.getloadavg())
    hpp_module = load_hpp()
    hpp_note = None if hpp_module else hpp_reference.HPP_IMPORT_ERROR
    if hpp_note:
        print(f"bench_pp: skipping hpp columns: {hpp_note}", file=sys.stderr)
    hpp = Hpp(hpp_module) if hpp_module else None
    started = time.perf_counter()
    order_rng = np.random.default_rng([args.seed, 99])
    com_rng = np.random.default_rng([args.seed, 98])
    summary, raw, checks, breakdown, hpp64, loads = {}, {}, {}, {}, {}, {}
    for key, contacts, label in KINDS:
        loads[key] = [os.getloadavg()[0]]
        stances = stances_of(key, contacts, args.stances, args.seed)
        coms = [random_coms(com_rng, stance, 1)[0] for stance in stances]
        if len(stances) > 1:        # the decoy of stance i: the next one of its kind
            decoys = [as_decoy(stances[(i + 1) % len(stances)], coms[(i + 1) % len(stances)])
                      for i in range(len(stances))]
        else:                       # the flat biped's: a held-out random biped
            other = random_stance(np.random.default_rng([args.seed, 97]), 2)
            decoys = [as_decoy(other, random_coms(com_rng, other, 1)[0])]
        per_stance = []
        for index, (stance, com, decoy) in enumerate(zip(stances, coms, decoys)):
            per_stance.append(measure_builds(stance, args, order_rng, com, hpp, decoy))
            for m in WARM_GENERATORS:
                per_stance[-1].update(measure_warm(stance, m, args.repeats, order_rng, com,
                                                   hpp, decoy))
            print(f"{label} #{index}: " + ", ".join(
                f"pp{m} {fmt_time(per_stance[-1].get(f'pp_{m}'))}" for m in GENERATORS)
                + f", hpp PP8 {fmt_time(per_stance[-1].get('hpp_pp_8'))}, DLP8 "
                f"{fmt_time(per_stance[-1].get('hpp_dlp_8'))}", flush=True)
        raw[key] = per_stance
        summary[key] = summarize(per_stance)
        loads[key].append(os.getloadavg()[0])
        breakdown[key] = {str(m): build_breakdown(stances[0], m, args.repeats, order_rng)
                          for m in GENERATORS}
        check_rows = {m: [measure_checks(st, m, args.repeats, com_rng) for st in stances]
                      for m in CHECK_GENERATORS}
        checks[key] = {str(m): {k: median([r[k] for r in rows]) for k in rows[0]}
                       for m, rows in check_rows.items()}
        if hpp is not None and args.hpp64_timeout > 0:
            hpp64[key] = hpp_pp_child(stances[0], 64, args.hpp64_timeout)
            print(f"{label}: hpp PP at 64: {hpp64[key]}", flush=True)
    qf, qf_labels = {}, {}
    for key, contacts, label in KINDS:
        max_tilt = 0.9 * np.arctan(FRICTION)
        stances = stances_of(key, contacts, args.stances, args.seed, max_tilt=max_tilt)
        rows = [measure_qf(st, args.repeats) for st in stances]
        good = [r["qf"] for r in rows if "qf" in r]
        qf_labels[key] = label if contacts is None else f"quasi-flat {label}"
        qf[key] = {"qf": median(good), "stances": len(good),
                   "refused": [r["error"] for r in rows if "error" in r]}
    info = machine()
    info["seconds"] = time.perf_counter() - started
    command = " ".join(["python -m benchmarks.bench_pp"] + (sys.argv[1:] if argv is None else argv))
    results = {"command": command, "machine": info, "load_before": load_before,
               "args": vars(args), "hpp_note": hpp_note, "summary": summary,
               "checks": checks, "qf": qf, "qf_labels": qf_labels, "breakdown": breakdown,
               "hpp_pp_64": hpp64, "loads": loads, "per_stance": raw}
    if args.asan:
        results["asan"] = run_asan()
    results["targets"] = targets(results)
    markdown = render(results, args)
    # a smoke run never overwrites the full run's figures
    json_path, md_path = write_results("pp_quick" if args.quick else "pp", results, markdown)
    print(markdown)
    print(f"bench_pp: wrote {md_path} and {json_path} in {info['seconds']:.0f} s")
    return results


def run_asan() -> dict:
    done = subprocess.run(module_command("asan_kernel", "--json"), cwd=ROOT,
                          capture_output=True, text=True)
    try:
        return json.loads(done.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return {"summary": f"asan_kernel.py exit {done.returncode}: "
                           f"{(done.stderr.strip().splitlines() or [''])[-1]}"}


if __name__ == "__main__":
    main()
