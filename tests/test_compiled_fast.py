"""The fast compiled passes (issue 16): int32 MAP, linear-space marginals, the one-frame scalar
pass and threads, each against the float64 log-space passes and enumeration."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import space, task

from fss_sat.compiled import CompiledCircuit, compile_states
from fss_sat.compiled.linear import linear_rows
from fss_sat.samplers import ExactSampler
from fss_sat.samplers.base import log_odds

PROBLEMS = [("blocksworld", "p05"), ("tables", "p03"), ("hanoi", "p04"), ("gripper", "p02")]


def circuit(domain, problem):
    return compile_states(space(domain, problem).bit_matrix())


def weights(t, n, seed):
    """Noisy frames, uniform frames, near-certain frames and exact ties, mixed."""
    rng = np.random.default_rng(seed)
    P = np.vstack([
        rng.random((n, t.n_features)),
        rng.choice([1e-12, 1 - 1e-12, 0.5, 0.3], size=(n, t.n_features)),
        1 / (1 + np.exp(-rng.normal(0, 3, (n, t.n_features)))),
    ])
    return P, log_odds(P, 0.5)


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", PROBLEMS)
def test_map_matches_enumeration_one_frame_and_batched(domain, problem):
    t = task(domain, problem)
    P, W = weights(t, 20, 1)
    best = (W * ExactSampler(t).fit(space=space(domain, problem)).predict(P)).sum(1)
    for threads in (1, 2):
        cc = CompiledCircuit(circuit(domain, problem), threads=threads, chunk=7)  # several chunks
        X, score = cc.map_with_score(W)
        assert np.allclose(score, best, rtol=0, atol=1e-6 * t.n_features)  # int32: within F / scale
        assert np.allclose(score, (W * X).sum(1), rtol=0, atol=1e-9)
        one = np.vstack([cc.map(W[i : i + 1]) for i in range(len(W))])  # the scalar pass
        assert np.array_equal(one, X)  # a frame's answer does not depend on its batch
        assert np.array_equal(cc.map(W[::-1])[::-1], X)


def test_map_falls_back_to_float64_past_int32_range():
    t = task("blocksworld", "p05")
    rng = np.random.default_rng(2)
    W = rng.normal(0, 1e6, (9, t.n_features))  # sum |w| ~ 1e8 nats: no int32 scale of 1e6 fits
    cc = CompiledCircuit(circuit("blocksworld", "p05"))
    M = space("blocksworld", "p05").bit_matrix()
    best = (M.astype(float) @ W.T).max(axis=0)
    X, score = cc.map_with_score(W)
    assert np.allclose(score, best, rtol=1e-12, atol=0)
    assert np.array_equal(np.vstack([cc.map(W[i : i + 1]) for i in range(9)]), X)


def enumerated_marginals(M: np.ndarray, W: np.ndarray) -> np.ndarray:
    """Marginals by enumeration of the reachable states `M` (a softmax over their scores)."""
    S = W @ M.T.astype(float)
    Q = np.exp(S - S.max(axis=1, keepdims=True))
    return (Q / Q.sum(axis=1, keepdims=True)) @ M.astype(float)


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", PROBLEMS)
def test_linear_marginals_equal_the_log_space_pass_and_enumeration(domain, problem):
    t = task(domain, problem)
    _, W = weights(t, 15, 3)
    W = np.vstack([W, 60.0 * W[:10]])  # past the linear pass's range: the log-space pass
    fast = linear_rows(W)
    assert fast.any() and (~fast).any()  # the batch mixes both passes
    cc = CompiledCircuit(circuit(domain, problem), chunk=6)
    M = cc.marginals(W)
    assert np.allclose(M, enumerated_marginals(space(domain, problem).bit_matrix(), W), rtol=0, atol=1e-9)
    inv = np.argsort(cc.circuit.order)
    log_only = np.vstack([cc._marginals_chunk(np.ascontiguousarray(W[i : i + 1].T))[:, 0][inv] for i in np.flatnonzero(fast)])
    assert np.allclose(M[fast], log_only, rtol=0, atol=1e-12)


def test_threads_give_byte_identical_results():
    t = task("blocksworld", "p05")
    _, W = weights(t, 40, 4)
    a = CompiledCircuit(circuit("blocksworld", "p05"), threads=1, chunk=5)
    b = CompiledCircuit(circuit("blocksworld", "p05"), threads=3, chunk=5)
    assert np.array_equal(a.map(W), b.map(W))
    assert a.marginals(W).tobytes() == b.marginals(W).tobytes()
    assert a.log_partition(W).tobytes() == b.log_partition(W).tobytes()
