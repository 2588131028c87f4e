"""Temporal estimation: exact Viterbi / filtering against brute force, fixed-lag MaxSAT against
exact Viterbi, streaming semantics, validity, bad input and the `sample --temporal` CLI."""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import problem_paths, run_cli, slow_unless, space, task

from fss_sat.errors import InputError
from fss_sat.evaluation.trajectories import random_walk
from fss_sat.io import read_states, write_probabilities
from fss_sat.samplers import ExactSampler, log_odds
from fss_sat.temporal import TemporalSampler, TransitionModel, transition_log_prob

MODELS = {
    "no-reset": TransitionModel(p_success=0.8, p_reset=0.0),
    "reset": TransitionModel(p_success=0.9, p_reset=0.05, noop_weight=0.5),
    "forbid": TransitionModel(p_success=0.7, p_reset=0.05, noop_weight=3.0, inapplicable="forbid"),
}


# ---------------------------------------------------------------- an independent reference model


def ref_events(t, model: TransitionModel, x: np.ndarray, y: np.ndarray, key, S: int) -> list[float]:
    """Probabilities of every event that turns x into y, from first principles (task.apply)."""
    r = model.p_reset
    ev = [r / S] if r > 0 else []
    app = t.applicable(x)
    same = bool(np.array_equal(x, y))
    if key is None:
        n = len(app)
        for a in app:
            if np.array_equal(t.apply(x, a), y):
                ev.append((1 - r) / (n + model.noop_weight))
        if same:
            ev.append((1 - r) * model.noop_weight / (n + model.noop_weight))
    else:
        a = t.actions[key]
        if a in app:
            if np.array_equal(t.apply(x, a), y):
                ev.append((1 - r) * model.p_success)
            if same:
                ev.append((1 - r) * (1 - model.p_success))
        elif same and model.inapplicable == "fail":
            ev.append(1 - r)
    return [e for e in ev if e > 0]


_REF_LOG_T: dict = {}  # the matrices below, shared by the brute-force tests (each is S^2 task.apply calls)


def ref_log_T(t, model, X, key, objective):
    """Dense S x S log-transition matrix of the reference model (computed once per task, model,
    states, action and objective; callers get a copy)."""
    memo = (id(t), id(model), X.shape, X.tobytes(), key, objective)  # the entry keeps t and model alive
    if memo not in _REF_LOG_T:
        _REF_LOG_T[memo] = (t, model, _ref_log_T(t, model, X, key, objective))
    return _REF_LOG_T[memo][2].copy()


def _ref_log_T(t, model, X, key, objective):
    S = len(X)
    L = np.full((S, S), -np.inf)
    for a in range(S):
        for b in range(S):
            ev = ref_events(t, model, X[a], X[b], key, S)
            if ev:
                L[a, b] = math.log(max(ev) if objective == "explanation" else sum(ev))
    return L


def brute_force_best(t, model, X, P, keys, objective, threshold=0.5):
    """max over all S^T state sequences of the total log-score (dense broadcasting)."""
    E = log_odds(P, threshold) @ X.T.astype(float)
    S, T = len(X), len(P)
    tot = E[0]
    for s in range(1, T):
        L = ref_log_T(t, model, X, keys[s], objective)
        tot = tot[..., None] + L.reshape((1,) * (s - 1) + (S, S)) + E[s].reshape((1,) * s + (S,))
    return float(tot.max())


def case(domain, problem, n, seed, fail_prob=0.3):
    t = task(domain, problem)
    rng = np.random.default_rng(seed)
    walk = random_walk(t, n, fail_prob=fail_prob, random_state=rng)
    z = np.where(walk.states, 1.5, -1.5) + rng.normal(0, 2.0, walk.states.shape)
    return t, walk, 1 / (1 + np.exp(-z))


def exact(domain, problem, model, **kw):
    return TemporalSampler(task(domain, problem), model=model, **kw).fit(space=space(domain, problem))


