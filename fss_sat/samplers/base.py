"""The sampler interface shared by every sampler, in the scikit-learn shape.

- the constructor stores keyword-only parameters and does nothing else;
- `fit(states=None)` learns what the sampler needs and returns `self`;
- `predict(P) -> bool[N, F]`, `predict_proba(P) -> float[N, F]`, `sample(P, n, random_state)`;
- `__call__(probs: dict, missing="error") -> dict[str, bool]` is the drop-in form for s3e-style
  estimators (`missing="prior"`: features absent from the dict are p = 0.5).

Inputs are validated here, once, for every sampler: probability arrays (`check_prob_matrix`),
`n` and `random_state` of `sample`, and constructor parameters at fit / first use
(`Sampler._validate_params`); each failure is an `InputError`.

`threshold` means the same everywhere: threshold-type samplers cut at `t`; likelihood-based
samplers shift every log-odds by `-logit(t)`, a prior bias that is neutral at `t = 0.5`.
"""

from __future__ import annotations

import math
import numbers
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
}

#: the largest `|w|` in nats: `logit(1 - EPS) - logit(t)` with `t` in [EPS, 1 - EPS]
MAX_NATS = 2 * math.log((1 - EPS) / EPS)


class Sampler:
    """Base class: validation at the boundary and the dict drop-in form."""

    task: Task
    threshold: float

    def __init__(self, task: Task, *, threshold: float = 0.5) -> None:
        self.task = task
        self.threshold = threshold

    # -- to override ---------------------------------------------------------
    def fit(self, states: np.ndarray | None = None) -> Sampler:
        self.fitted_ = True
        return self

    def predict(self, P: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def predict_proba(self, P: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def sample(self, P: np.ndarray, n: int = 1, random_state: Any = None) -> np.ndarray:
        raise InputError(f"{type(self).__name__} does not sample from a constrained posterior")

    # -- shared --------------------------------------------------------------
    #: True for samplers that cannot fit without training data (they raise NotFittedError);
    #: the others fit themselves with defaults (e.g. BFS-reachable states) on first use.
    requires_data: bool = False

    def _ensure_fitted(self) -> None:
        if not hasattr(self, "fitted_"):
            if self.requires_data:
                raise NotFittedError(f"{type(self).__name__} is not fitted: call fit() first")
            self.fit()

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

    def get_params(self) -> dict[str, Any]:
        return {k: v for k, v in vars(self).items() if not k.endswith("_") and not k.startswith("_") and k != "task"}


def predict_dict(sampler: Any, probs: Mapping[str, float | None], *, missing: str = "error") -> dict[str, bool]:
    """The dict drop-in form shared by every sampler (and `Pipeline`): one frame in, one state out."""
    row = probs_from_dict(sampler.task, probs, missing=check_missing(missing))
    return state_to_dict(sampler.task, sampler.predict(row[None, :])[0])
