"""Fuzz the CDR decoders of robust_equilibrium_ros/ros/cdr.py (issue 5, item 3).

Every decoder gets random and mutated byte strings: valid messages (random headers,
0..300 poses / result points), then truncated, bit-flipped, byte-overwritten, with
garbage inserted or appended, with a forged length or count field, and pure random
bytes. A decoder may return a result or raise ``CdrError`` (a ValueError); anything
else (another exception type, a crash, a hang) is a failure. A returned result must be
consistent: the right types and shapes, and the pose/point count it reports fits in
the bytes it was given.

    .venv/bin/python benchmarks/fuzz_decoders.py [--messages 100000] [--seed 5]

writes benchmarks/results/fuzz_decoders.md. test/test_fuzz_decoders.py runs the same
generator with a fixed seed and a bounded count in ``make test``.
"""
from __future__ import annotations

import argparse
import collections
import os
import platform
import struct
import sys
import time

import numpy as np

from robust_equilibrium_ros.ros import cdr

MUTATIONS = ("valid", "truncate", "bitflip", "overwrite", "insert", "append", "count",
             "strlen", "random", "empty_or_tiny", "big_endian_header")


def random_header(rng: np.random.Generator) -> cdr.Header:
    length = int(rng.choice([0, 1, 5, 9, 31, 200]))
    alphabet = "abcxyz_/019 é"
    frame = "".join(rng.choice(list(alphabet), size=length))
    return cdr.Header(int(rng.integers(-2 ** 31, 2 ** 31)), int(rng.integers(0, 2 ** 32)),
                      frame)


def valid_message(rng: np.random.Generator, kind: str) -> bytes:
    header = random_header(rng)
    n = int(rng.choice([0, 1, 2, 7, 100, 300]))
    if kind == "pose_array":
        poses = rng.standard_normal((n, 7))
        if n and rng.random() < 0.2:
            poses.flat[rng.integers(0, poses.size)] = rng.choice([np.nan, np.inf, -np.inf])
        return cdr.encode_pose_array(header, poses)
    coms = rng.standard_normal((n, 3))
    return cdr.encode_result_cloud(header, coms, rng.integers(0, 2, n), rng.standard_normal(n),
                                   rng.integers(0, 6, n))


def mutate(rng: np.random.Generator, data: bytes, how: str) -> bytes:
    buffer = bytearray(data)
    if how == "valid":
        return data
    if how == "truncate":
        return bytes(buffer[:int(rng.integers(0, len(buffer)))])
    if how == "bitflip":
        for _ in range(int(rng.integers(1, 9))):
            position = int(rng.integers(0, len(buffer)))
            buffer[position] ^= 1 << int(rng.integers(0, 8))
        return bytes(buffer)
    if how == "overwrite":
        start = int(rng.integers(0, len(buffer)))
        size = int(rng.integers(1, 17))
        buffer[start:start + size] = rng.integers(0, 256, size, dtype=np.uint8).tobytes()
        return bytes(buffer)
    if how == "insert":
        position = int(rng.integers(0, len(buffer) + 1))
        junk = rng.integers(0, 256, int(rng.integers(1, 64)), dtype=np.uint8).tobytes()
        return bytes(buffer[:position]) + junk + bytes(buffer[position:])
    if how == "append":
        return data + rng.integers(0, 256, int(rng.integers(1, 200)), dtype=np.uint8).tobytes()
    if how in ("count", "strlen"):
        # forge a uint32 field: the string length at byte 12, or any 4-aligned word
        position = 12 if how == "strlen" else 4 + 4 * int(rng.integers(0, max(1, (len(buffer) - 4) // 4)))
        if position + 4 <= len(buffer):
            value = int(rng.choice([0, 1, 2 ** 31, 2 ** 32 - 1, int(rng.integers(0, 2 ** 32)),
                                    len(buffer), len(buffer) // 56 + 1]))
            struct.pack_into("<I", buffer, position, value)
        return bytes(buffer)
    if how == "random":
        return rng.integers(0, 256, int(rng.integers(0, 2000)), dtype=np.uint8).tobytes()
    if how == "empty_or_tiny":
        return bytes(buffer[:int(rng.integers(0, 13))])
    if how == "big_endian_header":
        buffer[1] = 0  # claim big endian: every field now reads byte-swapped
        return bytes(buffer)
    raise ValueError(how)


def check_pose_array(view, data: bytes) -> None:
    assert isinstance(view, cdr.PoseArrayView)
    assert isinstance(view.header, cdr.Header) and isinstance(view.header.frame_id, str)
    assert view.poses.dtype == np.float64 and view.poses.ndim == 2
    assert view.poses.shape[1] == 7
    assert view.poses.shape[0] * 56 <= len(data)
    assert isinstance(view.header_bytes, bytes)


def check_result_cloud(cloud, data: bytes) -> None:
    assert isinstance(cloud, cdr.ResultCloud)
    assert isinstance(cloud.header.frame_id, str)
    assert cloud.points.dtype == cdr.RESULT_DTYPE and cloud.points.ndim == 1
    assert cloud.points.shape[0] * cdr.RESULT_POINT_STEP <= len(data)


DECODERS = {
    "pose_array": (cdr.decode_pose_array, check_pose_array),
    "result_cloud": (cdr.decode_result_cloud, check_result_cloud),
}


def fuzz(messages: int, seed: int) -> dict:
    """Run ``messages`` decodes; returns counters. Raises AssertionError on the first
    failure (a non-CdrError exception or an inconsistent result), with a reproducer."""
    rng = np.random.default_rng(seed)
    counts = collections.Counter()
    kinds = list(DECODERS)
    started = time.perf_counter()
    for index in range(messages):
        kind = kinds[index % len(kinds)]
        how = MUTATIONS[int(rng.integers(0, len(MUTATIONS)))]
        data = mutate(rng, valid_message(rng, kind), how)
        decode, check = DECODERS[kind]
        for also in ("header",) if index % 7 == 0 else ():
            try:
                cdr.decode_header(data)
            except cdr.CdrError:
                pass
        try:
            result = decode(data)
        except cdr.CdrError:
            counts[(kind, how, "CdrError")] += 1
            continue
        except Exception as error:  # noqa: BLE001 - this is what the fuzz looks for
            raise AssertionError(f"{kind} decoder raised {type(error).__name__}: {error} on "
                                 f"{how} bytes {data.hex()}") from error
        try:
            check(result, data)
        except AssertionError as error:
            raise AssertionError(f"{kind} decoder returned an inconsistent result on {how} "
                                 f"bytes {data.hex()}") from error
        counts[(kind, how, "decoded")] += 1
    counts["seconds"] = time.perf_counter() - started
    return counts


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
    counts = fuzz(args.messages, args.seed)
    text = report(counts, args.messages, args.seed,
                  f".venv/bin/python benchmarks/fuzz_decoders.py --messages {args.messages} "
                  f"--seed {args.seed}")
    os.makedirs(os.path.dirname(args.output), exist_ok=True)
    with open(args.output, "w") as handle:
        handle.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
