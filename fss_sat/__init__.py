"""fss_sat: the most likely *valid* symbolic planning state from per-atom probabilities.

Load a PDDL task, derive its constraints, and turn an estimator's per-feature probabilities
into the maximum-likelihood state that obeys the domain, exactly.
"""

from fss_sat.adapters import ConstrainedEstimator
from fss_sat.constraints.base import Constraint, ConstraintConfig
from fss_sat.constraints.derive import compile_task, derive_constraints
from fss_sat.debug import CheckReport, Explanation, check, explain
from fss_sat.domain import GroundAction, Task, load_task
from fss_sat.encode import Encoding, encode
from fss_sat.errors import FssSatError, GroundingError, InputError, PddlError, SolverError, StateSpaceError
from fss_sat.features import Atom, parse_atom
from fss_sat.compiled import Circuit, CompileConfig, CompiledCircuit, compile_circuit
from fss_sat.samplers import CompiledSampler, ExactSampler, GreedyCoocSampler, MaxSatSampler, NotFittedError, ThresholdSampler
from fss_sat.statespace import StateSpace, StateSpaceConfig
from fss_sat.temporal import TemporalSampler, TransitionModel

__version__ = "0.1.0"

_LAZY = {  # torch-backed parts load on first use, so `import fss_sat` stays light
    "NeuralSampler": "fss_sat.samplers.neural",
    "NeuralConfig": "fss_sat.samplers.neural",
    "Pipeline": "fss_sat.samplers.neural",
    "TorchCircuit": "fss_sat.compiled_torch",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'fss_sat' has no attribute '{name}'")


__all__ = [
    "Atom",
    "Circuit",
    "CompileConfig",
    "CompiledCircuit",
    "CompiledSampler",
    "CheckReport",
    "ConstrainedEstimator",
    "Constraint",
    "ConstraintConfig",
    "Encoding",
    "ExactSampler",
    "Explanation",
    "FssSatError",
    "GreedyCoocSampler",
    "GroundAction",
    "GroundingError",
    "InputError",
    "MaxSatSampler",
    "NeuralConfig",
    "NeuralSampler",
    "NotFittedError",
    "PddlError",
    "Pipeline",
    "SolverError",
    "StateSpace",
    "StateSpaceConfig",
    "StateSpaceError",
    "Task",
    "TemporalSampler",
    "ThresholdSampler",
    "TransitionModel",
    "TorchCircuit",
    "check",
    "compile_circuit",
    "compile_task",
    "derive_constraints",
    "encode",
    "explain",
    "load_task",
    "parse_atom",
]
