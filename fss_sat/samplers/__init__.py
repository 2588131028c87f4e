"""Samplers: map per-feature probabilities to states, scores, marginals and samples.

Names load on first use (PEP 562): `fss_sat.samplers.base` does not pull in the MaxSAT
solver (pysat) or torch until a sampler that needs one is asked for.

This package also wires `CompiledSampler`'s default fallback (`fallback=True`): a
`MaxSatSampler` built on first need (`fss_sat.samplers.fallback`). Python runs this file before
any module of the package, so the default holds however `CompiledSampler` is imported, and
`samplers.compiled` never imports `samplers.maxsat`.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from fss_sat.samplers import fallback as _fallback

_LAZY: dict[str, str] = {
    "CompiledSampler": "fss_sat.samplers.compiled",
    "ExactSampler": "fss_sat.samplers.exact",
    "GreedyCoocSampler": "fss_sat.samplers.greedy",
    "MaxSatResult": "fss_sat.samplers.maxsat",
    "MaxSatSampler": "fss_sat.samplers.maxsat",
    "NotFittedError": "fss_sat.samplers.base",
    "Sampler": "fss_sat.samplers.base",
    "ThresholdSampler": "fss_sat.samplers.threshold",
    "log_likelihood": "fss_sat.samplers.base",
    "log_odds": "fss_sat.samplers.base",
    "logit": "fss_sat.samplers.base",
}

__all__ = sorted(_LAZY)

if TYPE_CHECKING:  # names for static analysers (re-exported lazily through __all__)
    from fss_sat.samplers.base import NotFittedError, Sampler, log_likelihood, log_odds, logit
    from fss_sat.samplers.compiled import CompiledSampler
    from fss_sat.samplers.exact import ExactSampler
    from fss_sat.samplers.greedy import GreedyCoocSampler
    from fss_sat.samplers.maxsat import MaxSatResult, MaxSatSampler
    from fss_sat.samplers.threshold import ThresholdSampler


def _maxsat_fallback(sampler: Any) -> Any:
    """`CompiledSampler`'s default fallback: MaxSAT with its backend, rules, threshold, timeout
    and state cap (unfitted; the compiled sampler fits it). Every portfolio tier but the
    circuit, which is what just failed to compile: the fast path, the matching tier, the solver."""
    from fss_sat.samplers.maxsat import MaxSatSampler

    return MaxSatSampler(
        sampler.task, backend=sampler.backend, rules=sampler.rules, threshold=sampler.threshold,
        timeout=sampler.timeout, max_states=sampler.max_states, portfolio="no-circuit",
    )


_fallback.set_default(_maxsat_fallback)


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'fss_sat.samplers' has no attribute '{name}'")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
