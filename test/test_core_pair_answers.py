"""pp's trajectory path (PPModel._check_pairs: kernel.pair_keys classifies and keys the
points in one C pass, one PairMargins call measures the moving ones) gives every batch
exactly the answer of the general path (EquilibriumModel.answer, then check and
_check_dynamic): the same statuses, verdicts and margins bit for bit, the same counters,
on batches that mix invalid points (NaN, inf, |a| beyond the bound), static points,
moving points with their own accelerations, repeated and shared accelerations, heights
that matter or not, and cached regions. The margins themselves are held to an
independent reference in test_kernel_pair_margins.py and test_core_dynamic.py."""
from __future__ import annotations

import re

import numpy as np
import pytest

from robust_equilibrium_ros import build_model
from robust_equilibrium_ros.dynamic import MAX_ACCELERATION
from robust_equilibrium_ros.kernel import pair_keys
from robust_equilibrium_ros.methods.base import EquilibriumModel
from robust_equilibrium_ros.query import Query

from stances import random_rectangles_stance


def random_batch(rng, n: int) -> Query:
    """CoMs near the contacts, each point drawn to be one of the cases above."""
    coms = np.column_stack([rng.uniform(-0.6, 0.6, (n, 2)), rng.uniform(0.5, 1.2, n)])
    accelerations = np.column_stack([rng.uniform(-4, 4, (n, 2)), rng.uniform(-4, 4, n)])
    for i in range(n):
        case = rng.random()
        if case < 0.08:
            accelerations[i] = 0.0                                  # static point
        elif case < 0.12:
            accelerations[i] = -0.0                                 # static too
        elif case < 0.16:
            accelerations[i, :2] = 0.0                              # vertical only
        elif case < 0.2:
            coms[i, int(rng.integers(0, 3))] = rng.choice([np.nan, np.inf])
        elif case < 0.24:
            accelerations[i, int(rng.integers(0, 3))] = rng.choice(
                [np.nan, -np.inf, 2 * MAX_ACCELERATION])
        elif case < 0.3 and i:
            accelerations[i] = accelerations[i - 1]                 # a repeated one
            if rng.random() < 0.5:
                coms[i, 2] = coms[i - 1, 2]                         # the same key
    if rng.random() < 0.1:
        accelerations[:] = accelerations[0]                         # one for the batch
    return Query(coms, accelerations)


def general(model):
    """``model`` answering and checking the general way (EquilibriumModel's answer and
    _check_with_accelerations, not pp's)."""
    model._check_with_accelerations = (
        lambda coms, accelerations: EquilibriumModel._check_with_accelerations(
            model, coms, accelerations))
    return model


def general_answer(model, query):
    return EquilibriumModel.answer(model, query, (3, 4))


def assert_same(fast, general):
    np.testing.assert_array_equal(fast.status, general.status)
    np.testing.assert_array_equal(fast.equilibrium, general.equilibrium)
    assert fast.margin.tobytes() == general.margin.tobytes()
    assert fast.stance == general.stance and fast.failure == general.failure


@pytest.mark.parametrize("seed", range(6))
def test_the_trajectory_path_answers_what_the_general_path_answers(seed):
    rng = np.random.default_rng(seed)
    stance = random_rectangles_stance(rng, contacts=int(rng.integers(2, 5))).contact_set()
    kwargs = dict(generators=int(rng.choice([4, 8, 16])), emax=float(rng.choice([0.0, 2.0])))
    fast_model, general_model, probe = (build_model(stance, "pp", **kwargs)
                                        for _ in range(3))
    general(general_model)
    taken = 0
    for _ in range(40):
        query = random_batch(rng, int(rng.choice([1, 2, 3, 10, 60])))
        if rng.random() < 0.15:          # a cached region: one acceleration's batch first
            shared = Query(query.coms, np.tile(query.accelerations[-1], (len(query), 1)))
            probe.answer(shared, (3, 4))
            assert_same(fast_model.answer(shared, (3, 4)), general_answer(general_model, shared))
        taken += probe._check_pairs(query.coms, query.accelerations, False) is not None
        assert_same(fast_model.answer(query, (3, 4)), general_answer(general_model, query))
        assert fast_model.stats.checks == general_model.stats.checks
        assert fast_model.stats.coms_checked == general_model.stats.coms_checked
    assert 10 <= taken < 40      # both paths are exercised


