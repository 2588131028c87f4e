"""A problem's goal as a formula over features, in disjunctive normal form.

The goal is kept over feature indices so a plan can be checked against the task's own ground
actions (`fss_sat.planning.execute`). Literals over static atoms and equality are decided at
load time. A `Goal` is exact for any goal that grounds to a DNF within `fss_sat.domain.dnf.LIMIT`
cubes: the literals every cube shares are `pos`/`neg` (so a conjunction of literals is just
`Goal(pos, neg, True)`), and `cubes` holds the rest of each cube when more than one remains.
`goal_of` reads quantifier-free goals (`and`, `or`, `not`, `imply`, `=`) from the `pddl`
package's formula; quantified goals are grounded by `fss_sat.domain.instantiate` and given to
`Goal.from_dnf`. `goal_of` records what it does not read (a quantifier, a DNF past the
budget) as unsupported; `load_task` then normalises the goal itself, whose budget is a
`PddlError` naming FILE:LINE:COL. `Task.goal_satisfied` refuses an unsupported goal with the reason.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from fss_sat.domain import dnf as D
from fss_sat.features import Atom

if TYPE_CHECKING:  # states are bool arrays; checking a goal needs no numpy of its own
    import numpy as np


@dataclass(frozen=True, slots=True)
class Cube:
    """A conjunction: features `pos` true and `neg` false."""

    pos: tuple[int, ...]
    neg: tuple[int, ...]

    def holds(self, bits: np.ndarray | Sequence[bool]) -> bool:
        return all(bits[i] for i in self.pos) and not any(bits[i] for i in self.neg)


@dataclass(frozen=True, slots=True)
class Goal:
    """Features that must be true (`pos`) and false (`neg`) in a goal state and, when `cubes` is
    not empty, at least one of `cubes` too, and at least one cube of each disjunction in `more`.
    `static_ok` is False for a goal no state satisfies (a static or equality literal fails, or
    the formula is contradictory). `more` is only used where the conjunction of disjunctions
    would pass `dnf.LIMIT` cubes in normal form (`from_factors`)."""

    pos: tuple[int, ...]
    neg: tuple[int, ...]
    static_ok: bool
    unsupported: str = ""  # non-empty: why the goal cannot be checked
    cubes: tuple[Cube, ...] = ()  # the disjunction left after `pos`/`neg`; () for none
    more: tuple[tuple[Cube, ...], ...] = ()  # further disjunctions, each of which must hold

    @classmethod
    def from_dnf(cls, dnf: Sequence[Sequence[int]]) -> Goal:
        """The goal of a DNF in `fss_sat.domain.dnf`'s form (literal `i + 1`: feature i true,
        `-(i + 1)`: false); made canonical first, so equal DNFs give equal goals."""
        d = D.absorb(dnf)
        if not d:
            return cls((), (), False)
        common = set(d[0]).intersection(*d[1:])
        rest = [tuple(x for x in c if x not in common) for c in d]
        shared = Cube(*_split(sorted(common)))
        cubes = () if any(not c for c in rest) else tuple(Cube(*_split(c)) for c in rest)
        return cls(shared.pos, shared.neg, True, cubes=cubes)

    @classmethod
    def from_factors(cls, base: Sequence[int], factors: Sequence[D.DNF]) -> Goal:
        """The goal `base` (a conjunction of signed literals) and every DNF of `factors`, kept as
        a conjunction of disjunctions rather than multiplied out."""
        shared = D.cube(base)
        canonical = [D.absorb(f) for f in factors]
        if shared is None or any(not f for f in canonical):
            return cls((), (), False)
        disjunctions = tuple(tuple(Cube(*_split(c)) for c in f) for f in canonical)
        pos, neg = _split(shared)
        return cls(pos, neg, True, cubes=disjunctions[0] if disjunctions else (), more=disjunctions[1:])

    @property
    def disjunctions(self) -> tuple[tuple[Cube, ...], ...]:
        """Every disjunction that must hold beside `pos` and `neg` (`cubes`, then `more`)."""
        return ((self.cubes,) if self.cubes else ()) + self.more

    def dnf(self) -> D.DNF:
        """The goal as a canonical DNF in `fss_sat.domain.dnf`'s form (`FALSE` when unsatisfiable)."""
        if not self.static_ok:
            return D.FALSE
        shared = [i + 1 for i in self.pos] + [-(i + 1) for i in self.neg]
        factors = [tuple(tuple([i + 1 for i in c.pos] + [-(i + 1) for i in c.neg]) for c in d) for d in self.disjunctions]
        base = D.cube(shared)
        return D.FALSE if base is None else D.conjoin((base,), *factors)

    def satisfied(self, bits: np.ndarray | Sequence[bool]) -> bool:
        if not (self.static_ok and Cube(self.pos, self.neg).holds(bits)):
            return False
        return all(any(c.holds(bits) for c in d) for d in self.disjunctions)


