"""Compiled exact inference: a task's hard constraints compiled once into an ordered decision
diagram, then MAP, marginals, samples and the partition function in a few vectorised passes.

One idea per module:
- `circuit`: the `Circuit` value type (a layered, quasi-reduced OBDD as flat arrays);
- `order`: variable orders (`check_order`, the `auto` heuristic `auto_order`);
- `frontier`: the CNF frontier state machine that `compile_encoding` drives;
- `compile`: `CompileConfig` and the two routes, `compile_states` (from the reachable-state bit
  matrix) and `compile_encoding` (from an `Encoding`'s CNF), behind `compile_circuit`;
- `passes`: `CompiledCircuit` (MAP, marginals, samples, `log Z`, the model count, in numpy);
- `linear`: the linear-space marginal pass for frames of bounded weights;
- `counting`: `count_models` and `model_outside`;
- `torch_passes`: `TorchCircuit`, the same passes in torch (CPU or CUDA, differentiable).

Every public name is importable from `fss_sat.compiled`. `TorchCircuit` loads on first access
(PEP 562), so importing this package never imports torch.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from fss_sat.compiled.circuit import Circuit, Progress
from fss_sat.compiled.compile import ORDERS, ROUTES, CompileConfig, compile_circuit, compile_encoding, compile_states
from fss_sat.compiled.counting import count_models, model_outside
from fss_sat.compiled.order import auto_order, check_order
from fss_sat.compiled.passes import CompiledCircuit

if TYPE_CHECKING:
    from fss_sat.compiled.torch_passes import TorchCircuit

#: names loaded on first access: torch is imported with `torch_passes` only
_LAZY: dict[str, str] = {"TorchCircuit": "fss_sat.compiled.torch_passes"}

__all__ = [
    "ORDERS",
    "ROUTES",
    "Circuit",
    "CompileConfig",
    "CompiledCircuit",
    "Progress",
    "TorchCircuit",
    "auto_order",
    "check_order",
    "compile_circuit",
    "compile_encoding",
    "compile_states",
    "count_models",
    "model_outside",
]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'fss_sat.compiled' has no attribute '{name}'")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
