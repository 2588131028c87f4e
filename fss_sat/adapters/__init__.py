"""A drop-in for s3e's `SemanticStateEstimator` whose states always obey the domain.

`ConstrainedEstimator(estimator, sampler=None)` wraps either protocol:

- s3e 0.5 (`estimate(images, *, predicates, calibrator, keep_raw, inference_kwargs)` returning a
  `PredictionSet`): `SemanticStateEstimator.from_pddl(domain, problem, vlm=...)`;
- the old one: any object with `estimate_probabilities(images) -> dict[str, float | None]`.

`ce(images, confidence=None)` is s3e's `__call__` with the thresholding replaced by the
sampler: the maximum-likelihood valid state under a prior bias of `-logit(confidence)`.
`ce.estimate(...)` and `ce.estimate_averaged(...)` return a `ConstrainedEstimate` whose
`.state` is that same dict; they ask only the predicates the domain leaves open
(`ce.open_predicates()`: not static, derived or forced by the hard constraints).
`ce.estimate_active(images, target=0.95)` asks those one at a time, chosen from the
constrained posterior, until the rest are unlikely to change the state (`ActiveEstimate`).
Every state holds every feature and every static atom (with its
`:init` value), so `ce.to_up_state(state)` is the full Unified Planning state, and every
ground `:derived` atom with its value in that state (the least fixpoint of its rules; no
estimator value for it is used, and unified-planning, which reads no `:derived`, gets none).
s3e and unified-planning are imported only inside the methods that need them.

The package splits it by idea: `estimator` (the wrapper class, its result type and the old
protocol), `active` (`estimate_active` and its `ActiveEstimate`), `states` (full-state assembly: static groundings, derived-atom DNFs, atom-name
keys) and `arguments` (checking and converting what callers pass: confidences, samplers,
threshold copies, PDDL arguments for s3e).
"""

from fss_sat.adapters.active import ActiveEstimate
from fss_sat.adapters.arguments import with_threshold
from fss_sat.adapters.estimator import (
    PLANNING_HINT,
    ConstrainedEstimate,
    ConstrainedEstimator,
    ProbabilisticEstimator,
)

__all__ = [
    "PLANNING_HINT",
    "ActiveEstimate",
    "ConstrainedEstimate",
    "ConstrainedEstimator",
    "ProbabilisticEstimator",
    "with_threshold",
]
