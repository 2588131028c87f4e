"""Drop-in wrappers for existing state estimators (s3e-style) and planners.

`ConstrainedEstimator(estimator, sampler)` wraps any object with
`estimate_probabilities(images) -> dict[str, float | None]` (the s3e interface) and returns
valid `dict[str, bool]` states from `__call__(images)`, so it replaces a thresholding
estimator wherever one was used.
"""

from __future__ import annotations

from typing import Any, Protocol

from fss_sat.errors import InputError
from fss_sat.samplers.base import Sampler


class ProbabilisticEstimator(Protocol):
    def estimate_probabilities(self, images: Any) -> dict[str, float | None]: ...


class ConstrainedEstimator:
    """An estimator whose states always obey the domain: `sampler(estimator.estimate_probabilities(x))`."""

    def __init__(self, estimator: ProbabilisticEstimator, sampler: Sampler) -> None:
        if not callable(getattr(estimator, "estimate_probabilities", None)):
            raise InputError(f"{type(estimator).__name__} has no estimate_probabilities(images) method")
        self.estimator = estimator
        self.sampler = sampler

    def estimate_probabilities(self, images: Any) -> dict[str, float | None]:
        return self.estimator.estimate_probabilities(images)

    def __call__(self, images: Any) -> dict[str, bool]:
        return self.sampler(self.estimator.estimate_probabilities(images))
