"""EquilibriumModel.answer (query.py's Query in, Answer out): per point, the verdicts of
``check`` for valid points (static or with accelerations), status 1 for NaN/inf CoMs or
accelerations (or beyond 10^4 m/s^2), 7 for non-zero accelerations on static-only
methods, 5 where the check fails, and the stance stamp copied."""
from __future__ import annotations

import numpy as np
import pytest

from robust_equilibrium_ros import ContactSet, build_model
from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.query import Answer, Query, Status

BIPED = ContactSet(*biped_stance()[:2], 0.4, tangents=biped_stance()[2])


@pytest.mark.parametrize("method", ["pp", "lp", "ipr", "qf"])
def test_answer_is_check_on_valid_points_and_a_status_on_the_others(method):
    model = build_model(BIPED, method, 8) if method != "qf" else build_model(BIPED, "qf")
    rng = np.random.default_rng(7)
    coms = np.column_stack([rng.uniform(-0.3, 0.3, (8, 2)), np.full(8, 0.9)])
    accelerations = np.zeros((8, 3))
    accelerations[2] = [1.0, 0.0, 0.0]
    accelerations[3] = [np.nan, 0.0, 0.0]
    accelerations[4] = [0.0, 0.0, 2e4]
    coms[5, 0] = np.inf
    static = model.answer(Query(coms), stance=(4, 5))
    assert static.stance == (4, 5)
    assert static.status.tolist() == [0, 0, 0, 0, 0, 1, 0, 0]
    valid = static.status == 0
    expected = build_model(BIPED, method, 8) if method != "qf" else build_model(BIPED, "qf")
    truth = expected.check(coms[valid])
    np.testing.assert_array_equal(static.equilibrium[valid], truth.equilibrium)
    np.testing.assert_array_equal(static.margin[valid], truth.margin)
    assert not static.equilibrium[~valid].any() and np.isnan(static.margin[~valid]).all()

    moving = model.answer(Query(coms, accelerations))
    moved = 7 if method in ("ipr", "qf") else 0
    assert moving.status.tolist() == [0, 0, moved, 1, 1, 1, 0, 0]
    rows = (moving.status == 0) & (np.nan_to_num(accelerations) == 0).all(axis=1)
    np.testing.assert_array_equal(moving.margin[rows], static.margin[rows])  # a = 0: static
    if moved == 0:
        alone = expected.check(coms[2:3], accelerations=accelerations[2:3])
        np.testing.assert_array_equal(moving.margin[2], alone.margin[0])


def test_a_failing_check_gives_status_5_and_says_why():
    model = build_model(BIPED, "pp", 8)

    def failing(*_args, **_kwargs):
        raise RuntimeError("solver trouble")

    model.check = failing
    coms = np.array([[0.0, 0.0, 0.9], [np.nan, 0.0, 0.9]])
    answer = model.answer(Query(coms))
    assert answer.status.tolist() == [Status.INTERNAL_ERROR, Status.INVALID_COM]
    assert "solver trouble" in answer.failure and not answer.equilibrium.any()
    with_accelerations = model.answer(Query(coms, np.ones((2, 3))))
    assert with_accelerations.status.tolist() == [5, 1]
    assert isinstance(with_accelerations, Answer) and np.isnan(with_accelerations.margin).all()
