"""The solver room: both backends agree with brute force, and pysat's weight pitfalls are handled."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from fss_sat.errors import SolverError
from fss_sat.solve import OPTIMAL, MaxSatProblem, make_backend, solve_problem

HARD = [[1, 2], [-1, -3], [2, 3, -4]]
SOFT = [([1], 3), ([3], 2), ([-2], 4), ([4, -1], 1), ([2, 4], 0)]


def _brute(hard, soft, n):
    best = None
    for bits in itertools.product([False, True], repeat=n):
        val = lambda l, bits=bits: bits[abs(l) - 1] == (l > 0)  # noqa: E731
        if all(any(val(l) for l in c) for c in hard):
            cost = sum(w for c, w in soft if not any(val(l) for l in c))
            best = cost if best is None else min(best, cost)
    return best


@pytest.mark.oracle
@pytest.mark.parametrize("backend", ["rc2", "cpsat"])
def test_optimum_matches_brute_force(backend):
    res = solve_problem(MaxSatProblem.build(HARD, SOFT, n_vars=4), backend)
    assert res.status == OPTIMAL and not res.timed_out
    assert res.cost == _brute(HARD, SOFT, 4)


@pytest.mark.parametrize("backend", ["rc2", "cpsat"])
def test_incremental_hard_and_signed_weights(backend):
    b = make_backend(backend, HARD, 4)
    w = np.array([5, -1, 2, 0], dtype=np.int64)
    first = b.solve(weights=w)
    b.add_hard([-1])
    second = b.solve(weights=w)
    assert first.model[0] and not second.model[0] and second.status == OPTIMAL


@pytest.mark.parametrize("backend", ["rc2", "cpsat"])
def test_all_zero_weights_is_any_model(backend):
    res = make_backend(backend, HARD, 4).solve([([1], 0)], weights=np.zeros(4, dtype=np.int64))
    assert res.status == OPTIMAL and res.cost == 0
    m = res.model
    assert all(any(m[abs(l) - 1] == (l > 0) for l in c) for c in HARD)


@pytest.mark.parametrize("bad", [-1, 1.5, True])
def test_bad_weights_raise(bad):
    with pytest.raises(SolverError, match="weight"):
        MaxSatProblem.build(HARD, [([1], bad)])
