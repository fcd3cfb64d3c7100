#!/usr/bin/env python3
"""The warm chains of pair_margins (issue 18 items 2 and 6): per (CoM, acceleration) pair of
a batch of distinct accelerations, pp with warm chains (the default), pp with every region
traced (cold, ``PairMargins.warm = False``) and hpp's DLP
(``computeEquilibriumRobustness(com, acc)``) on the same pairs, side by side.

Two kinds of batch of ``--points`` pairs:

- ``trajectory``: a planner's CoM trajectory (consecutive knots close): the CoM on an
  ellipse over the feet, a(t) = (2 sin 2 pi t, 1.5 cos 2 pi t, sin 4 pi t) m/s^2 with a
  random phase per stance, t over the knots;
- ``random``: every pair drawn on its own (|a_xy| <= 2 m/s^2, a_z in [-2, 2]), the worst
  case for warm chains (a nearby region of the batch is seldom the same chain of bases).

Stances: the node's demo stance (examples.biped_stance, step 0.1 m) and ``--stances``
held-out random stances (examples.random_stance, 2 and 4 contacts), m = 8 and 16. Per
stance and kind, ``--repeats`` rounds, each on a fresh batch of its own (the warm model
keeps its chain library across calls: a batch it had seen would flatter it), timing warm,
cold and hpp in a random order; medians over rounds, then over stances. The table also
gives where the regions came from (checked warm chains, repaired ones, traced) and the
traces' simplex pivots, which do not depend on the machine's load.

    python -m benchmarks.bench_pair_chains [--stances 3] [--repeats 7] [--points 100] [--quick]

Results: benchmarks/results/pair_chains.{md,json} (--quick: the same files).
"""
from __future__ import annotations

import argparse
import os

import numpy as np

from benchmarks.bench_dynamic import fmt_ratio, hpp_calls, timed
from benchmarks.common import (fmt_time, machine, machine_line, markdown_table, median,
                               write_results)
from benchmarks.hpp_reference import HPP_IMPORT_ERROR, HppEquilibrium, load_hpp
from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.examples import biped_stance, random_stance


def trajectory(rng, stance, count: int, kind: str):
    """(coms (count, 3), accelerations (count, 3)) of one batch (module docstring)."""
    centre = stance.points[:, :2].mean(axis=0)
    height = stance.points[:, 2].max() + 0.9
    if kind == "trajectory":
        t = np.linspace(0.0, 1.0, count)
        phase = rng.uniform(0, 2 * np.pi)
        coms = np.column_stack([centre[0] + 0.1 * np.sin(2 * np.pi * t + phase),
                                centre[1] + 0.1 * np.cos(2 * np.pi * t + phase),
                                height + 0.02 * np.sin(2 * np.pi * t)])
        accelerations = np.column_stack([2.0 * np.sin(2 * np.pi * t + phase),
                                         1.5 * np.cos(2 * np.pi * t + phase),
                                         np.sin(4 * np.pi * t + phase)])
        return coms, accelerations
    coms = np.column_stack([centre + rng.normal(0, 0.1, (count, 2)), np.full(count, height)])
    accelerations = np.column_stack([rng.uniform(-2, 2, (count, 2)),
                                     rng.uniform(-2, 2, count)])
    return coms, accelerations


def measure(stance, m, kind, args, rng, hpp_ok) -> dict:
    """One stance, m and kind: every round its own fresh batch (the warm model's chain
    library, kept across calls, never sees a batch twice), warm, cold and hpp timed on it
    in a random order."""
    warm, cold = (build_model(stance, "pp", m) for _ in range(2))
    cold._pair_margins.warm = False
    hpp = HppEquilibrium(stance, m, "DLP").equilibrium if hpp_ok else None
    coms, accelerations = trajectory(rng, stance, args.points, kind)
    warm.check(coms, accelerations=accelerations)        # untimed: imports, first calls
    cold.check(coms, accelerations=accelerations)
    if hpp is not None:
        hpp_calls(hpp, coms, accelerations)
    times = {"warm": [], "cold": [], "hpp": []}
    pairs, cold_pairs = warm._pair_margins, cold._pair_margins
    before = (pairs.checked, pairs.repaired, pairs.traced, pairs.pivots, cold_pairs.pivots)
    differ, largest, equal = 0, 0.0, []
    for _ in range(args.repeats):
        coms, accelerations = trajectory(rng, stance, args.points, kind)
        results = {}
        tasks = {"warm": lambda: results.setdefault(
                     "warm", warm.check(coms, accelerations=accelerations)),
                 "cold": lambda: results.setdefault(
                     "cold", cold.check(coms, accelerations=accelerations))}
        if hpp is not None:
            tasks["hpp"] = lambda: hpp_calls(hpp, coms, accelerations)
        names = list(tasks)
        for index in rng.permutation(len(names)):
            times[names[index]].append(timed(tasks[names[index]]) / args.points)
        ours, reference = results["warm"], results["cold"]
        finite = np.isfinite(ours.margin) & np.isfinite(reference.margin)
        differ += int((ours.equilibrium != reference.equilibrium).sum())
        largest = max(largest, float(np.abs(ours.margin - reference.margin)[finite].max()))
        equal.append(float(np.mean(ours.margin[finite] == reference.margin[finite])))
    counts = [now - then for now, then in zip((pairs.checked, pairs.repaired, pairs.traced,
                                               pairs.pivots, cold_pairs.pivots), before)]
    return {"warm": median(times["warm"]), "cold": median(times["cold"]),
            "hpp": median(times["hpp"]) if times["hpp"] else None,
            "checked": counts[0], "repaired": counts[1], "traced": counts[2],
            "pivots": counts[3], "cold_pivots": counts[4],
            "verdicts_differ": differ, "max_margin_difference": largest,
            "bits_equal": median(equal)}


