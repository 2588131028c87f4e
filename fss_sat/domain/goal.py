"""A problem's goal as literals over features.

The goal is kept as literals over feature indices so a plan can be checked against the task's
own ground actions (`fss_sat.planning.execute`). Literals over static atoms and equality are
decided at load time (`static_ok`). A goal that is not a conjunction of literals is recorded
as unsupported and `Task.goal_satisfied` refuses it with the reason.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from fss_sat.domain.lift import term
from fss_sat.features import Atom


@dataclass(frozen=True, slots=True)
class Goal:
    """Features that must be true (`pos`) and false (`neg`) in a goal state."""

    pos: tuple[int, ...]
    neg: tuple[int, ...]
    static_ok: bool  # every static and equality literal of the goal holds
    unsupported: str = ""  # non-empty: why the goal cannot be checked (not a conjunction of literals)

    def satisfied(self, bits: np.ndarray) -> bool:
        return self.static_ok and bool(bits[list(self.pos)].all()) and not bool(bits[list(self.neg)].any())


def goal_of(formula, index: Mapping[Atom, int], static_true: frozenset[Atom]) -> Goal:
    """The `pddl` package's goal formula as a `Goal` (conjunctions of literals only)."""
    from pddl.logic.base import And, Not
    from pddl.logic.predicates import EqualTo, Predicate

    pos: list[int] = []
    neg: list[int] = []
    ok = True
    stack = [(formula, True)] if formula is not None else []
    while stack:
        f, positive = stack.pop()
        if isinstance(f, And) and positive:
            stack.extend((op, True) for op in reversed(f.operands))
        elif isinstance(f, Not) and positive:
            stack.append((f.argument, False))
        elif isinstance(f, EqualTo):
            ok &= (term(f.left) == term(f.right)) == positive
        elif isinstance(f, Predicate):
            atom = Atom(f.name.lower(), tuple(term(t) for t in f.terms))
            if atom in index:
                (pos if positive else neg).append(index[atom])
            else:  # a static atom (load_task has checked that the atom is well typed)
                ok &= (atom in static_true) == positive
        else:
            return Goal((), (), False, f"the goal uses {type(f).__name__} '{f}', not a conjunction of literals")
    return Goal(tuple(sorted(set(pos))), tuple(sorted(set(neg))), ok)
