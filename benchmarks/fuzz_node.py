#!/usr/bin/env python3
"""Fuzz the node's callbacks: the engine's ``on_contacts`` / ``on_query`` / ``reconfigure``
(robust_equilibrium_ros/ros/engine.py), i.e. everything the node does with a message
after DDS hands it the bytes (issue 5, item 3, node part; the decoders alone are
fuzz_decoders.py's).

Messages are random stances and CoM batches that decode fine but carry odd content
(0..20 contacts, duplicated, collinear or far points, random or degenerate quaternions of
any scale, NaN/inf/1e300/denormals anywhere, other frames, batches around
``max_batch_size``), the same messages mutated at the byte level (test/fuzzing.py's ``mutate``),
and now and then a parameter change (method, friction, generators, emax, cache size,
batch limit). The oracle, for every message:

- no callback raises; a query gets a result iff its bytes decode, with the query's header,
  one point per CoM in order, the CoMs echoed bit for bit;
- statuses follow the contract: > max_batch_size -> all 5; no stance -> all 2; a refused
  stance -> its status (3 or 5) for all; other frame -> all 4; else NaN/inf CoM -> 1 and
  the others 0 (or 5 with a logged error); a point not answered has equilibrium 0 and
  margin NaN;
- the stance's status agrees with the core on the same content: ``ContactSet`` raising
  ValueError <-> status 3; otherwise a model (status 0) or a reported failure (status 5);
- every ``--verify-every``-th answered query: verdicts equal a fresh core model of the same
  method on the same stance (``build_model(...).check``), away from the boundary
  (|margin| > 1e-6 where the core gives one);
- every 500 messages a canary (a good biped stance + probe CoMs) gets the core's answer:
  nothing the fuzz did corrupted the cached models.

    .venv/bin/python benchmarks/fuzz_node.py [--messages 100000] [--seed 9]

writes benchmarks/results/fuzz_node.md. The generator and the oracle are test/fuzzing.py's
(imported from there: benchmarks may import test helpers, tests never import benchmarks);
test/test_ros_fuzz.py runs them with a fixed seed and a bounded count in ``make test``.
"""
from __future__ import annotations

import argparse
import os
import platform
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "test"))

from fuzzing import fuzz_node  # noqa: E402  (test/fuzzing.py)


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
    command = (f".venv/bin/python benchmarks/fuzz_node.py --messages {args.messages} "
               f"--seed {args.seed} --verify-every {args.verify_every}")
    text = report(counts, args.messages, args.seed, command)
    os.makedirs(os.path.dirname(args.output), exist_ok=True)
    with open(args.output, "w") as handle:
        handle.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