def test_pair_keys_classify_like_numpy():
    rng = np.random.default_rng(9)
    for _ in range(200):
        query = random_batch(rng, int(rng.integers(1, 30)))
        n = len(query)
        xy, keys = np.empty((n, 2)), np.empty((n, 4))
        invalid, moving = np.empty(n, dtype=bool), np.empty(n, dtype=bool)
        valid_count, moving_count, equal_rows, distinct = pair_keys(
            query.coms, query.accelerations, MAX_ACCELERATION, xy, keys, invalid, moving)
        a, c = query.accelerations, query.coms
        valid = (np.isfinite(c).all(axis=1) & np.isfinite(a).all(axis=1)
                 & (np.abs(np.nan_to_num(a, posinf=np.inf, neginf=np.inf)) <= MAX_ACCELERATION
                    ).all(axis=1))
        np.testing.assert_array_equal(invalid, ~valid)
        np.testing.assert_array_equal(moving, valid & a.any(axis=1))
        assert (valid_count, moving_count) == (valid.sum(), moving.sum())
        np.testing.assert_array_equal(xy, c[:, :2])
        horizontal = (a[moving, 0] != 0) | (a[moving, 1] != 0)
        expected = np.column_stack([a[moving], np.where(horizontal, c[moving, 2], 0.0)])
        np.testing.assert_array_equal(keys[:moving_count], expected)
        rows = a[valid]
        assert equal_rows == bool(len(rows) == 0 or (rows == rows[0]).all())
        pairs = [(i, j) for i in range(len(expected)) for j in range(i)]
        assert distinct == (not any((expected[i] == expected[j]).all() for i, j in pairs))
    assert pair_keys(np.zeros((3, 2)), np.zeros((3, 3)), 1.0, np.empty((3, 2)),
                     np.empty((3, 4)), np.empty(3, bool), np.empty(3, bool)) is None
    with pytest.raises(ValueError, match="keys"):
        pair_keys(np.zeros((3, 3)), np.zeros((3, 3)), 1.0, np.empty((3, 2)),
                  np.empty((2, 4)), np.empty(3, bool), np.empty(3, bool))
    with pytest.raises(ValueError, match="moving"):
        pair_keys(np.zeros((3, 3)), np.zeros((3, 3)), 1.0, np.empty((3, 2)),
                  np.empty((3, 4)), np.empty(3, bool), np.empty(3, np.uint8))


@pytest.mark.parametrize("seed", range(3))
def test_check_takes_the_same_path_with_the_same_answers(seed):
    """model.check on a batch with accelerations: the same verdicts, margin bits and
    counters as the general path, and the same ValueError for a batch with a NaN, inf or
    out-of-bound value."""
    rng = np.random.default_rng(100 + seed)
    stance = random_rectangles_stance(rng, contacts=int(rng.integers(2, 5))).contact_set()
    fast_model, general_model = (build_model(stance, "pp", generators=8) for _ in range(2))
    general(general_model)
    for _ in range(40):
        query = random_batch(rng, int(rng.choice([2, 3, 10, 60])))
        try:
            expected = general_model.check(query.coms, accelerations=query.accelerations)
        except ValueError as error:
            with pytest.raises(ValueError, match=re.escape(str(error))):
                fast_model.check(query.coms, accelerations=query.accelerations)
            continue
        result = fast_model.check(query.coms, accelerations=query.accelerations)
        np.testing.assert_array_equal(result.equilibrium, expected.equilibrium)
        assert result.margin.tobytes() == expected.margin.tobytes()
        assert fast_model.stats.checks == general_model.stats.checks
        assert fast_model.stats.coms_checked == general_model.stats.coms_checked
