"""The fast exact routes give optimal states: the circuit's one-frame pass, and MaxSAT's
circuit tier without a solver call per frame (issue 28), on random and adversarial frames.

Oracles: enumeration of the BFS states (`ExactSampler`), and the solver route (`MaxSatSampler`
with `portfolio=False`: CP-SAT and lazy cycle bans). A route that returned a non-optimal state
would show a lower log-likelihood than enumeration on some frame.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import space, task

from fss_sat.compiled import passes
from fss_sat.problems import blocksworld_domain, blocksworld_problem, gripper_domain, gripper_problem
from fss_sat.samplers import CompiledSampler, ExactSampler, MaxSatSampler
from fss_sat.samplers.base import log_likelihood, log_odds

PROBLEMS = [("blocksworld", "p04"), ("hanoi", "p03"), ("tables", "p03"), ("containers", "p04")]


def frames(F: int, rng: np.random.Generator) -> np.ndarray:
    """Random frames, then the adversarial families: all low, all half, all high, ties
    (repeated values), values at the extremes."""
    rand = 1 / (1 + np.exp(-rng.normal(0, 2.0, (40, F))))
    ties = rng.choice([0.2, 0.5, 0.8], size=(10, F))
    fixed = np.stack([np.full(F, v) for v in (0.0, 0.01, 0.1, 0.5, 0.9, 0.99, 1.0)])
    return np.concatenate([rand, ties, fixed])


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", PROBLEMS)
def test_one_frame_pass_equals_the_batched_pass_and_enumeration(domain, problem, monkeypatch):
    t = task(domain, problem)
    circuit = CompiledSampler(t).fit().compiled_
    monkeypatch.setattr(passes, "SCALAR_MAX_NODES", 0)  # every single frame takes `_map_one`
    P = frames(t.n_features, np.random.default_rng(1))
    W = log_odds(P, 0.5)
    one = np.array([circuit.map(W[k : k + 1])[0] for k in range(len(W))])
    assert np.array_equal(one, circuit.map(W))  # the same states as the batched pass, ties included
    assert space(domain, problem).contains_many(one).all()
    best = log_likelihood(P, ExactSampler(t).predict(P))
    assert np.allclose(log_likelihood(P, one), best, atol=1e-6)


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", PROBLEMS)
def test_maxsat_circuit_tier_is_optimal_and_flags_the_fast_path(domain, problem):
    t = task(domain, problem)
    P = frames(t.n_features, np.random.default_rng(2))
    m = MaxSatSampler(t).fit()
    assert m._circuit is not None  # these tasks take the circuit tier
    batch, res = m.predict_with_result(P)
    alone = np.array([m.predict(P[k : k + 1])[0] for k in range(len(P))])
    # alone, a frame of distinct weights may take the matching tier; both are optimal, and a
    # frame of repeated weights (ties possible) gets the batch's state exactly
    W = m.integer_weights(P)
    assert np.array_equal((W * batch).sum(axis=1), (W * alone).sum(axis=1))
    repeated = np.array([np.unique(w).size < w.size for w in W])
    assert repeated.sum() >= 17 and np.array_equal(batch[repeated], alone[repeated])
    best = log_likelihood(P, ExactSampler(t).predict(P))
    assert np.allclose(log_likelihood(P, batch), best, atol=1e-6)
    solver = MaxSatSampler(t, portfolio=False).predict(P)
    assert np.allclose(log_likelihood(P, solver), best, atol=1e-6)
    # the fast path is flagged exactly where the thresholded state is the answer (a valid one)
    thresholded = P > 0.5
    assert np.array_equal(res.fast_path, (batch == thresholded).all(axis=1))
    assert np.array_equal(res.by_circuit, ~res.fast_path)
    assert space(domain, problem).contains_many(thresholded[res.fast_path]).all()


@pytest.mark.oracle
@pytest.mark.parametrize("make", [lambda: (blocksworld_domain(), blocksworld_problem(6)),
                                  lambda: (gripper_domain(), gripper_problem(35))], ids=["blocks6", "gripper35"])
def test_larger_tasks_take_the_circuit_and_agree_with_the_solver(make):
    from fss_sat import load_task

    t = load_task(*make())
    m = MaxSatSampler(t).fit()
    assert m._circuit is not None  # 55 and 144 features: within the portfolio's cap
    rng = np.random.default_rng(3)
    P = frames(t.n_features, rng)[:25]
    got = m.predict(P)
    solver = MaxSatSampler(t, portfolio=False).predict(P)
    assert np.allclose(log_likelihood(P, got), log_likelihood(P, solver), atol=1e-6)
    assert all(m.satisfies(row) for row in got)


# ------------------------------------------------------------------ the matching tier
MATCHING = [("blocksworld", "p04"), ("hanoi", "p03"), ("tables", "p03"), ("containers", "p04"), ("gripper", "p03"),
            ("realrobot", "p03")]


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", MATCHING)
def test_matching_route_is_optimal_against_enumeration(domain, problem):
    from fss_sat.constraints.derive import derive_constraints
    from fss_sat.samplers.matching import MatchingRoute

    t = task(domain, problem)
    route = MatchingRoute.build(t.n_features, t.index, derive_constraints(t))
    assert route is not None
    P = frames(t.n_features, np.random.default_rng(4))
    W = MaxSatSampler(t).fit().integer_weights(P).astype(float)
    best = ExactSampler(t).predict(P)
    S = space(domain, problem)
    solved = 0
    for k in range(len(P)):
        bits = route.solve(W[k], max_nodes=400)
        if bits is None:
            continue
        solved += 1
        assert S.contains(bits), k
        assert (W[k] * bits).sum() == pytest.approx((W[k] * best[k]).sum(), abs=1e-9), k
    assert solved >= 40  # the random frames at least; frames of ties may run past the node limit


@pytest.mark.oracle
@pytest.mark.parametrize("blocks", [10, 12])
def test_maxsat_takes_the_matching_tier_where_no_circuit_fits(blocks):
    from fss_sat import load_task

    t = load_task(blocksworld_domain(), blocksworld_problem(blocks))
    m = MaxSatSampler(t).fit()
    assert m._circuit is None and m._matching is not None
    rng = np.random.default_rng(5)
    P = frames(t.n_features, rng)[:30]
    got, res = m.predict_with_result(P)
    solver = MaxSatSampler(t, portfolio=False).predict(P)
    W = m.integer_weights(P)
    assert np.array_equal((W * got).sum(axis=1), (W * solver).sum(axis=1))  # the same optimum, in weight units
    assert all(m.satisfies(row) for row in got) and not res.timed_out.any()
    assert np.array_equal(res.fast_path, (got == (W > 0)).all(axis=1) & res.fast_path)


def test_matching_route_splits_cycles_and_groups_until_valid():
    """A frame whose best assignment is a 3-cycle with two blocks held: the route must branch on
    the cycle and the hand, and still return the optimum the solver finds."""
    from fss_sat import load_task

    t = load_task(blocksworld_domain(), blocksworld_problem(10))
    m = MaxSatSampler(t).fit()
    p = dict(zip(t.features, np.where(t.init_bits(), 0.9, 0.1)))  # a clear view of :init
    p |= {"on(a,b)": 0.99, "on(b,c)": 0.99, "on(c,a)": 0.99, "holding(d)": 0.95, "holding(e)": 0.95}
    P = np.array([[p[f] for f in t.features]])
    W = m.integer_weights(P)[0]
    bits = m._matching.solve(W, max_nodes=64)
    assert bits is not None and m.satisfies(bits)  # the route itself proved it, after branching
    solver = MaxSatSampler(t, portfolio=False).predict(P)[0]
    assert (W * bits).sum() == (W * solver).sum()
    assert np.array_equal(m.predict(P)[0], bits)


def test_frames_of_ties_run_past_the_node_limit_and_go_to_the_solver():
    """Every probability low: the relaxation prefers cycles of `on` edges (one edge fills two
    groups), the route gives up at its limit, and the solver answers: still exact."""
    from fss_sat import load_task

    t = load_task(blocksworld_domain(), blocksworld_problem(10))
    m = MaxSatSampler(t).fit()
    P = np.full((1, t.n_features), 0.02)
    assert m._matching.solve(m.integer_weights(P)[0], max_nodes=64) is None
    got = m.predict(P)
    solver = MaxSatSampler(t, portfolio=False).predict(P)
    W = m.integer_weights(P)
    assert (W * got).sum() == (W * solver).sum() and m.satisfies(got[0])


@pytest.mark.ipc
@pytest.mark.oracle
@pytest.mark.parametrize("folder,problem", [("driverlog", "p01.pddl"), ("snake-opt18-strips", None),
                                            ("ricochet-robots-opt23-adl", None), ("settlers-opt18-adl", None)])
def test_matching_tier_on_ipc_problems_nobody_here_wrote(folder, problem):
    """IPC files where the portfolio takes the matching tier (no circuit fits): the same optimum
    as the solver route on noisy and constant frames, and valid states."""
    from conftest import ROOT

    from fss_sat import load_task

    d = ROOT / "tests" / "data" / "ipc_dev" / folder
    problem = problem or next(p.name for p in sorted(d.glob("*.pddl")) if p.name != "domain.pddl")
    t = load_task(d / "domain.pddl", d / problem)
    m = MaxSatSampler(t).fit()
    assert m._circuit is None and m._matching is not None
    rng = np.random.default_rng(6)
    P = np.concatenate([1 / (1 + np.exp(-rng.normal(0, 2.5, (6, t.n_features)))),
                        np.full((1, t.n_features), 0.2), np.full((1, t.n_features), 0.8)])
    got = m.predict(P)
    solver, res = MaxSatSampler(t, portfolio=False).predict_with_result(P)
    assert not res.timed_out.any()
    W = m.integer_weights(P)
    assert np.array_equal((W * got).sum(axis=1), (W * solver).sum(axis=1))
    assert all(m.satisfies(row) for row in got)
    assert m._matching_tally[0] >= 6  # the tier answered (it gives up only past its node limit)
