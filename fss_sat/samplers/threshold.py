"""The raw estimator cut at a threshold: the seed paper's "VLM" row."""

from __future__ import annotations

from typing import Any

import numpy as np

from fss_sat.samplers.base import Sampler, rng_of


class ThresholdSampler(Sampler):
    """`x_i = p_i >= t` (as s3e's `prob >= confidence`); scores are the raw probabilities."""

    def predict(self, P: np.ndarray) -> np.ndarray:
        arr = self._check(P)
        return arr >= self.threshold

    def predict_proba(self, P: np.ndarray) -> np.ndarray:
        return self._check(P).copy()

    def sample(self, P: np.ndarray, n: int = 1, random_state: Any = None) -> np.ndarray:
        """Independent Bernoulli draws: the unconstrained, factorised posterior. Shape (N, n, F)."""
        arr = self._check(P)
        rng = rng_of(random_state)
        return rng.random((arr.shape[0], n, arr.shape[1])) < arr[:, None, :]
