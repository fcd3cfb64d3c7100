"""Fuzz of the node's callbacks (the engine's on_contacts / on_query / reconfigure) with
random and mutated messages: fixed seeds, bounded counts (issue 5, item 3, node part).

The generator and the oracle are test/fuzzing.py's (benchmarks/fuzz_node.py runs >= 1e5
messages for results/fuzz_node.md): no callback raises, a decodable query always gets exactly its
result (header, one point per CoM, CoMs echoed), statuses follow the contract, stance
refusals agree with the core, sampled verdicts equal a fresh core model's, and a canary
stance + query gets the core's answer every 500 messages (cached models not corrupted).
"""
import pytest

import fuzzing
from ros_fixtures import DEFAULT_METHOD


@pytest.mark.parametrize("seed, messages", [(1, 2500), (3, 1500)])
def test_fuzzed_callbacks_keep_the_contract(seed, messages):
    counts = fuzzing.fuzz_node(messages, seed, verify_every=5)
    assert counts["messages"] == messages
    # the run exercised what it is meant to
    assert counts.get("query answered", 0) > 100
    assert counts.get("query undecodable", 0) > 50
    assert counts.get("contacts undecodable", 0) > 0
    assert counts.get("stance status 3", 0) > 0 and counts.get("stance status 0", 0) > 0
    assert counts.get("verified against the core", 0) > 20
    assert counts.get("canary", 0) + counts.get("canary refused like the core", 0) >= 2
    assert counts.get("parameter change", 0) > 0


@pytest.mark.parametrize("method", ["ipr", DEFAULT_METHOD])
def test_every_byte_mutation_of_real_messages_is_survived(method):
    """Each byte-level mutation kind on a stance and on a query, 40 times each: an
    undecodable stance leaves the model as it was, a good query is answered whatever the
    stance became, a query gets a result exactly when it decodes (its header, one point
    per CoM), and the good stance then gets the core's answer."""
    import numpy as np

    from robust_equilibrium_ros.ros import cdr
    from robust_equilibrium_ros.examples import biped_stance
    from robust_equilibrium_ros.ros.conversions import contact_poses
    from reliability_helpers import PROBES, Engine, ask, assert_core_answer

    rng = np.random.default_rng(17)
    stance = biped_stance(step_length=0.1)
    engine = Engine(method=method)
    good_stance = cdr.encode_pose_array(cdr.Header(1, 0, "world"), contact_poses(*stance))
    good_query = cdr.encode_pose_array(cdr.Header(0, 3, "world"), PROBES)
    for how in fuzzing.BYTE_MUTATIONS:
        for _ in range(40):
            engine.on_contacts(good_stance)
            model = engine.stance.model
            data = fuzzing.mutate(rng, good_stance, how)
            view = fuzzing._decodes(data)
            engine.on_contacts(data)
            if view is None:
                assert engine.stance.model is model
            assert engine.on_query(good_query) is not None
            query = fuzzing.mutate(rng, good_query, how)
            result, decoded = engine.on_query(query), fuzzing._decodes(query)
            assert (result is None) == (decoded is None)
            if result is not None:
                cloud = cdr.decode_result_cloud(result)
                assert cloud.header == decoded.header
                assert cloud.points.shape[0] == decoded.poses.shape[0]
    engine.on_contacts(good_stance)
    assert_core_answer(ask(engine, PROBES), stance, PROBES, method)
