"""Compiling schemas, conditional effects and `:derived` rules into join rules.

A rule (`_Rule`) is what the semi-naive fixpoint of `fss_sat.domain.ground` evaluates: slots for
its variables and constants, the type domain of each variable, positive body literals to join
(each over a typed view of its relation), filters tested as soon as their slots are bound
(`=` literals, negative static literals, "a positive and a negative fluent literal are one
atom"), and heads that add a row to a relation. `_Builder` turns lifted literals into these
parts against a `_World` (`ground_store`); `_compile_schema` and `_compile_derived` use it for
an action schema (its action atom and simple adds, one rule per conditional effect) and for a
`:derived` rule. Kept apart from the fixpoint because it is the translation from PDDL to
Datalog, independent of how the rules are evaluated.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from operator import itemgetter
from typing import TYPE_CHECKING

from fss_sat.domain.ground_store import Binding, Mask, Row, _World
from fss_sat.domain.model import ActionSchema, LiftedAtom, LiftedLiteral

if TYPE_CHECKING:
    from fss_sat.domain.lift import DerivedRule


def _row_maker(slots: Sequence[int]) -> Callable[[Binding], Row]:
    """A function from a binding to the tuple of its values at `slots`."""
    if not slots:
        return lambda b: ()
    if len(slots) == 1:
        (s,) = slots
        return lambda b: (b[s],)
    return itemgetter(*slots)


# ---------------------------------------------------------------- rules


@dataclass(frozen=True, slots=True)
class _Lit:
    """A positive body literal: a relation and the slot of each argument."""

    rel: int
    slots: tuple[int, ...]
    checks: tuple[tuple[int, bytes], ...]  # (position, mask of its variable): the typed view to join


@dataclass(frozen=True, slots=True)
class _Filter:
    slots: frozenset[int]
    test: Callable[[Binding], bool]


@dataclass(frozen=True, slots=True)
class _Head:
    rel: int
    row: Callable[[Binding], Row]
    checks: tuple[tuple[int, bytes], ...]  # (slot, mask of the predicate's parameter) to check


@dataclass(frozen=True, slots=True)
class _Rule:
    """Variables are slots 0..n_vars-1, constants the slots after them (prefilled in `init`)."""

    init: tuple[int, ...]
    n_vars: int
    domains: tuple[tuple[int, ...], ...]  # per variable: the objects of its type, in order
    body: tuple[_Lit, ...]
    filters: tuple[_Filter, ...]
    heads: tuple[_Head, ...]



def _fluent_split(world: _World, lits: Iterable[LiftedLiteral]) -> tuple[list[LiftedLiteral], list[LiftedLiteral]]:
    """The positive and the negative literals over fluent predicates."""
    pos: list[LiftedLiteral] = []
    neg: list[LiftedLiteral] = []
    for lit in lits:
        pred = world.pred_map.get(lit.atom.predicate)
        if pred is not None and pred.fluent:
            (pos if lit.positive else neg).append(lit)
    return pos, neg


def _compile_schema(world: _World, s: ActionSchema, act_rel: int) -> list[_Rule]:
    """The rule of the action (heads: its action atom and simple adds) and one per
    conditional effect with adds (body: the action atom and the effect's condition)."""
    out: list[_Rule] = []
    b = _Builder(world, s.params)
    for lit in s.precondition:
        b.literal(lit)
    pos, neg = _fluent_split(world, s.precondition)
    b.overlap(pos, neg)
    b.heads.append(_Head(act_rel, _row_maker(range(len(s.params))), ()))
    for a in s.add:
        b.add(a)
    if (r := b.rule()) is not None:
        out.append(r)
    n = len(s.params)
    for e in s.cond_effects:
        eb = _Builder(world, (*s.params, *e.params))
        eb.body.append(_Lit(act_rel, tuple(range(n)), ()))
        for lit in e.condition:
            eb.literal(lit)
        epos, eneg = _fluent_split(world, e.condition)
        # an effect whose condition contradicts itself or the precondition never fires
        eb.overlap(epos, eneg)
        eb.overlap(epos, neg)
        eb.overlap(pos, eneg)
        for a in e.add:
            eb.add(a)
        if eb.heads and (r := eb.rule()) is not None:
            out.append(r)
    return out


def _compile_derived(world: _World, r: DerivedRule) -> _Rule | None:
    """A `:derived` rule: its positive body literals joined, its head added."""
    b = _Builder(world, r.params)
    for lit in r.body:
        b.literal(lit)
    b.overlap(*_fluent_split(world, r.body))
    pred = world.pred_map.get(r.head.predicate)
    if pred is None or pred.arity != len(r.head.args):
        return None
    b.heads.append(_Head(world.rel_of[r.head.predicate], _row_maker(b.slots(r.head)), ()))
    return b.rule()



class _Builder:
    """The slots, body, filters and heads of one rule under construction.

    `statics_only`: fluent and derived literals are left out (the static checks of the
    cross-product grounder)."""

    def __init__(self, world: _World, params: Sequence[tuple[str, tuple[str, ...]]], *, statics_only: bool = False):
        self.world = world
        self.statics_only = statics_only
        self.var: dict[str, int] = {}
        self.domains: list[tuple[int, ...]] = []
        self.masks: list[Mask] = []
        for v, t in params:
            dom, mask = world.domain(t)
            self.var[v] = len(self.domains)
            self.domains.append(dom)
            self.masks.append(mask)
        self.dead = any(not d for d in self.domains)
        self.consts: dict[int, int] = {}  # object id -> slot
        self.body: list[_Lit] = []
        self.filters: list[_Filter] = []
        self.heads: list[_Head] = []

    def slot(self, term: str) -> int:
        if term in self.var:
            return self.var[term]
        c = self.world.const(term)
        if c not in self.consts:
            self.consts[c] = len(self.domains) + len(self.consts)
        return self.consts[c]

    def slots(self, atom: LiftedAtom) -> tuple[int, ...]:
        return tuple(self.slot(a) for a in atom.args)

    def literal(self, lit: LiftedLiteral) -> None:
        """A positive literal joins the body; `=` and negative static literals filter."""
        a = lit.atom
        if a.predicate == "=":
            x, y = self.slots(a)
            self._filter((x, y), (lambda b: b[x] == b[y]) if lit.positive else (lambda b: b[x] != b[y]))
            return
        pred = self.world.pred_map.get(a.predicate)
        if pred is None or pred.arity != len(a.args):
            self.dead |= lit.positive  # not an atom of the task: never true
            return
        dynamic = pred.fluent or pred.derived
        if dynamic and (self.statics_only or (pred.derived and not self.world.with_derived)):
            return
        slots = self.slots(a)
        rel = self.world.rel_of[a.predicate]
        if lit.positive:
            rel_masks = self.world.rel_masks[rel]
            checks = tuple(
                (p, self.masks[s])
                for p, s in enumerate(slots)
                if s < len(self.masks) and self.masks[s] is not None and not _within(rel_masks[p], self.masks[s])
            )
            self.body.append(_Lit(rel, slots, checks))
        elif not dynamic:  # negative fluent and derived literals never block in the relaxation
            members = self.world.rels[rel].members
            row = _row_maker(slots)
            self._filter(slots, lambda b: row(b) not in members)

    def overlap(self, pos: Sequence[LiftedLiteral], neg: Sequence[LiftedLiteral]) -> None:
        """Drop bindings under which a positive and a negative literal are one atom."""
        for p in pos:
            for q in neg:
                if p.atom.predicate != q.atom.predicate or len(p.atom.args) != len(q.atom.args):
                    continue
                pairs = tuple((x, y) for x, y in zip(self.slots(p.atom), self.slots(q.atom)) if x != y)
                if not pairs:
                    self.dead = True
                else:
                    slots = {s for pair in pairs for s in pair}
                    self._filter(slots, lambda b, pairs=pairs: any(b[x] != b[y] for x, y in pairs))

    def add(self, atom: LiftedAtom) -> None:
        """A head for an add of a fluent atom (kept only where it fits the predicate's types)."""
        pred = self.world.pred_map.get(atom.predicate)
        if pred is None or not pred.fluent or pred.arity != len(atom.args):
            return
        rel = self.world.rel_of[atom.predicate]
        slots = self.slots(atom)
        checks = []
        for s, m in zip(slots, self.world.rel_masks[rel]):
            if s >= len(self.domains):  # a constant: decide now
                c = next(c for c, slot in self.consts.items() if slot == s)
                if c < 0 or (m is not None and not m[c]):
                    return
            elif m is not None and not _within(self.masks[s], m):
                checks.append((s, m))
        self.heads.append(_Head(rel, _row_maker(slots), tuple(checks)))

    def _filter(self, slots: Iterable[int], test: Callable[[Binding], bool]) -> None:
        self.filters.append(_Filter(frozenset(slots), test))

    def rule(self) -> _Rule | None:
        """The compiled rule, or None when it can never fire."""
        n = len(self.domains)
        init = [-1] * n + sorted(self.consts, key=self.consts.__getitem__)
        if self.dead or any(s >= n and init[s] < 0 for lit in self.body for s in lit.slots):
            return None  # a type without objects, or a body literal over a name that is no object
        filters = []
        for f in self.filters:
            if all(s >= n for s in f.slots):  # decided by constants alone
                if not f.test(init):
                    return None
            else:
                filters.append(f)
        return _Rule(tuple(init), n, tuple(self.domains), tuple(self.body), tuple(filters), tuple(self.heads))


def _within(inner: Mask, outer: Mask) -> bool:
    """Whether every object `inner` allows is allowed by `outer`."""
    if outer is None:
        return True
    if inner is None:
        return all(outer)
    return all(o or not i for i, o in zip(inner, outer))
