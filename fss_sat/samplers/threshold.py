"""The raw estimator cut at a threshold: the seed paper's "VLM" row."""

from __future__ import annotations

from typing import Any

import numpy as np

from fss_sat.samplers.base import Sampler, bernoulli


class ThresholdSampler(Sampler):
    """`x_i = p_i >= t` (as s3e's `prob >= confidence`); scores are the raw probabilities."""

    def predict(self, P: np.ndarray) -> np.ndarray:
        arr = self._check(P)
        return arr >= self.threshold

    def predict_proba(self, P: np.ndarray) -> np.ndarray:
        return self._check(P).copy()

    def sample(self, P: np.ndarray, n: int = 1, random_state: Any = None) -> np.ndarray:
        """Independent Bernoulli(p_i) draws: the unconstrained, factorised posterior. Bool (N, n, F)."""
        arr, n, rng = self._check_sample(P, n, random_state)
        return bernoulli(arr, n, rng)
