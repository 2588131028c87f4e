"""Samplers against oracles: MaxSAT vs enumeration vs brute force, greedy vs the paper's Figure 1d."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from conftest import SMALL, loop_problems, space, task
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fss_sat import InputError
from fss_sat.adapters import ConstrainedEstimator
from fss_sat.samplers import ExactSampler, GreedyCoocSampler, MaxSatSampler, ThresholdSampler, log_likelihood


def make_frames(domain, problem, n, seed):
    t = task(domain, problem)
    rng = np.random.default_rng(seed)
    M = space(domain, problem).bit_matrix()
    uniform = rng.random((n // 2, t.n_features))
    truth = M[rng.integers(0, len(M), n - n // 2)]
    logits = np.where(truth, 1.5, -1.5) + rng.normal(0, 1.5, truth.shape)
    noisy = 1 / (1 + np.exp(-logits))
    return np.vstack([uniform, noisy])


ORACLE = SMALL + [("hanoi", "p05"), ("containers", "p05")]
_exact: dict = {}


def exact_for(domain, problem):
    if (domain, problem) not in _exact:
        _exact[domain, problem] = ExactSampler(task(domain, problem)).fit(space=space(domain, problem))
    return _exact[domain, problem]


@pytest.mark.oracle
@pytest.mark.parametrize("portfolio", [False, True])
@pytest.mark.parametrize("backend", ["rc2", "cpsat"])
@pytest.mark.parametrize("domain,problem", loop_problems(ORACLE))
def test_maxsat_matches_enumeration(domain, problem, backend, portfolio):
    t = task(domain, problem)
    P = make_frames(domain, problem, 200, seed=hash((domain, problem)) % 1000)
    m = MaxSatSampler(t, backend=backend, timeout=None, portfolio=portfolio).fit()
    X = m.predict(P)
    ex = exact_for(domain, problem)
    E = ex.predict(P)
    assert space(domain, problem).contains_many(X).all()
    gap = log_likelihood(P, E) - log_likelihood(P, X)
    assert np.all(np.abs(gap) <= 1e-6 * t.n_features), gap.max()
    assert not m.result_.timed_out.any()


TINY = [("tables", "p01"), ("gripper", "p01"), ("blocksworld", "p03"), ("containers", "p03"), ("realrobot", "p01")]


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", TINY)
def test_exact_sampler_equals_brute_force(domain, problem):
    """MAP and marginals by looping over all 2^F assignments, keeping the reachable ones."""
    t = task(domain, problem)
    sp = space(domain, problem)
    F = t.n_features
    allrows = np.array(list(itertools.product([False, True], repeat=F)), dtype=bool)
    valid = allrows[sp.contains_many(allrows)]
    assert len(valid) == len(sp)
    P = make_frames(domain, problem, 20, seed=3)
    ex = exact_for(domain, problem)
    X, marg = ex.predict(P), ex.predict_proba(P)
    for r in range(len(P)):
        ll = log_likelihood(P[r][None, :], valid)
        assert log_likelihood(P[r], X[r]) == pytest.approx(ll.max(), abs=1e-9)
        w = np.exp(ll - ll.max())
        expected = (w[:, None] * valid).sum(0) / w.sum()
        assert np.allclose(marg[r], expected, atol=1e-9)


def test_exact_samples_follow_posterior():
    from scipy.stats import chisquare

    ex = exact_for("tables", "p01")
    P = make_frames("tables", "p01", 1, seed=7)
    draws = ex.sample(P, 20000, random_state=0)[0]
    idx = ex.space_.indices_of(draws)
    post = ex.posterior(P)[0]
    keep = post * 20000 >= 5
    obs = np.bincount(idx, minlength=len(post))
    f_obs = np.append(obs[keep], obs[~keep].sum())
    f_exp = np.append(post[keep], post[~keep].sum()) * 20000
    assert chisquare(f_obs, f_exp).pvalue > 1e-3


def test_threshold_shift_is_a_prior_bias():
    t = task("tables", "p02")
    P = make_frames("tables", "p02", 50, seed=11)
    for thr in (0.3, 0.7):
        m = MaxSatSampler(t, threshold=thr, timeout=None).fit()
        ex = ExactSampler(t, threshold=thr).fit(space=space("tables", "p02"))
        assert np.array_equal(m.predict(P), ex.predict(P))


@pytest.mark.oracle
def test_maxsat_marginals_are_exact_when_enumerable():
    t = task("gripper", "p01")
    P = make_frames("gripper", "p01", 10, seed=5)
    m = MaxSatSampler(t).fit()
    assert np.allclose(m.predict_proba(P), exact_for("gripper", "p01").predict_proba(P), atol=1e-12)
    assert m.marginals_exact_
    S = m.sample(P, 5, random_state=1)
    assert S.shape == (10, 5, t.n_features) and space("gripper", "p01").contains_many(S.reshape(-1, t.n_features)).all()


def test_perturb_and_map_estimate_when_not_enumerable():
    t = task("blocksworld", "p05")
    P = make_frames("blocksworld", "p05", 3, seed=2)
    m = MaxSatSampler(t, max_states=100, marginal_samples=40, portfolio=False).fit()
    est = m.predict_proba(P)
    assert m.marginals_exact_ is False
    exact = exact_for("blocksworld", "p05").predict_proba(P)
    assert np.abs(est - exact).mean() < 0.1
    S = m.sample(P, 4, random_state=0)
    assert m.samples_exact_ is False and space("blocksworld", "p05").contains_many(S.reshape(-1, t.n_features)).all()
    # with the portfolio's circuit, the same task gets exact marginals and posterior samples
    c = MaxSatSampler(t, max_states=100).fit()
    assert np.allclose(c.predict_proba(P), exact, atol=1e-9) and c.marginals_exact_ is True
    S = c.sample(P, 4, random_state=0)
    assert c.samples_exact_ is True and space("blocksworld", "p05").contains_many(S.reshape(-1, t.n_features)).all()


def test_timeout_returns_valid_state_and_flags_it():
    t = task("blocksworld", "p05")
    P = make_frames("blocksworld", "p05", 6, seed=4)[:3]
    m = MaxSatSampler(t, backend="cpsat", timeout=1e-9, portfolio=False).fit()
    X = m.predict(P)
    assert space("blocksworld", "p05").contains_many(X).all()
    assert (m.result_.timed_out | m.result_.fast_path).all()
    m = MaxSatSampler(t, backend="rc2", timeout=1e-9, portfolio=False).fit()
    X = m.predict(P)
    assert space("blocksworld", "p05").contains_many(X).all()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.floats(0, 1), min_size=29, max_size=29), st.sampled_from(["rc2", "cpsat"]))
def test_property_maxsat_output_satisfies_hard_clauses(ps, backend):
    m = _cached_maxsat(backend)
    X = m.predict(np.array([ps]))
    assert m.encoding_.satisfies(X[0])
    assert space("blocksworld", "p04").contains(X[0])


_ms: dict = {}


def _cached_maxsat(backend):
    if backend not in _ms:
        _ms[backend] = MaxSatSampler(task("blocksworld", "p04"), backend=backend, timeout=None, portfolio=False).fit()
    return _ms[backend]


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(0, 1), min_size=13, max_size=13), st.floats(0.01, 0.98), st.floats(0.001, 0.5))
def test_property_raising_threshold_never_adds_true_features(ps, t1, dt):
    t = task("tables", "p01")
    t2 = min(0.99, t1 + dt)
    P = np.array([ps])
    lo = ThresholdSampler(t, threshold=t1).predict(P)
    hi = ThresholdSampler(t, threshold=t2).predict(P)
    assert not (hi & ~lo).any()


# ---------------------------------------------------------------- greedy, the paper's FSS

FIG1D = {
    "on-table(milk-carton,wood-table)": 0.9,
    "on-table(red-apple,black-table)": 0.8,
    "robot-gripping(green-bottle)": 0.6,
    "robot-gripper-empty()": 0.5,
    "on-table(milk-carton,white-table)": 0.3,
    "robot-gripping(milk-carton)": 0.25,
}


def _fig1d_probs(t):
    return np.array([[FIG1D.get(f, 0.05) for f in t.features]])


def test_greedy_reproduces_figure_1d_cancel_pairs_and_result():
    t = task("tables", "p01")
    g = GreedyCoocSampler(t, threshold=0.2).fit()
    P = _fig1d_probs(t)
    pairs = g.cancel_pairs(P)
    assert len(pairs) == 4 and set(pairs) == {
        ("robot-gripper-empty()", "robot-gripping(green-bottle)"),
        ("robot-gripping(milk-carton)", "robot-gripping(green-bottle)"),
        ("on-table(milk-carton,white-table)", "on-table(milk-carton,wood-table)"),
        ("robot-gripping(milk-carton)", "on-table(milk-carton,wood-table)"),
    }
    X = g.predict(P)[0]
    assert set(t.atoms_from_bits(X)) == {
        "on-table(milk-carton,wood-table)", "on-table(red-apple,black-table)", "robot-gripping(green-bottle)",
    }
    scores = g.predict_proba(P)[0]
    assert scores[t.index["robot-gripper-empty()"]] == 0.0
    assert scores[t.index["on-table(milk-carton,wood-table)"]] == 0.9
    assert scores[t.index["on-table(green-bottle,wood-table)"]] == 0.05  # below threshold: raw p
    # thresholding alone keeps the invalid state
    assert not space("tables", "p01").contains(ThresholdSampler(t, threshold=0.2).predict(P)[0])


def test_greedy_cancelers_visited_in_descending_order():
    """A canceled canceler cancels nothing: a > b > c with a-b and b-c mutex but a, c compatible."""
    t = task("tables", "p01")
    g = GreedyCoocSampler(t, threshold=0.5).fit()
    probs = {f: 0.0 for f in t.features}
    probs["on-table(milk-carton,wood-table)"] = 0.9  # a
    probs["robot-gripping(milk-carton)"] = 0.8  # b: mutex with a and with c
    probs["robot-gripper-empty()"] = 0.7  # c: compatible with a
    X = g.predict(np.array([[probs[f] for f in t.features]]))[0]
    assert set(t.atoms_from_bits(X)) == {"on-table(milk-carton,wood-table)", "robot-gripper-empty()"}


def test_greedy_vectorised_matches_per_frame():
    t = task("blocksworld", "p04")
    P = make_frames("blocksworld", "p04", 100, seed=9)
    g = GreedyCoocSampler(t).fit()
    batch = g.predict(P)
    single = np.vstack([g.predict(P[i : i + 1]) for i in range(len(P))])
    assert np.array_equal(batch, single)


def test_greedy_fit_on_ground_truth_states():
    t = task("tables", "p01")
    gt = space("tables", "p01").bit_matrix()[:5]
    g = GreedyCoocSampler(t).fit(gt)
    assert g.n_reference_states_ == 5
    with pytest.raises(InputError, match="reference states must have shape"):
        GreedyCoocSampler(t).fit(np.zeros((3, 2), dtype=bool))


# ---------------------------------------------------------------- drop-in dict API


def test_dict_drop_in_ignores_static_atoms_and_takes_none_as_no_evidence():
    t = task("hanoi", "p03")
    m = MaxSatSampler(t).fit()
    ex = exact_for("hanoi", "p03")
    P = make_frames("hanoi", "p03", 1, seed=1)[0]
    d = {f: float(p) for f, p in zip(t.features, P)}
    d["smaller(peg1,d1)"] = 0.99  # static: accepted, ignored
    d[t.features[0]] = None  # abstained: p = 0.5
    out = m(d)
    assert list(out) == list(t.features) and all(isinstance(v, bool) for v in out.values())
    P2 = P.copy()
    P2[0] = 0.5
    assert [out[f] for f in t.features] == ex.predict(P2[None, :])[0].tolist()


def test_dict_drop_in_errors():
    t = task("tables", "p01")
    m = ThresholdSampler(t)
    full = {f: 0.5 for f in t.features}
    with pytest.raises(InputError, match=r"unknown atom 'on-table\(spoon,wood-table\)'"):
        m({**full, "on-table(spoon,wood-table)": 0.3})
    with pytest.raises(InputError, match=r"probability 1.5 is outside \[0, 1\]"):
        m({**full, "robot-gripper-empty()": 1.5})
    with pytest.raises(InputError, match="value is NaN"):
        m({**full, "robot-gripper-empty()": float("nan")})
    partial = dict(full)
    del partial["robot-gripper-empty()"]
    with pytest.raises(InputError, match=r"missing feature robot-gripper-empty\(\)"):
        m(partial)


def test_array_input_errors():
    t = task("tables", "p01")
    m = MaxSatSampler(t)
    with pytest.raises(InputError, match=r"shape \(2, 5\), expected \(N, 13\)"):
        m.predict(np.zeros((2, 5)))
    with pytest.raises(InputError, match="row 1, feature robot-gripper-empty\\(\\): NaN"):
        P = np.full((2, 13), 0.5)
        P[1, 12] = np.nan
        m.predict(P)
    with pytest.raises(InputError, match="threshold 1.5 must lie strictly between 0 and 1"):
        ThresholdSampler(t, threshold=1.5).predict(np.full((1, 13), 0.5))
    with pytest.raises(InputError, match="unknown MaxSAT backend 'z3'"):
        MaxSatSampler(t, backend="z3").fit()


class FakeEstimator:
    """An s3e-style estimator: `estimate_probabilities(images) -> dict[str, float]`."""

    def __init__(self, task, rows):
        self.task, self.rows = task, rows

    def estimate_probabilities(self, images):
        return {f: float(p) for f, p in zip(self.task.features, self.rows[images])}


def test_constrained_estimator_wraps_any_probabilistic_estimator():
    t = task("tables", "p02")
    P = make_frames("tables", "p02", 20, seed=13)
    est = ConstrainedEstimator(FakeEstimator(t, P), MaxSatSampler(t))
    for i in range(20):
        state = est(i)
        bits = np.array([state[f] for f in t.features])
        assert space("tables", "p02").contains(bits)
    assert est.estimate_probabilities(0) == FakeEstimator(t, P).estimate_probabilities(0)
    with pytest.raises(InputError, match="has no estimate_probabilities"):
        ConstrainedEstimator(object(), MaxSatSampler(t))
