"""Compiled exact inference against enumeration, closed-form counts, torch, budgets and fallback."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import loop_problems, shipped_problems, slow_unless, space, task
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fss_sat import InputError
from fss_sat.compiled import (
    CompileConfig,
    CompiledCircuit,
    auto_order,
    compile_circuit,
    compile_encoding,
    compile_states,
)
from fss_sat.encode import compile_task
from fss_sat.errors import SolverError
from fss_sat.problems import generated_task
from fss_sat.samplers import ExactSampler, MaxSatSampler, log_likelihood
from fss_sat.samplers.base import log_odds
from fss_sat.samplers.compiled import CompiledSampler

ENUMERABLE = [p for p in shipped_problems() if p not in (("blocksworld", "p08"), ("tables", "p05"))]
A000262 = [1, 1, 3, 13, 73, 501, 4051, 37633, 394353, 4596553, 58941091, 824073141, 12470162233]

_cache: dict = {}


def circuits(domain, problem):
    """(cnf circuit, states circuit) compiled with the same order, cached."""
    key = (domain, problem)
    if key not in _cache:
        t = task(domain, problem)
        enc = compile_task(t)
        order = auto_order(t, enc.constraints)
        _cache[key] = (compile_encoding(enc, order=order), compile_states(space(domain, problem).bit_matrix(), order=order))
    return _cache[key]


def exact(domain, problem, threshold=0.5):
    return ExactSampler(task(domain, problem), threshold=threshold).fit(space=space(domain, problem))


def frames(domain, problem, n, seed, margin=1.5):
    t = task(domain, problem)
    rng = np.random.default_rng(seed)
    M = space(domain, problem).bit_matrix()
    truth = M[rng.integers(0, len(M), n - n // 2)]
    noisy = 1 / (1 + np.exp(-(np.where(truth, margin, -margin) + rng.normal(0, 1.5, truth.shape))))
    return np.vstack([rng.random((n // 2, t.n_features)), noisy])


def same_arrays(a, b) -> bool:
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in ("order", "level_ptr", "var", "lo", "hi"))


@pytest.mark.parametrize("domain,problem", loop_problems(ENUMERABLE))
def test_both_routes_give_the_same_diagram_and_the_bfs_count(domain, problem):
    cnf, states = circuits(domain, problem)
    assert same_arrays(cnf, states)  # reduced OBDDs are canonical for a fixed order
    assert CompiledCircuit(cnf).model_count() == len(space(domain, problem))
    assert cnf.n_nodes == cnf.level_ptr[-1] and cnf.var[-1] == -1


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", loop_problems(ENUMERABLE))
def test_map_marginals_and_log_partition_equal_enumeration(domain, problem):
    t = task(domain, problem)
    P = frames(domain, problem, 60, seed=len(domain) * 7 + int(problem[1:]))
    W = log_odds(P, 0.5)
    ex = exact(domain, problem)
    best = log_likelihood(P, ex.predict(P))
    want_marg, want_z = ex.predict_proba(P), ex.log_partition(P)
    for c in circuits(domain, problem):
        cc = CompiledCircuit(c)
        X, score = cc.map_with_score(W)
        assert space(domain, problem).contains_many(X).all()
        assert np.allclose(log_likelihood(P, X), best, rtol=0, atol=1e-9)  # ties allowed
        assert np.allclose(score, (W * X).sum(1), rtol=0, atol=1e-9)
        assert np.allclose(cc.marginals(W), want_marg, rtol=0, atol=1e-9)
        assert np.allclose(cc.log_partition(W), want_z, rtol=0, atol=1e-9)
        S = cc.sample(W[:5], 4, np.random.default_rng(0))
        assert S.shape == (5, 4, t.n_features) and space(domain, problem).contains_many(S.reshape(-1, t.n_features)).all()


def test_canonical_order_is_exact_too_and_larger():
    t, sp = task("blocksworld", "p05"), space("blocksworld", "p05")
    canon = compile_circuit(t, route="states", space=sp, config=CompileConfig(order="canonical"))
    auto = compile_circuit(t, route="states", space=sp)
    assert np.array_equal(canon.order, np.arange(t.n_features))
    assert canon.n_nodes > auto.n_nodes
    P = frames("blocksworld", "p05", 30, seed=1)
    W = log_odds(P, 0.5)
    assert np.allclose(CompiledCircuit(canon).marginals(W), exact("blocksworld", "p05").predict_proba(P), atol=1e-9)


@pytest.mark.parametrize("domain,problem", [("tables", "p03"), ("gripper", "p02"), ("hanoi", "p03"), ("containers", "p04")])
def test_clause_level_compilation_equals_native_groups(domain, problem):
    """Pairwise at-most-one groups compiled clause by clause give the same diagram."""
    enc = compile_task(task(domain, problem))
    assert same_arrays(compile_encoding(enc, native=False), compile_encoding(enc))


def test_extreme_probabilities_stay_exact():
    t = task("blocksworld", "p04")
    rng = np.random.default_rng(4)
    P = rng.choice([1e-15, 1 - 1e-15, 0.5, 0.3], size=(40, t.n_features))
    W = log_odds(P, 0.5)
    cc = CompiledCircuit(circuits("blocksworld", "p04")[0])
    ex = exact("blocksworld", "p04")
    assert np.all(np.isfinite(cc.log_partition(W)))
    assert np.allclose(cc.marginals(W), ex.predict_proba(P), atol=1e-9)
    assert np.allclose(log_likelihood(P, cc.map(W)), log_likelihood(P, ex.predict(P)), atol=1e-9)


def test_samples_follow_the_posterior():
    from scipy.stats import chisquare

    ex = exact("tables", "p01")
    P = frames("tables", "p01", 2, seed=7)[1:]
    draws = CompiledCircuit(circuits("tables", "p01")[0]).sample(log_odds(P, 0.5), 20000, np.random.default_rng(0))[0]
    idx = ex.space_.indices_of(draws)
    assert (idx >= 0).all()
    post = ex.posterior(P)[0]
    keep = post * 20000 >= 5
    obs = np.bincount(idx, minlength=len(post))
    f_obs = np.append(obs[keep], obs[~keep].sum())
    f_exp = np.append(post[keep], post[~keep].sum()) * 20000
    assert chisquare(f_obs, f_exp).pvalue > 1e-3


@pytest.mark.parametrize("n", slow_unless([10, 12], [10]))
def test_blocksworld_count_matches_closed_form(n):
    t = generated_task("blocksworld", n)
    cfg = CompileConfig(max_nodes=40_000_000, max_seconds=900)
    c = compile_circuit(t, rules="static,invariants,cycles", config=cfg)
    assert CompiledCircuit(c).model_count() == A000262[n] + n * A000262[n - 1]


@pytest.mark.parametrize("items,tables", [(12, 8), (20, 10)])
def test_tables_count_matches_closed_form(items, tables):
    t = generated_task("tables", items, tables)
    cc = CompiledCircuit(compile_circuit(t, rules="static,invariants,cycles"))
    count = cc.model_count()
    assert isinstance(count, int) and count == tables**items + items * tables ** (items - 1)
    W = np.random.default_rng(0).normal(0, 3, (20, t.n_features))
    m, X = cc.marginals(W), cc.map(W)
    for i in t.objects_of(["item"]):  # exactly one place per item, in the MAP and in expectation
        group = [t.index[f"on-table({i},{x})"] for x in t.objects_of(["table"])] + [t.index[f"robot-gripping({i})"]]
        assert np.allclose(m[:, group].sum(1), 1.0, atol=1e-9) and (X[:, group].sum(1) == 1).all()
    hand = [t.index["robot-gripper-empty()"]] + [t.index[f"robot-gripping({i})"] for i in t.objects_of(["item"])]
    assert np.allclose(m[:, hand].sum(1), 1.0, atol=1e-9) and (X[:, hand].sum(1) == 1).all()


# ------------------------------------------------------------------ torch
import torch  # noqa: E402  (the dev extra installs the CPU build)


def _devices():
    return ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])


@pytest.mark.torch
@pytest.mark.parametrize("device", _devices())
@pytest.mark.parametrize("domain,problem", [("blocksworld", "p04"), ("tables", "p02"), ("containers", "p04")])
def test_torch_passes_equal_numpy_and_gradients_are_marginals(domain, problem, device):
    from fss_sat.compiled import TorchCircuit

    c = circuits(domain, problem)[0]
    cc, tc = CompiledCircuit(c), TorchCircuit(c, device=device)
    P = frames(domain, problem, 30, seed=2)
    W = log_odds(P, 0.5)
    w = torch.tensor(W, device=device, requires_grad=True)
    logz = tc.log_partition(w)
    assert np.allclose(logz.detach().cpu().numpy(), cc.log_partition(W), atol=1e-9)
    (grad,) = torch.autograd.grad(logz.sum(), w)
    assert np.allclose(grad.cpu().numpy(), cc.marginals(W), atol=1e-9)
    assert np.allclose(tc.marginals(w).cpu().numpy(), cc.marginals(W), atol=1e-9)
    assert np.array_equal(tc.map(w).cpu().numpy(), cc.map(W))
    Y = torch.tensor(space(domain, problem).bit_matrix()[:30], device=device)
    ll = tc.log_likelihood(w, Y)
    assert np.allclose(ll.detach().cpu().numpy(), (W * Y.cpu().numpy()).sum(1) - cc.log_partition(W), atol=1e-9)
    assert bool((ll <= 1e-12).all())
    S = tc.sample(w, 3, generator=torch.Generator(device=device).manual_seed(0)).cpu().numpy()
    assert space(domain, problem).contains_many(S.reshape(-1, c.n_features)).all()


@pytest.mark.torch
def test_torch_training_step_raises_the_constrained_likelihood():
    from fss_sat.compiled import TorchCircuit

    c = circuits("blocksworld", "p04")[0]
    tc = TorchCircuit(c)
    Y = torch.tensor(space("blocksworld", "p04").bit_matrix()[:8])
    w = torch.zeros((8, c.n_features), dtype=torch.float64, requires_grad=True)
    opt = torch.optim.SGD([w], lr=1.0)
    before = tc.log_likelihood(w, Y).sum()
    for _ in range(3):
        opt.zero_grad()
        (-tc.log_likelihood(w, Y).sum()).backward()
        opt.step()
    assert tc.log_likelihood(w, Y).sum() > before


# ------------------------------------------------------------------ sampler, budgets, fallback
def test_compiled_sampler_matches_exact_with_threshold_shift():
    t = task("tables", "p02")
    P = frames("tables", "p02", 50, seed=11)
    for thr in (0.3, 0.5, 0.7):
        s = CompiledSampler(t, threshold=thr).fit()
        ex = exact("tables", "p02", threshold=thr)
        assert np.allclose(log_likelihood(P, s.predict(P)) - log_likelihood(P, ex.predict(P)), 0, atol=1e-9)
        assert np.allclose(s.predict_proba(P), ex.predict_proba(P), atol=1e-9) and s.marginals_exact_
        assert np.allclose(s.log_partition(P), ex.log_partition(P), atol=1e-9)
    out = s({f: 0.9 for f in t.features})
    assert set(out) == set(t.features) and space("tables", "p02").contains([f for f, v in out.items() if v])


def test_maxsat_compiled_backend_delegates():
    t = task("blocksworld", "p05")
    P = frames("blocksworld", "p05", 40, seed=5)
    m = MaxSatSampler(t, backend="compiled").fit()
    ex = exact("blocksworld", "p05")
    assert np.allclose(log_likelihood(P, m.predict(P)), log_likelihood(P, ex.predict(P)), atol=1e-9)
    assert m.result_.solve_ms.shape == (40,)
    assert np.allclose(m.predict_proba(P), ex.predict_proba(P), atol=1e-9) and m.marginals_exact_
    S = m.sample(P[:3], 5, random_state=0)
    assert m.samples_exact_ and space("blocksworld", "p05").contains_many(S.reshape(-1, t.n_features)).all()


def test_budgets_raise_solver_error():
    t = task("blocksworld", "p05")
    with pytest.raises(SolverError, match="max_nodes"):
        compile_circuit(t, config=CompileConfig(max_nodes=50))
    with pytest.raises(SolverError, match="max_seconds"):
        compile_circuit(t, config=CompileConfig(max_seconds=1e-9))
    with pytest.raises(SolverError, match="max_nodes"):
        compile_states(space("blocksworld", "p05").bit_matrix(), config=CompileConfig(max_nodes=50))
    with pytest.raises(SolverError, match="max_nodes"):
        CompiledSampler(t, config=CompileConfig(max_nodes=50), fallback=False).fit()


def test_sampler_falls_back_to_maxsat_past_the_budget():
    t = task("blocksworld", "p05")
    P = frames("blocksworld", "p05", 20, seed=3)
    with pytest.warns(RuntimeWarning, match="falls back to MaxSAT"):
        s = CompiledSampler(t, config=CompileConfig(max_nodes=50)).fit()
    assert isinstance(s.fallback_, MaxSatSampler) and s.circuit_ is None
    ex = exact("blocksworld", "p05")
    assert np.allclose(log_likelihood(P, s.predict(P)), log_likelihood(P, ex.predict(P)), atol=1e-6 * t.n_features)
    assert s.predict_proba(P).shape == P.shape and s.sample(P[:2], 2, 0).shape == (2, 2, t.n_features)
    with pytest.raises(SolverError, match="fell back"):
        s.log_partition(P)


def test_bad_options_and_inputs_raise_input_error():
    t = task("tables", "p01")
    with pytest.raises(InputError, match="variable order"):
        CompileConfig(order="random")
    with pytest.raises(InputError, match="max_nodes"):
        CompileConfig(max_nodes=0)
    with pytest.raises(InputError, match="route"):
        compile_circuit(t, route="sdd")
    with pytest.raises(InputError, match="permutation"):
        compile_states(space("tables", "p01").bit_matrix(), order=[0, 0, 1])
    cc = CompiledCircuit(circuits("tables", "p01")[0])
    with pytest.raises(InputError, match="shape"):
        cc.map(np.zeros((2, 3)))
    with pytest.raises(InputError, match="finite"):
        cc.marginals(np.full((1, t.n_features), np.inf))
    with pytest.raises(InputError, match="at least 1"):
        cc.sample(np.zeros((1, t.n_features)), 0)


def test_compilation_and_sampling_are_deterministic():
    t = task("containers", "p04")
    a, b = compile_circuit(t), compile_circuit(t)
    assert same_arrays(a, b)
    W = log_odds(frames("containers", "p04", 10, seed=0), 0.5)
    cc = CompiledCircuit(a)
    assert np.array_equal(cc.sample(W, 3, 42), cc.sample(W, 3, 42))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.floats(0.0, 1.0), min_size=17, max_size=17), st.floats(0.05, 0.95))
def test_map_is_valid_and_optimal(probs, thr):
    t = task("tables", "p02")
    P = np.array([probs])
    X = CompiledSampler(t, threshold=thr).predict(P)
    ex = exact("tables", "p02", threshold=thr)
    assert space("tables", "p02").contains(X[0])
    W = log_odds(P, thr)
    assert (W * X).sum() == pytest.approx((W * ex.predict(P)).sum(), abs=1e-9)
