"""The batched matching route (`fss_sat.samplers.matching_batch`): its root and the level below
give optimal states only, on random and adversarial frames.

Oracles: enumeration of the BFS states (`ExactSampler`), the per-frame branch and bound
(`MatchingRoute.solve`, which the root must equal state for state) and the solver route
(`MaxSatSampler(portfolio=False)`). A route that returned a non-optimal state would score below
enumeration or the solver on some frame.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from conftest import space, task
from test_exact_routes import MATCHING, frames

from fss_sat.compiled import CompiledCircuit
from fss_sat.errors import InputError
from fss_sat.problems import blocksworld_domain, blocksworld_problem
from fss_sat.samplers import CompiledSampler, ExactSampler, MaxSatSampler
from fss_sat.samplers import compiled as compiled_module
from fss_sat.samplers.base import distinct_weights, log_likelihood, log_odds


def _route(t):
    from fss_sat.constraints.derive import derive_constraints
    from fss_sat.samplers.matching import MatchingRoute
    from fss_sat.samplers.matching_batch import RootBatch

    route = MatchingRoute.build(t.n_features, t.index, derive_constraints(t))
    assert route is not None
    return route, RootBatch(route)


def _blocks(n: int):
    from fss_sat import load_task

    return load_task(blocksworld_domain(), blocksworld_problem(n))


def _noisy_views(t, n: int, seed: int) -> np.ndarray:
    """What `fss-sat bench --speed` feeds: logit +-2 plus N(0, 1.5) around random-walk states."""
    from fss_sat.evaluation.trajectories import random_walk

    rng = np.random.default_rng(seed)
    states = random_walk(t, n, random_state=seed).states
    z = np.where(states, 2.0, -2.0) + rng.normal(0.0, 1.5, states.shape)
    return 1.0 / (1.0 + np.exp(-z))


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", MATCHING)
def test_batched_root_and_level_are_optimal_against_enumeration(domain, problem):
    t = task(domain, problem)
    route, batch = _route(t)
    P = frames(t.n_features, np.random.default_rng(11))
    W = MaxSatSampler(t).fit().integer_weights(P).astype(float)
    best = ExactSampler(t).predict(P)
    S = space(domain, problem)
    root, at_root = batch.solve(W, expand=False)
    for k in np.flatnonzero(at_root):  # the root is the per-frame route's root, value for value
        assert np.array_equal(root[k], route.solve(W[k], max_nodes=1)), k
    got, solved = batch.solve(W)
    assert np.array_equal(got[at_root], root[at_root]) and (solved >= at_root).all()
    assert S.contains_many(got[solved]).all()
    assert np.array_equal((W * got)[solved].sum(axis=1), (W * best)[solved].sum(axis=1))
    assert not got[~solved].any()  # an unsolved frame's row is left false, never a guess
    one = [batch.solve(W[k : k + 1]) for k in range(len(W))]  # a frame alone: the same answer
    assert np.array_equal(np.array([s[1][0] for s in one]), solved)
    assert np.array_equal(np.array([s[0][0] for s in one]), got)


def test_the_level_below_the_root_solves_what_the_root_cannot():
    t = task("blocksworld", "p04")
    _, batch = _route(t)
    rng = np.random.default_rng(12)
    P = 1 / (1 + np.exp(-rng.normal(0, 3.0, (300, t.n_features))))
    W = MaxSatSampler(t).fit().integer_weights(P).astype(float)
    _, at_root = batch.solve(W, expand=False)
    got, solved = batch.solve(W)
    assert solved.sum() > at_root.sum() + 10  # frames proven only one level down
    best = ExactSampler(t).predict(P)
    assert np.array_equal((W * got)[solved].sum(axis=1), (W * best)[solved].sum(axis=1))


@pytest.mark.oracle
@pytest.mark.parametrize("blocks", [10, 12])
def test_batched_route_agrees_with_the_solver_where_nothing_enumerates(blocks):
    t = _blocks(blocks)
    _, batch = _route(t)
    P = np.concatenate([_noisy_views(t, 30, 13), frames(t.n_features, np.random.default_rng(13))[:30]])
    m = MaxSatSampler(t).fit()
    W = m.integer_weights(P).astype(float)
    got, solved = batch.solve(W)
    assert solved[:30].sum() >= 25 and solved[30:].sum() >= 12  # random frames need the deeper search more
    solver = MaxSatSampler(t, portfolio=False).predict(P)
    assert np.array_equal((W * got)[solved].sum(axis=1), (W * solver)[solved].sum(axis=1))
    assert all(m.satisfies(row) for row in got[solved])


@pytest.mark.oracle
def test_compiled_sampler_through_the_matching_relaxation_is_exact(monkeypatch):
    """With the threshold at 0, a small task's CompiledSampler takes the matching route (the
    batched root, the level below, the per-frame search) before its circuit: against
    enumeration, alone and in a batch."""
    monkeypatch.setattr(compiled_module, "MATCHING_BATCH_MIN_NODES", 0)
    t = task("blocksworld", "p04")
    c = CompiledSampler(t).fit()
    assert c._roots is not None
    P = frames(t.n_features, np.random.default_rng(14))
    got, res = c.predict_with_result(P)
    assert res.by_matching.any() and res.by_circuit.any() and np.array_equal(res.by_circuit, ~res.by_matching)
    assert not res.by_matching[~distinct_weights(log_odds(P, 0.5))].any()  # repeated weights: the circuit
    best = ExactSampler(t).predict(P)
    assert np.allclose(log_likelihood(P, got), log_likelihood(P, best), atol=1e-9)
    assert space("blocksworld", "p04").contains_many(got).all()
    alone = np.array([c.predict(P[k : k + 1])[0] for k in range(len(P))])
    assert np.array_equal(alone, got)


@pytest.mark.oracle
def test_blocksworld8_compiled_batches_equal_the_circuit():
    t = _blocks(8)
    c = CompiledSampler(t).fit()
    assert c._roots is not None  # 85,806 nodes: past MATCHING_BATCH_MIN_NODES
    P = np.concatenate([_noisy_views(t, 40, 15), frames(t.n_features, np.random.default_rng(15))])
    W = log_odds(P, 0.5)
    got, res = c.predict_with_result(P)
    assert res.by_matching[:40].sum() >= 25  # noisy views of states: most are proven at the root
    circuit = c.compiled_.map(W)
    assert np.allclose((W * got).sum(axis=1), (W * circuit).sum(axis=1), atol=1e-9)
    assert c.fallback_ is None
    alone = np.array([c.predict(P[k : k + 1])[0] for k in range(len(P))])
    assert np.array_equal(alone, got)


def test_marginal_batches_split_across_threads_give_the_same_numbers(monkeypatch):
    t = _blocks(8)
    circuit = CompiledSampler(t).fit().circuit_
    W = log_odds(frames(t.n_features, np.random.default_rng(16)), 0.5)
    W = np.concatenate([W, W[:40] * 3.0])  # 97 frames, the last past the linear pass's bound
    one = CompiledCircuit(circuit, threads=1)
    two = CompiledCircuit(circuit, threads=2)
    assert len(two._chunks(W.shape[0], 8, split=True)) == 2  # the batch is split
    assert np.array_equal(one.marginals(W), two.marginals(W))
    pool = two._executor()
    two.marginals(W)
    assert two._executor() is pool  # the pass threads are kept between calls
    monkeypatch.setattr(os, "getpid", lambda: -1)  # as in a forked child
    assert two._executor() is not pool


def test_distinct_weights():
    W = np.array([[0.1, 0.2, 0.3], [0.1, 0.1, 0.3], [0.0, -0.0, 1.0]])
    assert distinct_weights(W).tolist() == [True, False, False]
    assert distinct_weights(np.zeros((0, 3))).shape == (0,)
    assert distinct_weights(np.zeros((2, 1))).tolist() == [True, True]


def test_portfolio_without_its_circuit():
    t = task("blocksworld", "p04")
    m = MaxSatSampler(t, portfolio="no-circuit").fit()
    assert m._circuit is None and m._matching is not None
    P = frames(t.n_features, np.random.default_rng(17))
    got, res = m.predict_with_result(P)
    assert np.allclose(log_likelihood(P, got), log_likelihood(P, ExactSampler(t).predict(P)), atol=1e-6)
    assert res.by_matching.any() and not (res.by_matching & res.fast_path).any()
    with pytest.raises(InputError, match="portfolio must be True, False or 'no-circuit'"):
        MaxSatSampler(t, portfolio="circuit").fit()


def test_compiled_fallback_keeps_the_matching_tier():
    from fss_sat.compiled import CompileConfig

    t = task("blocksworld", "p04")
    with pytest.warns(RuntimeWarning, match="falls back"):
        c = CompiledSampler(t, config=CompileConfig(max_nodes=10)).fit()
    assert c.fallback_.portfolio == "no-circuit" and c.fallback_._matching is not None


@pytest.mark.oracle
def test_the_hand_is_held_exactly_whatever_the_rounds(monkeypatch):
    """Blocksworld's hand (`holding(x)`, `handempty`) is a row and a column of the assignment;
    any number of re-balancing rounds gives optimal states only, and more rounds prove more."""
    from fss_sat.samplers import matching, matching_batch

    t = task("blocksworld", "p04")
    P = np.concatenate([_noisy_views(t, 200, 18), frames(t.n_features, np.random.default_rng(18))])
    W = MaxSatSampler(t).fit().integer_weights(P).astype(float)
    best = ExactSampler(t).predict(P)
    S = space("blocksworld", "p04")
    counts = {}
    for rounds in (0, 1, 2, 5):
        monkeypatch.setattr(matching, "HAND_ROUNDS", rounds)
        monkeypatch.setattr(matching_batch, "HAND_ROUNDS", rounds)
        route, batch = _route(t)
        hand = [h for h in route._hands if h[1] is not None]
        assert len(hand) == 1 and t.features[hand[0][1]] == "handempty()" and hand[0][2]
        assert sorted(t.features[f] for f, _, _ in hand[0][0]) == [f"holding({b})" for b in "abcd"]
        got, solved = batch.solve(W, expand=False)
        assert S.contains_many(got[solved]).all()
        assert np.array_equal((W * got)[solved].sum(axis=1), (W * best)[solved].sum(axis=1))
        for k in np.flatnonzero(solved)[:40]:
            assert np.array_equal(got[k], route.solve(W[k], max_nodes=1)), k
        counts[rounds] = int(solved.sum())
    assert counts[0] <= counts[2] <= counts[5] and counts[0] < counts[5], counts
