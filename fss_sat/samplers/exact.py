"""Exact inference by enumeration over the reachable states: the oracle for every other sampler.

With scores `s(x) = sum_i x_i w_i`, `w = logit(p) - logit(t)`, the MAP state is one matrix
product of the scores with the state bit matrix, batched over frames; the constrained
marginals `P(x_i = 1 | psi, valid)` are a log-sum-exp over the valid states; samples are
exact draws from that posterior.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from fss_sat.samplers.base import Sampler, log_odds
from fss_sat.statespace import StateSpace


class ExactSampler(Sampler):
    """MAP, marginals and samples by enumeration. `fit()` runs BFS (capped by `max_states`)."""

    def __init__(self, task, *, threshold: float = 0.5, max_states: int = 2_000_000, chunk: int = 0) -> None:
        super().__init__(task, threshold=threshold)
        self.max_states = max_states
        self.chunk = chunk

    def fit(self, states: np.ndarray | None = None, *, space: StateSpace | None = None) -> ExactSampler:
        """Enumerate the reachable states (or reuse `space`). `states` is ignored: validity is BFS."""
        self._validate_params()
        self.space_ = space if space is not None else StateSpace.build(self.task, max_states=self.max_states)
        self.states_ = self.space_.bit_matrix()
        self._M = self.states_.astype(np.float64)
        self.fitted_ = True
        return self

    def _chunks(self, n: int):
        S = self.states_.shape[0]
        size = self.chunk or max(1, int(2e7 // max(S, 1)))
        for lo in range(0, n, size):
            yield slice(lo, min(n, lo + size))

    def fixed_features(self) -> tuple[np.ndarray, np.ndarray]:
        """The features false / true in every reachable state."""
        self._ensure_fitted()
        return ~self.states_.any(axis=0), self.states_.all(axis=0)

    def scores(self, P: np.ndarray) -> np.ndarray:
        """`N x S` log-scores of every reachable state (up to a per-frame constant)."""
        arr = self._check(P)
        return log_odds(arr, self.threshold) @ self._M.T

    def map_indices(self, P: np.ndarray) -> np.ndarray:
        arr = self._check(P)
        W = log_odds(arr, self.threshold)
        out = np.empty(arr.shape[0], dtype=np.int64)
        for sl in self._chunks(arr.shape[0]):
            out[sl] = np.argmax(W[sl] @ self._M.T, axis=1)
        return out

    def predict(self, P: np.ndarray) -> np.ndarray:
        idx = self.map_indices(P)  # fits on first use, so before `states_` is read
        return self.states_[idx]

    def posterior(self, P: np.ndarray) -> np.ndarray:
        """`N x S` posterior over reachable states."""
        arr = self._check(P)
        W = log_odds(arr, self.threshold)
        S = W @ self._M.T
        S -= S.max(axis=1, keepdims=True)
        np.exp(S, out=S)
        S /= S.sum(axis=1, keepdims=True)
        return S

    def predict_proba(self, P: np.ndarray) -> np.ndarray:
        """Exact constrained marginals `P(x_i = 1 | psi, valid)`."""
        arr = self._check(P)
        out = np.empty_like(arr)
        W = log_odds(arr, self.threshold)
        for sl in self._chunks(arr.shape[0]):
            S = W[sl] @ self._M.T
            S -= S.max(axis=1, keepdims=True)
            np.exp(S, out=S)
            S /= S.sum(axis=1, keepdims=True)
            out[sl] = S @ self._M
        return np.clip(out, 0.0, 1.0)

    def log_partition(self, P: np.ndarray) -> np.ndarray:
        """`log sum_{valid x} exp(s(x))` per frame."""
        arr = self._check(P)
        W = log_odds(arr, self.threshold)
        S = W @ self._M.T
        m = S.max(axis=1)
        return m + np.log(np.exp(S - m[:, None]).sum(axis=1))

    def sample(self, P: np.ndarray, n: int = 1, random_state: Any = None) -> np.ndarray:
        """Exact posterior samples, shape (N, n, F)."""
        arr, n, rng = self._check_sample(P, n, random_state)
        out = np.empty((arr.shape[0], n, arr.shape[1]), dtype=bool)
        for sl in self._chunks(arr.shape[0]):
            post = self.posterior(arr[sl])
            cdf = np.cumsum(post, axis=1)
            u = rng.random((post.shape[0], n)) * cdf[:, -1:]
            idx = np.stack([np.searchsorted(cdf[r], u[r], side="right") for r in range(post.shape[0])])
            out[sl] = self.states_[np.minimum(idx, post.shape[1] - 1)]
        return out
