"""PDDL in, grounded `Task` out: parse (the `pddl` package), validate, normalise ADL, ground.

- `parse`: one thread-safe Lark parser of the package's grammar, lenient about requirement
  flags and section order (`strict=True` refuses); errors with FILE:LINE:COL. Its parts:
  `lenient` (section order, types declared twice, digit names), `requirements` (flags,
  refused constructs), `transformers` (the package's, subclassed), `parse_errors`, and
  `tree` (positioned names of the parse tree).
- `validate`: declarations the `pddl` package does not check (action bodies, duplicates).
- `lift`, `read_formula`, `normalise`, `dnf`, `derived`: formulas to schemas in normal form (conjunctive
  preconditions, conditional effects, derived predicates compiled away).
- `instantiate`, `load`, `facts`: grounding and `load_task`; `goal`, `pddl_text`: goals and `with_init`.
- `model`: the value types (`GroundAction`, lifted schemas); `task`: `Task`.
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
    is_subtype,
)
from fss_sat.domain.task import Task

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