def stances(args):
    points, normals, _ = biped_stance(step_length=0.1)
    # the default tangents, as hpp's generators follow them
    yield "flat biped (examples.biped_stance, step 0.1 m)", ContactSet(
        points, normals, friction=0.3, mass=54.0)
    for contacts in (2, 4):
        rng = np.random.default_rng([args.seed, contacts])
        for _ in range(args.stances):
            yield f"random, {contacts} contacts", random_stance(rng, contacts)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--stances", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--points", type=int, default=100)
    parser.add_argument("--seed", type=int, default=180618)
    parser.add_argument("--quick", action="store_true", help="1 stance per kind, 3 repeats")
    args = parser.parse_args(argv)
    if args.quick:
        args.stances, args.repeats = 1, 3
    hpp_ok = load_hpp() is not None
    info, load_before = machine(), os.getloadavg()
    rng = np.random.default_rng(args.seed)
    groups: dict[tuple, list[dict]] = {}
    for label, stance in stances(args):
        for m in (8, 16):
            for kind in ("trajectory", "random"):
                row = measure(stance, m, kind, args, rng, hpp_ok)
                groups.setdefault((label, m, kind), []).append(row)
                print(label, m, kind, {k: v for k, v in row.items()}, flush=True)
    table, records = [], []
    for (label, m, kind), rows in groups.items():
        def med(key):
            values = [r[key] for r in rows if r[key] is not None]
            return median(values) if values else None
        warm, cold, hpp = med("warm"), med("cold"), med("hpp")
        ratio = [r["warm"] / r["hpp"] for r in rows if r["hpp"]]
        total = sum(r["checked"] + r["repaired"] + r["traced"] for r in rows)
        record = {"stance": label, "m": m, "kind": kind, "stances": len(rows),
                  "warm_us": warm * 1e6, "cold_us": cold * 1e6,
                  "hpp_us": None if hpp is None else hpp * 1e6,
                  "warm_over_hpp": median(ratio) if ratio else None,
                  "warm_over_cold": median([r["warm"] / r["cold"] for r in rows]),
                  "checked": sum(r["checked"] for r in rows) / total,
                  "repaired": sum(r["repaired"] for r in rows) / total,
                  "pivots_over_cold": sum(r["pivots"] for r in rows)
                  / max(1, sum(r["cold_pivots"] for r in rows)),
                  "verdicts_differ": sum(r["verdicts_differ"] for r in rows),
                  "max_margin_difference": max(r["max_margin_difference"] for r in rows),
                  "bits_equal": median([r["bits_equal"] for r in rows])}
        records.append(record)
        table.append([label, m, kind, fmt_time(warm), fmt_time(cold),
                      "n/a" if hpp is None else fmt_time(hpp),
                      fmt_ratio(record["warm_over_hpp"]), fmt_ratio(record["warm_over_cold"]),
                      f"{record['checked']:.0%} / {record['repaired']:.0%}",
                      f"{record['pivots_over_cold']:.2f}", str(record["verdicts_differ"]),
                      f"{record['max_margin_difference']:.1e}", f"{record['bits_equal']:.0%}"])
    lines = ["# Warm chains of pair_margins (issue 18)", "",
             f"Command: `python -m benchmarks.bench_pair_chains --stances {args.stances} "
             f"--repeats {args.repeats} --points {args.points}` (per pair of a batch of "
             f"{args.points} distinct accelerations, a fresh batch per round; warm, cold and "
             "hpp interleaved in a random order per round; medians over rounds, then over "
             "stances; ratios are "
             "medians of the per-stance ratios).", "",
             f"Machine: {machine_line(info)}. Load average before / after: "
             f"{' '.join(f'{x:.2f}' for x in load_before)} / "
             f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}.", "",
             "" if hpp_ok else f"hpp unavailable: {HPP_IMPORT_ERROR}", ""]
    lines += [markdown_table(
        ["stance", "m", "batch", "pp warm per pair", "pp cold per pair", "hpp DLP per call",
         "warm / hpp", "warm / cold", "regions checked / repaired", "pivots warm / cold",
         "verdicts differ", "max margin difference [m]", "margins bit-equal"], table)]
    write_results("pair_chains", {"machine": info, "rows": records}, "\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
