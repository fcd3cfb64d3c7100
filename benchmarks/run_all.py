#!/usr/bin/env python3
"""Run every benchmark of this folder (``make bench``); results land in benchmarks/results/.

    .venv/bin/python benchmarks/run_all.py [--quick] [--stances N]

--quick makes smoke runs of each script; --stances is passed to bench_test2.py.
Each script runs in its own process (a crash in one, e.g. a native library, does not take
the others with it); the exit status is non-zero if any failed. hpp-centroidal-dynamics
needs LD_LIBRARY_PATH=<site-packages>/cmeel.prefix/lib, which ``make bench`` sets; without
it the scripts preload the libraries themselves, or skip hpp with a message.
bench_node_*.py (the ROS node's benchmarks, owned by the node's authors) run too when
present, each with its own ROS_DOMAIN_ID.
"""
from __future__ import annotations

import argparse
import glob
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))


BEGIN, END = "<!-- results:begin -->", "<!-- results:end -->"


def update_readme() -> None:
    """Paste results/core.md and results/test2.md into benchmarks/README.md's results block."""
    readme = os.path.join(HERE, "README.md")
    parts = []
    for name in ("core", "test2"):
        path = os.path.join(HERE, "results", f"{name}.md")
        if os.path.exists(path):
            with open(path) as handle:
                text = handle.read().strip()
            # demote headings by two levels and point images into results/
            text = "\n".join("##" + line if line.startswith("#") else line
                             for line in text.splitlines())
            text = text.replace("](test2_", "](results/test2_")
            parts.append(text)
    if not parts or not os.path.exists(readme):
        return
    with open(readme) as handle:
        content = handle.read()
    if BEGIN not in content or END not in content:
        return
    head, rest = content.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    body = "\n\n".join(parts)
    with open(readme, "w") as handle:
        handle.write(f"{head}{BEGIN}\n{body}\n{END}{tail}")
    print(f"run_all: results pasted into {readme}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--stances", type=int, default=None,
                        help="random stances per contact count for bench_test2.py")
    args = parser.parse_args(argv)
    quick = ["--quick"] if args.quick else []
    jobs = [("bench_core.py", quick),
            ("bench_test2.py", quick + (["--stances", str(args.stances)] if args.stances else []))]
    for path in sorted(glob.glob(os.path.join(HERE, "bench_node_*.py"))):
        jobs.append((os.path.basename(path), quick))
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    failures = []
    for index, (script, extra) in enumerate(jobs):
        job_env = dict(env)
        job_env.setdefault("ROS_DOMAIN_ID", str(63 + index % 50))
        command = [sys.executable, os.path.join(HERE, script)] + extra
        print(f"== {' '.join(command[1:])}", flush=True)
        started = time.perf_counter()
        code = subprocess.call(command, env=job_env)
        print(f"== {script}: exit {code} in {time.perf_counter() - started:.0f} s", flush=True)
        if code != 0:
            failures.append(script)
    if not args.quick:
        update_readme()
    if failures:
        print(f"run_all: failed: {', '.join(failures)}", file=sys.stderr)
        return 1
    print(f"run_all: results in {os.path.join(HERE, 'results')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
