"""PDDL in, grounded `Task` out: parse (the `pddl` package), validate strictly, lift, ground.

- `parse`: one thread-safe Lark parser of the package's grammar; errors with FILE:LINE:COL.
- `validate`: declarations the `pddl` package does not check (action bodies, duplicates).
- `lift`: the package's formulas as STRIPS schemas; `load`: `load_task` and grounding.
- `model`: the value types (`Task`, `GroundAction`, lifted schemas).
"""

from fss_sat.domain.load import load_task
from fss_sat.domain.model import (
    ROOT_TYPE,
    ActionSchema,
    GroundAction,
    GroundEffect,
    LiftedAtom,
    LiftedEffect,
    LiftedLiteral,
    PredicateSchema,
    Task,
    is_subtype,
)

__all__ = [
    "ROOT_TYPE",
    "ActionSchema",
    "GroundAction",
    "GroundEffect",
    "LiftedAtom",
    "LiftedEffect",
    "LiftedLiteral",
    "PredicateSchema",
    "Task",
    "is_subtype",
    "load_task",
]
