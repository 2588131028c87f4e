"""fss_sat: the most likely *valid* symbolic planning state from per-atom probabilities.

Load a PDDL task, derive its constraints, and turn an estimator's per-feature probabilities
into the maximum-likelihood state that obeys the domain, exactly.

The names here are the ones a user needs; everything else lives in its room's namespace
(`fss_sat.constraints`, `fss_sat.encode`, `fss_sat.compiled`, `fss_sat.debug`,
`fss_sat.errors`, `fss_sat.planning`, ...; docs/api.md lists them). Every name is loaded on
first use (PEP 562), so `import fss_sat` loads no solver (pysat, ortools), torch,
scikit-learn, scipy or matplotlib until something needs them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: public name -> module that defines it; each module is imported on first access
_LAZY: dict[str, str] = {
    # tasks and states
    "load_task": "fss_sat.domain",
    "list_domains": "fss_sat.shipped",
    "Task": "fss_sat.domain",
    "Atom": "fss_sat.features",
    "StateSpace": "fss_sat.statespace",
    # constraints and their CNF
    "derive_constraints": "fss_sat.constraints.derive",
    "compile_task": "fss_sat.encode",
    # samplers
    "ThresholdSampler": "fss_sat.samplers.threshold",
    "GreedyCoocSampler": "fss_sat.samplers.greedy",
    "MaxSatSampler": "fss_sat.samplers.maxsat",
    "ExactSampler": "fss_sat.samplers.exact",
    "CompiledSampler": "fss_sat.samplers.compiled",
    "NeuralSampler": "fss_sat.samplers.neural",
    "TemporalSampler": "fss_sat.temporal",
    "ConstrainedEstimator": "fss_sat.adapters",
    # debugging
    "check": "fss_sat.debug",
    "explain": "fss_sat.debug",
    # errors
    "FssSatError": "fss_sat.errors",
    "InputError": "fss_sat.errors",
}

__all__ = [
    "Atom",
    "CompiledSampler",
    "ConstrainedEstimator",
    "ExactSampler",
    "FssSatError",
    "GreedyCoocSampler",
    "InputError",
    "MaxSatSampler",
    "NeuralSampler",
    "StateSpace",
    "Task",
    "TemporalSampler",
    "ThresholdSampler",
    "check",
    "compile_task",
    "derive_constraints",
    "explain",
    "list_domains",
    "load_task",
]

if TYPE_CHECKING:  # static analysers and IDEs see the names; nothing is imported at run time
    from fss_sat.adapters import ConstrainedEstimator
    from fss_sat.constraints.derive import derive_constraints
    from fss_sat.debug import check, explain
    from fss_sat.domain import Task, load_task
    from fss_sat.encode import compile_task
    from fss_sat.errors import FssSatError, InputError
    from fss_sat.features import Atom
    from fss_sat.samplers.compiled import CompiledSampler
    from fss_sat.samplers.exact import ExactSampler
    from fss_sat.samplers.greedy import GreedyCoocSampler
    from fss_sat.samplers.maxsat import MaxSatSampler
    from fss_sat.samplers.neural import NeuralSampler
    from fss_sat.samplers.threshold import ThresholdSampler
    from fss_sat.shipped import list_domains
    from fss_sat.statespace import StateSpace
    from fss_sat.temporal import TemporalSampler


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'fss_sat' has no attribute '{name}'")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later look-ups skip __getattr__
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
