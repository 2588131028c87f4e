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
    assert np.array_equal(batch, alone)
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
