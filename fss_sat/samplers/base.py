"""The sampler interface shared by every sampler, in the scikit-learn shape.

- the constructor stores keyword-only parameters and does nothing else;
- `fit(states=None)` learns what the sampler needs and returns `self`;
- `predict(P) -> bool[N, F]`, `predict_proba(P) -> float[N, F]`, `sample(P, n, random_state)`;
- `__call__(probs: dict, missing="error") -> dict[str, bool]` is the drop-in form for s3e-style
  estimators (`missing="prior"`: features absent from the dict are p = 0.5).

scikit-learn's estimator protocol: `get_params(deep)` / `set_params` over the keyword-only
constructor parameters (stored unchanged), `sklearn.base.clone` through `__sklearn_clone__`,
and `__sklearn_tags__` / `__sklearn_is_fitted__`. The task is the sampler's binding, not a
hyperparameter: it stays positional, is not in `get_params` (so `type(s)(task,
**s.get_params())` rebuilds a sampler for another task), and a clone shares it (a `Task` is
immutable). scikit-learn itself is imported only when it clones or reads tags.

Threads: `predict`, `predict_proba` and `sample` of a fitted sampler may run in many threads at
once, on the sampler or its shallow copies (`copy.copy` shares the fitted state). They change
nothing another thread reads unguarded: per-call diagnostics (`result_`, `marginals_exact_`,
`samples_exact_`) are written under a lock (`_record`) and, where a sampler has them, also come
back with the call (`predict_with_result`); a delegate runs as a private shallow copy at the
caller's threshold (`at_threshold`) instead of being retuned in place; solvers that are not
thread-safe are built per thread (`fss_sat.samplers.maxsat`). The first use of an unfitted
sampler fits it once, under the sampler's lock.

Inputs are validated here, once, for every sampler: probability arrays (`check_prob_matrix`),
`n` and `random_state` of `sample`, and constructor parameters at fit / first use
(`Sampler._validate_params`); each failure is an `InputError`.

`threshold` means the same everywhere: threshold-type samplers cut at `t`; likelihood-based
samplers shift every log-odds by `-logit(t)`, a prior bias that is neutral at `t = 0.5`.
"""

from __future__ import annotations

import copy
import inspect
import math
import numbers
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import FssSatError, InputError
from fss_sat.features import check_missing, check_prob_matrix, is_real, probs_from_dict, rng_of, state_to_dict

EPS = 1e-9  # probabilities are clipped to [EPS, 1 - EPS]: log-odds stay within +-20.7 nats


@dataclass(frozen=True, slots=True)
class MaxSatResult:
    """Per-frame facts about the last `predict` call of a solver-backed sampler (MaxSAT, compiled)."""

    timed_out: np.ndarray  # bool[N]: solve hit the timeout; the state is the best found
    fast_path: np.ndarray  # bool[N]: the thresholded state was already valid
    solve_ms: np.ndarray  # float[N]: wall time per frame
    cycle_bans: int  # size of the lazy cycle-ban pool after the call
    gap_bound: np.ndarray | None = None  # float[N]: nats the state may be below the optimum (0: optimal)
    by_circuit: np.ndarray | None = None  # bool[N]: answered by the portfolio's compiled circuit
    by_matching: np.ndarray | None = None  # bool[N]: answered by the matching tier (its proof with it)

    @property
    def n_timed_out(self) -> int:
        return int(self.timed_out.sum())


class NotFittedError(FssSatError):
    """A sampler that needs `fit` was used before it."""


def logit(p: np.ndarray | float) -> np.ndarray:
    q = np.clip(np.asarray(p, dtype=float), EPS, 1 - EPS)
    return np.log(q) - np.log1p(-q)


def log_odds(P: np.ndarray, threshold: float) -> np.ndarray:
    """Per-feature log-odds shifted by `-logit(threshold)` (so `t` acts as a prior bias)."""
    return logit(P) - float(logit(threshold))


def distinct_weights(W: np.ndarray) -> np.ndarray:
    """Per frame (row of `W`), whether no two features have the same weight. Exact routes may
    break a tie between optimal states differently; the samplers send a frame with repeated
    weights to one route whatever its batch, so a frame alone gets its batch's state."""
    W = np.asarray(W)
    if W.shape[0] == 0 or W.shape[1] < 2:
        return np.ones(W.shape[0], dtype=bool)
    S = np.sort(W, axis=1)
    return ~(S[:, 1:] == S[:, :-1]).any(axis=1)


def log_likelihood(P: np.ndarray, states: np.ndarray) -> np.ndarray:
    """`sum_i x_i log p_i + (1 - x_i) log(1 - p_i)` per row, with the documented clipping."""
    q = np.clip(np.asarray(P, dtype=float), EPS, 1 - EPS)
    X = np.asarray(states, dtype=bool)
    return np.where(X, np.log(q), np.log1p(-q)).sum(axis=-1)


