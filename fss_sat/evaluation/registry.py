"""Named sampler factories shared by `fss-sat sample`, `fss-sat bench` and the benchmarks.

A factory takes the task, a `SamplerSpec` (threshold, backend, rules, timeout) and optional
training data (ground-truth states and the estimator's probabilities on them) and returns a
fitted sampler. Other modules add entries with `register_sampler`.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import InputError
from fss_sat.samplers.base import Sampler


@dataclass(frozen=True, slots=True)
class SamplerSpec:
    """Options common to every named sampler."""

    threshold: float = 0.5
    backend: str = "cpsat"
    rules: str | None = None
    timeout: float | None = 10.0
    seed: int = 0


@dataclass(frozen=True, slots=True)
class TrainingData:
    """Ground-truth states (bool N x F) and, where available, the estimator's probabilities on them."""

    states: np.ndarray | None = None
    probs: np.ndarray | None = None


Factory = Callable[[Task, SamplerSpec, TrainingData], Sampler]
_REGISTRY: dict[str, Factory] = {}


def register_sampler(name: str, factory: Factory) -> None:
    _REGISTRY[name] = factory


def sampler_names() -> tuple[str, ...]:
    _load_builtin()
    return tuple(_REGISTRY)


def make_sampler(name: str, task: Task, spec: SamplerSpec | None = None, train: TrainingData | None = None) -> Sampler:
    """A fitted sampler by name; `InputError` listing the choices for an unknown name."""
    _load_builtin()
    if name not in _REGISTRY:
        raise InputError(f"unknown sampler '{name}': choose from {', '.join(_REGISTRY)}")
    return _REGISTRY[name](task, spec or SamplerSpec(), train or TrainingData())


_loaded = False
_LOAD_LOCK = threading.Lock()


def _load_builtin() -> None:
    """Register the built-in samplers once; the lock keeps a second thread from seeing half a registry."""
    global _loaded
    with _LOAD_LOCK:
        if not _loaded:
            _register_builtin()
            _loaded = True


def _register_builtin() -> None:
    from fss_sat.samplers import CompiledSampler, ExactSampler, GreedyCoocSampler, MaxSatSampler, ThresholdSampler

    register_sampler("threshold", lambda t, s, d: ThresholdSampler(t, threshold=s.threshold))
    register_sampler("greedy", lambda t, s, d: GreedyCoocSampler(t, threshold=s.threshold).fit(d.states))
    register_sampler(
        "maxsat",
        lambda t, s, d: MaxSatSampler(t, backend=s.backend, rules=s.rules, threshold=s.threshold, timeout=s.timeout).fit(d.states),
    )
    register_sampler("exact", lambda t, s, d: ExactSampler(t, threshold=s.threshold).fit())
    register_sampler(
        "compiled",  # past its budget, MaxSAT with the defaults it has always had (CP-SAT, 10 s)
        lambda t, s, d: CompiledSampler(
            t, threshold=s.threshold, rules=s.rules, fallback=lambda: MaxSatSampler(t, rules=s.rules, threshold=s.threshold)
        ).fit(),
    )
    try:
        _register_neural()
    except ImportError:  # the optional torch extra is not installed
        pass


def _register_neural() -> None:
    """Registry entries: nn, nn+greedy, nn+maxsat, nn+exact, and constraint-trained variants."""
    from fss_sat.samplers.exact import ExactSampler
    from fss_sat.samplers.greedy import GreedyCoocSampler
    from fss_sat.samplers.maxsat import MaxSatSampler
    from fss_sat.samplers.neural import NeuralSampler, Pipeline

    def need(d):
        if d.states is None or d.probs is None:
            raise InputError("neural samplers need training data: --train STATES.csv --train-probs P.csv")
        return d.probs, d.states

    def nn(t, s, loss):
        return NeuralSampler(t, threshold=s.threshold, seed=s.seed, loss=loss)

    for suffix, loss in (("", "bce"), ("-constrained", "constrained")):
        name = f"nn{suffix}"
        register_sampler(name, lambda t, s, d, loss=loss: nn(t, s, loss).fit(*need(d)))
        register_sampler(
            f"{name}+greedy",
            lambda t, s, d, loss=loss: Pipeline(nn(t, s, loss), GreedyCoocSampler(t, threshold=s.threshold)).fit(*need(d)),
        )
        register_sampler(
            f"{name}+maxsat",
            lambda t, s, d, loss=loss: Pipeline(
                nn(t, s, loss), MaxSatSampler(t, backend=s.backend, rules=s.rules, threshold=s.threshold, timeout=s.timeout)
            ).fit(*need(d)),
        )
        register_sampler(
            f"{name}+exact",
            lambda t, s, d, loss=loss: Pipeline(nn(t, s, loss), ExactSampler(t, threshold=s.threshold)).fit(*need(d)),
        )

