"""Issue 12, Python API: every sampler fits itself on first use, validates its input once at the
boundary with `InputError`, takes `missing="prior"` in `__call__`, and has `sample`."""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from conftest import task

from fss_sat.errors import InputError
from fss_sat.samplers import CompiledSampler, ExactSampler, GreedyCoocSampler, MaxSatSampler, ThresholdSampler

SAMPLERS = {
    "threshold": lambda t, **k: ThresholdSampler(t, **k),
    "greedy": lambda t, **k: GreedyCoocSampler(t, **k),
    "maxsat-rc2": lambda t, **k: MaxSatSampler(t, backend="rc2", **k),
    "maxsat-cpsat": lambda t, **k: MaxSatSampler(t, backend="cpsat", **k),
    "exact": lambda t, **k: ExactSampler(t, **k),
    "compiled": lambda t, **k: CompiledSampler(t, **k),
}
CLASSES = (ThresholdSampler, GreedyCoocSampler, MaxSatSampler, ExactSampler, CompiledSampler)


def _t():
    return task("tables", "p01")


def _P(n: int = 3, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).random((n, _t().n_features))


# ------------------------------------------------------------------ (h) fit on first use


@pytest.mark.parametrize("method", ["predict", "predict_proba", "sample", "__call__"])
@pytest.mark.parametrize("name", list(SAMPLERS))
def test_every_sampler_fits_itself_on_first_use(name, method):
    t = _t()
    s = SAMPLERS[name](t)
    P = _P()
    if method == "__call__":
        out = s(dict(zip(t.features, P[0].tolist())))
        assert list(out) == list(t.features)
    else:
        out = getattr(s, method)(P)
        assert out.shape == ((3, 1, t.n_features) if method == "sample" else (3, t.n_features))
    assert hasattr(s, "fitted_")


def test_exact_predict_before_fit_equals_after_fit():
    t, P = _t(), _P(5)
    assert np.array_equal(ExactSampler(t).predict(P), ExactSampler(t).fit().predict(P))


# ------------------------------------------------------------------ (i) input validation


def _bad_inputs(F: int):
    return [
        (lambda s: s([0.5] * F), "must be a dict"),
        (lambda s: s(np.full(F, 0.5)), "must be a dict"),
        (lambda s: s(None), "must be a dict"),
        (lambda s: s.predict({"robot-gripper-empty()": 0.5}), r"got dict \(call the sampler on a dict"),
        (lambda s: s.predict(None), "must be an array"),
        (lambda s: s.predict("0.5"), "must be an array"),
        (lambda s: s.predict(np.full((1, F), "0.5")), "must be numbers"),
        (lambda s: s.predict([[0.5] * F, [0.5] * (F - 1)]), "rows have different lengths"),
        (lambda s: s.predict([[0.5] * (F - 1) + [None]]), "must be numbers"),
        (lambda s: s.predict(np.full((2, F - 1), 0.5)), rf"shape \(2, {F - 1}\), expected \(N, {F}\)"),
        (lambda s: s.predict(np.full((1, 1, F), 0.5)), rf"shape \(1, 1, {F}\)"),
        (lambda s: s.predict(np.full((1, F), np.nan)), "row 0, feature .*: NaN"),
        (lambda s: s.predict(np.full((1, F), np.inf)), "inf outside"),
        (lambda s: s.predict(np.full((1, F), 1.5)), r"1.5 outside \[0, 1\]"),
        (lambda s: s.predict(np.full((1, F), -0.5)), r"-0.5 outside \[0, 1\]"),
        (lambda s: s.sample(np.full((1, F), 0.5), n=-1), "n must be a positive integer, got -1"),
        (lambda s: s.sample(np.full((1, F), 0.5), n=0), "n must be a positive integer, got 0"),
        (lambda s: s.sample(np.full((1, F), 0.5), n=1.5), "n must be a positive integer, got 1.5"),
        (lambda s: s.sample(np.full((1, F), 0.5), n="2"), "n must be a positive integer, got '2'"),
        (lambda s: s.sample(np.full((1, F), 0.5), n=True), "n must be a positive integer, got True"),
        (lambda s: s.sample(np.full((1, F), 0.5), random_state="seed"), "random_state must be"),
        (lambda s: s.sample(np.full((1, F), 0.5), random_state=-1), "random_state must be"),
    ]


