"""Fuzz the CDR decoders of robust_equilibrium_ros/ros/cdr.py (issue 5, item 3): long run.

The messages and the oracle are described and implemented in test/fuzzing.py; this
script runs them long and writes the report.

    .venv/bin/python -m benchmarks.fuzz_decoders [--messages 100000] [--seed 5]

writes benchmarks/results/fuzz_decoders.md. The generator and the oracle are
test/fuzzing.py's (loaded from there by common.load_test_helper: benchmarks may use test
helpers, tests never import benchmarks); test/test_ros_fuzz_decoders.py runs them with a
fixed seed and a bounded count in ``make test``.
"""
from __future__ import annotations

import argparse
import os
import platform
import sys

from benchmarks.common import load_test_helper

fuzzing = load_test_helper("fuzzing")       # test/fuzzing.py
DECODERS, MUTATIONS, fuzz_decoders = fuzzing.DECODERS, fuzzing.MUTATIONS, fuzzing.fuzz_decoders


def report(counts: dict, messages: int, seed: int, command: str) -> str:
    lines = ["# Decoder fuzz (issue 5, item 3)", "",
             f"Command: `{command}`", "",
             f"{messages} messages, seed {seed}, {counts['seconds']:.1f} s "
             f"({messages / counts['seconds']:.0f} messages/s) on {platform.machine()} "
             f"{os.cpu_count()} CPUs, Python {platform.python_version()}.", "",
             "Result: **0 crashes, 0 exceptions other than CdrError, 0 inconsistent "
             "results** (the run stops at the first one, so reaching this table means none).",
             "", "| decoder | mutation | decoded | CdrError |", "| --- | --- | --- | --- |"]
    for kind in DECODERS:
        for how in MUTATIONS:
            lines.append(f"| {kind} | {how} | {counts.get((kind, how, 'decoded'), 0)} | "
                         f"{counts.get((kind, how, 'CdrError'), 0)} |")
    lines += ["", "\"decoded\" after a mutation is not a failure: a flipped bit in a float, "
              "appended bytes after a complete message or a forged count that still fits "
              "give a well-formed message of the type; the checks are on types, shapes and "
              "sizes.", "",
              f"Truncated result clouds decoded: "
              f"{counts.get(('result_cloud', 'truncate', 'decoded'), 0)} (a cloud cut by its "
              "last byte decoded until decode_result_cloud checked the trailing `is_dense` "
              "byte). Accepted on purpose: trailing bytes after the last pose (the `append` "
              "and some `insert` rows; writers may pad), so junk inserted inside the pose "
              "block shifts the numbers without an error: CDR has no checksum."]
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=5)
    parser.add_argument("--output", default=os.path.join(os.path.dirname(__file__), "results",
                                                         "fuzz_decoders.md"))
    args = parser.parse_args()
    counts = fuzz_decoders(args.messages, args.seed)
    text = report(counts, args.messages, args.seed,
                  f".venv/bin/python -m benchmarks.fuzz_decoders --messages {args.messages} "
                  f"--seed {args.seed}")
    os.makedirs(os.path.dirname(args.output), exist_ok=True)
    with open(args.output, "w") as handle:
        handle.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
