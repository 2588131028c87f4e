"""fss_sat: the most likely *valid* symbolic planning state from per-atom probabilities.

Load a PDDL task, derive its constraints, and turn an estimator's per-feature probabilities
into the maximum-likelihood state that obeys the domain, exactly.

Every public name is loaded on first use (PEP 562), so `import fss_sat` loads no solver
(pysat, ortools), torch, scikit-learn, scipy or matplotlib until something needs them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: public name -> module that defines it; each module is imported on first access
_LAZY: dict[str, str] = {
    "ConstrainedEstimator": "fss_sat.adapters",
    "Constraint": "fss_sat.constraints.base",
    "ConstraintConfig": "fss_sat.constraints.base",
    "compile_task": "fss_sat.encode",
    "derive_constraints": "fss_sat.constraints.derive",
    "CheckReport": "fss_sat.debug",
    "Explanation": "fss_sat.debug",
    "check": "fss_sat.debug",
    "explain": "fss_sat.debug",
    "GroundAction": "fss_sat.domain",
    "Task": "fss_sat.domain",
    "load_task": "fss_sat.domain",
    "Encoding": "fss_sat.encode",
    "encode": "fss_sat.encode",
    "FssSatError": "fss_sat.errors",
    "GroundingError": "fss_sat.errors",
    "InputError": "fss_sat.errors",
    "PddlError": "fss_sat.errors",
    "SolverError": "fss_sat.errors",
    "StateSpaceError": "fss_sat.errors",
    "Atom": "fss_sat.features",
    "parse_atom": "fss_sat.features",
    "Circuit": "fss_sat.compiled",
    "CompileConfig": "fss_sat.compiled",
    "CompiledCircuit": "fss_sat.compiled",
    "compile_circuit": "fss_sat.compiled",
    "CompiledSampler": "fss_sat.samplers.compiled",
    "ExactSampler": "fss_sat.samplers.exact",
    "GreedyCoocSampler": "fss_sat.samplers.greedy",
    "MaxSatSampler": "fss_sat.samplers.maxsat",
    "NotFittedError": "fss_sat.samplers.base",
    "ThresholdSampler": "fss_sat.samplers.threshold",
    "StateSpace": "fss_sat.statespace",
    "StateSpaceConfig": "fss_sat.statespace",
    "TemporalSampler": "fss_sat.temporal",
    "TransitionModel": "fss_sat.temporal",
    "list_domains": "fss_sat.shipped",
    # torch-backed parts
    "NeuralSampler": "fss_sat.samplers.neural",
    "NeuralConfig": "fss_sat.samplers.neural",
    "Pipeline": "fss_sat.samplers.neural",
    "TorchCircuit": "fss_sat.compiled.torch_passes",
}

__all__ = sorted(_LAZY)

if TYPE_CHECKING:  # static analysers and IDEs see the names; nothing is imported at run time
    from fss_sat.adapters import ConstrainedEstimator
    from fss_sat.compiled import Circuit, CompileConfig, CompiledCircuit, compile_circuit
    from fss_sat.compiled.torch_passes import TorchCircuit
    from fss_sat.constraints.base import Constraint, ConstraintConfig
    from fss_sat.constraints.derive import derive_constraints
    from fss_sat.debug import CheckReport, Explanation, check, explain
    from fss_sat.domain import GroundAction, Task, load_task
    from fss_sat.encode import Encoding, compile_task, encode
    from fss_sat.errors import FssSatError, GroundingError, InputError, PddlError, SolverError, StateSpaceError
    from fss_sat.features import Atom, parse_atom
    from fss_sat.samplers.base import NotFittedError
    from fss_sat.samplers.compiled import CompiledSampler
    from fss_sat.samplers.exact import ExactSampler
    from fss_sat.samplers.greedy import GreedyCoocSampler
    from fss_sat.samplers.maxsat import MaxSatSampler
    from fss_sat.samplers.neural import NeuralConfig, NeuralSampler, Pipeline
    from fss_sat.samplers.threshold import ThresholdSampler
    from fss_sat.shipped import list_domains
    from fss_sat.statespace import StateSpace, StateSpaceConfig
    from fss_sat.temporal import TemporalSampler, TransitionModel


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'fss_sat' has no attribute '{name}'")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later look-ups skip __getattr__
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
