"""Samplers are scikit-learn estimators (issue 25): parameters, clone, sklearn's own checks, threads.

scikit-learn's checks run here by name, from `sklearn.utils.estimator_checks`, where they
apply to an estimator whose input is a task's probability matrix rather than arbitrary numeric
X / y: `check_estimator_cloneable`, `check_estimator_repr`, `check_get_params_invariance`,
`check_set_params` (which also sets every parameter to -inf, inf and None: no validation in
`set_params`), `check_no_attributes_set_in_init`, `check_valid_tag_types` and
`check_estimator_tags_renamed` (samplers give `__sklearn_tags__`).

Checks that fit on `make_blobs` or random numeric data cannot feed a sampler valid input
(`check_n_features_in_after_fitting` and the classifier / regressor checks do not apply at
all). The logic of `check_dont_overwrite_parameters`, `check_estimators_overwrite_params`,
`check_fit_check_is_fitted` and `check_estimators_pickle` is repeated on a real task:
`test_fit_adds_only_fitted_attributes_and_mutates_no_parameter` and
`test_unfitted_and_fitted_samplers_pickle`. `check_parameters_default_constructible` and
`check_do_not_raise_errors_in_init_or_set_params` build the estimator from `get_params()` alone,
and the task is no hyperparameter (it is positional and left out of `get_params`, which
`ConstrainedEstimator.set_problem` relies on), so their logic is repeated too:
`test_defaults_are_stored_unchanged` and `test_init_and_set_params_never_validate`.
"""

from __future__ import annotations

import copy
import inspect
import pickle
from concurrent.futures import ThreadPoolExecutor
from typing import ClassVar

import joblib
import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError as SkNotFittedError
from sklearn.utils import estimator_checks as checks
from sklearn.utils.validation import check_is_fitted

try:  # scikit-learn 1.6 and later: estimator tags (`Sampler.__sklearn_tags__`)
    from sklearn.utils import get_tags
except ImportError:  # pragma: no cover - pyproject allows scikit-learn 1.4
    get_tags = None

from conftest import space, task

from fss_sat.errors import FssSatError, InputError
from fss_sat.evaluation.adversarial import family_frames
from fss_sat.samplers import (
    CompiledSampler,
    ExactSampler,
    GreedyCoocSampler,
    MaxSatSampler,
    ThresholdSampler,
    log_likelihood,
)

T = ("blocksworld", "p04")  # 29 features, 125 states, an acyclic relation (lazy cycle bans)

#: the five samplers, with non-default parameters so that a lost parameter shows; MaxSAT twice:
#: the portfolio answers small tasks from a circuit, `portfolio=False` drives CP-SAT itself
CASES = {
    "threshold": (ThresholdSampler, {"threshold": 0.4}),
    "greedy": (GreedyCoocSampler, {"threshold": 0.45, "max_states": 10_000}),
    "exact": (ExactSampler, {"threshold": 0.55, "chunk": 7}),
    "compiled": (CompiledSampler, {"threshold": 0.5, "max_states": 10_000, "timeout": 5.0}),
    "maxsat": (MaxSatSampler, {"threshold": 0.5, "timeout": 30.0, "scale": 2e6}),
    "maxsat-cpsat": (MaxSatSampler, {"portfolio": False, "timeout": 30.0, "cycles": "lazy"}),
}

SKLEARN_CHECKS = (
    "check_estimator_cloneable",
    "check_estimator_repr",
    "check_get_params_invariance",
    "check_set_params",
    "check_no_attributes_set_in_init",
    "check_valid_tag_types",
    "check_estimator_tags_renamed",
)


def _frames(families: tuple[str, ...] = ("noisy-2", "noisy-4", "uniform"), n: int = 32) -> np.ndarray:
    """Noisy views and uniform noise, shuffled: continuous probabilities, so every frame has one
    optimum (uniform frames make the unconstrained optimum cyclic: lazy cycle bans)."""
    t = task(*T)
    P = np.concatenate([family_frames(t, f, n, seed=5) for f in families])
    return P[np.random.default_rng(0).permutation(len(P))]


def _sklearn_check(check: str):
    fn = getattr(checks, check, None)
    if fn is None:  # pragma: no cover - an older scikit-learn
        pytest.skip(f"this scikit-learn has no {check}")
    return fn


def _make(name: str):
    cls, kw = CASES[name]
    return cls(task(*T), **kw)


@pytest.fixture(scope="module")
def fitted():
    """One fitted sampler per case, shared by the tests of this module."""
    return {name: _make(name).fit() for name in CASES}


@pytest.mark.parametrize("name", CASES)
def test_clone_is_unfitted_same_parameters_and_predicts_the_same(name, fitted):
    s = fitted[name]
    c = clone(s)
    assert type(c) is type(s) and c.task is s.task  # a Task is immutable: shared, not deep-copied
    assert not any(k.endswith("_") for k in vars(c))  # unfitted
    assert c.get_params() == s.get_params()
    P = _frames()
    assert np.array_equal(c.fit().predict(P), s.predict(P))
    assert np.array_equal(clone(s).predict_proba(P), s.predict_proba(P))  # fits itself on first use