def _split(lits: Sequence[int]) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Signed literals as (true features, false features), each sorted."""
    return tuple(sorted(x - 1 for x in lits if x > 0)), tuple(sorted(-x - 1 for x in lits if x < 0))


class _Unsupported(Exception):
    """The formula needs more than `goal_of` reads (quantifiers, free variables, numeric terms)."""


def goal_of(formula, index: Mapping[Atom, int], static_true: frozenset[Atom],
            original: Callable[[str], str] = str.lower) -> Goal:
    """The `pddl` package's quantifier-free goal formula as an exact `Goal`.

    `and`, `or`, `not`, `imply` and `=` over objects; atoms that are not features are static:
    true exactly when in `static_true` (load_task has checked that they are well typed). A
    quantified goal, or one past the DNF budget, comes back with `unsupported` set. `original`
    maps a name of the package to the source name (`fss_sat.domain.lenient.NameMap.original`).
    """
    if formula is None:
        return Goal((), (), True)
    try:
        return Goal.from_dnf(_dnf(formula, True, index, static_true, original))
    except _Unsupported as exc:
        return Goal((), (), False, str(exc))
    except D.TooLarge as exc:
        return Goal((), (), False, f"the goal has {exc} in disjunctive normal form (the budget fss_sat.domain.dnf.LIMIT)")
    except RecursionError:
        return Goal((), (), False, "the goal is nested too deeply")


def _dnf(f, positive: bool, index: Mapping[Atom, int], static_true: frozenset[Atom],
         original: Callable[[str], str] = str.lower) -> D.DNF:
    """The DNF of `f` (of its negation when not `positive`), negations pushed to the atoms."""
    from pddl.logic.base import And, Imply, Not, Or
    from pddl.logic.predicates import EqualTo, Predicate
    from pddl.logic.terms import Variable

    def term(t) -> str:
        return f"?{original(t.name)}" if isinstance(t, Variable) else original(t.name)

    def rec(g, pos: bool) -> D.DNF:
        if isinstance(g, (And, Or)):
            parts = [rec(op, pos) for op in g.operands]
            return _conjoin(parts) if isinstance(g, And) == pos else D.disjoin(*parts)
        if isinstance(g, Not):
            return rec(g.argument, not pos)
        if isinstance(g, Imply) and len(g.operands) == 2:
            a, b = g.operands
            return D.disjoin(rec(a, False), rec(b, True)) if pos else _conjoin([rec(a, True), rec(b, False)])
        if isinstance(g, (EqualTo, Predicate)):
            terms = (g.left, g.right) if isinstance(g, EqualTo) else tuple(g.terms)
            free = [t for t in terms if isinstance(t, Variable)]
            if free:
                raise _Unsupported(f"the goal uses the variable ?{original(free[0].name)} outside forall and exists")
            if isinstance(g, EqualTo):
                return D.TRUE if (term(g.left) == term(g.right)) == pos else D.FALSE
            atom = Atom(original(g.name), tuple(term(t) for t in terms))
            if atom in index:
                return (((index[atom] + 1) * (1 if pos else -1),),)
            return D.TRUE if (atom in static_true) == pos else D.FALSE
        raise _Unsupported(f"the goal uses {type(g).__name__} '{g}', which needs grounding over the objects")

    return rec(f, positive)


def _conjoin(parts: list[D.DNF]) -> D.DNF:
    """The conjunction, with the single-cube factors (plain literals) merged into one cube first."""
    if any(not p for p in parts):
        return D.FALSE
    single = [x for p in parts if len(p) == 1 for x in p[0]]
    merged = D.cube(single)
    if merged is None:
        return D.FALSE
    return D.conjoin((merged,), *(p for p in parts if len(p) > 1))
