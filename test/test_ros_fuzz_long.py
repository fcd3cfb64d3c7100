"""The long fuzz runs (``pytest -m long``; deselected by default so ``make test`` stays fast).

The same generators and oracles as test_ros_fuzz_decoders.py and test_ros_fuzz.py
(test/fuzzing.py), with the counts and seeds of the recorded runs in
benchmarks/results/fuzz_decoders.md and fuzz_node.md: each run raises on the first
violation, so finishing is the assertion, plus the counters below.
"""
import pytest

import fuzzing

pytestmark = pytest.mark.long


def test_decoders_2e5_messages_seed_5():
    counts = fuzzing.fuzz_decoders(200_000, seed=5)
    decoded = sum(v for k, v in counts.items() if isinstance(k, tuple) and k[2] == "decoded")
    refused = sum(v for k, v in counts.items() if isinstance(k, tuple) and k[2] == "CdrError")
    assert decoded + refused == 200_000
    for kind in fuzzing.DECODERS:
        for how in fuzzing.MUTATIONS:
            assert counts[(kind, how, "decoded")] + counts[(kind, how, "CdrError")] > 0


def test_node_callbacks_1e5_messages_seed_9():
    counts = fuzzing.fuzz_node(100_000, seed=9, verify_every=10)
    assert counts["messages"] == 100_000
    assert counts.get("verified against the core", 0) > 1000
    assert counts.get("canary", 0) + counts.get("canary refused like the core", 0) >= 150
    assert counts.get("query undecodable", 0) > 1000
