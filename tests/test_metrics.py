"""Metrics on hand-computed cases, and the validity judges against BFS."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import space, task

from fss_sat.errors import InputError
from fss_sat.evaluation import metrics as M
from fss_sat.samplers import ExactSampler, ThresholdSampler, log_likelihood

Y2 = np.array([[1, 0], [0, 1]], dtype=bool)
S2 = np.array([[0.9, 0.8], [0.3, 0.6]])


def test_micro_pr_auc_by_hand():
    # pooled, descending: 0.9 (pos), 0.8 (neg), 0.6 (pos), 0.3 (neg)
    # AP = 0.5 * 1 + 0 * 1/2 + 0.5 * 2/3 = 5/6
    assert M.micro_pr_auc(Y2, S2) == pytest.approx(5 / 6)


def test_micro_roc_auc_by_hand():
    # positive-negative pairs ranked correctly: (0.9>0.8), (0.9>0.3), (0.6>0.3); wrong: (0.6<0.8)
    assert M.micro_roc_auc(Y2, S2) == pytest.approx(3 / 4)


def test_keep_mask_excludes_columns():
    keep = np.array([True, False])
    assert M.micro_pr_auc(Y2, S2, keep) == pytest.approx(1.0)
    assert M.micro_roc_auc(Y2, S2, keep) == pytest.approx(1.0)


def test_auc_without_both_classes_is_nan():
    Y = np.zeros((2, 2), dtype=bool)
    assert math.isnan(M.micro_pr_auc(Y, S2))
    assert math.isnan(M.micro_roc_auc(Y, S2))
    assert math.isnan(M.micro_roc_auc(np.ones((2, 2), dtype=bool), S2))


def test_exact_match_and_hamming_by_hand():
    Y = np.array([[1, 0, 1], [0, 0, 1]], dtype=bool)
    X = np.array([[1, 0, 1], [0, 1, 1]], dtype=bool)
    assert M.exact_match(Y, X) == 0.5
    assert M.hamming_acc(Y, X) == pytest.approx(5 / 6)
    assert M.hamming_acc(Y, X, np.array([True, False, True])) == 1.0


def test_ll_gap_by_hand():
    P = np.array([[0.8, 0.4]])
    best = np.array([math.log(0.8) + math.log(0.6)])
    assert M.ll_gap(P, np.array([[1, 0]], dtype=bool), best) == pytest.approx(0.0)
    # flipping the first feature costs log(0.8) - log(0.2) = log 4
    assert M.ll_gap(P, np.array([[0, 0]], dtype=bool), best) == pytest.approx(math.log(4))
    with pytest.raises(InputError, match="optimum has shape"):
        M.ll_gap(P, np.array([[1, 0]], dtype=bool), np.zeros(3))


@pytest.mark.oracle
def test_optimal_log_likelihood_is_the_best_reachable_state():
    t, sp = task("tables", "p01"), space("tables", "p01")
    P = np.random.default_rng(0).random((6, t.n_features))
    opt, source = M.optimal_log_likelihood(t, P, space=sp)
    assert source == "exact"
    brute = np.array([log_likelihood(P[i][None, :].repeat(len(sp), 0), sp.bit_matrix()).max() for i in range(6)])
    assert np.allclose(opt, brute)
    opt2, source2 = M.optimal_log_likelihood(t, P, max_states=10)  # too large: MaxSAT
    assert source2 == "maxsat"
    assert np.allclose(opt2, brute, atol=1e-6 * t.n_features)


def test_validity_with_space_callable_and_judge():
    t, sp = task("tables", "p01"), space("tables", "p01")
    good = sp.bit_matrix()[:3]
    bad = np.ones((1, t.n_features), dtype=bool)
    X = np.vstack([good, bad])
    assert M.validity(X, sp) == 0.75
    assert M.validity(X, sp.contains_many) == 0.75
    assert M.validity(X, M.reachable_judge(sp)) == 0.75
    assert M.validity(X, M.constraint_judge(t)) == 0.75
    with pytest.raises(InputError, match="non-empty"):
        M.validity(np.zeros((0, t.n_features), dtype=bool), sp)


def test_validity_auc_averages_19_thresholds():
    assert M.THRESHOLDS[0] == 0.05 and M.THRESHOLDS[-1] == 0.95 and len(M.THRESHOLDS) == 19
    t, sp = task("tables", "p01"), space("tables", "p01")
    good, bad = sp.bit_matrix()[:1], np.ones((1, t.n_features), dtype=bool)
    # valid exactly for t < 0.5: 0.05 .. 0.45 is 9 of 19 thresholds
    curve = M.validity_curve(lambda th, P: good if th < 0.5 else bad, np.zeros((1, t.n_features)), sp)
    assert curve.tolist() == [1.0] * 9 + [0.0] * 10
    assert M.validity_auc(lambda th, P: good if th < 0.5 else bad, np.zeros((1, t.n_features)), sp) == pytest.approx(9 / 19)


def test_validity_auc_reruns_a_sampler_and_restores_its_threshold():
    t, sp = task("tables", "p01"), space("tables", "p01")
    s = ThresholdSampler(t, threshold=0.5)
    P = np.full((1, t.n_features), 0.01)
    for i in (0, 4, 8, 12):  # the initial state's atoms at p = 0.6
        P[0, t.index[t.features[i]]] = 0.6
    assert sp.contains(P[0] >= 0.5)
    # valid while 0.01 < t <= 0.6: thresholds 0.05 .. 0.60 are 12 of 19
    assert M.validity_auc(s, P, sp) == pytest.approx(12 / 19)
    assert s.threshold == 0.5
    assert M.validity_auc(ExactSampler(t).fit(space=sp), P, sp) == 1.0


def test_dead_atoms_with_and_without_enumeration():
    t, sp = task("blocksworld", "p03"), space("blocksworld", "p03")
    dead = M.dead_atoms(t, sp)
    assert [t.features[i] for i in np.flatnonzero(dead)] == ["on(a,a)", "on(b,b)", "on(c,c)"]
    assert np.array_equal(M.dead_atoms(t), dead)
    assert not M.dead_atoms(task("tables", "p02"), space("tables", "p02")).any()


@pytest.mark.parametrize("domain,problem", [("blocksworld", "p04"), ("tables", "p02"), ("realrobot", "p02")])
def test_constraint_judge_agrees_with_bfs(domain, problem):
    t, sp = task(domain, problem), space(domain, problem)
    judge = M.constraint_judge(t)
    assert judge.kind == "constraints"
    assert judge(sp.bit_matrix()).all()
    rng = np.random.default_rng(1)
    R = rng.random((3000, t.n_features)) < rng.random((3000, 1)) * 0.4
    R = np.vstack([R, sp.bit_matrix() ^ (rng.random(sp.bit_matrix().shape) < 0.05)])
    assert np.array_equal(judge(R), sp.contains_many(R))


def test_validity_judge_falls_back_to_constraints():
    t = task("blocksworld", "p05")
    assert M.validity_judge(t, max_states=10).kind == "constraints"
    assert M.validity_judge(t).kind == "reachable"


def test_latency_by_hand():
    lat = M.Latency.from_ms(np.array([1.0, 2.0, 3.0, 4.0, 100.0]))
    assert lat.ms_median == 3.0
    assert lat.ms_p95 == pytest.approx(4.0 + 0.8 * 96.0)  # linear interpolation
    assert lat.frames_per_s == pytest.approx(5 / 0.110)
    with pytest.raises(InputError, match="no frame timings"):
        M.Latency.from_ms(np.array([]))


def test_timed_predict_matches_predict():
    t = task("tables", "p01")
    P = np.random.default_rng(2).random((5, t.n_features))
    s = ThresholdSampler(t)
    X, ms = M.timed_predict(s, P)
    assert np.array_equal(X, s.predict(P)) and ms.shape == (5,) and (ms >= 0).all()


def test_shape_errors():
    with pytest.raises(InputError, match="same 2-D shape"):
        M.micro_pr_auc(Y2, S2[:1])
    with pytest.raises(InputError, match="keep mask"):
        M.micro_pr_auc(Y2, S2, np.array([True]))
    with pytest.raises(InputError, match="same 2-D shape"):
        M.exact_match(Y2, Y2[:, :1])
