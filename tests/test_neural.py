"""The neural baseline gamma and its compositions: training, constraints, exact constrained likelihood."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import torch
from conftest import space, task
from sklearn.metrics import average_precision_score

from fss_sat import InputError
from fss_sat.evaluation.trajectories import random_walk
from fss_sat.samplers import GreedyCoocSampler, MaxSatSampler, NotFittedError
from fss_sat.samplers.neural import ConstrainedLogLikelihood, NeuralSampler, Pipeline

pytestmark = pytest.mark.torch

BIAS_SEED = 99


def biased_frames(t, seed: int, n: int):
    """Walk ground truth seen through a systematically miscalibrated estimator (learnable bias)."""
    rng = np.random.default_rng(seed)
    Y = random_walk(t, n, random_state=rng).states
    bias = np.random.default_rng(BIAS_SEED).normal(0, 1.5, t.n_features)
    z = np.where(Y, 1.0, -1.0) + bias + rng.normal(0, 1.0, Y.shape)
    return 1 / (1 + np.exp(-z)), Y


@pytest.fixture(scope="module")
def trained():
    t = task("tables", "p02")
    P, Y = biased_frames(t, 0, 800)
    nn = NeuralSampler(t, epochs=120, seed=0).fit(P, Y)
    return t, nn, P, Y


def test_gamma_beats_raw_estimator_on_held_out_frames(trained):
    t, nn, _, _ = trained
    Pt, Yt = biased_frames(t, 1, 300)
    raw = average_precision_score(Yt.ravel(), Pt.ravel())
    learned = average_precision_score(Yt.ravel(), nn.predict_proba(Pt).ravel())
    assert learned > raw + 0.05, (raw, learned)


def test_nn_plus_maxsat_is_always_valid(trained):
    t, nn, P, Y = trained
    Pt, _ = biased_frames(t, 2, 200)
    pipe = Pipeline(nn, MaxSatSampler(t))
    pipe.second.fit()
    assert space("tables", "p02").contains_many(pipe.predict(Pt)).all()
    greedy = Pipeline(NeuralSampler(t, epochs=5), GreedyCoocSampler(t)).fit(P, Y)
    assert greedy.second.n_reference_states_ == len(Y)  # co-occurrence from ground truth
    state = pipe({f: float(p) for f, p in zip(t.features, Pt[0])})
    assert space("tables", "p02").contains(np.array([state[f] for f in t.features]))


def test_training_is_seeded_and_save_load_roundtrips(trained, tmp_path):
    t, nn, P, Y = trained
    again = NeuralSampler(t, epochs=120, seed=0).fit(P, Y)
    assert np.array_equal(nn.predict_proba(P[:20]), again.predict_proba(P[:20]))
    path = tmp_path / "gamma.pt"
    nn.save(path)
    loaded = NeuralSampler.load(t, path)
    assert np.allclose(loaded.predict_proba(P[:20]), nn.predict_proba(P[:20]), atol=1e-6)
    assert loaded.config == nn.config
    with pytest.raises(InputError, match="trained on other features"):
        NeuralSampler.load(task("tables", "p01"), path)


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", [("tables", "p01"), ("gripper", "p01"), ("blocksworld", "p03")])
def test_constrained_log_likelihood_equals_brute_force(domain, problem):
    t = task(domain, problem)
    M = space(domain, problem).bit_matrix()
    rng = np.random.default_rng(0)
    logits = torch.tensor(rng.normal(0, 2, (4, t.n_features)), dtype=torch.float64)
    y = torch.tensor(M[rng.integers(0, len(M), 4)], dtype=torch.float64)
    cll = ConstrainedLogLikelihood(M)
    cll.M = cll.M.double()
    got = cll(logits, y).numpy()
    for b in range(4):
        z = logits[b].numpy()
        scores = [float(z @ row) for row in M.astype(float)]  # every valid state, one by one
        logZ = np.logaddexp.reduce(scores)
        assert got[b] == pytest.approx(float(z @ y[b].numpy()) - logZ, abs=1e-9)
    # on the tiniest task, brute force over all 2^F assignments filtered by BFS membership
    if t.n_features <= 13:
        allrows = np.array(list(itertools.product([0, 1], repeat=t.n_features)), dtype=bool)
        valid = allrows[space(domain, problem).contains_many(allrows)]
        z = logits[0].numpy()
        assert float(cll.log_partition(logits[:1])[0]) == pytest.approx(np.logaddexp.reduce(valid.astype(float) @ z), abs=1e-9)


def test_gradients_flow_through_constrained_loss():
    t = task("tables", "p01")
    M = space("tables", "p01").bit_matrix()
    cll = ConstrainedLogLikelihood(M)
    logits = torch.zeros((2, t.n_features), requires_grad=True)
    y = torch.tensor(M[:2], dtype=torch.float32)
    loss = -cll(logits, y).sum()
    loss.backward()
    assert logits.grad is not None and torch.isfinite(logits.grad).all() and logits.grad.abs().sum() > 0
    # d logZ / d logits = constrained marginals: at zero logits, uniform over valid states
    x = torch.zeros((1, t.n_features), requires_grad=True)
    g, = torch.autograd.grad(cll.log_partition(x).sum(), x)
    assert np.allclose(g.numpy()[0], M.mean(axis=0), atol=1e-6)


def test_constraint_trained_gamma_and_pipeline_validity():
    t = task("tables", "p01")
    P, Y = biased_frames(t, 3, 400)
    nn = NeuralSampler(t, loss="constrained", epochs=40, seed=1).fit(P, Y)
    Pt, Yt = biased_frames(t, 4, 100)
    pipe = Pipeline(nn, MaxSatSampler(t))
    pipe.second.fit()
    assert space("tables", "p01").contains_many(pipe.predict(Pt)).all()
    assert average_precision_score(Yt.ravel(), nn.predict_proba(Pt).ravel()) > average_precision_score(Yt.ravel(), Pt.ravel())


def test_neural_errors():
    t = task("tables", "p01")
    with pytest.raises(NotFittedError, match="NeuralSampler is not fitted"):
        NeuralSampler(t).predict(np.full((1, t.n_features), 0.5))
    with pytest.raises(InputError, match="needs P_train"):
        NeuralSampler(t).fit()
    with pytest.raises(InputError, match="unknown loss 'hinge'"):
        NeuralSampler(t, loss="hinge").fit(np.full((10, t.n_features), 0.5), np.zeros((10, t.n_features), bool))
    with pytest.raises(InputError, match="unexpected keyword"):
        NeuralSampler(t, widht=3)
