"""`ConstrainedEstimator.estimate_active`: the s3e side of active querying.

`fss_sat.querying.active_query` runs the question loop over feature indices; this module
gives it a circuit for the estimator's task, asks the estimator one batch of predicates per
question through s3e's `estimate(images, predicates=...)`, validates each answer, and turns
the result into `ActiveEstimate`, keyed as the estimator's other results are.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from fss_sat.errors import InputError, SolverError
from fss_sat.features import is_real
from fss_sat.querying import ObservationModel, TransitionPrior, active_query
from fss_sat.querying.active import check_active_args

if TYPE_CHECKING:
    from fss_sat.adapters.estimator import ConstrainedEstimator


@dataclasses.dataclass(frozen=True)
class ActiveEstimate:
    """One frame asked atom by atom.

    `state`: every feature, static and derived atom -> bool, a valid state; `queried`: the
    predicates asked, in order; `probabilities`: each asked predicate's P(true) as answered
    (None: no answer); `confidence`: the estimated probability that asking every open
    predicate would give this same state; `stopped`: "target", "budget" or "all asked";
    `open`: how many predicates were open to asking; `skipped`: the known ones, never asked.
    """

    state: dict[str, bool]
    queried: tuple[str, ...]
    probabilities: dict[str, float | None]
    confidence: float
    stopped: str
    open: int
    skipped: tuple[str, ...]

    @property
    def prompts(self) -> int:
        """Predicates asked (`len(queried)`)."""
        return len(self.queried)


def circuit_for(ce: ConstrainedEstimator) -> Any:
    """The compiled circuit of `ce`'s task: the sampler's own when it is a fitted
    `CompiledSampler` with a circuit, else compiled once and kept until the problem changes."""
    if ce._circuit is None:
        from fss_sat.samplers import CompiledSampler

        own = getattr(ce.sampler, "compiled_", None)
        if isinstance(ce.sampler, CompiledSampler) and own is not None:
            ce._circuit = own
        else:
            try:
                ce._circuit = CompiledSampler(ce.task, fallback=False).fit().compiled_
            except SolverError as err:
                raise SolverError(f"estimate_active needs a compiled circuit of {ce.task.name}: {err}") from None
    return ce._circuit


def previous_bits(ce: ConstrainedEstimator, previous: Mapping[str, Any]) -> np.ndarray:
    """The features of a previous frame's state (an estimate's `.state`, or any dict over the
    features in the estimator's or the task's spelling; static and derived atoms are ignored)."""
    from fss_sat.adapters.states import _key

    if not isinstance(previous, Mapping):
        raise InputError(f"previous must be a state dict {{atom: bool}}, got {type(previous).__name__}")
    task = ce.task
    features = {}
    for name, value in previous.items():
        k = _key(str(name))
        if k not in ce._keys:
            raise InputError(f"previous state: unknown atom '{name}': not an atom of {task.name}")
        if k in task.index:
            features[k] = value
    return task.state_bits(features)


def _answer(name: str, value: Any) -> float | None:
    if value is None:
        return None
    if not is_real(value) or math.isnan(float(value)) or not (0.0 <= float(value) <= 1.0):
        raise InputError(f"the estimator answered {value!r} for '{name}': not a probability in [0, 1]")
    return float(value)


def estimate_active(
    ce: ConstrainedEstimator,
    images: Any,
    *,
    target: float,
    budget: int | None,
    policy: str,
    observation: ObservationModel | None,
    batch: int,
    samples: int,
    random_state: int | None,
    confidence: float | None,
    previous: Mapping[str, Any] | None,
    steps: int,
    escape: float,
    s3e_kwargs: Mapping[str, Any],
) -> ActiveEstimate:
    """See `ConstrainedEstimator.estimate_active`."""
    from fss_sat.adapters.arguments import _check_confidence
    from fss_sat.adapters.states import _key

    check_active_args(target, budget, policy, batch, samples)
    if observation is not None and not isinstance(observation, ObservationModel):
        raise InputError(f"observation must be an ObservationModel, got {type(observation).__name__}")
    if not ce._s3e:
        raise InputError(
            f"estimate_active asks chosen atoms, so it needs an s3e estimator with estimate(images, predicates=...); "
            f"{type(ce.estimator).__name__} answers every atom at once"
        )
    ce._check_problem()
    task = ce.task
    t = _check_confidence(ce.confidence if confidence is None else confidence)
    circuit = circuit_for(ce)
    open_names = ce.open_predicates()
    by_feature = {task.index[_key(p)]: p for p in open_names}
    sampler = ce.sampler_for(t)
    enforces = sampler.fixed_features() is not None
    if not enforces:  # a sampler that may return invalid states: ask what the circuit leaves open
        eye = np.eye(task.n_features)
        free = np.diag(circuit.map(eye)) & ~np.diag(circuit.map(-eye))
        by_feature = {j: p for j, p in by_feature.items() if free[j]}

    def ask(features: Sequence[int]) -> list[float | None]:
        names = [by_feature[j] for j in features]
        got = ce.estimator.estimate(images, predicates=names, **s3e_kwargs).probabilities()
        return [_answer(n, got.get(n)) for n in names]

    def decode(P: np.ndarray) -> np.ndarray:
        return sampler.predict(P)

    prior = None
    if previous is not None:
        prior = TransitionPrior.after(task, previous_bits(ce, previous), steps=steps, escape=escape)

    run = active_query(
        circuit, ask, sorted(by_feature), threshold=t, target=target, budget=budget, policy=policy,
        observation=observation, batch=batch, samples=samples, random_state=random_state,
        decode=decode if enforces else None, prior=prior,
    )
    queried = tuple(by_feature[j] for j in run.queried)
    skipped = tuple(p for p in ce.predicates if p not in set(by_feature.values()))
    return ActiveEstimate(
        ce._full_state(run.bits), queried, dict(zip(queried, run.answers)), run.confidence, run.stopped,
        len(by_feature), skipped,
    )
