"""The public path ``build_model(ContactSet(points, normals, friction=mu, mass=m), "pp",
8).support_polygon()`` and its parts, on this tree, optionally side by side with another
checkout of the package (e.g. main) in one run.

Stances: the flat biped, held-out bipeds and 4 contacts (examples.random_stance, seed
170017, 5 each), 8 generators, inner pyramids; raw float64 arrays (points, normals, mu
per point). Tasks (public API only, so that any checkout runs them):

- ContactSet: ``ContactSet(points, normals, friction=mu, mass=m)``;
- ContactSet + build_model: the public path above, polygon included;
- build_model (ContactSet built): the same on a ContactSet made beforehand;
- build_from_arrays: the one C call from the raw arrays, polygon included;
- the C call alone (``_kernel.stance_polygon``): what the rest is measured against.

Cold: per repeat every task runs once, all tasks in a fresh random order (each follows
other work); warm: the third of 3 back-to-back calls. Medians per stance, then over
stances. With ``--compare DIR`` each round runs the tasks in one subprocess per tree
(this one and DIR, alternating, the same seeds), so both trees see the same machine.

    PYTHONPATH=$PWD python -m benchmarks.bench_build_model [--repeats 40] [--rounds 4]
        [--compare /path/to/other/checkout] [--out]      # --out: results/build_model.md
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

SEED = 170017
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
TASKS = ("ContactSet", "ContactSet + build_model", "build_model (ContactSet built)",
         "build_from_arrays", "C call alone")


def stances():
    from benchmarks.common import flat_biped
    from robust_equilibrium_ros.examples import random_stance
    yield "flat biped x 8", [flat_biped()]
    for name, contacts in (("biped x 8", 2), ("4 contacts x 8", 4)):
        rng = np.random.default_rng([SEED, contacts])
        yield name, [random_stance(rng, contacts) for _ in range(5)]


def tasks(stance) -> dict:
    from robust_equilibrium_ros import ContactSet, _kernel, build_from_arrays, build_model
    from robust_equilibrium_ros.examples import MASS
    points, normals = np.array(stance.points), np.array(stance.normals)
    mu = np.array(stance.friction)
    built = ContactSet(points, normals, friction=mu, mass=MASS)
    return {
        "ContactSet": lambda: ContactSet(points, normals, friction=mu, mass=MASS),
        "ContactSet + build_model": lambda: build_model(
            ContactSet(points, normals, friction=mu, mass=MASS), "pp", 8).support_polygon(),
        "build_model (ContactSet built)": lambda: build_model(built, "pp", 8).support_polygon(),
        "build_from_arrays": lambda: build_from_arrays(points, normals, mu, MASS, None, 9.81,
                                                       "pp", 8).support_polygon(),
        "C call alone": lambda: _kernel.stance_polygon(points, normals, mu, MASS, None, 9.81,
                                                       8, 0.0, 0),
    }


def timed(function) -> float:
    started = time.perf_counter()
    function()
    return time.perf_counter() - started


def measure(repeats: int, seed: int) -> dict:
    """{stance label: {task: (cold, warm)}} [s], medians per stance then over stances."""
    rng = np.random.default_rng(seed)
    results = {}
    for label, stance_list in stances():
        per_stance = []
        for stance in stance_list:
            jobs = tasks(stance)
            cold = {name: [] for name in jobs}
            warm = {name: [] for name in jobs}
            for _ in range(repeats):
                for name in rng.permutation(list(jobs)):
                    cold[name].append(timed(jobs[name]))
            for _ in range(repeats):
                for name, job in jobs.items():
                    job(), job()
                    warm[name].append(timed(job))
            per_stance.append({name: (np.median(cold[name]), np.median(warm[name]))
                               for name in jobs})
        results[label] = {name: [float(np.median([s[name][i] for s in per_stance]))
                                 for i in (0, 1)] for name in TASKS}
    return results


def run_tree(tree: str, repeats: int, seed: int) -> dict:
    """measure() in a subprocess that imports the package from ``tree``."""
    # the package from the tree, this script (and benchmarks.common) from this checkout
    shelf = tempfile.mkdtemp(prefix="bench_build_model_")
    os.symlink(os.path.join(tree, "robust_equilibrium_ros"),
               os.path.join(shelf, "robust_equilibrium_ros"))
    environment = dict(os.environ, PYTHONPATH=os.pathsep.join([shelf, ROOT]))
    script = ("import json, robust_equilibrium_ros as package; "
              f"assert package.__file__.startswith({shelf!r}), package.__file__; "
              "from benchmarks.bench_build_model import measure; "
              f"print(json.dumps(measure({repeats}, {seed})))")
    try:
        output = subprocess.run([sys.executable, "-c", script], env=environment, check=True,
                                capture_output=True, text=True, cwd=shelf).stdout
    finally:
        shutil.rmtree(shelf)
    return json.loads(output.strip().splitlines()[-1])


def commit(tree: str) -> str:
    return subprocess.run(["git", "-C", tree, "rev-parse", "--short", "HEAD"],
                          capture_output=True, text=True).stdout.strip() or "(no git)"


def compare(trees: dict, repeats: int, rounds: int) -> tuple[dict, list]:
    """Alternating subprocess runs; medians over rounds per (tree, stance, task)."""
    samples = {name: [] for name in trees}
    loads = [os.getloadavg()[0]]
    for index in range(rounds):
        order = list(trees) if index % 2 == 0 else list(trees)[::-1]
        for name in order:
            samples[name].append(run_tree(trees[name], repeats, 1 + index))
            loads.append(os.getloadavg()[0])
    merged = {}
    for name, runs in samples.items():
        merged[name] = {label: {task: [float(np.median([run[label][task][i] for run in runs]))
                                       for i in (0, 1)] for task in TASKS}
                        for label in runs[0]}
    return merged, loads


def markdown(merged: dict, trees: dict, loads: list, repeats: int, rounds: int) -> str:
    names = list(trees)
    lines = ["# build_model(ContactSet(...), \"pp\", 8).support_polygon() and its parts", "",
             f"Trees: {', '.join(f'{n} at {commit(trees[n])}' for n in names)}; "
             f"{rounds} alternating rounds x {repeats} repeats per stance; load average (1 min) "
             f"{min(loads):.2f}-{max(loads):.2f}. Medians per stance (the flat biped; 5 "
             "held-out bipeds and 5 held-out 4-contact stances, seed 170017), then over "
             "stances, then over rounds; 8 generators, inner.",
             "", "Command: `python -m benchmarks.bench_build_model --repeats "
             f"{repeats} --rounds {rounds}" + (f" --compare <{names[0]} checkout> "
                                                f"--compare-name {names[0]}`"
                                                if len(names) > 1 else "`"), ""]
    header = ["stance", "task"]
    for kind in ("cold", "warm"):
        header += [f"{name} {kind} us" for name in names]
        if len(names) > 1:
            header.append(f"ratio {kind}")
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * 2 + "---:|" * (len(header) - 2)]
    for label in merged[names[-1]]:
        for task in TASKS:
            row = [label, task]
            for i in (0, 1):
                values = [merged[name][label][task][i] for name in names]
                row += [f"{value * 1e6:.1f}" for value in values]
                if len(names) > 1:
                    row.append(f"{values[-1] / values[0]:.2f}x")
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=40)
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--compare", help="another checkout of the package (e.g. main)")
    parser.add_argument("--compare-name", default="other",
                        help="its name in the table (e.g. main@b9a724a)")
    parser.add_argument("--out", action="store_true", help="write results/build_model.md")
    args = parser.parse_args(argv)
    trees = {"this": ROOT}
    if args.compare:
        trees = {args.compare_name: os.path.abspath(args.compare), "this": ROOT}
    merged, loads = compare(trees, args.repeats, args.rounds)
    text = markdown(merged, trees, loads, args.repeats, args.rounds)
    print(text)
    if args.out:
        with open(os.path.join(HERE, "results", "build_model.md"), "w") as handle:
            handle.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