# ---------------------------------------------------------------- exact Viterbi vs brute force


@pytest.mark.oracle
@pytest.mark.parametrize("objective", slow_unless(["explanation", "states"], ["explanation"]))
@pytest.mark.parametrize("known", slow_unless([True, False], [True]))
@pytest.mark.parametrize("mname", list(MODELS))
@pytest.mark.parametrize("domain,problem,n", slow_unless([("tables", "p01", 4), ("gripper", "p01", 4)], [("gripper", "p01", 4)]))
def test_exact_viterbi_equals_brute_force(domain, problem, n, mname, known, objective):
    model = MODELS[mname]
    for seed in range(2):
        t, walk, P = case(domain, problem, n, seed)
        acts = list(walk.actions) if known else None
        keys = acts if known else [None] * n
        s = exact(domain, problem, model, objective=objective)
        X = s.predict_sequence(P, acts)
        best = brute_force_best(t, model, s.space_.bit_matrix(), P, keys, objective)
        assert s.map_score_ == pytest.approx(best, abs=1e-9)
        assert s.log_score(P, acts, X) == pytest.approx(best, abs=1e-9)


@pytest.mark.slow
def test_transition_log_prob_matches_reference():
    t = task("gripper", "p01")  # gripper has actions that leave some states unchanged
    X = space("gripper", "p01").bit_matrix()
    from fss_sat.temporal import ActionTables

    tab = ActionTables(t)
    for model in MODELS.values():
        for key in [None, 0, 3, len(t.actions) - 1]:
            for obj in ("explanation", "states"):
                L = ref_log_T(t, model, X, key, obj)
                for a in range(len(X)):
                    for b in range(len(X)):
                        got = transition_log_prob(model, tab, X[a], X[b], key, math.log(len(X)), obj)
                        assert got == pytest.approx(L[a, b], abs=1e-12) or got == L[a, b] == -np.inf


# ---------------------------------------------------------------- filtering


@pytest.mark.parametrize("known", slow_unless([True, False], [True]))
@pytest.mark.parametrize("mname", slow_unless(["no-reset", "reset", "forbid"], ["forbid"]))
def test_filtering_matches_dense_forward(mname, known):
    model = MODELS[mname]
    t, walk, P = case("tables", "p01", 6, seed=3)
    acts = list(walk.actions) if known else None
    s = exact("tables", "p01", model)
    post = s.filter_posterior(P, acts)
    X = s.space_.bit_matrix()
    E = log_odds(P, 0.5) @ X.T.astype(float)
    alpha = np.exp(E[0] - E[0].max())
    alpha /= alpha.sum()
    for k in range(len(P)):
        if k:
            Tm = np.exp(ref_log_T(t, model, X, (acts or [None] * 6)[k], "states"))
            alpha = (alpha @ Tm) * np.exp(E[k] - E[k].max())
            alpha /= alpha.sum()
        np.testing.assert_allclose(post[k], alpha, atol=1e-10)
    np.testing.assert_allclose(post.sum(axis=1), 1.0, atol=1e-12)
    M = s.filter_marginals(P, acts)
    assert M.shape == P.shape and (M >= 0).all() and (M <= 1).all()
    np.testing.assert_allclose(M, post @ X, atol=1e-12)
    # the first frame has the uniform prior: the per-frame exact marginals
    np.testing.assert_allclose(M[0], ExactSampler(t).fit(space=s.space_).predict_proba(P[:1])[0], atol=1e-12)


