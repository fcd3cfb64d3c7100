#!/usr/bin/env python3
"""Run every benchmark of this folder (``make bench``); results land in benchmarks/results/.

    .venv/bin/python -m benchmarks.run_all [--quick] [--stances N]

--quick makes smoke runs of each script; --stances is passed to bench_test2.py; a full run
also builds the C kernel with AddressSanitizer (bench_pp.py --asan).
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
ROOT = os.path.dirname(HERE)


BEGIN, END = "<!-- results:begin -->", "<!-- results:end -->"


def update_readme() -> None:
    """Paste results/core.md, test2.md, pp.md and certified.md into benchmarks/README.md's
    results block."""
    readme = os.path.join(HERE, "README.md")
    parts = []
    for name in ("core", "test2", "pp", "certified"):
        path = os.path.join(HERE, "results", f"{name}.md")
        if os.path.exists(path):
            with open(path) as handle:
                text = handle.read().strip()
            # demote headings by two levels and point images into results/
            text = "\n".join("##" + line if line.startswith("#") else line
                             for line in text.splitlines())
            text = text.replace("](test2_", "](results/test2_")
            parts.append(text)
    if parts and replace_block(readme, BEGIN, END, "\n\n".join(parts)):
        print(f"run_all: results pasted into {readme}")
    update_summary()


def replace_block(path: str, begin: str, end: str, body: str) -> bool:
    """Replace the text between the markers ``begin`` and ``end`` of a file; False if absent."""
    if not os.path.exists(path):
        return False
    with open(path) as handle:
        content = handle.read()
    if begin not in content or end not in content:
        return False
    head, rest = content.split(begin, 1)
    _, tail = rest.split(end, 1)
    with open(path, "w") as handle:
        handle.write(f"{head}{begin}\n{body}\n{end}{tail}")
    return True


ROOT_BEGIN, ROOT_END = "<!-- bench:begin -->", "<!-- bench:end -->"


def root_summary() -> str | None:
    """The targets of issues 2 and 3, measured, for this directory's README (Summary)."""
    import json

    from benchmarks.common import fmt_time as _time
    try:
        with open(os.path.join(HERE, "results", "core.json")) as handle:
            core = json.load(handle)
        with open(os.path.join(HERE, "results", "test2.json")) as handle:
            test2 = json.load(handle)
    except (OSError, ValueError):
        return None
    rows = []
    for key, label in (("2x4", "biped, 4 gens"), ("2x8", "biped, 8 gens"),
                       ("4x4", "4 contacts, 4 gens"), ("4x8", "4 contacts, 8 gens")):
        c = core["summary"].get(key)
        if not c:
            continue
        rows.append(f"| {label} | {_time(c['pp_build'])} / {_time(c['hpp_pp_build'])} = "
                    f"{c['pp_build_ratio']:.2f}x | {_time(c['pp_check_10000'])} | "
                    f"{_time(c['lp_per_com'])} / {_time(c['hpp_dlp_per_com'])} = "
                    f"{c['lp_dlp_ratio']:.2f}x |")
    lines = [f"Measured by `make bench` (code {core['machine'].get('code', '?')}, "
             f"{core['machine']['date_utc']}, {core['machine']['cpu']}, "
             f"{core['machine']['cores']} cores, shared machine; medians).", "",
             "| stance | pp build / hpp PP build (target <= 1.1x) | pp check per CoM, "
             "batch of 10^4 (target <= 50 ns) | lp / hpp DLP per CoM |",
             "| --- | --- | --- | --- |"] + rows
    t = test2["summary"].get("4x8")
    if t:
        def at(name):
            curve = t.get(f"{name}_mean_time")
            return curve[-1] if curve else None
        ip, ipr, dlp = at("ip"), at("ipr"), at("hpp_dlp")
        lp_ip, lp_ipr = t.get("ip_mean_lps"), t.get("ipr_mean_lps")
        lines += ["", f"Test 2 of the paper, 4 contacts x 8 generators, 100 tests per stance "
                  f"({t['stances']} stances, mean total time; code "
                  f"{test2.get('machine', {}).get('code', '?')}):", "",
                  "| quantity | measured | target | paper |", "| --- | --- | --- | --- |"]
        if ip and ipr:
            lines.append(f"| time(ipr) / time(ip) | {_time(ipr)} / {_time(ip)} = "
                         f"{ipr / ip:.2f} | <= 0.5 | ~0.33 |")
        if ipr and dlp:
            lines.append(f"| time(ipr) / time(hpp DLP) | {_time(ipr)} / {_time(dlp)} = "
                         f"{ipr / dlp:.2f} | <= 1.0 | |")
        if lp_ip and lp_ipr:
            lines.append(f"| LPs(ipr) / LPs(ip) | {lp_ipr[-1]:.1f} / {lp_ip[-1]:.1f} = "
                         f"{lp_ipr[-1] / lp_ip[-1]:.2f} | 1.2-2.0 | 1.5-1.6 |")
        for contacts, paper in (("2", "19 %"), ("4", "14 %")):
            fn = test2["summary"].get(f"{contacts}xfn")
            if fn:
                lines.append(f"| false negatives 4 vs 8 generators, {contacts} contacts | "
                             f"{100 * fn['fn4_vs_8_rate']:.1f} % pooled, "
                             f"{100 * fn['fn4_vs_8_mean_per_stance']:.1f} % mean per stance "
                             f"| | {paper} |")
    return "\n".join(lines)


def update_summary() -> None:
    readme = os.path.join(HERE, "README.md")
    body = root_summary()
    if body is not None and replace_block(readme, ROOT_BEGIN, ROOT_END, body):
        print(f"run_all: summary pasted into {readme}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--stances", type=int, default=None,
                        help="random stances per contact count for bench_test2.py")
    args = parser.parse_args(argv)
    quick = ["--quick"] if args.quick else []
    jobs = [("bench_core.py", quick),
            ("bench_test2.py", quick + (["--stances", str(args.stances)] if args.stances else [])),
            ("bench_pp.py", quick or ["--asan"]),
            ("bench_certified.py", quick),
            ("bench_kernel.py", quick),
            ("bench_dynamic.py", quick),
            ("bench_pair_chains.py", quick),
            ("bench_forces.py", quick)]
    for path in sorted(glob.glob(os.path.join(HERE, "bench_node_*.py"))):
        jobs.append((os.path.basename(path), quick))
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    failures = []
    for index, (script, extra) in enumerate(jobs):
        job_env = dict(env)
        job_env.setdefault("ROS_DOMAIN_ID", str(63 + index % 50))
        command = [sys.executable, "-m", f"benchmarks.{script[:-3]}"] + extra
        print(f"== {' '.join(command[1:])}", flush=True)
        started = time.perf_counter()
        code = subprocess.call(command, env=job_env, cwd=ROOT)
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