@pytest.mark.parametrize("name", list(SAMPLERS))
def test_bad_inputs_raise_input_error(name):
    t = _t()
    s = SAMPLERS[name](t)
    for call, match in _bad_inputs(t.n_features):
        with pytest.raises(InputError, match=match):
            call(s)


@pytest.mark.parametrize(
    "name,params,match",
    [
        ("maxsat-cpsat", {"timeout": "1"}, "MaxSatSampler: timeout must be None or a positive, finite number of seconds, got '1'"),
        ("maxsat-rc2", {"timeout": -1.0}, "timeout must be None or a positive"),
        ("maxsat-cpsat", {"timeout": float("inf")}, "timeout must be None or a positive, finite"),
        ("maxsat-cpsat", {"scale": float("inf")}, "scale must be a finite number of at least 1, got inf"),
        ("maxsat-cpsat", {"scale": 1e17}, "scale 1e\\+17 overflows int64 weights for 13 features"),
        ("maxsat-cpsat", {"scale": "1e6"}, "scale must be a finite number"),
        ("maxsat-cpsat", {"scale": 0.5}, "scale must be a finite number of at least 1, got 0.5"),
        ("maxsat-cpsat", {"marginal_samples": 0}, "marginal_samples must be a positive integer"),
        ("compiled", {"timeout": "1"}, "CompiledSampler: timeout must be"),
        ("exact", {"max_states": -5}, "ExactSampler: max_states must be a positive integer, got -5"),
        ("greedy", {"max_states": 2.5}, "max_states must be a positive integer"),
        ("threshold", {"threshold": "0.5"}, "threshold '0.5' is not a number"),
        ("exact", {"threshold": float("nan")}, "must lie strictly between 0 and 1"),
    ],
)
def test_bad_constructor_params_raise_input_error_at_first_use(name, params, match):
    t = _t()
    s = SAMPLERS[name](t, **params)  # the constructor only stores them
    with pytest.raises(InputError, match=match):
        s.predict(_P(1))
    if name != "threshold":
        with pytest.raises(InputError, match=match):
            SAMPLERS[name](t, **params).fit()


def test_valid_numeric_inputs_still_accepted():
    t = _t()
    s = ThresholdSampler(t)
    F = t.n_features
    assert s.predict(np.zeros(F, dtype=np.int64)).shape == (1, F)  # integers, one frame as 1-D
    assert s.predict(np.full((2, F), 0.5, dtype=np.float32)).shape == (2, F)
    assert s.predict(np.array([[0.5] * F], dtype=object)).shape == (1, F)
    assert s.sample(np.full((1, F), 0.5), n=np.int64(2), random_state=np.random.default_rng(1)).shape == (1, 2, F)
    assert s({f: np.float32(0.7) for f in t.features})[t.features[0]] is True


# ------------------------------------------------------------------ (j) partial dicts


@pytest.mark.parametrize("name", list(SAMPLERS))
def test_missing_prior_fills_unqueried_atoms_with_half(name):
    t = _t()
    s = SAMPLERS[name](t)
    partial = {t.features[0]: 0.95, t.features[5]: 0.9}
    full = {f: partial.get(f, 0.5) for f in t.features}
    assert s(partial, missing="prior") == s(full)


def test_partial_dict_error_names_atoms_and_not_the_cli_flag():
    t = _t()
    s = MaxSatSampler(t)
    with pytest.raises(InputError) as info:
        s({t.features[0]: 0.9})
    msg = str(info.value)
    assert "--missing" not in msg and "missing='prior'" in msg
    assert f"missing feature {t.features[1]}, {t.features[2]}, {t.features[3]} and 9 more" in msg
    with pytest.raises(InputError, match="missing must be 'error' or 'prior', got 'zero'"):
        s({t.features[0]: 0.9}, missing="zero")