@pytest.mark.parametrize("name", CASES)
def test_get_params_set_params_round_trip(name):
    cls, kw = CASES[name]
    s = _make(name)
    params = s.get_params(deep=False)
    assert set(params) == set(inspect.signature(cls.__init__).parameters) - {"self", "task"}
    assert all(params[k] is v for k, v in kw.items())  # stored unchanged under their own names
    other = cls(task(*T))
    assert other.set_params(**params) is other
    assert other.get_params() == params
    other.set_params(threshold=0.3)
    assert other.threshold == 0.3 and other.get_params()["threshold"] == 0.3
    with pytest.raises(InputError, match="invalid parameter 'task'") as err:
        other.set_params(task=task("blocksworld", "p03"))
    assert isinstance(err.value, ValueError)
    with pytest.raises(ValueError, match="invalid parameter 'nope'"):
        other.set_params(nope=1)


def test_nested_parameters_reach_a_sampler_passed_as_fallback():
    t = task(*T)
    s = CompiledSampler(t, fallback=MaxSatSampler(t, backend="rc2"))
    deep = s.get_params(deep=True)
    assert deep["fallback__backend"] == "rc2" and "fallback__backend" not in s.get_params(deep=False)
    s.set_params(fallback__timeout=3.0)
    assert s.fallback.timeout == 3.0
    c = clone(s)
    assert c.fallback is not s.fallback and c.fallback.get_params() == s.fallback.get_params()


@pytest.mark.parametrize("check", SKLEARN_CHECKS)
@pytest.mark.parametrize("name", CASES)
def test_sklearn_estimator_checks(name, check):
    _sklearn_check(check)(name, _make(name))


def test_sklearn_parameter_checks_hold_for_the_neural_sampler():
    """No torch needed: nothing here fits. `**overrides` fold into the stored `config`."""
    from fss_sat.samplers.neural import NeuralSampler

    s = NeuralSampler(task(*T), epochs=3, seed=2)
    for check in SKLEARN_CHECKS:
        if hasattr(checks, check):
            getattr(checks, check)("neural", s)
    c = clone(s)
    assert c.config == s.config and c.config.epochs == 3 and set(c.get_params()) == {"config", "threshold"}
    if get_tags is not None:
        assert get_tags(c).requires_fit
        with pytest.raises(SkNotFittedError):
            check_is_fitted(c)


@pytest.mark.parametrize("name", CASES)
def test_defaults_are_stored_unchanged(name):
    """`check_parameters_default_constructible`'s logic, with the task passed positionally."""
    cls, _ = CASES[name]
    params = cls(task(*T)).get_params()
    for p in inspect.signature(cls.__init__).parameters.values():
        if p.kind is p.KEYWORD_ONLY:
            assert params[p.name] is p.default or params[p.name] == p.default, p.name


@pytest.mark.parametrize("name", CASES)
def test_init_and_set_params_never_validate(name):
    """`check_do_not_raise_errors_in_init_or_set_params`'s logic; the bad values raise at fit."""
    cls, _ = CASES[name]
    names = cls._get_param_names()
    for value in (-1, 3.0, "helloworld", np.array([1.0, 4.0]), [1], {}, []):
        s = cls(task(*T), **{k: value for k in names})
        s.set_params(**{k: value for k in names})
        with pytest.raises((FssSatError, TypeError, ValueError)):
            s.fit()


@pytest.mark.parametrize("name", CASES)
def test_fit_adds_only_fitted_attributes_and_mutates_no_parameter(name):
    """`check_dont_overwrite_parameters`, `check_estimators_overwrite_params` and
    `check_fit_check_is_fitted` on a real task."""
    s = _make(name)
    assert not s.__sklearn_is_fitted__()
    assert get_tags is None or get_tags(s).requires_fit is False  # it fits itself on first use
    before = dict(vars(s))
    hashes = {k: joblib.hash(v) for k, v in s.get_params().items()}
    s.fit()
    after = vars(s)
    public = [k for k in after if not k.startswith("_") and not k.endswith("_")]
    assert set(public) == set(before), "fit adds only attributes ending in _ (or private ones)"
    assert all(after[k] is before[k] for k in public), "fit rebinds no parameter"
    assert {k: joblib.hash(v) for k, v in s.get_params().items()} == hashes, "fit mutates no parameter"
    if get_tags is not None:
        check_is_fitted(s)


@pytest.mark.parametrize("name", CASES)
def test_unfitted_and_fitted_samplers_pickle(name, fitted):
    """`check_estimators_pickle` on a real task: unfitted always; fitted where no compiled
    circuit is held (`CompiledCircuit` keeps per-thread buffers, which do not pickle)."""
    P = _frames()[:20]
    s = pickle.loads(pickle.dumps(_make(name)))
    assert s.get_params() == _make(name).get_params()
    f = fitted[name]
    if getattr(f, "_circuit", None) is not None or getattr(f, "compiled_", None) is not None:
        return
    again = pickle.loads(pickle.dumps(f))
    assert np.array_equal(again.predict(P), f.predict(P))
    assert np.array_equal(copy.deepcopy(f).predict_proba(P), f.predict_proba(P))


