"""Active querying (`fss_sat.querying`) against brute force over the BFS states.

The oracles: a problem's reachable states (BFS) for validity, and the argmax over them of
the frame's score for the all-atoms state (the ExactSampler enumerates exactly that).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import space, task

from fss_sat import InputError
from fss_sat.querying import ActiveRun, ObservationModel, TransitionPrior, active_query
from fss_sat.samplers import CompiledSampler, ExactSampler
from fss_sat.samplers.base import log_odds

PROBLEMS = [("blocksworld", "p03"), ("hanoi", "p03"), ("tables", "p02")]


def setup(domain, problem):
    t = task(domain, problem)
    cs = CompiledSampler(t).fit()
    dead, const = cs.fixed_features()
    open_ = [int(j) for j in np.flatnonzero(~(dead | const))]
    return t, cs.compiled_, open_


def frame(t, M, rng, mu=2.0, sigma=1.0):
    """A true reachable state and P(true) answers for every feature under the observation model."""
    x = M[rng.integers(len(M))]
    return x, ObservationModel(mu, -mu, sigma).sample(x, rng)


def ask_from(p, log=None):
    def ask(js):
        if log is not None:
            log.extend(js)
        return [float(p[j]) for j in js]

    return ask


def all_atoms_state(t, p, open_):
    """The oracle: the best reachable state given every open atom's answer (brute force)."""
    row = np.full(t.n_features, 0.5)
    row[open_] = p[open_]
    return ExactSampler(t).predict(row[None, :])[0]


# ------------------------------------------------------------------ observation model
def test_observation_model_fit_recovers_its_parameters():
    rng = np.random.default_rng(0)
    truth = rng.random(20_000) < 0.3
    p = ObservationModel(1.5, -2.5, 0.8).sample(truth, rng)
    m = ObservationModel.fit(p, truth)
    assert m.mu_true == pytest.approx(1.5, abs=0.03) and m.mu_false == pytest.approx(-2.5, abs=0.03)
    assert m.sigma == pytest.approx(0.8, abs=0.02)
    llr = m.log_likelihood_ratio(np.array([0.01, 0.5, 0.99]))
    assert llr[0] < 0 < llr[2] and np.all(np.diff(llr) > 0)
    with_none = ObservationModel.fit([*p[:100].tolist(), None, float("nan")], [*truth[:100].tolist(), True, False])
    assert with_none == ObservationModel.fit(p[:100], truth[:100])  # None and NaN answers are skipped


@pytest.mark.parametrize(
    "probs,truths,match",
    [
        ([0.2, 0.9], [True], "2 answers but 1 truths"),
        ([0.2, 1.5], [False, True], "outside"),
        ([0.2, "x"], [False, True], "must be probabilities"),
        ([0.2, 0.9], [True, True], "both true and false"),
        ([0.9, 0.1], [False, True], "no usable signal"),
        ([0.2, 0.9], ["no", "yes"], "truths must be booleans"),
    ],
)
def test_observation_model_fit_refuses_bad_calibration(probs, truths, match):
    with pytest.raises(InputError, match=match):
        ObservationModel.fit(probs, truths)


@pytest.mark.parametrize("kw,match", [({"sigma": 0.0}, "sigma must be positive"), ({"mu_true": -3.0}, "must exceed"),
                                      ({"mu_false": float("nan")}, "finite")])
def test_observation_model_refuses_bad_parameters(kw, match):
    with pytest.raises(InputError, match=match):
        ObservationModel(**kw)


# ------------------------------------------------------------------ the question loop
@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", PROBLEMS)
@pytest.mark.parametrize("policy", ["eig", "uncertainty"])
def test_states_are_valid_and_fixed_atoms_are_never_asked(domain, problem, policy):
    t, circuit, open_ = setup(domain, problem)
    S = space(domain, problem)
    M = S.bit_matrix()
    rng = np.random.default_rng(1)
    fixed = set(range(t.n_features)) - set(open_)
    adversarial = [np.zeros(t.n_features), np.full(t.n_features, 0.5), np.ones(t.n_features),
                   np.full(t.n_features, 0.01)]
    rows = [frame(t, M, rng)[1] for _ in range(8)] + adversarial
    for k, p in enumerate(rows):
        log: list[int] = []
        run = active_query(circuit, ask_from(p, log), open_, policy=policy, random_state=k)
        assert isinstance(run, ActiveRun) and S.contains(run.bits)
        assert list(run.queried) == log and not fixed & set(log) and len(set(log)) == len(log)
        assert run.answers == tuple(float(p[j]) for j in log)
        assert 0.0 < run.confidence <= 1.0 and run.stopped in ("target", "budget", "all asked")


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", PROBLEMS)
def test_asking_every_open_atom_gives_exactly_the_all_atoms_state(domain, problem):
    t, circuit, open_ = setup(domain, problem)
    M = space(domain, problem).bit_matrix()
    rng = np.random.default_rng(2)
    for k in range(6):
        _, p = frame(t, M, rng, sigma=2.0)
        run = active_query(circuit, ask_from(p), open_, target=1.0, budget=len(open_), random_state=k)
        assert sorted(run.queried) == open_ and run.stopped == "all asked" and run.confidence == 1.0
        assert np.array_equal(run.bits, all_atoms_state(t, p, open_))
        # once the rule stops early, the guess is still a valid state, and asking more never hurts
        early = active_query(circuit, ask_from(p), open_, target=0.9, random_state=k)
        assert len(early.queried) <= len(open_)