@pytest.mark.oracle
@pytest.mark.parametrize("known", slow_unless([True, False], [True]))
@pytest.mark.parametrize("mname", slow_unless(["no-reset", "reset"], ["reset"]))
def test_smoothing_matches_brute_force(mname, known):
    """P(x_t | psi_1..T) by summing exp(score) over all S^T sequences (events summed)."""
    model = MODELS[mname]
    t, walk, P = case("tables", "p01", 4, seed=11)
    acts = list(walk.actions) if known else None
    keys = acts or [None] * 4
    s = exact("tables", "p01", model)
    X = s.space_.bit_matrix()
    S = len(X)
    E = log_odds(P, 0.5) @ X.T.astype(float)
    tot = E[0]
    for k in range(1, 4):
        L = ref_log_T(t, model, X, keys[k], "states")
        tot = tot[..., None] + L.reshape((1,) * (k - 1) + (S, S)) + E[k].reshape((1,) * k + (S,))
    joint = np.exp(tot - tot.max())
    joint /= joint.sum()
    post = s.smooth_posterior(P, acts)
    for k in range(4):
        axes = tuple(a for a in range(4) if a != k)
        np.testing.assert_allclose(post[k], joint.sum(axis=axes), atol=1e-10)
    np.testing.assert_allclose(post[-1], s.filter_posterior(P, acts)[-1], atol=1e-12)
    np.testing.assert_allclose(s.smooth_marginals(P, acts), post @ X, atol=1e-12)


# ---------------------------------------------------------------- fixed-lag MaxSAT vs exact Viterbi


@pytest.mark.parametrize("backend", ["cpsat", "rc2"])
@pytest.mark.parametrize("known", slow_unless([True, False], [True]))
@pytest.mark.parametrize("mname", list(MODELS))
@pytest.mark.parametrize("domain,problem", slow_unless([("tables", "p01"), ("blocksworld", "p03"), ("gripper", "p01")],
                                                     [("tables", "p01"), ("gripper", "p01")]))
def test_maxsat_full_window_equals_exact_viterbi(domain, problem, mname, known, backend):
    model = MODELS[mname]
    n = 5
    for seed in range(3):
        t, walk, P = case(domain, problem, n, seed)
        acts = list(walk.actions) if known else None
        ex = exact(domain, problem, model)
        ex.predict_sequence(P, acts)
        m = TemporalSampler(t, model=model, method="maxsat", window=n, backend=backend).fit()
        Y = m.predict_sequence(P, acts)
        assert space(domain, problem).contains_many(Y).all()
        assert abs(ex.log_score(P, acts, Y) - ex.map_score_) <= 1e-6 * t.n_features * n


