"""The sampler interface shared by every sampler, in the scikit-learn shape.

- the constructor stores keyword-only parameters and does nothing else;
- `fit(states=None)` learns what the sampler needs and returns `self`;
- `predict(P) -> bool[N, F]`, `predict_proba(P) -> float[N, F]`, `sample(P, n, random_state)`;
- `__call__(probs: dict) -> dict[str, bool]` is the drop-in form for s3e-style estimators.

`threshold` means the same everywhere: threshold-type samplers cut at `t`; likelihood-based
samplers shift every log-odds by `-logit(t)`, a prior bias that is neutral at `t = 0.5`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import FssSatError, InputError
from fss_sat.features import check_prob_matrix, probs_from_dict, state_to_dict

EPS = 1e-9  # probabilities are clipped to [EPS, 1 - EPS]: log-odds stay within +-20.7 nats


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
    try:
        v = float(t)
    except (TypeError, ValueError):
        raise InputError(f"threshold '{t}' is not a number") from None
    if not (0.0 < v < 1.0) or math.isnan(v):
        raise InputError(f"threshold {t} must lie strictly between 0 and 1")
    return v


def rng_of(random_state: Any) -> np.random.Generator:
    if isinstance(random_state, np.random.Generator):
        return random_state
    return np.random.default_rng(random_state)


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

    def _check(self, P: Any) -> np.ndarray:
        check_threshold(self.threshold)
        arr = check_prob_matrix(self.task, P)
        self._ensure_fitted()
        return arr

    def __call__(self, probs: Mapping[str, float | None]) -> dict[str, bool]:
        """`{"on(a,b)": 0.91, ...} -> {"on(a,b)": True, ...}` for one frame.

        Static atoms are ignored, `None` is no evidence (p = 0.5), unknown atoms raise, and a
        feature missing from the dict raises.
        """
        row = probs_from_dict(self.task, probs)
        return state_to_dict(self.task, self.predict(row[None, :])[0])

    def get_params(self) -> dict[str, Any]:
        return {k: v for k, v in vars(self).items() if not k.endswith("_") and not k.startswith("_") and k != "task"}