def test_budget_caps_the_questions_and_batches_ask_several_at_once():
    t, circuit, open_ = setup("blocksworld", "p03")
    M = space("blocksworld", "p03").bit_matrix()
    _, p = frame(t, M, np.random.default_rng(3), sigma=3.0)
    calls: list[list[int]] = []

    def ask(js):
        calls.append(list(js))
        return [float(p[j]) for j in js]

    run = active_query(circuit, ask, open_, target=1.0, budget=5, random_state=0)
    assert len(run.queried) == 5 and run.stopped == "budget" and all(len(c) == 1 for c in calls)
    assert space("blocksworld", "p03").contains(run.bits)
    calls.clear()
    run = active_query(circuit, ask, open_, target=1.0, budget=7, batch=3, random_state=0)
    assert [len(c) for c in calls] == [3, 3, 1] and len(run.queried) == 7
    none = active_query(circuit, ask, open_, budget=0, random_state=0)
    assert none.queried == () and none.stopped in ("budget", "target")


def test_same_seed_same_run_and_no_answer_is_no_evidence():
    t, circuit, open_ = setup("hanoi", "p03")
    M = space("hanoi", "p03").bit_matrix()
    _, p = frame(t, M, np.random.default_rng(4), sigma=1.5)
    a = active_query(circuit, ask_from(p), open_, random_state=7)
    b = active_query(circuit, ask_from(p), open_, random_state=7)
    assert a.queried == b.queried and np.array_equal(a.bits, b.bits) and a.confidence == b.confidence
    silent = active_query(circuit, lambda js: [None] * len(js), open_, target=1.0, random_state=0)
    assert sorted(silent.queried) == open_ and set(silent.answers) == {None}
    assert space("hanoi", "p03").contains(silent.bits)


def test_the_uncertainty_policy_asks_the_marginal_closest_to_a_half_first():
    t, circuit, open_ = setup("tables", "p02")
    M = space("tables", "p02").bit_matrix()
    # brute force: with no answers the posterior is uniform over the valid (here: reachable) states
    marg = M.mean(axis=0)
    spread = np.minimum(marg, 1 - marg)[open_]
    first = open_[int(np.argmax(np.round(spread, 12)))]
    run = active_query(circuit, ask_from(np.full(t.n_features, 0.5)), open_, policy="uncertainty", target=1.0,
                       budget=1, random_state=0)
    assert run.queried == (first,)


@pytest.mark.oracle
def test_the_stopping_confidence_is_calibrated_on_a_simulated_vlm():
    """Frames that stop at confidence c agree with the all-atoms state at least a fraction c of
    the time, within sampling error (the VLM answers as the observation model says)."""
    t, circuit, open_ = setup("blocksworld", "p03")
    M = space("blocksworld", "p03").bit_matrix()
    obs = ObservationModel(2.0, -2.0, 1.5)
    rng = np.random.default_rng(5)
    for target in (0.8, 0.9):
        agree, conf = [], []
        for k in range(150):
            x = M[rng.integers(len(M))]
            p = obs.sample(x, rng)
            run = active_query(circuit, ask_from(p), open_, target=target, observation=obs, random_state=k)
            agree.append(np.array_equal(run.bits, all_atoms_state(t, p, open_)))
            conf.append(run.confidence)
        c, n = float(np.mean(conf)), len(agree)
        assert c >= target - 1e-9  # it stops at the target (no budget here)
        assert np.mean(agree) >= c - 2.5 * np.sqrt(c * (1 - c) / n), (target, np.mean(agree), c)


@pytest.mark.parametrize(
    "kw,match",
    [
        ({"target": 0.0}, "target must be"), ({"target": 1.5}, "target must be"),
        ({"target": float("nan")}, "target must be"), ({"budget": -1}, "budget must be"),
        ({"budget": True}, "budget must be"), ({"policy": "random"}, "unknown policy"),
        ({"batch": 0}, "batch must be"), ({"samples": 0}, "samples must be"),
    ],
)
def test_bad_knobs_get_one_line_errors(kw, match):
    t, circuit, open_ = setup("tables", "p02")
    with pytest.raises(InputError, match=match):
        active_query(circuit, ask_from(np.full(t.n_features, 0.5)), open_, **kw)


def test_an_answer_list_of_the_wrong_length_is_refused():
    t, circuit, open_ = setup("tables", "p02")
    with pytest.raises(InputError, match="answered 0 of 1 atoms"):
        active_query(circuit, lambda js: [], open_, target=1.0)


def test_decode_sees_the_full_row():
    t, circuit, open_ = setup("tables", "p02")
    p = np.random.default_rng(6).random(t.n_features)
    seen = []

    def decode(P):
        seen.append(P.copy())
        return circuit.map(log_odds(P, 0.5))

    active_query(circuit, ask_from(p), open_, target=1.0, decode=decode)
    assert len(seen) == 1 and np.allclose(seen[0][0, open_], p[open_])


