"""The default fallback of `CompiledSampler`, passed in rather than imported.

`CompiledSampler(task, fallback=...)` takes what it falls back to past its compilation budget:
a sampler instance, or a zero-argument factory that returns one (`False` or `None`: raise the
`SolverError`). The default, `fallback=True`, asks this module: `default_for(sampler)` calls
the factory installed with `set_default`. `fss_sat.samplers` (the package, which Python runs
before any of its modules) installs one that builds a `MaxSatSampler` from the compiled
sampler's `backend`, `rules`, `threshold`, `timeout` and `max_states`, so `CompiledSampler(task)`
falls back to MaxSAT however it was imported. This module imports nothing from the package:
`samplers.compiled` never imports `samplers.maxsat`, and only `samplers.maxsat` (its "compiled"
backend) imports `samplers.compiled`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

#: `factory(compiled_sampler) -> unfitted sampler`, or None when nothing is installed
DefaultFactory = Callable[[Any], Any]

_default: DefaultFactory | None = None


def set_default(factory: DefaultFactory | None) -> None:
    """Install the factory behind `CompiledSampler(fallback=True)` (None: raise instead)."""
    global _default
    _default = factory


def default_for(sampler: Any) -> Any:
    """The default fallback for `sampler` (a `CompiledSampler`), or None when none is installed."""
    return None if _default is None else _default(sampler)