def jump_case(domain, problem, n, seed):
    """A walk whose true state is replaced, from frame n // 2 on, by an unrelated valid state."""
    t = task(domain, problem)
    rng = np.random.default_rng(seed)
    walk = random_walk(t, n, fail_prob=0.2, random_state=rng)
    X = space(domain, problem).bit_matrix()
    truth = walk.states.copy()
    far = np.flatnonzero((X != truth[n // 2 - 1]).sum(axis=1) >= 4)
    truth[n // 2 :] = X[far[rng.integers(far.size)]]
    z = np.where(truth, 3.0, -3.0) + rng.normal(0, 1.0, truth.shape)
    return t, walk, 1 / (1 + np.exp(-z))


@pytest.mark.parametrize("backend", ["cpsat", "rc2"])
@pytest.mark.parametrize("known", [True, False])
@pytest.mark.parametrize("mname", ["reset", "forbid"])
@pytest.mark.parametrize("domain,problem", slow_unless([("tables", "p01"), ("blocksworld", "p03")], [("tables", "p01")]))
def test_maxsat_equals_exact_when_the_world_jumps(domain, problem, mname, known, backend):
    model = MODELS[mname]
    n = 6
    used_reset = 0
    for seed in range(2):
        t, walk, P = jump_case(domain, problem, n, seed)
        acts = list(walk.actions) if known else None
        ex = exact(domain, problem, model)
        X = ex.predict_sequence(P, acts)
        from fss_sat.temporal import ActionTables

        tab, keys = ActionTables(t), acts or [None] * n
        lr = model.log_reset(ex.log_n_states_)
        used_reset += sum(
            transition_log_prob(model, tab, X[k - 1], X[k], keys[k], ex.log_n_states_) == lr for k in range(1, n)
        )
        Y = TemporalSampler(t, model=model, method="maxsat", window=n, backend=backend).fit().predict_sequence(P, acts)
        assert space(domain, problem).contains_many(Y).all()
        assert abs(ex.log_score(P, acts, Y) - ex.map_score_) <= 1e-6 * t.n_features * n
    assert used_reset  # the scenario does exercise the reset event


def test_maxsat_window_longer_than_sequence_is_one_solve():
    t, walk, P = case("tables", "p01", 4, seed=1)
    m = TemporalSampler(t, method="maxsat", window=50).fit()
    ex = exact("tables", "p01", TransitionModel())
    ex.predict_sequence(P, walk.actions)
    Y = m.predict_sequence(P, walk.actions)
    assert abs(ex.log_score(P, walk.actions, Y) - ex.map_score_) <= 1e-6 * t.n_features * 4


@pytest.mark.parametrize("backend", ["cpsat", "rc2"])
def test_window_timeout_falls_back_to_a_valid_linked_sequence(monkeypatch, backend):
    """A window solve that finds nothing in time returns some model of the hard clauses."""
    import fss_sat.temporal.window as temporal

    monkeypatch.setattr(temporal, f"_solve_{backend}", lambda hard, soft, n_vars, timeout: (None, True))
    t, walk, P = case("blocksworld", "p03", 6, seed=12)
    m = TemporalSampler(t, model=TransitionModel(p_reset=0.0), method="maxsat", window=3, backend=backend).fit()
    X = m.predict_sequence(P, walk.actions)
    assert m.window_timeouts_ == 4
    assert space("blocksworld", "p03").contains_many(X).all()
    assert all(_linked(t, X[k - 1], X[k], walk.actions[k]) for k in range(1, 6))


# ---------------------------------------------------------------- validity and linkage


def _linked(t, x, y, key) -> bool:
    if np.array_equal(x, y):
        return True
    app = t.applicable(x)
    if key is None:
        return any(np.array_equal(t.apply(x, a), y) for a in app)
    a = t.actions[key]
    return a in app and np.array_equal(t.apply(x, a), y)


@pytest.mark.parametrize("method,window", [("exact", 1), ("maxsat", 3)])
@pytest.mark.parametrize("known", [True, False])
def test_states_valid_and_linked_without_reset(method, window, known):
    t, walk, P = case("blocksworld", "p03", 9, seed=5)
    acts = list(walk.actions) if known else None
    s = TemporalSampler(t, model=TransitionModel(p_reset=0.0), method=method, window=window).fit()
    X = s.predict_sequence(P, acts)
    assert space("blocksworld", "p03").contains_many(X).all()
    keys = acts or [None] * len(X)
    for k in range(1, len(X)):
        assert _linked(t, X[k - 1], X[k], keys[k]), k


def test_reset_lets_the_estimate_jump():
    """The walk is replaced mid-way by an unrelated state; only a model with a reset follows it."""
    t = task("tables", "p01")
    X = space("tables", "p01").bit_matrix()
    rng = np.random.default_rng(0)
    walk = random_walk(t, 10, random_state=rng)
    truth = walk.states.copy()
    other = X[np.flatnonzero(~(X == truth[4]).all(axis=1) & ~(X == truth[5]).all(axis=1))[7]]
    truth[5:] = other  # a person rearranged the items; the robot keeps reporting its actions
    P = np.where(truth, 0.97, 0.03)
    with_reset = exact("tables", "p01", TransitionModel(p_reset=0.01)).predict_sequence(P, walk.actions)
    assert (with_reset == truth).all(axis=1)[5:].all()
    without = exact("tables", "p01", TransitionModel(p_reset=0.0)).predict_sequence(P, walk.actions)
    assert not (without == truth).all(axis=1)[5:].all()


# ---------------------------------------------------------------- streaming semantics


@pytest.mark.parametrize("known", [True, False])
def test_exact_streaming_is_last_state_of_prefix_viterbi(known):
    t, walk, P = case("tables", "p02", 8, seed=2)
    acts = list(walk.actions) if known else [None] * 8
    s = TemporalSampler(t, model=TransitionModel(p_reset=0.02)).fit(space=space("tables", "p02"))
    ref = TemporalSampler(t, model=TransitionModel(p_reset=0.02)).fit(space=space("tables", "p02"))
    M = ref.filter_marginals(P, acts)
    for k in range(8):
        got = s.update(P[k], acts[k])
        assert np.array_equal(got, ref.predict_sequence(P[: k + 1], acts[: k + 1])[-1])
        np.testing.assert_allclose(s.marginals_, M[k], atol=1e-10)
    s.restart()
    assert np.array_equal(s.update(P[3]), ref.predict_sequence(P[3:4])[-1])


def test_maxsat_streaming_full_window_is_prefix_map():
    t, walk, P = case("tables", "p01", 6, seed=4)
    model = TransitionModel(p_reset=0.02)
    m = TemporalSampler(t, model=model, method="maxsat", window=6).fit()
    ex = exact("tables", "p01", model)
    for k in range(6):
        got = m.update(P[k], walk.actions[k])
        ex.predict_sequence(P[: k + 1], walk.actions[: k + 1])
        path = m.smoothed_
        assert path.shape == (k + 1, t.n_features) and np.array_equal(got, path[-1])
        assert abs(ex.log_score(P[: k + 1], walk.actions[: k + 1], path) - ex.map_score_) <= 1e-6 * t.n_features * (k + 1)


@pytest.mark.parametrize("known", [True, False])
def test_maxsat_streaming_matches_batch_fixed_lag(known):
    t, walk, P = case("blocksworld", "p03", 10, seed=6)
    acts = list(walk.actions) if known else [None] * 10
    m = TemporalSampler(t, method="maxsat", window=3).fit()
    batch = m.predict_sequence(P, acts)
    m.restart()
    last = [m.update(P[k], acts[k]) for k in range(10)]
    assert np.array_equal(m.smoothed_, batch)
    assert np.array_equal(last[-1], batch[-1])


def test_dict_drop_in_and_determinism():
    t, walk, P = case("tables", "p01", 5, seed=7)
    s = exact("tables", "p01", TransitionModel())
    out = [s(dict(zip(t.features, row.tolist())), a) for row, a in zip(P, walk.action_names(t))]
    assert all(isinstance(o, dict) and list(o) == list(t.features) for o in out)
    again = exact("tables", "p01", TransitionModel())
    assert [again(dict(zip(t.features, r.tolist())), a) for r, a in zip(P, walk.action_names(t))] == out
    m1 = TemporalSampler(t, method="maxsat", window=2).fit().predict_sequence(P, walk.actions)
    m2 = TemporalSampler(t, method="maxsat", window=2).fit().predict_sequence(P, walk.actions)
    assert np.array_equal(m1, m2)


def test_predict_and_predict_proba_treat_actions_as_unknown():
    t, walk, P = case("tables", "p01", 5, seed=8)
    s = exact("tables", "p01", TransitionModel())
    assert np.array_equal(s.predict(P), s.predict_sequence(P, None))
    np.testing.assert_allclose(s.predict_proba(P), s.filter_marginals(P, [None] * 5))


def test_auto_method_picks_exact_for_small_tasks():
    t = task("tables", "p01")
    assert TemporalSampler(t, method="auto").fit().method_ == "exact"
    assert TemporalSampler(t, method="auto", max_states=10).fit().method_ == "maxsat"


# ---------------------------------------------------------------- bad input


def test_bad_actions_raise_input_error():
    t, walk, P = case("tables", "p01", 3, seed=0)
    s = exact("tables", "p01", TransitionModel())
    with pytest.raises(InputError, match=r"actions\[1\]: unknown ground action 'fly\(milk-carton\)' for tables/"):
        s.predict_sequence(P, [None, "fly(milk-carton)", None])
    with pytest.raises(InputError, match="got 2 actions for 3 frames"):
        s.predict_sequence(P, [None, None])
    with pytest.raises(InputError, match=r"action index 999 out of range"):
        s.predict_sequence(P, [None, 999, None])
    with pytest.raises(InputError, match="expected a ground action name, index or None"):
        s.predict_sequence(P, [None, 1.5, None])
    with pytest.raises(InputError, match=r"frame 0: action: unknown ground action 'nope\(\)'"):
        s.update(P[0], "nope()")
    with pytest.raises(InputError, match="update takes one frame"):
        s.update(P)
    # names are matched like io.read_actions: case and spaces do not matter
    name = str(t.actions[0])
    assert np.array_equal(s.predict_sequence(P, ["-", name.upper().replace(",", ", "), None]), s.predict_sequence(P, [None, 0, None]))


@pytest.mark.parametrize(
    "kwargs,needle",
    [
        ({"p_success": 1.5}, r"p_success must be a probability in \[0, 1\]"),
        ({"p_reset": -0.1}, r"p_reset must be a probability"),
        ({"p_reset": 1.0}, "p_reset must be below 1"),
        ({"noop_weight": 0.0}, "noop_weight must be a positive number"),
        ({"inapplicable": "ignore"}, "inapplicable must be one of fail, forbid"),
    ],
)
def test_bad_transition_model(kwargs, needle):
    with pytest.raises(InputError, match=needle):
        TransitionModel(**kwargs)


@pytest.mark.parametrize(
    "kwargs,needle",
    [
        ({"method": "hmm"}, "unknown temporal method 'hmm'"),
        ({"window": 0}, "window must be a positive integer"),
        ({"backend": "glucose"}, "unknown MaxSAT backend 'glucose'"),
        ({"objective": "states", "method": "maxsat"}, "objective='states' needs method='exact'"),
        ({"threshold": 1.0}, "threshold 1.0 must lie strictly between 0 and 1"),
    ],
)
def test_bad_sampler_options(kwargs, needle):
    t, walk, P = case("tables", "p01", 3, seed=0)
    with pytest.raises(InputError, match=needle):
        TemporalSampler(t, **kwargs).fit().predict_sequence(P)


def test_forbid_without_reset_reports_impossible_actions():
    """Two sure put-downs in a row: after the first the gripper is empty, so the second cannot
    have been applicable; with `forbid` and no reset no state sequence explains that."""
    t = task("tables", "p01")
    model = TransitionModel(p_reset=0.0, p_success=1.0, inapplicable="forbid")
    put = next(k for k, a in enumerate(t.actions) if a.name == "put-down")
    P = np.full((3, t.n_features), 0.5)
    with pytest.raises(InputError, match="no valid state sequence explains the actions up to frame 2"):
        exact("tables", "p01", model).predict_sequence(P, [None, put, put])
    with pytest.raises(InputError, match="no valid state sequence explains the actions"):
        TemporalSampler(t, model=model, method="maxsat").fit().predict_sequence(P, [None, put, put])
    # with 'fail' the second put-down simply fails
    ok = exact("tables", "p01", TransitionModel(p_reset=0.0, p_success=1.0)).predict_sequence(P, [None, put, put])
    assert np.array_equal(ok[1], ok[2])


# ---------------------------------------------------------------- CLI


def _write(tmp_path, t, P, actions):
    pcsv = tmp_path / "p.csv"
    write_probabilities(t, P, pcsv)
    acts = tmp_path / "actions.txt"
    acts.write_text("".join(f"{a}\n" for a in actions))
    return pcsv, acts


@pytest.mark.parametrize("method", ["auto", "maxsat"])
def test_cli_temporal_matches_sampler(tmp_path, method):
    t, walk, P = case("tables", "p01", 6, seed=9)
    pcsv, acts = _write(tmp_path, t, P, walk.action_names(t))
    out = tmp_path / "out.csv"
    r = run_cli(
        "sample", *problem_paths("tables", "p01"), "--probs", str(pcsv), "--temporal", "--actions", str(acts),
        "--p-success", "0.8", "--p-reset", "0.02", "--window", "3", "--temporal-method", method, "-o", str(out),
    )
    assert r.returncode == 0, r.stderr
    model = TransitionModel(p_success=0.8, p_reset=0.02)
    want = TemporalSampler(t, model=model, method="exact" if method == "auto" else "maxsat", window=3).fit().predict_sequence(P, walk.actions)
    assert np.array_equal(read_states(t, out), want)


def test_cli_temporal_without_actions_to_stdout(tmp_path):
    t, walk, P = case("tables", "p01", 4, seed=10)
    pcsv = tmp_path / "p.csv"
    write_probabilities(t, P, pcsv)
    r = run_cli("sample", *problem_paths("tables", "p01"), "--probs", str(pcsv), "--temporal")
    assert r.returncode == 0, r.stderr
    assert len(r.stdout.splitlines()) == 5
    want = exact("tables", "p01", TransitionModel()).predict_sequence(P)
    assert r.stdout.startswith("frame,")  # the input's frame column is kept
    rows = np.array([[c == "1" for c in line.split(",")[1:]] for line in r.stdout.splitlines()[1:]])
    assert np.array_equal(rows, want)


@pytest.mark.parametrize(
    "lines,extra,needle",
    [
        (["-", "pick-up(milk-carton,wood-table)", "fly(milk-carton)", "-"], [], r"actions.txt:3: unknown ground action 'fly(milk-carton)'"),
        (["-", "-"], [], "actions.txt: 2 actions for 4 frames"),
        (["-"] * 4, ["--p-success", "1.5"], "p_success must be a probability in [0, 1], got 1.5"),
        (["-"] * 4, ["--window", "0"], "window must be a positive integer"),
    ],
)
def test_cli_temporal_bad_input_exit_2(tmp_path, lines, extra, needle):
    t, walk, P = case("tables", "p01", 4, seed=0)
    pcsv, acts = _write(tmp_path, t, P, lines)
    r = run_cli("sample", *problem_paths("tables", "p01"), "--probs", str(pcsv), "--temporal", "--actions", str(acts), *extra)
    assert r.returncode == 2, r.stdout
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and needle in err[0], r.stderr


def test_cli_actions_without_temporal_exit_2(tmp_path):
    t, walk, P = case("tables", "p01", 4, seed=0)
    pcsv, acts = _write(tmp_path, t, P, ["-"] * 4)
    r = run_cli("sample", *problem_paths("tables", "p01"), "--probs", str(pcsv), "--actions", str(acts))
    assert r.returncode == 2 and r.stderr.strip() == "error: --actions needs --temporal"


# ---------------------------------------------------------------- ADL: conditional effects and copies

ADL = Path(__file__).resolve().parent / "data" / "adl"


@functools.cache
def adl_task(name: str):
    from fss_sat import load_task

    return load_task(str(ADL / f"{name}.pddl"), str(ADL / f"{name}_p1.pddl"))


@functools.cache
def adl_space(name: str):
    from fss_sat import StateSpace

    return StateSpace.build(adl_task(name), max_states=50_000)


ADL_MODELS = {  # no reset: the window's valid states (hard clauses) may exceed the reachable ones
    "fail": TransitionModel(p_success=0.8, p_reset=0.0),
    "forbid": TransitionModel(p_success=0.7, p_reset=0.0, noop_weight=3.0, inapplicable="forbid"),
}


@pytest.mark.parametrize("known", slow_unless([True, False], [True]))
@pytest.mark.parametrize("mname", list(ADL_MODELS))
@pytest.mark.parametrize("name", ["elevator", "rooms", "briefcase"])  # cond + copies, copies, cond
def test_maxsat_window_equals_exact_viterbi_on_adl(name, mname, known):
    """A window anchored on a reachable state, with no reset, stays reachable: its MAP must be
    the exact chain's Viterbi path over the BFS states (whose successors come from Task.apply,
    see test_adl), on the same integer weights."""
    from fss_sat.temporal import ActionTables
    from fss_sat.temporal.chain import _ExactChain

    t, sp, model = adl_task(name), adl_space(name), ADL_MODELS[mname]
    chain = _ExactChain(sp, model, "explanation")
    m = TemporalSampler(t, model=model, method="maxsat", window=5).fit(space=sp)
    n = 5
    for seed in range(3):
        rng = np.random.default_rng(seed)
        walk = random_walk(t, n + 1, fail_prob=0.3, random_state=rng)
        z = np.where(walk.states, 1.5, -1.5) + rng.normal(0, 2.0, walk.states.shape)
        Wi = m._int_weights(log_odds(1 / (1 + np.exp(-z[1:])), 0.5))
        keys = list(walk.actions) if known else [None] * (n + 1)
        Y = m._window.solve(Wi, keys[1:], walk.states[0]).states
        E = np.full((n + 1, len(sp)), -np.inf)
        E[0, sp.index_of(walk.states[0])] = 0.0  # the anchor
        E[1:] = chain.obs(Wi / m.scale)
        path, best = chain.viterbi(E, keys)
        idx = sp.indices_of(Y)
        assert (idx >= 0).all()
        tab, full = ActionTables(t), np.vstack([walk.states[:1], Y])
        score = sum(E[i + 1, idx[i]] for i in range(n)) + sum(
            transition_log_prob(model, tab, full[i - 1], full[i], keys[i], math.log(len(sp))) for i in range(1, n + 1))
        assert score == pytest.approx(best, abs=1e-6 * n)
        assert np.array_equal(Y, sp.bit_matrix()[path[1:]])


def test_read_actions_gives_the_canonical_copy_and_round_trips(tmp_path):
    """Names of actions with copies (rooms: `switch-on(hall)` has three) read as their first
    copy; a saved walk loads back with the same actions, and temporal estimates agree."""
    from fss_sat.evaluation.trajectories import load_trajectory, save_trajectory
    from fss_sat.io import read_actions

    t = adl_task("rooms")
    copies = [k for k, a in enumerate(t.actions) if str(a) == "switch-on(hall)"]
    assert len(copies) == 3
    path = tmp_path / "acts.txt"
    path.write_text("-\nSwitch-On( hall )\nswitch-off(kitchen)\n")
    assert read_actions(t, path) == [None, copies[0], t.canonical[t.actions.index(t.action_by_name("switch-off(kitchen)"))]]
    for seed in range(4):
        walk = random_walk(t, 12, fail_prob=0.2, random_state=seed)
        save_trajectory(t, walk, tmp_path / "w.csv", actions_path=tmp_path / "w.txt")
        back = load_trajectory(t, tmp_path / "w.csv", actions_path=tmp_path / "w.txt")
        assert back.actions == walk.actions
        assert np.array_equal(back.failed, walk.failed) and np.array_equal(back.states, walk.states)
        for k, prev, nxt, failed in zip(walk.actions[1:], walk.states[:-1], walk.states[1:], walk.failed[1:]):
            a = t.applicable_copy(prev, str(t.actions[k]))  # the oracle: Task.apply on the applicable copy
            assert a is not None and np.array_equal(nxt, prev if failed else t.apply(prev, a))
    used = {str(t.actions[k]) for s in range(4) for k in random_walk(t, 12, random_state=s).actions[1:] if k is not None}
    assert any(len(t.actions_by_name(n)) > 1 for n in used)  # the walks do use actions with copies
    P = 1 / (1 + np.exp(-np.where(walk.states, 1.0, -1.0)))
    s = TemporalSampler(t, model=TransitionModel(p_reset=0.0)).fit(space=adl_space("rooms"))
    names = read_actions(t, tmp_path / "w.txt")
    assert np.array_equal(s.predict_sequence(P, names), s.predict_sequence(P, walk.action_names(t)))