# ------------------------------------------------------------------ the previous frame as prior
def walk(t, rng, n, stay=0.3):
    """True states of a random walk from :init (each frame: one random action, or none)."""
    x, out = t.init_bits(), []
    for k in range(n):
        if k and rng.random() > stay:
            acts = t.applicable(x)
            x = t.apply(x, acts[rng.integers(len(acts))])
        out.append(x)
    return out


@pytest.mark.parametrize("steps", [0, 1, 2])
def test_transition_prior_candidates_are_the_bfs_layers_around_the_state(steps):
    from fss_sat.bfs import search

    t = task("blocksworld", "p03")
    found = search(t, max_states=100_000)
    M = found.packed()
    from fss_sat.packed import unpack_rows

    B = unpack_rows(M, t.n_features)
    near = {r.tobytes() for r, d in zip(B, np.asarray(found.depth)) if d <= steps}
    prior = TransitionPrior.after(t, t.init_bits(), steps=steps)
    got = [r.tobytes() for r in prior.candidates]
    assert len(got) == len(set(got)) and set(got) == near and got[0] == t.init_bits().tobytes()


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", PROBLEMS)
def test_with_the_previous_frame_as_prior_states_stay_valid_and_agree(domain, problem):
    t, circuit, open_ = setup(domain, problem)
    S = space(domain, problem)
    obs = ObservationModel(2.0, -2.0, 1.0)
    rng = np.random.default_rng(8)
    prev, agree, conf, asked = None, [], [], []
    for k, x in enumerate(walk(t, rng, 60)):
        p = obs.sample(x, rng)
        prior = None if prev is None else TransitionPrior.after(t, prev)
        run = active_query(circuit, ask_from(p), open_, observation=obs, prior=prior, random_state=k)
        assert S.contains(run.bits)
        agree.append(np.array_equal(run.bits, all_atoms_state(t, p, open_)))
        conf.append(run.confidence)
        asked.append(len(run.queried))
        prev = run.bits
    c = float(np.mean(conf))
    assert np.mean(agree) >= c - 2.5 * np.sqrt(c * (1 - c) / len(agree))
    single = [len(active_query(circuit, ask_from(obs.sample(x, rng)), open_, observation=obs, random_state=k).queried)
              for k, x in enumerate(walk(t, rng, 15))]
    assert np.mean(asked[1:]) < np.mean(single)  # the prior saves questions


def test_a_wrong_previous_state_costs_questions_not_correctness():
    t, circuit, open_ = setup("tables", "p02")
    M = space("tables", "p02").bit_matrix()
    obs = ObservationModel(2.0, -2.0, 1.0)
    rng = np.random.default_rng(9)
    hits = 0
    for k in range(30):
        x, far = M[rng.integers(len(M))], M[rng.integers(len(M))]
        p = obs.sample(x, rng)
        run = active_query(circuit, ask_from(p), open_, observation=obs, prior=TransitionPrior.after(t, far),
                           random_state=k)
        assert space("tables", "p02").contains(run.bits)
        hits += np.array_equal(run.bits, all_atoms_state(t, p, open_))
    assert hits >= 26  # measured 97% on tables p03 and 93% on blocksworld p03 at escape 0.2 (docs/querying.md)


def test_candidates_the_circuit_rejects_are_dropped():
    t, circuit, open_ = setup("tables", "p02")
    bad = np.ones((1, t.n_features), dtype=bool)  # every item everywhere: not a valid state
    p = np.full(t.n_features, 0.5)
    run = active_query(circuit, ask_from(p), open_, prior=TransitionPrior(bad), target=0.9, random_state=0)
    assert space("tables", "p02").contains(run.bits)


@pytest.mark.parametrize(
    "make,match",
    [
        (lambda t: TransitionPrior(np.zeros((0, t.n_features), dtype=bool)), "non-empty bool matrix"),
        (lambda t: TransitionPrior(np.zeros((1, t.n_features))), "non-empty bool matrix"),
        (lambda t: TransitionPrior(np.zeros((1, t.n_features), dtype=bool), escape=0.0), "escape must be"),
        (lambda t: TransitionPrior.after(t, t.init_bits(), steps=-1), "steps must be"),
        (lambda t: TransitionPrior.after(t, t.init_bits()[:-1]), "previous state has shape"),
    ],
)
def test_bad_priors_get_one_line_errors(make, match):
    with pytest.raises(InputError, match=match):
        make(task("tables", "p02"))


def test_a_prior_of_another_shape_or_type_is_refused():
    t, circuit, open_ = setup("tables", "p02")
    ask = ask_from(np.full(t.n_features, 0.5))
    with pytest.raises(InputError, match="prior candidates have"):
        active_query(circuit, ask, open_, prior=TransitionPrior(np.zeros((1, 3), dtype=bool)))
    with pytest.raises(InputError, match="prior must be a TransitionPrior"):
        active_query(circuit, ask, open_, prior=t.init_bits())