def check_threshold(t: float) -> float:
    if not is_real(t):
        raise InputError(f"threshold {t!r} is not a number")
    v = float(t)
    if not (0.0 < v < 1.0) or math.isnan(v):
        raise InputError(f"threshold {t} must lie strictly between 0 and 1")
    return v


def bernoulli(Q: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """`n` independent Bernoulli(q_i) draws per row of `Q` (N x F): bool (N, n, F)."""
    return rng.random((Q.shape[0], n, Q.shape[1])) < Q[:, None, :]


def _positive_int(v: Any) -> bool:
    return isinstance(v, numbers.Integral) and not isinstance(v, (bool, np.bool_)) and v >= 1


def check_count(n: Any, what: str = "n") -> int:
    """A positive integer (numpy integers included, booleans refused)."""
    if not _positive_int(n):
        raise InputError(f"{what} must be a positive integer, got {n!r}")
    return int(n)


def _timeout(v: Any) -> bool:
    return v is None or (is_real(v) and math.isfinite(v) and v > 0)


#: constructor parameters checked at fit / first use, wherever a sampler has them
_PARAM_RULES: dict[str, tuple[Callable[[Any], bool], str]] = {
    "timeout": (_timeout, "None or a positive, finite number of seconds"),
    "scale": (lambda v: is_real(v) and math.isfinite(v) and v >= 1, "a finite number of at least 1"),
    "max_states": (_positive_int, "a positive integer"),
    "marginal_samples": (_positive_int, "a positive integer"),
    "portfolio": (lambda v: isinstance(v, bool) or v == "no-circuit", "True, False or 'no-circuit'"),
}

#: the largest `|w|` in nats: `logit(1 - EPS) - logit(t)` with `t` in [EPS, 1 - EPS]
MAX_NATS = 2 * math.log((1 - EPS) / EPS)

_LOCK_GUARD = threading.Lock()  # creates each sampler's own lock exactly once
_RECORD_LOCK = threading.Lock()  # per-call diagnostics are written under it (`Sampler._record`)
#: instance attributes that stay behind in pickles and deep copies (rebuilt on first use)
_TRANSIENT = frozenset({"_lock"})


def at_threshold(sampler: Any, threshold: float) -> Any:
    """A private shallow copy of `sampler` at `threshold`, for one delegated call.

    The shared delegate is never retuned in place (another thread may be using it), and the
    diagnostics the call writes (`result_`, ...) land on the copy, so they are this call's."""
    view = copy.copy(sampler)
    view.threshold = threshold
    return view


class Sampler:
    """Base class: validation at the boundary, the dict drop-in form, scikit-learn's parameter protocol."""

    task: Task
    threshold: float

    def __init__(self, task: Task, *, threshold: float = 0.5) -> None:
        self.task = task
        self.threshold = threshold

    # -- to override ---------------------------------------------------------
    def fit(self, states: np.ndarray | None = None) -> Sampler:
        self._validate_params()
        self.fitted_ = True
        return self

    def predict(self, P: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def predict_proba(self, P: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def sample(self, P: np.ndarray, n: int = 1, random_state: Any = None) -> np.ndarray:
        raise InputError(f"{type(self).__name__} does not sample from a constrained posterior")

    def fixed_features(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(dead, constant): bool masks of the features false / true in every state this sampler
        can return, so that no answer about them changes its output (an estimator need not ask
        them). None, the default: the sampler does not enforce the hard constraints, and every
        answer can matter."""
        return None

    # -- shared --------------------------------------------------------------
    #: True for samplers that cannot fit without training data (they raise NotFittedError);
    #: the others fit themselves with defaults (e.g. BFS-reachable states) on first use.
    requires_data: bool = False

    def _instance_lock(self) -> threading.RLock:
        """This sampler's own lock, created on first need (so `__init__` sets only parameters)."""
        lock = self.__dict__.get("_lock")
        if lock is None:
            with _LOCK_GUARD:
                lock = self.__dict__.setdefault("_lock", threading.RLock())
        return lock

    def _ensure_fitted(self) -> None:
        if hasattr(self, "fitted_"):
            return
        if self.requires_data:
            raise NotFittedError(f"{type(self).__name__} is not fitted: call fit() first")
        with self._instance_lock():  # threads sharing an unfitted sampler fit it once
            if not hasattr(self, "fitted_"):
                self.fit()

    def _record(self, **diagnostics: Any) -> None:
        """Set per-call diagnostics (`result_=...`) together, under a lock."""
        with _RECORD_LOCK:
            for name, value in diagnostics.items():
                setattr(self, name, value)

    def _validate_params(self) -> None:
        """Constructor parameters (scikit-learn style: checked at fit and first use, not in `__init__`)."""
        check_threshold(self.threshold)
        name = type(self).__name__
        for key, (ok, what) in _PARAM_RULES.items():
            if key in vars(self) and not ok(vars(self)[key]):
                raise InputError(f"{name}: {key} must be {what}, got {vars(self)[key]!r}")
        scale = vars(self).get("scale")
        if scale is not None and MAX_NATS * scale * max(1, self.task.n_features) >= 2.0**62:
            raise InputError(f"{name}: scale {scale} overflows int64 weights for {self.task.n_features} features")

    def _check(self, P: Any) -> np.ndarray:
        """The boundary of every public method: parameters, the probability array, fitted state."""
        self._validate_params()
        arr = check_prob_matrix(self.task, P)
        self._ensure_fitted()
        return arr

    def _check_sample(self, P: Any, n: Any, random_state: Any) -> tuple[np.ndarray, int, np.random.Generator]:
        """`_check` plus the `n` and `random_state` of `sample`."""
        n = check_count(n)
        rng = rng_of(random_state)
        return self._check(P), n, rng

    def __call__(self, probs: Mapping[str, float | None], *, missing: str = "error") -> dict[str, bool]:
        """`{"on(a,b)": 0.91, ...} -> {"on(a,b)": True, ...}` for one frame.

        Static atoms are ignored, `None` is no evidence (p = 0.5), unknown atoms raise, and a
        feature missing from the dict raises unless `missing="prior"` (then p = 0.5).
        """
        return predict_dict(self, probs, missing=missing)

    # -- scikit-learn's estimator protocol -------------------------------------
    @classmethod
    def _get_param_names(cls) -> list[str]:
        """The hyperparameters, sorted: every named constructor parameter except `task`."""
        sig = inspect.signature(cls.__init__)
        skip = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)
        return sorted(p.name for p in sig.parameters.values() if p.name not in ("self", "task") and p.kind not in skip)

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """The constructor parameters as stored (`task` excluded: see the module docstring);
        `deep` adds `name__param` entries of parameters that are estimators themselves."""
        out: dict[str, Any] = {}
        for name in self._get_param_names():
            value = getattr(self, name)
            if deep and hasattr(value, "get_params") and not isinstance(value, type):
                out.update((f"{name}__{k}", v) for k, v in value.get_params().items())
            out[name] = value
        return out

    def set_params(self, **params: Any) -> Sampler:
        """Set parameters by name (`name__param` reaches into a nested estimator); no validation
        here, that happens at fit and first use. Returns `self`."""
        if not params:
            return self
        valid = self.get_params(deep=True)
        nested: dict[str, dict[str, Any]] = {}
        for key, value in params.items():
            name, delim, sub = key.partition("__")
            if name not in valid:
                raise InputError(
                    f"{type(self).__name__}: invalid parameter {name!r}; valid parameters are "
                    f"{', '.join(self._get_param_names())} (the task is fixed: build a new sampler for another task)"
                )
            if delim:
                nested.setdefault(name, {})[sub] = value
            else:
                setattr(self, name, value)
                valid[name] = value
        for name, sub_params in nested.items():
            valid[name].set_params(**sub_params)
        return self

    def __sklearn_clone__(self) -> Sampler:
        """`sklearn.base.clone`: an unfitted sampler of the same class on the same task, with
        each parameter cloned as scikit-learn clones it (estimators cloned, the rest deep-copied)."""
        from sklearn.base import clone

        params = {k: clone(v, safe=False) for k, v in self.get_params(deep=False).items()}
        new = type(self)(self.task, **params)
        stored = new.get_params(deep=False)
        for k, v in params.items():
            if stored[k] is not v:
                raise RuntimeError(f"cannot clone {type(self).__name__}: its constructor changes parameter {k!r}")
        return new

    def __sklearn_is_fitted__(self) -> bool:
        """For `sklearn.utils.validation.check_is_fitted`."""
        return hasattr(self, "fitted_")

    def __sklearn_tags__(self) -> Any:
        """scikit-learn's tags (read by scikit-learn 1.6 and later, which is imported here only):
        input is one 2-d probability array, no target; only samplers that need training data
        require `fit` before `predict` (the others fit themselves on first use)."""
        from sklearn.utils import InputTags, Tags, TargetTags

        return Tags(
            estimator_type=None, target_tags=TargetTags(required=False), requires_fit=self.requires_data,
            input_tags=InputTags(two_d_array=True, allow_nan=False, positive_only=True),
        )

    # -- copies ----------------------------------------------------------------
    def __copy__(self) -> Sampler:
        """A shallow copy shares everything, the fitted state and its locks included (that
        state is safe to share between threads)."""
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        return new

    def __getstate__(self) -> dict[str, Any]:
        """Pickles and deep copies leave locks behind; they are rebuilt on first need."""
        return {k: v for k, v in self.__dict__.items() if k not in _TRANSIENT}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)


def predict_dict(sampler: Any, probs: Mapping[str, float | None], *, missing: str = "error") -> dict[str, bool]:
    """The dict drop-in form shared by every sampler (and `Pipeline`): one frame in, one state out."""
    row = probs_from_dict(sampler.task, probs, missing=check_missing(missing))
    return state_to_dict(sampler.task, sampler.predict(row[None, :])[0])
