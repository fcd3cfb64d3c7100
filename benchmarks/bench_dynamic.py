#!/usr/bin/env python3
"""Issue 18's measurements: dynamic equilibrium (CoM accelerations), side by side with
hpp-centroidal-dynamics' ``computeEquilibriumRobustness(com, acc)`` (DLP), in one run.

    .venv/bin/python -m benchmarks.bench_dynamic [--stances 3] [--repeats 7] [--quick]
    (make bench runs it with LD_LIBRARY_PATH set for hpp-centroidal-dynamics)

Stances: the flat biped of ``examples.biped_stance`` (default tangents, so that hpp's
generators are ours) and ``--stances`` held-out random stances per kind
(``examples.random_stance(rng, contacts)``, rng = default_rng([--seed, contacts])) for
bipeds (2 rectangles, 8 points) and 4 contacts (16 points), at 8 and 64 generators,
emax = 0 (hpp's checks have none), mu = 0.3, 54 kg. Every ContactSet, model and hpp
object is made before the clocks start; CoMs from ``examples.random_coms`` (the contacts'
box grown 10 %, 0.9 m above the highest contact), accelerations uniform in the disk
|a_xy| <= 3 m/s^2 and a_z in [-3, 3] m/s^2.

Per stance and generator count, repeated ``--repeats`` times with ours and hpp's
interleaved (GC paused), medians over repeats, then over stances, of:

Per-stance preparation is left out of every timing, as hpp's ``setNewContacts`` is: each
timed model was built and answered one other acceleration before its clock starts (so it
holds its wrench matrices, and no region of a timed acceleration).

- pair: ``model.check(coms, accelerations=accs)`` on a batch of distinct pairs (verdicts
  and exact margins; a fresh pp model per repeat, so no region comes from the cache),
  per pair; and one call per pair (``check(com[None], accelerations=acc[None])``);
  hpp: one ``computeEquilibriumRobustness(com, acc)`` per pair;
- one acceleration: 1000 CoMs at one acceleration, ``check`` on a fresh model (one trace,
  one polygon, 1000 distances) against hpp's 1000 calls;
- ``acceleration_polygon(com, a_z)`` per CoM, and ``max_acceleration(com, direction)``
  per call (random 3-D directions), each against one hpp DLP call (hpp's Python bindings
  expose neither ``findMaximumAcceleration`` nor an acceleration polygon);
- lp (``build_model(stance, "lp")``): per pair, one persistent HiGHS LP each.

Verdict agreement: our verdicts against the sign of hpp's robustness on every pair timed,
CoMs within 1e-6 m of the boundary left out.
Writes benchmarks/results/dynamic.{json,md} (--quick: dynamic_quick.*, not kept in git).
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np

from benchmarks.common import (fmt_time, machine, machine_line, markdown_table, median, paused_gc,
                               stances_of, write_results)
from benchmarks.hpp_reference import HPP_IMPORT_ERROR, HppEquilibrium, load_hpp
from robust_equilibrium_ros import build_model
from robust_equilibrium_ros.examples import random_coms

SEED = 180518
GENERATORS = (8, 64)
KINDS = (("flat", None, "flat biped (examples.biped_stance)"),
         ("2", 2, "biped (2 contacts, 8 points)"), ("4", 4, "4 contacts (16 points)"))
PAIR_TARGET, BATCH_TARGET = 0.25, 0.005
BATCH = 1000


def fmt_ratio(value: float) -> str:
    """Three significant digits: the targets (0.25x, 0.005x) need more than two decimals."""
    return "n/a" if value is None or not np.isfinite(value) else f"{value:.3g}x"


def accelerations(rng, count):
    radius = 3.0 * np.sqrt(rng.uniform(0, 1, count))
    angle = rng.uniform(0, 2 * np.pi, count)
    return np.column_stack([radius * np.cos(angle), radius * np.sin(angle),
                            rng.uniform(-3, 3, count)])


def timed(function) -> float:
    with paused_gc():
        started = time.perf_counter()
        function()
        return time.perf_counter() - started


def warmed(model, com):
    """The model after one untimed check at an acceleration the timed calls never use."""
    model.check(com[None], accelerations=[[0.0, 0.0, 0.123]])
    return model


def hpp_calls(equilibrium, coms, accs):
    out = [equilibrium.computeEquilibriumRobustness(c, a) for c, a in zip(coms, accs)]
    return out


def measure(stance, m, args, rng, hpp_ok):
    """Interleaved medians of one stance and generator count: {task: seconds per unit}."""
    pairs = args.pairs if m <= 8 else max(20, args.pairs // 4)
    coms = random_coms(rng, stance, pairs)
    accs = accelerations(rng, pairs)
    one_com = random_coms(rng, stance, BATCH)
    one_acc = np.tile(accelerations(rng, 1), (BATCH, 1))
    directions = rng.normal(size=(pairs, 3))
    polygon_coms = coms[: max(10, pairs // 4)]
    hpp = HppEquilibrium(stance, m, "DLP").equilibrium if hpp_ok else None
    hpp_batch = BATCH if m <= 8 else 200          # hpp at 64 generators: ms per call
    times = {key: [] for key in ("pair_batch", "pair_call", "batch", "acc_polygon",
                                 "max_acc", "lp_pair", "hpp_pair", "hpp_batch")}
    agreement = [0, 0]
    for _ in range(args.repeats):
        # per-stance preparation is not timed (as hpp's setNewContacts is not): each model
        # has answered one other acceleration before, so the timed calls pay for their
        # accelerations only (every region a cache miss)
        models = [warmed(build_model(stance, "pp", m), coms[0]) for _ in range(3)]
        lp = warmed(build_model(stance, "lp", m), coms[0])
        lone = [warmed(build_model(stance, "pp", m), coms[0])]
        tasks = ["pair_batch", "pair_call", "batch", "acc_polygon", "max_acc", "lp_pair"]
        if hpp is not None:
            tasks += ["hpp_pair", "hpp_batch"]
        results = {}
        for index in rng.permutation(len(tasks)):
            task = tasks[index]
            if task == "pair_batch":
                model = models[0]
                elapsed = timed(lambda: results.__setitem__(
                    "ours", model.check(coms, accelerations=accs)))
                times[task].append(elapsed / pairs)
            elif task == "pair_call":
                model = lone[0]
                elapsed = timed(lambda: [model.check(c[None], accelerations=a[None])
                                         for c, a in zip(coms, accs)])
                times[task].append(elapsed / pairs)
            elif task == "batch":
                model = models[1]
                times[task].append(timed(lambda: model.check(one_com, accelerations=one_acc)))
            elif task == "acc_polygon":
                model = models[2]
                elapsed = timed(lambda: [model.acceleration_polygon(c, a[2])
                                         for c, a in zip(polygon_coms, accs)])
                times[task].append(elapsed / len(polygon_coms))
            elif task == "max_acc":
                model = models[2]
                elapsed = timed(lambda: [model.max_acceleration(c, d)
                                         for c, d in zip(coms, directions)])
                times[task].append(elapsed / pairs)
            elif task == "lp_pair":
                times[task].append(timed(lambda: lp.check(coms, accelerations=accs)) / pairs)
            elif task == "hpp_pair":
                elapsed = timed(lambda: results.__setitem__("hpp", hpp_calls(hpp, coms, accs)))
                times[task].append(elapsed / pairs)
            elif task == "hpp_batch":
                elapsed = timed(lambda: hpp_calls(hpp, one_com[:hpp_batch],
                                                  one_acc[:hpp_batch]))
                times[task].append(elapsed * BATCH / hpp_batch)
        if "hpp" in results:
            ours = results["ours"]
            for (status, robustness), inside, margin in zip(results["hpp"], ours.equilibrium,
                                                            ours.margin):
                if str(status).endswith("OPTIMAL") and abs(margin) > 1e-6:
                    agreement[0] += 1
                    agreement[1] += int((robustness > 0) != bool(inside))
    out = {key: median(values) for key, values in times.items()}
    out["pairs"] = pairs
    out["compared"], out["disagree"] = agreement
    out["hpp_batch_calls_timed"] = hpp_batch
    return out


def summarize(rows):
    keys = rows[0].keys()
    out = {}
    for key in keys:
        values = [row[key] for row in rows]
        out[key] = sum(values) if key in ("compared", "disagree") else median(values)
    for name, ours, theirs in (("pair_ratio", "pair_batch", "hpp_pair"),
                               ("pair_call_ratio", "pair_call", "hpp_pair"),
                               ("batch_ratio", "batch", "hpp_batch"),
                               ("acc_polygon_ratio", "acc_polygon", "hpp_pair"),
                               ("max_acc_ratio", "max_acc", "hpp_pair"),
                               ("lp_pair_ratio", "lp_pair", "hpp_pair")):
        out[name] = median([row[ours] / row[theirs] for row in rows
                            if row.get(theirs) and np.isfinite(row[theirs])])
    return out


def markdown(results, args, info, started, finished) -> str:
    lines = ["# Dynamic equilibrium: CoM accelerations (issue 18)", "",
             f"Command: `python -m benchmarks.bench_dynamic --stances {args.stances} --repeats "
             f"{args.repeats} --pairs {args.pairs}` ({args.stances} held-out random stances "
             f"per kind, seed {SEED}, plus the flat biped; ours and hpp interleaved in a "
             "random order per repeat; medians over repeats, then over stances; ratios "
             "are medians of the per-stance ratios).", "",
             f"Machine: {machine_line(info)}. Load average before / after the run: "
             f"{' '.join(f'{x:.2f}' for x in started)} / "
             f"{' '.join(f'{x:.2f}' for x in finished)}.", ""]
    if results.get("hpp_error"):
        lines += [f"hpp unavailable: {results['hpp_error']}", ""]
    lines += ["## Targets", ""]
    target_rows = []
    for key, _, label in KINDS:
        for m in GENERATORS:
            s = results["summary"].get(f"{key}x{m}")
            if not s or not np.isfinite(s.get("hpp_pair", np.nan)):
                continue
            for name, measured, reference, ratio, target in (
                    ("per pair, exact margin, batch of distinct accelerations <= 0.25x hpp "
                     "DLP per call", s["pair_batch"], s["hpp_pair"], s["pair_ratio"],
                     PAIR_TARGET),
                    ("1000 CoMs at one acceleration <= 0.005x hpp's 1000 calls", s["batch"],
                     s["hpp_batch"], s["batch_ratio"], BATCH_TARGET)):
                verdict = "met" if ratio <= target else "**not met**"
                target_rows.append([name, f"{label}, m={m}",
                                    f"{fmt_time(measured)} / {fmt_time(reference)}",
                                    fmt_ratio(ratio), verdict])
    lines += [markdown_table(["target", "stance", "measured", "ratio", "verdict"],
                             target_rows), ""]
    lines += ["## All measurements (per unit: pair, call or polygon; batch: 1000 CoMs)", ""]
    rows = []
    for key, _, label in KINDS:
        for m in GENERATORS:
            s = results["summary"].get(f"{key}x{m}")
            if not s:
                continue
            rows.append([label, m, fmt_time(s["pair_batch"]), fmt_time(s["pair_call"]),
                         fmt_time(s["hpp_pair"]), fmt_ratio(s["pair_ratio"]),
                         fmt_ratio(s["pair_call_ratio"]), fmt_time(s["batch"]),
                         fmt_time(s["hpp_batch"]), fmt_ratio(s["batch_ratio"]),
                         fmt_time(s["acc_polygon"]), fmt_time(s["max_acc"]),
                         fmt_time(s["lp_pair"]), f"{s['disagree']} / {s['compared']}"])
    lines += [markdown_table(
        ["stance", "m", "pp per pair (batch)", "pp per pair (one call each)", "hpp DLP per call",
         "batch / hpp", "one call / hpp", "pp 1000 CoMs at one a", "hpp 1000 calls",
         "ratio", "acceleration polygon per CoM", "max_acceleration per call",
         "lp per pair", "verdicts: disagree / compared"], rows), ""]
    lines += ["hpp 1000 calls at 64 generators: 200 calls timed, scaled to 1000. "
              "acceleration polygon and max_acceleration have no hpp counterpart in its "
              "Python bindings; compare them with one DLP call (column 'hpp DLP per call').",
              ""]
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--stances", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--pairs", type=int, default=200)
    parser.add_argument("--seed", type=int, default=SEED)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    if args.quick:
        args.stances, args.repeats, args.pairs = 1, 2, 40
    started = os.getloadavg()
    info = machine()
    hpp_ok = load_hpp() is not None
    rng = np.random.default_rng(args.seed)
    results = {"machine": info, "per_stance": {}, "summary": {},
               "hpp_error": None if hpp_ok else HPP_IMPORT_ERROR}
    for key, contacts, label in KINDS:
        stances = stances_of(contacts, args.stances, args.seed)
        for m in GENERATORS:
            rows = [measure(stance, m, args, rng, hpp_ok) for stance in stances]
            results["per_stance"][f"{key}x{m}"] = rows
            results["summary"][f"{key}x{m}"] = summarize(rows)
            s = results["summary"][f"{key}x{m}"]
            print(f"{label} m={m}: pair {fmt_time(s['pair_batch'])} vs hpp "
                  f"{fmt_time(s['hpp_pair'])} ({fmt_ratio(s['pair_ratio'])}); 1000 at one a "
                  f"{fmt_time(s['batch'])} vs {fmt_time(s['hpp_batch'])} "
                  f"({fmt_ratio(s['batch_ratio'])}); disagree {s['disagree']}/{s['compared']}",
                  flush=True)
    finished = os.getloadavg()
    results["load_before"], results["load_after"] = started, finished
    text = markdown(results, args, info, started, finished)
    json_path, md_path = write_results("dynamic_quick" if args.quick else "dynamic",
                                       results, text)
    print(f"wrote {json_path} and {md_path}")


if __name__ == "__main__":
    main()