@pytest.mark.parametrize("name", CASES)
def test_eight_threads_sharing_one_fitted_sampler_give_the_serial_result(name):
    """`predict` and `predict_proba` of one fitted sampler from 8 threads, 12 frames a call:
    exactly the serial answers. A fresh sampler per run, so the threaded run also builds each
    thread's solvers and grows the shared cycle-ban pool from nothing."""
    chunks = np.array_split(_frames(), 8) * 2  # 12 frames a call, each frame twice (cache hits across threads)
    ref = _make(name).fit()
    serial = [ref.predict(c) for c in chunks]
    serial_p = [ref.predict_proba(c) for c in chunks]
    shared = _make(name).fit()
    with ThreadPoolExecutor(max_workers=8) as pool:
        threaded = list(pool.map(shared.predict, chunks))
        threaded_p = list(pool.map(shared.predict_proba, chunks))
    for a, b in zip(serial, threaded):
        assert np.array_equal(a, b)
    for a, b in zip(serial_p, threaded_p):
        assert np.array_equal(a, b)


def test_threads_on_frames_with_tied_optima_return_optimal_valid_states():
    """Constant frames have many optimal states; which one CP-SAT returns may depend on the
    cycle bans its thread holds (as it may on the serial call order), so threads are held to
    validity and the optimal log-likelihood, not to the serial tie-break."""
    t = task(*T)
    P = np.concatenate([family_frames(t, f, 8) for f in ("all-0.1", "all-0.01", "all-0.5", "all-0.9")])
    chunks = np.array_split(np.concatenate([P, _frames(n=8)]), 16)
    shared = _make("maxsat-cpsat").fit()
    with ThreadPoolExecutor(max_workers=8) as pool:
        threaded = np.concatenate(list(pool.map(shared.predict, chunks)))
    frames = np.concatenate(chunks)
    best = ExactSampler(t).fit().predict(frames)
    assert np.allclose(log_likelihood(frames, threaded), log_likelihood(frames, best), atol=1e-6 * t.n_features)
    assert space(*T).contains_many(threaded).all()


@pytest.mark.parametrize("name", ["compiled", "maxsat", "maxsat-cpsat"])
def test_diagnostics_come_back_with_each_threaded_call(name):
    """`predict_with_result` returns the call's own `MaxSatResult` (`result_` may be another's)."""
    chunks = np.array_split(_frames(), 16)
    s = _make(name).fit()
    serial = [s.predict_with_result(c)[1] for c in chunks]
    shared = _make(name).fit()
    with ThreadPoolExecutor(max_workers=8) as pool:
        threaded = list(pool.map(shared.predict_with_result, chunks))
    for c, ref, (_, res) in zip(chunks, serial, threaded):
        assert res.timed_out.shape == (len(c),) and not res.timed_out.any()
        assert np.array_equal(res.fast_path, ref.fast_path) and np.array_equal(res.gap_bound, ref.gap_bound)
        assert (res.by_circuit is None) == (ref.by_circuit is None)
        assert res.by_circuit is None or np.array_equal(res.by_circuit, ref.by_circuit)
    assert isinstance(shared.result_, type(serial[0]))


def test_shallow_copies_at_other_thresholds_in_threads_match_serial():
    """Copies share one fitted sampler (and its delegates: the compiled backend, the exact
    sampler behind marginals), each at its own threshold; none retunes what the others use."""
    t = task(*T)
    P = _frames()[:24]
    thresholds = (0.2, 0.35, 0.5, 0.65, 0.8, 0.3, 0.6, 0.45)
    for s in (MaxSatSampler(t, backend="compiled").fit(), MaxSatSampler(t, portfolio=False, timeout=30.0).fit()):

        def run(th, s=s):
            view = copy.copy(s)
            view.threshold = th
            return view.predict(P), view.predict_proba(P)

        serial = [run(th) for th in thresholds]
        with ThreadPoolExecutor(max_workers=8) as pool:
            threaded = list(pool.map(run, thresholds * 2))
        for (a, ap), (b, bp) in zip(serial * 2, threaded):
            assert np.array_equal(a, b) and np.array_equal(ap, bp)
        assert s.threshold == 0.5


class _CountingGreedy(GreedyCoocSampler):
    fits: ClassVar[list[int]] = []

    def fit(self, states=None):
        self.fits.append(1)
        return super().fit(states)


def test_threads_sharing_an_unfitted_sampler_fit_it_once():
    _CountingGreedy.fits.clear()
    s = _CountingGreedy(task(*T))
    P = _frames()[:8]
    with ThreadPoolExecutor(max_workers=8) as pool:
        out = list(pool.map(lambda _: s.predict(P), range(16)))
    assert len(s.fits) == 1 and all(np.array_equal(o, out[0]) for o in out)
    assert np.array_equal(out[0], GreedyCoocSampler(task(*T)).predict(P))


def test_input_error_is_a_value_error():
    assert issubclass(InputError, ValueError) and issubclass(InputError, FssSatError)
    with pytest.raises(ValueError, match="threshold"):
        ThresholdSampler(task(*T), threshold=2.0).fit()
