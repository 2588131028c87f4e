"""Value types of a parsed and grounded PDDL task: lifted schemas and ground actions (the
`Task` that holds them is `fss_sat.domain.task`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

ROOT_TYPE = "object"


@dataclass(frozen=True, slots=True)
class PredicateSchema:
    """A lifted predicate: its name, typed parameters, whether any action changes it and
    whether `:derived` rules define it (then it is not fluent and has no features: its atoms
    are compiled into the conditions that use them, see `fss_sat.domain.derived`)."""

    name: str
    params: tuple[tuple[str, tuple[str, ...]], ...]  # (variable, union of types)
    fluent: bool
    derived: bool = False

    @property
    def arity(self) -> int:
        return len(self.params)


@dataclass(frozen=True, slots=True)
class LiftedAtom:
    """An atom over variables (`?x`) and constants; predicate `=` is equality."""

    predicate: str
    args: tuple[str, ...]

    def __str__(self) -> str:
        return f"{self.predicate}({','.join(self.args)})"


@dataclass(frozen=True, slots=True)
class LiftedLiteral:
    atom: LiftedAtom
    positive: bool

    def __str__(self) -> str:
        return str(self.atom) if self.positive else f"not {self.atom}"


@dataclass(frozen=True, slots=True)
class LiftedEffect:
    """A quantified and/or conditional effect: for every binding of `params` (forall) under
    which `condition` holds in the state before the action, add `add` and delete `delete`."""

    params: tuple[tuple[str, tuple[str, ...]], ...]  # universally quantified variables, () for none
    condition: tuple[LiftedLiteral, ...]  # a conjunction, () for always
    add: tuple[LiftedAtom, ...]
    delete: tuple[LiftedAtom, ...]


@dataclass(frozen=True, slots=True)
class ActionSchema:
    """A lifted action in normal form: conjunctive precondition, simple add and delete lists,
    and the effects that are quantified or conditional (`cond_effects`, ADL).

    An ADL action is one schema per disjunct of its precondition (same name, same effects).
    The last `n_hidden` parameters are the disjunct's `exists` variables: a ground action is
    named by the others only. Precondition literals may use derived predicates
    (`PredicateSchema.derived`), which are functions of the state, not features.
    """

    name: str
    params: tuple[tuple[str, tuple[str, ...]], ...]
    precondition: tuple[LiftedLiteral, ...]
    add: tuple[LiftedAtom, ...]
    delete: tuple[LiftedAtom, ...]
    cond_effects: tuple[LiftedEffect, ...] = ()
    n_hidden: int = 0


@dataclass(frozen=True, slots=True)
class GroundEffect:
    """A conditional effect of a ground action: when `pos` hold and `neg` do not in the state
    before the action, add `add` and delete `delete`."""

    pos: tuple[int, ...]
    neg: tuple[int, ...]
    add: tuple[int, ...]
    delete: tuple[int, ...]


@dataclass(frozen=True, slots=True)
class GroundAction:
    """A ground action over feature indices. Delete excludes atoms it also adds (add wins).

    `cond` holds the conditional effects (ADL `when`, after grounding `forall`); their
    conditions are read in the state before the action, and every add of the action (simple
    or conditional) wins over every delete, as in PDDL.

    A disjunctive ground precondition gives several copies with the same name whose
    preconditions are mutually exclusive (at most one is applicable in any state);
    `Task.canonical` maps each copy to the first.

    `cost` is what the action adds to `(total-cost)`, as Fast Downward reads it: 1 for every
    action of a problem without `(:metric minimize (total-cost))`, else the sum of its
    `increase` effects (0 where it has none). Features, constraints and samplers ignore it.
    """

    name: str
    args: tuple[str, ...]
    pre_pos: tuple[int, ...]
    pre_neg: tuple[int, ...]
    add: tuple[int, ...]
    delete: tuple[int, ...]
    cond: tuple[GroundEffect, ...] = ()
    cost: int = 1

    def __str__(self) -> str:
        return f"{self.name}({','.join(self.args)})"


def is_subtype(types: Mapping[str, str | None], t: str, ancestor: str) -> bool:
    """True if type `t` equals `ancestor` or descends from it (every type descends from object)."""
    if ancestor == ROOT_TYPE:
        return True
    seen: list[str] = []
    cur: str | None = t
    while cur is not None and cur not in seen:
        if cur == ancestor:
            return True
        seen.append(cur)
        cur = types.get(cur)
    return False
