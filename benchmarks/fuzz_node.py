#!/usr/bin/env python3
"""Fuzz the node's callbacks: the engine's ``on_contacts`` / ``on_query`` / ``reconfigure``

The messages and the oracle are described and implemented in test/fuzzing.py; this
script runs them long and writes the report.

    .venv/bin/python -m benchmarks.fuzz_node [--messages 100000] [--seed 9]

writes benchmarks/results/fuzz_node.md. The generator and the oracle are test/fuzzing.py's
(loaded from there by common.load_test_helper: benchmarks may use test helpers, tests never
import benchmarks);
test/test_ros_fuzz.py runs them with a fixed seed and a bounded count in ``make test``.
"""
from __future__ import annotations

import argparse
import os
import platform
import sys

from benchmarks.common import load_test_helper

HERE = os.path.dirname(os.path.abspath(__file__))
fuzz_node = load_test_helper("fuzzing").fuzz_node       # test/fuzzing.py


def report(counts: dict, messages: int, seed: int, command: str) -> str:
    rate = messages / max(counts["seconds"], 1e-9)
    lines = ["# Node callback fuzz (issue 5, item 3, node part)", "",
             f"Command: `{command}`", "",
             f"{messages} messages, seed {seed}, {counts['seconds']} s ({rate:.0f} messages/s) "
             f"on {platform.machine()} {os.cpu_count()} CPUs, Python {platform.python_version()}"
             f", load average at the end {tuple(round(v, 2) for v in os.getloadavg())}.", "",
             "Result: **0 crashes, 0 contract violations** (the run stops at the first one, so "
             "reaching this table means none). What the messages were and what they got:", "",
             "| counter | count |", "| --- | --- |"]
    for key in sorted(k for k in counts if k not in ("seconds", "messages")):
        lines.append(f"| {key} | {counts[key]} |")
    lines += ["", "`query status c` = decodable queries whose every point got status c (the "
              "whole-batch statuses); `query answered` = queries computed point by point (0, "
              "and 1 for NaN/inf CoMs); `verified against the core` = answered queries whose "
              "verdicts were compared with a fresh `build_model(...).check` of the same method "
              "on the same stance; `canary` = a good stance + query after the fuzz so far, "
              "compared with the core (cached models not corrupted)."]
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=9)
    parser.add_argument("--verify-every", type=int, default=10,
                        help="compare every N-th answered query with a fresh core model")
    parser.add_argument("--output", default=os.path.join(HERE, "results", "fuzz_node.md"))
    args = parser.parse_args()

    def progress(step, seconds, counts):
        print(f"{step} messages, {seconds:.0f} s, 0 failures", flush=True)
    counts = fuzz_node(args.messages, args.seed, args.verify_every, progress)
    command = (f".venv/bin/python -m benchmarks.fuzz_node --messages {args.messages} "
               f"--seed {args.seed} --verify-every {args.verify_every}")
    text = report(counts, args.messages, args.seed, command)
    os.makedirs(os.path.dirname(args.output), exist_ok=True)
    with open(args.output, "w") as handle:
        handle.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