def test_dict_values_must_be_numbers():
    t = _t()
    s = ThresholdSampler(t)
    full = {f: 0.5 for f in t.features}
    for bad, match in (("0.5", "value '0.5' is not a number"), (True, "value True is a boolean"), ([0.5], "is not a number")):
        with pytest.raises(InputError, match=match):
            s({**full, t.features[3]: bad})


# ------------------------------------------------------------------ (k) sample on greedy and threshold


def test_greedy_sample_is_bernoulli_then_cancelling():
    t = _t()
    g = GreedyCoocSampler(t).fit()
    P = _P(4, seed=2)
    S = g.sample(P, n=50, random_state=0)
    assert S.shape == (4, 50, t.n_features) and S.dtype == bool
    assert np.array_equal(S, g.sample(P, n=50, random_state=0))  # seeded
    forb = g.forbidden_
    for x in S.reshape(-1, t.n_features):  # survivors never include a never-co-occurring pair
        idx = np.flatnonzero(x)
        assert not forb[np.ix_(idx, idx)].any()
    # p in {0, 1}: the draw is the thresholded state, so a sample is the greedy prediction
    D = (P > 0.5).astype(float)
    assert np.array_equal(g.sample(D, n=3, random_state=1), np.repeat(g.predict(D)[:, None, :], 3, axis=1))
    # a feature drawn true with probability p survives at most that often
    freq = g.sample(P[:1], n=4000, random_state=5).mean(axis=1)[0]
    assert np.all(freq <= P[0] + 0.05)


def test_threshold_sample_is_independent_bernoulli():
    t = _t()
    P = _P(2, seed=4)
    S = ThresholdSampler(t).sample(P, n=4000, random_state=0)
    assert S.shape == (2, 4000, t.n_features) and S.dtype == bool
    assert np.allclose(S.mean(axis=1), P, atol=0.05)


# ------------------------------------------------------------------ (l) the README's interface


@pytest.mark.parametrize("cls", CLASSES)
def test_readme_interface_holds_for_every_sampler(cls):
    for method in ("fit", "predict", "predict_proba", "sample", "__call__"):
        assert callable(getattr(cls, method))
    assert list(inspect.signature(cls.sample).parameters)[1:] == ["P", "n", "random_state"]
    assert inspect.signature(cls.__call__).parameters["missing"].default == "error"
    assert cls.sample is not __import__("fss_sat.samplers.base", fromlist=["Sampler"]).Sampler.sample


@pytest.mark.torch
def test_neural_sample_and_pipeline_missing_prior():
    pytest.importorskip("torch")
    from conftest import space

    from fss_sat.samplers.neural import NeuralSampler, Pipeline

    t = _t()
    rng = np.random.default_rng(0)
    Y = space("tables", "p01").bit_matrix()[rng.integers(0, 54, 40)]
    P = 1 / (1 + np.exp(-(np.where(Y, 1.5, -1.5) + rng.normal(0, 1, Y.shape))))
    nn = NeuralSampler(t, epochs=3).fit(P, Y)
    S = nn.sample(P[:2], n=4, random_state=0)
    assert S.shape == (2, 4, t.n_features) and S.dtype == bool
    with pytest.raises(InputError, match="n must be a positive integer"):
        nn.sample(P[:2], n=-1)
    pipe = Pipeline(NeuralSampler(t, epochs=3), ExactSampler(t)).fit(P, Y)
    partial = {t.features[0]: 0.9}
    assert pipe(partial, missing="prior") == pipe({f: partial.get(f, 0.5) for f in t.features})
    with pytest.raises(InputError, match="missing feature"):
        pipe(partial)


def test_temporal_call_takes_missing_prior():
    from fss_sat.temporal import TemporalSampler

    t = _t()
    partial = {t.features[0]: 0.9, t.features[5]: 0.8}
    full = {f: partial.get(f, 0.5) for f in t.features}
    assert TemporalSampler(t).fit()(partial, missing="prior") == TemporalSampler(t).fit()(full)
    with pytest.raises(InputError, match="missing feature"):
        TemporalSampler(t).fit()(partial)
